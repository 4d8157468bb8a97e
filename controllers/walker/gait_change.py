"""Gait changes on command (:class:`GaitChangeController`): the walking and running
controllers' phase machines on one pair of legs, switched at the events where the two
gaits meet, through the energy level and the touchdown policy.

* Run to walk, at the first apex after the change's time: the landing leg is aimed at
  the walking gait's nominal angle; from its touchdown on, the legs run the walking phase
  machine and the walking deadbeat plans each touchdown. While the measured VLO energy is
  above the walking energy the thrust pulls (``thrust_gain`` N/J of the excess, up to
  ``thrust_max``) from the single-support VLO to liftoff, shedding the running energy in
  a few steps. It does not work on the leg's series ball-screw thrust (the pull is
  the nut held at -pull / k1 by its servo). Measured with the thrust an ideal force
  source (flat, from 2.5 m/s): asked at 4 s (seeds 0-3) or 6 s (seed 0), the VLO
  energy fell from about 1035 J to the walking 818 J within 5 VLOs and the walk settled
  (no flight, double support 0.32, 1.13 m/s); asked at 3-5 s otherwise, or from 3 m/s,
  a vertical bounce stayed that the walking deadbeat, outside its domain, did not
  remove. On the screw (asked at 4 s, seeds 0-3) every walk falls 2.0-2.9 s after the
  switch: the first walking VLO has 1035-1037 J and vz 0.1 m/s, but the pull, stepped
  in at that VLO, drops the stance leg's force from about 1.9 kN to 0.2 kN within 50 ms,
  the body leaves the ground before the other foot lands and that foot's landing
  throws it up (vz 1.0-1.1 m/s at the next VLO, 990-1015 J; with the force source 0.88
  m/s and 982 J); the energy is shed (about 920 J a VLO later) but the bounce grows and
  the walk falls. Ramping the pull in (0.04-0.15 s, the nut's speed as its servo's
  set-point), pulling on through double support, up to 1.8 times the pull, or capping it
  to keep 0.3-0.9 m g on the foot left the bounce at vz 0.7-1.2 m/s at the second VLO
  and the walk fell (or a rotor touched the ground) before 14 s in every case (seeds
  0-1).
  Tried on top, with the running brake (flat, from 2.5 m/s asked at 4 s, seed 0), none
  keeps the walk: slowing the run first (the running target lowered to 1.6-2.0 m/s for
  2-4 apexes before the switch; the brake sheds the apex energy 1033 -> 944 -> 909 J
  toward 1.5 m/s, 978 J after two toward 1.8) leaves the first walking VLOs' beta at
  0.6-0.7, then -0.9 to -1.2 rad, and the walk falls 2.5-5 s after the switch with the
  pull at 0, 0.5 or 1 times its gain; a lower running apex (0.90-0.95 m) falls sooner; a
  damper-like retraction from each walking touchdown in single support (the nut ramped
  to -(5-10 N/J) x the excess over 0.1-0.25 s) falls 2-4 s after. The run cannot be
  slowed further first: at 2.0 and 2.2 m/s it falls within 3-6 s (its swing timing is
  the 3 m/s one). What stays is the landing itself: out of a flight whose apex is near
  1 m the first walking leg (69 deg) lands with the hip falling at about 1 m/s (5.6 cm
  down to l0 sin 69 deg from a 0.99 m apex), its
  stance throws it back up, and the walking deadbeat (gain 0.25 on a template whose
  fixed point is only weakly stable) does not remove a vertical motion that size.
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
  running gait.

Each swing keeps the timing of the gait it began under (a walking swing is 0.3 s, a
running one 0.6 s), so a leg in the air at a switch is not thrown to another path.
Units: s, J, rad, m/s.
"""

from __future__ import annotations

import math
from dataclasses import replace

from controllers.walker.controller import WalkController, swing_fold
from controllers.walker.params import WalkGait
from controllers.walker.run_params import RunGait
from controllers.walker.running import RunController
from controllers.walker.vlo import VloPlanner
from leg_sim.biped_robot import BipedGeometry, BipedObservation
from leg_sim.validation import InputError

GAIT_NAMES = ("walk", "run")
#: The walking VLO speed (m/s) from which a run is launched.
LAUNCH_SPEED = 1.35
#: How much (J) the walking energy target is raised while a run is wanted.
BOOST_ENERGY = 200.0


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
        if self.mode == "walk":
            WalkController._advance_phases(self, obs)
        else:
            RunController._advance_phases(self, obs)

    def _lift(self, obs: BipedObservation, i: int) -> None:
        self._swing_mode[i] = self.mode
        if self.mode == "walk":
            WalkController._lift(self, obs, i)
        else:
            RunController._lift(self, obs, i)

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
        g = self.gait
        single = self.phases[1 - i] != "stance"
        excess = self._vlo_energy - g.energy
        if excess > 0.0 and self._past_vlo[i] and single:
            # Walking again after a run: pull from the VLO to liftoff to shed the excess.
            pull = min(g.thrust_gain * excess, g.thrust_max)
            self._thrust_command(3 * i, -pull, 0.0)

    # -- the switches --------------------------------------------------------------------
    def _vlo(self, obs: BipedObservation, i: int, y: float) -> None:
        WalkController._vlo(self, obs, i, y)
        if self._wanted(obs.time) != "run":
            return
        speed = self.planner.template.vlo_speed(self._vlo_energy, y)
        if speed < LAUNCH_SPEED:
            # Speed up first: the walking thrust toward the running energy.
            walk = self.gaits["walk"]
            self.gait = replace(walk, energy=walk.energy + BOOST_ENERGY,
                                thrust_max=self.gaits["run"].thrust_max)  # fmt: skip
            return
        self._switch(obs.time, "run")
        self._step_limited = False
        self._push_start[i] = obs.time
        self._apex_energy = self.slip.energy(y, max(float(obs.body_vel[0]), 0.0))
        self._rising = False

    def _apex(self, obs: BipedObservation) -> None:
        if self._wanted(obs.time) == "walk":
            self._switch(obs.time, "walk")
            self.alpha = self.gaits["walk"].alpha0
            for j in (0, 1):
                self._past_vlo[j] = False
                self._push_start[j] = math.inf
            return
        RunController._apex(self, obs)
