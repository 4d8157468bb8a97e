"""Closed-loop rollouts of the jointed leg on real courses (``leg_sim.terrain.Course``, the
built-in TOML files users run): courses completed, apex held, faults reported."""

from __future__ import annotations

import math

import numpy as np
import pytest

from leg_sim.commands.hop import hop
from leg_sim.log import read_log
from leg_sim.templates.slip import SlipParams  # noqa: F401  (warm the numba cache early)
from leg_sim.terrain import Course, Flat


def _course(*segments: dict) -> Course:
    return Course.from_dict({"name": "test", "segment": list(segments)})


@pytest.fixture(scope="module")
def default_run():
    """The built-in default course: 10 steps of 10 cm / 0.5 m up, a landing, 10 down."""
    return hop("default", speed=1.0)


def test_default_course_stairs_up_and_down_reach_the_end(default_run):
    s = default_run.summary
    assert s["status"] == "completed", s["message"]
    assert s["max_step_climbed"] >= 0.1 - 1e-9
    assert s["max_step_descended"] >= 0.1 - 1e-9
    kinds = {e.kind for e in default_run.result.events}
    assert "hit_riser" not in kinds and "fell" not in kinds


def test_default_course_touchdown_angle_tracked_within_1_degree(default_run):
    assert default_run.summary["touchdown_angle_error_max_deg"] < 1.0


def test_default_course_template_predicts_the_next_apex_within_1cm_and_005ms(default_run):
    """The fitted template's next apex against MuJoCo's, every hop of 10 steps up and 10
    down (the issue's target: 1 cm and 0.05 m/s after fitting). The stance energy comes
    from the calibrated model (fitted on flat ground only); the residual fit learns what
    is left."""
    ta = default_run.summary["template_anchor"]
    assert ta["calibrated"]
    assert ta["fitted_height"]["n"] >= 30
    assert ta["unpredicted_hops"] == 0
    assert ta["fitted_height"]["median_abs"] < 0.003
    assert ta["fitted_height"]["p95_abs"] < 0.01
    assert ta["fitted_speed"]["p95_abs"] < 0.05


def test_default_course_stance_energy_matches_the_calibrated_model(default_run):
    """Second method: the energy each stance delivered, from MuJoCo's apexes before and
    after it, against the model the calibration fitted on flat ground (stairs unseen)."""
    e = default_run.summary["template_anchor"]["stance_energy_error"]
    assert e["n"] >= 30
    assert abs(e["mean"]) < 3.0
    assert e["p95_abs"] < 6.0


@pytest.mark.parametrize("seed", [0, 2, 12])  # 12: a short flight (the knee fold shrinks)
def test_human_stairs_up_and_down_reach_the_end_without_hitting_a_riser(seed):
    """Built-in stairs_human: 8 steps of 17 cm / 28 cm up, a landing, 8 down, one tread per
    hop. The climb runs near the thrust's energy limit per stance and the stairs are run
    slowly (about 0.4 m/s): all of noise seeds 0-19 complete when this was written
    (scripts/hop_seeds.py), with the template's next apex within 1 cm (p95)."""
    run = hop("stairs_human", speed=1.0, seed=seed)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    assert s["max_step_climbed"] >= 0.17 - 1e-9
    assert s["max_step_descended"] >= 0.17 - 1e-9
    assert s["touchdown_angle_error_max_deg"] < 1.0
    kinds = {e.kind for e in run.result.events}
    assert "hit_riser" not in kinds and "fell" not in kinds
    ta = s["template_anchor"]
    assert ta["fitted_height"]["p95_abs"] < 0.01
    assert ta["fitted_speed"]["p95_abs"] < 0.05
    # Every flight is the one predicted at liftoff: the thrust ramps out in the air, so
    # the spring a pull held compressed does not throw the foot back onto the tread.
    hops = [h for h in run.controller.hops if math.isfinite(h.measured_apex)]
    assert max(abs(h.ballistic_apex - h.measured_apex) for h in hops) < 0.003


def test_human_stairs_seed_6_stalled_past_the_top_nosing_keeps_its_foot_on_the_landing():
    """Truth plus noise, seed 6: a thrust-limited double step onto the top landing stalls
    the leg 1.3 cm past the last nosing (0.03 m/s). The fallback foothold behind the hip
    went onto the tread below, and the shank swept onto the nosing in stance; a foot
    behind the hip of a leg moving forward now lands on the tread under the apex or a
    higher one, and the leg completes the course (its template anchor over the stall's
    hops is not the 1 cm of the seeds above: the planner sees the backward bounce off the
    landing as speed 0)."""
    run = hop("stairs_human", speed=1.0, seed=6)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    kinds = {e.kind for e in run.result.events}
    assert "hit_riser" not in kinds and "fell" not in kinds
    tm = run.controller.planner.terrain_map
    top, nosing = 8 * 0.17, 4.96  # the landing's height and its nosing (m)
    stalls = [h for h in run.controller.hops if nosing < h.apex_x < nosing + 0.06]
    stalls = [h for h in stalls if 0.0 < h.speed < 0.1]
    assert stalls  # the stall this test is about
    for h in stalls:
        assert tm.height(h.foothold_x) == pytest.approx(top), h
    behind = [h for h in run.controller.hops if h.alpha > math.pi / 2 and h.speed > 0.0]
    for h in behind:
        between = (tm.edges > h.foothold_x) & (tm.edges < h.apex_x)
        top = tm.sides[between].max(initial=-np.inf)
        assert top <= tm.height(h.foothold_x) + 1e-3, h


