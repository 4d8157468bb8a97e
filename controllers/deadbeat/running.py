"""Deadbeat running control of the SLIP template: touchdown angle (and energy) per hop.

Each flight phase the controller asks the template which touchdown angle ``alpha`` (rad, from
the horizontal, foot ahead) brings the *next* apex to a target height above the ground it will
land on, given that ground's height. With a target speed as well, it also picks the energy
input (the spring rest-length step ``d`` at maximum compression, see
:mod:`leg_sim.templates.slip`) so height and speed are both held.

The two-target problem is one-dimensional: the energy to add, ``m g (y* + h) + m v*^2 / 2 - E``,
is fixed by the targets, and the leg length at the bottom of stance does not depend on ``d``,
so for every ``alpha`` the step ``d`` follows in closed form
(:func:`leg_sim.templates.slip.apex_map_energy`); once the energy is right, reaching the target
height means reaching the target speed. Both modes are therefore a root find on ``alpha``
alone on the accurate apex map (scan, then Brent).

Infeasible targets never raise: the result carries the closest reachable next apex (height),
``feasible=False`` and a message. Only malformed input raises
:class:`~leg_sim.validation.InputError`.

Units: m, m/s, rad, J, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from controllers.deadbeat import solver
from leg_sim.templates.slip import (
    MAX_HEIGHT,
    MAX_SPEED,
    MAX_STANCE_HALF_PERIODS,
    OK,
    R_APEX_HEIGHT,
    R_ENERGY_INPUT,
    R_FOOT_X,
    R_REST_LENGTH_CHANGE,
    R_SPEED,
    R_STATUS,
    R_TOUCHDOWN_TIME,
    RESULT_FIELDS,
    STATUS_NAMES,
    SlipParams,
    apex_map_kernel,
)
from leg_sim.validation import InputError, check_real

#: Touchdown angles the deadbeat searches (rad, from the horizontal).
ALPHA_SEARCH = (math.radians(20.0), math.radians(88.0))
#: Coarse scan step before the Brent refinement (rad).
ALPHA_SCAN_STEP = math.radians(2.0)
#: A solution counts as feasible when the predicted apex is this close to the target (m).
FEASIBLE_TOL = solver.FEASIBLE_TOL


@dataclass(frozen=True)
class RunningDeadbeat:
    """The deadbeat decision for one hop.

    Attributes:
        alpha: touchdown angle from the horizontal, foot ahead (rad).
        rest_length_change: rest-length step at maximum compression (m; 0 without target speed).
        energy_input: energy added in stance (J).
        predicted_apex: next apex above the landing ground that this decision gives (m;
            NaN if no touchdown angle gives a valid step).
        predicted_speed: forward speed at that apex (m/s).
        feasible: True when the prediction meets the target(s).
        message: why it is infeasible, or "ok".
        foot_x: predicted foot contact point relative to the current apex (m).
        touchdown_time: predicted apex-to-touchdown time (s).
    """

    # Fields named as ApexResult's where they mean the same (duplicates: field names only).
    alpha: float
    rest_length_change: float
    energy_input: float
    predicted_apex: float
    predicted_speed: float
    feasible: bool
    message: str
    foot_x: float = float("nan")
    touchdown_time: float = float("nan")


def check_deadbeat_state(params, apex_height, speed, ground_height, target_apex, target_speed):
    """The deadbeat's inputs checked (InputError naming the field otherwise): (apex height m,
    speed m/s, ground height m, target apex m, target speed m/s or None) as floats."""
    if not isinstance(params, SlipParams):
        raise InputError(f"params must be a SlipParams, got {type(params).__name__}.")
    y0 = check_real("apex_height", apex_height)
    v0 = check_real("speed", speed, lo=0.0)
    h = check_real("ground_height", ground_height)
    yt = check_real("target_apex", target_apex, lo=0.0, lo_open=True)
    vt = None if target_speed is None else check_real("target_speed", target_speed, lo=0.0)
    return y0, v0, h, yt, vt


def required_energy_input(
    params: SlipParams,
    apex_height: float,
    speed: float,
    ground_height: float,
    target_apex: float,
    target_speed: float,
) -> float:
    """Energy (J) the stance must add to go from the apex (height above the current ground, m;
    speed, m/s) to the target apex (above the landing ground ``ground_height``, m) and speed."""
    p = params
    return p.energy(ground_height + target_apex, target_speed) - p.energy(apex_height, speed)


class ApexMapAt:
    """The template's apex map at a fixed apex state as a function of the touchdown angle
    (the kernel called directly, its result tuple :data:`RESULT_FIELDS`): from the apex
    ``y0`` (m) at ``v0`` (m/s) to ground ``h`` (m, relative); ``energy_mode``: deliver the
    stance energy ``dE`` (J), else none; ``dt_factor``: the stance step as a multiple of
    the accurate map's."""

    def __init__(
        self, params: SlipParams, y0, v0, h, energy_mode: bool, dE: float, dt_factor: float = 1.0
    ):
        p = params
        self.args = (
            p.stiffness,
            p.mass,
            p.rest_length,
            p.gravity,
            p.accurate_dt * dt_factor,
            MAX_STANCE_HALF_PERIODS * math.pi / p.omega,
        )
        self.y0, self.v0, self.h, self.mode, self.dE = y0, v0, h, energy_mode, dE

    def __call__(self, alpha: float):
        """The kernel's result tuple at touchdown angle ``alpha`` (rad)."""
        return apex_map_kernel(self.y0, self.v0, alpha, self.h, 0.0, self.mode, self.dE, *self.args)

    def usable(self, out) -> bool:
        """Reached the apex, and (energy mode) delivered the requested energy."""
        if int(out[R_STATUS]) != OK:
            return False
        de = out[R_ENERGY_INPUT] - self.dE
        return not self.mode or abs(de) <= 1e-9 * max(1.0, abs(self.dE))


