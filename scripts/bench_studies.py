"""Benchmark: the robustness study's throughput on each executor backend, interleaved.

Rollouts per second of the same small robustness study (random staircases and rough
grounds, full courses) in this process (1 worker), on a 2-process pool, on a 2-worker
``dask.distributed.LocalCluster`` set up for rollouts (:func:`leg_sim.studies.executor.
local_cluster`, the profiler paused) and, as the baseline of that set-up, on a plain
``LocalCluster`` with its profiler running. Every round runs them all in turn (serial,
pool, tuned Dask, plain Dask), so that load from other work on a shared machine falls on
each alike; the ratios 2 workers / 1 worker (target >= 1.8) and Dask / pool (target >=
0.9: overhead under 10 %) are taken within each round and reported as median, min and
max over ``--repeats`` rounds. The pool is started and warmed once; a cluster is started,
warmed (one rollout on every worker: imports, numba cache, calibration load; excluded
from the timing) and closed in each round, so that no idle cluster runs beside the other
backends. The time a bare 2-process pool takes to start and run a no-op is reported
apart (what a process backend would add to a 0.3 s numba kernel such as the walking
grid's). Wall time; and, since wall time on a shared machine moves with the other work,
also the CPU time per rollout of all of a backend's processes (its pool's / Dask's:
the share of the pool's throughput Dask would reach on cores of its own).

Usage: ``python scripts/bench_studies.py [--trials 24] [--chunk-size 4] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def _spec(trials: int, chunk_size: int, seed: int):
    from leg_sim.commands.studies import robustness
    from leg_sim.studies.runner import StudySpec

    tasks = robustness.tasks(["stairs", "rough"], trials, seed, None)
    inputs = {"trials": trials, "seed": seed, "bench": True}
    return StudySpec("robustness-bench", inputs, tasks, robustness.trial, chunk_size)


def _warm(task: dict) -> dict:
    """One rollout in a worker: its imports, numba cache and calibration loaded."""
    from leg_sim.commands.studies import robustness

    return robustness.trial(task)


def _worker_pids(backend) -> list[int]:
    """The backend's worker processes (none for this process)."""
    if hasattr(backend, "client"):
        return list(backend.client.run(os.getpid).values())
    if hasattr(backend, "worker_pids"):
        return backend.worker_pids()
    return []


