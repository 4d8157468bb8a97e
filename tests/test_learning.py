"""What the hopping leg learns from each stance (:mod:`controllers.hopper.learning`): the
residual fit follows the template's misses, except after a plan made from a flight
drifting backwards, whose template step (from the speed clipped at 0) is no measure of
the template's error."""

from __future__ import annotations

import copy
import math

import pytest

from controllers.hopper.learning import learn_from_stance
from controllers.hopper.template_fit import ResidualFit
from leg_sim.commands.hop import hop


@pytest.fixture(scope="module")
def hopped():
    """A controller after 3 s on the default course, and a stance it planned and ended."""
    run = hop("default", speed=1.0, max_time=3.0)
    ctl = run.controller
    done = [r for r in ctl.hops if math.isfinite(r.ballistic_apex)]
    assert done, "no stance ended in 3 s"
    return ctl, done[-1]


def _learn(ctl, rec, drifting_back: bool) -> ResidualFit:
    prev = copy.copy(rec)
    prev.drifting_back = drifting_back
    fit = ResidualFit()
    ground = prev.foothold_ground if math.isfinite(prev.foothold_ground) else prev.landing_ground
    # What a stall by a riser gives: the flight reached 0.8 m/s where the template,
    # started at the clipped speed, says far more.
    learn_from_stance(prev, 0.8, ground, ctl.template, ctl.calibration, fit)
    return fit


def test_a_forward_plans_miss_teaches_the_fit(hopped):
    ctl, rec = hopped
    assert not rec.drifting_back
    fit = _learn(ctl, rec, drifting_back=False)
    assert fit.samples == 1 and fit.speed != 0.0


def test_a_plan_made_drifting_backwards_leaves_the_fit_as_it_was(hopped):
    ctl, rec = hopped
    fit = _learn(ctl, rec, drifting_back=True)
    assert fit.samples == 0 and fit.height == 0.0 and fit.speed == 0.0


def test_plans_record_whether_their_flight_drifted_backwards():
    """Human stairs with truth plus noise, seed 0: the leg stalls by the top riser (x =
    4.96 m) and drifts back at about 12.9 s; the plan from that flight says so, the
    others do not."""
    ctl = hop("stairs_human", speed=1.0, seed=0, max_time=14.0).controller
    back = [r for r in ctl.hops if r.drifting_back]
    assert back and len(back) < len(ctl.hops)
    assert all(r.speed == 0.0 for r in back)  # the plan's speed is the clipped one
