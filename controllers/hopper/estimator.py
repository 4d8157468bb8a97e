"""The hip's state from what the leg senses: a linear Kalman filter on the hip's
(x, z, vx, vz), the accelerometer's bias (bx, bz) and the stance foot's x (fx).

Inputs each control call (``sensing="imu"`` observations): the torso IMU's specific
force ``accel`` (x, z; m/s^2, +g up at rest; the torso does not pitch, so its axes are
the world's), the joint encoders and rates, the foot's touch force, the time.

* Prediction (always): the hip accelerates at ``a = accel - g - b``, where ``accel`` is
  the IMU's mean specific force over the period ``dt`` since the last call and ``b``
  the bias estimate: ``v += a dt``, ``p += v dt + a dt (dt + h) / 2`` (``h`` the
  plant's integrator step, ``EstimatorTuning.discrete_plant``), ``b`` and ``fx``
  constant. Process noise: ``q^2 G G^T`` with ``G = [dt (dt + h)/2 I; dt I; 0]`` and ``q``
  about the accelerometer's per-sample sd (``q_flight``, ``q_stance``), plus
  ``q_bias^2 dt`` on the bias (a slow random walk).
* Measurement (stance: the touch force has stayed above ``touch_on`` for ``settle``,
  until it drops below ``touch_off``): the foot's centre is pinned to the ground and
  rolls on its sphere (radius ``r``), so the hip is at ``F - f(q) + (r (psi - psi_td),
  0)`` and moves at ``(r dpsi/dt, 0) - J(q) dq``, where ``f(q)`` is the
  hip-to-foot-centre vector from the encoders, ``J dq`` its rate from the joint rates,
  ``psi = knee - hip`` the shank's pitch and ``F`` the foot centre when the stance
  began. Its x, ``fx``, joins the state then as ``x + f_x(q)`` with the hip's variance
  (nothing on the ground says where the robot is: x stays unobserved, the stance only
  ties the hip to its foot); its height is the ground's under it plus ``r``: from the
  height map when the course is known; blind, the start's ground at the first touchdown
  and the estimate's later. The measurement is ``(x - fx, z, vx, vz)`` with
  ``R = diag(sd_pos^2, sd_pos^2, sd_vel^2, sd_vel^2)``.

The absolute height is thus re-anchored at every stance when the map is known; blind,
its error is a random walk from stance to stance. The horizontal position's error is
the integral of the velocity's. Units: m, m/s, m/s^2, s. Equations, tuning and measured
errors: ``docs/sensing.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.hopper import estimator_kernels as kernels

#: State size: hip x, z, vx, vz; accelerometer bias x, z; the stance foot centre's x, z.
_N = 8


@dataclass(frozen=True)
class EstimatorTuning:
    """Noise levels of the filter (SI units).

    ``q_flight``/``q_stance`` (m/s^2): sd of the acceleration model's error per call in
    flight (the accelerometer's white noise and its filtering) and in stance;
    ``sd_pos`` (m) and ``sd_vel`` (m/s): sd of the stance kinematic measurement (contact
    compliance, rolling, encoder noise); ``touch_on``/``touch_off`` (N): foot force that
    starts/ends a stance; ``settle`` (s): time after touchdown before the foot counts as
    pinned (the impact makes the foot bounce on its spring for about 10 ms); ``sd0_pos``
    (m), ``sd0_vel`` (m/s): the launch state's uncertainty; ``sd0_bias`` (m/s^2): the
    accelerometer bias's (the datasheet's in-run bias stability, 0.25 mg for the
    ADIS16448); ``q_bias`` (m/s^2/sqrt(s)): its random walk; ``map_sd`` (m): sd of the
    map's ground height under a foothold (its survey error and the contact's sinking);
    ``gate``: a map height more than this many
    sd from the foot's predicted height is not used (the foot is on another tread);
    ``discrete_plant``: the prediction integrates as the simulated plant does, MuJoCo's
    semi-implicit Euler at the model's timestep (each step's position advances with the
    step's end velocity; :func:`~controllers.hopper.estimator_kernels.predict`), False
    for a continuous plant (hardware). The midpoint rule on the simulator runs
    ``a timestep / 2`` per second off its positions: 2.5 mm/s in flight at 0.5 ms.
    """

    q_flight: float = 0.05
    q_stance: float = 0.05
    sd_pos: float = 0.0015
    sd_vel: float = 0.02
    touch_on: float = 30.0
    touch_off: float = 100.0
    settle: float = 0.015
    sd0_pos: float = 0.005
    sd0_vel: float = 0.01
    sd0_bias: float = 0.0025
    q_bias: float = 1e-4
    map_sd: float = 0.001
    gate: float = 4.0
    discrete_plant: bool = True


class HipEstimator:
    """Kalman filter of the hip state (see module doc).

    ``leg``: LegParams (lengths, foot radius, gravity); ``tuning``: :class:`EstimatorTuning`.
    After :meth:`reset` and each :meth:`update`, ``pos`` (x, z), ``vel`` (vx, vz) and
    ``bias`` (the accelerometer's, m/s^2) hold the estimate (views of ``state``, updated in
    place), ``cov`` the 8x8 covariance of ``state`` (hip x, z, vx, vz, bias x, z, foot
    centre x, z), ``stance`` whether the last call measured.
    """

    def __init__(self, leg, tuning: EstimatorTuning | None = None) -> None:
        self.leg = leg
        self.tuning = tuning or EstimatorTuning()
        tn = self.tuning
        self.g = float(leg.gravity)
        # Measured: x - foot x, z - foot z, vx, vz (the H of the compiled stance update).
        self.r_meas = np.diag([tn.sd_pos**2] * 2 + [tn.sd_vel**2] * 2)
        self._qa = (tn.q_flight * tn.q_flight, tn.q_stance * tn.q_stance)  # by stance
        self._qb = tn.q_bias**2  # the bias random walk's variance per second
        self._step = float(leg.timestep) if tn.discrete_plant else 0.0  # the plant's (s)
        #: What the compiled stance measurement needs (m): upper, lower length, foot radius.
        self._lengths = np.array([leg.upper_length, leg.lower_length, leg.foot_radius], dtype=float)
        self._y = np.zeros(4)  # the stance measurement, refilled in place
        self.state = np.zeros(_N)
        self.pos = self.state[0:2]
        self.vel = self.state[2:4]
        self.bias = self.state[4:6]
        self.cov = np.eye(_N)
        self.stance = False
        self._t = 0.0
        self._psi0 = 0.0  # the shank's pitch when the foot was pinned (rad)
        self.rejected = 0  #: touchdowns whose map height the gate rejected
        self._anchored = False
        self._start_ground = 0.0
        self._touch_time: float | None = None

    def reset(self, o, prior: tuple[float, float, float, float], start_ground: float = 0.0) -> None:
        """Start from the launch state ``prior`` (x, z, vx, vz of the hip) at ``o.time``;
        ``start_ground`` (m) is the ground height at the start (blind: the first
        foothold's, the frame of every later height)."""
        tn = self.tuning
        self.state[0:4] = prior
        self.state[4:] = 0.0
        sd0 = [tn.sd0_pos] * 2 + [tn.sd0_vel] * 2 + [tn.sd0_bias] * 2 + [1.0, 1.0]
        self.cov = np.diag(np.square(sd0))
        self.rejected = 0
        self._t = float(o.time)
        self.stance = False
        self._anchored = False
        self._start_ground = float(start_ground)
        self._touch_time = None

    def foot_vector(self, o) -> tuple[float, float, float, float]:
        """Hip-to-foot-centre vector (m) and its rate (m/s) from the encoders and rates
        (:func:`controllers.hopper.estimator_kernels.foot_vector`, the stance measurement's
        own kinematics)."""
        return kernels.foot_vector(o.joint_pos, o.joint_vel, self._lengths)

    def update(self, o) -> None:
        """Predict to ``o.time`` with the IMU, then measure when the foot is down (in
        stance one compiled call, :func:`~controllers.hopper.estimator_kernels.imu_step`,
        unless the foot is pinned on this call).

        The foot is down from a touch force above ``touch_on`` until it drops below
        ``touch_off`` once measured; it is pinned (measured) ``settle`` after it came
        down, and a force below ``touch_on`` before that was a brush."""
        t = float(o.time)
        dt = t - self._t
        stance = self.stance
        qa = self._qa[stance]  # the process noise of the phase the period was in
        self._t = t
        tn = self.tuning
        f = o.foot_force
        touch = self._touch_time
        if touch is None:  # (not in stance)
            if f > tn.touch_on:
                self._touch_time = t
        elif stance:
            if not f < tn.touch_off:  # (a NaN force stays in stance)
                kernels.imu_step(
                    self.state, self.cov, dt, o.accel, self.g, qa, self._qb, self._step,
                    o.joint_pos, o.joint_vel, self._lengths, self._psi0, self._y, self.r_meas,
                )  # fmt: skip
                return
            self._touch_time = None
            self.stance = False
        elif t - touch >= tn.settle:  # pinned: the prediction, the foot joining the state,
            self.stance = True  # its measurement
            kernels.imu_predict(self.state, self.cov, dt, o.accel, self.g, qa, self._qb, self._step)
            self._touchdown(o)
            self._measure(o)
            return
        elif f < tn.touch_on:
            self._touch_time = None  # a brush, not a stance
        # flight: the prediction alone (fewer arguments to pass)
        kernels.imu_predict(self.state, self.cov, dt, o.accel, self.g, qa, self._qb, self._step)

    def _touchdown(self, o) -> None:
        """Pin the foot centre: it joins the state as the hip's position plus f(q), as
        uncertain as the hip's; the ground under it (the map's, or blind the start's at the
        first touchdown) then measures its height, unless the two disagree by more than
        ``gate`` sd (the foot is on another tread than the map says there)."""
        fx, fz, _, _ = self.foot_vector(o)
        st, p = self.state, self.cov
        tn = self.tuning
        for i_hip, i_foot, offset in ((0, 6, fx), (1, 7, fz)):
            st[i_foot] = st[i_hip] + offset
            p[i_foot, :] = p[i_hip, :]
            p[:, i_foot] = p[:, i_hip]
            p[i_foot, i_foot] = p[i_hip, i_hip] + tn.sd_pos**2
        ground = None
        if o.terrain is not None:
            ground, sd = float(o.terrain(float(st[6]))), tn.map_sd
        elif not self._anchored:  # blind: the first foothold is the start's ground
            ground, sd = self._start_ground, tn.sd_pos
        self._anchored = True
        self._psi0 = o.knee - o.hip
        if ground is None:
            return
        s = p[7, 7] + sd * sd
        innovation = ground + self.leg.foot_radius - st[7]
        if innovation * innovation > tn.gate * tn.gate * s:
            self.rejected += 1
            return
        gain = p[:, 7] / s
        st += gain * innovation
        self.cov = p - np.outer(gain, p[7, :])

    def _measure(self, o) -> None:
        """The stance measurement (module doc; :meth:`foot_vector` and the foot centre's
        roll since touchdown, formed in the compiled step)."""
        kernels.stance_measure(
            self.state, self.cov, o.joint_pos, o.joint_vel, self._lengths, self._psi0,
            self._y, self.r_meas,
        )  # fmt: skip
