"""The stairs plans' stance sweep check (controllers.stairs.map_queries.sweep_clearance): a
fast stance from a foothold just before a riser up leans the leg forward over the foot,
and the shank meets the riser's nosing. The diagnosed case is the robustness study's
noise row (2 cm / 0.1 m/s), trial 90: an apex 5 cm higher than planned left only
footholds 6-12 cm before the first riser (13.3 cm), every one with a fast stance; the
search took the one 6.7 cm before it, the foot landed 1.7 cm nearer, and the shank swept
onto the nosing."""

from __future__ import annotations

import math

import pytest

from controllers.stairs import map_queries as mq
from controllers.stairs import search as ss
from controllers.stairs.params import SWEEP_SDS
from controllers.stairs.stairs_search import design_shank_radius
from leg_sim.commands.hop import hop
from leg_sim.commands.studies.robustness import course_for, levels, run_trial
from leg_sim.templates.slip import RESULT_FIELDS
from leg_sim.terrain import Course

TRIAL = 90  # the noise row's trial (course seed [0, 0, 90], sensor-noise seed 90)
# The apex the landing was planned again from (x m, y m above the flat, v m/s), the
# residual fit's (height m, speed m/s) and the foothold sd (m) the controller estimated.
APEX = (2.0227537761974097, 1.5580991932782284, 1.0803901444719803)
FIT = (0.0023456270048488846, -0.15739570770859254)
FOOTHOLD_SD = 0.0076
RISER = 2.5  # m, the first riser's nosing (13.3 cm up)
OLD_PICK = 2.433  # m, the foothold planned before the sweep check (6.7 cm before it)


@pytest.fixture(scope="module")
def planner():
    """The planner of a controller reset on the trial's known course."""
    spec = course_for("noise", 0, TRIAL)
    return hop(Course.from_dict(spec), max_time=0.05).controller.planner


def _sweep(planner, fx: float, ground: float, step) -> float:
    """The sweep clearance (m) of a template step (a result row) from ``fx`` on ``ground``."""
    tm, leg = planner.terrain_map, planner.leg
    ahead = step[RESULT_FIELDS.index("liftoff_x")] - step[RESULT_FIELDS.index("foot_x")]
    length = leg.l0 + step[RESULT_FIELDS.index("rest_length_change")]
    return mq.sweep_clearance(
        fx, ground, ahead, length, tm.edges, tm.sides, leg.foot_radius, design_shank_radius()
    )


def test_the_sweep_clearance_is_the_leaning_legs_distance_from_the_nosing(planner):
    tm, leg = planner.terrain_map, planner.leg
    shank = design_shank_radius()
    assert shank == pytest.approx(0.025)  # models/leg.xml's shank capsule
    nose = float(tm.height(RISER + 0.01)) - leg.foot_radius  # above the sole's centre
    gap, lean = 0.08, math.radians(15.0)

    def clearance(fx, ahead):
        args = (fx, 0.0, ahead, leg.l0, tm.edges, tm.sides, leg.foot_radius, shank)
        assert mq.sweep_clearance.py_func(*args) == mq.sweep_clearance(*args)
        return mq.sweep_clearance(*args)

    assert clearance(RISER - gap, 0.0) == pytest.approx(gap - shank)  # a vertical leg
    expected = gap * math.cos(lean) - nose * math.sin(lean) - shank
    assert clearance(RISER - gap, leg.l0 * math.sin(lean)) == pytest.approx(expected)
    # No riser ahead (past the last edge): nothing to sweep onto.
    assert clearance(float(tm.edges[-1]) + 0.3, 0.3) == math.inf


def _at_old(x: float) -> bool:
    return abs(x - OLD_PICK) < 1e-3


def _table(planner, sd: float):
    """The candidates from the trial's apex with the foothold sd ``sd`` (m), and each
    one's sweep clearance (m)."""
    planner.set_foothold_sd(sd)
    table = planner.stairs.candidates(*APEX, 0.0, True, FIT)
    return table, [_sweep(planner, r[ss.FOOT_X], r[ss.LEVEL], r[ss.RESULT :]) for r in table]


def test_a_fast_stance_before_a_riser_is_moved_off_its_nosing(planner):
    """From the trial's apex every candidate sweeps the leg clear of the nosing as
    planned; the foothold 6.7 cm before the riser clears it by 1.3 cm, less than the
    margin the controller's own foothold sd asks for, so the plan (the best of that
    foothold without noise) moves back to one that sweeps further from the nosing."""
    try:
        table, sweeps = _table(planner, 0.0)
        assert _at_old(planner.stairs.plan(*APEX, 0.0, FIT).foot_x)
        table, sweeps = _table(planner, FOOTHOLD_SD)
        margin = planner.stairs.sweep_margin()
        assert margin == pytest.approx(SWEEP_SDS * FOOTHOLD_SD)
        assert len(table) and min(sweeps) >= 0.0
        old = [s for x, s in zip(table[:, ss.FOOT_X], sweeps, strict=True) if _at_old(x)]
        assert old and 0.0 < max(old) < margin
        f = planner.stairs.plan(*APEX, 0.0, FIT)
        assert f is not None and f.foot_x < OLD_PICK - 0.005
        assert planner.stairs.sweep_clearance(f.foot_x, f.level, f.step) > max(old)
    finally:
        planner.set_foothold_sd(0.0)


def test_the_noise_rows_trial_whose_shank_hit_the_nosing_completes():
    level = dict(levels("noise"))["sx0.02_sv0.1"]
    out = run_trial(course_for("noise", 0, TRIAL), level, seed=TRIAL, max_time=None)
    assert out["status"] == "completed", out["message"]


def _thick_shank(root) -> None:
    """A leg design whose shank capsule is 4 cm thick (models/leg.xml's: 2.5 cm)."""
    root.find("geom", "shank_collision").size = [0.04]


def test_a_leg_designs_own_shank_is_the_one_its_plans_keep_off_the_nosings():
    run = hop(Course.from_dict(course_for("noise", 0, TRIAL)), max_time=0.05, leg_edit=_thick_shank)
    planner = run.controller.planner
    assert planner.stairs.params[ss.P_SHANK_RADIUS] == pytest.approx(0.04)
    assert design_shank_radius() == pytest.approx(0.025)  # the default design unchanged
