"""Spring-loaded inverted pendulum (SLIP) runner/hopper: the apex-to-apex map.

Model (seed section 2.1, eqs. 1-4): a point mass ``m`` on a massless linear spring leg
(stiffness ``k``, rest length ``l0``). Stance: the foot is pinned on the ground, the spring
pushes along the leg,

    x'' = (k/m) (L/r - 1) X,   y'' = (k/m) (L/r - 1) Y - g,

with ``(X, Y)`` the mass relative to the foot and ``r = |(X, Y)|``. Flight: ballistic,
``x'' = 0, y'' = -g``. All quantities in SI units (m, s, kg, N/m, J); angles in radians.

Conventions:

* ``alpha`` is the touchdown angle measured from the horizontal, the foot *ahead* of the mass
  (running forward, +x). The leg is held at ``alpha`` and length ``l0`` from the apex on; the
  foot touches down when the mass descends to ``ground_height + l0 sin(alpha)``.
* ``apex_height`` is measured above the ground the robot took off from (the *current* ground);
  ``ground_height`` is the landing ground minus the current ground (stairs: > 0 up, < 0 down).
  The returned apex height is measured above the *landing* ground.
* Energy input (series-elastic actuator): at maximum compression (radial velocity zero, leg
  length ``l_b``) the spring's rest length steps from ``l0`` to ``l0 + d``
  (``d = rest_length_change``); liftoff happens when the leg reaches ``l0 + d``; in flight the
  leg returns to ``l0``. The energy added is ``k((l0 + d - l_b)^2 - (l0 - l_b)^2) / 2``. The
  foot cannot pull on the ground, so ``l0 + d`` is clipped to at least ``l_b`` (then the leg
  leaves the ground at the bottom and all the spring energy ``k (l0 - l_b)^2 / 2`` is lost).

Failures are values in :attr:`ApexResult.status`, never exceptions: ``"fell"`` (the mass, i.e.
the hip, at or below the ground), ``"backwards"`` (forward speed became negative in stance),
``"no_takeoff"`` (the leg never returned to its rest length, or left the ground moving down),
``"no_touchdown"`` (the apex is too low for the foot, held at ``alpha``, to clear the landing
ground). Only malformed input (NaN, alpha outside (0, pi/2), non-positive parameters, negative
speed) raises :class:`~leg_sim.validation.InputError`.

Integrator: flight is the exact parabola (touchdown time in closed form); stance is a
numba-jitted classical RK4 with a step ``dt = 1 / (STEPS_PER_RADIAN * omega)`` (omega =
sqrt(k/m)) and event location (bottom: radial velocity 0; liftoff: length = rest length) by
Illinois root finding on the RK4 sub-step, so the event times are accurate to the integrator's
own ~1e-11 error. :mod:`leg_sim.templates.slip_batch` advances thousands of configurations at
once with a cheaper fixed-step scheme.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from leg_sim.validation import InputError, check_positive, check_real

# Status codes shared with the batched integrator (index into STATUS_NAMES).
OK, FELL, BACKWARDS, NO_TAKEOFF, NO_TOUCHDOWN = 0, 1, 2, 3, 4
STATUS_NAMES = ("ok", "fell", "backwards", "no_takeoff", "no_touchdown")

#: RK4 steps per radian of the spring's natural motion (dt = 1 / (STEPS_PER_RADIAN * omega)).
#: 300 gives dt ~ 2.1e-4 s for the default leg; apex-map errors ~1e-12 m (vs DOP853 at 1e-13).
STEPS_PER_RADIAN = 300.0
#: Largest |apex_height|, |ground_height| (m) and speed (m/s) the map accepts.
MAX_HEIGHT = 1e4
MAX_SPEED = 1e3
#: Stance longer than this many natural half-periods (pi / omega) counts as "no_takeoff".
MAX_STANCE_HALF_PERIODS = 20.0


@dataclass(frozen=True)
class SlipParams:
    """Physical parameters of the SLIP template.

    Attributes:
        mass: point mass m (kg).
        stiffness: leg spring stiffness k (N/m).
        rest_length: leg rest length l0 (m).
        gravity: gravitational acceleration g (m/s^2).
    """

    mass: float = 80.0
    stiffness: float = 20000.0
    rest_length: float = 1.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name in ("mass", "stiffness", "rest_length", "gravity"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))

    @property
    def omega(self) -> float:
        """Natural angular frequency sqrt(k/m) of the spring-mass (rad/s)."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def accurate_dt(self) -> float:
        """Stance RK4 step of the accurate integrator (s)."""
        return 1.0 / (STEPS_PER_RADIAN * self.omega)

    def energy(self, height: float, speed: float) -> float:
        """Mechanical energy m g height + m speed^2 / 2 of a flight state (J)."""
        return self.mass * (self.gravity * height + 0.5 * speed * speed)

    def speed_at(self, energy: float, height: float) -> float:
        """Forward speed at apex of the given energy and apex height (m/s; NaN if E too low)."""
        v2 = 2.0 * (energy / self.mass - self.gravity * height)
        return math.sqrt(v2) if v2 >= 0.0 else float("nan")