@pytest.mark.parametrize("speed", [1.0, 2.0, 3.0])
def test_flat_ground_holds_the_apex_within_2cm_for_30_hops(speed):
    course = Course([Flat(length=1.0 + 30 * 0.55 * max(speed, 1.0))], name="flat")
    run = hop(course, speed=speed, max_time=30 * 0.56 + 0.3)
    hops = [h for h in run.controller.hops if math.isfinite(h.measured_apex)]
    assert len(hops) >= 30
    err = [abs(h.measured_apex - h.target_apex) for h in hops[2:]]
    assert max(err) < 0.02


@pytest.mark.parametrize("blind", [False, True])
def test_rough_ground_known_and_blind(blind):
    """The built-in rough course: 10 m of 3 cm amplitude, 0.5 m wavelength."""
    run = hop("rough", speed=1.0, blind=blind)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    assert s["touchdown_angle_error_max_deg"] < 1.0
    if not blind:  # blind, the template is told the ground is flat: no 1 cm target there
        ta = s["template_anchor"]
        assert ta["fitted_height"]["p95_abs"] < 0.01
        assert ta["fitted_speed"]["p95_abs"] < 0.05


def test_same_seed_gives_identical_logs_and_another_seed_does_not(tmp_path):
    c = _course({"kind": "rough", "length": 2.0, "amplitude": 0.03, "wavelength": 0.5, "seed": 7})
    a, b, other = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    hop(c, speed=1.0, seed=3, max_time=2.0, log_path=a)
    hop(c, speed=1.0, seed=3, max_time=2.0, log_path=b)
    hop(c, speed=1.0, seed=4, max_time=2.0, log_path=other)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != other.read_bytes()


def test_injected_nan_ends_as_diverged_and_keeps_the_log(tmp_path):
    log = tmp_path / "nan.csv"

    def fault(m, d):
        if d.time > 0.5:
            d.qvel[2] = np.nan

    stairs = _course(
        {"kind": "flat", "length": 2.0},
        {"kind": "stairs", "rise": 0.1, "tread": 0.5, "count": 2},
        {"kind": "stairs", "rise": -0.1, "tread": 0.5, "count": 2},
    )
    run = hop(stairs, speed=1.0, max_time=5.0, log_path=log, fault=fault)
    assert run.summary["status"] == "diverged"
    assert run.summary["end_time"] == pytest.approx(0.5, abs=0.01)
    data = read_log(log)
    assert data["time_s"][-1] == pytest.approx(run.summary["end_time"], abs=0.01)
    assert not list(tmp_path.glob(".nan.csv.*"))


def test_an_unseen_wall_ends_the_run_as_hit_riser_with_position(tmp_path):
    """Blind, the leg does not know of a 0.6 m step at x = 1.5 m and runs into it."""
    log = tmp_path / "wall.csv"
    wall = _course(
        {"kind": "flat", "length": 1.5},
        {"kind": "stairs", "rise": 0.6, "tread": 3.0, "count": 1},
    )
    run = hop(wall, speed=1.0, max_time=6.0, log_path=log, blind=True)
    s = run.summary
    assert s["status"] == "hit_riser"
    assert 0.8 < s["end_x"] < 1.7  # stopped at the wall
    assert log.exists() and "hit_riser" in log.read_text()


def test_a_noisy_estimate_that_stalls_on_stairs_does_not_drift_backwards_into_a_fall():
    # Robustness-study trial: on 16.9 cm / 42 cm stairs with 2 mm / 0.01 m/s estimate noise
    # the leg stalled near the top and then hopped backwards down the stairs into a fall;
    # the foot is now placed behind the neutral point to brake a backward drift.
    rise, tread = 0.16905296352456672, 0.4242615812104363
    course = Course.from_dict(
        {
            "name": "stairs_16.9cm_42cm_x7",
            "segment": [
                {"kind": "flat", "length": 2.5},
                {"kind": "stairs", "rise": rise, "tread": tread, "count": 7},
                {"kind": "flat", "length": 1.5},
                {"kind": "stairs", "rise": -rise, "tread": tread, "count": 7},
                {"kind": "flat", "length": 3.0},
            ],
        }
    )
    run = hop(course, seed=4, config_overrides={"noise_length": 0.002, "noise_rate": 0.01})
    assert run.summary["status"] == "completed", run.summary["message"]
    assert run.summary["end_x"] > course.length
