"""The thrust screw's servo command and the hopping leg's stance tick as compiled kernels
(:mod:`controllers.hopper.screw`, :mod:`controllers.hopper.phases`).

A stance control call of the phase controller is, but for its two events (the bottom of
stance, liftoff), the same arithmetic each time: the slides' compression rate, the
check for its turn to negative, the screw profile's quintic at the middle of the coming
period and the screw's set-points from it. In Python that costs several microseconds a
call; :func:`stance_tick` is that arithmetic in the same order (the same bits), and
returns without changing anything when the bottom of stance is reached, so the events
stay in Python. :func:`screw_command` is the set-points alone (every other call).
``tests/test_stance_kernel.py`` checks both against their ``py_func`` and against the
Python they replaced (:meth:`ScrewProfile.at`), bit for bit.

Layouts (float64 arrays):

* ``plan`` (:data:`PLAN_SIZE`, :attr:`ScrewMotion.plan`): the profile's start ``t0``,
  its end, its final position ``p1``, the quintic's coefficients ``c0 .. c5``, then the
  look-ahead (s) and the nut's reflected mass (kg).
* ``tick`` (:data:`TICK_SIZE`, the phase controller's): the previous call's compression
  rate (m/s), the upper spring's stiffness ``k1`` (N/m), the screw servo's kp (N/m) and
  kd (N s/m).
* ``cmd``: a :class:`~leg_sim.rollout_types.JointCommand`'s ``block`` (rows force,
  target, velocity, kp, kd).

Units: m, m/s, m/s^2, s, N, kg.
"""

from __future__ import annotations

from numba import njit

#: ``plan`` entries (see the module doc).
T0, END, P1, C0 = 0, 1, 2, 3
AHEAD, MASS = 9, 10
PLAN_SIZE = 11
#: ``tick`` entries (see the module doc).
RATE_PREV, K1, SCREW_KP, SCREW_KD = 0, 1, 2, 3
TICK_SIZE = 4
#: A compression (m) of both slides above which a turn of their rate is the bottom.
BOTTOM_COMPRESSION = 0.005


@njit(cache=True)
def _write_setpoints(plan, t, spring_load, kp, kd, cmd, i):  # pragma: no cover - compiled
    """Drive ``i``'s set-points in ``cmd`` from the profile ``plan`` at ``t`` (s) plus the
    look-ahead: :meth:`ScrewProfile.at`'s position and velocity, the feedforward
    ``spring_load`` (N) plus ``M a``, the gains ``kp``, ``kd``."""
    t = t + plan[AHEAD]
    t0 = plan[T0]
    if t <= t0:
        p = plan[C0]
        v = plan[C0 + 1] if t == t0 else 0.0
        a = 0.0
    elif t >= plan[END]:
        p, v, a = plan[P1], 0.0, 0.0
    else:
        c0, c1, c2 = plan[C0], plan[C0 + 1], plan[C0 + 2]
        c3, c4, c5 = plan[C0 + 3], plan[C0 + 4], plan[C0 + 5]
        x = t - t0
        p = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
        v = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)))
        a = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5))
    cmd[1, i] = p
    cmd[2, i] = v
    cmd[0, i] = spring_load + plan[MASS] * a
    cmd[3, i] = kp
    cmd[4, i] = kd


@njit(cache=True)
def screw_command(plan, t, spring_load, kp, kd, cmd, i):  # pragma: no cover - compiled
    """:meth:`ScrewMotion.command`: drive ``i``'s set-points in ``cmd`` at time ``t`` (s),
    the sensed spring load ``spring_load`` (N), the servo gains ``kp``, ``kd``."""
    _write_setpoints(plan, t, spring_load, kp, kd, cmd, i)


@njit(cache=True)
def stance_tick(joint_pos, joint_vel, screw, t, bottom, tick, plan, cmd):  # pragma: no cover
    """One stance call without events: from the encoders ``joint_pos`` (hip, upper slide,
    knee, lower slide: rad, m), ``joint_vel`` (their rates) and the screw's ``screw``
    (travel m, rate m/s) at ``t`` (s), with ``bottom`` (the stance's bottom passed).
    Returns True, changing nothing, when this call reaches the bottom (the slides'
    compression rate turns negative with both compressed by more than
    :data:`BOTTOM_COMPRESSION`): the caller decides the thrust. Else stores the rate in
    ``tick`` and writes the screw's set-points (drive 2) in ``cmd``, the feedforward the
    sensed load ``k1 (upper slide + nut travel)``."""
    upper_comp = joint_pos[1]
    lower_comp = joint_pos[3]
    rate = joint_vel[1] + joint_vel[3]
    if (
        not bottom
        and tick[RATE_PREV] > 0.0 >= rate
        and upper_comp + lower_comp > BOTTOM_COMPRESSION
    ):
        return True
    tick[RATE_PREV] = rate
    spring = tick[K1] * (upper_comp + screw[0])
    _write_setpoints(plan, t, spring, tick[SCREW_KP], tick[SCREW_KD], cmd, 2)
    return False
