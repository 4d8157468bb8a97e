"""Footholds under a noisy state estimate: each flight's CoM samples tell the controller
how noisy its sensed state is (controllers.hopper.flight_estimate), and the stairs
planner then prefers footholds further off the edges, the tread's middle
(controllers.stairs.planner.FootholdPlanner.preferred_margin); the nosing margin itself
stays the gains'."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.hopper.flight_estimate import FlightEstimate
from controllers.stairs.params import MARGIN_SDS, MARGIN_SLACK
from leg_sim.commands.hop import hop

G = 9.81
RISE = 0.17  # m, the built-in stairs_human course


def _flight(sd_x: float, sd_v: float, n: int = 40, seed: int = 1) -> FlightEstimate:
    """A CoM flight (1 m/s, rising at 1.5 m/s) sampled every 10 ms with white noise."""
    rng = np.random.default_rng(seed)
    fl = FlightEstimate(G, 0.0)
    for k in range(n):
        t = 0.01 * k
        x, z, vx, vz = 0.3 + 1.0 * t, 1.0 + 1.5 * t - 0.5 * G * t * t, 1.0, 1.5 - G * t
        noise = rng.standard_normal(4)
        fl.add(t, (x + sd_x * noise[0], z + sd_x * noise[1], vx + sd_v * noise[2], vz))
    return fl


def test_a_noise_free_flight_says_its_foothold_is_exact():
    assert _flight(0.0, 0.0).foothold_sd(0.2) < 1e-9


def test_the_foothold_sd_follows_the_samples_noise():
    """sd of the fit's foothold: (sd_x^2 + (sd_v * lever)^2) / n, the lever the time from
    the samples' mean to the touchdown; estimated from the samples to within 25 %."""
    sd_x, sd_v, n, fall = 0.02, 0.1, 40, 0.2
    fl = _flight(sd_x, sd_v, n)
    lever = 1.5 / G - 0.01 * (n - 1) / 2 + fall
    expected = math.sqrt((sd_x**2 + (sd_v * lever) ** 2) / n)
    assert fl.foothold_sd(fall) == pytest.approx(expected, rel=0.25)
    assert fl.foothold_sd(fall) > fl.foothold_sd(0.0)  # a longer fall, a larger error


@pytest.fixture(scope="module")
def planner():
    """The planner of a controller reset on the known stairs_human course."""
    return hop("stairs_human", speed=1.0, max_time=0.05).controller.planner


def test_the_preferred_margin_is_the_gains_until_the_foothold_error_exceeds_its_slack(planner):
    gains = planner.gains.nosing_margin
    planner.set_foothold_sd(MARGIN_SLACK / MARGIN_SDS)
    assert planner.preferred_margin() == gains
    planner.set_foothold_sd(0.01)
    assert planner.preferred_margin() == pytest.approx(gains + MARGIN_SDS * 0.01 - MARGIN_SLACK)
    planner.set_foothold_sd(math.nan)  # no estimate: nothing preferred beyond the margin
    assert planner.preferred_margin() == gains


def _climb_edge_distances(planner, sd: float) -> list[float]:
    """Edge distance (m) of the planned footholds from apexes over the first treads."""
    planner.set_foothold_sd(sd)
    try:
        fit = type("Fit", (), {"height": 0.0, "speed": 0.0})()
        out = []
        for k in range(5):
            rec = planner.plan(2.45 + 0.28 * k, 1.25, 0.5, 0.0, k * RISE, fit)
            assert "stairs" in rec.message, rec.message
            out.append(planner.terrain_map.edge_distance(rec.predicted_foothold_x))
        return out
    finally:
        planner.set_foothold_sd(0.0)


def test_a_noisy_estimate_moves_the_stair_footholds_toward_the_treads_middle(planner):
    quiet = _climb_edge_distances(planner, 0.0)
    noisy = _climb_edge_distances(planner, 0.015)  # preferred margin 9.5 cm
    margin = planner.gains.nosing_margin
    assert min(quiet) >= margin - 1e-9 and min(noisy) >= margin - 1e-9
    assert all(n >= q - 1e-9 for q, n in zip(quiet, noisy, strict=True))
    assert sum(noisy) > sum(quiet) + 0.02  # on the climb's 28 cm treads: >= 2 cm further


def test_sensor_noise_widens_the_preferred_margin_and_the_default_noise_does_not():
    quiet = hop("stairs_human", speed=1.0, max_time=4.0).controller.planner
    assert quiet.preferred_margin() == quiet.gains.nosing_margin
    noisy = hop(
        "stairs_human",
        speed=1.0,
        max_time=4.0,
        config_overrides={"noise_length": 0.02, "noise_rate": 0.1},
    ).controller.planner
    assert noisy.preferred_margin() > noisy.gains.nosing_margin + 0.005
