"""The biped walks, runs and walks again on command (``--gait walk-run-walk``): from the
1.1 m/s walk the push-off's energy goal is raised from the first change's time, the
run is launched at the first walking VLO at 1.35 m/s or more (measured at 3.15 s when
asked at 2 s), its target climbs toward the asked speed, and the walk takes over again
at the first apex after the second change's time (measured: 8 of 8 walk on to the end,
seeds 0-3, back at 8 or 10 s)."""

from __future__ import annotations

import json

import pytest

from controllers.walker.gait_change import LAUNCH_SPEED
from leg_sim.cli import main
from leg_sim.commands.walk_change import change_gaits, phase_fractions

RUN_AT, WALK_AT, END = 2.0, 8.0, 12.0


@pytest.fixture(scope="module")
def walk_run_walk():
    return change_gaits(None, run_speed=2.5, schedule=((RUN_AT, "run"), (WALK_AT, "walk")),
                        start="walk", seed=0, max_time=END)  # fmt: skip


def test_walk_run_walk_on_flat_without_a_fall(walk_run_walk):
    s = walk_run_walk.summary
    assert s["status"] == "timeout", s["message"]
    assert [(c["from"], c["to"]) for c in s["gait_changes"]] == [("walk", "run"), ("run", "walk")]
    (launch, _), (back, _) = s["switches"]
    assert RUN_AT < launch < RUN_AT + 2.0  # a few sped-up strides, then the launch
    assert WALK_AT <= back < WALK_AT + 0.6  # the first apex after the asked time
    assert s["final_gait"] == "walk"


def test_each_part_is_its_gait_from_the_foot_forces(walk_run_walk):
    """Double support in both walks (measured 0.29 before, 0.30 in the last 2 s; flight
    0.003 and 0), flight and no double support in the run from a second after its
    launch (0.48 and 0)."""
    result = walk_run_walk.result
    (launch, _), (back, _) = walk_run_walk.summary["switches"]
    flight, double = phase_fractions(result, 0.0, RUN_AT)
    assert flight < 0.02 and double > 0.2, (flight, double)
    flight, double = phase_fractions(result, launch + 1.0, back)
    assert flight > 0.3 and double == 0.0, (flight, double)
    flight, double = phase_fractions(result, END - 2.0, END)
    assert flight < 0.05 and double > 0.2, (flight, double)


def test_the_walk_speeds_up_to_the_launch_and_the_run_on_toward_its_target(walk_run_walk):
    """The walking VLOs' energy climbs from the walk's before the launch (818 -> 832 ->
    845 J measured); the run's apexes climb from about the launch speed (1.44 m/s) to
    over 2 m/s before the walk is asked for again."""
    ctl = walk_run_walk.controller
    (launch, _), (back, _) = walk_run_walk.summary["switches"]
    before = [r for r in ctl.planner.records if r.time <= launch]
    assert before[-1].energy > before[0].energy + 15.0
    assert ctl.planner.template.vlo_speed(before[-1].energy, before[-1].y) >= LAUNCH_SPEED
    running = [a for a in ctl.apexes if launch < a.time < back]
    assert running[0].speed < 1.7 and running[-1].speed > 2.0


def test_walk_run_json_names_the_change(capsys):
    rc = main(["walk", "--gait", "walk-run", "--switch-time", "1", "--max-time", "4",
               "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert rc == 0, out
    assert out["gait"] == "walk-run" and out["start"] == "walk" and out["final_gait"] == "run"
    (change,) = out["gait_changes"]
    assert change["from"] == "walk" and change["to"] == "run" and change["time"] > 1.0
    assert out["schedule"] == [[1.0, "run"]] and out["flight_fraction"] > 0.05


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--gait", "walk-run-walk", "--switch-time", "5", "--switch-back-time", "4"],
         "--switch-back-time"),
        (["--gait", "walk-run-walk", "--switch-back-time", "0"], "--switch-back-time"),
        (["--gait", "walk-run", "--switch-back-time", "9"], "--switch-back-time"),
        (["--gait", "walk-run", "--switch-time", "-1"], "--switch-time"),
        (["--gait", "walk-run-walk", "--speed", "1.1"], "--speed"),
        (["--gait", "walk-run", "--push", "20", "--push-time", "3"], "--push"),
    ],
)  # fmt: skip
def test_bad_walk_run_flags_exit_2_with_one_sentence(capsys, argv, flag):
    assert main(["walk", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert flag in err and err.count("\n") == 0 and err.endswith(".")


def test_back_from_the_slow_run_the_trailing_swing_ends_on_the_run_s_time(monkeypatch):
    """Walk again at 6 s, the run still at 1.9 m/s (the slow run, whose swings last 0.7 s):
    the leg still swinging when the walk takes over lands on the default run's 0.6 s, so
    the walk's first stance is not held 0.7 s while the damper sheds (seed 1: walks on to
    12 s with double support; with the 0.7 s kept it fell at 10.7 s; seeds 0-15 back at 5
    and 6 s: 16 and 16 of 16 walk on, against 11 and 9)."""
    import controllers.walker.gait_change as gait_change

    def back_at_6():
        return change_gaits(None, run_speed=2.5, schedule=((RUN_AT, "run"), (6.0, "walk")),
                            start="walk", seed=1, max_time=END)  # fmt: skip

    capped = back_at_6()
    assert capped.summary["status"] == "timeout", capped.summary["message"]
    flight, double = phase_fractions(capped.result, END - 2.0, END)
    assert flight < 0.05 and double > 0.2, (flight, double)
    monkeypatch.setattr(gait_change, "TRAILING_SWING_CAP", False)
    assert back_at_6().summary["status"] == "fell"
