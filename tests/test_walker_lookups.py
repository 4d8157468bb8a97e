"""The walker's map look-aheads (climb.VirtualGround.riser_ahead and last_riser,
footholds.FootholdPlanner.edges) against the NumPy expressions they were written with,
and climb.linspace against np.linspace, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.walker.climb import VirtualGround, linspace
from controllers.walker.footholds import FootholdPlanner
from leg_sim.terrain import load_course


def test_linspace_is_numpys_bit_for_bit():
    rng = np.random.default_rng(2)
    starts = np.concatenate([rng.uniform(-30, 30, 400), [0.0, -0.0, 1e-310, 5.0, np.nan]])
    spans = np.concatenate([rng.uniform(-2, 2, 400), [0.0, 1e-320, 0.0, 1e-300, 1.0]])
    for a, span in zip(starts.tolist(), spans.tolist(), strict=True):
        for num in (2, 3, 26, 101):
            want, got = np.linspace(a, a + span, num), linspace(a, a + span, num)
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), (a, span, num)


def _ground(terrain) -> VirtualGround:
    g = VirtualGround.__new__(VirtualGround)
    g.terrain = terrain
    return g


def _riser_ahead_numpy(terrain, foot_x, reach, rise):
    here = float(terrain(foot_x))
    ahead = np.linspace(foot_x, foot_x + reach, 26)
    return float(np.max(np.asarray(terrain(ahead), dtype=float))) > here + rise


def _last_riser_numpy(terrain, x0, x1, rise):
    xs = np.arange(x0, x1 + 0.01, 0.01)
    h = np.asarray(terrain(xs), dtype=float)
    up = np.flatnonzero(np.diff(h) > rise)
    return float(0.5 * (xs[up[-1]] + xs[up[-1] + 1])) if len(up) else None


def _edges_numpy(terrain, x0, x1, resolution, edge):
    xs = np.arange(x0, x1 + resolution, resolution)
    h = np.asarray(terrain(xs), dtype=float)
    jumps = np.flatnonzero(np.abs(np.diff(h)) > edge)
    return 0.5 * (xs[jumps] + xs[jumps + 1])


@pytest.mark.parametrize("name", ["biped_stairs", "stairs_human", "biped_rough", "biped_slope"])
def test_look_aheads_are_the_numpy_ones(name):
    course = load_course(name)
    terrain = course.height
    ground = _ground(terrain)
    plan = FootholdPlanner.__new__(FootholdPlanner)
    plan.resolution, plan.edge = 0.005, 0.02
    rng = np.random.default_rng(3)
    seen = {"rise": 0, "riser": 0, "edges": 0}
    for x in rng.uniform(-2.0, course.length + 2.0, 300).tolist():
        want = _riser_ahead_numpy(terrain, x, 0.25, 0.03)
        assert ground.riser_ahead(x, 0.25, 0.03) is want
        seen["rise"] += want
        want = _last_riser_numpy(terrain, x, x + 1.2, 0.03)
        assert ground.last_riser(x, x + 1.2, 0.03) == want
        seen["riser"] += want is not None
        want = _edges_numpy(terrain, x - 0.5, x + 0.6, plan.resolution, plan.edge)
        got = plan.edges(terrain, x - 0.5, x + 0.6)
        assert got.tobytes() == want.tobytes()
        seen["edges"] += len(want) > 0
    if "stairs" in name:  # (the test would pass on ground without edges)
        assert seen["edges"] > 0 and seen["riser"] > 0
