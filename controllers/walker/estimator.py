"""The biped torso's state from what the biped senses: its pitch from the gyro, and a
linear Kalman filter on the hip's (x, z, vx, vz) and the accelerometer's bias (bx, bz).

Inputs each control call (``sensing="imu"`` observations,
:func:`leg_sim.biped_robot.biped_imu_spec`): the torso IMU's specific force ``accel``
(x, z along the pitching torso's axes; m/s^2, +g up at rest), its pitch rate ``gyro``
(rad/s), both legs' encoders and rates, both foot forces, the time.

* Pitch: the gyro integrated from the launch pitch (trapezoidal). Its error is the
  gyro's bias times the time plus its white noise's random walk: for the ADIS16448
  the in-run bias (stability 14.5 deg/h = 0.004 deg/s) drifts 0.08 deg (1 sd) over a
  20 s walk, < 0.1 deg, and the white noise (0.0135 deg/s/sqrt(Hz)) adds a 0.06 deg
  (1 sd) random walk; measured over 20 s walks, seeds 0-3: at most 0.14 deg (running:
  0.34 deg). No correction from the accelerometer is needed for runs of that length.
* Prediction (always): the accelerometer turned to the world by the pitch estimate,
  ``a = R(pitch) accel - g - b``, less the IMU's lever arm (it sits ``imu_height`` above
  the hip: the change of ``pitch_rate imu_height (cos pitch, -sin pitch)`` over the
  period), drives the hip: the compiled step of
  :func:`controllers.hopper.estimator_kernels.predict` (the same equations on the first six
  states). Process noise ``q_flight``/``q_stance`` (m/s^2 per call), bias random walk
  ``q_bias``.
* Measurement, per loaded foot (its touch force above ``touch_on`` for ``settle``, until
  it drops below ``touch_off``): the foot's centre is pinned to the ground and rolls on
  its sphere (radius ``foot_radius``), so the hip moves at ``(-r ds/dt, 0) - d/dt f`` and
  stands ``r - f_z`` above the ground under the foot, where ``f`` is the hip-to-foot-centre
  vector from the encoders and the pitch estimate (:func:`sole_offset`), its rate from
  the joint rates and the gyro, and ``s = hip - pitch - knee`` the shank's world angle.
  The ground: the course map's under the foot when known, blind the start's ground. The
  measurement is ``(z, vx, vz)`` with ``R = diag(sd_pos^2, sd_vel^2, sd_vel^2)``
  (:func:`controllers.hopper.estimator_kernels.measure`).

x is never measured (nothing on the ground says where the robot is): its error is the
integral of the velocity's. Units: m, m/s, m/s^2, rad, rad/s, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.hopper import estimator_kernels as kernels
from controllers.walker.kinematics import sole_offset
from leg_sim.biped_robot import BipedGeometry

#: State size: hip x, z, vx, vz; accelerometer bias x, z (world axes).
STATE_SIZE = 6
#: Step (s) of the central difference that gives the foot vector's rate.
_RATE_STEP = 1e-4


@dataclass(frozen=True)
class BipedEstimatorTuning:
    """Noise levels of the filter (SI units).

    ``q_flight``/``q_stance`` (m/s^2): sd of the acceleration model's error per call with
    no foot / a foot measured; ``sd_pos`` (m) and ``sd_vel`` (m/s): sd of one foot's
    kinematic measurement (contact compliance, rolling, encoders, the pitch estimate);
    ``touch_on``/``touch_off`` (N): foot force that starts/ends a foot's stance;
    ``settle`` (s): time above ``touch_on`` before the foot counts as pinned; ``sd0_pos``
    (m), ``sd0_vel`` (m/s): the launch state's uncertainty; ``sd0_bias`` (m/s^2): the
    accelerometer bias's (the ADIS16448's in-run bias stability, 0.25 mg); ``q_bias``
    (m/s^2/sqrt(s)): its random walk.
    """

    q_flight: float = 0.1
    q_stance: float = 0.2
    sd_pos: float = 0.003
    sd_vel: float = 0.03
    touch_on: float = 60.0
    touch_off: float = 40.0
    settle: float = 0.01
    sd0_pos: float = 0.005
    sd0_vel: float = 0.01
    sd0_bias: float = 0.0025
    q_bias: float = 1e-3


class BipedEstimator:
    """Pitch integrator and Kalman filter of the biped's hip state (see module doc).

    ``geometry``: the biped's :class:`BipedGeometry`; ``foot_radius`` (m): the sole
    sphere's; ``imu_height`` (m): the IMU above the hip along the torso's z; ``tuning``:
    :class:`BipedEstimatorTuning`. After :meth:`reset` and each :meth:`update`, ``pos``
    (x, z), ``vel`` (vx, vz), ``bias`` (m/s^2) are views of ``state``, ``pitch`` and
    ``pitch_rate`` the torso's (rad, rad/s), ``cov`` the 6 x 6 covariance and
    ``pinned`` per foot (left, right) whether it was measured.
    """

    def __init__(
        self,
        geometry: BipedGeometry,
        foot_radius: float,
        imu_height: float = 0.0,
        tuning: BipedEstimatorTuning | None = None,
    ) -> None:
        self.geometry = geometry
        self.foot_radius = float(foot_radius)
        self.imu_height = float(imu_height)
        self.tuning = tuning or BipedEstimatorTuning()
        tn = self.tuning
        self.g = float(geometry.gravity)
        self.r_meas = np.diag([tn.sd_pos**2, tn.sd_vel**2, tn.sd_vel**2])
        self._h = np.zeros((3, STATE_SIZE))
        self._h[0, 1] = self._h[1, 2] = self._h[2, 3] = 1.0
        self._y = np.zeros(3)
        self.state = np.zeros(STATE_SIZE)
        self.pos = self.state[0:2]
        self.vel = self.state[2:4]
        self.bias = self.state[4:6]
        self.cov = np.eye(STATE_SIZE)
        self.pitch = 0.0
        self.pitch_rate = 0.0
        self.pinned = [False, False]
        self._touch_time: list[float | None] = [None, None]
        self._t = 0.0
        self._lever = (0.0, 0.0)
        self._start_ground = 0.0

    def reset(
        self, o, prior: tuple[float, float, float, float, float], start_ground: float = 0.0
    ) -> None:
        """Start at ``o.time`` from the launch state ``prior`` (hip x, z, vx, vz and the
        torso pitch: m, m/s, rad); ``start_ground`` (m): the ground's height at the start
        (blind, every foothold's)."""
        tn = self.tuning
        self.state[0:4] = prior[0:4]
        self.state[4:] = 0.0
        sd0 = [tn.sd0_pos] * 2 + [tn.sd0_vel] * 2 + [tn.sd0_bias] * 2
        self.cov = np.diag(np.square(sd0))
        self.pitch = float(prior[4])
        self.pitch_rate = float(o.gyro[0])
        self.pinned = [False, False]
        self._touch_time = [None, None]
        self._t = float(o.time)
        self._lever = self._lever_velocity()
        self._start_ground = float(start_ground)

    def _lever_velocity(self) -> tuple[float, float]:
        """The IMU's velocity relative to the hip (m/s) from the pitch and its rate."""
        w = self.pitch_rate * self.imu_height
        return w * math.cos(self.pitch), -w * math.sin(self.pitch)

    def update(self, o) -> None:
        """Integrate the gyro and predict to ``o.time``, then measure each pinned foot."""
        t = float(o.time)
        dt = t - self._t
        rate = float(o.gyro[0])
        if dt > 0.0:
            self.pitch += 0.5 * (self.pitch_rate + rate) * dt
            self.pitch_rate = rate
            self._predict(o, dt)
        self.pitch_rate = rate
        self._t = t
        for side in (0, 1):
            if self._foot_pinned(side, o.force(side), t):
                self._measure(o, side)

    def _predict(self, o, dt: float) -> None:
        tn = self.tuning
        c, s = math.cos(self.pitch), math.sin(self.pitch)
        bx, bz = float(o.accel[0]), float(o.accel[1])
        lever = self._lever_velocity()
        ax = c * bx + s * bz - (lever[0] - self._lever[0]) / dt
        az = -s * bx + c * bz - self.g - (lever[1] - self._lever[1]) / dt
        self._lever = lever
        q = tn.q_stance if any(self.pinned) else tn.q_flight
        # Step 0, the midpoint rule: the plant's step measured worse here (docs/sensing.md).
        kernels.predict(self.state, self.cov, dt, ax, az, q * q, tn.q_bias**2 * dt, 0.0)

    def _foot_pinned(self, side: int, force: float, t: float) -> bool:
        """Advance foot ``side``'s touch state by its ``force`` (N) at ``t`` (s)."""
        tn = self.tuning
        if self.pinned[side]:
            if force < tn.touch_off:
                self.pinned[side] = False
                self._touch_time[side] = None
            return self.pinned[side]
        if force <= tn.touch_on:
            self._touch_time[side] = None
        elif self._touch_time[side] is None:
            self._touch_time[side] = t
        elif t - self._touch_time[side] >= tn.settle:
            self.pinned[side] = True
        return self.pinned[side]

    def foot_vector(self, o, side: int) -> tuple[float, float, float, float]:
        """Hip-to-foot-centre vector (m, world axes) of leg ``side`` and its rate (m/s)
        from the encoders, the joint rates, the pitch estimate and the gyro."""
        q, v = o.joint_pos[side], o.joint_vel[side]
        r, h = self.foot_radius, _RATE_STEP
        geo = self.geometry

        def at(k: float) -> tuple[float, float]:
            return sole_offset(
                geo, q[0] + k * v[0], q[1] + k * v[1], q[2] + k * v[2],
                q[3] + k * v[3] + r, self.pitch + k * self.pitch_rate,
            )  # fmt: skip

        fx, fz = at(0.0)
        ahead, behind = at(h), at(-h)
        return fx, fz, (ahead[0] - behind[0]) / (2 * h), (ahead[1] - behind[1]) / (2 * h)

    def _measure(self, o, side: int) -> None:
        fx, fz, fvx, fvz = self.foot_vector(o, side)
        v = o.joint_vel[side]
        shank_rate = float(v[0]) - self.pitch_rate - float(v[2])
        ground = self._start_ground
        if o.terrain is not None:
            ground = float(o.terrain(float(self.state[0]) + fx))
        y = self._y
        y[0] = ground + self.foot_radius - fz
        y[1] = -self.foot_radius * shank_rate - fvx
        y[2] = -fvz
        kernels.measure(self.state, self.cov, y, self._h, self.r_meas)
