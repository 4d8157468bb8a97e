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

import math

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


#: :func:`detect_period`'s code: bit ``i`` (i < :data:`MAX_FEET`) when foot ``i``'s new
#: contact state counted (its event is due), then these; :data:`EVENTS` masks them. Above
#: them from bit :data:`NEAR_SHIFT`, per foot, whether the next steps watch it (the
#: contact interrupt, :func:`near_feet`).
MAX_FEET = 8
APEX, HIT, TAIL, DIVERGED = 1 << 8, 1 << 9, 1 << 10, 1 << 11
NEAR_SHIFT = 16
EVENTS = (1 << NEAR_SHIFT) - 1
#: Columns of the per-foot tracker array: contact (1.0 down), a change pending (1.0), the
#: time it was first seen (s), then the snapshot taken then: time, body x, body z, foot x,
#: body vx, body vz (s, m, m/s); the foot's sole radius (m).
F_CONTACT, F_PENDING, F_SINCE, F_SNAP, F_RADIUS = 0, 1, 2, 3, 9
FOOT_COLUMNS = 10
#: Slots of the detector's float state: body vz at the last call (m/s), the touch
#: threshold (N), the debounce (s), the riser normal, the fall band's top (m), the course
#: end x (m), the timeout (s), then what a hit was (1.0 a non-foot geom, 2.0 a riser or
#: nosing) and its geom id or |n_x|, and the contact's index; the interrupt force (N),
#: one control period (s), the sampled ground's first x (m) and 1 / its spacing (1/m),
#: the fall height (m above the sampled ground).
S_VZ, S_THR, S_DEBOUNCE, S_RISER, S_FALL_ABOVE, S_X_END, S_T_END = 0, 1, 2, 3, 4, 5, 6
S_HIT_KIND, S_HIT_VALUE, S_HIT_CONTACT = 7, 8, 9
S_IRQ, S_TICK, S_X_LO, S_INV_DX, S_FALL_HEIGHT = 10, 11, 12, 13, 14
N_DETECT_STATE = 15
#: Slots of the detector's integer ids: body id, body vx and vz sensordata addresses,
#: whether a non-foot geom collides, whether the contact pairs decide (else the normals
#: of a sole foot), the four divergence warnings, their counts' sum at the start, the
#: number of feet, then per foot its touch address and body id.
I_BODY, I_VX, I_VZ, I_NONFOOT, I_PAIRS, I_WARN, I_WARN_SUM, I_NFEET, I_FEET = (
    0, 1, 2, 3, 4, 5, 9, 10, 11,
)  # fmt: skip
#: Per geom flag bits of :func:`detect_period`'s ``geoms``.
G_ROBOT, G_FOOT = 1, 2


@njit(cache=True)
def ground_sample(samples, x_lo, inv_dx, x):  # pragma: no cover - compiled
    """:meth:`leg_sim.ground.GroundLookup.at`: the sample (m) nearest to ``x`` (m), clamped
    to the ends, found as the Python finds it (``int`` truncates toward zero); NaN for a
    NaN ``x`` (where the Python raises)."""
    u = (x - x_lo) * inv_dx + 0.5
    if u != u:
        return math.nan
    last = samples.size - 1
    if u < 0.0:
        return samples[0]
    if u >= last + 1:
        return samples[last]
    return samples[int(u)]


@njit(cache=True)
def near_feet(sd, xpos, feet, st, ids, samples):  # pragma: no cover - compiled
    """The contact interrupt's test before a control period's steps
    (:func:`leg_sim.rollout_stepper.make_stepper`): while the body falls (vz < 0) and the
    interrupt is on, the mask of the feet off the ground whose sole is within about one
    period's fall (``0.005 - 1.2 vz tick``, m) of the sampled ground; 0 otherwise."""
    vz0 = sd[ids[I_VZ]]
    if not (st[S_IRQ] != 0.0 and vz0 < 0.0):
        return 0
    reach = 0.005 - 1.2 * vz0 * st[S_TICK]
    mask = 0
    for i in range(ids[I_NFEET]):
        if feet[i, F_CONTACT] == 0.0:
            b = ids[I_FEET + 2 * i + 1]
            g = ground_sample(samples, st[S_X_LO], st[S_INV_DX], xpos[b, 0])
            if xpos[b, 2] - feet[i, F_RADIUS] - g < reach:
                mask |= 1 << i
    return mask


