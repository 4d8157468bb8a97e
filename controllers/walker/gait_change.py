"""Gait changes on command (:class:`GaitChangeController`): the walking and running
controllers' phase machines on one pair of legs, switched at the events where the two
gaits meet, through the energy level and the touchdown policy.

* Run to walk, at the first apex after the change's time: the landing leg is aimed at
  the walking gait's nominal angle; from its touchdown on, the legs run the walking phase
  machine and the walking deadbeat plans each touchdown, at :data:`TRANSITION_GAIN`
  until :data:`SETTLE_VLOS` VLOs in a row are settled, then at the gait's own. The apex's
  energy is the walk's excess until the first VLO measures one; while the excess is over
  :data:`SHED_WITHIN` the stance leg's screw is a damper on the body's rise
  (:class:`~controllers.walker.rise_damper.RiseDamper`, :data:`DAMPER_GAIN`).
  Measured (flat; 14 s; seeds 0-3): from 2.5 m/s asked at 4 s the VLO energy falls 1037
  -> 968 -> 889 -> 836 -> 820 J and every walk goes on to the end; at 5 s 4 of 4, at 3 s
  1 of 4 (the run still settling from its start: its first walking stance sheds 170 J
  and the energy undershoots to 795 J, where the walker's fixed point is unstable); from
  3 m/s asked at 4 s 1140 J falls to 858 J in 5 VLOs and 4 of 4 go on (13 of 16 in all).
  The walk is not a settled one within 6 s: beta swings +-0.3-0.5 rad at the VLOs (as
  after a 20 N s push on the walk) with up to 0.12 flight. Damper gains of 1.0, 2.0, 3.0
  kept 5, 8, 7 of those 12 from 2.5 m/s (1.5: 8) with the walking deadbeat at its own
  0.25; with the deadbeat at 0.4, 0.5 or 0.75 for the whole walk 10 of 12 and at 1.0 8
  (all at 1.5; back to 0.25 once settled, as here: 9 of 12, the gait's own 0.25 walks
  best once settled, see :mod:`controllers.walker.params`). Limiting each stance's
  damping to the excess (foot force x nut travel) kept 13 of 16 or fewer.
  What it replaced: the thrust pulled (``thrust_gain`` N/J of the excess, the nut held
  at -pull / k1) from the single-support VLO to liftoff; with the thrust an ideal force
  source that settled from 2.5 m/s at 818 J, but on the screw (seeds 0-3, asked at 4 s)
  every walk fell 2.0-2.9 s after the switch: the pull stepped in at the VLO dropped
  the stance leg's force from about 1.9 kN to 0.2 kN within 50 ms, the body left the
  ground before the other foot landed and that landing threw it up (vz 1.0-1.1 m/s at
  the next VLO); ramping it in (0.04-0.15 s), pulling on through double support, up to
  1.8 times the pull or capping it to keep 0.3-0.9 m g on the foot did not help.
  Slowing the run first (its target lowered to 1.6-2.0 m/s for 2-4 apexes before the
  switch; the running brake sheds 1033 -> 944 -> 909 J toward 1.5 m/s) left the first
  walking VLOs' beta at 0.6-0.7, then -0.9 to -1.2 rad with the pull, and the walk fell
  2.5-5 s after the switch; a lower running apex (0.90-0.95 m) fell sooner; the run
  itself falls at 2.0 and 2.2 m/s within 3-6 s (its swing timing is the 3 m/s one).
* Walk to run (works only partly; see below): while a run is wanted the walking
  thrust's energy target is raised by :data:`BOOST_ENERGY` and its cap lifted to the
  running one, until a VLO reaches :data:`LAUNCH_SPEED`; there the stance leg pushes as
  a running stance leg, the swinging leg finishes its walking swing, and from the first
  flight's apex the running deadbeat plans each touchdown for the energy that stance
  will add (up to ``energy_step`` per apex), so the speed climbs over a few steps. The
  walk's thrust can only extend the upper spring from its compression, about 3 cm in a
  walking stance: 3000 N from a walking VLO added 15 J, and a walking target raised to
  1000 J levels off at about 850 J (1.45 m/s, 3 % flight); running at 2.5 m/s needs
  1035 J. From the launch at 1.5 m/s (flat, seed 0, default settings) the running
  steps reach 2.8 m/s (target 2.5) or 3.3 m/s (target 3) within 2.5-3 s, but the slow
  first flights' apexes overshoot (1.1-1.2 m), the torso pitches up to 0.5-0.7 rad in
  them, and the run falls 2.5-3.2 s after the launch. With ``swing_time`` 0.5 s,
  ``energy_step`` 30 J and ``alpha_step`` 0.1 rad it keeps going for 12 s, but as a
  mix of hops and steps (apexes 1.0-1.33 m at 1.3-2.8 m/s, pitch rms 0.21 rad), no
  running gait. With the running brake, replanning and the run-to-walk damper (seed 0,
  run at 2.5 m/s asked at 3 s): the launch stance (from a VLO of 851 J) adds 0.2 m/s
  (1.46 to 1.67) but no flight; the walking swing leg lands at its 69 deg ahead of the
  body falling at 0.7 m/s, and that stance brakes it to 1.07 m/s while its push throws
  it up (vz 1.08 m/s): the first apex is 1.04 m at 1.03 m/s, the running deadbeat plans
  83-87 deg (a hop in place) and a rotor touches the ground 2 s after the launch.
  Ramping the running target up from the apex's speed (0.2 or 0.4 m/s an apex) falls at
  the same time; landing that leg at 72-81 deg keeps 1.3-1.8 m/s at the first apex but
  the run falls 0.8-2.5 s after the launch. The gap is the speeds between the walk's top
  (about 1.5 m/s) and the slowest run the running controller holds (2.5 m/s; at 2.0 m/s
  it falls within 1.4-3.2 s with ``swing_time`` 0.45, 0.5 or 0.7 s, 6.1 s with 0.6).

Each swing keeps the timing of the gait it began under (a walking swing is 0.3 s, a
running one 0.6 s), so a leg in the air at a switch is not thrown to another path.
Units: s, J, rad, m/s.
"""

