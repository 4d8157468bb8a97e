"""A backward drift on the stairs is braked by the mirrored template
(:mod:`controllers.stairs.brake`), not planned from the clipped speed.

A leg that stalls before a riser can leave its stance moving backwards. Planned as a leg
at rest, its foot went ahead of the hip, the drift grew (human stairs, estimator, 5 mm
map error: to 1.3 m/s down four treads), and the hop that caught it sent the leg on at
1.3-2.6 m/s into a riser. Now the mirrored deadbeat all but stops the drift in one
stance where its foothold is safe (aiming at a slow backward speed, BRAKE_AIM), and
otherwise the foot still lands behind the hip, a hop in place aiming at rest rather than
at the stairs speed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.hopper.template_fit import template_step
from controllers.stairs.params import BEHIND_MIN_SPEED, BRAKE_KEEP, BRAKE_MIN_SPEED
from controllers.stairs.planner import FootholdPlanner
from leg_sim.commands.hop import hop

#: Apexes drifting back over the human stairs (x m, height m above the ground m, drift
#: m/s), from the runs this rule fixed: seed 10's drift at the fourth tread, seed 289's
#: at the second, seed 113's onto the first nosing and seed 10's first, slow one.
DRIFTS = [(3.462, 1.301, 0.68, 0.90), (3.112, 1.299, 0.34, 0.476)]
UNSAFE_OR_SLOW = [(3.323, 1.293, 0.51, 0.618), (3.832, 1.527, 0.68, 0.079)]


@pytest.fixture(scope="module")
def planner_and_fit():
    """The human stairs' planner and residual fit as a run starts them (exact map)."""
    run = hop("stairs_human", seed=0, max_time=0.05)
    return run.controller.planner, run.controller.fit


def test_the_mirrored_map_is_the_map_seen_from_the_other_side(planner_and_fit):
    planner, _ = planner_and_fit
    tm = planner.terrain_map
    assert tm.edges.size == 16 and np.all(np.diff(tm.mirrored_edges) > 0.0)
    np.testing.assert_array_equal(tm.mirrored_edges, -tm.edges[::-1])
    # The height before a mirrored edge is the height after the real one.
    np.testing.assert_array_equal(tm.mirrored_sides[:, 0], tm.sides[::-1, 1])
    np.testing.assert_array_equal(tm.mirrored_sides[:, 1], tm.sides[::-1, 0])


@pytest.mark.parametrize("x, y, ground, w", DRIFTS)
def test_a_drift_is_braked_behind_the_hip_onto_a_safe_foothold(planner_and_fit, x, y, ground, w):
    """The brake's foot lands behind the hip, off every nosing by the margin, where the
    template run forward in the mirrored frame (the foot ahead of it at pi - alpha)
    lands: the next apex is the plan's, its speed slowed to at most BRAKE_KEEP of the
    drift, still backwards."""
    planner, fit = planner_and_fit
    rec = planner.plan(x, y, 0.0, 10.0, ground, fit, liftoff_vx=-w)
    assert rec.message.startswith("braking a backward drift"), rec.message
    assert rec.alpha > 0.5 * math.pi
    fx = rec.predicted_foothold_x
    tm = planner.terrain_map
    assert np.min(np.abs(tm.edges - fx)) >= planner.gains.nosing_margin
    assert rec.landing_ground == pytest.approx(float(tm.terrain(fx)), abs=1e-9)
    h = rec.landing_ground - ground
    step = template_step(planner.template, y, w, math.pi - rec.alpha, h, rec.energy_input)
    assert x - step.foot_x == pytest.approx(fx, abs=1e-9)  # the mirrored foot is this one
    assert 0.0 <= step.speed <= BRAKE_KEEP * w
    assert rec.predicted_speed == pytest.approx(-step.speed, abs=1e-9)  # signed: backwards
    assert step.apex_height == pytest.approx(rec.predicted_apex, abs=1e-9)


@pytest.mark.parametrize("x, y, ground, w", DRIFTS + UNSAFE_OR_SLOW)
def test_drifting_back_no_plan_puts_the_foot_ahead_of_the_hip(planner_and_fit, x, y, ground, w):
    """Where no brake is safe (seed 113's drift onto a nosing) or the deadbeat finds none
    (a 0.08 m/s drift), the foot still lands behind the hip: ahead, it sped the drift up."""
    planner, fit = planner_and_fit
    assert w > BEHIND_MIN_SPEED
    rec = planner.plan(x, y, 0.0, 10.0, ground, fit, liftoff_vx=-w)
    assert rec.alpha >= 0.5 * math.pi, rec.message


def _spy_on_plans(monkeypatch) -> list[tuple[float, str]]:
    """(liftoff x speed m/s, message) of every plan the stairs planner makes."""
    plans = []
    plan = FootholdPlanner.plan

    def spy(self, x, y, v, time, ground, fit, stride=None, liftoff_vx=0.0):
        rec = plan(self, x, y, v, time, ground, fit, stride, liftoff_vx)
        plans.append((liftoff_vx, rec.message))
        return rec

    monkeypatch.setattr(FootholdPlanner, "plan", spy)
    return plans


def _next_liftoff(plans, i) -> float:
    """The liftoff x speed (m/s) the plan after plan ``i`` was made from."""
    return next(vx for vx, _ in plans[i + 1 :] if vx != plans[i][0])


def test_a_hop_in_place_from_a_drift_no_brake_can_stop_aims_at_rest(monkeypatch):
    """Human stairs, estimator, 5 mm map error, seed 242: drifting back at 0.34 m/s where
    no brake's foothold is safe, the hop in place aims at rest, leaves at +0.22 m/s and
    the run completes. The rule came from seed 113 (before the brake aimed short of a
    stop): there the hop in place aimed at the stairs speed, put the foot 0.17 m behind
    the hip (99.6 deg), left at 1.30 m/s forward and hit the next riser."""
    plans = _spy_on_plans(monkeypatch)
    run = hop("stairs_human", seed=242, estimator=True, map_error=0.005)
    assert run.summary["status"] == "completed", run.summary["message"]
    hops = [
        i
        for i, (vx, m) in enumerate(plans)
        if vx < -BRAKE_MIN_SPEED and m.startswith("hopping in place")
    ]
    assert hops, "the run no longer meets a drift no brake can stop"
    for i in hops:
        drift, after = -plans[i][0], _next_liftoff(plans, i)
        assert -BRAKE_KEEP * drift < after < 0.5, (drift, after)  # slowed, not kicked on


def test_human_stairs_seed_3_brakes_its_drifts_and_completes(monkeypatch):
    """Human stairs, estimator, 5 mm map error, seed 3: a stall by the first riser left the
    leg drifting back at 0.23 m/s; planned from rest its foot went ahead, the drift grew
    to 1.26 m/s, the hop that caught it left at 1.35 m/s and the lower piston met the top
    nosing. Now every brake at least halves the drift by the next liftoff, and the run
    completes."""
    plans = _spy_on_plans(monkeypatch)
    run = hop("stairs_human", seed=3, estimator=True, map_error=0.005)
    assert run.summary["status"] == "completed", run.summary["message"]
    brakes = [i for i, (_, m) in enumerate(plans) if m.startswith("braking")]
    assert brakes
    for i in brakes:
        assert _next_liftoff(plans, i) > 0.5 * plans[i][0], plans[i]
