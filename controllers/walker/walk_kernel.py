"""The walking controller's control period as one compiled kernel (:func:`walk_core`):
:meth:`controllers.walker.controller.WalkController.act` between its phase events (a
liftoff, a VLO, a touchdown, which stay in Python), ~40 us of Python a control call.

It does what the Python does, in the same order and with the same arithmetic: both
soles' offsets (:func:`controllers.walker.kinematics.sole_offset`), the phase events'
tests (:meth:`WalkController._advance_phases`; a period with one returns -1 and writes
nothing), each swing leg's command (:meth:`SwingLegs._swing`, the path through
:func:`controllers.walker.swing_path.swing_command`), each stance leg's
(:meth:`WalkController._stance`) and every nut's (:meth:`WalkController._thrust_command`
with :meth:`controllers.walker.climb.VirtualGround.offset` and ``line``). Three Python
operations are written out as CPython computes them, which a compiled ``math`` call does
not: ``min``/``max`` (:func:`_py_min`/:func:`_py_max`: argument order on ties, signed
zeros, NaN), ``math.hypot`` (:func:`py_hypot`: CPython's own correctly rounded norm, not
the C library's ``hypot``, which differs in ~0.5 % of leg-sized inputs) and ``x ** 2``
(the C library's ``pow``, :func:`py_square`, which differs from ``x * x`` in ~1 of 1000;
LLVM folds a constant exponent into a product, so the exponent is read at run time).
``tests/test_walk_core.py`` checks them, and the kernel against the Python controller,
to the bit. The state and parameter layouts are :mod:`controllers.walker.walk_core`'s.

Units: s, m, rad, N, N m (the command's).
"""

from __future__ import annotations

import math

from numba import njit

from controllers.walker.swing_path import _min_jerk, _py_max, _py_min, swing_command

#: Phase codes: :data:`controllers.walker.swing_path.PHASES` (0-2), then stance.
STANCE = 3
#: Per-leg state slots (``slot + leg``).
PH, PAST, PUSH, LIFT_T, LIFT_A, FOOT_X, FOOT_D, STAIR = 0, 2, 4, 6, 8, 10, 12, 14
RISER, HAS_RISER, CROSSED, FOOT_H, BRAKE_I, TOUCH_T = 16, 18, 20, 22, 24, 26
LIFT_T0, LIFT_S0, LAST_OFF = 28, 30, 32
#: Scalar state slots: VLO energy (J), energy goal (J), the coming landing's brake (m),
#: whether a map is known, the swing's final sole-line angle (rad) and landing offset (m),
#: the ground's nut limits (m) and times (s).
VLO_E, GOAL, G_BRAKE, TERRAIN, FINAL, LAND_OFF = 34, 35, 36, 37, 38, 39
LIMIT, RAISE, RETRACT, BRAKE_T = 40, 41, 42, 43
N_STATE = 44
#: Parameter slots: the gait's, the geometry's, the controller's constants.
P_PKP, P_PKD, P_SHARE, P_LOAD, P_HKP, P_HKD, P_KKP, P_KKD = 0, 1, 2, 3, 4, 5, 6, 7
P_ROTOR, P_SWT, P_KR, P_KF, P_SKR, P_SKF, P_MARGIN = 8, 9, 10, 11, 12, 13, 14
P_TB, P_TG, P_TMAX, P_TRAMP = 15, 16, 17, 18
P_THIGH, P_SHANK, P_HIN, P_KIN, P_K1, P_FOLD, P_SFOLD = 19, 20, 21, 22, 23, 24, 25
P_SKNEE, P_SKP, P_SKD, P_H, P_HLIM, P_TWO = 26, 27, 28, 29, 30, 31
N_PARAMS = 32
#: Command rows (the block behind a JointCommand's arrays) and drive slots per leg.
FORCE, TARGET, VELOCITY, KP, KD = 0, 1, 2, 3, 4
HIP, KNEE, THRUST = 0, 1, 2
#: :func:`walk_core`'s code: leg 0's phase + 4 x leg 1's, plus this when a swing's sole
#: passed its riser (the state's ``CROSSED`` changed).
CROSSED_FLAG = 16
#: Veltkamp-Dekker's split constant, 2^27 + 1 (CPython's ``vector_norm``).
_T27 = 134217729.0


