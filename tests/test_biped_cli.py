"""``leg-sim walk``: the biped's walk from the command line, its JSON keys and its refusals
of bad input (one sentence, exit status 2)."""

from __future__ import annotations

import json

import pytest

from leg_sim.cli import main

KEYS = (
    "status",
    "distance",
    "sim_time",
    "real_time_factor",
    "strides",
    "double_support_fraction",
    "flight_fraction",
    "torso_pitch_rms",
    "vlo_error_rms",
    "drives",
    "cost_of_transport",
    "mechanical_cost_of_transport",
)


def test_walk_json_reports_the_run_and_writes_the_log(capsys, tmp_path):
    log = tmp_path / "walk.csv"
    rc = main(["walk", "--course", "flat", "--max-time", "3", "--seed", "2", "--json",
               "--log", str(log)])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert rc == 0, out  # walking when the time ran out
    for key in KEYS:
        assert key in out
    assert out["status"] == "timeout" and out["schema_version"] == 1
    assert out["strides"] >= 5 and out["distance"] > 3.0
    assert out["double_support_fraction"] > 0.05 and out["flight_fraction"] < 0.01
    assert len(out["vlo_error_rms"]) == 2 and out["course"] == "flat"
    # The drives as hop reports them: the six drives, and the cost of transport from them.
    drives = out["drives"]
    assert sorted(drives) == sorted(f"{s}_{a}" for s in ("left", "right")
                                    for a in ("hip", "knee", "thrust"))  # fmt: skip
    weight_distance = 80.0 * 9.81 * out["distance"]
    drawn = sum(d["energy_j"] for d in drives.values())
    work = sum(d["mechanical_work_j"] for d in drives.values())
    assert out["cost_of_transport"] == pytest.approx(drawn / weight_distance, rel=1e-6)
    assert out["mechanical_cost_of_transport"] == pytest.approx(work / weight_distance, rel=1e-6)
    assert 0.0 < out["mechanical_cost_of_transport"] < out["cost_of_transport"] < 2.0
    assert drives["left_hip"]["copper_loss_j"] > 0.0
    header = log.read_text().splitlines()[0].split(",")
    assert "root_pitch_rad" in header and "right_thrust_force_n" in header
    assert header[-2:] == ["phase", "events"]
    assert "touchdown:right" in log.read_text()


def test_walk_prints_one_line_without_json(capsys):
    assert main(["walk", "--max-time", "1"]) == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith("timeout: ") and out.count("\n") == 0 and "strides" in out


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--gait", "hop"], "--gait"),
        (["--gait", "run", "--speed", "5"], "--speed"),
        (["--speed", "3"], "--speed"),
        (["--speed", "nan"], "--speed"),
        (["--seed", "-1"], "--seed"),
        (["--planner", "lqr"], "--planner"),
        (["--gait", "run", "--planner", "template"], "--planner"),
        (["--max-time", "0"], "--max-time"),
        (["--course", "/no/such/course.toml"], "--course"),
    ],
)
def test_bad_walk_flags_exit_2_with_one_sentence(capsys, argv, flag):
    assert main(["walk", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert flag in err and err.count("\n") == 0 and err.endswith(".")


def test_walk_blind_hides_the_map_and_says_so(capsys):
    """`--blind` gives the controller no course map; on flat ground the map changes no
    step, so the walk is the same step for step, and the JSON says it was blind."""
    outs = []
    for flags in ([], ["--blind"]):
        assert main(["walk", "--max-time", "2", "--json", *flags]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    seen, blind = outs
    assert (seen["blind"], blind["blind"]) == (False, True)
    assert blind["strides"] == seen["strides"] and blind["distance"] == seen["distance"]


def test_a_gait_override_of_the_energy_replaces_the_fitted_one():
    from leg_sim.commands.walk import walk

    run = walk("flat", max_time=0.5, gait_overrides={"energy": 818.0})
    assert run.controller.gait.energy == 818.0


def test_the_planner_flag_picks_the_return_maps_stabiliser_or_the_templates_deadbeat(capsys):
    """The default walk is stabilised on the biped's own return map; ``--planner template``
    walks it on the template's two-step deadbeat instead, a different walk."""
    runs = {}
    for planner in ("return-map", "template"):
        rc = main(["walk", "--max-time", "4", "--planner", planner, "--json"])
        runs[planner] = json.loads(capsys.readouterr().out)
        assert rc == 0 and runs[planner]["planner"] == planner
        assert runs[planner]["strides"] >= 7
    assert runs["return-map"]["distance"] != runs["template"]["distance"]
