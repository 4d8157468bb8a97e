"""Where a study's chunks run: this process, a local process pool, or a Dask cluster.

Every backend has one job: given a trial function and numbered chunks of tasks, yield
``(chunk index, results)`` as chunks finish, in whatever order they finish. The caller
(:mod:`leg_sim.studies.runner`) writes each chunk as it arrives and orders them by
index, so the results never depend on the backend or its worker count: every task
carries its own seed, and a chunk is computed by one worker, trial after trial.

* :class:`SerialBackend`: this process (``--workers 1``).
* :class:`ProcessPoolBackend`: ``N`` spawned worker processes (``--workers N``). A lost
  worker (killed, out of memory) breaks the pool; the backend starts a new pool and
  submits the unfinished chunks again, up to :data:`MAX_RETRIES` times per chunk.
* :class:`DaskBackend`: a ``dask.distributed`` scheduler (``--scheduler ADDRESS``). The
  scheduler re-runs the chunks of a lost worker on another one; the trial function is
  sent by reference, so every worker needs this leg-sim tree installed (checked: a
  worker whose code version differs is refused). While a study runs, each worker's
  statistical profiler is paused
  (:class:`leg_sim.studies.dask_plugins.PausedProfiler`); :func:`local_cluster` starts
  a local cluster with the settings rollouts run fastest under
  (:data:`ROLLOUT_WORKER_CONFIG`).

Trial functions must be module-level callables (picklable by name) that take one task
dict and return one JSON-ready dict.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from leg_sim.validation import InputError, check_int

#: Times a chunk is submitted again after its worker was lost.
MAX_RETRIES = 3
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 20.0

#: Dask settings for a cluster whose workers run rollouts (pure Python, GIL-bound, about
#: 0.3 s each; measured by scripts/bench_study_profile.py): no statistical profiler (it
#: samples the rollout's deep stack every 10 ms, on the worker's event loop, which
#: takes the GIL from the rollout), no glibc trim threshold (the Nanny's default
#: ``MALLOC_TRIM_THRESHOLD_=65536`` hands freed memory back to the system at once: the
#: rollout's page faults triple and its system time doubles), slower event-loop health
#: and system checks, and no work stealing (chunks are equal work, queued on the
#: scheduler).
ROLLOUT_WORKER_CONFIG = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
}

Chunk = tuple[int, Sequence[dict]]
Trial = Callable[[dict], dict]


def run_chunk(trial: Trial, tasks: Sequence[dict]) -> list[dict]:
    """Run ``trial`` on every task of one chunk, in order (on whichever worker)."""
    return [trial(task) for task in tasks]


class SerialBackend:
    """Every chunk in this process, in order."""

    workers = 1
    name = "serial"

    def run(self, trial: Trial, chunks: Sequence[Chunk]) -> Iterator[tuple[int, list[dict]]]:
        for index, tasks in chunks:
            yield index, run_chunk(trial, tasks)

    def close(self) -> None:
        """Nothing to release."""


class ProcessPoolBackend:
    """Chunks on ``workers`` spawned processes, a new pool after a lost worker."""

    name = "process-pool"

    def __init__(self, workers: int) -> None:
        self.workers = check_int("--workers", workers, lo=1, hi=4096)
        self._context = multiprocessing.get_context("spawn")
        self._pool: ProcessPoolExecutor | None = None

    def _pool_for_run(self, broken: bool) -> ProcessPoolExecutor:
        """The pool (its warm workers kept from run to run), new after a lost worker."""
        if broken and self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._context)
        return self._pool

    def worker_pids(self) -> list[int]:
        """Process ids of the pool's live workers (none before its first run)."""
        return [] if self._pool is None else list(self._pool._processes or {})

    def run(self, trial: Trial, chunks: Sequence[Chunk]) -> Iterator[tuple[int, list[dict]]]:
        todo = {index: tasks for index, tasks in chunks}
        tries = dict.fromkeys(todo, 0)
        broken = False
        while todo:
            pool = self._pool_for_run(broken)
            running = {pool.submit(run_chunk, trial, tasks): i for i, tasks in todo.items()}
            broken = False
            while running and not broken:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    index = running.pop(future)
                    try:
                        results = future.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    del todo[index]
                    yield index, results
            if broken:
                for index in todo:
                    tries[index] += 1
                    if tries[index] > MAX_RETRIES:
                        raise RuntimeError(
                            f"chunk {index} lost its worker {tries[index]} times; giving up"
                        )

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


