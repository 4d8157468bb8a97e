"""The walking controller's swing path: the knee's fold (:func:`swing_fold`), a swing's
state halfway along it (:func:`mid_swing_start`), and the path as one compiled kernel
(:func:`swing_command`):
:meth:`controllers.walker.swing.SwingLegs._swing` evaluates the path three
times a control period (now and one :data:`~controllers.walker.swing.RATE_STEP`
either side, for its rates and accelerations), ~30 us of Python arithmetic; this takes
~2 us. The arithmetic is :meth:`WalkController._swing_targets`'s and
:func:`controllers.walker.kinematics.hip_for_leg_angle`'s, written out in the same order
(Python's ``min``/``max`` as :func:`_py_min`/:func:`_py_max`, which keep their argument
order on ties and signed zeros): the same bits, which ``tests/test_biped_kernels.py``
checks against the Python path.

Units: s, rad, rad/s, m; inertias kg m^2.
"""

from __future__ import annotations

import math

from numba import njit

from controllers.walker.kinematics import hip_for_leg_angle, knee_for_length
from controllers.walker.params import WalkGait
from leg_sim.biped_robot import BipedGeometry

#: Phase codes :func:`swing_command` returns, in this order.
PHASES = ("hold", "swing", "extend")
#: The anchor of a path that is not anchored to its liftoff point.
FREE = (False, 0.0, 0.0, 0.0, 0.0, 1.0)


def mid_swing_start(geometry: BipedGeometry, gait: WalkGait) -> tuple[float, float]:
    """(hip angle rad, hip rate rad/s) of a leg halfway along its swing path with the
    torso upright, as :meth:`WalkController.reset` takes a swinging leg at the start: the
    knee at the swing's fold (:func:`swing_fold`), the sole line vertical, turning at the
    minimum-jerk path's middle rate toward the touchdown angle ``gait.alpha0`` (the
    path's sweep, twice what is left of it, times 1.875 / ``swing_time``)."""
    knee = swing_fold(geometry, gait)
    hip = hip_for_leg_angle(geometry, math.pi / 2, knee, 0.0)
    left = math.pi / 2 - gait.alpha0
    return hip, 1.875 * 2.0 * left / gait.swing_time


def swing_fold(geometry: BipedGeometry, gait: WalkGait) -> float:
    """The knee angle (rad) of mid-swing: the fold that shortens the leg by
    ``gait.clearance``."""
    return knee_for_length(geometry, geometry.rest_length - gait.clearance)


@njit(cache=True, inline="always")
def _py_min(a, b):  # pragma: no cover - compiled
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@njit(cache=True, inline="always")
def _py_max(a, b):  # pragma: no cover - compiled
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


@njit(cache=True, inline="always")
def _min_jerk(u):  # pragma: no cover - compiled
    u = _py_min(_py_max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


@njit(cache=True, inline="always")
def _path(time, path, anchor, l1, l2):  # pragma: no cover - compiled
    """(thigh angle rad, knee rad, phase code) of the swing path ``path`` at ``time``."""
    lift_time, swing_time, final, start, fold, knee_rise, knee_fall, end = path
    anchored, hip_x, hip_vx, obs_time, foot_x, depth = anchor
    s = _py_min(_py_max((time - lift_time) / swing_time, 0.0), 1.0)
    blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    if anchored:
        start = math.atan2(foot_x - (hip_x + hip_vx * (time - obs_time)), depth)
    angle = start + (final - start) * blend
    rise = _min_jerk(s / knee_rise)
    fall = _min_jerk((end - time) / (knee_fall * swing_time))
    knee = fold * _py_min(rise, fall)
    phase = 0 if time >= end else (1 if s < 0.5 else 2)
    alpha = math.pi / 2 - angle
    behind = math.atan2(l2 * math.sin(knee), l1 + l2 * math.cos(knee))
    return (math.pi / 2 - alpha) + behind + 0.0, knee, phase


@njit(cache=True)
def swing_command(time, h, path, anchor, legs, pitch, pitch_rate, rotor):  # pragma: no cover
    """The swing servo's set-points at ``time`` (s): (hip target rad, hip rate rad/s, hip
    rotor torque N m, knee target rad, knee rate rad/s, knee rotor torque N m, phase code
    of :data:`PHASES`).

    ``path``: (liftoff time s, swing time s, final sole-line angle rad, start angle rad,
    knee fold rad, knee rise and fall fractions, the time s the knee is straight again);
    ``anchor``: (whether the start is anchored to the liftoff point, hip x m, hip vx m/s,
    the reading's time s, the liftoff sole's x m and depth m); ``legs``: (thigh m, shank
    m, hip and knee rotor inertias kg m^2); ``h``: the finite-difference step (s);
    ``rotor``: 1.0 to feed the rotors' torque forward, 0.0 not."""
    l1, l2, hip_inertia, knee_inertia = legs
    thigh, knee, phase = _path(time, path, anchor, l1, l2)
    thigh_b, knee_b, _ = _path(time - h, path, anchor, l1, l2)
    thigh_a, knee_a, _ = _path(time + h, path, anchor, l1, l2)
    hip_target = thigh + pitch
    hip_rate = (thigh_a - thigh_b) / (2.0 * h) + pitch_rate
    knee_rate = (knee_a - knee_b) / (2.0 * h)
    hip_spin = rotor * hip_inertia * (thigh_a - 2.0 * thigh + thigh_b) / (h * h)
    knee_spin = rotor * knee_inertia * (knee_a - 2.0 * knee + knee_b) / (h * h)
    return hip_target, hip_rate, hip_spin, knee, knee_rate, knee_spin, phase
