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
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.optimize import brentq, minimize_scalar

from leg_sim.templates.slip import (
    MAX_STANCE_HALF_PERIODS,
    OK,
    STATUS_NAMES,
    ApexResult,
    SlipParams,
    apex_map,
    apex_map_energy,
    apex_map_kernel,
)
from leg_sim.validation import InputError, check_real

#: Touchdown angles the deadbeat searches (rad, from the horizontal).
ALPHA_SEARCH = (math.radians(20.0), math.radians(88.0))
#: Coarse scan step before the Brent refinement (rad).
ALPHA_SCAN_STEP = math.radians(2.0)
#: A solution counts as feasible when the predicted apex is this close to the target (m).
FEASIBLE_TOL = 1e-6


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

    alpha: float
    rest_length_change: float
    energy_input: float
    predicted_apex: float
    predicted_speed: float
    feasible: bool
    message: str
    foot_x: float = float("nan")
    touchdown_time: float = float("nan")


def _check_state(params, apex_height, speed, ground_height, target_apex, target_speed):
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


class _Map:
    """The accurate map at a fixed state as a function of alpha (kernel called directly)."""

    def __init__(self, params: SlipParams, y0, v0, h, energy_mode: bool, dE: float):
        p = params
        self.args = (
            p.stiffness,
            p.mass,
            p.rest_length,
            p.gravity,
            p.accurate_dt,
            MAX_STANCE_HALF_PERIODS * math.pi / p.omega,
        )
        self.y0, self.v0, self.h, self.mode, self.dE = y0, v0, h, energy_mode, dE

    def __call__(self, alpha: float):
        return apex_map_kernel(self.y0, self.v0, alpha, self.h, 0.0, self.mode, self.dE, *self.args)

    def usable(self, out) -> bool:
        """Reached the apex, and (energy mode) delivered the requested energy."""
        if int(out[0]) != OK:
            return False
        return not self.mode or abs(out[5] - self.dE) <= 1e-9 * max(1.0, abs(self.dE))


