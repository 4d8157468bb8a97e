"""The walking controller (:class:`WalkController`): one phase machine per leg and the
torso's pitch, on the biped's sensed state (:class:`leg_sim.biped_robot.BipedObservation`).

Phases of a leg (``phase`` is logged as ``<left>/<right>``):

* ``stance``: the foot is loaded. The knee is held straight against its stop; the hip
  applies this leg's share (by foot force) of the torso's pitch PD torque (a PD on pitch
  distributed over the stance legs, as in Sentis & Khatib's and Pratt's walkers' torso
  control: the hip torques sum to the torque the torso needs, less what the swing hip
  already applies); from the leg's VLO to its liftoff the thrust tops up the energy
  (``thrust_bias + thrust_gain (E* - E_vlo)``). On a known course every leg's nut also
  carries its offset for the ground (:mod:`controllers.walker.climb`): the stance leg
  lengthens going up and shortens under load going down, so that the hip walks over a
  virtual ground as over flat ground; the swing leg is shortened for the foothold ahead.
  A landing planned (at the VLO before it) ahead of a step down brakes: its nut lands
  extended by ``brake_drop`` and retracts under the load over ``brake_time``; so does
  one after a push (:meth:`WalkController._push_brake`).
* ``swing``: the foot lifted after the other leg took the load (its force fell below
  ``load`` while the other foot is loaded); the knee folds (``clearance``) and the hip
  swings the leg toward the touchdown angle, on paths smooth enough for the geared
  drives (zero rate and acceleration at both ends), with the torque that spins the
  drives' rotors along them fed forward (their reflected inertia is as large as the
  leg's own: 0.94 kg m^2 at the hip).
  On a known course, a foot lifting off less than ``stair_reach`` before a riser first
  rises: its path starts on the line from the moving hip to its liftoff point and the
  knee folds faster and deeper (``stair_knee_rise``, ``stair_clearance``); and a swing
  with a riser between its liftoff and the next foothold keeps its knee folded until
  the sole is ``stair_margin`` past that riser, then straightens (``stair_knee_fall``).
* ``extend``: the second half of the swing; the knee straightens.
* ``hold``: leg straight, held at the planned touchdown angle (world frame) until the
  foot is loaded again: touchdown then happens where the template puts it, when the hip
  has fallen to l0 sin(alpha).

At each VLO of the single stance leg (its sole passes under the hip) the touchdown angle
of the coming step comes from :class:`controllers.walker.vlo.VloPlanner`, fed the hip's
height over the virtual ground and its velocity relative to it: near stairs
:class:`controllers.walker.footholds.FootholdPlanner` then turns it so that the foot
lands in the usable stretch of a tread (``foothold_steering``).

The controller reads only what the biped senses: joint encoders, foot forces and the
torso state of the rollout's ``truth_noise`` sensing (the simulator's plus noise) or of
the state estimator, and the course map where it is given (``obs.terrain``).
"""

from __future__ import annotations

import math

from controllers.walker.climb import VirtualGround
from controllers.walker.footholds import FootholdPlanner
from controllers.walker.kinematics import knee_for_length, sole_offset
from controllers.walker.params import WalkGait
from controllers.walker.stabiliser import Stabiliser
from controllers.walker.swing import _PATH_METHODS, HIP, KNEE, THRUST, SwingLegs
from controllers.walker.swing_path import mid_swing_start as mid_swing_start  # re-exported
from controllers.walker.swing_path import swing_fold
from controllers.walker.vlo import VloPlanner
from controllers.walker.walk_core import CORE_METHODS, CompiledWalk
from leg_sim.biped_robot import BipedGeometry, BipedObservation
from leg_sim.rollout_types import JointCommand
from leg_sim.templates.walker import WalkerParams

#: The thrust screw's servo at the nut (N/m, N s/m): against the ~74 kg of rotor inertia
#: the screw reflects, 450 rad/s at a damping ratio of 0.75; under a 1.5 kN leg load the
#: nut droops 0.1 mm (4 N of thrust). Measured on the 2 cm rough course (10 seeds): 10
#: walks complete at these gains and at (2e7, 4e4), 8-9 at (3e6-1e8, 2.5e4-1.5e5).
SCREW_KP, SCREW_KD = 1.5e7, 5.0e4
#: Knee set-point in stance (rad): slightly past straight, so it rests on its stop.
STANCE_KNEE = -0.05