@dataclass(frozen=True)
class ApexResult:
    """One apex-to-apex step of the SLIP (see :func:`apex_map`).

    Attributes:
        apex_height: next apex height above the landing ground (m); NaN unless status "ok".
        speed: forward speed at the next apex (m/s); NaN unless "ok".
        status: "ok", "fell", "backwards", "no_takeoff" or "no_touchdown".
        stance_time: touchdown to liftoff (s).
        flight_time: apex to touchdown plus liftoff to next apex (s).
        energy_input: mechanical energy added in stance (J; negative = removed).
        touchdown_x: mass horizontal position at touchdown, relative to the apex (m).
        liftoff_x: mass horizontal position at liftoff, relative to the apex (m).
        foot_x: foot contact point, relative to the apex (m).
        next_apex_x: next apex, relative to this apex (m).
        touchdown_time: apex to touchdown (s).
        bottom_time: touchdown to maximum compression (s).
        bottom_length: leg length at maximum compression l_b (m).
        rest_length_change: rest-length step actually applied, after clipping (m).
        liftoff_vx, liftoff_vy: mass velocity at liftoff (m/s).
    """

    apex_height: float
    speed: float
    status: str
    stance_time: float
    flight_time: float
    energy_input: float
    touchdown_x: float
    liftoff_x: float
    foot_x: float = float("nan")
    next_apex_x: float = float("nan")
    touchdown_time: float = float("nan")
    bottom_time: float = float("nan")
    bottom_length: float = float("nan")
    rest_length_change: float = 0.0
    liftoff_vx: float = float("nan")
    liftoff_vy: float = float("nan")

    @property
    def ok(self) -> bool:
        """True when the step reached the next apex."""
        return self.status == "ok"


# --------------------------------------------------------------------------- numba kernels


@njit(cache=True, inline="always")
def _deriv(X, Y, U, V, L, w2, g):
    r = math.sqrt(X * X + Y * Y)
    a = w2 * (L / r - 1.0)
    return U, V, a * X, a * Y - g


@njit(cache=True)
def rk4_step(X, Y, U, V, h, L, w2, g):
    """One classical RK4 step of the stance equations (relative to the foot)."""
    k1x, k1y, k1u, k1v = _deriv(X, Y, U, V, L, w2, g)
    hh = 0.5 * h
    k2x, k2y, k2u, k2v = _deriv(X + hh * k1x, Y + hh * k1y, U + hh * k1u, V + hh * k1v, L, w2, g)
    k3x, k3y, k3u, k3v = _deriv(X + hh * k2x, Y + hh * k2y, U + hh * k2u, V + hh * k2v, L, w2, g)
    k4x, k4y, k4u, k4v = _deriv(X + h * k3x, Y + h * k3y, U + h * k3u, V + h * k3v, L, w2, g)
    s = h / 6.0
    return (
        X + s * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        Y + s * (k1y + 2.0 * k2y + 2.0 * k3y + k4y),
        U + s * (k1u + 2.0 * k2u + 2.0 * k3u + k4u),
        V + s * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )


@njit(cache=True, inline="always")
def _event(kind, X, Y, U, V, L):
    # kind 0: radial velocity (times r), crosses 0 upward at the bottom.
    # kind 1: leg length minus rest length, crosses 0 upward at liftoff.
    if kind == 0:
        return X * U + Y * V
    return math.sqrt(X * X + Y * Y) - L