#: glibc's trim threshold variable, which a Dask Nanny sets before it spawns a worker.
TRIM_VARIABLE = "MALLOC_TRIM_THRESHOLD_"


@contextlib.contextmanager
def _without_environment_variable(name: str):
    """``name`` absent from this process's environment inside the block (restored after):
    a ``LocalCluster``'s Nanny runs in this process and leaves its pre-spawn variables in
    ``os.environ``, where every process spawned later would inherit them."""
    saved = os.environ.pop(name, None)
    try:
        yield
    finally:
        if saved is not None:
            os.environ[name] = saved


def local_cluster(workers: int):
    """A ``dask.distributed.LocalCluster`` of ``workers`` single-threaded worker processes
    set up for rollouts (:data:`ROLLOUT_WORKER_CONFIG`; the workers never inherit a trim
    threshold, even one an earlier cluster's Nanny left in this process); close it when
    done."""
    import dask
    from distributed import LocalCluster

    check_int("workers", workers, lo=1, hi=4096)
    with dask.config.set(ROLLOUT_WORKER_CONFIG), _without_environment_variable(TRIM_VARIABLE):
        return LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )


class DaskBackend:
    """Chunks on a ``dask.distributed`` cluster at ``address`` (or a given client)."""

    name = "dask"

    def __init__(
        self, address: str | None = None, *, client=None, pause_profiler: bool = True
    ) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--scheduler needs Dask: install it with pip install -e '.[dask]'."
            ) from None
        if client is None:
            try:
                client = Client(address, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"--scheduler {address!r} could not be reached ({exc}).") from None
            self._owned = True
        else:
            self._owned = False
        self.client = client
        self.workers = max(1, len(client.scheduler_info().get("workers", {})))
        self._check_code(client)
        self._pause_profiler_wanted = pause_profiler
        self._plugin_registered = False

    @staticmethod
    def _check_code(client) -> None:
        """Refuse workers that run other leg-sim code than this process (their chunks
        would not be this study's)."""
        from leg_sim.studies.chunk_store import code_version

        mine = code_version()
        for worker, theirs in client.run(code_version).items():
            if theirs != mine:
                raise InputError(
                    f"--scheduler: worker {worker} runs other leg-sim code (source "
                    f"{theirs.get('source_sha256', '?')[:12]}, here {mine['source_sha256'][:12]}); "
                    "install this tree on every worker."
                )

    def _pause_profiler(self) -> None:
        """Register :class:`PausedProfiler` on every worker (once per backend)."""
        from leg_sim.studies.dask_plugins import PausedProfiler

        if self._pause_profiler_wanted and not self._plugin_registered:
            self.client.register_plugin(PausedProfiler())
            self._plugin_registered = True

    def run(self, trial: Trial, chunks: Sequence[Chunk]) -> Iterator[tuple[int, list[dict]]]:
        from distributed import as_completed

        self._pause_profiler()
        futures = {}
        for index, tasks in chunks:
            f = self.client.submit(
                run_chunk, trial, list(tasks), pure=False, retries=MAX_RETRIES, key=None
            )
            futures[f] = index
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:  # one message for all (the finished ones release their results)
            self.client.cancel(list(futures))

    def close(self) -> None:
        if self._plugin_registered:
            from leg_sim.studies.dask_plugins import PausedProfiler

            try:
                self.client.unregister_worker_plugin(PausedProfiler.name)
            except (OSError, ValueError, KeyError):
                pass  # the cluster is gone or never had it: nothing to restore
            self._plugin_registered = False
        if self._owned:
            self.client.close()


def make_backend(workers: int | None = None, scheduler: str | None = None):
    """The backend for ``--workers``/``--scheduler``: Dask when a scheduler address is
    given, else a process pool of ``workers`` (default: the core count), or this process
    for one worker."""
    if scheduler is not None:
        if workers is not None:
            raise InputError("--workers and --scheduler exclude each other; give one.")
        return DaskBackend(scheduler)
    if workers is None:
        n = os.cpu_count() or 1
    else:
        n = check_int("--workers", workers, lo=1, hi=4096)
    return SerialBackend() if n == 1 else ProcessPoolBackend(n)


__all__ = [
    "DaskBackend",
    "MAX_RETRIES",
    "ProcessPoolBackend",
    "SerialBackend",
    "ROLLOUT_WORKER_CONFIG",
    "local_cluster",
    "make_backend",
    "run_chunk",
]
