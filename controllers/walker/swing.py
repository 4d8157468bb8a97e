"""The swing half of :class:`controllers.walker.controller.WalkController`: the swing
leg's path (a minimum-jerk sweep of the hip-foot line, the knee folded for clearance, a
stairs lift near a riser) and its servo commands with the rotors' inertia fed forward.
A mixin: it reads and writes the walking controller's own state (``gait``, ``command``,
``ground``, each leg's liftoff record); the path is evaluated by the compiled kernel of
:mod:`controllers.walker.swing_path` unless a subclass overrides one of its methods
(:data:`_PATH_METHODS`), whose Python here is then the path (and the kernel's reference).
"""

from __future__ import annotations

import math

from controllers.walker.kinematics import hip_for_leg_angle
from controllers.walker.swing_path import FREE, PHASES, swing_command
from leg_sim.biped_robot import BipedObservation

#: Drive slots per leg in the command (the leg's hip, knee, thrust).
HIP, KNEE, THRUST = 0, 1, 2
#: Time step (s) of the finite difference that gives the swing path's rates.
RATE_STEP = 0.001
#: The methods that make the swing path (a subclass overriding one evaluates it in Python).
_PATH_METHODS = ("_swing_targets", "_swing_joints", "_anchored_start")
#: The hip's torque limit (N m) the swing torque estimate is clipped to.
HIP_LIMIT = 300.0


