"""Numba kernels of the bipedal spring-mass walker (seed eqs. 5-10, DESIGN.md).

One kernel, :func:`run_walker`, serves both integrators:

* ``locate=True`` (the accurate integrator): RK4 with a small step; every event
  (VLO, touchdown, take-off, failure) is located inside the step by Illinois
  root finding on the RK4 sub-step length, so event times carry the RK4 trajectory's
  accuracy (about 1e-12 s at dt = 1e-4 s), and integration restarts at the event.
* ``locate=False`` (the seed's fixed-step procedure): events are tested once per
  step on the step-end state; touchdown and take-off switch at the step end; the VLO
  state is linearly interpolated at the crossing of the stance toe.

State: CoM (x, y) in m, velocity (vx, vy) in m/s. The toes stand on the ground y = 0.
Phases: single support on one toe ``xs``; double support on rear toe ``x1`` and
front toe ``x2``.
"""

from __future__ import annotations

import math

from numba import njit

# Status codes returned by run_walker (see walker.STATUS_NAMES).
OK = 0
FELL = 1  # y < 0
BACKWARDS = 2  # vx < 0
FLIGHT = 3  # single-support stance leg longer than l0 (or y > l0 with literal_fail)
FRONT_LIFT = 4  # in double support the front leg returned to l0 before the rear leg
STALLED = 5  # no next VLO within max_time of simulated time
VLO_SKIPPED = 6  # the CoM passed the new stance toe while still in double support
ENERGY_TOO_LOW = 7  # E below the potential energy at y0: no real speed at the start

# Event identifiers (internal).
_EV_NONE = -1
_EV_VLO = 0
_EV_TD = 1
_EV_TD_VY = 2
_EV_TAKEOFF = 3
_EV_FRONT = 4
_EV_FLIGHT = 5
_EV_FALL = 6
_EV_BACK = 7

VLO_FIELDS = ("t", "x", "y", "vx", "vy")


@njit(cache=True, inline="always")
def _accel(x, y, phase, xa, xb, k_m, l0, g):
    """CoM acceleration. phase 0: single support on xa; 1: double on xa (rear), xb (front)."""
    dx = x - xa
    l_a = math.sqrt(dx * dx + y * y)
    f = k_m * (l0 - l_a) / l_a
    ax = f * dx
    ay = f * y - g
    if phase == 1:
        dx = x - xb
        l_b = math.sqrt(dx * dx + y * y)
        f = k_m * (l0 - l_b) / l_b
        ax += f * dx
        ay += f * y
    return ax, ay


@njit(cache=True)
def _rk4(x, y, vx, vy, h, phase, xa, xb, k_m, l0, g):
    a1x, a1y = _accel(x, y, phase, xa, xb, k_m, l0, g)
    h2 = 0.5 * h
    x2 = x + h2 * vx
    y2 = y + h2 * vy
    v2x = vx + h2 * a1x
    v2y = vy + h2 * a1y
    a2x, a2y = _accel(x2, y2, phase, xa, xb, k_m, l0, g)
    x3 = x + h2 * v2x
    y3 = y + h2 * v2y
    v3x = vx + h2 * a2x
    v3y = vy + h2 * a2y
    a3x, a3y = _accel(x3, y3, phase, xa, xb, k_m, l0, g)
    x4 = x + h * v3x
    y4 = y + h * v3y
    v4x = vx + h * a3x
    v4y = vy + h * a3y
    a4x, a4y = _accel(x4, y4, phase, xa, xb, k_m, l0, g)
    h6 = h / 6.0
    return (
        x + h6 * (vx + 2.0 * v2x + 2.0 * v3x + v4x),
        y + h6 * (vy + 2.0 * v2y + 2.0 * v3y + v4y),
        vx + h6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x),
        vy + h6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y),
    )


@njit(cache=True)
def _event_value(ev, x, y, vx, vy, xa, xb, y_td, l0):
    """Signed event function; the event happens where it crosses zero."""
    if ev == _EV_VLO:
        return x - xa
    if ev == _EV_TD:
        return y - y_td
    if ev == _EV_TD_VY:
        return vy
    if ev == _EV_TAKEOFF or ev == _EV_FLIGHT:
        dx = x - xa
        return math.sqrt(dx * dx + y * y) - l0
    if ev == _EV_FRONT:
        dx = x - xb
        return math.sqrt(dx * dx + y * y) - l0
    if ev == _EV_FALL:
        return y
    return vx  # _EV_BACK


