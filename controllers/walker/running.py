"""The running controller (:class:`RunController`): the walking controller's legs and
torso on a running gait (flight and single stance, no double support), with the SLIP
template's running deadbeat choosing each touchdown angle at the flight's apex.

Phases of a leg (logged as ``<left>/<right>``, names as the walking controller's):

* ``stance``: the foot is loaded (above ``load``). The knee is held straight, the hip
  applies the torso's pitch PD (the only stance leg takes it all); from the stance's
  mid-point (the sole under the hip, about maximum compression) to liftoff the thrust
  along the upper spring tops up the energy the last apex measured
  (:class:`~controllers.walker.run_params.RunGait`): the leg's ball screw moves the
  spring's base to thrust / k1 on a ramp, the ramp's speed its nut servo's velocity
  set-point (as the walking controller commands its thrust).
* ``swing`` / ``extend`` / ``hold``: the leg left the ground when its foot unloaded
  behind the hip (the other foot need not be loaded: this is running); the knee folds
  by ``clearance`` and the hip brings the leg forward on the walking controller's
  minimum-jerk path to the touchdown angle, then holds it straight there until its foot
  is loaded again.

At each apex (no foot loaded, the torso's vertical speed turning from up to down) the
touchdown angle of the landing leg comes from
:func:`controllers.deadbeat.running.running_deadbeat` on the biped's SLIP template (its
mass, series stiffness, rest length) for the target apex height less the template's
learned miss, from the measured apex height and speed; the record of each apex
(:attr:`RunController.apexes`) keeps what the template predicted for the next one.
An apex with too much energy (a push) has the stance's nut retract under the load
instead (a brake: negative work), the template is asked for the energy that thrust or
brake will change, and a push in flight (the forward speed changing in the descent) has
the angle planned again from the flight's ballistic apex (see
:mod:`controllers.walker.run_params`, "The brake and a push").

The controller reads only what the biped senses (joint encoders, foot forces, the
torso state of the rollout's ``truth_noise`` sensing), as the walking controller does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from controllers.deadbeat.running import running_deadbeat
from controllers.walker.controller import WalkController
from controllers.walker.kinematics import sole_offset
from controllers.walker.run_params import RunGait
from controllers.walker.swing import RATE_STEP, _min_jerk
from leg_sim.biped_robot import BipedGeometry, BipedObservation
from leg_sim.templates.slip import SlipParams

#: The stance RK4 step of the controller's template map, as a multiple of the accurate
#: map's (the next apex within about 1e-9 m, several times faster).
TEMPLATE_DT_FACTOR = 8.0
#: How far (m) the learned miss may move the aimed apex from the target.
MAX_AIM_SHIFT = 0.05
#: Within this (J) of the target energy the thrust's bias learns and the template is
#: run without an energy input; further off, the plan includes the stance's energy step.
LEARN_WITHIN = 30.0
#: Apexes after one that was LEARN_WITHIN or more off before the thrust's bias learns again
#: (3: a 20 N s push's brake transient at 3 m/s; with none the bias learned it and the
#: run's speed sagged 0.1 m/s below its pre-push mean for 10 strides).
LEARN_HOLD = 3
#: A change (m/s) of the forward speed in a flight's descent that has the touchdown angle
#: planned again (only a push changes it in flight; 20 N s on the 80 kg biped: 0.25 m/s).
REPLAN_SPEED = 0.08


@dataclass(frozen=True)
class ApexRecord:
    """One measured apex: ``time`` (s), ``height`` (m, hip above the ground), ``speed``
    (m/s), ``energy`` (J, m g y + m v^2 / 2), the touchdown angle planned at it
    (``alpha``, rad), ``aim`` (m, the apex height asked of the template) and
    ``predicted`` (m, the template's next apex height for that angle; NaN when the
    deadbeat found none)."""

    time: float
    height: float
    speed: float
    energy: float
    alpha: float
    aim: float
    predicted: float


class RunController(WalkController):
    """Runs the biped (see the module doc). ``geometry``: the biped's own build;
    ``gait``: the settings (:class:`RunGait`)."""

    def __init__(self, geometry: BipedGeometry, gait: RunGait | None = None):
        gait = gait or RunGait()
        super().__init__(geometry, gait)
        self.slip = SlipParams(geometry.mass, geometry.series_stiffness,
                               geometry.rest_length, geometry.gravity)  # fmt: skip
        self.apexes: list[ApexRecord] = []
        self._rising = False
        self._miss = 0.0
        self._bias = gait.thrust_bias
        self._apex_energy = self.target_energy
        #: Apexes since the last one at least LEARN_WITHIN off the target energy.
        self._since_far = LEARN_HOLD + 1
        #: The apex speed (m/s) the touchdown angle was last planned for.
        self._planned_speed = gait.run_speed
        self._lift_rate = [0.0, 0.0]
        self._lift_knee = [0.0, 0.0]
        #: Each leg's swing duration (s): the gait's, set at its liftoff.
        self._swing_time = [gait.swing_time, gait.swing_time]
        #: Whether the next apex's angle may move at most ``alpha_step`` from the last
        #: (False after a gait change: the last angle was another gait's).
        self._step_limited = True
        self.alpha = self.nominal_alpha()

    @property
    def target_energy(self) -> float:
        """The running target's energy (J) at its apex."""
        return self.slip.energy(self.gait.apex_height, self.gait.run_speed)

    def nominal_alpha(self) -> float:
        """The template's touchdown angle (rad) of the target's own apex."""
        g = self.gait
        r = running_deadbeat(self.slip, g.apex_height, g.run_speed, 0.0, g.apex_height,
                             None, dt_factor=TEMPLATE_DT_FACTOR)  # fmt: skip
        return r.alpha if r.feasible else self.gait.alpha0

    # -- the controller protocol ---------------------------------------------------------
    def reset(self, obs: BipedObservation) -> None:
        """In flight at an apex: the leg further forward holds its touchdown angle, the
        other has just lifted off (its swing path starts now); the apex is planned now."""
        ahead = 0 if self._offset(obs, 0)[0] >= self._offset(obs, 1)[0] else 1
        behind = 1 - ahead
        self.phases = ["hold", "hold"]
        self._lift(obs, behind)
        self._lift_time[ahead] = obs.time - self.gait.swing_time
        self._apex(obs)

    # -- phases --------------------------------------------------------------------------
    def _advance_phases(self, obs: BipedObservation) -> None:
        load = self.gait.load
        for i in (0, 1):
            dx, _ = self._offset(obs, i)
            loaded = obs.force(i) > load
            if self.phases[i] == "stance":
                if not loaded and dx < 0.0:
                    self._lift(obs, i)
                elif not self._past_vlo[i] and dx <= 0.0:
                    self._past_vlo[i] = True  # mid-stance: the push-off begins
                    self._push_start[i] = obs.time
            elif loaded and dx > 0.0 and self.phases[1 - i] != "stance":
                # (A swinging foot that brushes the ground while the other leg stands is
                # no touchdown: running has no double support.)
                self.phases[i] = "stance"
                self._past_vlo[i] = False
        vz = float(obs.body_vel[1])
        if "stance" in self.phases:
            self._rising = False
        elif vz > 0.0:
            self._rising = True
        elif self._rising:
            self._rising = False
            self._apex(obs)
        else:
            self._replan_if_pushed(obs)

    def _lift(self, obs: BipedObservation, i: int) -> None:
        """Leg ``i`` leaves the ground: its swing path starts from its sole line's angle
        and rate now (the leg turns back at about v / l0 at liftoff; a path from rest
        would brake it, and the drives' rotors, at once, pitching the torso)."""
        super()._lift(obs, i)
        self._swing_time[i] = self.gait.swing_time
        q, v, h = obs.joint_pos[i], obs.joint_vel[i], RATE_STEP
        ahead = sole_offset(self.geometry, *(q + h * v), obs.pitch + h * obs.pitch_rate)
        self._lift_knee[i] = max(float(q[2]), 0.0)
        dx, dz = self._offset(obs, i)
        self._lift_rate[i] = (math.atan2(ahead[0], -ahead[1]) - math.atan2(dx, -dz)) / h

    def _swing_targets(self, i: int, time: float) -> tuple[float, float, str]:
        """Leg ``i``'s swing path at ``time`` (as the walking controller's: sole-line
        angle from vertical, positive forward, rad; knee, rad; phase), the angle on a
        quintic from the liftoff angle and rate to the touchdown angle at rest, the knee
        folding from its angle at liftoff."""
        g = self.gait
        duration = self._swing_time[i]
        s = min(max((time - self._lift_time[i]) / duration, 0.0), 1.0)
        final = math.pi / 2 - self.alpha
        blend = _min_jerk(s)
        rate_shape = s * (1.0 - s) ** 3 * (1.0 + 3.0 * s)
        start = self._lift_angle[i]
        angle = start + (final - start) * blend + self._lift_rate[i] * duration * rate_shape
        rise = _min_jerk(s / g.knee_rise)
        knee = self._fold * min(rise, _min_jerk((1.0 - s) / g.knee_fall))
        knee += self._lift_knee[i] * (1.0 - rise)  # from the knee's angle at liftoff
        phase = "hold" if s >= 1.0 else ("swing" if s < 0.5 else "extend")
        return angle, knee, phase

    def _ground(self, obs: BipedObservation) -> float:
        x = float(obs.body_pos[0])
        return 0.0 if obs.terrain is None else float(obs.terrain(x))

    def _apex(self, obs: BipedObservation) -> None:
        """Measure the apex, learn the template's miss and the thrust's bias, plan the
        touchdown angle."""
        g = self.gait
        y = float(obs.body_pos[1]) - self._ground(obs)
        v = max(float(obs.body_vel[0]), 0.0)
        energy = self.slip.energy(y, v)
        if self.apexes and math.isfinite(self.apexes[-1].predicted):
            miss = y - self.apexes[-1].predicted
            self._miss += g.apex_residual_gain * (miss - self._miss)
            deficit = self.target_energy - energy
            near = abs(deficit) < LEARN_WITHIN
            # After a far apex (a push) the next ones' deficits are the gain's transient,
            # not the bias's error: the bias learns again LEARN_HOLD apexes on.
            self._since_far = self._since_far + 1 if near else 0
            if near and self._since_far > LEARN_HOLD:
                self._bias = min(max(self._bias + g.thrust_learn * deficit, 0.0), g.thrust_max)
        self._plan(obs.time, y, v, energy)

    def _plan(self, time: float, y: float, v: float, energy: float, again: bool = False) -> None:
        """Plan the touchdown angle from an apex at height ``y`` (m) and speed ``v``
        (m/s) of ``energy`` (J); ``again``: a new plan for the flight the last apex began
        (its record keeps the measured apex, with the new plan's angle and prediction)."""
        g = self.gait
        self._planned_speed = v
        shift = min(max(self._miss, -MAX_AIM_SHIFT), MAX_AIM_SHIFT)
        aim = g.apex_height - shift
        # Far from the target energy the template is asked for the angle that reaches
        # the aim with the energy the stance's thrust will add (or its brake take) beyond
        # the losses its bias covers: thrust_work per newton, at most energy_step.
        deficit = self.target_energy - energy
        change = g.thrust_work * (self._thrust_for(energy) - self._bias)
        change = min(max(change, -g.energy_step), g.energy_step)
        speed = None
        if abs(deficit) >= LEARN_WITHIN:
            speed = math.sqrt(max(2.0 * (energy + change) / self.slip.mass
                                  - 2.0 * self.slip.gravity * aim, 0.0))  # fmt: skip
        r = running_deadbeat(self.slip, y, v, 0.0, aim, speed, dt_factor=TEMPLATE_DT_FACTOR)
        alpha = self.alpha
        if math.isfinite(r.predicted_apex):
            # A large energy error is a disturbance (a push): the angle may move further.
            step = g.alpha_step if abs(deficit) < LEARN_WITHIN else g.alpha_step_far
            step = step if self._step_limited else math.inf
            alpha = min(max(r.alpha, self.alpha - step), self.alpha + step)
        self._step_limited = True
        predicted = r.predicted_apex if alpha == r.alpha else math.nan
        self.alpha = alpha
        self._apex_energy = energy
        if again:
            self.apexes[-1] = replace(self.apexes[-1], alpha=alpha, aim=aim, predicted=predicted)
        else:
            self.apexes.append(ApexRecord(time, y, v, energy, alpha, aim, predicted))

    def _replan_if_pushed(self, obs: BipedObservation) -> None:
        """In the flight's descent: if the forward speed moved :data:`REPLAN_SPEED` or more
        from the one last planned for (nothing but a push changes it in flight), plan
        again from the flight's ballistic apex (the height now plus vz^2 / 2g), so the
        landing and the stance's thrust answer the push before the next apex."""
        vx, vz = float(obs.body_vel[0]), float(obs.body_vel[1])
        if not self.apexes or abs(vx - self._planned_speed) < REPLAN_SPEED:
            return
        y = float(obs.body_pos[1]) - self._ground(obs) + vz * vz / (2.0 * self.slip.gravity)
        vx = max(vx, 0.0)
        self._plan(obs.time, y, vx, self.slip.energy(y, vx), again=True)

    def _thrust_for(self, energy: float) -> float:
        """The stance thrust (N) after an apex of ``energy`` (J): the bias plus
        ``thrust_gain`` of the deficit, capped at ``thrust_max`` and, below, at 0 or (with
        a ``brake_max``) at minus that: the nut retracting under the leg's load."""
        g = self.gait
        thrust = self._bias + g.thrust_gain * (self.target_energy - energy)
        return min(max(thrust, -g.brake_max), g.thrust_max)

    def _stance(self, i: int, hip_torque: float, time: float) -> None:
        super()._stance(i, hip_torque, time)
        g = self.gait
        thrust = rate = 0.0
        if self._past_vlo[i]:
            thrust = self._thrust_for(self._apex_energy)
            ramp = (time - self._push_start[i]) / g.thrust_ramp
            rate = thrust / g.thrust_ramp if ramp < 1.0 else 0.0  # N/s
            thrust *= min(ramp, 1.0)
        self._thrust_command(3 * i, thrust, rate)  # the nut's servo (the leg's ball screw)