from __future__ import annotations

import math
from dataclasses import replace

from controllers.walker.controller import WalkController, swing_fold
from controllers.walker.params import WalkGait
from controllers.walker.rise_damper import RiseDamper
from controllers.walker.run_params import RunGait, run_gait_for_speed
from controllers.walker.running import RunController
from controllers.walker.stabiliser import stored_stabiliser
from controllers.walker.vlo import VloPlanner
from leg_sim.biped_robot import BipedGeometry, BipedObservation
from leg_sim.validation import InputError

GAIT_NAMES = ("walk", "run")
#: The walking VLO speed (m/s) from which a run is launched.
LAUNCH_SPEED = 1.35
MIN_SWING = 0.3
SPEED_STEP = 0.1
#: How much (J) the walking energy target is raised while a run is wanted.
BOOST_ENERGY = 200.0
#: After a run: the rise damper's gain (m/s of nut per m/s of rise), the VLO energy
#: excess (J) above which it acts, the walking deadbeat's gain until the walk has
#: settled, and what settled is (this many VLOs in a row with |beta| under SETTLE_BETA
#: rad and the energy within SHED_WITHIN).
DAMPER_GAIN = 1.5
SHED_WITHIN = 20.0
TRANSITION_GAIN = 0.5
SETTLE_BETA = 0.1
SETTLE_VLOS = 3


