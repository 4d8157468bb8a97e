"""Phase I-III state machine and joint-level tracking for the jointed leg (seed section 4.2).

Phases (names as logged):

* ``I`` stance: the knee motor holds the knee straight (PD pushing into the straight
  stop), the hip is free (zero torque) so the leg pivots on the foot. The thrust ``F``
  (a nut travel ``F / k1`` of the series ball screw, :mod:`controllers.hopper.screw`)
  is the one the leg's calibrated stance model (:mod:`controllers.hopper.calibration`)
  says delivers the energy the deadbeat asked for (a pull when energy must go): decided
  at touchdown for the predicted bottom compression, the nut's move straddling the
  predicted bottom, and decided again at the bottom (the springs' compression rate
  turning negative) from the sensed compression; the nut returns after liftoff.
* ``IIa`` flight after liftoff: the knee rotor folds the shank while the hip drives
  the thigh to vertical (stair clearance).
* ``IIb``: swing the thigh to the touchdown angle and extend the knee.
* ``III``: straight leg held at the touchdown angle; free fall to contact.

Transitions use sensed quantities only (foot force, spring compression and rate, joint
angles, the sign of the body's vertical velocity). At liftoff the planner
(:class:`controllers.stairs.planner.FootholdPlanner`, owned by the controller) plans the
next landing, again at the apex when the flight left that plan; after each stance the
residual fit learns (:mod:`controllers.hopper.learning`). Per hop the controller records
the template's predicted next apex and the measured one (:attr:`PhaseController.hops`).
"""

from __future__ import annotations

import math

from controllers.hopper import stance_kernel as sk
from controllers.hopper.calibration import AnchorCalibration
from controllers.hopper.commands import fold_clear, fold_for, set_command
from controllers.hopper.flight_estimate import FlightEstimate
from controllers.hopper.gains import PhaseGains
from controllers.hopper.kinematics import LegKinematics
from controllers.hopper.learning import learn_from_stance
from controllers.hopper.screw import RETURN_TIME, ScrewMotion
from controllers.hopper.stance import StanceThrust, stance_tick_state
from controllers.hopper.template_fit import (
    ResidualFit,
    StanceLosses,
    WarmDeadbeat,
    slip_params_for,
)
from controllers.hopper.timing import (
    MIN_FLIGHT_SAMPLES,
    REPLAN_HEIGHT,
    REPLAN_SPEED,
    REPLAN_X,
    SAMPLE_EVERY,
    SHORT_FLIGHT,
)
from controllers.stairs.planner import FootholdPlanner
from controllers.stairs.records import HopRecord
from leg_sim.sim import JointCommand

PHASES = ("I", "IIa", "IIb", "III")


