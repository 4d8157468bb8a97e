"""Constants of the stairs foothold planning (:mod:`controllers.stairs.planner`, the
stairs search :mod:`controllers.stairs.stairs_search` and its compiled kernel
:mod:`controllers.stairs.search`): reach, apex options, angle range, lookahead."""

from __future__ import annotations

import math

#: Footholds on stairs are searched this far (m) ahead of the apex.
STAIR_REACH = 1.3
#: The apex after a landing is raised by the rise of the ground this far (m) past the foot.
NEXT_RISE_SPAN = 0.35
#: Approaching stairs up, the apex is raised for the first rise this far (m) ahead.
APPROACH_SPAN = 3.0
#: Touchdown angle (rad) of hopping in place when no step is found.
HOP_IN_PLACE_ALPHA = math.radians(88.0)
#: Largest touchdown angle (rad) a foothold moved off a stair edge may take: past the
#: vertical the foot lands behind the hip, so a slow hop near a riser speeds up.
SAFE_ALPHA_MAX = math.radians(100.0)
#: Largest miss (m/s) of the next speed for which a moved foothold is chosen by speed
#: rather than by nearness to the planned angle (a far behind-the-hip landing speeds up a
#: slow hop to several times the stairs speed, and a climb then overshoots the treads);
#: chosen by nearness, a moved foothold whose step the template predicts more than this
#: above the target speed is refused while another safe one is not, where two risers up
#: lie within STAIR_REACH of it (on the 2 cm noise row such steps, 1.2-2.0 m/s against
#: 0.5-1.0, overshot the next tread into the riser after it; onto a top landing a fast
#: step overshoots nothing).
SAFE_SPEED_MISS = 0.4
#: Foot shift (m per m/s of speed shortfall) of hopping in place.
RAIBERT_GAIN = 0.1
#: Furthest the foot may land behind the hip (fraction of l0) to brake a backward drift.
BACKWARD_BRAKE_REACH = 0.3
#: Apex targets tried after stepping down, above the nominal apex (m): the thrust can
#: remove only part of a rise's energy, so the apex may grow on the way down.
STAIR_APEX_DOWN = (0.0, 0.06, 0.12, 0.2)
#: The same on the way up: a higher apex lands harder, and the deeper compression lets
#: the thrust add the energy of a whole rise in one stance.
STAIR_APEX_UP = (0.06, 0.12, 0.2)
#: Touchdown angles (rad) a stair foothold may be reached with.
STAIR_ALPHA_MIN = 1.13
STAIR_ALPHA_MAX = 1.57  # up to a near-vertical leg: hopping on the same tread when slow
#: Stair footholds (best first) whose next hop is also evaluated.
LOOKAHEAD_CANDIDATES = 15
#: Extra apex height (m) built up before stairs up: an energy reserve for the climb.
APPROACH_RESERVE = 0.2
#: Largest height change (m) per hop on stairs (the thrust's energy per stance).
MAX_RISE_PER_HOP = 0.2
#: Share of the thrust's reach (the calibrated model's most a push adds or a pull removes
#: at the planned compression) a stairs plan may use; the rest is margin for the
#: model's error and the compression's.
ENERGY_SHARE = 0.9
#: The share a stairs plan uses when no foothold is within ENERGY_SHARE (all the thrust
#: has, into the model's margin): the plan's first fallback, and the two-hop lookahead's
#: for the hop after when its pick would stall (a climb that needs it is no dead end).
THRUST_ALL_SHARE = 1.1
#: Next apex speed (m/s) below which a stairs foothold counts as stopping the leg: when
#: every foothold found does, the planner falls back to a foothold behind the hip.
STALL_SPEED = 0.1
#: The preferred margin under a noisy state estimate: footholds closer to an edge than
#: the gains' nosing margin plus MARGIN_SDS sd of the foothold
#: (:meth:`controllers.hopper.flight_estimate.FlightEstimate.foothold_sd`) less
#: MARGIN_SLACK (the nosing margin's own room for error) score PREFERRED_WEIGHT per m
#: closer (:func:`controllers.stairs.search.edge_cost`), so the plans prefer the tread's
#: middle; the nosing margin itself stays (a hard margin that grew with the noise left
#: the narrow treads too few footholds: the fallbacks then failed more often). With
#: 2 cm / 0.1 m/s white noise on the sensed state the foothold's sd is about 1 cm, and a
#: foothold planned 6 cm before an up-riser could land 5 cm before it, where the shank
#: sweeping over the foot in stance meets the nosing.
MARGIN_SDS = 3.0
MARGIN_SLACK = 0.01
PREFERRED_WEIGHT = 40.0
#: A stairs foothold whose stance, as the template predicts it, sweeps the straight leg
#: onto the nosing of the riser up ahead is no candidate (nor a fallback's landing), and
#: one whose sweep passes within SWEEP_SDS sd of the foothold of that nosing scores
#: PREFERRED_WEIGHT per m closer (:func:`controllers.stairs.map_queries.sweep_clearance`):
#: a foot landing that much nearer the riser would meet the nosing with its shank. The
#: noise row's shank hits were footholds 5-7 cm before a riser up with a fast stance,
#: planned 0.3-1.4 cm clear and landing 1-1.7 cm nearer (the leg leaning 11-15 deg
#: forward as the compressed lower spring brings the shank down to the nosing's height).
#: A hard margin of SWEEP_SDS sd instead left climbs too few footholds (on the noise
#: row's first 91 trials it fixed 1 and broke 3 trials that completed without it).
SWEEP_SDS = 3.0
#: A flight drifting backwards faster than this (m/s) is braked by the mirrored template
#: (:mod:`controllers.stairs.brake`); slower, the forward plan's clipped speed (0) is
#: near enough. Twice the 2 cm / 0.1 m/s noise row's speed sd: a leg at rest seldom
#: reads as a drift, and the drifts that grew on human stairs had reached 0.23-0.9 m/s.
#: Where no brake is safe, a hop in place from such a drift aims at rest.
BRAKE_MIN_SPEED = 0.2
#: Drifting back faster than this (m/s), a foothold moved off a stair edge stays behind
#: the hip (ahead, it speeds the drift up).
BEHIND_MIN_SPEED = 0.05
#: Next apex speeds (m/s, still backwards, in the mirrored frame) a brake aims for in
#: turn, from BRAKE_AIM up in steps of BRAKE_SPEED_STEP to BRAKE_KEEP of the drift, until
#: its foothold is safe: slowed (the next brake goes on). Short of a full stop: on the
#: 2 cm / 0.1 m/s noise row a brake aimed at 0 left at +0.01 m/s, sd 0.21 (16 brakes),
#: and one leaving forward at 0.3-0.6 m/s met the next riser; aimed at 0.1 the row read
#: 2314 of 2400 trials against 2305 (18 fixed, 9 broken), the human stairs 284 of 300
#: against 281.
BRAKE_AIM = 0.1
BRAKE_SPEED_STEP = 0.05
BRAKE_KEEP = 0.75
