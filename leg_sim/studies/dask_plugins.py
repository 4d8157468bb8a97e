"""Dask worker plugins of the study executor (imported only where Dask is installed).

:class:`PausedProfiler` stops a worker's statistical profiler while a study runs on a
cluster that was started with it on (``dask worker``'s default): every 10 ms it samples
the running rollout's deep Python stack on the worker's event loop, which takes the GIL
from the rollout (measured by ``scripts/bench_study_profile.py``). It is started again
when the plugin is removed (:meth:`leg_sim.studies.executor.DaskBackend.close`). Results
never depend on it.
"""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

#: The worker's periodic callbacks of its statistical profiler.
PROFILER_CALLBACKS = ("profile", "profile-cycle")


class PausedProfiler(WorkerPlugin):
    """Stop the worker's profiler callbacks on setup, start them again on teardown."""

    name = "leg-sim-paused-profiler"

    def setup(self, worker) -> None:
        self._stopped = []
        for key in PROFILER_CALLBACKS:
            pc = worker.periodic_callbacks.get(key)
            if pc is not None and pc.is_running():
                pc.stop()
                self._stopped.append(pc)

    def teardown(self, worker) -> None:
        for pc in getattr(self, "_stopped", []):
            pc.start()


__all__ = ["PROFILER_CALLBACKS", "PausedProfiler"]