class WalkController(CompiledWalk, SwingLegs):
    """Walks the biped (see the module doc). ``geometry``: the biped's own build
    (:meth:`BipedGeometry.of`); ``gait``: the settings (:class:`WalkGait`)."""

    #: The swing path in the compiled kernel (False: in Python, its reference; same bits).
    compiled_swing = True

    def __init__(self, geometry: BipedGeometry, gait: WalkGait | None = None):
        self.geometry = geometry
        self.gait = gait or WalkGait()
        self.template = WalkerParams(
            mass=geometry.mass,
            stiffness=geometry.series_stiffness,
            rest_length=geometry.rest_length,
            gravity=geometry.gravity,
        )
        self.planner = VloPlanner(self.template, self.gait)
        self.command = JointCommand(6)
        self.phases = ["stance", "swing"]
        self.phase = "stance/swing"
        self.alpha = self.gait.alpha0
        self._past_vlo = [False, False]
        self._push_start = [math.inf, math.inf]
        self._lift_time = [0.0, 0.0]
        self._lift_angle = [0.0, 0.0]
        #: Where each leg's sole lifted off (x m, depth below the hip m) and whether a
        #: riser stood close ahead of it (the swing then lifts the foot first).
        self._lift_foot = [(0.0, 1.0), (0.0, 1.0)]
        self._stair_lift = [False, False]
        #: The riser (x m) each swinging leg's sole must pass before its knee straightens
        #: (None: no riser in its way), and when (s) the sole passed it.
        self._riser: list[float | None] = [None, None]
        self._crossed = [math.inf, math.inf]
        self._vlo_energy = self.gait.energy
        #: Each leg's sole offset this control period (:meth:`_offset`) and its time (s).
        self._offsets: list[tuple[float, float] | None] = [None, None]
        self._offsets_time = math.nan
        #: The observation of this control period (the nut offsets read the hip's state).
        self._obs: BipedObservation | None = None
        #: The knee fold (rad) that shortens the leg by the gait's clearance.
        self._fold = swing_fold(geometry, self.gait)
        #: The deeper fold (rad) of a swing that lifts off before a riser.
        self._stair_fold = knee_for_length(
            geometry, geometry.rest_length - self.gait.stair_clearance
        )
        #: Each leg's nut offset for the ground ahead (:mod:`controllers.walker.climb`).
        self.ground = VirtualGround(
            retract_time=self.gait.retract_time, brake_time=self.gait.brake_time
        )
        #: Steers each foothold on stairs into the usable part of its tread.
        self.footholds = FootholdPlanner()
        #: (VLO time s, brake m) of each landing braked after a push (:meth:`_push_brake`).
        self.push_brakes: list[tuple[float, float]] = []
        #: The compiled swing path where this class's is the walking one's.
        own = [getattr(type(self), n) is getattr(WalkController, n) for n in _PATH_METHODS]
        self._compiled_swing = self.compiled_swing and all(own)
        #: (thigh m, shank m, hip and knee rotor inertias kg m^2) for the kernel.
        self._legs = (geometry.thigh, geometry.shank, geometry.hip_rotor_inertia,
                      geometry.knee_rotor_inertia)  # fmt: skip
        #: The control period compiled where these methods are this class's own.
        own = all(getattr(type(self), n) is _OWN[n] for n in CORE_METHODS)
        self._core_setup(own, (STANCE_KNEE, SCREW_KP, SCREW_KD))

    # -- the controller protocol ---------------------------------------------------------
    def reset(self, obs: BipedObservation) -> None:
        """The leg reaching lower stands (it carries the load as the run starts, even if its
        sensor has not yet read it), the other swings; a VLO now when the stance sole is
        under the hip."""
        reach = [-self._offset(obs, i)[1] for i in (0, 1)]
        stance = 0 if reach[0] >= reach[1] else 1
        self.phases = ["swing", "swing"]
        self.phases[stance] = "stance"
        swing = 1 - stance
        # The swing leg is taken as halfway along its path: its thigh's angle now is the
        # path's middle, half a swing time after it lifted off.
        dx, dz = self._offset(obs, swing)
        self._lift_angle[swing] = 2.0 * math.atan2(dx, -dz) - (math.pi / 2 - self.alpha)
        self._lift_time[swing] = obs.time - 0.5 * self.gait.swing_time
        stance_x = float(obs.body_pos[0]) + self._offset(obs, stance)[0]
        self.ground.start(obs.terrain, stance, stance_x)
        if abs(self._offset(obs, stance)[0]) < 0.01:
            self._vlo(obs, stance, reach[stance])
        if self._core_on:
            self._core_load()

    def act(self, obs: BipedObservation) -> JointCommand:
        """The drive command for this control period."""
        if self._core_on:
            return self._core_act(obs)
        self._obs = obs
        self._advance_phases(obs)
        cmd = self.command
        swing_torque = 0.0
        for i in (0, 1):
            if self.phases[i] != "stance":
                swing_torque += self._swing(obs, i)
        stance = [i for i in (0, 1) if self.phases[i] == "stance"]
        need = -(self.gait.pitch_kp * obs.pitch + self.gait.pitch_kd * obs.pitch_rate)
        total = sum(max(obs.force(i), 1.0) for i in stance)
        for i in stance:
            share = max(obs.force(i), 1.0) / total
            self._stance(i, share * (need - self.gait.swing_share * swing_torque), obs.time)
        self.phase = "/".join(self.phases)
        cmd.changed()
        return cmd

    # -- phases --------------------------------------------------------------------------
    def _offset(self, obs: BipedObservation, i: int) -> tuple[float, float]:
        """Leg ``i``'s sole from the hip (forward m, down m; :func:`sole_offset`), worked
        out once a control period (the phases and the torque ask several times)."""
        if self._offsets_time != obs.time:
            self._offsets_time = obs.time
            self._offsets = [None, None]
        cached = self._offsets[i]
        if cached is None:
            # Python floats (numpy scalars' arithmetic is slow): everything downstream is.
            hip, upper, knee, lower = obs.joint_pos[i].tolist()
            cached = sole_offset(self.geometry, hip, upper, knee, lower, obs.pitch)
            self._offsets[i] = cached
        return cached

    def _advance_phases(self, obs: BipedObservation) -> None:
        load = self.gait.load
        loaded = [obs.force(i) > load for i in (0, 1)]
        for i in (0, 1):
            other = 1 - i
            dx, dz = self._offset(obs, i)
            phase = self.phases[i]
            if phase == "stance":
                # Only the rear leg lifts: a front foot's touchdown bounce is no liftoff.
                if not loaded[i] and dx < 0.0 and self.phases[other] == "stance" and loaded[other]:
                    self._lift(obs, i)
                elif self.phases[other] != "stance" and not self._past_vlo[i] and dx <= 0.0:
                    self._vlo(obs, i, -dz)
            elif loaded[i] and dx > 0.0:
                self.phases[i] = "stance"
                self.ground.touch_down(i, float(obs.body_pos[0]) + dx, obs.time)
                self.footholds.landed(float(obs.body_pos[0]) + dx)
                self._past_vlo[i] = False
                self._push_start[other] = obs.time  # the rear leg's push-off begins

    def _lift(self, obs: BipedObservation, i: int) -> None:
        """Leg ``i`` leaves the ground: its swing starts from its thigh's angle now."""
        self.phases[i] = "swing"
        self._past_vlo[i] = False
        self._push_start[i] = math.inf
        self._lift_time[i] = obs.time
        dx, dz = self._offset(obs, i)
        self._lift_angle[i] = math.atan2(dx, -dz)
        foot_x = float(obs.body_pos[0]) + dx
        self._lift_foot[i] = (foot_x, -dz)
        g = self.gait
        self._stair_lift[i] = self.ground.riser_ahead(foot_x, g.stair_reach, g.stair_rise)
        self._riser[i] = None  # no footholds yet (a run's start lifts before any)
        if self.ground.feet:
            ahead = self.ground.next_foothold() + g.stair_margin
            self._riser[i] = self.ground.last_riser(foot_x, ahead, g.stair_rise)
        self._crossed[i] = math.inf
        self.ground.lift_off(i, obs.time)

    def _vlo(self, obs: BipedObservation, i: int, y: float) -> None:
        """Leg ``i``'s VLO at hip height ``y`` (m) over its sole: planned as a VLO at the
        height over the virtual ground (``y`` less the leg's nut offset) with the velocity
        relative to it (less the rate it rises at under the moving hip)."""
        vx, vz = float(obs.body_vel[0]), float(obs.body_vel[1])
        y -= self.ground.last_offset[i]
        vz -= self.ground.rise_rate(float(obs.body_pos[0]), vx)
        self._vlo_energy = self.planner.energy(y, vx, vz)
        ground, plan = self.ground, self.footholds
        steer = bool(self.gait.foothold_steering and ground.feet)
        steer = steer and plan.near_edges(ground.terrain, ground.feet[-1][0])
        brake = 0.0 if steer else self._push_brake()
        shed = brake * self.gait.push_brake_work  # J the stabiliser plans as gone
        stabilise = not steer or self._level_after_stairs()
        self.alpha = self.planner.plan(obs.time, y, vx, vz, stabilise, shed)
        brake = self.planner.landing_brake(brake)  # the push planner's after a push
        self._past_vlo[i] = True
        ground.brake = brake
        if brake > 0.0:
            self.push_brakes.append((obs.time, brake))
        if ground.terrain is not None and ground.feet:
            # A step down ahead: the coming landing brakes (climb.VirtualGround.brake).
            drop = ground.feet[-1][1] - ground.next_height()
            if drop > self.gait.stair_rise:
                ground.brake = self.gait.brake_drop
        if steer:
            energy = self._vlo_energy + self.gait.energy_offset
            beta = math.atan2(vz, vx)
            self.alpha, aim = plan.steer(ground.terrain, self.template, ground.feet[-1][0],
                                         energy, (y, beta), self.alpha)  # fmt: skip
            ground.aim(aim)

    def _level_after_stairs(self) -> bool:
        """Whether the step from this VLO is a level one past a flight of stairs (the
        gait's ``landing_stabiliser``; :mod:`~controllers.walker.params`, "Stairs"): the
        stance foothold, the one before and the next predicted within
        ``level_tolerance`` of one height, an edge within the steering's lookahead
        behind. The return map's stabiliser plans such a step (its angle then steered as
        any), where the template's deadbeat plans the other steered steps; its VLO, as
        any the stabiliser plans, joins the push planner's reference
        (:class:`~controllers.walker.push_map.PushPlanner`)."""
        g, ground = self.gait, self.ground
        return bool(g.landing_stabiliser and ground.level(g.level_tolerance)
                    and self.footholds.past_edges(ground.terrain, ground.feet[-1][0]))  # fmt: skip

    def _push_brake(self) -> float:
        """The coming landing's brake (m) after a push (:mod:`~controllers.walker.params`,
        "Pushes"): the VLO energy's excess over the return map's fixed point (less the
        raise of an energy goal asked above the walk's, as in a speed-up), if over
        ``push_gate``, over ``push_brake_work``, at most ``push_brake_max``; else 0."""
        stab, g = self.planner.stabiliser, self.gait
        if not isinstance(stab, Stabiliser):
            return 0.0
        # A walk asked to gain energy (the speed-up before a run) is not a pushed one.
        raised = max(g.energy - self.planner.gait.energy, 0.0)
        excess = self._vlo_energy - float(stab.rmap.fixed_point[2]) - raised
        return min(excess / g.push_brake_work, g.push_brake_max) if excess > g.push_gate else 0.0

    def _stance(self, i: int, hip_torque: float, time: float) -> None:
        cmd, g = self.command, self.gait
        base = 3 * i
        cmd.kp[base + HIP] = cmd.kd[base + HIP] = 0.0
        cmd.force[base + HIP] = hip_torque
        cmd.target[base + KNEE] = STANCE_KNEE
        cmd.kp[base + KNEE], cmd.kd[base + KNEE] = g.knee_kp, g.knee_kd
        cmd.force[base + KNEE] = 0.0
        thrust = rate = 0.0
        if self._past_vlo[i] and time > self._push_start[i]:
            # Push-off: the rear leg in double support, ramped in over thrust_ramp.
            deficit = self.planner.energy_goal - self._vlo_energy
            thrust = min(max(g.thrust_bias + g.thrust_gain * deficit, 0.0), g.thrust_max)
            ramp = (time - self._push_start[i]) / g.thrust_ramp
            rate = thrust / g.thrust_ramp if ramp < 1.0 else 0.0  # N/s
            thrust *= min(ramp, 1.0)
        self._thrust_command(base, thrust, rate)

    def _thrust_command(self, base: int, thrust: float, rate: float) -> None:
        """The thrust ``thrust`` (N, rising at ``rate`` N/s) at the drive slots from
        ``base`` (leg ``base // 3``'s) now: the leg's ball screw holds its nut at
        ``thrust / k1`` (the upper spring's rest length shifted as a force source's
        thrust would) plus the leg's offset for the ground (:meth:`_ground_offset`), a
        stiff servo on the nut (:data:`SCREW_KP`, :data:`SCREW_KD`) with the ramp's and
        the offset's speed as its velocity set-point."""
        cmd, k1, i, obs = self.command, self.geometry.upper_stiffness, base // 3, self._obs
        offset = offset_rate = 0.0
        if obs is not None:
            offset, offset_rate = self._ground_offset(obs, i)
        cmd.force[base + THRUST] = 0.0
        cmd.target[base + THRUST] = thrust / k1 + offset
        cmd.velocity[base + THRUST] = rate / k1 + offset_rate
        cmd.kp[base + THRUST], cmd.kd[base + THRUST] = SCREW_KP, SCREW_KD

    def _ground_offset(self, obs: BipedObservation, i: int) -> tuple[float, float]:
        """Leg ``i``'s nut offset (m) and its rate (m/s) for the ground now
        (:meth:`~controllers.walker.climb.VirtualGround.offset`)."""
        hip_x, hip_vx = float(obs.body_pos[0]), float(obs.body_vel[0])
        dx, dz = self._offset(obs, i)
        axis = -dz / max(math.hypot(dx, dz), 1e-6)  # cosine of the leg's angle from vertical
        stance = self.phases[i] == "stance"
        return self.ground.offset(i, stance, obs.time, hip_x, hip_vx, axis, self.alpha)


#: The walking controller's own methods (:data:`CORE_METHODS`), as defined here.
_OWN = {n: getattr(WalkController, n) for n in CORE_METHODS}