@njit(cache=True)
def _locate(ev, x, y, vx, vy, h, phase, xa, xb, k_m, l0, g, y_td, literal_fail):
    """Sub-step length tau in [0, h] at which event ``ev`` fires (Illinois method)."""
    if ev == _EV_FLIGHT and literal_fail:
        ev_f = _EV_TD  # y - l0 crossing: reuse the y-threshold function
        thr = l0
    else:
        ev_f = ev
        thr = y_td
    fa = _event_value(ev_f, x, y, vx, vy, xa, xb, thr, l0)
    if fa == 0.0:
        return 0.0
    lo = 0.0
    hi = h
    xe, ye, vxe, vye = _rk4(x, y, vx, vy, h, phase, xa, xb, k_m, l0, g)
    fb = _event_value(ev_f, xe, ye, vxe, vye, xa, xb, thr, l0)
    if (fa > 0.0) == (fb > 0.0):
        return 0.0  # condition already held at the step start
    side = 0
    for _ in range(100):
        tau = (lo * fb - hi * fa) / (fb - fa)
        if not (tau > lo and tau < hi):
            tau = 0.5 * (lo + hi)
        xe, ye, vxe, vye = _rk4(x, y, vx, vy, tau, phase, xa, xb, k_m, l0, g)
        fc = _event_value(ev_f, xe, ye, vxe, vye, xa, xb, thr, l0)
        if fc == 0.0 or hi - lo < 1e-15:
            return tau
        if (fc > 0.0) == (fb > 0.0):
            hi = tau
            fb = fc
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            lo = tau
            fa = fc
            if side == -1:
                fb *= 0.5
            side = -1
        if hi - lo < 1e-14:
            break
    return 0.5 * (lo + hi)


