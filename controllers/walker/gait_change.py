"""Gait changes on command (:class:`GaitChangeController`): the walking and running
controllers' phase machines on one pair of legs, switched at the events where the two
gaits meet, through the energy level and the touchdown policy.

* Run to walk, at the first apex after the change's time: the landing leg is aimed by
  the running deadbeat (as a running landing); from its touchdown on, the legs run the
  walking phase machine and the walking deadbeat plans each touchdown, at
  :data:`TRANSITION_GAIN` until :data:`SETTLE_VLOS` VLOs in a row are settled, then at
  the gait's own. The apex's energy is the walk's excess until the first VLO measures
  one; while the excess is over :data:`SHED_WITHIN` the stance leg's screw is a damper
  on the body's rise (:class:`~controllers.walker.rise_damper.RiseDamper`,
  :data:`DAMPER_GAIN`). Measured (flat, 14 s, seeds 0-3): from 2.5 m/s asked at 3, 4, 5
  s 4, 4, 3 of 4 walk on to the end, from 3 m/s 4, 4, 4 (23 of 24; the VLO energy from
  2.5 m/s asked at 4 s: 1038 -> 1017 -> 949 -> 902 -> 855 -> 809 J, from 3 m/s 1140 ->
  812 J in 7 VLOs; the last 2 s double support 0.32-0.36, no flight, beta 0.01-0.08 rad
  at the last VLOs). The landing was aimed at the walking nominal angle (69 deg) before:
  21 of 24 on that grid (from 2.5 m/s at 3 s 1 of 4), and from the slow run of a walk to
  run (apex 1.05 m, 1.9 m/s) that landing came down at 1.6 m/s and braked the body to 1
  m/s (walk-run-walk back at 6 s: 1 of 4 walked on, now 3 of 4). Damper gains of 1.0-3.0
  kept 5-8 of 12 from 2.5 m/s with the walking deadbeat at its own 0.25; the deadbeat at
  0.4-0.75 for the whole walk 10 of 12. What the damper replaced: the thrust pulled
  (N/J of the excess) from the single-support VLO to liftoff; on the screw every walk
  fell 2.0-2.9 s after the switch (the pull stepped in at the VLO dropped the stance
  leg's force from 1.9 to 0.2 kN within 50 ms, the body left the ground before the
  other foot landed); ramping it in, pulling through double support or capping it did
  not help, nor did slowing the run first with it.
* Walk to run, from the change's time: (1) the walk speeds up: the push-off's energy
  goal (the return map's, or the gait's) is raised by :data:`BOOST_ENERGY` and its cap
  lifted to the running one (818 -> 832 -> 845 J, 1.13 -> 1.28 -> 1.41 m/s at the VLOs:
  two strides); (2) at the first VLO at :data:`LAUNCH_SPEED` or more the legs go to the
  running phase machine: the stance leg pushes as a running one, the swinging leg is
  aimed by the running deadbeat from that VLO taken as an apex (73 deg), and the leg
  that lifts with the body falling (no flight before the other's landing) swings one
  template flight shorter (:meth:`_fall_time`, at least :data:`MIN_SWING`); (3) the
  run's target speed starts :data:`SPEED_STEP` above the launch's and climbs that much
  an apex (from the speed met, if higher) to the run's own, its apex height and swing
  time those of :func:`~controllers.walker.run_params.run_gait_for_speed` (the slow run
  below 2 m/s, the default from 2.5). Measured (flat, seeds 0-3, ``scripts/
  walk_run_walk.py``): asked at 2 s, the launch at 3.15 s from 1.41 m/s (asked at 1, 3,
  5 s: 2.24, 4.06, 5.90 s), the first apex 1.02 m at 1.45 m/s (seed 0), 2.6 m/s by 9 s,
  no fall to 10 s (asked at 1, 2, 3 or 5 s, to 2.5 or 3 m/s: 20 of 20; flight 0.45 and
  no double support from a second after the launch); walk, run from 2 s, walk again at
  7, 8 or 10 s: 4 of 4 each walk on 6 s past it (double support 0.33-0.40 of the last 2
  s, flight 0-0.10), at 6 s (the run at 1.9 m/s, still the slow run) 3 of 4 (to 3 m/s
  the same rollouts until the ramp passes 2.5 m/s near 9 s, and 4 of 4 back at 10 s).
  Not flat (back at 8 s): on the rough courses (2 and 3 cm) 3 and 2 of 4 run on to the
  course's end; on biped_slope the launch comes on the 5 % slope up and all 4 fall 1.6
  s after it (the run alone at 2.5 m/s meets the slope at 3 m too and a rotor touches it
  at 4.5 m: running was built and measured on flat ground only).
  What each part answers (seed 0): the walking gait's raised energy alone moved nothing
  (the thrust aims at the planner's goal); launched with the swinging leg at the walking
  69 deg it landed with the body falling at 0.8 m/s, that stance braked it to 1.1 m/s
  and threw it up (1.03 m apex), the deadbeat planned a hop (82 deg) and it fell 1 s
  later; aimed at 73 deg but with the trailing leg's full 0.7 s swing, that leg was not
  out when its foot met the ground (hip at 0.81 m, falling at 1.6 m/s) and a rotor hit
  at 4.3 s. Before the slow run the run held no speed under 2.5 m/s (its swing timing
  the 3 m/s one: see :mod:`controllers.walker.run_params`), and the launch, 1.5 m/s at
  best, fell 2-3 s after it.

Those numbers were measured with the run's apex at 1.0 m from 2.5 m/s on. Since the apex
blends to 1.025 m at 2.5 m/s (:data:`~controllers.walker.run_params.APEX_BLEND_SPEEDS`;
the run at its asked speed starts with that speed's apex, the ramp after a launch blends
from ``run_gait``), over seeds 0-15 run to walk from 2.5 m/s asked at 3, 4 or 5 s walks
on in 48 of 48, and walk, run, walk back at 7 s in 30 of 32; with the trailing swing
capped (:data:`TRAILING_SWING_CAP`) back at 5, 6 and 7 s in 16, 16 and 32 of 16, 16 and
32 (README, "Gait changes").

Each swing keeps the timing of the gait it began under (a walking swing is 0.3 s, a
running one the run gait's), so a leg in the air at a switch is not thrown to another
path. Units: s, J, rad, m/s.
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
#: The walking VLO speed (m/s) from which a run is launched (the walk's fitted fixed
#: points end near 1.1 m/s; sped up it reaches about 1.45 m/s).
LAUNCH_SPEED = 1.35
#: The shortest swing (s) of a launch's trailing leg.
MIN_SWING = 0.3
#: The running target's climb (m/s) an apex after a launch.
SPEED_STEP = 0.1
#: How much (J) the walking energy goal is raised while a run is wanted.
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
#: Whether a running swing still in the air when the walk takes over ends on the base run
#: gait's swing time (0.6 s) where it began under the slow run's longer one. Measured
#: (flat, seeds 0-15, walk-run-walk back at 5-9 s and run-walk from 2.5 and 3 m/s at 3-5
#: s): 175 of 176 walk on, against 163 with the 0.7 s kept (back at 5 and 6 s: 16 and 16
#: of 16, against 11 and 9); capped at 0.5 s instead, 78 of 176.
TRAILING_SWING_CAP = True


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
        # The run at its asked speed has that speed's apex and swing; ``run_gait`` stays
        # the base the ramp after a launch blends from.
        running = run_gait_for_speed(run_gait, run_gait.run_speed)
        super().__init__(geometry, running)
        times = [t for t, _ in schedule]
        if any(name not in GAIT_NAMES for _, name in schedule) or start not in GAIT_NAMES:
            raise InputError(f"a gait schedule names gaits among {', '.join(GAIT_NAMES)}.")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise InputError("a gait schedule's times must increase.")
        self.gaits = {"walk": walk_gait, "run": running}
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
        #: Whether the run's target speed still climbs (after a launch), toward the run
        #: gait asked for.
        self._ramping = False
        self._run_asked = run_gait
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
            self.gait = self.gaits["walk"]  # (a speed-up asked off before its launch)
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
                if (
                    TRAILING_SWING_CAP
                    and self._swing_mode[j] == "run"
                    and self.phases[j] != "stance"
                ):
                    # A swing begun under the slow run (0.7 s) would hold the walk's first
                    # stance that long, its damper shedding ~130 J in it: it ends on the
                    # base run gait's time instead.
                    cap = self._run_asked.swing_time
                    self._swing_time[j] = min(self._swing_time[j], cap)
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
        goal = self._run_asked.run_speed
        asked = self.gait.run_speed if self._ramping else speed
        asked = min(max(asked, speed) + SPEED_STEP, goal)
        self._ramping = asked < goal
        self.gait = self.gaits["run"] = run_gait_for_speed(self._run_asked, asked)

    def _fall_time(self, alpha: float) -> float:
        """The template's fall (s) from the running apex aimed at to a touchdown at
        ``alpha`` (rad), the hip then at l0 sin(alpha)."""
        drop = self.gait.apex_height - self.slip.rest_length * math.sin(alpha)
        return math.sqrt(2.0 * max(drop, 0.0) / self.slip.gravity)
