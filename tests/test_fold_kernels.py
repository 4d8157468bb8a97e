"""The knee fold's compiled terrain checks (controllers.hopper.fold_kernels) against the
TerrainMap queries and the Python they replaced, and against their ``py_func``."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from controllers.hopper import fold_kernels
from controllers.hopper.commands import fold_clear, fold_for
from controllers.hopper.gains import PhaseGains
from controllers.hopper.kinematics import LegKinematics
from controllers.stairs.terrain_map import TerrainMap
from leg_sim.physics import build_scene
from leg_sim.terrain import load_course


@pytest.fixture(scope="module")
def stairs():
    return build_scene().params, TerrainMap(load_course("stairs_human").height)


def _python_fold_clear(terrain_map, kinematics, g, o) -> bool:
    """The check as it was written in Python, through the map's own queries."""
    fx, fz = kinematics.foot_xz(o)
    top = terrain_map.highest_before_edges(fx - kinematics.leg.lower_length, fx)
    return fz > top + g.leg_clearance


def _python_fold_for(terrain_map, g, x: float) -> float:
    if terrain_map.edge_within(x, 0.3) or terrain_map.rises_ahead(x, 1.0) > 0:
        return g.fold_angle
    return g.fold_angle_level


def test_the_compiled_fold_check_answers_as_the_maps_queries(stairs):
    """Hips over and between the stairs' edges, the sole near and on the treads' heights,
    so both answers and the bounds of the edge range are exercised."""
    leg, tmap = stairs
    assert tmap.edges.size > 3
    kin, g = LegKinematics(leg), PhaseGains()
    rng = np.random.default_rng(11)
    answers = set()
    for _ in range(4000):
        e = rng.choice(tmap.edges)
        q = np.array([rng.uniform(-0.6, 0.6), rng.uniform(0, 0.03), rng.uniform(0, 1.5), 0.01])
        body = np.array([e + rng.uniform(-0.5, 0.5), 0.0])
        _, fz = kin.foot_xz(SimpleNamespace(joint_pos=q, body_pos=body))
        body[1] = rng.uniform(-0.2, 0.25) - fz + tmap.height(e)  # the sole near a tread
        o = SimpleNamespace(joint_pos=q, body_pos=body)
        want = _python_fold_clear(tmap, kin, g, o)
        args = (q, body, kin.design, tmap.edges, tmap.sides, g.leg_clearance)
        assert fold_clear(tmap, kin, g, o) == want
        assert fold_kernels.fold_clear(*args) == want
        assert fold_kernels.fold_clear.py_func(*args) == want
        answers.add(want)
    assert answers == {True, False}


def test_the_compiled_fold_check_edges_exactly_at_the_bounds():
    """An edge at the sole's x or a shank's length behind it is outside the range (the
    map's bisect bounds); the highest of two; no edge: True; a NaN sole: False."""
    lengths = np.array([0.5, 0.5])
    q = np.zeros(4)  # straight leg, vertical: the sole at (x, z - 1)
    body = np.array([1.0, 1.0])
    fx = 1.0
    for edges, sides, z, want in (
        ([fx], [[0.5, 0.0]], 1.0, True),  # at the sole: not behind it
        ([fx - 0.5], [[0.5, 0.0]], 1.0, True),  # a shank behind: outside too
        ([fx - 0.25], [[0.0, 0.1]], 1.05, False),  # 0.05 above 0: not the 0.08 clearance
        ([fx - 0.3, fx - 0.2], [[0.1, 0.0], [0.1, 0.0]], 1.2, True),
        ([], [], 1.0, True),
        ([fx - 0.25], [[0.0, 0.1]], math.nan, False),
    ):
        e = np.array(edges, dtype=float)
        s = np.array(sides, dtype=float).reshape(len(edges), 2)
        b = np.array([body[0], z])
        assert fold_kernels.fold_clear(q, b, lengths, e, s, 0.08) == want
        assert fold_kernels.fold_clear.py_func(q, b, lengths, e, s, 0.08) == want


def test_the_compiled_fold_choice_is_the_maps_queries(stairs):
    """fold_for over hips before, on and past the stairs (edges within 0.3 m, rises
    within 1 m ahead), and on flat ground (no edges)."""
    leg, tmap = stairs
    g = PhaseGains()
    rng = np.random.default_rng(12)
    xs = np.concatenate([rng.uniform(-1.0, tmap.edges[-1] + 1.5, 3000), tmap.edges - 1.0])
    chosen = set()
    for x in xs.tolist():
        want = _python_fold_for(tmap, g, x)
        assert fold_for(tmap, g, x) == want
        got = fold_kernels.fold_for.py_func(tmap.edges, tmap.sides, x, 0.3, 1.0)
        assert (g.fold_angle if got else g.fold_angle_level) == want
        chosen.add(want)
    assert chosen == {g.fold_angle, g.fold_angle_level}
    flat = TerrainMap(lambda x: 0.0 * np.asarray(x, dtype=float))
    assert flat.edges.size == 0
    assert fold_for(flat, g, 0.0) == g.fold_angle_level
    assert fold_for(None, g, 0.0) == g.fold_angle_level
