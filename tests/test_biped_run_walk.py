"""The biped runs and then changes to walking on command: at the first apex after the
asked time the running controller hands the legs to the walking one, which takes over
with the running energy; the stance leg's screw gives way to the body's rise (a damper)
until the energy is shed, and the walking deadbeat steers harder until the walk has
settled. Its last running landing is the running deadbeat's. From 2.5 or 3 m/s asked at
3, 4 or 5 s, 16 of 16 seeds (0-15) walk on to the end (14 s) at each
(:mod:`controllers.walker.gait_change`; from 2.5 m/s 15, 16 and 14 of 16 before the run's
apex blended to 1.025 m there)."""

from __future__ import annotations

import json

import pytest

from controllers.walker.gait_change import GaitChangeController
from controllers.walker.params import WalkGait
from controllers.walker.run_params import RunGait
from leg_sim.biped_physics import biped_scene
from leg_sim.biped_robot import BipedGeometry
from leg_sim.cli import main
from leg_sim.commands.walk_change import change_gaits, phase_fractions
from leg_sim.validation import InputError

SWITCH = 4.0
#: 6 s past the switch (with the pull it replaced, the walk fell 2.0-2.9 s after it).
END = 10.0


def _run_walk(run_speed: float, seed: int):
    return change_gaits(None, run_speed=run_speed, schedule=((SWITCH, "walk"),),
                        start="run", seed=seed, max_time=END)  # fmt: skip


@pytest.fixture(scope="module")
def run_then_walk():
    return _run_walk(2.5, 0)


@pytest.fixture(scope="module")
def more_run_walks():
    """From 2.5 m/s on seed 1 and from 3 m/s on seed 0."""
    return [_run_walk(2.5, 1), _run_walk(3.0, 0)]


def _fractions(result, start: float, end: float) -> tuple[float, float]:
    """(flight fraction of the time, double-support fraction of the stance time) between
    ``start`` and ``end`` (s), from the touch sensors' events."""
    return phase_fractions(result, start, end)


def test_the_switch_comes_at_the_first_apex_after_the_asked_time(run_then_walk):
    s = run_then_walk.summary
    assert s["status"] == "timeout", s["message"]  # the change itself throws nothing
    (time, gait), = s["switches"]  # fmt: skip
    assert gait == "walk" and SWITCH <= time < SWITCH + 0.5  # at the next apex
    apexes = [e.time for e in run_then_walk.result.of_kind("apex")]
    assert any(abs(t - time) < 1e-9 for t in apexes)
    assert not any(SWITCH <= t < time for t in apexes)


def test_running_before_the_switch(run_then_walk):
    """Before the switch: flight and no double support (the running gait)."""
    flight, double = _fractions(run_then_walk.result, 0.0, SWITCH)
    assert flight > 0.3 and double == 0.0


def test_the_walk_takes_over_and_starts_shedding_the_running_energy(run_then_walk):
    """The walking planner's first VLO carries the running energy (over 1000 J in the
    walker template's terms, against the walking 818 J); the screw giving way to the
    body's rise sheds some of it by the next (measured 1063 J, then 957 J)."""
    ctl = run_then_walk.controller
    records = ctl.planner.records
    assert len(records) >= 2
    assert records[0].energy > 1000.0 > ctl.gaits["walk"].energy
    assert records[1].energy < records[0].energy - 15.0


def test_after_the_run_the_biped_walks_on_without_a_fall(run_then_walk, more_run_walks):
    """6 s past the switch the biped is still walking (seeds 0-1 from 2.5 m/s, seed 0
    from 3 m/s): the running energy is shed to within 20 J of the walking energy within
    8 VLOs (measured 5 from 2.5 m/s, 7 from 3 m/s) and stays there, and the last 2 s are
    a walk, if not yet a settled one: double support over 0.2 of the stance time
    (measured 0.32-0.37), flight under 0.15 of the time (0, while beta still swings up to
    +-0.3-0.4 rad at the VLOs on seeds 0-1 from 2.5 m/s)."""
    for run in [run_then_walk, *more_run_walks]:
        s, ctl = run.summary, run.controller
        assert s["status"] == "timeout", s["message"]
        walk_energy = ctl.gaits["walk"].energy
        energies = [r.energy for r in ctl.planner.records]
        assert len(energies) >= 8
        settled = [abs(e - walk_energy) < 20.0 for e in energies]
        assert any(settled[:8]) and all(settled[-3:]), energies
        flight, double = _fractions(run.result, END - 2.0, END)
        assert flight < 0.15 and double > 0.2, (flight, double)


def test_run_walk_json_names_the_switch(capsys):
    rc = main(["walk", "--gait", "run-walk", "--switch-time", "1", "--max-time", "3",
               "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert rc == 0, out
    assert out["gait"] == "run-walk" and out["start"] == "run"
    assert out["switches"][0][1] == "walk" and out["switches"][0][0] >= 1.0
    assert out["schedule"] == [[1.0, "walk"]] and out["flight_fraction"] > 0.05


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--switch-time", "0"], "--switch-time"),
        (["--push", "5", "--push-time", "1"], "--push"),
        (["--speed", "1.1"], "--speed"),
    ],
)
def test_bad_run_walk_flags_exit_2_with_one_sentence(capsys, argv, flag):
    assert main(["walk", "--gait", "run-walk", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert flag in err and err.count("\n") == 0 and err.endswith(".")


def test_a_gait_schedule_refuses_unknown_gaits_and_unordered_times():
    geometry = BipedGeometry.of(biped_scene().model.ptr)
    with pytest.raises(InputError, match="gaits among"):
        GaitChangeController(geometry, WalkGait(), RunGait(), ((1.0, "hop"),))
    with pytest.raises(InputError, match="increase"):
        GaitChangeController(geometry, WalkGait(), RunGait(), ((2.0, "run"), (1.0, "walk")))
