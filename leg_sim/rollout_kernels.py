"""The actuate stage's servo writes as one compiled kernel (:func:`apply_servo`): a
:class:`~leg_sim.rollout_types.JointCommand` into the drives' gains and controls
(:func:`leg_sim.rollout_io.make_drives`). In Python the writes cost ~7 us a control call
(listing the command's arrays, a tuple per drive, numpy element writes); the kernel ~3 us,
most of it passing the arrays. The arithmetic is the Python's, in the same order; a drive
whose five values equal (``==``, as Python's tuple comparison: NaN never does, -0.0 does
0.0) those it was last set to is skipped. ``tests/test_biped_kernels.py`` checks the kernel
against its Python reference (``apply_servo.py_func``), and :func:`apply_servo_block` (the
rollout's: the command as one array) against it.
"""

from __future__ import annotations

from numba import njit

from leg_sim.drive_model import FF, KD, KP, POS, VEL

#: Columns of the ``applied`` array: the five command values last written, and 1.0 where
#: they are valid (0.0: write the drive at the next command).
APPLIED_COLUMNS = 6


@njit(cache=True)
def apply_servo(force, target, velocity, kp, kd, applied, drives, gear, gainprm, biasprm, ctrl):
    """Write the command (``force``, ``target``, ``velocity``, ``kp``, ``kd`` in joint units,
    one entry per drive) into ``gainprm``, ``biasprm`` and ``ctrl``. ``drives``: per drive
    (actuator id, first control's address, 1 for a dcmotor / 0 for a force source);
    ``gear``: per drive; ``applied``: (n, :data:`APPLIED_COLUMNS`), updated. A dcmotor gets
    its on-board controller's gains and set-points (:mod:`leg_sim.drive_model`), a force
    source its affine gain and bias."""
    for i in range(gear.size):
        f, tg, vel, p, dd = force[i], target[i], velocity[i], kp[i], kd[i]
        row = applied[i]
        if row[5] == 1.0 and (
            f == row[0] and tg == row[1] and vel == row[2] and p == row[3] and dd == row[4]
        ):
            continue
        row[0], row[1], row[2], row[3], row[4], row[5] = f, tg, vel, p, dd, 1.0
        g = gear[i]
        g2 = g * g
        a, j = drives[i, 0], drives[i, 1]
        if drives[i, 2]:
            gainprm[a, KP] = p / g2
            gainprm[a, KD] = dd / g2
            ctrl[j + POS] = g * tg
            ctrl[j + VEL] = g * vel
            ctrl[j + FF] = f / g
        else:
            gainprm[a, 0] = p / g2
            b = biasprm[a]
            b[0] = f + dd * vel / g
            b[1] = -p / g2
            b[2] = -dd / g2
            ctrl[j] = g * tg


@njit(cache=True)
def apply_servo_block(cmd, applied, drives, gear, gainprm, biasprm, ctrl):  # pragma: no cover
    """:func:`apply_servo` with the command as one (5, n) array ``cmd`` (rows force,
    target, velocity, kp, kd: a JointCommand's ``block``): one argument for five."""
    apply_servo(
        cmd[0], cmd[1], cmd[2], cmd[3], cmd[4], applied, drives, gear, gainprm, biasprm, ctrl
    )


@njit(cache=True)
def meter_sample(buf, n, t, force, ids, qvel, dofs):
    """Row ``n`` of the drive meter's ``buf`` (:func:`leg_sim.drive_energy.make_meter`):
    the time ``t`` (s), then ``force[ids]`` (the drives' actuator forces), then
    ``qvel[dofs]`` (their joints' speeds): copies, as ``take`` made them."""
    row = buf[n]
    row[0] = t
    k = ids.size
    for i in range(k):
        row[1 + i] = force[ids[i]]
        row[1 + k + i] = qvel[dofs[i]]