@njit(cache=True)
def _locate(kind, X, Y, U, V, dt, L, w2, g, f0, f1):
    """Illinois root finding of the event on the RK4 sub-step h in [0, dt]."""
    a, b = 0.0, dt
    fa, fb = f0, f1
    side = 0
    h = b
    for _ in range(80):
        h = (a * fb - b * fa) / (fb - fa)
        x, y, u, v = rk4_step(X, Y, U, V, h, L, w2, g)
        fh = _event(kind, x, y, u, v, L)
        if fh == 0.0 or (b - a) < 1e-15:
            break
        if (fh < 0.0) == (fa < 0.0):
            a, fa = h, fh
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = h, fh
            if side == 1:
                fa *= 0.5
            side = 1
        if abs(fh) < 1e-15:
            break
    return h


@njit(cache=True)
def rest_length_step(l_b, L0, d, energy_mode, dE, k):
    """Rest-length step (m) applied at maximum compression (leg length ``l_b``, m).

    ``energy_mode``: the step that adds ``dE`` J; otherwise ``d`` as given. Clipped so
    the new rest length is at least ``l_b``: the foot cannot pull on the ground.
    """
    if energy_mode:
        c0 = L0 - l_b
        disc = c0 * c0 + 2.0 * dE / k
        dd = l_b - L0 + math.sqrt(disc) if disc > 0.0 else l_b - L0
    else:
        dd = d
    return l_b - L0 if L0 + dd < l_b else dd


@njit(cache=True)
def _stance_to_event(kind, X, Y, U, V, t, L, w2, g, dt, tmax):
    """RK4 steps of stance (rest length ``L``) from time ``t`` until event ``kind`` (see
    :func:`_event`) is located. Returns ``(status, X, Y, U, V, t, located)``: OK at the
    event, else the failure (and whether it came after the event was located)."""
    f0 = _event(kind, X, Y, U, V, L)
    while True:
        if t > tmax:
            return NO_TAKEOFF, X, Y, U, V, t, False
        x, y, u, v = rk4_step(X, Y, U, V, dt, L, w2, g)
        f1 = _event(kind, x, y, u, v, L)
        if f1 >= 0.0 and f0 < 0.0:
            h = _locate(kind, X, Y, U, V, dt, L, w2, g, f0, f1)
            X, Y, U, V = rk4_step(X, Y, U, V, h, L, w2, g)
            t += h
            break
        X, Y, U, V = x, y, u, v
        f0 = f1
        t += dt
        if Y <= 0.0:
            return FELL, X, Y, U, V, t, False
        if U < 0.0:
            return BACKWARDS, X, Y, U, V, t, False
    if Y <= 0.0:
        return FELL, X, Y, U, V, t, True
    if U < 0.0:
        return BACKWARDS, X, Y, U, V, t, True
    return OK, X, Y, U, V, t, True


@njit(cache=True)
def stance_compression(X, Y, U, V, L0, k, m, g, dt, tmax):
    """The first half of :func:`stance_accurate`: touchdown to maximum compression (the
    radial velocity's zero, located). The same steps for every energy input, so a search
    over the input runs it once (:func:`stance_decompression` continues from its end).

    Returns ``(status, X, Y, U, V, t, t_bottom)``: status OK at the bottom, else the
    failure (``t_bottom`` NaN unless the bottom was located before it).
    """
    st, X, Y, U, V, t, located = _stance_to_event(0, X, Y, U, V, 0.0, L0, k / m, g, dt, tmax)
    return st, X, Y, U, V, t, (t if located else math.nan)


@njit(cache=True)
def stance_decompression(X, Y, U, V, t, L0, d, energy_mode, dE, k, m, g, dt, tmax):
    """The second half of :func:`stance_accurate`, from the bottom state ``(X, Y, U, V)``
    at time ``t`` (s after touchdown): the rest-length step, then extension to liftoff.
    Returns :func:`stance_accurate`'s tuple."""
    t_bottom = t
    l_b = math.sqrt(X * X + Y * Y)
    c0 = L0 - l_b
    dd = rest_length_step(l_b, L0, d, energy_mode, dE, k)
    L = L0 + dd
    e_in = 0.5 * k * ((L - l_b) ** 2 - c0 * c0)
    if L <= l_b:  # leg leaves the ground at the bottom (all spring energy lost)
        st = NO_TAKEOFF if V <= 0.0 else OK
        return st, X, Y, U, V, t_bottom, t, l_b, dd, e_in
    st, X, Y, U, V, t, _ = _stance_to_event(1, X, Y, U, V, t, L, k / m, g, dt, tmax)
    if st == OK and V <= 0.0:
        st = NO_TAKEOFF
    return st, X, Y, U, V, t_bottom, t, l_b, dd, e_in


