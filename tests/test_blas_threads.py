"""The rollouts run their small solves on one BLAS thread (leg_sim.blas): OpenBLAS's
worker threads, once woken, spin for ~0.1 s after each call and take the CPU a 2-core
machine's simulation (or second study worker) needs."""

from __future__ import annotations

from threadpoolctl import threadpool_info

from leg_sim.blas import one_blas_thread
from leg_sim.commands.hop import hop


def _blas_threads() -> list[int]:
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_one_blas_thread_limits_every_blas_for_its_block_and_restores_them():
    before = _blas_threads()
    assert before  # NumPy's and SciPy's OpenBLAS are loaded
    with one_blas_thread():
        assert set(_blas_threads()) == {1}
    assert _blas_threads() == before


class _ThreadProbe:
    """A controller wrapper that records the BLAS thread counts its calls run with."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.seen: set[int] = set()

    def reset(self, *args, **kwargs):
        return self.inner.reset(*args, **kwargs)

    def act(self, obs):
        self.seen.update(_blas_threads())
        return self.inner.act(obs)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def test_the_controller_is_called_with_one_blas_thread():
    run = hop("flat", max_time=0.2, wrap=lambda driver, physics: _ThreadProbe(driver))
    assert run.summary["status"] == "timeout"  # 0.2 s of a 100 m course: still hopping
    assert run.driver.seen == {1}
