"""Thread count for the numba kernels (``--workers``)."""

from __future__ import annotations

import numba

from leg_sim.validation import check_int


def set_workers(workers: int | None) -> int:
    """Use ``workers`` numba threads (default: all available); returns the count in use.

    Results never depend on it: every configuration is integrated by one thread.
    """
    limit = int(numba.config.NUMBA_NUM_THREADS)
    n = limit if workers is None else check_int("workers", workers, lo=1, hi=limit)
    numba.set_num_threads(n)
    return n