def _min_jerk(u: float) -> float:
    """The minimum-jerk blend 10 u^3 - 15 u^4 + 6 u^5 of ``u`` clipped to [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


class SwingLegs:
    """The swing leg's path and commands (see the module doc); mixed into
    :class:`~controllers.walker.controller.WalkController`."""

    def _swing(self, obs: BipedObservation, i: int) -> float:
        """Command leg ``i`` along its swing path (the hip and knee servos track the
        path's joint angles with its rates and, with ``rotor_feedforward``, the torque
        that accelerates the drives' rotors along it: reflected inertia times the path's
        acceleration, by central differences); return the hip torque (N m) its servo
        applies now (estimated from the readings)."""
        cmd, g, geo, base = self.command, self.gait, self.geometry, 3 * i
        t, h = obs.time, RATE_STEP
        riser = self._riser[i]
        if riser is not None and self._crossed[i] == math.inf:
            if float(obs.body_pos[0]) + self._offset(obs, i)[0] > riser + g.stair_margin:
                self._crossed[i] = t
        rotor = 1.0 if g.rotor_feedforward else 0.0
        if self._compiled_swing:
            path, anchor, pitch = *self._swing_inputs(i), (obs.pitch, obs.pitch_rate)
            out = swing_command(t, h, path, anchor, self._legs, *pitch, rotor)
            hip_target, hip_rate, hip_spin, knee, knee_rate, knee_spin, code = out
            self.phases[i] = PHASES[code]
        else:  # a subclass's own path (``_swing_targets``): evaluated in Python
            thigh, knee, phase = self._swing_joints(i, t)
            thigh_b, knee_b, _ = self._swing_joints(i, t - h)
            thigh_a, knee_a, _ = self._swing_joints(i, t + h)
            self.phases[i] = phase
            hip_target = thigh + obs.pitch
            hip_rate = (thigh_a - thigh_b) / (2.0 * h) + obs.pitch_rate
            knee_rate = (knee_a - knee_b) / (2.0 * h)
            hip_spin = rotor * geo.hip_rotor_inertia * (thigh_a - 2.0 * thigh + thigh_b) / (h * h)
            knee_spin = rotor * geo.knee_rotor_inertia * (knee_a - 2.0 * knee + knee_b) / (h * h)
        hip_force = g.hip_kd * hip_rate + hip_spin
        cmd.target[base + HIP] = hip_target
        cmd.kp[base + HIP], cmd.kd[base + HIP] = g.hip_kp, g.hip_kd
        cmd.force[base + HIP] = hip_force
        cmd.target[base + KNEE] = knee
        cmd.kp[base + KNEE], cmd.kd[base + KNEE] = g.knee_kp, g.knee_kd
        cmd.force[base + KNEE] = g.knee_kd * knee_rate + knee_spin
        self._thrust_command(base, 0.0, 0.0)
        q0, v0 = obs.joint_pos.item(i, 0), obs.joint_vel.item(i, 0)
        torque = hip_force + g.hip_kp * (hip_target - q0) - g.hip_kd * v0
        return min(max(torque, -HIP_LIMIT), HIP_LIMIT)

    def _swing_inputs(self, i: int) -> tuple[tuple, tuple]:
        """Leg ``i``'s swing (path, anchor) for :func:`~controllers.walker.swing_path.
        swing_command`: what :meth:`_swing_targets` and :meth:`_anchored_start` read."""
        g, obs = self.gait, self._obs
        stair = self._stair_lift[i] and obs is not None
        fold, rise, fall = self._fold, g.knee_rise, g.knee_fall
        if stair:
            fold, rise, fall = self._stair_fold, g.stair_knee_rise, g.stair_knee_fall
        end = self._lift_time[i] + g.swing_time
        if self._riser[i] is not None:
            end = max(end, self._crossed[i] + fall * g.swing_time)
        final = math.pi / 2 - self.ground.landing(self.alpha)[0]
        path = (self._lift_time[i], g.swing_time, final, self._lift_angle[i], fold, rise, fall, end)
        if not stair:
            return path, FREE
        foot_x, depth = self._lift_foot[i]
        return path, (True, float(obs.body_pos[0]), float(obs.body_vel[0]), obs.time, foot_x, depth)

    def _swing_targets(self, i: int, time: float) -> tuple[float, float, str]:
        """Leg ``i``'s swing path at ``time``: (sole-line angle from vertical, positive
        forward, rad; knee angle, rad; phase). The angle runs a minimum-jerk path from
        where the leg lifted off to the touchdown angle in ``swing_time``; the knee
        folds to the fold that shortens the leg by ``clearance`` on a minimum-jerk rise
        over the first ``knee_rise`` of the swing and straightens on one over its last
        ``knee_fall`` (fractions of ``swing_time``; the fold held between), so it
        leaves and reaches straight with zero rate and acceleration."""
        g = self.gait
        s = min(max((time - self._lift_time[i]) / g.swing_time, 0.0), 1.0)
        final = math.pi / 2 - self.ground.landing(self.alpha)[0]
        blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        start, knee_rise, knee_fall = self._lift_angle[i], g.knee_rise, g.knee_fall
        fold = self._fold
        if self._stair_lift[i] and self._obs is not None:
            start, fold = self._anchored_start(i, time), self._stair_fold
            knee_rise, knee_fall = g.stair_knee_rise, g.stair_knee_fall
        angle = start + (final - start) * blend
        rise = _min_jerk(s / knee_rise)
        end = self._lift_time[i] + g.swing_time
        if self._riser[i] is not None:
            # Straighten only once the sole is past the riser in the way.
            end = max(end, self._crossed[i] + knee_fall * g.swing_time)
        fall = _min_jerk((end - time) / (knee_fall * g.swing_time))
        knee = fold * min(rise, fall)
        phase = "hold" if time >= end else ("swing" if s < 0.5 else "extend")
        return angle, knee, phase

    def _anchored_start(self, i: int, time: float) -> float:
        """The start of leg ``i``'s swing path at ``time`` (s) when a riser stands close
        ahead of its liftoff: the angle (rad from the vertical, positive forward) of the
        line from the hip, moving on at its measured speed, to the sole's liftoff point,
        so that the foot rises (the knee folding) before it swings forward."""
        obs = self._obs
        hip_x = float(obs.body_pos[0]) + float(obs.body_vel[0]) * (time - obs.time)
        foot_x, depth = self._lift_foot[i]
        return math.atan2(foot_x - hip_x, depth)

    def _swing_joints(self, i: int, time: float) -> tuple[float, float, str]:
        """Leg ``i``'s swing path at ``time`` in joint terms: (thigh angle in the world,
        rad, as :func:`hip_for_leg_angle` at zero pitch; knee angle, rad; phase)."""
        angle, knee, phase = self._swing_targets(i, time)
        return hip_for_leg_angle(self.geometry, math.pi / 2 - angle, knee, 0.0), knee, phase