class GaitChangeController(RunController):
    """Walks, runs and walks again on a ``schedule`` of (time s, ``"walk"`` or ``"run"``)
    changes, times increasing, starting in ``start`` (see the module doc); ``walk_gait`` and
    ``run_gait`` are the two gaits' settings."""

    def __init__(
        self,
        geometry: BipedGeometry,
        walk_gait: WalkGait,
        run_gait: RunGait,
        schedule: tuple[tuple[float, str], ...],
        start: str = "walk",
    ):
        super().__init__(geometry, run_gait)
        times = [t for t, _ in schedule]
        if any(name not in GAIT_NAMES for _, name in schedule) or start not in GAIT_NAMES:
            raise InputError(f"a gait schedule names gaits among {', '.join(GAIT_NAMES)}.")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise InputError("a gait schedule's times must increase.")
        self.gaits = {"walk": walk_gait, "run": run_gait}
        #: Each gait's mid-swing knee fold (rad).
        self._folds = {name: swing_fold(geometry, g) for name, g in self.gaits.items()}
        self.planner = VloPlanner(self.template, walk_gait)
        self.schedule = tuple((float(t), name) for t, name in schedule)
        self.mode = start
        self.gait = self.gaits[start]
        self._swing_mode = [start, start]
        self._force = (0.0, 0.0)
        self.damper = RiseDamper(DAMPER_GAIN)
        #: The torso's vertical speed (m/s) and the control period (s) last seen.
        self._rise, self._period, self._time = 0.0, 0.0, math.nan
        #: VLOs in a row that were settled since the walk took over from a run (None:
        #: not in that transition).
        self._settled: int | None = None
        #: From a walk-to-run launch to the run's first apex.
        self._launching = False
        #: Whether the run's target speed still climbs, and the run's own speed (m/s).
        self._ramping = False
        self._run_goal: float | None = None
        #: (time s, gait) of each switch made.
        self.switches: list[tuple[float, str]] = []
        if start == "walk":
            self.alpha = walk_gait.alpha0

    def _wanted(self, time: float) -> str:
        """The gait the schedule asks for at ``time`` (s)."""
        wanted = self.mode if not self.switches else self.switches[-1][1]
        for t, name in self.schedule:
            if t <= time:
                wanted = name
        return wanted

    def _switch(self, time: float, mode: str) -> None:
        self.mode = mode
        self.gait = self.gaits[mode]
        self.switches.append((time, mode))

    # -- the controller protocol ---------------------------------------------------------
    def reset(self, obs: BipedObservation) -> None:
        if self.mode == "walk":
            WalkController.reset(self, obs)
        else:
            RunController.reset(self, obs)

    # -- dispatch to the gait in force ---------------------------------------------------
    def _advance_phases(self, obs: BipedObservation) -> None:
        self._force = (obs.force(0), obs.force(1))
        self._rise = float(obs.body_vel[1])
        self._period = 0.0 if math.isnan(self._time) else obs.time - self._time
        self._time = obs.time
        if self.mode == "walk":
            before = list(self.phases)
            WalkController._advance_phases(self, obs)
            for i in (0, 1):
                if self.phases[i] == "stance" and before[i] != "stance":
                    self.damper.touchdown(i)
        else:
            RunController._advance_phases(self, obs)

    def _lift(self, obs: BipedObservation, i: int) -> None:
        self._swing_mode[i] = self.mode
        if self.mode == "walk":
            WalkController._lift(self, obs, i)
            return
        RunController._lift(self, obs, i)
        if self._launching and float(obs.body_vel[1]) < 0.0:
            # A liftoff with the body falling: the other leg lands next, with no flight
            # before it, so this leg is in the air for one flight fewer than a running one.
            fall = self._fall_time(self.alpha)
            self._swing_time[i] = max(self.gait.swing_time - 2.0 * fall, MIN_SWING)

    def _swing_targets(self, i: int, time: float) -> tuple[float, float, str]:
        mode = self._swing_mode[i]
        gait, fold = self.gait, self._fold
        self.gait, self._fold = self.gaits[mode], self._folds[mode]
        try:
            if mode == "walk":
                return WalkController._swing_targets(self, i, time)
            return RunController._swing_targets(self, i, time)
        finally:
            self.gait, self._fold = gait, fold

    def _stance(self, i: int, hip_torque: float, time: float) -> None:
        if self.mode == "run":
            RunController._stance(self, i, hip_torque, time)
            return
        WalkController._stance(self, i, hip_torque, time)
        if self._vlo_energy - self.gait.energy > SHED_WITHIN:
            # Walking again after a run: the screw gives way to the body's rise.
            nut, speed = self.damper.step(i, self._rise, self._period)
            k1 = self.geometry.upper_stiffness
            self._thrust_command(3 * i, nut * k1, speed * k1)

    # -- the switches --------------------------------------------------------------------
    def _vlo(self, obs: BipedObservation, i: int, y: float) -> None:
        WalkController._vlo(self, obs, i, y)
        if self._settled is not None:
            self._count_settled()
        if self._wanted(obs.time) != "run":
            return
        speed = self.planner.template.vlo_speed(self._vlo_energy, y)
        if speed < LAUNCH_SPEED:
            # Speed up first: the walking thrust toward the running energy.
            walk = self.gaits["walk"]
            self.gait = replace(walk, energy=walk.energy + BOOST_ENERGY,
                                thrust_max=self.gaits["run"].thrust_max)  # fmt: skip
            # The push-off aims at the planner's goal (the return map's, where it steers).
            self.planner.energy_goal = self.gait.energy
            return
        v = max(float(obs.body_vel[0]), 0.0)
        self._ramping = False
        self._ramp(v)
        self._switch(obs.time, "run")
        self._push_start[i] = obs.time
        self._rising = False
        # The leg landing next is aimed by the running deadbeat, from this VLO taken as
        # an apex (its vertical speed is about 0); the record is no apex: dropped.
        self._step_limited = False
        self._plan(obs.time, y, v, self.slip.energy(y, v))
        self.apexes.pop()
        self._step_limited = False
        self._launching = True

    def _count_settled(self) -> None:
        """After a run: count the settled VLOs; once :data:`SETTLE_VLOS` in a row are,
        the walking deadbeat goes back to its own gain."""
        last = self.planner.records[-1]
        settled = abs(last.beta) < SETTLE_BETA and abs(last.energy - self.gait.energy) < SHED_WITHIN
        self._settled = self._settled + 1 if settled else 0
        if self._settled >= SETTLE_VLOS:
            self._settled = None
            self.planner.gait = self.gaits["walk"]
            self.planner.stabiliser = stored_stabiliser(self.gaits["walk"])

    def _apex(self, obs: BipedObservation) -> None:
        if self._wanted(obs.time) == "walk":
            # The last running landing: at the running deadbeat's angle (the walking
            # nominal one, flatter, lands the body from the apex faster and brakes it).
            RunController._apex(self, obs)
            self._switch(obs.time, "walk")
            for j in (0, 1):
                self._past_vlo[j] = False
                self._push_start[j] = math.inf
            # The running energy is the walk's excess from its first stance on, and the
            # walking deadbeat steers harder until the walk has settled.
            y = float(obs.body_pos[1]) - self._ground(obs)
            self._vlo_energy = self.slip.energy(y, max(float(obs.body_vel[0]), 0.0))
            self._settled = 0
            self.planner.gait = replace(self.gaits["walk"], deadbeat_gain=TRANSITION_GAIN)
            # The return map's stabiliser is linear about the settled walk; a walk
            # still shedding a run's energy is far outside it: the template steers.
            self.planner.stabiliser = None
            return
        if self._ramping:
            self._ramp(float(obs.body_vel[0]))
        self._launching = False
        RunController._apex(self, obs)

    def _ramp(self, speed: float) -> None:
        """After a walk-to-run launch, at an apex at ``speed`` (m/s): the run's target
        speed steps :data:`SPEED_STEP` above the speed asked or met, up to the run's
        own, with the gait for that speed (:func:`run_gait_for_speed`)."""
        goal = self.gaits["run"].run_speed if self._run_goal is None else self._run_goal
        self._run_goal = goal
        asked = self.gait.run_speed if self._ramping else speed
        asked = min(max(asked, speed) + SPEED_STEP, goal)
        self._ramping = asked < goal
        self.gait = self.gaits["run"] = run_gait_for_speed(self.gaits["run"], asked)

    def _fall_time(self, alpha: float) -> float:
        """The template's fall (s) from the running apex aimed at to a touchdown at
        ``alpha`` (rad), the hip then at l0 sin(alpha)."""
        drop = self.gait.apex_height - self.slip.rest_length * math.sin(alpha)
        return math.sqrt(2.0 * max(drop, 0.0) / self.slip.gravity)