@njit(cache=True)
def stance_accurate(X, Y, U, V, L0, d, energy_mode, dE, k, m, g, dt, tmax):
    """Integrate one stance phase from touchdown to liftoff with accurate event location.

    ``(X, Y, U, V)``: mass position and velocity relative to the pinned foot at touchdown.
    ``energy_mode`` False: the rest length steps by ``d`` at the bottom; True: ``d`` is chosen
    at the bottom so that the energy added equals ``dE``.

    Returns ``(status, X, Y, U, V, t_bottom, t_stance, l_b, d_used, energy_added)``.
    """
    st, X, Y, U, V, t, t_bottom = stance_compression(X, Y, U, V, L0, k, m, g, dt, tmax)
    if st != OK:
        return st, X, Y, U, V, t_bottom, t, math.nan, 0.0, 0.0
    return stance_decompression(X, Y, U, V, t, L0, d, energy_mode, dE, k, m, g, dt, tmax)


@njit(cache=True)
def _no_hop(status):
    """The kernel's result tuple for a hop that never reaches stance."""
    nan = math.nan
    return (float(status), nan, nan, 0.0, 0.0, 0.0, nan, nan, nan, nan, nan, nan, nan, 0.0,
            nan, nan)  # fmt: skip


@njit(cache=True)
def apex_map_bottom(y0, v0, alpha, h, k, m, L0, g, dt, tmax):
    """The energy-independent first part of :func:`apex_map_kernel`: flight to touchdown and
    stance to maximum compression. Returns ``(code, t_td, x_td, x_foot, status, X, Y, U,
    V, t, t_bottom)`` (``code`` FELL or NO_TOUCHDOWN when there is no stance) for
    :func:`apex_map_from_bottom`, which finishes the step for a given input."""
    nan = math.nan
    if y0 <= 0.0:
        return FELL, nan, nan, nan, FELL, nan, nan, nan, nan, nan, nan
    y_td = h + L0 * math.sin(alpha)
    if y0 < y_td:
        return NO_TOUCHDOWN, nan, nan, nan, NO_TOUCHDOWN, nan, nan, nan, nan, nan, nan
    t_td = math.sqrt(2.0 * (y0 - y_td) / g)
    x_td = v0 * t_td
    xf = x_td + L0 * math.cos(alpha)
    X0 = -L0 * math.cos(alpha)
    Y0 = L0 * math.sin(alpha)
    st, X, Y, U, V, t, tb = stance_compression(X0, Y0, v0, -g * t_td, L0, k, m, g, dt, tmax)
    return OK, t_td, x_td, xf, st, X, Y, U, V, t, tb


@njit(cache=True)
def apex_map_from_bottom(bottom, d, energy_mode, dE, k, m, L0, g, dt, tmax):
    """:func:`apex_map_kernel`'s result from :func:`apex_map_bottom`'s, bit for bit."""
    nan = math.nan
    code, t_td, x_td, xf, st, X, Y, U, V, t, tb = bottom
    if code != OK:
        return _no_hop(code)
    if st != OK:
        ts, lb, du, ein = t, nan, 0.0, 0.0
    else:
        st, X, Y, U, V, tb, ts, lb, du, ein = stance_decompression(
            X, Y, U, V, t, L0, d, energy_mode, dE, k, m, g, dt, tmax
        )
    if st != OK:
        return (float(st), nan, nan, ts, t_td, ein, x_td, xf + X, xf, nan, t_td, tb, lb, du, U, V)
    y1 = Y + V * V / (2.0 * g)
    t_up = V / g
    return (
        0.0,
        y1,
        U,
        ts,
        t_td + t_up,
        ein,
        x_td,
        xf + X,
        xf,
        xf + X + U * t_up,
        t_td,
        tb,
        lb,
        du,
        U,
        V,
    )


