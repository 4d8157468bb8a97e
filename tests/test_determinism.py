"""Same inputs and seed, same bits: across runs, processes and worker counts."""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys

import pytest

from leg_sim.cli import main

FAST = ["--no-figures", "--no-sensitivity", "--json"]


def quiet_main(argv):
    with (
        contextlib.redirect_stdout(io.StringIO()) as out,
        contextlib.redirect_stderr(io.StringIO()),
    ):
        status = main(argv)
    return status, out.getvalue()


@pytest.fixture(scope="module")
def grids(tmp_path_factory):
    one = tmp_path_factory.mktemp("w1")
    two = tmp_path_factory.mktemp("w2")
    assert quiet_main(["walking-grid", "--out", str(one), "--workers", "1", *FAST])[0] == 0
    p = subprocess.run(
        [sys.executable, "-m", "leg_sim.cli", "walking-grid", "--out", str(two), "--workers", "2",
         *FAST],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    return one, two


@pytest.mark.parametrize("name", ["candidates.csv", "fixed_points.csv", "seed_table1.csv"])
def test_walking_grid_is_bit_identical_for_1_and_2_workers(grids, name):
    one, two = grids
    a, b = (one / name).read_bytes(), (two / name).read_bytes()
    assert a.count(b"\n") > 1
    assert a == b


def test_slip_stability_json_is_identical_across_runs_and_processes(tmp_path):
    argv = ["slip-stability", "--speed", "5", "--alpha-step", "0.5", "--json"]
    s1, out1 = quiet_main([*argv, "--out", str(tmp_path / "a")])
    p = subprocess.run(
        [sys.executable, "-m", "leg_sim.cli", *argv, "--out", str(tmp_path / "b")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert s1 == 0 and p.returncode == 0, p.stderr
    assert out1 == p.stdout
    a = (tmp_path / "a" / "slip_stability.json").read_bytes()
    assert a == (tmp_path / "b" / "slip_stability.json").read_bytes()


def test_hop_log_is_bit_identical_for_the_same_seed(tmp_path):
    logs = []
    for run in ("a", "b", "c"):
        log = tmp_path / f"{run}.csv"
        seed = "3" if run != "c" else "4"
        status, _ = quiet_main(["hop", "--seed", seed, "--max-time", "1.0", "--log", str(log),
                                "--json"])  # fmt: skip
        assert status in (0, 1)
        logs.append(log.read_bytes())
    assert logs[0] == logs[1]
    assert logs[0] != logs[2]  # the seed drives the sensor noise
