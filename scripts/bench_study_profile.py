"""Profile: where the robustness study's Dask path spends time that the process pool does not.

Both executors are started once, warmed (one rollout on every worker), then timed on the
same study in interleaved runs (pool, Dask, pool, Dask, ...), so that load from other work
on a shared machine falls on both alike. Each rollout is wrapped to record, on its worker,
its own thread's CPU time and wall time; each process's CPU time is read before and after
every run (psutil). Per run this gives:

* throughput (rollouts/s) and the Dask / pool ratio of each adjacent pair;
* CPU s per rollout inside the trial (the rollout itself: differs only if the worker's
  environment makes the same code slower, e.g. glibc's ``MALLOC_TRIM_THRESHOLD_``);
* CPU s per rollout of the workers outside the trial (event loop, heartbeats, profiler,
  (de)serialisation) and of this process (pool manager; or Dask's scheduler, nannies and
  client, which a ``LocalCluster`` runs here);
* the workers' minor page faults and context switches per rollout;
* the workers' idle share: run wall time minus the trials' wall time (scheduling latency,
  load imbalance at the end);
* the size of one chunk's task payload and of its results as each executor sends them
  (bytes).

Dask variants (``--variants``, :data:`VARIANTS`): ``default`` (a plain ``LocalCluster``),
one setting changed each (``notrim``, ``noprof``, ``paused``: the executor's plugin that
pauses the profiler, ``quiet``: slower health checks, no work stealing), ``tuned`` (the
settings :func:`leg_sim.studies.executor.local_cluster` uses, and the plugin). Several
variants run in the same interleaved rotation; their idle clusters stay up meanwhile, so
this process's CPU time counts all of their schedulers and nannies (read it per variant
only when one variant runs).

Usage: ``python scripts/bench_study_profile.py [--trials 12] [--chunk-size 4] [--repeats 3]
[--variants default,tuned]``. Wall times; timings never appear in tests.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def timed_trial(task: dict) -> dict:
    """One robustness rollout with its thread CPU and wall time (s) on its worker."""
    from leg_sim.commands.studies import robustness

    c0, t0 = time.thread_time(), time.perf_counter()
    result = robustness.trial(task)
    return {
        "result": result,
        "cpu": time.thread_time() - c0,
        "wall": time.perf_counter() - t0,
        "pid": os.getpid(),
    }


def _spec(trials: int, chunk_size: int, seed: int):
    from leg_sim.commands.studies import robustness
    from leg_sim.studies.runner import StudySpec

    tasks = robustness.tasks(["stairs", "rough"], trials, seed, None)
    return StudySpec("profile", {"trials": trials, "seed": seed}, tasks, timed_trial, chunk_size)


def _cpu(pids: list[int]) -> dict[int, tuple[float, int, int]]:
    """(CPU s, minor page faults, context switches) of each process so far."""
    import psutil

    out = {}
    for pid in pids:
        p = psutil.Process(pid)
        t = p.cpu_times()
        with open(f"/proc/{pid}/stat") as f:  # field 10: minor faults
            minflt = int(f.read().rsplit(")", 1)[1].split()[7])
        switches = sum(p.num_ctx_switches())
        out[pid] = (t.user + t.system, minflt, switches)
    return out


def _timed_run(backend, spec, worker_pids: list[int]) -> dict:
    from leg_sim.studies.runner import run_study

    here = os.getpid()
    pids = [here, *worker_pids]
    with tempfile.TemporaryDirectory() as tmp:
        before = _cpu(pids)
        t0 = time.perf_counter()
        run = run_study(spec, Path(tmp), backend, quiet=True)
        wall = time.perf_counter() - t0
        after = _cpu(pids)
    assert run.finished
    n = len(spec.tasks)
    trial_cpu = sum(r["cpu"] for r in run.results)
    trial_wall = sum(r["wall"] for r in run.results)
    workers_cpu = sum(after[p][0] - before[p][0] for p in worker_pids)
    faults = sum(after[p][1] - before[p][1] for p in worker_pids)
    switches = sum(after[p][2] - before[p][2] for p in worker_pids)
    return {
        "backend": backend.name,
        "seconds": wall,
        "rollouts_per_second": n / wall,
        "trial_cpu_per_rollout": trial_cpu / n,
        "trial_wall_over_cpu": trial_wall / trial_cpu,
        "worker_cpu_outside_trials_per_rollout": (workers_cpu - trial_cpu) / n,
        "main_process_cpu_per_rollout": (after[here][0] - before[here][0]) / n,
        "worker_page_faults_per_rollout": faults / n,
        "worker_context_switches_per_rollout": switches / n,
        "worker_idle_share": 1.0 - trial_wall / (wall * len(worker_pids)),
        "results": [r["result"] for r in run.results],
    }


#: Dask settings each variant changes from a plain LocalCluster (``tuned``: the executor's).
VARIANTS = {
    "default": {},
    "notrim": {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None},
    "noprof": {"distributed.worker.profile.enabled": False},
    "paused": {},  # the default, with the executor's PausedProfiler plugin
    "quiet": {
        "distributed.admin.tick.interval": "1s",
        "distributed.admin.system-monitor.interval": "5s",
        "distributed.worker.memory.monitor-interval": "1s",
        "distributed.scheduler.work-stealing": False,
    },
}


def _dask_cluster(variant: str):
    """A 2-worker LocalCluster with the variant's settings (``tuned``: the executor's)."""
    import dask
    import distributed

    from leg_sim.studies.executor import ROLLOUT_WORKER_CONFIG

    if variant == "tuned":
        cfg = ROLLOUT_WORKER_CONFIG
    elif variant in VARIANTS:
        cfg = VARIANTS[variant]
    else:
        raise SystemExit(f"--variants: unknown {variant!r} ({', '.join(VARIANTS)}, tuned)")
    # An earlier variant's Nanny left its trim threshold in os.environ (it runs in this
    # process); without this, every later variant's workers would inherit it.
    os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    with dask.config.set(cfg):
        return distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        )


def _payload_bytes(spec) -> dict:
    """Bytes of one chunk's task payload and results as each executor sends them: the
    pool through multiprocessing's pickler, Dask through its own serialisation."""
    from multiprocessing.reduction import ForkingPickler

    from distributed.protocol import serialize_bytes

    from leg_sim.commands.studies import robustness
    from leg_sim.studies.executor import run_chunk

    tasks = spec.chunks()[0][1]
    results = [robustness.trial(t) for t in tasks]
    payload = (run_chunk, robustness.trial, tasks)
    return {
        "chunk_tasks_pool": len(ForkingPickler.dumps(payload)),
        "chunk_results_pool": len(ForkingPickler.dumps(results)),
        "chunk_tasks_dask": len(serialize_bytes(payload)),
        "chunk_results_dask": len(serialize_bytes(results)),
        "chunk_results_json": len(json.dumps(results)),
    }


