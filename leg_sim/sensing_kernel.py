"""The sensing stages' gathers as compiled kernels: :func:`gather_noisy`, the
``truth_noise`` stage's (:func:`leg_sim.rollout_io.make_sense`: the sensors plus a noise
row, as ``take`` then ``add`` did, in one call), and :func:`sense_step`, one control call
of the IMU sensing stage (:func:`leg_sim.sensing.make_imu_sense`): gather the sensors,
turn the IMU site's velocity into the accelerometer's period-mean specific force, add the
noise row, quantise. The same floating-point operations in the same order as the NumPy
stages they replaced (the logs are bit-identical); the IMU stage's in ~1 us instead of ~8.
A pitching torso's IMU (the biped's) reads in the torso's frame: the stage rotates the
world-frame period mean by the simulator's pitch, which stays in the gather and is not
shown to the controller. :func:`sense_call` is :func:`sense_step` with its layout packed
in two arrays (:func:`pack_layout`) and the period since the last call kept there: five
arrays fewer to pass a control call.

Units: those of the sensors (rad, m, m/s, m/s^2, rad/s, N).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: ``ints`` header entries of :func:`pack_layout` (then ``adr``, then the runs' bounds).
N_ADR, ACC0, ACC1, VEL0, VEL1, PITCH, FORCE, N_RUNS = range(8)
HEADER = 8
#: ``reals`` entries: the last call's time (NaN before the first), then gravity along the
#: accelerometer axes, the lsb of every entry, the last velocities.
LAST_T = 0


def pack_layout(adr, acc, vel, runs, lsb, g_axes, pitch: int, force: int):
    """(``ints``, ``reals``) of :func:`sense_call` from :func:`sense_step`'s layout
    arguments (``last_v`` starts at 0, the last time at NaN: the first call's period is 0)."""
    runs = np.asarray(runs, dtype=np.int64).reshape(-1, 2)
    head = [len(adr), acc[0], acc[1], vel[0], vel[1], pitch, force, runs.shape[0]]
    ints = np.concatenate([np.array(head, dtype=np.int64), np.asarray(adr, dtype=np.int64),
                           runs.ravel()])  # fmt: skip
    n_acc = int(acc[1] - acc[0])
    reals = np.concatenate([[np.nan], np.asarray(g_axes, dtype=float),
                            np.asarray(lsb, dtype=float), np.zeros(n_acc)])  # fmt: skip
    return ints, reals


@njit(cache=True)
def sense_step(
    sensordata, adr, gather, acc, vel, last_v, dt, g_axes, noise, row, runs, lsb, pitch, force
):  # pragma: no cover - compiled
    """Fill ``gather`` (``sensordata[adr]``); where ``dt`` > 0 (s since the last call)
    its accelerometer entries ``acc[0]:acc[1]`` become ``(v - last_v) / dt - g_axes``
    from the velocity entries ``vel[0]:vel[1]`` (world axes); with ``pitch`` >= 0 (the
    index of the true torso pitch in ``gather``; the accelerometer then has two axes, x
    and z) that world-frame specific force is turned into the pitched torso's frame,
    ``a_b = R_y(pitch)^T a_w``; ``last_v`` takes the new velocities; the noise block's
    row ``noise[row]`` is added; each run ``runs[k] = (start, stop)`` is rounded to its
    ``lsb``. Returns ``gather[force]`` clamped at 0 (NaN gives 0; ``force`` < 0: 0.0),
    the one foot's force a one-foot robot's observation shows."""
    for i in range(adr.size):
        gather[i] = sensordata[adr[i]]
    n = acc[1] - acc[0]
    if dt > 0.0:
        for j in range(n):
            a = gather[vel[0] + j] - last_v[j]
            a = a / dt
            gather[acc[0] + j] = a - g_axes[j]
        if pitch >= 0:
            c, s = math.cos(gather[pitch]), math.sin(gather[pitch])
            wx, wz = gather[acc[0]], gather[acc[0] + 1]
            gather[acc[0]] = c * wx - s * wz
            gather[acc[0] + 1] = s * wx + c * wz
    for j in range(n):
        last_v[j] = gather[vel[0] + j]
    for i in range(adr.size):
        gather[i] = gather[i] + noise[row, i]
    for k in range(runs.shape[0]):
        for i in range(runs[k, 0], runs[k, 1]):
            gather[i] = round(gather[i] / lsb[i]) * lsb[i]
    if force < 0:
        return 0.0
    f = gather[force]
    return f if f > 0.0 else 0.0


@njit(cache=True)
def sense_call(sensordata, gather, noise, row, t, ints, reals):  # pragma: no cover - compiled
    """:func:`sense_step` at time ``t`` (s) over the layout ``ints``/``reals``
    (:func:`pack_layout`): its period is ``t`` less the last call's time where ``t`` is
    later (else 0), and ``t`` becomes the last call's time."""
    n = ints[N_ADR]
    n_acc = ints[ACC1] - ints[ACC0]
    last_t = reals[LAST_T]
    dt = t - last_t if t > last_t else 0.0
    reals[LAST_T] = t
    g_axes = reals[1 : 1 + n_acc]
    lsb = reals[1 + n_acc : 1 + n_acc + n]
    last_v = reals[1 + n_acc + n : 1 + 2 * n_acc + n]
    adr = ints[HEADER : HEADER + n]
    runs = ints[HEADER + n : HEADER + n + 2 * ints[N_RUNS]].reshape((ints[N_RUNS], 2))
    return sense_step(
        sensordata, adr, gather, ints[ACC0 : ACC1 + 1], ints[VEL0 : VEL1 + 1], last_v, dt,
        g_axes, noise, row, runs, lsb, ints[PITCH], ints[FORCE],
    )  # fmt: skip


@njit(cache=True)
def gather_noisy(sensordata, adr, gather, noise):  # pragma: no cover - compiled
    """``gather[i] = sensordata[adr[i]] + noise[i]`` for every entry."""
    for i in range(adr.size):
        gather[i] = sensordata[adr[i]] + noise[i]