class PhaseController(StanceThrust):
    """The jointed leg's hopping controller (see the module doc).

    ``leg``: the robot's ``LegParams`` (design data a robot knows about itself);
    ``gains``: :class:`PhaseGains`; ``edges``: x positions (m) of stair nosings/risers
    to keep footholds away from (None: found from the terrain map when one is given);
    ``deadbeat``: a callable with :func:`running_deadbeat`'s signature (a
    ``RunningDeadbeatTable`` is faster); ``calibration``: the leg's
    :class:`AnchorCalibration` (default: the stored one when it is for ``leg``, else the
    uncalibrated prior); ``shank_radius`` (m): the shank's collision radius the stairs
    plans keep off the nosings (:func:`leg_sim.leg_params.shank_radius` of the compiled
    leg; None: the default design's); ``map_sd`` (m): the stated sd of a surveyed course
    map's nosing positions (0: exact), which the stairs plans keep off the nosings too.
    ``LegParams`` carries no collision geometry.
    """

    def __init__(
        self,
        leg,
        gains: PhaseGains | None = None,
        *,
        edges=None,
        deadbeat=None,
        calibration: AnchorCalibration | None = None,
        shank_radius: float | None = None,
        map_sd: float = 0.0,
    ):
        self.leg = leg
        self.calibration = calibration or AnchorCalibration.for_leg(leg)
        self._gains = gains or PhaseGains()
        self.template = slip_params_for(leg)
        self.deadbeat = deadbeat or WarmDeadbeat()
        edges = None if edges is None else sorted(float(e) for e in edges)
        #: Plans every landing; owns the terrain map and the stance energy model.
        self.planner = FootholdPlanner(
            leg,
            self.gains,
            self.template,
            self.calibration,
            self.deadbeat,
            edges,
            shank_radius=shank_radius,
            map_sd=map_sd,
        )
        self.losses = StanceLosses.for_leg(leg, self.template)
        self.fit = ResidualFit(gain=self.gains.fit_gain)
        self.phase = "III"
        self.hops: list[HopRecord] = []
        self.kinematics = LegKinematics(leg)
        self._hip_offset = self.kinematics.hip_offset
        self.phase_log: list[tuple[float, str]] = []
        self.screw = ScrewMotion(leg)  #: the thrust screw's planned nut motion
        self._tick = stance_tick_state(leg, self._gains)

    @property
    def gains(self) -> PhaseGains:
        """The controller's :class:`PhaseGains` (set: the planner plans with the new ones)."""
        return self._gains

    @gains.setter
    def gains(self, gains: PhaseGains) -> None:
        self._gains = gains
        self.planner.gains = gains
        self._set_tick_gains()

    # ----------------------------------------------------------------- protocol
    def reset(self, o) -> None:
        self.phase = "III" if o.foot_force < self.gains.touch_force else "I"
        self.phase_log = [(float(o.time), self.phase)]
        self.hops = []
        self.fit = ResidualFit(gain=self.gains.fit_gain)
        self.planner.reset(o.terrain)
        self._ground = float(o.terrain(o.body_pos[0])) if o.terrain is not None else 0.0
        self._alpha = math.radians(75.0)
        self._energy = 0.0
        self._thrust = 0.0
        self._released = True  #: the last stance's thrust has ramped out
        self.screw.reset()
        self._flight: FlightEstimate | None = None  #: this flight's CoM fit, from liftoff
        self._sampling = False  #: adding CoM samples to it (liftoff to apex)
        self._sample_in = 0  #: control calls to the next sample
        self._bottom = False
        self._tick[sk.RATE_PREV] = 0.0  # the slides' compression rate last call (m/s)
        #: this call may be a compiled stance tick: the last call was a stance call whose
        #: command is set (a thrust that is a number: its key compares equal)
        self._stance_ready = False
        self._current: HopRecord | None = None
        self._pending: HopRecord | None = None
        self._liftoff_vx = 0.0  # signed CoM speed at the last liftoff (m/s)
        self._liftoff_time = -math.inf
        self._planned = False
        #: the upper spring's compression at this stance's bottom (m)
        self._bottom_compression = math.nan
        self._impact = 0.0  #: this stance's impact loss estimate (J)
        self._damping = 0.0  #: and its damping loss estimate (J)
        self._saturated = False  #: this stance asked the thrust for more than it has
        self._work = 0.0
        self._thrust_full = 0.0
        self._fold = self.gains.fold_angle_level
        self.touchdown_errors: list[float] = []
        #: the last touchdown's time (s) and what a brush gives back (:meth:`_on_brush`);
        #: a start in stance is no brush
        self._touchdown = (-math.inf, None, self._ground, None)
        self.brushes: list[float] = []  #: touchdown times (s) of the contacts that were brushes
        self.cmd = JointCommand()
        self._cmd_key = None
        com = self.kinematics.com(o)
        self._vz_prev = com[3]
        if self.phase != "I" and com[3] <= 0.0:
            self._on_apex(o, com)  # starting at (or after) an apex: plan this flight now

    def act(self, o) -> JointCommand:
        g = self._gains
        # Fast paths: the long stretches where nothing can change (phase III away from the
        # apex, waiting for touchdown; stance between its events, one compiled call).
        ph = self.phase
        if ph == "III" and self._released:
            if o.foot_force <= g.touch_force:
                bvz = o.body_vel[1]
                if not -0.4 < bvz < 0.4:
                    self._vz_prev = float(bvz)
                    if self._sampling:
                        self._sample_flight(o, None)
                    return self.cmd
        elif ph == "I" and self._stance_ready and not self._sampling:
            # The Python below, when neither liftoff (the foot off after the bottom) nor
            # the bottom (the kernel returns True, changing nothing) is this call's: the
            # rate, the screw's set-points; the last call set the rest of the command.
            if not self._bottom or o.foot_force > g.touch_force:
                self._vz_prev = float(o.body_vel[1])
                jp, jv, sc, plan = o.joint_pos, o.joint_vel, o.screw, self.screw.plan
                if not sk.stance_tick(
                    jp, jv, sc, o.time, self._bottom, self._tick, plan, self.cmd.block
                ):
                    self.cmd.changed()
                    return self.cmd
        hip, upper_comp, knee, lower_comp = o.joint_pos.tolist()
        touching = o.foot_force > g.touch_force
        # The CoM's vertical velocity is needed only near an apex: elsewhere its sign is
        # the torso's (the swinging leg's masses move the CoM by well under 0.4 m/s).
        bvz = float(o.body_vel[1])
        if self.phase != "I" and -0.4 < bvz < 0.4:
            com = self.kinematics.com(o)
            vz = com[3]
        else:
            com = None
            vz = bvz

        self._transitions(o, hip, knee, touching, com, vz)
        # ---- joint-level set-points (the drives run the servos every physics step) --
        ph = self.phase
        if ph == "I":
            key = (ph, self._stance_thrust(o, upper_comp, lower_comp), 0.0)
            self._stance_ready = key[1] == key[1]
        else:
            self._released = o.time >= self.screw.profile.end
            if ph == "IIa":
                key = (
                    ph,
                    self._fold
                    if fold_clear(self.planner.terrain_map, self.kinematics, g, o)
                    else 0.0,
                    self._thrust,
                )
            else:
                key = (ph, math.pi / 2 - self._alpha, self._thrust)
        if key != self._cmd_key:
            self._cmd_key = key
            set_command(self.cmd, g, ph, key[1], key[2])
        spring = self.leg.k1 * (upper_comp + float(o.screw[0]))  # the load on the nut (N)
        self.screw.command(self.cmd, 2, g, float(o.time), spring)
        self.cmd.changed()
        return self.cmd

    def _transitions(self, o, hip: float, knee: float, touching: bool, com, vz: float) -> None:
        """The phase transitions of this call: touchdown, liftoff (and its plan), apex,
        the swing's IIa -> IIb -> III (sensed joint angles ``hip``, ``knee`` rad; the CoM
        ``com`` where computed, its vertical velocity ``vz`` m/s)."""
        g = self._gains
        if self.phase != "I" and touching and o.time - self._liftoff_time > g.refractory:
            self._on_touchdown(o)
        elif self.phase == "I" and not touching and self._bottom:
            if o.time - self._touchdown[0] < g.brush_time:
                self._on_brush(o)
            else:
                self._enter("IIa", o.time)
                self._released = False
                self.screw.move_to(float(o.time), 0.0, end=float(o.time) + RETURN_TIME)
                self._liftoff_time = float(o.time)
                self._planned = False
                self._fold = fold_for(self.planner.terrain_map, self.gains, float(o.body_pos[0]))
        if not self._planned and self.phase == "IIa" and o.foot_force <= 0.5 * g.touch_force:
            self._on_liftoff(o)  # ballistic from here: plan the next landing now
        elif self._sampling:
            self._sample_flight(o, com)
        if self.phase != "I" and self._vz_prev > 0.0 >= vz:
            self._on_apex(o, com if com is not None else self.kinematics.com(o))
        self._vz_prev = vz
        if (
            self.phase == "IIa"
            and abs(hip) < g.vertical_tol
            and (knee > 0.35 * self._fold or o.time - self._liftoff_time > 0.08)
        ):
            self._enter("IIb", o.time)
        target_hip = math.pi / 2 - self._alpha
        if self.phase == "IIb" and knee < g.straight_tol and abs(hip - target_hip) < g.straight_tol:
            self._enter("III", o.time)

    # ----------------------------------------------------------------- events
    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self.phase_log.append((float(t), phase))
        if self._current is not None:
            self._current.phases.append(phase)

    def _sample_flight(self, o, com) -> None:
        """Add this call's CoM (``com``, or computed when its turn comes) to the flight's
        fit; a foot touching the ground again starts the flight anew."""
        if o.foot_force > 0.5 * self._gains.touch_force:
            self._flight = FlightEstimate(self.leg.gravity, float(o.time))
        self._sample_in -= 1
        if com is None:
            if self._sample_in > 0:
                return
            com = self.kinematics.com(o)
        self._sample_in = SAMPLE_EVERY
        self._flight.add(float(o.time), com)

    def _on_apex(self, o, com) -> None:
        """Apex: record MuJoCo's apex for the hop that landed last (template-anchor check)
        and plan the landing again if the flight is not the one planned at liftoff. The
        apex state is the fit of the flight's CoM samples when there are enough of them
        (the hip x: the fitted CoM x less the leg's CoM offset now), else this sample."""
        self._sampling = False
        fl = self._flight
        fitted = fl is not None and fl.n >= MIN_FLIGHT_SAMPLES
        if fitted:
            _, cx, cz, cvx = fl.apex()
            x = cx - (com[0] - float(o.body_pos[0]))
        else:
            x, cz, cvx = float(o.body_pos[0]), com[1], com[2]
        z = cz + self._hip_offset
        v = max(0.0, cvx)
        prev = self._pending
        if prev is not None:
            prev.measured_apex = z - self._ground
            prev.measured_speed = v
            self._pending = None
        y = z - self._ground
        if fitted and self._current is not None:  # the samples' noise widens the margin
            fall = self._current.fall_time(y, self._ground, self.leg.l0, self.leg.gravity)
            self.planner.set_foothold_sd(fl.foothold_sd(fall))  # (planner.preferred_margin)
        if not self._planned:  # no liftoff plan (the start): plan from this apex
            self._plan_from(x, y, v, o)
            return
        rec = self._current
        if rec is None:
            return
        if (
            abs(y - rec.apex_height) > REPLAN_HEIGHT
            or abs(v - rec.speed) > REPLAN_SPEED
            or abs(x - rec.apex_x) > REPLAN_X
        ):
            # Not the flight planned at liftoff (the foot touched the tread again as it
            # left, or was dragged): plan this landing again from the apex it reached.
            phases = rec.phases
            self.hops.pop()
            self._plan_from(x, y, v, o)
            self._current.phases = phases
            self._current.replanned = True

    def _on_liftoff(self, o) -> None:
        """First ballistic tick after liftoff: the coming apex is known exactly (the CoM
        flies a parabola), so the fit is updated and the next landing planned now, a whole
        flight before touchdown, leaving the swing time to settle on the angle."""
        com = self.kinematics.com(o)
        cx, cz, cvx, cvz = com
        grav = self.leg.gravity
        self._flight = FlightEstimate(grav, float(o.time))
        self._flight.add(float(o.time), com)
        self._sampling = True
        self._sample_in = SAMPLE_EVERY
        t_up = max(0.0, cvz) / grav
        z = cz + 0.5 * max(0.0, cvz) ** 2 / grav + self._hip_offset
        vx = max(0.0, cvx)
        self._liftoff_vx = cvx
        x = float(o.body_pos[0]) + cvx * t_up
        prev = self._pending
        if prev is not None:
            prev.ballistic_apex = z - self._ground
            prev.ballistic_speed = vx
            prev.thrust_work, prev.bottom_compression = self._work, self._bottom_compression
            prev.loss_impact, prev.loss_damping = self._impact, self._damping
            learn_from_stance(prev, vx, self._ground, self.template, self.calibration, self.fit)
        self._plan_from(x, z - self._ground, vx, o, apex_time=float(o.time) + t_up)
        rec = self._current
        drop = rec.apex_height - (rec.landing_ground - self._ground)
        drop -= self.leg.l0 * math.sin(rec.alpha)
        if t_up + math.sqrt(2.0 * max(drop, 0.0) / grav) < SHORT_FLIGHT:
            # Too short a flight to fold the knee fully and extend it again before the
            # foot lands (the swing would still be moving at touchdown).
            self._fold = min(self._fold, self.gains.fold_angle_level)

    def _plan_from(self, x: float, y: float, vx: float, o, apex_time: float | None = None):
        stride = None
        if self.hops:
            stride = min(2.0, max(0.2, x - self.hops[-1].apex_x))
        time = float(o.time) if apex_time is None else apex_time
        rec = self.planner.plan(
            x, y, vx, time, self._ground, self.fit, stride, liftoff_vx=self._liftoff_vx
        )
        rec.phases.append(self.phase)  # the phase the plan was made in
        rec.drifting_back = self._liftoff_vx < 0.0
        self.hops.append(rec)
        self._current = rec
        self._alpha = rec.alpha
        self._planned = True
