"""The compiled stairs search (:mod:`controllers.stairs.search`) and the compiled map and
energy queries give what their own Python source gives (numba's ``py_func``), on planner
calls recorded from a real stairs rollout and near them, in every mode (bound pruning
with keep=15, the nested keep=1 bound, energy shares 1.1 and inf), for random
calibrations; the planner decides the same with either; heights only the map knows are
asked of it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from controllers.hopper import stance_physics as sp
from controllers.stairs import energy as en
from controllers.stairs import map_queries as mq
from controllers.stairs import search as ss
from controllers.stairs.params import APPROACH_SPAN, MAX_RISE_PER_HOP
from controllers.stairs.params import ENERGY_SHARE as SHARE
from controllers.stairs.stairs_search import StairsSearch
from leg_sim.commands.hop import hop
from leg_sim.terrain import Course
from leg_sim.terrain_segments import Flat, Rough, Stairs

#: Compiled and interpreted arithmetic agree to round-off (the same source, operations in
#: the same order; libm calls may differ in the last bit).
RTOL = 1e-12


def _search(stairs, search, x, y, v, base, fine, share, bound, keep, context):
    t = stairs.terrain_map.search_terrain()
    return search(
        x, y, v, base, fine, share, bound is not None, math.inf if bound is None else bound,
        keep, stairs.target_speed(x), context[0], context[1], stairs.params, stairs.opts_up,
        stairs.opts_down, *t,
    )  # fmt: skip


@pytest.fixture(scope="module")
def recorded():
    """(stairs search, calls): every search of a stairs_human rollout, with the fit it was
    made with."""
    calls = []
    orig = StairsSearch.candidates

    def spy(self, x, y, v, base, fine, context, energy_share=SHARE, bound=None, keep=1):
        b = None if bound is None else bound[0]
        calls.append((x, y, v, base, fine, energy_share, b, keep, tuple(context)))
        return orig(self, x, y, v, base, fine, context, energy_share, bound, keep)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(StairsSearch, "candidates", spy)
        run = hop("stairs_human", speed=1.0, seed=0)
    assert run.result.status == "completed"
    return run.controller, calls


def _assert_same(stairs, args):
    x, y, v, base, fine, share, b, keep, context = args
    fast = _search(stairs, ss.stair_search, x, y, v, base, fine, share, b, keep, context)
    slow = _search(stairs, ss.stair_search.py_func, x, y, v, base, fine, share, b, keep, context)
    assert fast[0] == slow[0] == ss.DONE
    assert fast[1].shape == slow[1].shape
    np.testing.assert_allclose(fast[1], slow[1], rtol=RTOL, atol=1e-12)
    assert fast[2] == pytest.approx(slow[2], rel=RTOL, abs=1e-12)
    return len(fast[1])


def _pick(calls, share, keep, bounded, n):
    return [c for c in calls if c[5] == share and c[7] == keep and (c[6] is not None) == bounded][
        :n
    ]


def test_recorded_calls_cover_the_planners_modes(recorded):
    _, calls = recorded
    assert len(_pick(calls, SHARE, 15, True, 20)) == 20  # first passes: keep the 15 best
    assert _pick(calls, SHARE, 1, True, 1)  # the next hop's, bounded by the room left


def test_compiled_search_equals_its_source_on_recorded_calls(recorded):
    ctrl, calls = recorded
    rows = sum(_assert_same(ctrl.planner.stairs, args) for args in calls[::3])
    assert rows > 100  # the calls yield candidates, not just empty tables


def test_compiled_search_equals_its_source_near_recorded_calls(recorded):
    ctrl, calls = recorded
    rng = np.random.default_rng(11)
    modes = [(SHARE, math.inf, 15), (SHARE, None, 1), (1.1, None, 1), (math.inf, None, 1),
             (SHARE, 0.3, 4)]  # fmt: skip
    for k in range(60):
        x, y, v, base, *_, context = calls[int(rng.integers(len(calls)))]
        share, b, keep = modes[k % len(modes)]
        x += rng.uniform(-0.3, 0.3)
        y += rng.uniform(-0.15, 0.15)
        v = max(0.0, v + rng.uniform(-0.5, 0.5))
        _assert_same(ctrl.planner.stairs, (x, y, v, base, bool(k % 2), share, b, keep, context))


def test_the_planner_decides_the_same_with_the_compiled_search_or_its_source(recorded):
    ctrl, calls = recorded
    stairs = ctrl.planner.stairs
    slow = StairsSearch(
        stairs.terrain_map, stairs.energy, stairs.leg, stairs.gains, ss.stair_search.py_func
    )
    for x, y, v, base, *_, context in _pick(calls, SHARE, 15, True, 6):
        a = stairs.plan(x, y, v, base, context)
        b = slow.plan(x, y, v, base, context)
        assert (a is None) == (b is None)
        if a is not None:
            assert a[:5] == pytest.approx(b[:5], rel=RTOL)  # foot x, angle, ground, level, apex
            assert a.energy == pytest.approx(b.energy, rel=1e-9)
            assert a.step.apex_height == pytest.approx(b.step.apex_height, rel=1e-9)


def _target_speed_reference(stairs, x):
    """:meth:`StairsSearch.target_speed` through the map's own queries (its docstring's
    rule, as first written)."""
    g, tm, leg, tp = stairs.gains, stairs.terrain_map, stairs.leg, stairs.energy.template
    i = tm.first_edge_in(x - 0.5, x + APPROACH_SPAN) if tm.edges.size else None
    if i is None:
        return g.target_speed
    rise = abs(tm.edge_side(i, 1) - tm.edge_side(i, -1))
    tread = float(tm.edges[i + 1] - tm.edges[i]) if i + 1 < tm.edges.size else math.inf
    if not math.isfinite(tread) or tread > 1.5:
        return g.target_speed
    n = max(1, int(MAX_RISE_PER_HOP / max(rise, 1e-3)))
    flight = 2.0 * math.sqrt(2.0 * max(0.01, g.target_apex + rise - leg.l0) / leg.gravity)
    return min(g.target_speed, n * tread / (flight + math.pi * math.sqrt(tp.mass / tp.stiffness)))


def test_target_speed_equals_the_map_queries_rule(recorded):
    ctrl, calls = recorded
    stairs = ctrl.planner.stairs
    xs = [c[0] for c in calls] + np.linspace(-1.0, 14.0, 1501).tolist()
    ends = (0.5, 0.5 + 1e-12, 0.0, -APPROACH_SPAN, -APPROACH_SPAN - 1e-12)  # range ends
    xs += [float(e) + d for e in stairs.terrain_map.edges.tolist() for d in ends]
    got = [stairs.target_speed(x) for x in xs]
    assert got == [_target_speed_reference(stairs, x) for x in xs]  # bit for bit
    assert min(got) < stairs.gains.target_speed  # the stairs slow it down somewhere


def test_rough_ground_beside_stairs_asks_the_map():
    course = Course(
        [Flat(3.0), Stairs(0.15, 0.4, 3), Rough(2.0, 0.03, 0.5, 3), Flat(3.0)], name="mixed"
    )
    ctrl = hop(course, speed=1.0, max_time=0.05).controller
    stairs = ctrl.planner.stairs
    x, y, v, base = 4.0, 1.5, 1.0, 0.45
    status, _, _, missing = _search(stairs, ss.stair_search, x, y, v, base, True, SHARE,
                                    math.inf, 15, (0.0, 0.0))  # fmt: skip
    assert status == ss.NEEDS_MAP and missing.size
    table = stairs.candidates(x, y, v, base, True, (0.0, 0.0), bound=[math.inf], keep=15)
    # The map's answers are kept: the search now completes, as its source does.
    assert _assert_same(stairs, (x, y, v, base, True, SHARE, math.inf, 15, (0.0, 0.0))) == len(
        table
    )
    t = stairs.terrain_map.search_terrain()
    assert set(missing.tolist()) <= set(t.known_x.tolist())
    assert np.array_equal(t.known_h, [float(course.height(q)) for q in t.known_x.tolist()])


# ---------------------------------------------------------------- the compiled pieces
def test_map_queries_equal_their_source(recorded):
    ctrl, _ = recorded
    tm = ctrl.planner.terrain_map
    t = tm.search_terrain()
    rng = np.random.default_rng(5)
    xs = rng.uniform(-1.0, 15.0, 3000).tolist() + tm.table_x[800:1200].tolist()
    for ga, a, b, gb, _, _ in t.steps.tolist():  # both sides of each step, to the last bit
        xs += [ga, a, b, gb, float(np.nextafter(a, -math.inf)), float(np.nextafter(b, math.inf))]
    known = 0
    for x in xs:
        got = mq.table_height(x, t.table, t.step_index, t.steps)
        want = mq.table_height.py_func(x, t.table, t.step_index, t.steps)
        assert got[0] == want[0]
        if got[0]:
            known += 1
            assert got[1] == want[1] == float(tm.terrain(x)), x
        assert mq.level_between(x, x + 0.35, t.table, t.run_end) == pytest.approx(
            mq.level_between.py_func(x, x + 0.35, t.table, t.run_end), nan_ok=True
        )
        assert mq.edge_distance(x, t.edges) == mq.edge_distance.py_func(x, t.edges)
    assert known > 0.85 * len(xs)  # all but the points on the samples themselves


def test_foothold_check_equals_its_source(recorded):
    ctrl, _ = recorded
    tm, g, leg = ctrl.planner.terrain_map, ctrl.gains, ctrl.leg
    rng = np.random.default_rng(6)
    hits = 0
    for _ in range(3000):
        fx = float(rng.choice(tm.edges)) + rng.uniform(-0.6, 0.6)
        a = rng.uniform(1.1, 1.57)
        ground = tm.height(fx)
        args = (fx, a, ground, fx - rng.uniform(0.2, 1.2), ground + rng.uniform(0.8, 1.6),
                rng.uniform(-0.2, 2.0), tm.edges, tm.sides, g.nosing_margin, g.leg_clearance,
                leg.l0, leg.gravity)  # fmt: skip
        want = mq.foothold_ok.py_func(*args)
        assert mq.foothold_ok(*args) == want
        hits += want
    assert 0 < hits < 3000


def test_energy_terms_equal_their_source_and_the_calibration(recorded):
    # Random states and random calibrations (pushes and pulls whose model maximum comes
    # before the thrust limit, or after it).
    ctrl, _ = recorded
    cal0 = ctrl.calibration
    rng = np.random.default_rng(8)
    for trial in range(20):
        cal = cal0
        if trial:
            cal = dataclasses.replace(
                cal0,
                push=tuple(c * rng.uniform(0.5, 1.5) for c in cal0.push),
                pull=tuple(c * rng.uniform(0.5, 1.5) for c in cal0.pull),
                compression=(rng.uniform(-0.01, 0.01), rng.uniform(0.8, 1.1)),
            )
        p = en.energy_params(ctrl.leg, ctrl.template, cal)
        for _ in range(100):
            y, v = rng.uniform(0.9, 1.8), rng.uniform(0.0, 2.5)
            a, h = rng.uniform(1.13, 1.57), rng.uniform(-0.4, 0.4)
            e, bl = rng.normal(0.0, 150.0), rng.uniform(0.7, 1.05)
            np.testing.assert_allclose(
                en.energy_estimate(y, v, a, h, p), en.energy_estimate.py_func(y, v, a, h, p),
                rtol=RTOL,
            )  # fmt: skip
            np.testing.assert_allclose(
                en.stance_need(y, v, a, h, e, bl, p), en.stance_need.py_func(y, v, a, h, e, bl, p),
                rtol=RTOL, atol=1e-12,
            )  # fmt: skip
            comp = en.upper_compression_at(bl, p)
            assert en.push_capacity_at(bl, p) == pytest.approx(cal.push_capacity(comp), rel=RTOL)
            assert en.pull_capacity_at(bl, p) == pytest.approx(cal.pull_capacity(comp), rel=RTOL)
            args = (comp, *cal.push[:2], cal.k1, cal.thrust_limit)
            assert sp.push_limit(*args) == pytest.approx(sp.push_limit.py_func(*args), rel=RTOL)
