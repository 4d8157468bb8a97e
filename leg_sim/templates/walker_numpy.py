"""Reference implementation of the seed's fixed-step walker procedure in plain NumPy.

A straightforward vectorised RK4: all configurations advance in lock step, events are
tested on the step-end state with the same rules as ``walker_core.run_walker`` with
``locate=False``, finished configurations drop out of the active set. It is the
baseline of ``make bench`` and the second method that the batched numba kernel is
checked against in the tests (identical counts).
"""

from __future__ import annotations

import numpy as np

from leg_sim.templates import walker_core as core
from leg_sim.templates.walker import STALL_TIME, BatchResult, WalkerParams


def _accel(x, y, double, xa, xb, k_m, l0, g):
    dx = x - xa
    la = np.sqrt(dx * dx + y * y)
    f = k_m * (l0 - la) / la
    ax = f * dx
    ay = f * y - g
    dxb = x - xb
    lb = np.sqrt(dxb * dxb + y * y)
    fb = np.where(double, k_m * (l0 - lb) / lb, 0.0)
    return ax + fb * dxb, ay + fb * y


def simulate_batch_numpy(
    params: WalkerParams,
    energy: np.ndarray,
    alpha: np.ndarray,
    y0: np.ndarray,
    strides: int = 2,
    *,
    dt: float = 1e-3,
    max_time: float = STALL_TIME,
    compact: bool = True,
) -> BatchResult:
    """Seed procedure (beta0 = 0) for arrays of (E, alpha, y0); see walker.simulate_batch.

    ``compact=False`` is the most straightforward form: every configuration is stepped
    until the last one finishes (finished ones are only masked out of the bookkeeping).
    ``compact=True`` drops finished configurations from the arrays.
    """
    m, k, l0, g = params.mass, params.stiffness, params.rest_length, params.gravity
    energy, alpha, y0 = (np.asarray(a, dtype=float).ravel() for a in (energy, alpha, y0))
    n = y0.size
    k_m = k / m
    y_td = l0 * np.sin(alpha)
    td_dx = l0 * np.cos(alpha)
    v2 = 2.0 * (energy - 0.5 * k * (l0 - y0) ** 2 - m * g * y0) / m
    v = np.sqrt(np.maximum(v2, 0.0))

    out_strides = np.zeros(n, dtype=np.int64)
    out_status = np.zeros(n, dtype=np.int64)
    vlo = np.full((n, strides + 1, 5), np.nan)
    vlo[:, 0] = np.stack([np.zeros(n), np.zeros(n), y0, v, np.zeros(n)], axis=1)

    idx = np.arange(n)
    x = np.zeros(n)
    y = y0.copy()
    vx = v.copy()
    vy = np.zeros(n)
    t = np.zeros(n)
    t_vlo = np.zeros(n)
    double = np.zeros(n, dtype=bool)
    xa = np.zeros(n)
    xb = np.zeros(n)
    after = np.ones(n, dtype=bool)
    ytd, tdx = y_td.copy(), td_dx.copy()
    live = np.ones(n, dtype=bool)  # only used with compact=False
    h2, h6 = 0.5 * dt, dt / 6.0

    def finish(mask, status):
        """Drop the configurations in ``mask`` from the active set with their status."""
        nonlocal idx, x, y, vx, vy, t, t_vlo, double, xa, xb, after, ytd, tdx, live
        out_status[idx[mask]] = status[mask] if np.ndim(status) else status
        if not compact:
            live[mask] = False
            return
        keep = ~mask
        idx, x, y, vx, vy, t, t_vlo = (a[keep] for a in (idx, x, y, vx, vy, t, t_vlo))
        double, xa, xb, after, ytd, tdx, live = (
            a[keep] for a in (double, xa, xb, after, ytd, tdx, live)
        )

    finish(v2 < 0.0, core.ENERGY_TOO_LOW)  # no real speed at the start
    with np.errstate(all="ignore"):  # masked-out configurations may overflow
        while idx.size if compact else live.any():
            finish(live & (t - t_vlo > max_time), core.STALLED)
            if not (idx.size if compact else live.any()):
                break
            a1x, a1y = _accel(x, y, double, xa, xb, k_m, l0, g)
            a2x, a2y = _accel(x + h2 * vx, y + h2 * vy, double, xa, xb, k_m, l0, g)
            v2x, v2y = vx + h2 * a1x, vy + h2 * a1y
            a3x, a3y = _accel(x + h2 * v2x, y + h2 * v2y, double, xa, xb, k_m, l0, g)
            v3x, v3y = vx + h2 * a2x, vy + h2 * a2y
            a4x, a4y = _accel(x + dt * v3x, y + dt * v3y, double, xa, xb, k_m, l0, g)
            v4x, v4y = vx + dt * a3x, vy + dt * a3y
            xn = x + h6 * (vx + 2 * v2x + 2 * v3x + v4x)
            yn = y + h6 * (vy + 2 * v2y + 2 * v3y + v4y)
            vxn = vx + h6 * (a1x + 2 * a2x + 2 * a3x + a4x)
            vyn = vy + h6 * (a1y + 2 * a2y + 2 * a3y + a4y)

            single = ~double & live
            la2 = (xn - xa) ** 2 + yn**2
            lb2 = (xn - xb) ** 2 + yn**2
            # Failures first (same precedence as the numba kernel).
            fell = live & (yn < 0.0)
            back = live & ~fell & (vxn < 0.0)
            flight = ~fell & ~back & single & (la2 > l0 * l0)
            front = ~fell & ~back & double & live & ~(la2 >= l0 * l0) & (lb2 >= l0 * l0)
            vlo_ev = ~fell & ~back & ~flight & single & ~after & (xn >= xa)
            td = ~fell & ~back & ~flight & single & after & (yn <= ytd) & (vyn < 0.0)
            takeoff = ~fell & ~back & double & live & (la2 >= l0 * l0)

            if np.any(vlo_ev):
                s = (xa[vlo_ev] - x[vlo_ev]) / (xn[vlo_ev] - x[vlo_ev])
                rows = idx[vlo_ev]
                out_strides[rows] += 1
                col = out_strides[rows]
                vlo[rows, col, 0] = t[vlo_ev] + s * dt
                vlo[rows, col, 1] = x[vlo_ev] + s * (xn[vlo_ev] - x[vlo_ev])
                vlo[rows, col, 2] = y[vlo_ev] + s * (yn[vlo_ev] - y[vlo_ev])
                vlo[rows, col, 3] = vx[vlo_ev] + s * (vxn[vlo_ev] - vx[vlo_ev])
                vlo[rows, col, 4] = vy[vlo_ev] + s * (vyn[vlo_ev] - vy[vlo_ev])
                t_vlo[vlo_ev] = vlo[rows, col, 0]
                after[vlo_ev] = True
                td |= vlo_ev & (yn <= ytd) & (vyn < 0.0)

            x, y, vx, vy = xn, yn, vxn, vyn
            t = t + dt
            double = double | td
            xb = np.where(td, xn + tdx, xb)
            xa = np.where(takeoff, xb, xa)
            double = double & ~takeoff
            after = np.where(takeoff, x >= xa, after)

            status = np.full(idx.size, -1, dtype=np.int64)
            status[takeoff & after] = core.VLO_SKIPPED
            status[live & (out_strides[idx] >= strides)] = core.OK
            status[front] = core.FRONT_LIFT
            status[flight] = core.FLIGHT
            status[back] = core.BACKWARDS
            status[fell] = core.FELL
            finish(status >= 0, status)
    return BatchResult(out_strides, out_status, vlo)