def running_deadbeat(
    params: SlipParams,
    apex_height: float,
    speed: float,
    ground_height: float,
    target_apex: float,
    target_speed: float | None = None,
    *,
    alpha_bounds: tuple[float, float] = ALPHA_SEARCH,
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

    Returns:
        :class:`RunningDeadbeat`. When several angles hit the target, the flattest root on the
        branch where the next apex falls as alpha grows (the ordinary running branch) is
        taken; at low speed the map turns up again near a vertical leg, and that second root
        is used only if there is no other. Infeasible targets give the closest reachable next
        apex height with ``feasible=False``.
    """
    y0, v0, h, yt, vt = _check_state(
        params, apex_height, speed, ground_height, target_apex, target_speed
    )
    a_lo = check_real(
        "alpha_bounds[0]", alpha_bounds[0], lo=0.0, hi=math.pi / 2, lo_open=True, hi_open=True
    )
    a_hi = check_real(
        "alpha_bounds[1]", alpha_bounds[1], lo=a_lo, hi=math.pi / 2, lo_open=True, hi_open=True
    )
    energy_mode = vt is not None
    dE = required_energy_input(params, y0, v0, h, yt, vt) if energy_mode else 0.0
    fmap = _Map(params, y0, v0, h, energy_mode, dE)
    n = max(3, int(math.ceil((a_hi - a_lo) / ALPHA_SCAN_STEP)) + 1)
    grid = np.linspace(a_lo, a_hi, n)
    outs = [fmap(a) for a in grid]
    use = np.array([fmap.usable(o) for o in outs])
    err = np.array([o[1] - yt if u else np.nan for o, u in zip(outs, use, strict=True)])

    def decision(alpha: float, out, feasible: bool, message: str) -> RunningDeadbeat:
        ok = int(out[0]) == OK
        return RunningDeadbeat(
            alpha=float(alpha),
            rest_length_change=float(out[13]),
            energy_input=float(out[5]),
            predicted_apex=float(out[1]) if ok else math.nan,
            predicted_speed=float(out[2]) if ok else math.nan,
            feasible=feasible,
            message=message,
            foot_x=float(out[8]),
            touchdown_time=float(out[10]),
        )

    # Brackets: consecutive usable scan points with a sign change. The falling branch (next
    # apex decreases as alpha grows: err > 0 then < 0) is the ordinary running branch; take its
    # flattest root, and a root on a rising branch (near-vertical legs at low speed) only if the
    # falling branch has none.
    def f(a):
        o = fmap(a)
        return o[1] - yt if int(o[0]) == OK else math.nan

    brackets = [
        i
        for i in range(n - 1)
        if use[i] and use[i + 1] and (err[i] == 0.0 or err[i] * err[i + 1] < 0.0)
    ]
    brackets.sort(key=lambda i: (not err[i] >= 0.0, i))
    for i in brackets:
        try:
            a_star = brentq(f, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15, maxiter=200)
        except ValueError:  # NaN inside the bracket: try the next one
            continue
        out = fmap(a_star)
        if fmap.usable(out) and abs(out[1] - yt) <= FEASIBLE_TOL:
            return decision(a_star, out, True, "ok")
    # Infeasible: the usable angle whose next apex is closest to the target.
    if not np.any(use):
        # Nothing gives a valid step: report the flattest angle that touches down, if any.
        codes = [int(o[0]) for o in outs]
        reasons = sorted({STATUS_NAMES[c] for c in codes})
        i = int(np.argmax(np.asarray(codes) != STATUS_NAMES.index("no_touchdown")))
        if energy_mode and any(c == OK for c in codes):
            msg = "target energy cannot be delivered (more to remove than the spring holds)"
        else:
            msg = (
                f"no touchdown angle in the search range gives a valid step ({', '.join(reasons)})"
            )
        return decision(grid[i], outs[i], False, msg)
    i = int(np.nanargmin(np.abs(err)))
    lo_i, hi_i = max(i - 1, 0), min(i + 1, n - 1)

    def g(a):
        o = fmap(a)
        return abs(o[1] - yt) if fmap.usable(o) else 1e9

    r = minimize_scalar(
        g, bounds=(grid[lo_i], grid[hi_i]), method="bounded", options={"xatol": 1e-10}
    )
    a_best = float(r.x) if r.fun <= abs(err[i]) else float(grid[i])
    out = fmap(a_best)
    side = "above" if out[1] > yt else "below"
    return decision(
        a_best, out, False, f"target apex unreachable; closest next apex is {out[1]:.4f} m ({side})"
    )


# --------------------------------------------------------------------------- table


@njit(cache=True)
def _cell_index(lo, step, n, q):
    """Flat C-order index of the grid cell holding ``q`` (dims with one node count once);
    -1 outside the grid."""
    D = n.size
    flat = 0
    for j in range(D):
        if n[j] == 1:
            continue
        u = (q[j] - lo[j]) / step[j]
        if u < -1e-9 or u > n[j] - 1 + 1e-9:
            return -1
        c = min(max(int(math.floor(u)), 0), n[j] - 2)
        flat = flat * (n[j] - 1) + c
    return flat


@njit(cache=True)
def _interp(values, lo, step, n, q, bad_cells):
    """Tensor-product local cubic (4-point Lagrange) interpolation on a regular grid.

    ``values`` is flat (C order) over dims with ``n[j]`` nodes starting at ``lo[j]`` spaced
    ``step[j]``; dims with 1 node are constant, with 2-3 nodes linear. Returns NaN when the
    query is outside the grid, falls in a cell flagged in ``bad_cells`` (flat over cells,
    see :func:`_cell_index`), or any node used is NaN.
    """
    D = n.size
    cell = _cell_index(lo, step, n, q)
    if cell < 0 or bad_cells[cell]:
        return math.nan
    idx = np.zeros((D, 4), dtype=np.int64)
    w = np.zeros((D, 4))
    cnt = np.zeros(D, dtype=np.int64)
    for j in range(D):
        if n[j] == 1:
            cnt[j] = 1
            idx[j, 0] = 0
            w[j, 0] = 1.0
            continue
        u = (q[j] - lo[j]) / step[j]
        if u < -1e-9 or u > n[j] - 1 + 1e-9:
            return math.nan
        u = min(max(u, 0.0), n[j] - 1.0)
        if n[j] < 4:
            i0 = min(int(math.floor(u)), n[j] - 2)
            t = u - i0
            cnt[j] = 2
            idx[j, 0] = i0
            idx[j, 1] = i0 + 1
            w[j, 0] = 1.0 - t
            w[j, 1] = t
            continue
        i0 = min(max(int(math.floor(u)) - 1, 0), n[j] - 4)
        t = u - i0  # nodes at 0, 1, 2, 3
        cnt[j] = 4
        for a in range(4):
            idx[j, a] = i0 + a
            wa = 1.0
            for b in range(4):
                if b != a:
                    wa *= (t - b) / (a - b)
            w[j, a] = wa
    stride = np.ones(D, dtype=np.int64)
    for j in range(D - 2, -1, -1):
        stride[j] = stride[j + 1] * n[j + 1]
    total = 1
    for j in range(D):
        total *= cnt[j]
    acc = 0.0
    for c in range(total):
        rem = c
        flat = 0
        wt = 1.0
        for j in range(D - 1, -1, -1):
            a = rem % cnt[j]
            rem //= cnt[j]
            flat += idx[j, a] * stride[j]
            wt *= w[j, a]
        val = values[flat]
        if math.isnan(val):
            return math.nan
        acc += wt * val
    return acc


def _axis(field: str, rng, n: int) -> np.ndarray:
    lo, hi = float(rng[0]), float(rng[1])
    check_real(f"{field}[0]", lo)
    check_real(f"{field}[1]", hi, lo=lo)
    if hi == lo:
        return np.array([lo])
    if n < 2:
        raise InputError(f"{field} spans an interval, so its node count must be >= 2, got {n}.")
    return np.linspace(lo, hi, n)


class RunningDeadbeatTable:
    """Precomputed deadbeat decisions with fast interpolation (< 50 us per call).

    The map depends on the apex height only through the height above the *landing* ground,
    ``apex_height - ground_height``, so the table spans (relative apex height, speed, target
    apex[, target speed]). Nodes are exact :func:`running_deadbeat` solutions; queries use
    tensor-product local cubic interpolation of ``alpha`` (and ``rest_length_change``). At
    build time every cell is checked at its centre against the exact solver; cells where the
    interpolated angle is off by more than ``cell_tolerance`` (folds of the map, where two
    roots merge and the angle has a square-root singularity) or the centre is infeasible are
    flagged. A query outside the table, in a flagged cell, next to an infeasible node, or in
    another mode than the table was built for falls back to the exact solver (counted in
    :attr:`misses`), so the call never fails in the control loop.

    Args:
        params: SLIP parameters.
        relative_apex: (lo, hi) apex height above the landing ground (m).
        speed: (lo, hi) apex speed (m/s).
        target_apex: (lo, hi) target apex height (m); lo == hi makes that axis a single value.
        target_speed: None (height-only table, d = 0) or (lo, hi) target speed (m/s).
        nodes: node counts per axis (relative apex, speed, target apex, target speed).
        cell_tolerance: largest accepted centre-of-cell angle error (rad).
    """

    def __init__(
        self,
        params: SlipParams,
        *,
        relative_apex: tuple[float, float] = (0.85, 1.35),
        speed: tuple[float, float] = (4.0, 6.0),
        target_apex: tuple[float, float] = (1.0, 1.0),
        target_speed: tuple[float, float] | None = (5.0, 5.0),
        nodes: tuple[int, int, int, int] = (21, 17, 5, 5),
        cell_tolerance: float = 2e-4,
    ) -> None:
        if not isinstance(params, SlipParams):
            raise InputError(f"params must be a SlipParams, got {type(params).__name__}.")
        self.params = params
        axes = [
            _axis("relative_apex", relative_apex, nodes[0]),
            _axis("speed", speed, nodes[1]),
            _axis("target_apex", target_apex, nodes[2]),
        ]
        if axes[1][0] < 0:
            raise InputError(f"speed must be >= 0, got {axes[1][0]:g}.")
        if axes[2][0] <= 0:
            raise InputError(f"target_apex must be > 0, got {axes[2][0]:g}.")
        self.energy_mode = target_speed is not None
        if self.energy_mode:
            axes.append(_axis("target_speed", target_speed, nodes[3]))
        self.axes = axes
        self._lo = np.array([a[0] for a in axes])
        self._n = np.array([a.size for a in axes], dtype=np.int64)
        self._step = np.array([(a[-1] - a[0]) / (a.size - 1) if a.size > 1 else 1.0 for a in axes])
        shape = tuple(int(x) for x in self._n)
        alpha = np.full(shape, np.nan)
        drest = np.full(shape, np.nan)
        for ix in np.ndindex(*shape):
            q = [axes[j][ix[j]] for j in range(len(axes))]
            r = running_deadbeat(params, q[0], q[1], 0.0, q[2], q[3] if self.energy_mode else None)
            if r.feasible:
                alpha[ix] = r.alpha
                drest[ix] = r.rest_length_change
        self.alpha_nodes = alpha
        self.rest_length_change_nodes = drest
        self._alpha_flat = np.ascontiguousarray(alpha.ravel())
        self._d_flat = np.ascontiguousarray(drest.ravel())
        cells = tuple(max(int(x) - 1, 1) for x in self._n)
        self._bad = np.zeros(int(np.prod(cells)), dtype=np.bool_)
        tol = check_real("cell_tolerance", cell_tolerance, lo=0.0, lo_open=True)
        for cx in np.ndindex(*cells):
            q = np.array(
                [
                    axes[j][0] + (cx[j] + 0.5) * self._step[j] if axes[j].size > 1 else axes[j][0]
                    for j in range(len(axes))
                ]
            )
            flat = _cell_index(self._lo, self._step, self._n, q)
            a_int = _interp(self._alpha_flat, self._lo, self._step, self._n, q, self._bad)
            if math.isnan(a_int):
                self._bad[flat] = True
                continue
            r = running_deadbeat(params, q[0], q[1], 0.0, q[2], q[3] if self.energy_mode else None)
            if not r.feasible or abs(r.alpha - a_int) > tol:
                self._bad[flat] = True
        self.misses = 0
        self(
            params,
            float(self._lo[0]),
            float(self._lo[1]),
            0.0,
            float(self._lo[2]),
            float(self._lo[3]) if self.energy_mode else None,
        )  # compile / warm up
        self.misses = 0

    @property
    def feasible_fraction(self) -> float:
        """Fraction of table nodes with a feasible deadbeat solution."""
        return float(np.mean(np.isfinite(self.alpha_nodes)))

    @property
    def usable_cell_fraction(self) -> float:
        """Fraction of table cells answered by interpolation (the rest use the exact solver)."""
        return float(1.0 - np.mean(self._bad))

    def __call__(
        self,
        params: SlipParams | None,
        apex_height: float,
        speed: float,
        ground_height: float,
        target_apex: float,
        target_speed: float | None = None,
    ) -> RunningDeadbeat:
        """Same signature and result as :func:`running_deadbeat` (``params`` may be None, meaning
        the table's own; a different one raises InputError)."""
        if params is not None and params != self.params:
            raise InputError("params must equal the parameters the table was built with.")
        p = self.params
        y0, v0, h, yt, vt = _check_state(
            p, apex_height, speed, ground_height, target_apex, target_speed
        )
        if (vt is not None) == self.energy_mode:
            q = np.array([y0 - h, v0, yt, vt]) if self.energy_mode else np.array([y0 - h, v0, yt])
            a = _interp(self._alpha_flat, self._lo, self._step, self._n, q, self._bad)
            if not math.isnan(a):
                if self.energy_mode:
                    d = _interp(self._d_flat, self._lo, self._step, self._n, q, self._bad)
                    e = required_energy_input(p, y0, v0, h, yt, vt)
                    return RunningDeadbeat(a, d, e, yt, vt, True, "ok (table)")
                v1 = p.speed_at(p.energy(y0 - h, v0), yt)
                return RunningDeadbeat(a, 0.0, 0.0, yt, v1, True, "ok (table)")
        self.misses += 1
        return running_deadbeat(p, y0, v0, h, yt, vt)

    def max_error(self, n_samples: int = 200, seed: int = 0) -> tuple[float, float]:
        """Largest |alpha_table - alpha_exact| (rad) over random in-table feasible queries, and
        the largest next-apex height error (m) that the table's decision gives on the exact map.
        """
        rng = np.random.default_rng(seed)
        worst_a, worst_y = 0.0, 0.0
        hi = self._lo + self._step * (self._n - 1)
        for _ in range(n_samples):
            q = rng.uniform(self._lo, hi)
            vt = float(q[3]) if self.energy_mode else None
            ex = running_deadbeat(self.params, q[0], q[1], 0.0, q[2], vt)
            if not ex.feasible:
                continue
            misses = self.misses
            tb = self(None, q[0], q[1], 0.0, q[2], vt)
            if self.misses != misses:
                continue
            worst_a = max(worst_a, abs(tb.alpha - ex.alpha))
            res = apex_map(self.params, q[0], q[1], tb.alpha, 0.0, tb.rest_length_change)
            if res.ok:
                worst_y = max(worst_y, abs(res.apex_height - q[2]))
        return worst_a, worst_y


# --------------------------------------------------------------------------- hop sequences

#: A deadbeat policy: ``(params, apex_height, speed, ground_height, target_apex, target_speed)``
#: -> :class:`RunningDeadbeat` (``running_deadbeat`` or a ``RunningDeadbeatTable``).
Policy = Callable[..., RunningDeadbeat]


@dataclass(frozen=True)
class RunLog:
    """Per-hop record of a SLIP run (arrays of equal length, one entry per completed hop).

    Attributes:
        apex_height: apex above the ground it stands over, after each hop (m).
        speed: apex speed after each hop (m/s).
        ground: absolute height of the ground under each new apex (m).
        alpha: touchdown angle used (rad). rest_length_change: rest-length step used (m).
        feasible: the controller's verdict per hop.
        x_apex: absolute x of each new apex (m). foot_x: absolute foot contact x (m).
        status: status of the hop that ended the run ("ok" when all hops completed).
        hops: hops completed.
    """

    apex_height: np.ndarray
    speed: np.ndarray
    ground: np.ndarray
    alpha: np.ndarray
    rest_length_change: np.ndarray
    feasible: np.ndarray
    x_apex: np.ndarray
    foot_x: np.ndarray
    status: str
    hops: int

    @property
    def ok(self) -> bool:
        """True when no hop failed."""
        return self.status == "ok"


def _log(rows: list[tuple], status: str) -> RunLog:
    cols = (
        [np.array([r[j] for r in rows], dtype=float) for j in range(8)]
        if rows
        else [np.zeros(0) for _ in range(8)]
    )
    return RunLog(cols[0], cols[1], cols[2], cols[3], cols[4], cols[5].astype(bool), cols[6],
                  cols[7], status, len(rows))  # fmt: skip


def run_ground_steps(
    params: SlipParams,
    ground_steps: Sequence[float],
    apex_height: float,
    speed: float,
    target_apex: float,
    target_speed: float | None = None,
    *,
    policy: Policy = running_deadbeat,
    noise: tuple[float, float] = (0.0, 0.0),
    rng: np.random.Generator | None = None,
) -> RunLog:
    """Run the SLIP over a sequence of ground steps with a deadbeat policy (known terrain).

    Hop ``i`` lands on ground ``ground_steps[i]`` higher than the one it took off from. The
    policy sees the apex height and speed plus Gaussian noise of standard deviation
    ``noise = (sigma_height m, sigma_speed m/s)`` drawn from ``rng``; the true state is advanced
    on the accurate map. Stops at the first failed hop.
    """
    steps = [check_real(f"ground_steps[{i}]", s) for i, s in enumerate(ground_steps)]
    s_y = check_real("noise[0]", noise[0], lo=0.0)
    s_v = check_real("noise[1]", noise[1], lo=0.0)
    if (s_y > 0 or s_v > 0) and rng is None:
        raise InputError("rng must be given (a seeded numpy Generator) when noise is non-zero.")
    y, v = check_real("apex_height", apex_height), check_real("speed", speed, lo=0.0)
    ground, x = 0.0, 0.0
    rows: list[tuple] = []
    for h in steps:
        ye, ve = y, v
        if s_y > 0 or s_v > 0:
            ye = y + s_y * rng.standard_normal()
            ve = max(v + s_v * rng.standard_normal(), 0.0)
        dec = policy(params, ye, ve, h, target_apex, target_speed)
        alpha = min(max(dec.alpha, 1e-6), math.pi / 2 - 1e-6)
        d = min(max(dec.rest_length_change, -0.99 * params.rest_length), params.rest_length)
        r = apex_map(params, y, v, alpha, h, d)
        if not r.ok:
            return _log(rows, r.status)
        ground += h
        rows.append((r.apex_height, r.speed, ground, alpha, d, dec.feasible, x + r.next_apex_x,
                     x + r.foot_x))  # fmt: skip
        x += r.next_apex_x
        y, v = r.apex_height, r.speed
    return _log(rows, "ok")


# --------------------------------------------------------------------------- stairs, footholds


@dataclass(frozen=True)
class Staircase:
    """A minimal straight staircase (the terrain module has the full course description).

    Ground is 0 for ``x < start_x``; step ``i`` (1..count) spans
    ``[start_x + (i-1) tread, start_x + i tread)`` at height ``i * rise``; after the last step
    the ground stays at ``count * rise``. ``rise < 0`` gives stairs down. Units: m.
    """

    rise: float
    tread: float
    count: int
    start_x: float = 0.0

    def __post_init__(self) -> None:
        check_real("rise", self.rise)
        check_real("tread", self.tread, lo=0.0, lo_open=True)
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
            raise InputError(f"count must be an integer >= 1, got {self.count!r}.")
        check_real("start_x", self.start_x)

    def height(self, x):
        """Ground height at ``x`` (m, vectorised)."""
        xa = np.asarray(x, dtype=float)
        i = np.clip(np.floor((xa - self.start_x) / self.tread) + 1.0, 0.0, self.count)
        out = i * self.rise
        return float(out) if np.ndim(out) == 0 else out

    @property
    def nosings(self) -> np.ndarray:
        """x of every step edge (m)."""
        return self.start_x + self.tread * np.arange(self.count)


def _edge_distance(terrain, x: float, height: float, reach: float = 1.0, res: float = 1e-3):
    """Distance (m) from ``x`` to the nearest point where the ground leaves ``height``."""
    offs = np.arange(res, reach, res)
    for side in (1.0, -1.0):
        hs = np.asarray(terrain.height(x + side * offs), dtype=float)
        bad = np.nonzero(np.abs(hs - height) >= 1e-9)[0]
        dist = offs[bad[0]] if bad.size else reach
        if side > 0:
            d_fwd = dist
        else:
            d_back = dist
    return float(min(d_fwd, d_back))


def foot_path_clear(
    params: SlipParams,
    terrain,
    x_apex: float,
    y_apex: float,
    speed: float,
    alpha: float,
    touchdown_time: float,
    n: int = 40,
) -> bool:
    """True when the foot, held at ``alpha`` from the apex (absolute ``x_apex``, ``y_apex``, m)
    until touchdown, stays above the terrain (``terrain.height(x)``) before touching down."""
    t = np.linspace(0.0, touchdown_time, n)[:-1]
    fx = x_apex + speed * t + params.rest_length * math.cos(alpha)
    fy = y_apex - 0.5 * params.gravity * t * t - params.rest_length * math.sin(alpha)
    return bool(np.all(fy > np.asarray(terrain.height(fx), dtype=float) - 1e-9))


@dataclass(frozen=True)
class FootholdPlan:
    """The decision of :func:`choose_foothold` for one hop.

    Attributes:
        found: a decision meeting the margin exists. decision: the deadbeat decision.
        target_apex, target_speed: the targets chosen for the next apex (m, m/s).
        landing_height: absolute height of the tread landed on (m).
        foot_x: absolute foot contact x (m). edge_distance: distance to the nearest step edge.
    """

    found: bool
    decision: RunningDeadbeat | None
    target_apex: float
    target_speed: float
    landing_height: float
    foot_x: float
    edge_distance: float


def flat_windows(terrain, x_from: float, x_to: float, margin: float, res: float = 0.002):
    """Level stretches of ``terrain`` in ``[x_from, x_to]`` shrunk by ``margin`` at each edge:
    a list of ``(x_lo, x_hi, height)`` (m). Found by sampling ``terrain.height`` every ``res``."""
    pad = margin + 2.0 * res  # edges just outside the interval still count
    xs = np.arange(x_from - pad, x_to + pad + res, res)
    hs = np.asarray(terrain.height(xs), dtype=float)
    cut = np.nonzero(np.abs(np.diff(hs)) > 1e-9)[0]
    starts = np.concatenate(([0], cut + 1))
    ends = np.concatenate((cut, [xs.size - 1]))
    out = []
    for a, b in zip(starts, ends, strict=True):
        lo = max(xs[a] + (margin if a > 0 else 0.0), x_from)
        hi = min(xs[b] - (margin if b < xs.size - 1 else 0.0), x_to)
        if hi >= lo:
            out.append((float(lo), float(hi), float(hs[a])))
    return out


def alpha_for_foot(
    params: SlipParams, apex_height: float, speed: float, ground_height: float, foot_offset: float
) -> float:
    """Touchdown angle (rad) that puts the foot ``foot_offset`` (m) ahead of the apex on ground
    ``ground_height`` (m, relative). The offset ``v t_td(alpha) + l0 cos(alpha)`` falls strictly
    as alpha grows, so the angle is unique; NaN when the offset is out of reach."""  # fmt: skip
    g, L0 = params.gravity, params.rest_length
    rel = apex_height - ground_height
    if rel <= 0.0:
        return math.nan
    a_max = math.asin(min(rel / L0, 1.0)) - 1e-12

    def off(a):
        return speed * math.sqrt(max(2.0 * (rel - L0 * math.sin(a)) / g, 0.0)) + L0 * math.cos(a)

    a_min = 1e-6
    f_lo, f_hi = off(a_min) - foot_offset, off(a_max) - foot_offset
    if f_lo < 0.0 or f_hi > 0.0:
        return math.nan
    return brentq(lambda a: off(a) - foot_offset, a_min, a_max, xtol=1e-14, rtol=1e-15)


def _height_by_energy(params, y0, v0, alpha, h, target_apex, d_max):
    """Energy input (J) that gives the target apex at this touchdown angle; None if none does
    within a rest-length step of +-d_max."""
    base = apex_map(params, y0, v0, alpha, h)
    if not math.isfinite(base.bottom_length):
        return None
    lb, L0, k = base.bottom_length, params.rest_length, params.stiffness
    d_lo = max(-d_max, lb - L0)
    e_lo = 0.5 * k * ((L0 + d_lo - lb) ** 2 - (L0 - lb) ** 2) * (1.0 - 1e-12)
    e_hi = 0.5 * k * ((L0 + d_max - lb) ** 2 - (L0 - lb) ** 2)

    def f(e):
        r = apex_map_energy(params, y0, v0, alpha, h, e)
        return r.apex_height - target_apex if r.ok else math.nan

    es = np.linspace(e_lo, e_hi, 9)
    fs = [f(e) for e in es]
    for i in range(len(es) - 1):  # the apex grows with the energy: first sign change
        if math.isfinite(fs[i]) and math.isfinite(fs[i + 1]) and fs[i] * fs[i + 1] <= 0.0:
            return brentq(f, es[i], es[i + 1], xtol=1e-9, rtol=1e-15)
    return None


def choose_foothold(
    params: SlipParams,
    terrain,
    x_apex: float,
    ground_here: float,
    apex_height: float,
    speed: float,
    target_apex: float,
    target_speed: float,
    *,
    margin: float = 0.05,
    reach: float = 4.0,
    resolution: float = 0.02,
    max_rest_length_change: float = 0.3,
    apex_over_terrain: bool = True,
    level_change_weight: float = 0.5,
    min_leg_fraction: float = 0.6,
    lookahead: bool = True,
    max_tries: int = 8,
) -> FootholdPlan:
    """Place the foot on level ground at least ``margin`` from every edge, holding the apex
    height and trading speed for step length (Hodgins & Raibert-style).

    The foot position fixes the touchdown angle (:func:`alpha_for_foot`) and the stance energy
    then sets the next apex height to ``target_apex``; the next speed is what that leaves.
    Candidate foot positions every ``resolution`` over the level stretches within ``reach``
    ahead (shrunk by ``margin``) are ranked by ``|next speed - target_speed|``, so where the
    unconstrained deadbeat foothold is clear of the edges it is (nearly) the choice, and
    elsewhere the speed changes just enough to step onto a tread. A candidate also needs the
    foot's path from the apex to clear the terrain. With ``lookahead`` the best candidate from
    whose next apex another acceptable foothold exists is taken (up to ``max_tries``).
    With ``apex_over_terrain`` the apex target is kept above the ground *under the next apex*
    (on stairs up the apex lies over higher treads than the one landed on; holding it only
    above the landing tread runs out of height within a few hops). ``level_change_weight``
    (m/s per m) prefers small drops and climbs per hop among equally good speeds. Landings
    that compress the leg below ``min_leg_fraction * l0`` are refused (a real leg bottoms
    out; the template alone would absorb metre-high drops).

    Args:
        terrain: any object with a vectorised ``height(x)`` (m).
        x_apex: absolute apex x (m). ground_here: height of the ground under the apex (m).
        apex_height: apex above ``ground_here`` (m). speed: apex speed (m/s).
        target_apex, target_speed: wanted next apex height (above its ground) and speed.
        max_rest_length_change: actuator limit on the rest-length step (m).
    """
    margin = check_real("margin", margin, lo=0.0)
    resolution = check_real("resolution", resolution, lo=0.0, lo_open=True)
    y0, v0 = apex_height, speed
    g, L0 = params.gravity, params.rest_length
    min_leg = check_real("min_leg_fraction", min_leg_fraction, lo=0.0, hi=1.0, hi_open=True) * L0

    def evaluate(x: float, lvl: float):
        h = lvl - ground_here
        a = alpha_for_foot(params, y0, v0, h, x - x_apex)
        if not math.isfinite(a):
            return None
        t_td = math.sqrt(max(2.0 * (y0 - h - L0 * math.sin(a)) / g, 0.0))
        if not foot_path_clear(params, terrain, x_apex, ground_here + y0, v0, a, t_td):
            return None
        y_goal = target_apex
        if apex_over_terrain:  # aim above the ground under the next apex, not the tread
            r0 = apex_map(params, y0, v0, a, h)
            if r0.ok:
                under = float(terrain.height(x_apex + r0.next_apex_x))
                y_goal = target_apex + max(under - lvl, 0.0)
        e = _height_by_energy(params, y0, v0, a, h, y_goal, max_rest_length_change)
        if e is None:
            return None
        r = apex_map_energy(params, y0, v0, a, h, e)
        if not r.ok or r.bottom_length < min_leg:
            return None
        dist = _edge_distance(terrain, x, lvl)
        dec = RunningDeadbeat(a, r.rest_length_change, r.energy_input, r.apex_height, r.speed,
                              True, "ok", r.foot_x, r.touchdown_time)  # fmt: skip
        plan = FootholdPlan(True, dec, y_goal, r.speed, lvl, x, dist)
        cost = abs(r.speed - target_speed) + level_change_weight * abs(h)
        return (cost, -dist, plan, r)

    cands = []
    for lo, hi, lvl in flat_windows(terrain, x_apex, x_apex + reach, margin):
        n = max(int(math.ceil((hi - lo) / resolution)) + 1, 1)
        xs = np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
        row = [evaluate(float(x), lvl) for x in xs]
        ok = [c for c in row if c is not None]
        if not ok:
            continue
        cands.extend(ok)
        # Refine the window's best sample: the foot position where the next speed equals the
        # target, between the best sample and a neighbour on the other side of it.
        i = min((k for k in range(n) if row[k] is not None), key=lambda k: row[k][0])
        for j in (i - 1, i + 1):
            if not (0 <= j < n) or row[j] is None:
                continue
            s_i = row[i][2].target_speed - target_speed
            s_j = row[j][2].target_speed - target_speed
            if s_i * s_j >= 0.0:
                continue

            def speed_err(x, lvl=lvl):
                c = evaluate(x, lvl)
                return math.nan if c is None else c[2].target_speed - target_speed

            try:
                x_star = brentq(speed_err, float(xs[min(i, j)]), float(xs[max(i, j)]),
                                xtol=1e-6)  # fmt: skip
            except ValueError:
                continue
            c = evaluate(x_star, lvl)
            if c is not None:
                cands.append(c)
            break
    if not cands:
        return FootholdPlan(False, None, target_apex, target_speed, math.nan, math.nan, math.nan)
    cands.sort(key=lambda c: (c[0], c[1]))
    if not lookahead:
        return cands[0][2]
    # Lookahead tries the best candidate of each level stretch first (neighbours 2 cm apart
    # mostly share their fate), then the rest.
    seen, order = set(), []
    for c in cands:
        if c[2].landing_height not in seen:
            seen.add(c[2].landing_height)
            order.append(c)
    order += [c for c in cands if c not in order]
    for _, _, plan, r in order[:max_tries]:
        nxt = choose_foothold(
            params,
            terrain,
            x_apex + r.next_apex_x,
            plan.landing_height,
            r.apex_height,
            r.speed,
            target_apex,
            target_speed,
            margin=margin,
            reach=reach,
            resolution=resolution,
            max_rest_length_change=max_rest_length_change,
            apex_over_terrain=apex_over_terrain,
            level_change_weight=level_change_weight,
            min_leg_fraction=min_leg_fraction,
            lookahead=False,
        )
        if nxt.found:
            return plan
    return cands[0][2]


def run_course(
    params: SlipParams,
    terrain,
    x0: float,
    apex_height: float,
    speed: float,
    target_apex: float,
    target_speed: float,
    *,
    x_end: float,
    max_hops: int = 200,
    **foothold_kwargs,
) -> tuple[RunLog, list[FootholdPlan]]:
    """Run over known terrain from an apex at ``x0`` (ground there from ``terrain``) to
    ``x_end``, choosing footholds with :func:`choose_foothold` every hop. Stops early (status
    "no_foothold") when no candidate meets the margin."""
    x, y, v = float(x0), float(apex_height), float(speed)
    ground = float(terrain.height(x))
    rows: list[tuple] = []
    plans: list[FootholdPlan] = []
    for _ in range(max_hops):
        if x >= x_end:
            break
        plan = choose_foothold(params, terrain, x, ground, y, v, target_apex, target_speed,
                               **foothold_kwargs)  # fmt: skip
        if not plan.found:
            return _log(rows, "no_foothold"), plans
        dec = plan.decision
        h = plan.landing_height - ground
        r = apex_map(params, y, v, dec.alpha, h, dec.rest_length_change)
        if not r.ok:
            return _log(rows, r.status), plans
        plans.append(plan)
        ground = plan.landing_height
        rows.append((r.apex_height, r.speed, ground, dec.alpha, dec.rest_length_change, True,
                     x + r.next_apex_x, x + r.foot_x))  # fmt: skip
        x += r.next_apex_x
        y, v = r.apex_height, r.speed
    return _log(rows, "ok"), plans


# --------------------------------------------------------------------------- blind running


@dataclass(frozen=True)
class AngleSchedule:
    """Touchdown angle as a function of time since apex (piecewise linear, held at the ends).

    Attributes:
        t: node times after the apex (s, increasing). alpha: angles at the nodes (rad).
    """

    t: np.ndarray
    alpha: np.ndarray

    def __call__(self, t):
        """Angle (rad) at time ``t`` (s) after apex."""
        return np.interp(t, self.t, self.alpha)


def retraction_schedule(
    alpha_nominal: float, t_nominal: float, rate: float, horizon: float = 2.0
) -> AngleSchedule:
    """Swing-leg retraction: ``alpha(t) = alpha_nominal + rate (t - t_nominal)`` (rate in rad/s,
    positive = the leg rotates backwards, steepening), clipped to (1 deg, 89 deg)."""
    lo, hi = math.radians(1.0), math.radians(89.0)
    knots = [0.0, horizon]
    if rate != 0.0:  # knots where the clip engages keep the ramp exactly linear
        knots += [t_nominal + (lim - alpha_nominal) / rate for lim in (lo, hi)]
    t = np.unique(np.clip(np.array(knots), 0.0, horizon))
    a = np.clip(alpha_nominal + rate * (t - t_nominal), lo, hi)
    return AngleSchedule(t, a)


def time_based_schedule(
    params: SlipParams,
    apex_height: float,
    speed: float,
    target_apex: float,
    target_speed: float | None = None,
    *,
    ground_range: tuple[float, float] = (-0.6, 0.45),
    nodes: int = 43,
    best_effort: bool = True,
) -> AngleSchedule:
    """Time-based deadbeat touchdown angle (after Wu & Geyer 2013) for unknown ground.

    For each hypothetical landing height ``h`` in ``ground_range`` (m, relative to the takeoff
    ground) the exact deadbeat angle ``alpha_h`` and its touchdown time ``t_h`` are computed from
    the apex state; sweeping the leg through ``alpha(t_h) = alpha_h`` makes the leg touch down
    with the deadbeat angle of whatever ground it meets, without knowing the height. With
    ``target_speed`` the angles assume that the stance adds the energy for the actual ground
    (known at touchdown from the leg's geometry); see :func:`blind_hop`. Heights where the
    target is out of reach use the closest-reaching angle when ``best_effort`` (they still
    give a valid step, which is what survival needs); heights with no valid step, or whose
    touchdown time is not monotone in ``h``, are left out.
    """
    hs = np.linspace(ground_range[1], ground_range[0], nodes)  # high ground first = early
    ts, als = [], []
    for h in hs:
        dec = running_deadbeat(params, apex_height, speed, float(h), target_apex, target_speed)
        usable = dec.feasible or (best_effort and math.isfinite(dec.predicted_apex))
        if not usable or not math.isfinite(dec.touchdown_time):
            continue
        if ts and dec.touchdown_time <= ts[-1]:
            continue
        ts.append(dec.touchdown_time)
        als.append(dec.alpha)
    if not ts:
        raise InputError("no feasible deadbeat for any ground height in ground_range.")
    if len(ts) == 1:
        ts.append(ts[0] + 1.0)
        als.append(als[0])
    return AngleSchedule(np.array(ts), np.array(als))


def touchdown_under_schedule(
    params: SlipParams, apex_height: float, schedule: AngleSchedule, ground_height: float
) -> tuple[float, float]:
    """First time (s after apex) and angle (rad) at which the foot, moved by ``schedule``,
    meets ground ``ground_height`` (m, relative to the takeoff ground). NaN when the foot is
    already below that ground at the apex (a stumble) or never reaches it."""
    g, L0 = params.gravity, params.rest_length
    y0, h = apex_height, ground_height

    def c(t):
        return y0 - 0.5 * g * t * t - L0 * np.sin(schedule(t)) - h

    if c(0.0) < 0.0:
        return math.nan, math.nan
    t_max = math.sqrt(2.0 * max(y0 - h, 0.0) / g) + 1e-9
    ts = np.linspace(0.0, t_max, 801)
    cs = c(ts)
    idx = np.nonzero(cs <= 0.0)[0]
    if idx.size == 0:
        return math.nan, math.nan
    k = int(idx[0])
    if k == 0:
        return 0.0, float(schedule(0.0))
    t_star = brentq(c, ts[k - 1], ts[k], xtol=1e-14, rtol=1e-15)
    return float(t_star), float(schedule(t_star))


@dataclass(frozen=True)
class BlindHop:
    """One hop of blind running: the touchdown the schedule produced and the step result."""

    alpha: float
    touchdown_time: float
    result: object  # ApexResult


def blind_hop(
    params: SlipParams,
    apex_height: float,
    speed: float,
    ground_height: float,
    schedule: AngleSchedule,
    *,
    energy_target: tuple[float, float] | None = None,
    max_rest_length_change: float | None = None,
) -> BlindHop:
    """Advance one hop over ground ``ground_height`` (unknown to the flight controller).

    The touchdown angle is wherever ``schedule`` has the leg when the foot meets the ground.
    With ``energy_target = (apex, speed)`` the stance adds the energy that gives this target on
    the ground actually met (its height is known once the foot is down), with the rest-length
    step limited to ``+- max_rest_length_change`` (m) if given.
    """
    t_td, a = touchdown_under_schedule(params, apex_height, schedule, ground_height)
    if not math.isfinite(t_td):
        nan = math.nan
        return BlindHop(nan, nan, ApexResult(nan, nan, "no_touchdown", 0.0, 0.0, 0.0, nan, nan))
    a = min(max(a, 1e-6), math.pi / 2 - 1e-6)
    if energy_target is None:
        return BlindHop(a, t_td, apex_map(params, apex_height, speed, a, ground_height))
    e = required_energy_input(params, apex_height, speed, ground_height, *energy_target)
    r = apex_map_energy(params, apex_height, speed, a, ground_height, e)
    if max_rest_length_change is not None and abs(r.rest_length_change) > max_rest_length_change:
        d = math.copysign(max_rest_length_change, r.rest_length_change)
        r = apex_map(params, apex_height, speed, a, ground_height, d)
    return BlindHop(a, t_td, r)


def blind_run(
    params: SlipParams,
    ground_steps: Sequence[float],
    apex_height: float,
    speed: float,
    schedule_for,
    *,
    energy_target: tuple[float, float] | None = None,
    max_rest_length_change: float | None = None,
    min_leg_length: float = 0.0,
) -> RunLog:
    """Blind running over ground steps: ``schedule_for(apex_height, speed) -> AngleSchedule``
    is asked at every apex (it may ignore the state); the ground heights are never shown to it.
    A hop whose leg compresses below ``min_leg_length`` (m) ends the run with status
    "overcompressed" (a real leg bottoms out long before the template's mass hits the ground).
    """
    y, v = float(apex_height), float(speed)
    ground, x = 0.0, 0.0
    rows: list[tuple] = []
    for h in ground_steps:
        hop = blind_hop(params, y, v, float(h), schedule_for(y, v), energy_target=energy_target,
                        max_rest_length_change=max_rest_length_change)  # fmt: skip
        r = hop.result
        if not r.ok:
            return _log(rows, r.status)
        if r.bottom_length < min_leg_length:
            return _log(rows, "overcompressed")
        ground += h
        rows.append((r.apex_height, r.speed, ground, hop.alpha, r.rest_length_change, True,
                     x + r.next_apex_x, x + r.foot_x))  # fmt: skip
        x += r.next_apex_x
        y, v = r.apex_height, r.speed
    return _log(rows, "ok")


def largest_survived_step(
    survives: Callable[[float], bool],
    direction: float,
    step: float = 0.01,
    limit: float = 1.5,
    coarse: float | None = None,
) -> float:
    """Largest ``|h|`` (m) in the given direction (+1 up, -1 down) such that every step from
    ``step`` up to it (in increments of ``step``) is survived; 0 if the first one fails.

    With ``coarse`` (a multiple of ``step``) the scan first walks in ``coarse`` increments and
    then fills in the last coarse interval at ``step`` resolution (cheaper; assumes no
    isolated failures between coarse points)."""

    def scan(start: float, inc: float, stop: float) -> tuple[float, bool]:
        best = start
        n = int(round((stop - start) / inc))
        for i in range(1, n + 1):
            h = start + i * inc
            if not survives(direction * h):
                return best, True
            best = h
        return best, False

    if coarse is None or coarse <= step:
        return round(scan(0.0, step, limit)[0], 12)
    best, failed = scan(0.0, coarse, limit)
    if not failed:
        return round(best, 12)
    return round(scan(best, step, min(best + coarse, limit))[0], 12)
