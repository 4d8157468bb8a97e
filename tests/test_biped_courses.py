"""The biped over its courses, to the course's end for 10 of 10 noise seeds and still a
walk (a third of stance in double support, the torso upright): 10 m of smooth random
ground (amplitude 2 cm, ``biped_rough``; the bumps throw in brief flights: up to 6.5 % of
the time, 0 for most seeds) and the 5 % slope up and down (``biped_slope``: 8 m up, a
landing, 8 m down), which the walking controller walks on its virtual ground
(:mod:`controllers.walker.climb`: the thrust screws lengthen the stance leg going up and
shorten it under load going down)."""

from __future__ import annotations

import pytest

from leg_sim.commands.walk import walk


@pytest.mark.parametrize("seed", range(10))
def test_the_biped_walks_over_2_cm_rough_ground(seed):
    s = walk("biped_rough", seed=seed).summary
    assert s["status"] == "completed", s["message"]
    assert s["distance"] >= 16.0
    assert s["double_support_fraction"] > 0.2 and s["flight_fraction"] < 0.1
    assert s["torso_pitch_rms"] < 0.06


@pytest.mark.parametrize("seed", range(10))
def test_the_biped_walks_up_and_down_the_5_percent_slope(seed):
    """Measured over the 10 seeds: 43 strides at 1.23 m/s, double support 0.32-0.33,
    no flight, torso pitch rms 0.022 rad, cost of transport 0.77 (0.59 on rough
    ground): the climb's work goes through the screws."""
    s = walk("biped_slope", seed=seed).summary
    assert s["status"] == "completed", s["message"]
    assert s["distance"] >= 24.0  # the whole course: 3 m flat, 8 up, 2, 8 down, 3
    assert s["double_support_fraction"] > 0.2 and s["flight_fraction"] < 0.01
    assert s["torso_pitch_rms"] < 0.06
