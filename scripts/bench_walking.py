"""Benchmark: the seed's 30000-run walking grid (2 strides, dt = 1 ms).

Times the numba kernel (``leg_sim.templates.walker.simulate_batch``) against the
straightforward vectorised NumPy RK4 of the same procedure
(``walker_numpy.simulate_batch_numpy(compact=False)``: every configuration stepped
until the last one finishes) and against a tuned NumPy variant that drops finished
configurations, in the same run, and checks that all three give identical counts.
"""

from __future__ import annotations

import time

import numpy as np

from leg_sim.templates.walker import WalkerParams, simulate_batch
from leg_sim.templates.walker_grid import seed_grid
from leg_sim.templates.walker_numpy import simulate_batch_numpy


def _best_of(fn, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(repeats: int = 3) -> dict:
    params = WalkerParams()
    g = seed_grid(params)
    simulate_batch(params, g.energy[:64], g.alpha[:64], g.y0[:64])  # compile / load cache
    t_fast, fast = _best_of(lambda: simulate_batch(params, g.energy, g.alpha, g.y0), repeats)
    t_base, base = _best_of(
        lambda: simulate_batch_numpy(params, g.energy, g.alpha, g.y0, compact=False), 1
    )
    t_tuned, tuned = _best_of(
        lambda: simulate_batch_numpy(params, g.energy, g.alpha, g.y0, compact=True), 1
    )
    counts = [int((r.strides >= 2).sum()) for r in (fast, base, tuned)]
    identical = all(np.array_equal(fast.vlo, r.vlo, equal_nan=True) for r in (base, tuned))
    result = {
        "grid_numba_s": t_fast,
        "grid_numpy_straightforward_s": t_base,
        "grid_numpy_compacted_s": t_tuned,
        "ratio_vs_straightforward": t_base / t_fast,
        "ratio_vs_compacted": t_tuned / t_fast,
        "n_completed": counts,
        "identical_bits": identical,
    }
    print("walking grid, 30000 configurations x 2 strides, dt = 1 ms")
    print(f"  numba kernel (best of {repeats})     {t_fast:7.3f} s   completed {counts[0]}")
    print(f"  NumPy straightforward (baseline)  {t_base:7.3f} s   completed {counts[1]}")
    print(f"  NumPy with compaction             {t_tuned:7.3f} s   completed {counts[2]}")
    print(f"  speed-up vs baseline {t_base / t_fast:5.1f}x (target >= 10x); vs compacted "
          f"{t_tuned / t_fast:4.1f}x; identical results: {identical}")  # fmt: skip
    return result


if __name__ == "__main__":
    main()