def deadbeat_decision(alpha: float, out, feasible: bool, message: str) -> RunningDeadbeat:
    """The :class:`RunningDeadbeat` of touchdown angle ``alpha`` (rad) whose apex map gave
    the result tuple ``out``."""
    ok = int(out[R_STATUS]) == OK
    return RunningDeadbeat(
        alpha=float(alpha),
        rest_length_change=float(out[R_REST_LENGTH_CHANGE]),
        energy_input=float(out[R_ENERGY_INPUT]),
        predicted_apex=float(out[R_APEX_HEIGHT]) if ok else math.nan,
        predicted_speed=float(out[R_SPEED]) if ok else math.nan,
        feasible=feasible,
        message=message,
        foot_x=float(out[R_FOOT_X]),
        touchdown_time=float(out[R_TOUCHDOWN_TIME]),
    )


def running_deadbeat(
    params: SlipParams,
    apex_height: float,
    speed: float,
    ground_height: float,
    target_apex: float,
    target_speed: float | None = None,
    *,
    alpha_bounds: tuple[float, float] = ALPHA_SEARCH,
    dt_factor: float = 1.0,
) -> RunningDeadbeat:
    """One-step deadbeat touchdown angle (and energy input) on the accurate SLIP map.

    Args:
        params: SLIP parameters.
        apex_height: current apex height above the current (takeoff) ground (m).
        speed: current forward speed at apex (m/s).
        ground_height: landing ground minus current ground (m).
        target_apex: wanted next apex height above the landing ground (m).
        target_speed: wanted next apex speed (m/s). None: no energy input (d = 0) and the speed
            follows from energy conservation.
        alpha_bounds: touchdown angles searched (rad).
        dt_factor: the stance RK4 step as a multiple (>= 1) of the accurate map's; the
            controller's template map uses 8 (next apex within ~1e-9 m, ~5x faster).

    Returns:
        :class:`RunningDeadbeat`. When several angles hit the target, the flattest root on the
        branch where the next apex falls as alpha grows (the ordinary running branch) is
        taken; at low speed the map turns up again near a vertical leg, and that second root
        is used only if there is no other. Infeasible targets give the closest reachable next
        apex height with ``feasible=False``.
    """
    setup = _setup(params, apex_height, speed, ground_height, target_apex, target_speed,
                   alpha_bounds, dt_factor)  # fmt: skip
    if isinstance(setup, RunningDeadbeat):
        return setup
    fmap, grid, yt = setup
    outs = np.empty((grid.size, len(RESULT_FIELDS)))
    out = np.empty(len(RESULT_FIELDS))
    found, a = solver.solve(grid, fmap.y0, fmap.v0, fmap.h, yt, fmap.mode, fmap.dE,
                            fmap.args, outs, out)  # fmt: skip
    if found == solver.FOUND:
        return deadbeat_decision(a, out, True, "ok")
    if found == solver.NO_VALID_STEP:
        return _no_valid_step(grid, outs, fmap.mode)
    if found == solver.CLOSEST:
        return _closest_decision(a, out, yt)
    # A root finder did not converge: the SciPy procedure raises SciPy's error.
    return running_deadbeat_reference(
        params, apex_height, speed, ground_height, target_apex, target_speed,
        alpha_bounds=alpha_bounds, dt_factor=dt_factor,
    )  # fmt: skip