def _spread(values: list[float]) -> dict:
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "n": len(values),
    }


def _print_row(row: dict) -> None:
    """One round of one backend as a line on stdout."""
    print(
        f"round {row['round']} {row['name']:13s} {row['rollouts_per_second']:5.2f} "
        f"rollouts/s; per rollout: trial CPU {row['trial_cpu_per_rollout']:.4f} s, workers' "
        f"other CPU {row['worker_cpu_outside_trials_per_rollout']:.4f} s, main process "
        f"{row['main_process_cpu_per_rollout']:.4f} s; workers idle "
        f"{100 * row['worker_idle_share']:.1f} %; page faults "
        f"{row['worker_page_faults_per_rollout']:.0f}, context switches "
        f"{row['worker_context_switches_per_rollout']:.0f}; trial wall/CPU "
        f"{row['trial_wall_over_cpu']:.3f}; load {row['load_average_1min']:.1f}",
        flush=True,
    )


def _summarise(rows: list[dict], order: list[str]) -> tuple[dict, dict]:
    """(each Dask variant's throughput over the pool's, round by round; every backend's
    measures), each as :func:`_spread`."""
    base = [x for x in rows if x["name"] == "pool"]
    ratios = {
        name: _spread(
            [
                m["rollouts_per_second"] / b["rollouts_per_second"]
                for m, b in zip([x for x in rows if x["name"] == name], base, strict=True)
            ]
        )
        for name in order[1:]
    }
    keys = (
        "rollouts_per_second",
        "trial_cpu_per_rollout",
        "worker_cpu_outside_trials_per_rollout",
        "main_process_cpu_per_rollout",
        "worker_idle_share",
        "worker_page_faults_per_rollout",
        "worker_context_switches_per_rollout",
    )
    per_backend = {
        name: {key: _spread([x[key] for x in rows if x["name"] == name]) for key in keys}
        for name in order
    }
    return ratios, per_backend


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=12, help="trials per course kind")
    ap.add_argument("--chunk-size", type=int, default=4, help="trials per chunk")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds")
    ap.add_argument("--variants", default="default,tuned", help="Dask variants, comma-separated")
    ap.add_argument("--json", type=Path, default=None, help="also write the result here")
    args = ap.parse_args(argv)

    import distributed

    from leg_sim.studies.executor import DaskBackend, ProcessPoolBackend

    spec = _spec(args.trials, args.chunk_size, seed=0)
    warm = _spec(1, 1, seed=99)
    variants = [v for v in args.variants.split(",") if v]
    pool = ProcessPoolBackend(2)
    clusters, backends = [], {"pool": pool}
    try:
        from leg_sim.studies.runner import run_study

        with tempfile.TemporaryDirectory() as tmp:
            run_study(warm, Path(tmp) / "w", pool, quiet=True)
        pids = {"pool": pool.worker_pids()}
        for v in variants:
            cluster = _dask_cluster(v)
            client = distributed.Client(cluster)
            clusters.append((cluster, client))
            backend = DaskBackend(client=client, pause_profiler=v in ("paused", "tuned"))
            client.run(timed_trial, warm.tasks[0])
            backends[f"dask-{v}"] = backend
            pids[f"dask-{v}"] = list(client.run(os.getpid).values())
        rows: list[dict] = []
        order = ["pool", *(f"dask-{v}" for v in variants)]
        for r in range(args.repeats):
            for name in order:
                row = _timed_run(backends[name], spec, pids[name])
                row.update(name=name, round=r, load_average_1min=os.getloadavg()[0])
                rows.append(row)
                _print_row(row)
    finally:
        pool.close()
        for cluster, client in clusters:
            client.close()
            cluster.close()
    same = all(row["results"] == rows[0]["results"] for row in rows)
    for row in rows:
        row.pop("results")
    ratios, per_backend = _summarise(rows, order)
    out = {
        "chunk_size": args.chunk_size,
        "rollouts": len(spec.tasks),
        "repeats": args.repeats,
        "payload_bytes": _payload_bytes(spec),
        "over_pool": ratios,
        "per_backend": per_backend,
        "identical_results": same,
        "rows": rows,
        "cpu_count": os.cpu_count(),
    }
    for name, s in ratios.items():
        print(
            f"{name} / pool: median {s['median']:.3f} (min {s['min']:.3f}, max {s['max']:.3f}, "
            f"{s['n']} pairs); chunk size {args.chunk_size}; identical results: {same}"
        )
    print("payload bytes:", out["payload_bytes"])
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
