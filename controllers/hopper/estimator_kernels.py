"""The hip Kalman filter's two steps (:mod:`controllers.hopper.estimator`) as compiled
kernels, in place on the 8-state vector and its covariance: an 8 x 8 filter in NumPy
spends its time in array calls (~25 us a control call), these take ~2 us.
:func:`stance_measure` forms the stance measurement from the encoders in the same
compiled call (the Python arithmetic it replaced, in the same order: the same bits), and
updates with :func:`stance_update`, :func:`measure` for that measurement's H written out
as loops (a Cholesky solve, the Joseph form's products: about 2 us less a stance call
than the BLAS and LAPACK calls, within round-off of them);
:func:`filter_step` is a stance call's prediction and measurement in one call;
:func:`imu_predict` and :func:`imu_step` take the IMU's reading as its array and form
the prediction's inputs from it (the Python arithmetic they replaced, in the same order).

State order: hip x, z, vx, vz; accelerometer bias x, z; stance foot centre x, z. Units:
m, m/s, m/s^2, s. ``tests/test_estimator.py`` checks :func:`predict` and :func:`measure`
against the filter's matrix equations written out in NumPy, :func:`stance_measure`
against :func:`measure` (its measurement bit for bit, its update within 1e-12), and
:func:`filter_step` against its two steps and :func:`imu_step` and :func:`imu_predict`
against :func:`filter_step` and :func:`predict`, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def predict(state, cov, dt, ax, az, qa, qb, step):  # pragma: no cover - compiled
    """Advance ``state`` and ``cov`` by ``dt`` (s) with the world-frame specific force
    minus gravity ``(ax, az)`` (m/s^2; the bias estimate is removed here): the hip
    accelerates at ``a - b``, the bias and foot are constant; ``qa`` (m^2/s^4) is the
    acceleration noise variance, ``qb`` the bias random walk's variance over ``dt``.
    ``step`` (s) is the plant's integrator step: a semi-implicit Euler plant advances
    each step's position with the step's end velocity, so over ``dt`` at a constant
    acceleration ``a`` its position gains ``a dt (dt + step) / 2``, not ``a dt^2 / 2``
    (0: a continuous plant). ``h = dt (dt + step) / 2`` below.
    ``cov <- F cov F^T + Q`` with ``F = I + dt (p <- v) - h (p <- b) - dt (v <- b)``."""
    h = 0.5 * dt * (dt + step)
    a0 = ax - state[4]
    a1 = az - state[5]
    state[0] += state[2] * dt + a0 * h
    state[1] += state[3] * dt + a1 * h
    state[2] += a0 * dt
    state[3] += a1 * dt
    n = cov.shape[0]
    t = cov.copy()  # F cov: rows 0-3 change
    for i in range(2):
        for j in range(n):
            t[i, j] = cov[i, j] + dt * cov[i + 2, j] - h * cov[i + 4, j]
            t[i + 2, j] = cov[i + 2, j] - dt * cov[i + 4, j]
    for i in range(n):  # (F cov) F^T: columns 0-3 change
        for j in range(2):
            cov[i, j] = t[i, j] + dt * t[i, j + 2] - h * t[i, j + 4]
            cov[i, j + 2] = t[i, j + 2] - dt * t[i, j + 4]
        for j in range(4, n):
            cov[i, j] = t[i, j]
    for i in range(2):
        cov[i, i] += qa * h * h
        cov[i, i + 2] += qa * h * dt
        cov[i + 2, i] += qa * h * dt
        cov[i + 2, i + 2] += qa * dt * dt
        cov[i + 4, i + 4] += qb


@njit(cache=True)
def measure(state, cov, y, hm, r):  # pragma: no cover - compiled
    """The measurement update of ``state`` and ``cov`` with ``y = H x + noise(R)`` (``hm``
    the 4 x 8 H, ``r`` the 4 x 4 R): gain ``K = P H^T (H P H^T + R)^-1``, Joseph-form
    covariance ``(I - K H) P (I - K H)^T + K R K^T``."""
    ph = cov @ hm.T
    s = hm @ ph + r
    gain = np.linalg.solve(s, ph.T).T
    state += gain @ (y - hm @ state)
    i_kh = np.eye(cov.shape[0]) - gain @ hm
    cov[:, :] = i_kh @ cov @ i_kh.T + gain @ r @ gain.T


@njit(cache=True)
def foot_vector(joint_pos, joint_vel, lengths):  # pragma: no cover
    """Hip-to-foot-centre vector (m) and its rate (m/s) from the encoders: ``joint_pos``/
    ``joint_vel`` hip, upper spring, knee, lower spring (rad, m; rad/s, m/s); ``lengths``
    upper length, lower length, foot radius (m). Returns (fx, fz, fvx, fvz)."""
    hip, c1, knee, c2 = joint_pos[0], joint_pos[1], joint_pos[2], joint_pos[3]
    dhip, dc1, dknee, dc2 = joint_vel[0], joint_vel[1], joint_vel[2], joint_vel[3]
    lu = lengths[0] - c1
    ll = lengths[1] - lengths[2] - c2
    s1, k1 = math.sin(hip), math.cos(hip)
    s2, k2 = math.sin(hip - knee), math.cos(hip - knee)
    w = dhip - dknee
    fx = lu * s1 + ll * s2
    fz = -lu * k1 - ll * k2
    fvx = -dc1 * s1 + lu * k1 * dhip - dc2 * s2 + ll * k2 * w
    fvz = dc1 * k1 + lu * s1 * dhip + dc2 * k2 + ll * s2 * w
    return fx, fz, fvx, fvz


@njit(cache=True)
def stance_update(state, cov, y, r):  # pragma: no cover - compiled
    """:func:`measure` for the stance measurement's own H, ``y = (x - fx, z - fz, vx, vz)``
    (state entries 0 - 6, 1 - 7, 2, 3), with ``r`` the diagonal 4 x 4 R, written out:
    the same equations (the gain ``K = P H^T S^-1`` from a Cholesky factor of the 4 x 4
    ``S = H P H^T + R``, and the Joseph form), within round-off of :func:`measure`.

    With this H, ``(I - K H) P = P - K (P H^T)^T`` (P symmetric) and ``(I - K H) P
    (I - K H)^T + K R K^T = T + (K R - T H^T) K^T`` for ``T = (I - K H) P``: about 600
    multiplications, where the BLAS and LAPACK calls of :func:`measure` cost several us a
    stance call in their overheads and copies.
    """
    n = cov.shape[0]
    ph = np.empty((n, 4))  # P H^T
    for i in range(n):
        ph[i, 0] = cov[i, 0] - cov[i, 6]
        ph[i, 1] = cov[i, 1] - cov[i, 7]
        ph[i, 2] = cov[i, 2]
        ph[i, 3] = cov[i, 3]
    s = np.empty((4, 4))  # H P H^T + R
    for j in range(4):
        s[0, j] = (ph[0, j] - ph[6, j]) + r[0, j]
        s[1, j] = (ph[1, j] - ph[7, j]) + r[1, j]
        s[2, j] = ph[2, j] + r[2, j]
        s[3, j] = ph[3, j] + r[3, j]
    low = np.zeros((4, 4))  # S = L L^T (S is symmetric positive definite: R is)
    for j in range(4):
        d = s[j, j]
        for k in range(j):
            d -= low[j, k] * low[j, k]
        if not d > 0.0:
            measure_fallback(state, cov, y, r)
            return
        low[j, j] = math.sqrt(d)
        for i in range(j + 1, 4):
            v = s[i, j]
            for k in range(j):
                v -= low[i, k] * low[j, k]
            low[i, j] = v / low[j, j]
    gain = np.empty((n, 4))  # row i: S k_i = (P H^T)_i, S symmetric
    z = np.empty(4)
    for i in range(n):
        for j in range(4):
            v = ph[i, j]
            for k in range(j):
                v -= low[j, k] * z[k]
            z[j] = v / low[j, j]
        for j in range(3, -1, -1):
            v = z[j]
            for k in range(j + 1, 4):
                v -= low[k, j] * gain[i, k]
            gain[i, j] = v / low[j, j]
    innovation = np.empty(4)
    innovation[0] = y[0] - (state[0] - state[6])
    innovation[1] = y[1] - (state[1] - state[7])
    innovation[2] = y[2] - state[2]
    innovation[3] = y[3] - state[3]
    for i in range(n):
        v = 0.0
        for k in range(4):
            v += gain[i, k] * innovation[k]
        state[i] += v
    t = np.empty((n, n))  # (I - K H) P = P - K (P H^T)^T
    for i in range(n):
        for j in range(n):
            v = cov[i, j]
            for k in range(4):
                v -= gain[i, k] * ph[j, k]
            t[i, j] = v
    c = np.empty((n, 4))  # K R - T H^T
    for i in range(n):
        c[i, 0] = gain[i, 0] * r[0, 0] - (t[i, 0] - t[i, 6])
        c[i, 1] = gain[i, 1] * r[1, 1] - (t[i, 1] - t[i, 7])
        c[i, 2] = gain[i, 2] * r[2, 2] - t[i, 2]
        c[i, 3] = gain[i, 3] * r[3, 3] - t[i, 3]
    for i in range(n):
        for j in range(n):
            v = t[i, j]
            for k in range(4):
                v += c[i, k] * gain[j, k]
            cov[i, j] = v


@njit(cache=True)
def measure_fallback(state, cov, y, r):  # pragma: no cover - compiled
    """:func:`measure` with the stance measurement's H: for an S whose Cholesky factor
    fails in round-off (never met; R alone keeps S positive definite)."""
    hm = np.zeros((4, cov.shape[0]))
    hm[0, 0], hm[0, 6], hm[1, 1], hm[1, 7], hm[2, 2], hm[3, 3] = 1.0, -1.0, 1.0, -1.0, 1.0, 1.0
    measure(state, cov, y, hm, r)


@njit(cache=True)
def stance_measure(state, cov, joint_pos, joint_vel, lengths, psi0, y, r):  # pragma: no cover
    """:func:`stance_update` with the stance measurement formed here: the foot centre rolls
    on its sphere from the shank pitch ``psi0`` (rad, ``knee - hip`` when it was pinned)
    and sits at the hip plus the encoders' hip-to-foot-centre vector. ``joint_pos``/
    ``joint_vel``: hip, upper spring, knee, lower spring (rad, m; rad/s, m/s); ``lengths``:
    upper length, lower length, foot radius (m); ``y`` (4) takes ``(x - fx, z - fz, vx,
    vz)``; ``r``: the diagonal 4 x 4 R."""
    hip, knee, dhip, dknee = joint_pos[0], joint_pos[2], joint_vel[0], joint_vel[2]
    foot_r = lengths[2]
    fx, fz, fvx, fvz = foot_vector(joint_pos, joint_vel, lengths)
    rolled = foot_r * (knee - hip - psi0)
    y[0] = rolled - fx
    y[1] = -fz
    y[2] = foot_r * (dknee - dhip) - fvx
    y[3] = -fvz
    stance_update(state, cov, y, r)


@njit(cache=True)
def filter_step(
    state, cov, dt, ax, az, qa, qb, step, stance, joint_pos, joint_vel, lengths, psi0, y, r
):  # pragma: no cover - compiled
    """One control call of the filter in one compiled call: :func:`predict` when ``dt`` >
    0, then :func:`stance_measure` when ``stance`` (the arguments are theirs)."""
    if dt > 0.0:
        predict(state, cov, dt, ax, az, qa, qb, step)
    if stance:
        stance_measure(state, cov, joint_pos, joint_vel, lengths, psi0, y, r)


@njit(cache=True)
def imu_predict(state, cov, dt, accel, g, qa, qb_rate, step):  # pragma: no cover - compiled
    """:func:`predict` when ``dt`` > 0 (s) from the IMU's reading ``accel`` (x, z specific
    force, m/s^2), gravity ``g`` (m/s^2) taken from its z and the bias random walk's
    variance ``qb_rate`` (per s) over ``dt``; ``step``: the plant's integrator step (s)."""
    if dt > 0.0:
        predict(state, cov, dt, accel[0], accel[1] - g, qa, qb_rate * dt, step)


@njit(cache=True)
def imu_step(
    state, cov, dt, accel, g, qa, qb_rate, step, joint_pos, joint_vel, lengths, psi0, y, r
):  # pragma: no cover - compiled
    """A stance call's :func:`filter_step` from the IMU's reading (:func:`imu_predict`'s
    arguments), the stance measurement's after them."""
    filter_step(
        state, cov, dt, accel[0], accel[1] - g, qa, qb_rate * dt, step, True,
        joint_pos, joint_vel, lengths, psi0, y, r,
    )  # fmt: skip