@njit(cache=True)
def py_hypot(x, y):  # pragma: no cover - compiled
    """``math.hypot(x, y)`` as CPython 3.11 computes it (``Modules/mathmodule.c``,
    ``vector_norm``: lossless scaling, Veltkamp-Dekker squares, compensated sums and a
    differential correction of the square root)."""
    x, y = abs(x), abs(y)
    found_nan = x != x or y != y
    big = 0.0
    if x > big:
        big = x
    if y > big:
        big = y
    if math.isinf(big):
        return big
    if found_nan:
        return math.nan
    if big == 0.0:
        return big
    _, max_e = math.frexp(big)
    if max_e < -1023:  # subnormal: divide by the largest instead of scaling
        csum, frac1 = 1.0, 0.0
        for v in (x / big, y / big):
            v = v * v
            old = csum
            csum += v
            frac1 += (old - csum) + v
        return big * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    for v in (x * scale, y * scale):
        t = v * _T27
        hi = t - (t - v)
        lo = v - hi
        v = hi * hi
        old = csum
        csum += v
        frac1 += (old - csum) + v
        v = 2.0 * hi * lo
        old = csum
        csum += v
        frac2 += (old - csum) + v
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _T27
    hi = t - (t - h)
    lo = h - hi
    v = -hi * hi
    old = csum
    csum += v
    frac1 += (old - csum) + v
    v = -2.0 * hi * lo
    old = csum
    csum += v
    frac2 += (old - csum) + v
    v = -lo * lo
    old = csum
    csum += v
    frac3 += (old - csum) + v
    v = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + v / (2.0 * h)) / scale


@njit(cache=True)
def py_square(x, two):  # pragma: no cover - compiled
    """Python's ``x ** 2`` (the C library's ``pow(x, 2.0)``); ``two``: 2.0, at run time."""
    return x**two


@njit(cache=True)
def _sole(jp, i, pitch, par):  # pragma: no cover - compiled
    """Leg ``i``'s sole from the hip (dx, dz m): ``sole_offset``'s arithmetic."""
    thigh = jp[i, 0] - pitch
    shank = thigh - jp[i, 2]
    l1 = par[P_THIGH] - jp[i, 1]
    l2 = par[P_SHANK] - jp[i, 3]
    dx = l1 * math.sin(thigh) + l2 * math.sin(shank)
    dz = -l1 * math.cos(thigh) - l2 * math.cos(shank)
    return dx, dz


@njit(cache=True)
def _line(x, xs, ys):  # pragma: no cover - compiled
    """``VirtualGround.line``: the knots' linear interpolation at ``x`` (m)."""
    if x != x:
        return math.nan
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    lo, hi = 0, xs.size  # bisect_right(xs, x), its binary search
    while lo < hi:
        mid = (lo + hi) // 2
        if x < xs[mid]:
            hi = mid
        else:
            lo = mid + 1
    j = lo - 1
    slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
    value = slope * (x - xs[j]) + ys[j]
    if value != value:
        value = slope * (x - xs[j + 1]) + ys[j + 1]
        if value != value and ys[j] == ys[j + 1]:
            value = ys[j]
    return value


@njit(cache=True)
def _nut_offset(st, par, i, stance, time, hip_x, hip_vx, axis, xs, ys):  # pragma: no cover
    """``VirtualGround.offset``: leg ``i``'s nut offset (m) and rate (m/s); the offset is
    kept in the state's ``LAST_OFF``."""
    brake_t = st[BRAKE_T]
    if stance:
        braking = st[BRAKE_I + i] > 0.0 and time - st[TOUCH_T + i] < brake_t
    else:
        braking = st[G_BRAKE] > 0.0
    if st[TERRAIN] == 0.0 and not braking:
        st[LAST_OFF + i] = 0.0
        return 0.0, 0.0
    if stance:
        base, dx = st[FOOT_H + i], 1e-3
        value = (_line(hip_x, xs, ys) - base) * axis
        rise = (_line(hip_x + dx, xs, ys) - _line(hip_x - dx, xs, ys)) / (2.0 * dx)
        rate = rise * hip_vx * axis
        extra = 0.0
        u = (time - st[TOUCH_T + i]) / brake_t
        brake = st[BRAKE_I + i]
        if brake > 0.0 and u < 1.0:
            extra = brake * (1.0 - _min_jerk(u))
            rate -= brake * 30.0 * u * u * py_square(1.0 - u, par[P_TWO]) / brake_t
        top = _py_max(st[RAISE], extra)
        st[LAST_OFF + i] = _py_min(_py_max(value + extra, -st[LIMIT]), top)
        return st[LAST_OFF + i], rate
    value, rate = st[LAND_OFF] + st[G_BRAKE], 0.0
    t0, s0, retract = st[LIFT_T0 + i], st[LIFT_S0 + i], st[RETRACT]
    u = (time - t0) / retract
    if u < 1.0:
        rate = (value - s0) * 30.0 * u * u * py_square(1.0 - u, par[P_TWO]) / retract
        value = s0 + (value - s0) * _min_jerk(u)
    st[LAST_OFF + i] = value
    return value, rate


