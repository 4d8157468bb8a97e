"""The SLIP apex map's compiled kernels (:mod:`leg_sim.templates.slip` has the model and
its conventions): the classical RK4 stance step, event location (bottom of stance,
liftoff) by Illinois root finding, the stance halves and the apex-to-apex kernel whose
result tuple :data:`leg_sim.templates.slip.RESULT_FIELDS` names. SI units.

The step, the event location and the stance loop are inlined into their callers
(``inline="always"``): the same operations in the same order, ~8% faster per apex map
(the planners call it thousands of times a hop).
"""

from __future__ import annotations

import math

from numba import njit

# Status codes shared with the batched integrator (index into slip.STATUS_NAMES).
OK, FELL, BACKWARDS, NO_TAKEOFF, NO_TOUCHDOWN = 0, 1, 2, 3, 4


@njit(cache=True, inline="always")
def _deriv(X, Y, U, V, L, w2, g):
    r = math.sqrt(X * X + Y * Y)
    a = w2 * (L / r - 1.0)
    return U, V, a * X, a * Y - g


@njit(cache=True, inline="always")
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
def stance_event(kind, X, Y, U, V, L):
    """The stance event function: ``kind`` 0 the radial velocity (times r), crossing 0
    upward at the bottom; 1 the leg length (mass at ``X``, ``Y`` from the foot) minus
    the rest length ``L``, crossing 0 upward at liftoff."""
    if kind == 0:
        return X * U + Y * V
    return math.sqrt(X * X + Y * Y) - L


@njit(cache=True, inline="always")
def _locate(kind, X, Y, U, V, dt, L, w2, g, f0, f1):
    """Illinois root finding of the event on the RK4 sub-step h in [0, dt]."""
    a, b = 0.0, dt
    fa, fb = f0, f1
    side = 0
    h = b
    for _ in range(80):
        h = (a * fb - b * fa) / (fb - fa)
        x, y, u, v = rk4_step(X, Y, U, V, h, L, w2, g)
        fh = stance_event(kind, x, y, u, v, L)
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


@njit(cache=True, inline="always")
def _stance_to_event(kind, X, Y, U, V, t, L, w2, g, dt, tmax):
    """RK4 steps of stance (rest length ``L``) from time ``t`` until event ``kind`` (see
    :func:`_event`) is located. Returns ``(status, X, Y, U, V, t, located)``: OK at the
    event, else the failure (and whether it came after the event was located)."""
    f0 = stance_event(kind, X, Y, U, V, L)
    while True:
        if t > tmax:
            return NO_TAKEOFF, X, Y, U, V, t, False
        x, y, u, v = rk4_step(X, Y, U, V, dt, L, w2, g)
        f1 = stance_event(kind, x, y, u, v, L)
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
