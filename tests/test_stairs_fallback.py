"""The stairs fallback's moved foothold (:meth:`FootholdPlanner._safe_alpha`) refuses steps
the template predicts far above the stairs' target speed where a second riser up follows.

When no target gives the running deadbeat a safe foothold, the planner moves the
touchdown angle itself. Where no angle's step reaches the apex target within
SAFE_SPEED_MISS of the target speed, it takes the nearest safe angle; that used to be
whatever its next speed, and on the 2 cm / 0.1 m/s noise row such landings sent climbs
on at 2-3 times the stairs speed into the next riser. The nearest angle whose step is not
predicted more than SAFE_SPEED_MISS above the target is taken now (the nearest one only
when every step is that fast), unless the tread past the next riser is the last: a fast
step onto a landing overshoots nothing, and is kept.
"""

from __future__ import annotations

import math

import pytest
from _courses import HUMAN_RISE, HUMAN_TOP_NOSING, HUMAN_TREAD

from controllers.stairs.params import SAFE_SPEED_MISS, STAIR_REACH
from leg_sim.commands.hop import hop
from leg_sim.commands.studies.robustness import course_for, levels
from leg_sim.terrain import Course

#: The noise row's trial (course seed [0, 0, 200], sensor-noise seed 200): on the tree
#: before this rule, the climb's last plan (apex 3.996 m, 0.51 m/s against the stairs'
#: 0.62) moved its foothold to 91.4 deg with a step predicted at 1.35 m/s, and the shank
#: hit the next nosing.
TRIAL = 200


@pytest.fixture(scope="module")
def noisy_run():
    """TRIAL of the 2 cm / 0.1 m/s row, as the robustness study runs it."""
    sx, sv = dict(levels("noise"))["sx0.02_sv0.1"]["noise"]
    return hop(
        Course.from_dict(course_for("noise", 0, TRIAL)),
        seed=TRIAL,
        config_overrides={"noise_length": sx, "noise_rate": sv},
    )


def test_the_noise_rows_trial_whose_moved_foothold_ran_fast_completes(noisy_run):
    assert noisy_run.summary["status"] == "completed", noisy_run.summary["message"]


def test_no_moved_foothold_is_predicted_far_above_the_stairs_speed(noisy_run):
    pl = noisy_run.controller.planner
    moved = [r for r in noisy_run.controller.hops if "moved off" in r.message]
    assert moved, "the trial no longer moves a foothold: pick another"
    for r in moved:
        assert not r.fitted_speed > pl.target_speed(r.apex_x) + SAFE_SPEED_MISS, r


RISE, TREAD, TOP_NOSING = HUMAN_RISE, HUMAN_TREAD, HUMAN_TOP_NOSING  # m


@pytest.mark.parametrize("treads_below_top", [1, 2, 4])
def test_a_slow_hop_by_a_riser_mid_flight_refuses_the_fast_step(
    human_stairs_controller, treads_below_top
):
    """A slow apex (0.11 m/s) 2.4 cm before a riser with more risers above it: the
    nearest safe moved foothold (94 deg, behind the hip) would leave at ~1.27 m/s, three
    times the stairs speed, over the next tread into the riser after it; the plan takes a
    foothold whose step is not that fast."""
    c = human_stairs_controller
    pl, tm = c.planner, c.planner.terrain_map
    x = TOP_NOSING - 0.024 - treads_below_top * TREAD
    level = 7 - treads_below_top
    rec = pl.plan(x, 1.512, 0.11, 0.0, level * RISE, c.fit)
    assert "moved off" in rec.message
    # The fast foothold (on the hop's own tread, two risers up ahead) is refused: the foot
    # goes onto the next tread up, whose step stops the hop there.
    assert tm.rises_ahead(x - 0.1, STAIR_REACH) >= 2
    assert tm.height(rec.predicted_foothold_x) == pytest.approx((level + 1) * RISE)
    assert tm.edge_distance(rec.predicted_foothold_x) >= c.gains.nosing_margin
    assert not rec.predicted_speed > pl.target_speed(x) + SAFE_SPEED_MISS, rec


def test_the_same_hop_below_the_top_riser_keeps_its_fast_step(human_stairs_controller):
    """Below the last riser the step onto the top landing overshoots no tread: the nearest
    safe foothold, on the hop's own tread and moving forward, is kept."""
    c = human_stairs_controller
    pl, tm = c.planner, c.planner.terrain_map
    x = TOP_NOSING - 0.024
    rec = pl.plan(x, 1.512, 0.11, 0.0, 7 * RISE, c.fit)
    assert tm.rises_ahead(rec.predicted_foothold_x, STAIR_REACH) == 1
    assert tm.height(rec.predicted_foothold_x) == pytest.approx(7 * RISE)
    assert math.isfinite(rec.predicted_speed)
    assert rec.predicted_speed > pl.target_speed(x) + SAFE_SPEED_MISS