@njit(cache=True)
def apex_map_kernel(y0, v0, alpha, h, d, energy_mode, dE, k, m, L0, g, dt, tmax):
    """Apex-to-apex step; returns a tuple of floats (status code first). See :func:`apex_map`."""
    bottom = apex_map_bottom(y0, v0, alpha, h, k, m, L0, g, dt, tmax)
    return apex_map_from_bottom(bottom, d, energy_mode, dE, k, m, L0, g, dt, tmax)


# --------------------------------------------------------------------------- public API


def _check_inputs(params, apex_height, speed, alpha, ground_height, rest_length_change):
    if not isinstance(params, SlipParams):
        raise InputError(f"params must be a SlipParams, got {type(params).__name__}.")
    # Bounds far beyond any hopper keep the kernels' arithmetic finite (a 1e308 m/s speed
    # never leaves the stance loop).
    y0 = check_real("apex_height", apex_height, lo=-MAX_HEIGHT, hi=MAX_HEIGHT)
    v0 = check_real("speed", speed, lo=0.0, hi=MAX_SPEED)
    a = check_real("alpha", alpha, lo=0.0, hi=math.pi / 2, lo_open=True, hi_open=True)
    h = check_real("ground_height", ground_height, lo=-MAX_HEIGHT, hi=MAX_HEIGHT)
    d = check_real(
        "rest_length_change",
        rest_length_change,
        lo=-params.rest_length,
        lo_open=True,
        hi=params.rest_length,
    )
    return y0, v0, a, h, d


def _tmax(params: SlipParams) -> float:
    return MAX_STANCE_HALF_PERIODS * math.pi / params.omega


def _result(out) -> ApexResult:
    st = int(out[0])
    return ApexResult(
        apex_height=float(out[1]),
        speed=float(out[2]),
        status=STATUS_NAMES[st],
        stance_time=float(out[3]),
        flight_time=float(out[4]),
        energy_input=float(out[5]),
        touchdown_x=float(out[6]),
        liftoff_x=float(out[7]),
        foot_x=float(out[8]),
        next_apex_x=float(out[9]),
        touchdown_time=float(out[10]),
        bottom_time=float(out[11]),
        bottom_length=float(out[12]),
        rest_length_change=float(out[13]),
        liftoff_vx=float(out[14]),
        liftoff_vy=float(out[15]),
    )


def apex_map(
    params: SlipParams,
    apex_height: float,
    speed: float,
    alpha: float,
    ground_height: float = 0.0,
    rest_length_change: float = 0.0,
) -> ApexResult:
    """Advance the SLIP from one apex to the next (accurate integrator).

    Args:
        params: the template's physical parameters.
        apex_height: apex height above the current (takeoff) ground (m).
        speed: forward speed at the apex (m/s, >= 0).
        alpha: touchdown angle from the horizontal, foot ahead (rad, in (0, pi/2)).
        ground_height: landing ground minus current ground (m).
        rest_length_change: rest-length step d at maximum compression (m, in (-l0, l0]).

    Returns:
        An :class:`ApexResult`; the next apex height is above the landing ground. Failures
        are reported in ``status``.
    """
    y0, v0, a, h, d = _check_inputs(
        params, apex_height, speed, alpha, ground_height, rest_length_change
    )
    p = params
    out = apex_map_kernel(
        y0,
        v0,
        a,
        h,
        d,
        False,
        0.0,
        p.stiffness,
        p.mass,
        p.rest_length,
        p.gravity,
        p.accurate_dt,
        _tmax(p),
    )
    return _result(out)


def apex_map_energy(
    params: SlipParams,
    apex_height: float,
    speed: float,
    alpha: float,
    ground_height: float = 0.0,
    energy_input: float = 0.0,
) -> ApexResult:
    """Like :func:`apex_map`, but the rest-length step is chosen at the bottom of stance so that
    the energy added equals ``energy_input`` (J).

    The leg length at the bottom depends only on the compression half of stance, so ``d``
    follows in closed form, ``d = l_b - l0 + sqrt((l0 - l_b)^2 + 2 E_in / k)``. When more energy
    is to be removed than the spring holds, ``d`` is clipped (the leg leaves at the bottom) and
    ``energy_input`` of the result says what was actually added. The applied ``d`` is in
    ``rest_length_change``; :func:`apex_map` with that ``d`` reproduces the step.
    """
    y0, v0, a, h, _ = _check_inputs(params, apex_height, speed, alpha, ground_height, 0.0)
    e = check_real("energy_input", energy_input)
    p = params
    out = apex_map_kernel(
        y0,
        v0,
        a,
        h,
        0.0,
        True,
        e,
        p.stiffness,
        p.mass,
        p.rest_length,
        p.gravity,
        p.accurate_dt,
        _tmax(p),
    )
    return _result(out)