@njit(cache=True)
def detect_period(t_before, t, calls, sd, xpos, wnum, feet, st, ids, geom, frame, geoms, samples):
    """The event checks of one control period (:func:`leg_sim.rollout_events.make_detector`)
    after its steps (``t_before`` to ``t``, s; ``calls``: the control call's number), on
    MuJoCo's ``sensordata``, ``xpos``, warning counts ``wnum`` and the contacts' ``geom``
    pairs and ``frame`` rows: the state reset or a divergence warning (every 8 calls),
    then each foot's debounced touchdown/liftoff (``feet``: one row per foot, columns
    ``F_*``, updated), the apex (no foot down, body vz crosses 0 downward), a hit (``geoms``:
    per geom ``G_ROBOT | G_FOOT`` bits; what it was goes to ``st``'s ``S_HIT_*``) and
    whether the body fell (below the fall height over the sampled ground ``samples``
    under it), reached the end or timed out (``TAIL``: the caller's ending checks run
    only then and tell which); then the feet the next steps watch (:func:`near_feet` on
    the sampled ground). Returns the code; the arithmetic and the order of the Python
    detector's."""
    if t < t_before:
        return DIVERGED
    if not calls & 7:
        w = ids[I_WARN]
        total = wnum[w] + wnum[ids[I_WARN + 1]] + wnum[ids[I_WARN + 2]] + wnum[ids[I_WARN + 3]]
        if total != ids[I_WARN_SUM]:
            return DIVERGED
    code = 0
    body = ids[I_BODY]
    vx_adr, vz_adr = ids[I_VX], ids[I_VZ]
    nf = ids[I_NFEET]
    thr, debounce = st[S_THR], st[S_DEBOUNCE]
    down = False
    for i in range(nf):
        row = feet[i]
        touch = sd[ids[I_FEET + 2 * i]] > thr
        if touch != (row[F_CONTACT] != 0.0):
            if row[F_PENDING] == 0.0:
                row[F_PENDING] = 1.0
                row[F_SINCE] = t
                row[F_SNAP] = t
                row[F_SNAP + 1] = xpos[body, 0]
                row[F_SNAP + 2] = xpos[body, 2]
                row[F_SNAP + 3] = xpos[ids[I_FEET + 2 * i + 1], 0]
                row[F_SNAP + 4] = sd[vx_adr]
                row[F_SNAP + 5] = sd[vz_adr]
            if t - row[F_SINCE] >= debounce:
                row[F_CONTACT] = 1.0 if touch else 0.0
                row[F_PENDING] = 0.0
                code |= 1 << i
        else:
            row[F_PENDING] = 0.0
        if row[F_CONTACT] != 0.0:
            down = True
    vz = sd[vz_adr]
    if st[S_VZ] > 0.0 >= vz and not down:
        code |= APEX
    st[S_VZ] = vz
    if geom.shape[0] and _hit(geom, frame, geoms, ids, st):
        return code | HIT
    x, z = xpos[body, 0], xpos[body, 2]
    if (
        (
            z < st[S_FALL_ABOVE]
            and z - ground_sample(samples, st[S_X_LO], st[S_INV_DX], x) < st[S_FALL_HEIGHT]
        )
        or x >= st[S_X_END]
        or t >= st[S_T_END]
    ):
        code |= TAIL
    return code | near_feet(sd, xpos, feet, st, ids, samples) << NEAR_SHIFT


@njit(cache=True)
def _hit(geom, frame, geoms, ids, st):  # pragma: no cover - compiled
    """Whether a contact hits (:func:`leg_sim.rollout_events.contacts_hit`, or with one
    colliding foot the normals alone); what it was goes to ``st``'s ``S_HIT_*``."""
    riser = st[S_RISER]
    if ids[I_PAIRS]:
        nonfoot = ids[I_NONFOOT] != 0
        for j in range(geom.shape[0]):
            g0, g1 = geom[j, 0], geom[j, 1]
            r0, r1 = geoms[g0] & G_ROBOT, geoms[g1] & G_ROBOT
            if r0 == r1:
                continue  # a self-contact or two world geoms
            if nonfoot and not (geoms[g0] & G_FOOT or geoms[g1] & G_FOOT):
                st[S_HIT_KIND], st[S_HIT_VALUE] = 1.0, g0 if r0 else g1
                st[S_HIT_CONTACT] = j
                return True
            nx = abs(frame[j, 0])
            if nx > riser:
                st[S_HIT_KIND], st[S_HIT_VALUE], st[S_HIT_CONTACT] = 2.0, nx, j
                return True
        return False
    nx = abs(frame[0, 0])
    for j in range(1, geom.shape[0]):  # the largest |n_x|; NaN if any is (as numpy's max)
        v = abs(frame[j, 0])
        if v != v or nx != nx:
            nx = math.nan
        elif v > nx:
            nx = v
    if nx > riser:
        st[S_HIT_KIND], st[S_HIT_VALUE], st[S_HIT_CONTACT] = 2.0, nx, 0
        return True
    return False