def _setup(params, apex_height, speed, ground_height, target_apex, target_speed,
           alpha_bounds, dt_factor):  # fmt: skip
    """The checked inputs of :func:`running_deadbeat`: its answer when there is nothing to
    search (a wild state), else (the apex map at the state, the scan grid rad, the
    target m)."""
    y0, v0, h, yt, vt = check_deadbeat_state(
        params, apex_height, speed, ground_height, target_apex, target_speed
    )
    a_lo = check_real(
        "alpha_bounds[0]", alpha_bounds[0], lo=0.0, hi=math.pi / 2, lo_open=True, hi_open=True
    )
    a_hi = check_real(
        "alpha_bounds[1]", alpha_bounds[1], lo=a_lo, hi=math.pi / 2, lo_open=True, hi_open=True
    )
    if max(abs(y0), abs(h), yt) > MAX_HEIGHT or max(v0, vt or 0.0) > MAX_SPEED:
        # A wild state estimate, far outside any hopper (the apex map refuses it, and a
        # 1e308 m/s speed would never leave stance): no plan, but no exception in the loop.
        return RunningDeadbeat(
            alpha=0.5 * (a_lo + a_hi), rest_length_change=0.0, energy_input=0.0,
            predicted_apex=math.nan, predicted_speed=math.nan, feasible=False,
            message=f"state outside the template's range (|heights| <= {MAX_HEIGHT:g} m, "
            f"speeds <= {MAX_SPEED:g} m/s)",
        )  # fmt: skip
    dt_factor = check_real("dt_factor", dt_factor, lo=1.0, hi=100.0)
    energy_mode = vt is not None
    dE = required_energy_input(params, y0, v0, h, yt, vt) if energy_mode else 0.0
    fmap = ApexMapAt(params, y0, v0, h, energy_mode, dE, dt_factor)
    n = max(3, int(math.ceil((a_hi - a_lo) / ALPHA_SCAN_STEP)) + 1)
    return fmap, np.linspace(a_lo, a_hi, n), yt