def energy(params: SlipParams, apex_height: float, speed: float) -> float:
    """Mechanical energy (J) of a flight state at ``apex_height`` (m) moving at ``speed`` (m/s),
    with potential energy measured from the ground the height refers to."""
    return params.energy(apex_height, speed)


@dataclass(frozen=True)
class HopTrajectory:
    """Sampled trajectory of one apex-to-apex step (see :func:`hop_trajectory`).

    Arrays share one length: ``t`` (s, from the apex), ``x``, ``y`` (mass position, m, relative
    to the apex x and to the *current* ground), ``vx``, ``vy`` (m/s), ``phase`` (0 flight down,
    1 compression, 2 decompression, 3 flight up), ``foot_x``, ``foot_y`` (m; the foot at its
    flight posture in flight, the pinned contact point in stance), ``rest_length`` (m).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    phase: np.ndarray
    foot_x: np.ndarray
    foot_y: np.ndarray
    rest_length: np.ndarray
    result: ApexResult


def hop_trajectory(
    params: SlipParams,
    apex_height: float,
    speed: float,
    alpha: float,
    ground_height: float = 0.0,
    rest_length_change: float = 0.0,
    n_flight: int = 50,
) -> HopTrajectory:
    """Sample one apex-to-apex step for plots and checks (same model as :func:`apex_map`).

    Flight is sampled from the analytic parabola at ``n_flight`` points per flight half; stance
    at every accurate RK4 step. Raises InputError for malformed input; a failed step returns the
    samples up to the failure (``result.status`` says why).
    """
    y0, v0, a, h, d = _check_inputs(
        params, apex_height, speed, alpha, ground_height, rest_length_change
    )
    res = apex_map(params, y0, v0, a, h, d)
    p = params
    g, L0 = p.gravity, p.rest_length
    cols: list[list[float]] = [[] for _ in range(9)]

    def add(t, x, y, vx, vy, ph, fx, fy, rl):
        for c, val in zip(cols, (t, x, y, vx, vy, ph, fx, fy, rl), strict=True):
            c.append(val)

    if res.status == "no_touchdown" or y0 <= 0.0:
        return HopTrajectory(*(np.asarray(c, dtype=float) for c in cols), result=res)
    t_td = res.touchdown_time
    for t in np.linspace(0.0, t_td, n_flight):
        x, y = v0 * t, y0 - 0.5 * g * t * t
        add(t, x, y, v0, -g * t, 0, x + L0 * math.cos(a), y - L0 * math.sin(a), L0)
    xf = res.foot_x
    X, Y, U, V = -L0 * math.cos(a), L0 * math.sin(a), v0, -g * t_td
    L = L0
    t = t_td
    dt = p.accurate_dt
    w2 = p.stiffness / p.mass
    tb = res.bottom_time if math.isfinite(res.bottom_time) else math.inf
    t_end = t_td + res.stance_time
    while t < t_end - 1e-15:
        in_comp = t < t_td + tb - 1e-15
        t_stop = t_td + tb if in_comp else t_end
        step = min(dt, t_stop - t)
        X, Y, U, V = rk4_step(X, Y, U, V, step, L, w2, g)
        t += step
        add(t, xf + X, h + Y, U, V, 1 if in_comp else 2, xf, h, L)
        if in_comp and t >= t_td + tb - 1e-15:
            L = L0 + res.rest_length_change
    if res.ok:
        t_up = res.liftoff_vy / g
        xl, yl = res.liftoff_x, h + Y
        for s in np.linspace(0.0, t_up, n_flight)[1:]:
            add(
                t_end + s,
                xl + U * s,
                yl + V * s - 0.5 * g * s * s,
                U,
                V - g * s,
                3,
                math.nan,
                math.nan,
                L0,
            )
    return HopTrajectory(*(np.asarray(c, dtype=float) for c in cols), result=res)
