"""The stairs planner's fallbacks (controllers.stairs.planner): a slow hop next to a riser
keeps its foot off the stair edges, a foot behind the hip never lands below a riser
between it and the apex, and every plan's prediction is the template's own step for the
angle and energy the plan commands."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _courses import HUMAN_RISE

from controllers.hopper.template_fit import template_step
from controllers.stairs import map_queries as mq
from leg_sim.commands.hop import hop

RISE = HUMAN_RISE  # m


# Apex states (x m, height above the tread m, speed m/s, tread level) met in noisy
# rollouts: the leg stalled a few cm before the top riser (x = 4.955 m) or near a riser
# on the way down (x = 8.42 m), where the neutral foothold lies on the edge.
SLOW_BY_A_RISER = [
    (4.936, 1.512, 0.11, 7),
    (4.930, 1.500, 0.05, 7),
    (4.920, 1.520, 0.00, 7),
    (8.390, 1.120, 0.13, 2),
]


@pytest.mark.parametrize("x, y, v, level", SLOW_BY_A_RISER)
def test_a_slow_hop_by_a_riser_lands_off_the_stair_edges_moving_forward(
    human_stairs_controller, x, y, v, level
):
    c = human_stairs_controller
    rec = c.planner.plan(x, y, v, 0.0, level * RISE, c.fit)
    assert c.planner.terrain_map.edge_distance(rec.predicted_foothold_x) >= c.gains.nosing_margin
    assert rec.predicted_speed >= 0.0, rec.message


def test_a_leg_stalled_just_past_the_top_nosing_keeps_its_foot_on_its_own_tread(
    human_stairs_controller,
):
    """Human-stairs seed 6 with truth plus noise: a thrust-limited double step onto the top
    landing left the apex 1.3 cm past the last nosing (x = 4.96 m) at 0.034 m/s. The moved
    foothold then went 95 deg, behind the hip onto the tread below that nosing, and in
    stance the shank swept onto it; it now stays on the landing, off its edge."""
    c = human_stairs_controller
    tm, top = c.planner.terrain_map, 8 * RISE
    rec = c.planner.plan(4.9725, 1.368, 0.034, 0.0, top, c.fit)
    assert rec.landing_ground == pytest.approx(top)
    assert tm.height(rec.predicted_foothold_x) == pytest.approx(top)
    assert tm.edge_distance(rec.predicted_foothold_x) >= c.gains.nosing_margin


def test_a_foot_behind_the_hip_is_refused_below_a_riser_between_it_and_the_apex(
    human_stairs_controller,
):
    c = human_stairs_controller
    tm, g, leg = c.planner.terrain_map, c.gains, c.leg

    def ok(fx, alpha, apex_x, speed=0.05):
        args = (fx, alpha, tm.height(fx), apex_x, 2.73, speed, tm.edges, tm.sides,
                g.nosing_margin, g.leg_clearance, leg.l0, leg.gravity)  # fmt: skip
        assert mq.foothold_ok(*args) == mq.foothold_ok.py_func(*args)
        return mq.foothold_ok(*args)

    # The top riser's nosing is at 4.96 m; the tread below it spans 4.68-4.96 m.
    behind = math.radians(95.0)
    assert not ok(4.896, behind, apex_x=4.9725)  # the apex over the landing above
    assert ok(4.896, behind, apex_x=4.936)  # the apex over the foot's own tread
    # Drifting back, a foot ahead of the hip would speed the drift up: braking behind the
    # hip stays allowed whatever the tread.
    assert ok(4.896, behind, apex_x=4.9725, speed=-0.05)
    # Past the top of the flight of stairs going down, the landing is the higher side:
    # a foot behind the hip on it, the apex over the first tread down, is no riser hazard.
    assert ok(6.36, behind, apex_x=6.50)
    # Ahead of the hip (a forward leg, the apex behind the foot) the same foothold is fine.
    assert ok(4.896, math.radians(85.0), apex_x=4.80, speed=0.3)


def test_the_compiled_foothold_check_equals_its_source_past_the_vertical(
    human_stairs_controller,
):
    c = human_stairs_controller
    tm, g, leg = c.planner.terrain_map, c.gains, c.leg
    rng = np.random.default_rng(11)
    verdicts = set()
    for _ in range(2000):
        fx = float(rng.choice(tm.edges)) + rng.uniform(-0.3, 0.3)
        args = (fx, rng.uniform(1.4, 1.8), tm.height(fx), fx + rng.uniform(-0.2, 0.2),
                tm.height(fx) + rng.uniform(1.0, 1.6), rng.uniform(-0.3, 0.5), tm.edges,
                tm.sides, g.nosing_margin, g.leg_clearance, leg.l0, leg.gravity)  # fmt: skip
        want = mq.foothold_ok.py_func(*args)
        assert mq.foothold_ok(*args) == want
        verdicts.add(want)
    assert verdicts == {True, False}


@pytest.mark.parametrize("course", ["stairs_human", "default"])
def test_every_plan_predicts_the_template_step_of_its_own_angle_and_energy(course):
    """The template-anchor figures compare MuJoCo's apex with the template's for the inputs
    the controller actually commanded, also where a plan moved its foothold."""
    run = hop(course, speed=1.0, seed=0)
    c = run.controller
    checked = 0
    for h in c.hops:
        if not math.isfinite(h.predicted_apex):
            continue
        step = template_step(
            c.template, h.apex_height, h.speed, h.alpha, h.landing_ground - h.ground, h.energy_input
        )
        assert step.apex_height == pytest.approx(h.predicted_apex, abs=1e-6), h.message
        assert step.speed == pytest.approx(h.predicted_speed, abs=1e-6), h.message
        checked += 1
    assert checked >= 30


def test_stairs_search_hands_a_stalling_hop_to_the_fallbacks(human_stairs_controller):
    """Near the end of a tread on the way down at ~0.2 m/s the only foothold the search
    finds stops the leg (a dead end: it then drifts back into the riser), so the search
    declines and the fallbacks plan; a little faster, the same foothold keeps it moving."""
    c = human_stairs_controller
    stairs, base, context = c.planner.stairs, 6 * RISE, (c.fit.height, c.fit.speed)
    assert stairs.plan(7.257, 1.300, 0.215, base, context) is None
    found = stairs.plan(7.257, 1.300, 0.25, base, context)
    assert found is not None and found.step.speed + c.fit.speed >= 0.1