def running_deadbeat_reference(
    params: SlipParams,
    apex_height: float,
    speed: float,
    ground_height: float,
    target_apex: float,
    target_speed: float | None = None,
    *,
    alpha_bounds: tuple[float, float] = ALPHA_SEARCH,
    dt_factor: float = 1.0,
) -> RunningDeadbeat:
    """:func:`running_deadbeat`'s procedure in Python with SciPy's root finders (the
    reference its compiled search, :mod:`controllers.deadbeat.solver`, matches bit for
    bit; ~5x slower)."""
    setup = _setup(params, apex_height, speed, ground_height, target_apex, target_speed,
                   alpha_bounds, dt_factor)  # fmt: skip
    if isinstance(setup, RunningDeadbeat):
        return setup
    fmap, grid, yt = setup
    energy_mode = fmap.mode
    outs = [fmap(a) for a in grid]
    use = np.array([fmap.usable(o) for o in outs])
    err = np.array([o[R_APEX_HEIGHT] - yt if u else np.nan for o, u in zip(outs, use, strict=True)])
    found = _root_on_brackets(fmap, grid, use, err, yt)
    if found is not None:
        return found
    if not np.any(use):
        return _no_valid_step(grid, outs, energy_mode)
    return _closest_apex(fmap, grid, err, yt)


def _root_on_brackets(fmap: ApexMapAt, grid, use, err, yt: float) -> RunningDeadbeat | None:
    """The deadbeat root between consecutive usable scan points with a sign change of the
    apex error ``err`` (m): the falling branch (next apex decreases as alpha grows: err > 0
    then < 0) is the ordinary running branch; its flattest root is taken, a root on a
    rising branch (near-vertical legs at low speed) only if the falling branch has none."""

    def f(a):
        o = fmap(a)
        return o[R_APEX_HEIGHT] - yt if int(o[R_STATUS]) == OK else math.nan

    brackets = [
        i
        for i in range(len(grid) - 1)
        if use[i] and use[i + 1] and (err[i] == 0.0 or err[i] * err[i + 1] < 0.0)
    ]
    brackets.sort(key=lambda i: (not err[i] >= 0.0, i))
    for i in brackets:
        try:
            a_star = brentq(f, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15, maxiter=200)
        except ValueError:  # NaN inside the bracket: try the next one
            continue
        out = fmap(a_star)
        if fmap.usable(out) and abs(out[R_APEX_HEIGHT] - yt) <= FEASIBLE_TOL:
            return deadbeat_decision(a_star, out, True, "ok")
    return None


def _no_valid_step(grid, outs, energy_mode: bool) -> RunningDeadbeat:
    """Nothing gives a valid step: the flattest angle that touches down, if any, and why."""
    codes = [int(o[R_STATUS]) for o in outs]
    reasons = sorted({STATUS_NAMES[c] for c in codes})
    i = int(np.argmax(np.asarray(codes) != STATUS_NAMES.index("no_touchdown")))
    if energy_mode and any(c == OK for c in codes):
        msg = "target energy cannot be delivered (more to remove than the spring holds)"
    else:
        msg = f"no touchdown angle in the search range gives a valid step ({', '.join(reasons)})"
    return deadbeat_decision(grid[i], outs[i], False, msg)


def _closest_apex(fmap: ApexMapAt, grid, err, yt: float) -> RunningDeadbeat:
    """Infeasible: the usable angle whose next apex is closest to the target ``yt`` (m)."""
    n = len(grid)
    i = int(np.nanargmin(np.abs(err)))
    lo_i, hi_i = max(i - 1, 0), min(i + 1, n - 1)

    def g(a):
        o = fmap(a)
        return abs(o[R_APEX_HEIGHT] - yt) if fmap.usable(o) else 1e9

    r = minimize_scalar(
        g, bounds=(grid[lo_i], grid[hi_i]), method="bounded", options={"xatol": 1e-10}
    )
    a_best = float(r.x) if r.fun <= abs(err[i]) else float(grid[i])
    return _closest_decision(a_best, fmap(a_best), yt)


def _closest_decision(alpha: float, out, yt: float) -> RunningDeadbeat:
    """The infeasible decision of the closest angle ``alpha`` (rad; ``out`` its map's
    result) to the target ``yt`` (m)."""
    side = "above" if out[R_APEX_HEIGHT] > yt else "below"
    return deadbeat_decision(
        alpha,
        out,
        False,
        f"target apex unreachable; closest next apex is {out[R_APEX_HEIGHT]:.4f} m ({side})",
    )


# --------------------------------------------------------------------------- table
