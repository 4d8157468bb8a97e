"""``leg-sim study``: the jointed leg's studies through the executor, small and short.

The same study on a Dask LocalCluster (set up for rollouts) and on the process pool, bit
for bit; a study
SIGKILLed half way and resumed equals an uninterrupted one; resume of a finished study
does nothing; changed inputs are refused; the basin's scoring and the parameter study's
designs do what they say.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from leg_sim.cli import main
from leg_sim.commands.studies import basin, parameters, robustness
from leg_sim.commands.studies.basin_grid import hops_to_return
from leg_sim.commands.study import run_named
from leg_sim.studies.executor import ProcessPoolBackend, local_cluster
from leg_sim.studies.leg_design import LegDesign, series_split
from leg_sim.studies.runner import run_study

ROOT = Path(__file__).resolve().parents[1]
#: A robustness study of 6 short rollouts, one per chunk.
SMALL = [
    "robustness",
    "--trials",
    "1",
    "--studies",
    "stairs,rough,noise",
    "--max-time",
    "1.5",
    "--chunk-size",
    "1",
    "--seed",
    "4",
]


def chunk_bytes(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "chunks").glob("chunk-*.json"))}


def args_for(argv: list[str], out: Path) -> argparse.Namespace:
    from leg_sim.cli import build_parser

    return build_parser().parse_args(["study", *argv, "--out", str(out)])


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The small study run straight through in this process."""
    out = tmp_path_factory.mktemp("straight")
    summary = run_named(args_for([*SMALL, "--workers", "1", "--json"], out))
    assert summary["n_completed"] == summary["n_trials"] == 6
    return out


def test_study_on_a_local_cluster_equals_the_process_pool(tmp_path, uninterrupted, capsys):
    distributed = pytest.importorskip("distributed")
    spec = robustness.build(args_for(SMALL, tmp_path))
    pool = ProcessPoolBackend(2)
    try:
        run_study(spec, tmp_path / "pool", pool, quiet=True)
    finally:
        pool.close()
    with local_cluster(2) as cluster, distributed.Client(cluster) as client:
        argv = ["study", *SMALL, "--scheduler", cluster.scheduler_address, "--json"]
        assert main([*argv, "--out", str(tmp_path / "dask")]) == 0
        # The cluster set up for rollouts: no profiler, no glibc trim threshold.
        env = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
        callbacks = client.run(lambda dask_worker: sorted(dask_worker.periodic_callbacks))
    assert list(env.values()) == [None, None]
    assert all("profile" not in c and "heartbeat" in c for c in callbacks.values())
    summary = json.loads(capsys.readouterr().out)
    assert (summary["backend"], summary["workers"]) == ("dask", 2)
    ref = chunk_bytes(uninterrupted)
    assert len(ref) == 6
    assert chunk_bytes(tmp_path / "pool") == ref
    assert chunk_bytes(tmp_path / "dask") == ref