def _cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time (s) of the processes so far."""
    import psutil

    return sum(sum(psutil.Process(pid).cpu_times()[:2]) for pid in pids)


def _timed(backend, spec, warm_spec) -> dict:
    from leg_sim.studies.runner import run_study

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        if hasattr(backend, "client"):  # every Dask worker, not only those given a chunk
            backend.client.run(_warm, warm_spec.tasks[0])
        run_study(warm_spec, Path(tmp) / "warm", backend, quiet=True)
        startup = time.perf_counter() - t0
        pids = [os.getpid(), *_worker_pids(backend)]
        c0 = _cpu_seconds(pids)
        t0 = time.perf_counter()
        run = run_study(spec, Path(tmp) / "study", backend, quiet=True)
        seconds = time.perf_counter() - t0
        cpu = _cpu_seconds(pids) - c0
    assert run.finished
    return {
        "backend": backend.name,
        "workers": backend.workers,
        "rollouts": len(spec.tasks),
        "seconds": seconds,
        "rollouts_per_second": len(spec.tasks) / seconds,
        "warmup_seconds": startup,
        # CPU time of this process (the pool's manager; a LocalCluster's scheduler,
        # nannies and client) and of the workers, per rollout: what the executor costs
        # on a machine whose cores it has to itself.
        "cpu_seconds_per_rollout": cpu / len(spec.tasks),
        "results": run.results,
    }


def _noop(task: dict) -> dict:
    return {"seed": task["seed"]}


def pool_startup_seconds(workers: int = 2) -> float:
    """Wall time to start a spawned pool and run one no-op chunk per worker."""
    from leg_sim.studies.executor import ProcessPoolBackend
    from leg_sim.studies.runner import StudySpec, run_study

    spec = StudySpec("noop", {}, [{"seed": i} for i in range(workers)], _noop, 1)
    backend = ProcessPoolBackend(workers)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_study(spec, Path(tmp), backend, quiet=True)
        seconds = time.perf_counter() - t0
    backend.close()
    return seconds


def _dask_rows(spec, warm, tuned: bool) -> dict:
    """A fresh 2-worker cluster (tuned or plain), warmed, timed on ``spec``, closed."""
    import distributed

    from leg_sim.studies.executor import DaskBackend, local_cluster

    cluster = (
        local_cluster(2)
        if tuned
        else distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        )
    )
    try:
        with distributed.Client(cluster) as client:
            backend = DaskBackend(client=client, pause_profiler=tuned)
            try:
                row = _timed(backend, spec, warm)
            finally:
                backend.close()
    finally:
        cluster.close()
    row["backend"] = "dask" if tuned else "dask-plain"
    return row


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=24, help="trials per course kind")
    ap.add_argument("--chunk-size", type=int, default=4, help="trials per chunk")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds")
    args = ap.parse_args(argv)

    from leg_sim.studies.executor import ProcessPoolBackend, SerialBackend

    spec = _spec(args.trials, args.chunk_size, seed=0)
    warm = _spec(2, 1, seed=99)  # four short chunks, so that both workers get some
    pool = ProcessPoolBackend(2)
    rounds = []
    try:
        for r in range(args.repeats):
            rows = [_timed(SerialBackend(), spec, warm), _timed(pool, spec, warm)]
            rows += [_dask_rows(spec, warm, tuned=True), _dask_rows(spec, warm, tuned=False)]
            for row in rows:
                print(
                    f"round {r} {row['backend']:12s} {row['workers']} workers: "
                    f"{row['rollouts']} rollouts in {row['seconds']:6.2f} s = "
                    f"{row['rollouts_per_second']:5.2f} rollouts/s (warm-up "
                    f"{row['warmup_seconds']:.2f} s), {row['cpu_seconds_per_rollout']:.4f} CPU s "
                    "a rollout in all its processes",
                    flush=True,
                )
            rounds.append({row["backend"]: row for row in rows})
            rounds[-1]["load_average_1min"] = os.getloadavg()[0]
    finally:
        pool.close()
    reference = rounds[0]["serial"]["results"]
    same = all(
        row["results"] == reference
        for rnd in rounds
        for row in rnd.values()
        if isinstance(row, dict)
    )
    for rnd in rounds:
        for row in rnd.values():
            if isinstance(row, dict):
                row.pop("results")

    def ratio(a: str, b: str) -> dict:
        return _spread(
            [rnd[a]["rollouts_per_second"] / rnd[b]["rollouts_per_second"] for rnd in rounds]
        )

    def cpu_ratio(a: str, b: str) -> dict:  # b's CPU per rollout over a's: a's efficiency
        return _spread(
            [
                rnd[b]["cpu_seconds_per_rollout"] / rnd[a]["cpu_seconds_per_rollout"]
                for rnd in rounds
            ]
        )

    startup = pool_startup_seconds()
    out = {
        "chunk_size": args.chunk_size,
        "rollouts": len(spec.tasks),
        "repeats": args.repeats,
        "rounds": rounds,
        "pool2_over_serial": ratio("process-pool", "serial"),
        "dask2_over_pool2": ratio("dask", "process-pool"),
        "plain_dask2_over_pool2": ratio("dask-plain", "process-pool"),
        # 2 workers' throughput over 1 worker's on 2 cores of their own: 2 x the ratio.
        "pool2_over_serial_by_cpu": {
            k: 2.0 * v for k, v in cpu_ratio("process-pool", "serial").items()
        },
        "dask2_over_pool2_by_cpu": cpu_ratio("dask", "process-pool"),
        "plain_dask2_over_pool2_by_cpu": cpu_ratio("dask-plain", "process-pool"),
        "identical_results": same,
        "pool_startup_seconds": startup,
        "cpu_count": os.cpu_count(),
        "load_average_1min": [rnd["load_average_1min"] for rnd in rounds],
    }

    def text(name: str) -> str:
        s = out[name]
        return f"{s['median']:.2f} ({s['min']:.2f}-{s['max']:.2f})"

    print(
        f"over {args.repeats} rounds, median (min-max): 2 workers / 1 worker "
        f"{text('pool2_over_serial')} (target >= 1.8), by CPU time "
        f"{text('pool2_over_serial_by_cpu')}; "
        f"Dask / pool {text('dask2_over_pool2')} "
        f"(target >= 0.9), a plain LocalCluster {text('plain_dask2_over_pool2')}; by CPU time "
        f"per rollout (pool's / Dask's) {text('dask2_over_pool2_by_cpu')}, plain "
        f"{text('plain_dask2_over_pool2_by_cpu')}; chunk size "
        f"{args.chunk_size}; identical results: {same}; bare 2-process pool start + no-op "
        f"{startup:.2f} s; load average "
        + ", ".join(f"{x:.1f}" for x in out["load_average_1min"])
        + f" on {out['cpu_count']} cores"
    )
    return out


if __name__ == "__main__":
    main()
