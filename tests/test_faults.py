"""Faults end cleanly: bad output paths fail in one sentence before any work starts, and
a study killed with SIGKILL half way leaves only complete, parseable result files."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from leg_sim.cli import main


class Reached(Exception):
    """The expensive work was started (a stub raises this)."""


def _stub(*args, **kwargs):
    raise Reached


def run_cli(argv, stubs=()):
    err = io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        for target in stubs:
            mp.setattr(target, _stub)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                status = main(argv)
        except SystemExit as exc:
            status = exc.code
        except Reached:
            status = "reached"
    return status, err.getvalue()


def one_error_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


# --------------------------------------------------------------------------- walking-grid --out


@pytest.mark.parametrize("kind", ["file", "under_file", "proc"])
def test_walking_grid_refuses_an_unwritable_out_before_the_filter(tmp_path, kind):
    f = tmp_path / "file.txt"
    f.write_text("x")
    out = {"file": f, "under_file": f / "sub", "proc": Path("/proc/self")}[kind]
    status, err = run_cli(
        ["walking-grid", "--out", str(out), "--no-figures", "--no-sensitivity"],
        stubs=["leg_sim.templates.walker_grid.run_filter"],
    )
    assert status == 2, (status, err)  # never "reached": the filter did not start
    line = one_error_line(err)
    assert str(out) in line or str(f) in line


# --------------------------------------------------------------------------- hop --log / --video


def test_hop_refuses_an_unwritable_log(tmp_path):
    status, err = run_cli(["hop", "--log", "/proc/self/leg.csv", "--max-time", "0.05"])
    assert status == 2
    assert "/proc/self/leg.csv" in one_error_line(err)


def test_hop_refuses_a_log_path_that_is_a_folder(tmp_path):
    status, err = run_cli(["hop", "--log", str(tmp_path), "--max-time", "0.05"])
    assert status == 2
    assert "directory" in one_error_line(err)


def test_hop_log_in_a_missing_folder_is_created_and_complete(tmp_path):
    log = tmp_path / "new" / "deeper" / "hop.csv"
    status, err = run_cli(["hop", "--log", str(log), "--max-time", "0.3", "--json"])
    assert status in (0, 1), err
    rows = list(csv.reader(log.open()))
    assert rows[0][0] == "time_s" and len(rows) > 2
    assert all(len(r) == len(rows[0]) for r in rows)
    assert [p.name for p in log.parent.iterdir()] == ["hop.csv"]  # no .part left behind


@pytest.mark.parametrize(
    "video,why",
    [("clip.avi", "must end in .mp4"), ("/proc/self/clip.mp4", "not writable"), ("DIR", "")],
)
def test_hop_refuses_a_bad_video_path_before_the_rollout(tmp_path, video, why):
    if video == "DIR":
        (tmp_path / "d.mp4").mkdir()
        video, why = str(tmp_path / "d.mp4"), "directory"
    status, err = run_cli(["hop", "--video", video], stubs=["leg_sim.commands.hop.hop"])
    assert status == 2, (status, err)
    assert why in one_error_line(err)


# --------------------------------------------------------------------------- SIGKILL mid-study


def _complete(path: Path) -> None:
    """Raise unless ``path`` is a whole result file of its type."""
    text = path.read_text()
    if path.suffix == ".json":
        json.loads(text)
    elif path.suffix == ".csv":
        assert text.endswith("\n")
        rows = list(csv.reader(text.splitlines()))
        assert rows and all(len(r) == len(rows[0]) for r in rows)
        for r in rows[1:]:
            [float(v) for v in r if v != ""]
    elif path.suffix == ".png":
        data = path.read_bytes()
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82")


@pytest.mark.parametrize("wait_for", ["candidates.csv", "summary.json"])
def test_sigkill_after_candidates_leaves_complete_files_only(tmp_path, wait_for):
    out = tmp_path / "study"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.Popen(
        [sys.executable, "-m", "leg_sim.cli", "walking-grid", "--out", str(out), "--json",
         "--workers", "1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    try:
        t0 = time.monotonic()
        while not ((out / "candidates.csv").exists() and (out / wait_for).exists()):
            assert p.poll() is None, "the study ended before writing candidates.csv"
            assert time.monotonic() - t0 < 120, "no candidates.csv after 120 s"
            time.sleep(0.002)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    names = sorted(q.name for q in out.iterdir())
    results = [n for n in names if not n.startswith(".")]
    assert "candidates.csv" in results and wait_for in results
    for n in results:
        _complete(out / n)
    # Anything half-written is a hidden temporary sibling, never a result name.
    assert all(n.endswith((".tmp", ".png", ".part")) for n in names if n.startswith("."))
    if "summary.json" in results:  # written right after candidates.csv, so it may be missing
        s = json.loads((out / "summary.json").read_text())
        assert s["n_candidates"] == sum(1 for _ in open(out / "candidates.csv")) - 1


# --------------------------------------------------------------------------- robustness script


def test_robustness_script_records_every_trial_and_its_cause(tmp_path):
    out = tmp_path / "rob"
    p = subprocess.run(
        [sys.executable, "scripts/robustness.py", "--out", str(out), "--trials", "1",
         "--studies", "stairs,params", "--seed", "5", "--max-time", "6"],
        capture_output=True, text=True, timeout=120, cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    lines = (out / "trials.jsonl").read_text().splitlines()
    recs = [json.loads(ln) for ln in lines]
    assert len(recs) == 1 + 4  # one stairs trial, four template errors
    for r in recs:
        assert r["status"] and r["status"] not in ("error", "not_applied"), r
        assert isinstance(r["end_x"], float) and isinstance(r["end_time"], float)
    s = json.loads((out / "summary.json").read_text())
    assert s["finished"] and s["n_trials"] == 5
    for row in s["table"]:
        assert row["completed"] + sum(row["failure_causes"].values()) == row["trials"]
        assert len(row["failures"]) == row["trials"] - row["completed"]
    assert not [q for q in out.iterdir() if q.name.startswith(".")]


def test_robustness_script_refuses_bad_flags(tmp_path):
    p = subprocess.run(
        [sys.executable, "scripts/robustness.py", "--out", str(tmp_path), "--trials", "0"],
        capture_output=True, text=True, timeout=60, cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    assert p.returncode == 2 and "--trials" in one_error_line(p.stderr)


def test_robustness_script_runs_one_level_alone(tmp_path):
    out = tmp_path / "row"
    p = subprocess.run(
        [sys.executable, "scripts/robustness.py", "--out", str(out), "--trials", "2",
         "--studies", "noise", "--levels", "sx0.02_sv0.1", "--max-time", "1"],
        capture_output=True, text=True, timeout=120, cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    recs = [json.loads(ln) for ln in (out / "trials.jsonl").read_text().splitlines()]
    assert [(r["level"], r["trial"]) for r in recs] == [("sx0.02_sv0.1", 0), ("sx0.02_sv0.1", 1)]


def test_robustness_script_refuses_an_unknown_level(tmp_path):
    p = subprocess.run(
        [sys.executable, "scripts/robustness.py", "--out", str(tmp_path), "--studies", "noise",
         "--levels", "sx1"],
        capture_output=True, text=True, timeout=60, cwd=Path(__file__).resolve().parents[1],
    )  # fmt: skip
    line = one_error_line(p.stderr)
    assert p.returncode == 2 and "--levels" in line and "sx0.02_sv0.1" in line


def test_demo_out_that_is_a_file_is_named_as_the_flag(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    status, err = run_cli(["demo", "--out", str(f)], stubs=["leg_sim.commands.hop.hop"])
    assert status == 2
    assert "--out" in one_error_line(err)
