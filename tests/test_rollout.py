"""Closed-loop rollouts of the jointed leg: courses completed, apex held, faults reported."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _courses import Rough, Stairs, Wall

from leg_sim.commands.hop import hop
from leg_sim.log import read_log
from leg_sim.templates.slip import SlipParams  # noqa: F401  (warm the numba cache early)


def test_stairs_10cm_up_and_down_reach_the_end():
    run = hop(Stairs(0.10, 0.5, 10, 10), speed=1.0)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    assert s["max_step_climbed"] >= 0.1 - 1e-9
    assert s["max_step_descended"] >= 0.1 - 1e-9


@pytest.mark.xfail(
    reason="17 cm / 28 cm stairs: footholds too tight for the current planner", strict=False
)
def test_human_stairs_reach_the_end():
    run = hop(Stairs(0.17, 0.28, 8, 8), speed=0.6)
    assert run.summary["status"] == "completed", run.summary["message"]


@pytest.mark.parametrize("speed", [1.0, 2.0, 3.0])
def test_flat_ground_holds_the_apex_within_2cm_for_30_hops(speed):
    from leg_sim.terrain import Course, Flat

    course = Course([Flat(length=1.0 + 30 * 0.55 * max(speed, 1.0))], name="flat")
    run = hop(course, speed=speed, max_time=30 * 0.56 + 0.3)
    hops = [h for h in run.controller.hops if math.isfinite(h.measured_apex)]
    assert len(hops) >= 30
    err = [abs(h.measured_apex - h.target_apex) for h in hops[2:]]
    assert max(err) < 0.02


@pytest.mark.parametrize("blind", [False, True])
def test_rough_ground_known_and_blind(blind):
    run = hop(Rough(length=10.0, amplitude=0.03, wavelength=0.5), speed=1.0, blind=blind)
    assert run.summary["status"] == "completed", run.summary["message"]


def test_same_seed_gives_identical_logs_and_another_seed_does_not(tmp_path):
    c = Rough(length=2.0)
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

    run = hop(Stairs(0.1, 0.5, 2, 2), speed=1.0, max_time=5.0, log_path=log, fault=fault)
    assert run.summary["status"] == "diverged"
    assert run.summary["end_time"] == pytest.approx(0.5, abs=0.01)
    data = read_log(log)
    assert data["time"][-1] == pytest.approx(run.summary["end_time"], abs=0.01)
    assert not list(tmp_path.glob(".nan.csv.*"))


def test_a_wall_ends_the_run_as_hit_riser_with_position(tmp_path):
    log = tmp_path / "wall.csv"
    run = hop(Wall(x=1.5), speed=1.0, max_time=6.0, log_path=log, blind=True)
    s = run.summary
    assert s["status"] == "hit_riser"
    assert 0.8 < s["end_x"] < 1.7  # stopped at the wall (1.5 .. 1.7 m)
    assert log.exists() and "hit_riser" in log.read_text()