def test_a_study_killed_half_way_and_resumed_equals_an_uninterrupted_one(tmp_path, uninterrupted):
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "leg_sim.cli",
        "study",
        *SMALL,
        "--workers",
        "1",
        "--out",
        str(out),
        "--json",
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(list((out / "chunks").glob("chunk-*.json"))) < 2:
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        assert time.monotonic() < deadline
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    saved = len(chunk_bytes(out))
    assert 2 <= saved < 6, "the study finished before it could be killed"
    p = subprocess.run([*cmd, "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    summary = json.loads(p.stdout)
    assert summary["chunks_reused"] == saved and summary["chunks_computed"] == 6 - saved
    assert chunk_bytes(out) == chunk_bytes(uninterrupted)
    ref = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["table"] == ref["table"]


def test_resume_of_a_finished_study_does_nothing(uninterrupted, capsys):
    before = {p: p.stat().st_mtime_ns for p in uninterrupted.rglob("*")}
    assert (
        main(["study", *SMALL, "--workers", "1", "--out", str(uninterrupted), "--resume", "--json"])
        == 0
    )
    assert json.loads(capsys.readouterr().out) == json.loads(
        (uninterrupted / "summary.json").read_text()
    )
    assert {p: p.stat().st_mtime_ns for p in uninterrupted.rglob("*")} == before


def test_resume_with_a_changed_input_is_refused(uninterrupted, capsys):
    argv = [a if a != "1.5" else "2.0" for a in SMALL]
    status = main(["study", *argv, "--workers", "1", "--out", str(uninterrupted), "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "--resume" in err[0] and "max_time: 1.5 there, 2.0 now" in err[0]


def test_a_study_into_a_non_empty_folder_without_resume_is_refused(uninterrupted, capsys):
    status = main(["study", *SMALL, "--out", str(uninterrupted)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "--resume" in err[0]


def test_hops_to_return_needs_the_apexes_to_stay_within_tolerance():
    t = (1.1, 1.0)
    assert hops_to_return([(1.105, 1.04), (1.1, 1.0), (1.1, 1.0)], t) == 1
    assert hops_to_return([(1.2, 1.0), (1.1, 1.0), (1.1, 1.0)], t) == 2
    # Within tolerance once, then away again: not returned at that hop.
    assert hops_to_return([(1.1, 1.0), (1.2, 1.0), (1.1, 1.0), (1.1, 1.0)], t) == 3
    assert hops_to_return([(1.2, 1.0), (1.1, 1.0)], t) == -1  # nothing confirms it
    assert hops_to_return([], t) == -1
    # One target per apex (the stairs planner's): judged against each hop's own.
    stairs = [(1.3, 0.4), (1.2, 0.5), (1.2, 0.5)]
    assert hops_to_return(stairs, [(1.1, 1.0), (1.2, 0.5), (1.2, 0.5)]) == 2
    assert hops_to_return([], []) == -1  # a run that ended before its first apex


def test_basin_maps_anchor_and_template_on_the_same_grid(tmp_path):
    summary = run_named(
        args_for(["basin", "--grid", "2", "--max-hops", "3", "--workers", "1", "--json"], tmp_path)
    )
    anchor = summary["anchor_hops"][0]
    template = summary["template_hops"]
    assert len(anchor) == len(template) == 2 and all(len(r) == 2 for r in anchor)
    cell = summary["cell_area"]
    assert summary["anchor_area"] == pytest.approx(cell * sum(h >= 1 for r in anchor for h in r))
    assert summary["template_area"] == pytest.approx(
        cell * sum(h >= 1 for r in template for h in r)
    )
    # The one-step deadbeat on its own map lands on the target at its first apex wherever
    # the target is reachable.
    assert min(h for r in template for h in r if h >= 1) == 1
    worse = sum(
        1
        for ra, rt in zip(anchor, template, strict=True)
        for a, t in zip(ra, rt, strict=True)
        if t >= 1 and (a < 0 or a > t)
    )
    assert summary["n_anchor_worse"] == worse == sum(summary["cost_counts"].values())
    assert set(summary["cost_counts"]) <= set(basin.COSTS)
    assert (tmp_path / "basin.png").stat().st_size > 0


def test_basin_on_stairs_moves_the_first_nosing():
    spec = basin.course_spec(str(ROOT / "leg_sim/courses/stairs_human.toml"))
    moved = basin.with_nosing_at(spec, 0.45)
    from leg_sim.terrain import Course

    assert Course.from_dict(moved).nosings()[0, 0] == pytest.approx(0.45)


def test_parameter_study_covers_each_parameter_on_common_courses():
    spec = parameters.build(argparse.Namespace(trials=2, max_time=1.0, seed=3, chunk_size=10))
    for p in parameters.PARAMETERS:
        assert len(p.values) >= 5 and p.nominal in p.values
    by_design: dict = {}
    for t in spec.tasks:
        by_design.setdefault((t["parameter"], t["value"]), []).append((t["spec"], t["seed"]))
    assert len(by_design) == 1 + sum(len(p.values) - 1 for p in parameters.PARAMETERS)
    courses = list(by_design.values())
    assert all(c == courses[0] for c in courses)  # every value hops the same courses
    design, config = parameters.setting("control_rate", 50.0)
    assert design == {} and config == {"control_substeps": 40}  # 0.5 ms physics steps


def test_a_design_is_the_leg_that_is_simulated():
    from leg_sim.physics import build_scene, leg_params

    k1, k2 = series_split(20000.0, 4.0)
    leg = leg_params(
        build_scene("flat", edit=LegDesign(k1=k1, k2=k2, m2=4.5, m3=1.0, thrust_force_limit=2000.0))
    )
    assert leg.series_stiffness == pytest.approx(20000.0) and leg.k1 / leg.k2 == pytest.approx(4)
    assert (leg.m2, leg.m3, leg.thrust_force_limit) == (4.5, 1.0, 2000.0)
    assert math.isclose(leg_params(build_scene("flat")).k1, 40000.0)


def test_a_parameter_trial_hops_the_changed_leg_with_its_own_calibration(monkeypatch):
    import leg_sim.commands.hop as hop_module

    spec = parameters.build(argparse.Namespace(trials=1, max_time=1.0, seed=0, chunk_size=10))
    task = next(t for t in spec.tasks if t["parameter"] == "knee_mass" and t["value"] == 4.5)
    legs = []
    real_hop = hop_module.hop

    def spy(*args, **kwargs):
        run = real_hop(*args, **kwargs)
        legs.append(run.controller.leg)
        return run

    monkeypatch.setattr(hop_module, "hop", spy)
    result = parameters.trial(task)
    assert result["status"] in ("timeout", "completed", "fell", "hit_riser")
    assert legs[0].m2 == 4.5  # the controller models the leg that is simulated
    assert result["calibrated"] is True


def test_a_rerun_attribution_counts_what_the_raised_leg_closes():
    from leg_sim.commands.studies.basin_reruns import attribute

    template = np.array([[1, 1], [-1, 1]])  # it cannot return from one start
    nominal = np.array([[[3, -1], [1, 2]]])  # 3 starts slower than the template
    charged = np.array([[["thrust limit", "thrust limit"], ["", "swing time"]]], dtype=object)
    rerun = np.array([[[1, 4], [1, 1]]])
    row = attribute(nominal, rerun, template, charged, 4, ("thrust limit",))
    assert (row["n_anchor_worse"], row["n_worse_closed"], row["n_faster"]) == (3, 2, 3)
    # Hops behind the template: 2, a failure (4 + 1 - 1 = 4) and 1; the rerun removes
    # 2, 1 and 1, and is itself 3 behind (4 hops against 1).
    assert (row["hop_gap"], row["hop_gap_closed"], row["hop_gap_rerun"]) == (7, 4, 3)
    assert row["charged"] == {"thrust limit": 2, "swing time": 1}
    assert row["charged_closed"] == {"thrust limit": 1, "swing time": 1}
    assert row["charge_confirmed_share"] == 0.5
    both = attribute(nominal, rerun, template, charged, 4, ("thrust limit", "swing time"))
    assert both["charge_confirmed_share"] == 2 / 3
    # The same starts unchanged by the rerun: nothing is confirmed.
    same = attribute(nominal, nominal, template, charged, 4, ("thrust limit",))
    assert (same["n_worse_closed"], same["hop_gap_closed"], same["charge_confirmed_share"]) == (
        0,
        0,
        0.0,
    )


def test_the_reruns_raise_the_thrust_and_the_drives_of_the_simulated_leg():
    from leg_sim.commands.studies.basin_reruns import DRIVE_RAISE, THRUST_RAISE, changes_for
    from leg_sim.physics import build_scene, leg_params

    nominal = leg_params(build_scene("flat"))
    design, config = changes_for("thrust")
    thrust = leg_params(build_scene("flat", edit=LegDesign(**design)))
    assert config == {}
    assert thrust.thrust_force_limit == pytest.approx(THRUST_RAISE * nominal.thrust_force_limit)
    assert thrust.screw_force == pytest.approx(THRUST_RAISE * nominal.screw_force)
    assert thrust.screw_force >= thrust.thrust_force_limit  # the motors do not bound it
    assert thrust.hip_torque_limit == nominal.hip_torque_limit
    design, config = changes_for("drives")
    drives = leg_params(build_scene("flat", edit=LegDesign(**design)))
    assert drives.hip_torque_limit == pytest.approx(DRIVE_RAISE * nominal.hip_torque_limit)
    assert drives.knee_torque_limit == pytest.approx(DRIVE_RAISE * nominal.knee_torque_limit)
    assert drives.thrust_force_limit == nominal.thrust_force_limit


def test_a_basin_rerun_is_measured_on_the_same_starts_and_seeds(tmp_path):
    argv = ["basin", "--grid", "2", "--max-hops", "3", "--rerun", "estimator", "--workers", "1"]
    summary = run_named(args_for([*argv, "--json"], tmp_path))
    assert summary["n_trials"] == summary["n_completed"] == 8
    chunks = [json.loads(p.read_text()) for p in sorted((tmp_path / "chunks").glob("*.json"))]
    trials = [t for c in chunks for t in c["trials"]]
    nominal = [t for t in trials if t["task"]["rerun"] is None]
    rerun = [t for t in trials if t["task"]["rerun"] == "estimator"]
    assert [t["task"]["seed"] for t in nominal] == [t["task"]["seed"] for t in rerun]
    assert all(t["task"]["config"]["noise_length"] == 0.0 for t in rerun)
    row = summary["reruns"]["estimator"]
    a = np.array(summary["anchor_hops"])
    r = np.array(row["anchor_hops"])
    t = np.array(summary["template_hops"])
    fails = 3 + 1
    a_h, r_h = np.where(a >= 1, a, fails), np.where(r >= 1, r, fails)
    assert row["n_faster"] == int((r_h < a_h).sum()) and row["n_slower"] == int((r_h > a_h).sum())
    worse = (t >= 1) & (a_h > t)
    assert row["n_anchor_worse"] == summary["n_anchor_worse"] == int(worse.sum())
    assert row["hop_gap"] == int((a_h - t)[worse].sum())
    assert row["n_worse_closed"] == int((worse & (r_h <= t)).sum())


def test_an_unknown_basin_rerun_is_refused_in_one_sentence(tmp_path, capsys):
    status = main(["study", "basin", "--rerun", "thrust,wings", "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "--rerun" in err[0] and "thrust, drives, estimator" in err[0]
    assert not (tmp_path / "b").exists()
