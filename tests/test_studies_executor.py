"""The study executor: the same chunk files on every backend, lost workers retried,
resume that computes only what is missing, and refusals of folders that are not this
study's. A cheap seeded trial stands in for a rollout (the anchor's studies are in
test_studies_anchor.py)."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from leg_sim.studies.chunk_store import MANIFEST, chunk_path
from leg_sim.studies.executor import (
    DaskBackend,
    ProcessPoolBackend,
    SerialBackend,
    make_backend,
)
from leg_sim.studies.runner import StudySpec, run_study
from leg_sim.validation import InputError

N_TASKS = 12
CHUNK = 3


def seeded_trial(task: dict) -> dict:
    """A seeded draw; with ``kill_once`` (a file path) the first call to find the file
    deletes it and SIGKILLs its own worker, mid-chunk."""
    marker = task.get("kill_once")
    if marker and task["seed"] % CHUNK == 1 and os.path.exists(marker):
        os.unlink(marker)
        os.kill(os.getpid(), signal.SIGKILL)
    rng = np.random.default_rng(task["seed"])
    x = rng.normal(size=50)
    return {"mean": float(x.mean()), "max": float(x.max()), "pid_free": True}


def spec(inputs=None, kill_once: str | None = None, n=N_TASKS) -> StudySpec:
    tasks = [{"seed": 100 + i, "kill_once": kill_once} for i in range(n)]
    return StudySpec("toy", inputs or {"n": n}, tasks, seeded_trial, CHUNK)


def chunk_bytes(out: Path) -> list[bytes]:
    return [p.read_bytes() for p in sorted((out / "chunks").glob("chunk-*.json"))]


@pytest.fixture(scope="module")
def serial_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    run = run_study(spec(), out, SerialBackend(), quiet=True)
    assert run.finished and run.computed_chunks == N_TASKS // CHUNK
    return out, run.results


@pytest.fixture(scope="module")
def local_cluster():
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


@pytest.fixture
def dask_backend(local_cluster):
    """A DaskBackend on the module's cluster, closed after the test (its workers'
    profiler started again)."""
    backend = DaskBackend(client=local_cluster)
    yield backend
    backend.close()


def test_process_pool_writes_the_serial_chunks_bit_for_bit(tmp_path, serial_reference):
    ref, results = serial_reference
    backend = ProcessPoolBackend(2)
    try:
        run = run_study(spec(), tmp_path, backend, quiet=True)
    finally:
        backend.close()
    assert run.results == results
    assert chunk_bytes(tmp_path) == chunk_bytes(ref)


def test_dask_local_cluster_writes_the_serial_chunks_bit_for_bit(
    tmp_path, serial_reference, dask_backend
):
    ref, results = serial_reference
    run = run_study(spec(), tmp_path, dask_backend, quiet=True)
    assert run.results == results
    assert chunk_bytes(tmp_path) == chunk_bytes(ref)


def profiler_state(task: dict) -> dict:
    """Whether the Dask worker running this task has its statistical profiler on."""
    from distributed import get_worker

    pc = get_worker().periodic_callbacks.get("profile")
    return {"seed": task["seed"], "profiling": bool(pc is not None and pc.is_running())}


def workers_profiling(client) -> list[bool]:
    def state(dask_worker):
        pc = dask_worker.periodic_callbacks.get("profile")
        return bool(pc is not None and pc.is_running())

    return list(client.run(state).values())


def test_a_dask_study_pauses_the_workers_profiler_and_restores_it(tmp_path, local_cluster):
    assert workers_profiling(local_cluster) == [True, True]  # a plain cluster's default
    toy = StudySpec("profiler", {}, [{"seed": i} for i in range(4)], profiler_state, 1)
    backend = DaskBackend(client=local_cluster)
    try:
        run = run_study(toy, tmp_path, backend, quiet=True)
    finally:
        backend.close()
    assert [r["profiling"] for r in run.results] == [False] * 4
    assert workers_profiling(local_cluster) == [True, True]


def test_a_pool_worker_killed_mid_chunk_is_retried(tmp_path, serial_reference):
    ref, results = serial_reference
    marker = tmp_path / "kill-once"
    marker.write_text("")
    backend = ProcessPoolBackend(2)
    try:
        run = run_study(spec(kill_once=str(marker)), tmp_path / "out", backend, quiet=True)
    finally:
        backend.close()
    assert not marker.exists()  # a worker did die
    assert run.results == results


def test_a_dask_worker_killed_mid_chunk_is_retried(tmp_path, serial_reference, dask_backend):
    ref, results = serial_reference
    marker = tmp_path / "kill-once"
    marker.write_text("")
    run = run_study(spec(kill_once=str(marker)), tmp_path / "out", dask_backend, quiet=True)
    assert not marker.exists()
    assert run.results == results


def test_resume_computes_only_the_missing_chunks(tmp_path, serial_reference):
    ref, results = serial_reference
    run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    chunk_path(tmp_path, 1).unlink()
    chunk_path(tmp_path, 3).unlink()
    kept = chunk_path(tmp_path, 0).stat().st_mtime_ns
    run = run_study(spec(), tmp_path, SerialBackend(), resume=True, quiet=True)
    assert (run.computed_chunks, run.reused_chunks) == (2, 2)
    assert run.results == results
    assert chunk_path(tmp_path, 0).stat().st_mtime_ns == kept
    assert chunk_bytes(tmp_path) == chunk_bytes(ref)


def test_resume_of_a_finished_study_computes_nothing(tmp_path):
    run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    run = run_study(spec(), tmp_path, SerialBackend(), resume=True, quiet=True)
    assert run.computed_chunks == 0 and run.finished
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before


def test_a_corrupt_chunk_file_is_recomputed_on_resume(tmp_path, serial_reference):
    ref, _ = serial_reference
    run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    chunk_path(tmp_path, 2).write_text('{"manifest": {}, "trials": []}')
    run = run_study(spec(), tmp_path, SerialBackend(), resume=True, quiet=True)
    assert run.computed_chunks == 1
    assert chunk_bytes(tmp_path) == chunk_bytes(ref)


def test_resume_with_a_changed_input_is_refused_naming_it(tmp_path):
    run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    with pytest.raises(InputError, match=r"--resume.*\bn: 12 there, 9 now"):
        run_study(spec({"n": 9}, n=9), tmp_path, SerialBackend(), resume=True, quiet=True)


def test_a_non_empty_folder_without_resume_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not empty.*--resume"):
        run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    assert not (tmp_path / MANIFEST).exists()


def test_each_chunk_file_records_inputs_code_version_and_seeds(tmp_path):
    run_study(spec(), tmp_path, SerialBackend(), quiet=True)
    data = json.loads(chunk_path(tmp_path, 1).read_text())
    m = data["manifest"]
    assert m["seeds"] == [103, 104, 105]
    assert len(m["code_version"]["source_sha256"]) == 64 and m["inputs_sha256"]
    assert [t["task"]["seed"] for t in data["trials"]] == m["seeds"]
    assert not list((tmp_path / "chunks").glob(".*"))  # no temporary files left


def test_scheduler_without_dask_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r"pip install -e '\.\[dask\]'"):
        make_backend(scheduler="tcp://127.0.0.1:8786")


def test_backend_flags(monkeypatch):
    assert isinstance(make_backend(1), SerialBackend)
    assert make_backend(3).workers == 3
    with pytest.raises(InputError, match="--workers"):
        make_backend(0)
    with pytest.raises(InputError, match="--workers and --scheduler"):
        make_backend(2, "tcp://127.0.0.1:8786")


def test_slip_map_rows_through_the_executor_equal_the_serial_loop(tmp_path):
    import importlib.util

    from leg_sim.templates.slip import SlipParams

    path = Path(__file__).resolve().parents[1] / "scripts" / "slip_stability_map.py"
    mod_spec = importlib.util.spec_from_file_location("slip_stability_map", path)
    script = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(script)
    alphas = np.array([60.0, 68.0, 75.0])
    args = (np.array([4.0, 6.0]), alphas, lambda v: SlipParams(), float, "speed", True)
    serial = script.eigen_rows(*args)
    chunked = script.eigen_rows(*args, (SerialBackend(), tmp_path, False))
    np.testing.assert_array_equal(chunked, serial)
    assert len(list((tmp_path / "chunks").glob("chunk-*.json"))) == 2