@njit(cache=True)
def run_walker(
    y0,
    beta0,
    energy,
    alpha,
    mass,
    stiffness,
    l0,
    g,
    dt,
    max_strides,
    max_time,
    locate,
    td_before_vlo,
    literal_fail,
    vlo_out,
    traj_out,
):
    """Simulate from VLO (stance toe at x = 0) for up to ``max_strides`` strides.

    Args:
        y0, beta0: VLO height (m) and velocity angle (rad).
        energy: total energy E (J, eq. 11); fixes the speed at VLO.
        alpha: touchdown angle from the horizontal (rad).
        mass, stiffness, l0, g: walker parameters (kg, N/m, m, m/s^2).
        dt: RK4 step (s).
        max_strides: strides to attempt (VLO n -> VLO n+1).
        max_time: a stride that has not reached its VLO after this long (s) stalls.
        locate: True for located events (accurate), False for the seed's fixed-step tests.
        td_before_vlo: allow touchdown before VLO (sensitivity study).
        literal_fail: fail on y > l0 instead of a stance leg longer than l0.
        vlo_out: (max_strides + 1, 5) array filled with (t, x, y, vx, vy) at each VLO.
        traj_out: (n, 5) array filled with (t, x, y, phase, stance toe x) every step
            until full (pass a (0, 5) array to record nothing).

    Returns:
        (strides completed, status code, number of trajectory rows written).
    """
    k_m = stiffness / mass
    y_td = l0 * math.sin(alpha)
    td_dx = l0 * math.cos(alpha)
    v2 = 2.0 * (energy - 0.5 * stiffness * (l0 - y0) ** 2 - mass * g * y0) / mass
    v = math.sqrt(v2) if v2 > 0.0 else 0.0
    if v2 < 0.0:
        vlo_out[0, 0] = 0.0
        vlo_out[0, 1] = 0.0
        vlo_out[0, 2] = y0
        vlo_out[0, 3] = 0.0
        vlo_out[0, 4] = 0.0
        return 0, ENERGY_TOO_LOW, 0
    x = 0.0
    y = y0
    vx = v * math.cos(beta0)
    vy = v * math.sin(beta0)
    t = 0.0
    phase = 0
    xa = 0.0  # single: stance toe; double: rear toe
    xb = 0.0  # double: front toe
    after_vlo = True
    vlo_out[0, 0] = t
    vlo_out[0, 1] = x
    vlo_out[0, 2] = y
    vlo_out[0, 3] = vx
    vlo_out[0, 4] = vy
    strides = 0
    t_last_vlo = 0.0
    n_traj = 0
    n_traj_max = traj_out.shape[0]
    while True:
        if n_traj < n_traj_max:
            traj_out[n_traj, 0] = t
            traj_out[n_traj, 1] = x
            traj_out[n_traj, 2] = y
            traj_out[n_traj, 3] = phase
            traj_out[n_traj, 4] = xa if phase == 0 else xb
            n_traj += 1
        if t - t_last_vlo > max_time:
            return strides, STALLED, n_traj
        xn, yn, vxn, vyn = _rk4(x, y, vx, vy, dt, phase, xa, xb, k_m, l0, g)
        # Which events fired during this step (tested on the step-end state)?
        ev = _EV_NONE
        tau_min = dt + 1.0
        for cand in range(8):
            fired = False
            if cand == _EV_FALL:
                fired = yn < 0.0
            elif cand == _EV_BACK:
                fired = vxn < 0.0
            elif phase == 0:
                if cand == _EV_VLO:
                    fired = (not after_vlo) and xn >= xa
                elif cand == _EV_TD:
                    fired = (after_vlo or td_before_vlo) and yn <= y_td and vyn < 0.0 and y > y_td
                elif cand == _EV_TD_VY:
                    fired = (after_vlo or td_before_vlo) and yn <= y_td and vyn < 0.0 and y <= y_td
                elif cand == _EV_FLIGHT:
                    if literal_fail:
                        fired = yn > l0
                    else:
                        dxs = xn - xa
                        fired = dxs * dxs + yn * yn > l0 * l0
            else:
                if cand == _EV_TAKEOFF:
                    dxs = xn - xa
                    fired = dxs * dxs + yn * yn >= l0 * l0
                elif cand == _EV_FRONT:
                    dxs = xn - xb
                    fired = dxs * dxs + yn * yn >= l0 * l0
            if not fired:
                continue
            if locate:
                tau = _locate(cand, x, y, vx, vy, dt, phase, xa, xb, k_m, l0, g, y_td, literal_fail)
            else:
                # Fixed step: failures first (fell > backwards > flight), then the lowest id.
                tau = ((cand - _EV_FALL) % 3) * 1e-300 if cand >= _EV_FLIGHT else dt
            if tau < tau_min:
                tau_min = tau
                ev = cand
        if ev == _EV_NONE:
            x, y, vx, vy = xn, yn, vxn, vyn
            t += dt
            continue
        if locate:
            if tau_min > 0.0:
                x, y, vx, vy = _rk4(x, y, vx, vy, tau_min, phase, xa, xb, k_m, l0, g)
            t += tau_min
        else:
            if ev == _EV_VLO:
                # Interpolate the VLO state at the toe crossing; keep integrating from step end.
                s = (xa - x) / (xn - x) if xn != x else 0.0  # at rest on the toe
                strides += 1
                vlo_out[strides, 0] = t + s * dt
                vlo_out[strides, 1] = x + s * (xn - x)
                vlo_out[strides, 2] = y + s * (yn - y)
                vlo_out[strides, 3] = vx + s * (vxn - vx)
                vlo_out[strides, 4] = vy + s * (vyn - vy)
                x, y, vx, vy = xn, yn, vxn, vyn
                t += dt
                after_vlo = True
                t_last_vlo = vlo_out[strides, 0]
                if strides >= max_strides:
                    return strides, OK, n_traj
                # The seed's loop also tests the other conditions on this step-end state.
                if yn < 0.0:
                    return strides, FELL, n_traj
                if vxn < 0.0:
                    return strides, BACKWARDS, n_traj
                if yn <= y_td and vyn < 0.0:
                    phase = 1
                    xb = xn + td_dx
                continue
            x, y, vx, vy = xn, yn, vxn, vyn
            t += dt
        if ev == _EV_FALL:
            return strides, FELL, n_traj
        if ev == _EV_BACK:
            return strides, BACKWARDS, n_traj
        if ev == _EV_FLIGHT:
            return strides, FLIGHT, n_traj
        if ev == _EV_FRONT:
            return strides, FRONT_LIFT, n_traj
        if ev == _EV_VLO:
            strides += 1
            vlo_out[strides, 0] = t
            vlo_out[strides, 1] = xa
            vlo_out[strides, 2] = y
            vlo_out[strides, 3] = vx
            vlo_out[strides, 4] = vy
            x = xa  # exact at the located crossing; removes round-off drift
            after_vlo = True
            t_last_vlo = t
            if strides >= max_strides:
                return strides, OK, n_traj
            if y <= y_td and vy < 0.0:
                phase = 1
                xb = x + td_dx
        elif ev == _EV_TD or ev == _EV_TD_VY:
            phase = 1
            xb = x + td_dx
        elif ev == _EV_TAKEOFF:
            phase = 0
            xa = xb
            after_vlo = x >= xa
            if after_vlo:  # CoM already past the new toe: no VLO in single support
                return strides, VLO_SKIPPED, n_traj
