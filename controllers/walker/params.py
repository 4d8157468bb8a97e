"""The walking controller's settings (:class:`WalkGait`), in one place.

The fixed point. The walker template (80 kg, 14 kN/m, l0 = 1 m) at 816 J with the
touchdown angle fixed at 69 deg has the VLO fixed point y* = 0.971 m, beta* = 0 at
1.10 m/s, and it is a stable one (return-map eigenvalues 0.80 +- 0.56 i, modulus 0.98):
the deadbeat steers toward a state the template keeps on its own, so a plan that misses
(a state outside the two-step domain, or a model error) still ends near it, and 1.1 m/s
is the walking speed asked for. Below about 815 J that fixed point turns unstable
(modulus 1.01 at 814 J, 1.10 at 810 J): the energy window is narrow.

The fit. Measured at its VLOs, the MuJoCo biped walking at a fixed 69 deg holds its
template energy (m v^2 / 2 + m g y + k (l0 - y)^2 / 2 with the measured y and v) about
4 J above the template energy whose fixed point has the same height (what the swinging
leg's own motion carries is not in the template): ``energy_offset`` = -4 J is added to
the measured energy wherever the template is run (the deadbeat's plan and the predicted
next VLO), and the thrust holds ``energy`` = 820 J measured, i.e. 816 J in the fitted
template. With the fit the template predicts the next VLO within 1.4 mm and 0.012 rad at
the fixed angle (``tests/test_biped_walk.py``).

The deadbeat's gain. The fitted template still misses the biped's next VLO by about
0.02-0.03 rad in beta, and the two-step plan amplifies that: applied in full (gain 1) or
half (0.5) the planned angle runs into its 0.15 rad bound for strides on end (at 0.5, four
of six noise seeds walked 20 s with the angle pinned at 73.3 deg and a VLO beta error of
0.11 rad rms); at ``deadbeat_gain`` = 0.25 all six walked with 0.02-0.03 rad.

The drives. Hip and knee are geared DC motors (``models/leg.xml``): their rotors'
reflected inertia (0.94 kg m^2 at the hip, 0.15 at the knee) is as large as the light
leg's own, and their current limit caps the hip at 499 N m and the knee at 200 N m. The
first swing (0.24 s, the knee folded as l0 - clearance sin(pi s), whose knee angle
leaves and reaches straight at an unbounded rate) ran both into their limits every
step and missed the template's next VLO beta by 0.043 rad rms (seed 0, 16 s; 0.023 with
the rotor inertia, delay and limits taken out of the model). ``swing_time`` = 0.30 s,
the knee's minimum-jerk fold (``knee_rise`` = ``knee_fall`` = 0.45) and the rotors'
feedforward keep the hip under 235 N m and the knee under 70 N m, the fixed-fit error at
0.022-0.030 rad (0.040-0.047 without the feedforward) and the cost of transport at 0.31
(0.53 before). Leading the set-points by the drives' 1 ms delay changed nothing
measurable; neither did a feedforward of the stance hip's rotor.

Units: J, rad, m, s, N m/rad, N m s/rad, N, N/J.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from leg_sim.validation import check_bool, check_real


@dataclass(frozen=True)
class WalkGait:
    """What the walking controller does, and how hard.

    Energy and touchdown: ``energy`` (J), the measured template energy the thrust holds
    at each VLO; ``energy_offset`` (J), the fit added to measured energies in the
    template (see the module doc); ``alpha0`` (rad from the horizontal), the nominal
    touchdown angle whose fixed point is the deadbeat's target; ``deadbeat``: plan each
    touchdown angle with the two-step deadbeat (False: always ``alpha0``);
    ``deadbeat_gain`` in [0, 1]: the fraction of the plan's change from ``alpha0`` that
    is applied (1: the plan itself; less damps what the template gets wrong);
    ``return_map``: where the biped's own VLO return map was identified for this gait
    (:mod:`controllers.walker.stabiliser`: the default walk), its LQR stabiliser sets
    each touchdown angle and the push-off's energy goal instead of the template's
    deadbeat, except on steps whose foothold is steered onto a tread but the level ones
    past stairs (``landing_stabiliser``, "Stairs" below) (False: the template's deadbeat
    everywhere; ``leg-sim walk --planner template``).

    Swing: ``swing_time`` (s), the swing path's duration from liftoff to the touchdown
    angle (a minimum-jerk path of the hip-to-sole line's angle); ``clearance`` (m), how
    much the knee shortens the leg at mid-swing, folding over the first ``knee_rise``
    and straightening over the last ``knee_fall`` of the swing (fractions);
    ``hip_kp``/``hip_kd`` and ``knee_kp``/``knee_kd``, the swing servos (N m/rad,
    N m s/rad); ``rotor_feedforward``: add the torque that accelerates the drives' rotors
    along the path (see the module doc, "The drives").

    Torso: ``pitch_kp``/``pitch_kd``, the pitch PD the stance hips apply, less
    ``swing_share`` of the swing hip's torque (0: the torso takes the swing's reaction
    and the PD corrects it; 1: the stance hips cancel it, pushing the body sideways).

    Thrust: ``thrust_bias`` (N) plus ``thrust_gain`` (N/J) times the energy deficit at
    the last VLO, capped at ``thrust_max`` (N): the rear leg's push-off in double
    support (front touchdown to liftoff), ramped in over ``thrust_ramp`` (s).
    ``load`` (N): a foot is loaded above this force.

    Fit: ``residual_gain`` in [0, 1], the weight per VLO of the online residual of the
    template's next-VLO prediction (:mod:`controllers.walker.vlo`).

    Ground: ``retract_time`` (s), how long a lifted leg's thrust-screw nut takes to
    reach its swing offset for the foothold ahead (:mod:`controllers.walker.climb`).

    Stairs (on a known course): a foot lifting off less than ``stair_reach`` (m) before
    a riser (a rise of more than ``stair_rise`` m) swings with its path anchored at its
    liftoff point, its knee folding to shorten the leg by ``stair_clearance`` (m) over
    ``stair_knee_rise`` of the swing; a swing with a riser before its foothold holds the
    fold until the sole is ``stair_margin`` (m) past it and straightens over
    ``stair_knee_fall`` (fractions of ``swing_time``); ``foothold_steering``: turn the
    touchdown angles near stairs so that each foot lands on the usable part of a tread
    (:mod:`controllers.walker.footholds`); ``brake_drop`` (m): a landing whose step
    after it drops by more than ``stair_rise`` lands with its nut extended by this
    much and retracts it under the load over ``brake_time`` (s), negative work that
    sheds the drop's energy (:mod:`controllers.walker.climb`, "The brake"). Measured on
    ``biped_stairs`` (10 seeds): all 10 complete the course at these settings, the VLO
    energy 816-837 J all the way down; 9 of 10 at a ``brake_drop`` of 0.06, 0.065, 0.075
    or 0.08 m (7 at 0.09) or a ``brake_time`` of 0.10 s, 1 of 10 at 0.15 s; without the
    brake (0) the
    hip gets to 10.32-11.92 m (the energy 833-968 J 1-3 steps down, a foot then strikes
    a riser); 5.56-6.70 m (before the brake) with a 0.04 m margin and the steering's
    span 0.08 rad; 3.60-4.39 m without the steering (0.04 m margin); 3.76-4.25 m with
    none of this. ``landing_stabiliser``: the return map's stabiliser, not the
    template's deadbeat, plans a level step past a flight of stairs (its foothold, the
    one before and the next within ``level_tolerance`` m of one height, an edge within
    the steering's lookahead behind), the steering then turning its angle as any: the
    walk comes off the climb descending over the virtual ground at -0.2 to -0.5 rad,
    which the deadbeat at ``deadbeat_gain`` carried across the landing to the first
    step down. Over noise seeds 0-159 of ``biped_stairs`` (with the steering's fallback
    slope, :data:`controllers.walker.footholds.FALLBACK_SLOPE`, before its two-step
    look window: :meth:`~controllers.walker.footholds.FootholdPlanner.target`) 158
    complete with it, 134 without; planning the approach's level steps so too (no edge
    behind asked), 143:
    15 walks struck a riser on the first treads, the climb's steering not meeting the
    state the stabiliser brings to the stairs.

    Pushes (where the return map's stabiliser plans: :mod:`controllers.walker.stabiliser`):
    a VLO whose measured energy is more than ``push_gate`` (J) above the map's fixed
    point is taken as a push (past its start the walk's own excess stays under 0.9 J on
    flat ground, noise seeds 0-19, 2.2 J on the rough course and 4.0 J on the slope,
    seeds 0-79; a 20 N s push shows 12-24 J, a 5 N s push crosses 5 J at its first VLO):
    the coming landing brakes as a stairs landing does, its nut extended by the excess
    over ``push_brake_work`` (J/m, what a brake sheds per metre of it) up to
    ``push_brake_max`` (m), and the stabiliser plans with that energy taken
    (:meth:`controllers.walker.vlo.VloPlanner.plan`'s ``shed``). Measured with one
    landing braked (seed 0, the touchdown angle the stabiliser's): unpushed, the next
    VLO's energy fell by 4.8 J at 1 cm, 9.4 J at 3 cm, 10.5 J at 5 cm and 11.1 J at 7 cm;
    20 N s pushed, by 16-19 J at 3 cm (540-620 J/m), 24-25 J at 6 cm (400 J/m); at the
    brake set by the push's own excess (24 J over at the first VLO, 4.8 cm at 500 J/m,
    6 seeds of ``scripts/walk_push_recovery.py``) by 31 J (650 J/m), the value used. The
    most that one brake sheds is set by the landing's load, which moves to the other leg
    within ~0.1 s. With the brake a 20 N s push's energy is gone within one stride; its
    recovery takes 11-12 strides (13 before) and ``--push 20 --push-time 5`` 9 (13):
    what is left is the swing of y and beta (module doc of
    :mod:`controllers.walker.stabiliser`).
    ``push_map``: from the VLO a push is detected at (the gate above) until the state is
    back near the fixed point, the push planner on the map identified from pushed walks
    (:mod:`controllers.walker.push_map`, ``models/walk_push_map.json``) sets the
    touchdown angle, the energy goal and the landing's brake in the LQR's place (False:
    the LQR and the brake above). It starts where that excess is over ``push_map_gate``
    (J): a 10 N s push's is 6-13 J within two VLOs, a 20 N s push's 6-28 J (120 probed
    pushes). Both gates stood at 6 and 9 J, over the 6.1 J of ``biped_stairs`` seed 4's
    walk after its steps down; a 5 N s push, under both, took 7-8 strides back into the
    band on the LQR alone (seeds 0-23 at mid-stance). At 5 J it takes 1-3 (120 of 120
    pushes within 4, seeds 0-23 at five push times, mean 1.74), 1 J over the slope's
    largest, and the 10 and 20 N s counts are the same; after the steps down the stairs
    walk now brakes on some seeds, and completes as often (157 of seeds 0-159).
    """

    energy: float = 820.0
    energy_offset: float = -4.0
    alpha0: float = math.radians(69.0)
    deadbeat: bool = True
    deadbeat_gain: float = 0.25
    return_map: bool = True
    swing_time: float = 0.30
    clearance: float = 0.12
    hip_kp: float = 1000.0
    hip_kd: float = 60.0
    knee_kp: float = 300.0
    knee_kd: float = 10.0
    pitch_kp: float = 300.0
    pitch_kd: float = 40.0
    swing_share: float = 0.0
    thrust_bias: float = 100.0
    thrust_gain: float = 40.0
    thrust_max: float = 1500.0
    thrust_ramp: float = 0.04
    load: float = 20.0
    rotor_feedforward: bool = True
    knee_rise: float = 0.45
    knee_fall: float = 0.45
    residual_gain: float = 0.3
    retract_time: float = 0.15
    stair_reach: float = 0.25
    stair_rise: float = 0.05
    stair_knee_rise: float = 0.25
    stair_knee_fall: float = 0.25
    stair_clearance: float = 0.12
    stair_margin: float = 0.08
    foothold_steering: bool = True
    brake_drop: float = 0.07
    brake_time: float = 0.12
    landing_stabiliser: bool = True
    level_tolerance: float = 0.01
    push_gate: float = 5.0
    push_brake_work: float = 650.0
    push_brake_max: float = 0.05
    push_map: bool = True
    push_map_gate: float = 5.0

    def __post_init__(self) -> None:
        check_real("energy", self.energy, lo=100.0, hi=5000.0)
        check_real("energy_offset", self.energy_offset, lo=-100.0, hi=100.0)
        check_real("alpha0", self.alpha0, lo=0.9, hi=1.5)
        check_real("deadbeat_gain", self.deadbeat_gain, lo=0.0, hi=1.0)
        check_real("residual_gain", self.residual_gain, lo=0.0, hi=1.0)
        check_real("knee_rise", self.knee_rise, lo=0.05, hi=1.0)
        check_real("knee_fall", self.knee_fall, lo=0.05, hi=1.0)
        check_real("swing_time", self.swing_time, lo=0.05, hi=1.0)
        check_real("clearance", self.clearance, lo=0.0, hi=0.4)
        check_real("stair_clearance", self.stair_clearance, lo=0.0, hi=0.4)
        check_real("stair_margin", self.stair_margin, lo=0.0, hi=0.3)
        check_real("swing_share", self.swing_share, lo=0.0, hi=1.0)
        check_real("thrust_ramp", self.thrust_ramp, lo=0.001, hi=1.0)
        check_real("retract_time", self.retract_time, lo=0.01, hi=1.0)
        check_real("stair_reach", self.stair_reach, lo=0.0, hi=1.0)
        check_real("stair_rise", self.stair_rise, lo=0.0, hi=0.5)
        check_real("stair_knee_rise", self.stair_knee_rise, lo=0.05, hi=1.0)
        check_real("stair_knee_fall", self.stair_knee_fall, lo=0.05, hi=1.0)
        check_real("brake_drop", self.brake_drop, lo=0.0, hi=0.1)
        check_real("brake_time", self.brake_time, lo=0.01, hi=1.0)
        check_real("level_tolerance", self.level_tolerance, lo=0.0, hi=0.03)
        for f in fields(self):
            if f.type in ("bool", bool):  # a switch: True or False, not a truthy value
                check_bool(f.name, getattr(self, f.name))
        check_real("push_gate", self.push_gate, lo=0.0, hi=1000.0)
        check_real("push_brake_work", self.push_brake_work, lo=1.0, hi=1e5)
        check_real("push_brake_max", self.push_brake_max, lo=0.0, hi=0.1)
        check_real("push_map_gate", self.push_map_gate, lo=0.0, hi=1000.0)
        for name in ("hip_kp", "hip_kd", "knee_kp", "knee_kd", "pitch_kp", "pitch_kd",
                     "thrust_bias", "thrust_gain", "thrust_max", "load"):  # fmt: skip
            check_real(name, getattr(self, name), lo=0.0, hi=1e5)