@njit(cache=True)
def _thrust(cmd, st, par, i, thrust, rate, dx, dz, time, hip_x, hip_vx, xs, ys):  # pragma: no cover
    """``WalkController._thrust_command`` (with ``_ground_offset``) for leg ``i``."""
    axis = -dz / _py_max(py_hypot(dx, dz), 1e-6)
    stance = st[PH + i] == STANCE
    offset, offset_rate = _nut_offset(st, par, i, stance, time, hip_x, hip_vx, axis, xs, ys)
    base, k1 = 3 * i, par[P_K1]
    cmd[FORCE, base + THRUST] = 0.0
    cmd[TARGET, base + THRUST] = thrust / k1 + offset
    cmd[VELOCITY, base + THRUST] = rate / k1 + offset_rate
    cmd[KP, base + THRUST] = par[P_SKP]
    cmd[KD, base + THRUST] = par[P_SKD]


@njit(cache=True)
def _swing(
    cmd, st, par, i, time, dx, dz, jp, jv, hip_x, hip_vx, pitch, pitch_rate, xs, ys
):  # pragma: no cover
    """``SwingLegs._swing`` on the compiled path: leg ``i``'s swing command; returns (the
    hip torque estimate N m, whether its sole passed its riser now)."""
    crossed = False
    if st[HAS_RISER + i] != 0.0 and st[CROSSED + i] == math.inf:
        if hip_x + dx > st[RISER + i] + par[P_MARGIN]:
            st[CROSSED + i] = time
            crossed = True
    swing_time = par[P_SWT]
    stair = st[STAIR + i] != 0.0
    fold, rise, fall = par[P_FOLD], par[P_KR], par[P_KF]
    if stair:
        fold, rise, fall = par[P_SFOLD], par[P_SKR], par[P_SKF]
    end = st[LIFT_T + i] + swing_time
    if st[HAS_RISER + i] != 0.0:
        end = _py_max(end, st[CROSSED + i] + fall * swing_time)
    path = (st[LIFT_T + i], swing_time, st[FINAL], st[LIFT_A + i], fold, rise, fall, end)
    anchor = (False, 0.0, 0.0, 0.0, 0.0, 1.0)
    if stair:
        anchor = (True, hip_x, hip_vx, time, st[FOOT_X + i], st[FOOT_D + i])
    legs = (par[P_THIGH], par[P_SHANK], par[P_HIN], par[P_KIN])
    out = swing_command(time, par[P_H], path, anchor, legs, pitch, pitch_rate, par[P_ROTOR])
    hip_target, hip_rate, hip_spin, knee, knee_rate, knee_spin, code = out
    st[PH + i] = code
    hip_kp, hip_kd, base = par[P_HKP], par[P_HKD], 3 * i
    hip_force = hip_kd * hip_rate + hip_spin
    cmd[TARGET, base + HIP] = hip_target
    cmd[KP, base + HIP], cmd[KD, base + HIP] = hip_kp, hip_kd
    cmd[FORCE, base + HIP] = hip_force
    cmd[TARGET, base + KNEE] = knee
    cmd[KP, base + KNEE], cmd[KD, base + KNEE] = par[P_KKP], par[P_KKD]
    cmd[FORCE, base + KNEE] = par[P_KKD] * knee_rate + knee_spin
    _thrust(cmd, st, par, i, 0.0, 0.0, dx, dz, time, hip_x, hip_vx, xs, ys)
    torque = hip_force + hip_kp * (hip_target - jp[i, 0]) - hip_kd * jv[i, 0]
    return _py_min(_py_max(torque, -par[P_HLIM]), par[P_HLIM]), crossed


