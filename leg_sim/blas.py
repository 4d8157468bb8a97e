"""One BLAS thread for the simulation's linear algebra.

Everything a rollout solves is small (the walker's 3-state LQR, the push planner's 7 x 7
normal equations, the templates' Jacobians), far below the size where threaded BLAS
pays. OpenBLAS's worker threads, woken by such a call, spin for about 0.1 s after it
returns: on a 2-core machine that is CPU taken from the simulation (or from a second study
worker), and it lands in the rollout's own CPU time. Both NumPy and SciPy bring their own
OpenBLAS; :func:`one_blas_thread` limits every one loaded, for the ``with`` block only
(the caller's settings are restored after it). The results are the same bits: one
thread or several, these small products and factorisations take the same path.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def one_blas_thread() -> threadpool_limits:
    """A context manager (also a decorator) running its block with one BLAS thread."""
    return threadpool_limits(limits=1, user_api="blas")