@njit(cache=True)
def _stance(cmd, st, par, i, hip_torque, time, dx, dz, hip_x, hip_vx, xs, ys):  # pragma: no cover
    """``WalkController._stance``: leg ``i``'s stance command."""
    base = 3 * i
    cmd[KP, base + HIP] = cmd[KD, base + HIP] = 0.0
    cmd[FORCE, base + HIP] = hip_torque
    cmd[TARGET, base + KNEE] = par[P_SKNEE]
    cmd[KP, base + KNEE], cmd[KD, base + KNEE] = par[P_KKP], par[P_KKD]
    cmd[FORCE, base + KNEE] = 0.0
    thrust = rate = 0.0
    push_start = st[PUSH + i]
    if st[PAST + i] != 0.0 and time > push_start:
        ramp_time = par[P_TRAMP]
        deficit = st[GOAL] - st[VLO_E]
        thrust = _py_min(_py_max(par[P_TB] + par[P_TG] * deficit, 0.0), par[P_TMAX])
        ramp = (time - push_start) / ramp_time
        rate = thrust / ramp_time if ramp < 1.0 else 0.0
        thrust *= _py_min(ramp, 1.0)
    _thrust(cmd, st, par, i, thrust, rate, dx, dz, time, hip_x, hip_vx, xs, ys)


@njit(cache=True)
def _event(st, par, f0, f1, dx0, dx1):  # pragma: no cover - compiled
    """Whether ``WalkController._advance_phases`` has an event now (a liftoff, a VLO or
    a touchdown; it then runs in Python)."""
    load = par[P_LOAD]
    loaded = (f0 > load, f1 > load)
    dxs = (dx0, dx1)
    for i in range(2):
        other, dx = 1 - i, dxs[i]
        if st[PH + i] == STANCE:
            other_stance = st[PH + other] == STANCE
            if not loaded[i] and dx < 0.0 and other_stance and loaded[other]:
                return True
            if not other_stance and st[PAST + i] == 0.0 and dx <= 0.0:
                return True
        elif loaded[i] and dx > 0.0:
            return True
    return False


@njit(cache=True)
def walk_core(time, f0, f1, jp, jv, bp, bv, ps, st, knots, cmd, check):  # pragma: no cover
    """One control period of the walking controller at ``time`` (s): foot forces ``f0``,
    ``f1`` (N), joint readings ``jp``/``jv`` (2, 4), torso x, z ``bp`` and rates ``bv``,
    pitch and rate ``ps``; ``st`` the state (the module's slots) followed by the
    parameters (from :data:`N_STATE`; one array: each argument costs ~0.1 us to pass); the
    virtual ground's knots ``knots`` (midway x m, height m; 2, n); ``cmd`` (5, 6) the
    command's rows, written. Returns (code, each nut's offset m): with ``check``, a period
    with a phase event returns code -1 at once (nothing written); else the code is leg
    0's phase + 4 x leg 1's (+ :data:`CROSSED_FLAG`)."""
    par, xs, ys = st[N_STATE:], knots[0], knots[1]
    pitch, pitch_rate, hip_x, hip_vx = ps[0], ps[1], bp[0], bv[0]
    dx0, dz0 = _sole(jp, 0, pitch, par)
    dx1, dz1 = _sole(jp, 1, pitch, par)
    if check and _event(st, par, f0, f1, dx0, dx1):
        return -1, 0.0, 0.0
    dxs, dzs, forces = (dx0, dx1), (dz0, dz1), (f0, f1)
    swing_torque = 0.0
    crossed = 0
    for i in range(2):
        if st[PH + i] != STANCE:
            torque, passed = _swing(cmd, st, par, i, time, dxs[i], dzs[i], jp, jv, hip_x,
                                    hip_vx, pitch, pitch_rate, xs, ys)  # fmt: skip
            swing_torque += torque
            if passed:
                crossed = CROSSED_FLAG
    need = -(par[P_PKP] * pitch + par[P_PKD] * pitch_rate)
    total = 0.0
    for i in range(2):
        if st[PH + i] == STANCE:
            total += _py_max(forces[i], 1.0)
    for i in range(2):
        if st[PH + i] == STANCE:
            share = _py_max(forces[i], 1.0) / total
            torque = share * (need - par[P_SHARE] * swing_torque)
            _stance(cmd, st, par, i, torque, time, dxs[i], dzs[i], hip_x, hip_vx, xs, ys)
    return int(st[PH]) + 4 * int(st[PH + 1]) + crossed, st[LAST_OFF], st[LAST_OFF + 1]
