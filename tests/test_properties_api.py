"""Property tests of the public template/controller API: random and malformed input never
crashes. Every call either returns a well-formed result or raises InputError (one
sentence); any other exception is a bug.

Examples are derandomized (CI is deterministic) and the expensive calls draw from small,
cheap ranges so the whole file stays within a few seconds of compute.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _hypothesis import cfg
from hypothesis import given
from hypothesis import strategies as st

from controllers.deadbeat import deadbeat_walk, running_deadbeat, walking_deadbeat
from leg_sim.templates.poincare import FixedPoint, find_fixed_point
from leg_sim.templates.slip import STATUS_NAMES as SLIP_STATUS
from leg_sim.templates.slip import SlipParams, apex_map
from leg_sim.templates.walker import (
    STATUS_NAMES as WALK_STATUS,
)
from leg_sim.templates.walker import (
    WalkerParams,
    simulate,
    simulate_batch,
    stride_map,
)
from leg_sim.validation import InputError

# Anything a user might pass for a number: edge floats, huge ints, text, None, containers.
BAD = st.one_of(
    st.just(float("nan")),
    st.just(float("inf")),
    st.just(-float("inf")),
    st.just(0.0),
    st.just(-0.0),
    st.just(1e308),
    st.just(-1e308),
    st.just(5e-324),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.just(10**400),
    st.booleans(),
    st.none(),
    st.text(max_size=5),
    st.lists(st.floats(), max_size=2),
    st.complex_numbers(max_magnitude=10),
    st.floats(allow_nan=True, allow_infinity=True),
)


def mix(good, bad=BAD, p_bad: float = 0.25):
    """``good`` or, with probability about ``p_bad``, ``bad`` (no one_of flattening)."""
    return st.integers(0, 99).flatmap(lambda i: bad if i < 100 * p_bad else good)


def number(lo: float, hi: float, p_bad: float = 0.25):
    """A plausible float in [lo, hi], or with probability about ``p_bad`` anything at all."""
    return mix(st.floats(lo, hi), BAD, p_bad)


def call(fn, *args, **kwargs):
    """Run ``fn``; InputError (with a one-line message) is an allowed outcome."""
    try:
        return fn(*args, **kwargs)
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, f"InputError message is not one line: {msg!r}"
        return None


# --------------------------------------------------------------------------- params


@cfg(80)
@given(
    mass=number(1.0, 200.0),
    stiffness=number(100.0, 1e5),
    rest_length=number(0.1, 3.0),
    gravity=number(1.0, 20.0),
    which=st.sampled_from([WalkerParams, SlipParams]),
)
def test_params_are_finite_positive_floats_or_refused(mass, stiffness, rest_length, gravity, which):
    p = call(which, mass=mass, stiffness=stiffness, rest_length=rest_length, gravity=gravity)
    if p is not None:
        for v in (p.mass, p.stiffness, p.rest_length, p.gravity):
            assert isinstance(v, float) and math.isfinite(v) and v > 0


# --------------------------------------------------------------------------- walker

WP = WalkerParams()


@cfg(60)
@given(
    energy=number(800.0, 900.0, 0.1),
    alpha=number(0.9, 1.4, 0.1),
    y0=number(0.93, 0.999, 0.1),
    beta0=number(-0.3, 0.3, 0.1),
    strides=mix(st.integers(1, 3), st.one_of(st.integers(-5, 0), st.just(10**12), BAD), 0.15),
    dt=mix(st.sampled_from([1e-3, 5e-4]), st.one_of(st.floats(0.02, 1.0), BAD), 0.15),
)
def test_walker_simulate_returns_a_status_or_refuses(energy, alpha, y0, beta0, strides, dt):
    r = call(simulate, WP, energy, alpha, y0, beta0, strides, dt=dt)
    if r is not None:
        assert r.status in WALK_STATUS.values()
        assert 0 <= r.strides <= strides
        assert r.vlo.shape == (r.strides + 1, 5)
        assert np.all(np.isfinite(r.vlo))


@cfg(60)
@given(
    energy=number(780.0, 900.0),
    alpha=number(0.9, 1.4),
    psi=st.lists(number(-0.5, 1.2), min_size=2, max_size=2),
)
def test_walker_stride_map_returns_two_numbers_or_nan(energy, alpha, psi):
    try:
        psi_arr = np.array(psi, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return  # not a state numpy can hold; nothing to test
    out = call(stride_map, WP, energy, alpha, psi_arr)
    if out is not None:
        out = np.asarray(out)
        assert out.shape == (2,)
        assert np.all(np.isfinite(out)) or np.all(np.isnan(out))


ARR = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=4),
    st.floats(allow_nan=True, allow_infinity=True),
)


@cfg(40)
@given(
    energy=mix(st.lists(st.floats(800.0, 900.0), min_size=0, max_size=4), ARR, 0.15),
    alpha=mix(st.lists(st.floats(0.9, 1.4), min_size=1, max_size=4), ARR, 0.15),
    y0=mix(st.lists(st.floats(0.93, 0.999), min_size=1, max_size=4), ARR, 0.15),
    strides=mix(st.integers(1, 2), p_bad=0.15),
)
def test_walker_batch_returns_one_status_per_configuration_or_refuses(energy, alpha, y0, strides):
    r = call(simulate_batch, WP, energy, alpha, y0, 0.0, strides)
    if r is not None:
        n = r.status.shape[0]
        assert r.strides.shape == (n,)
        assert set(np.unique(r.status)) <= set(WALK_STATUS)


# --------------------------------------------------------------------------- SLIP

SP = SlipParams()


@cfg(80)
@given(
    apex=number(0.5, 2.0),
    speed=number(0.0, 10.0),
    alpha=number(0.5, 1.5),
    ground=number(-0.5, 0.5),
    d=number(-0.2, 0.2),
)
def test_slip_apex_map_returns_a_status_or_refuses(apex, speed, alpha, ground, d):
    r = call(apex_map, SP, apex, speed, alpha, ground, d)
    if r is not None:
        assert r.status in SLIP_STATUS
        if r.status == "ok":
            assert math.isfinite(r.apex_height) and math.isfinite(r.speed) and r.speed >= 0


@cfg(50)
@given(
    apex=number(0.8, 1.6),
    speed=number(0.0, 8.0),
    ground=number(-0.3, 0.3),
    target=number(0.8, 1.6),
    target_speed=st.one_of(st.none(), number(0.0, 8.0)),
)
def test_running_deadbeat_never_raises_for_infeasible_targets(
    apex, speed, ground, target, target_speed
):
    r = call(running_deadbeat, SP, apex, speed, ground, target, target_speed)
    if r is not None:
        assert 0.0 < r.alpha < math.pi / 2
        assert isinstance(r.feasible, bool) and isinstance(r.message, str)
        if r.feasible:
            assert abs(r.predicted_apex - target) < 1e-6


# --------------------------------------------------------------------------- walking deadbeat


@cfg(20)
@given(
    energy=number(815.0, 839.0, 0.15),
    y=number(0.95, 0.99, 0.15),
    beta=number(-0.05, 0.05, 0.15),
    alpha0=number(1.1, 1.25, 0.15),
)
def test_deadbeat_walk_plans_or_refuses(energy, y, beta, alpha0):
    out = call(deadbeat_walk, WP, energy, y, beta, alpha0)
    if out is not None:
        plan, target = out
        assert plan.alphas.shape == (2,)
        assert target.converged


@cfg(15)
@given(
    psi=st.lists(number(0.9, 1.0), min_size=2, max_size=2),
    target=st.lists(number(0.9, 1.0), min_size=2, max_size=2),
    alpha0=st.floats(1.0, 1.3),
)
def test_walking_deadbeat_always_returns_angles(psi, target, alpha0):
    try:
        psi_arr, tgt = np.array(psi, dtype=float), np.array(target, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return
    plan = call(walking_deadbeat, WP, 820.0, psi_arr, tgt, alpha0, search=False)
    if plan is not None:
        assert plan.alphas.shape == (2,)
        assert isinstance(plan.feasible, bool)


# --------------------------------------------------------------------------- Newton on bad maps


def _bad_map(kind: str, scale: float):
    def f(x):
        x = np.asarray(x, dtype=float)
        if kind == "nan":
            return np.full_like(x, np.nan)
        if kind == "inf":
            return np.full_like(x, np.inf)
        if kind == "huge":  # overflows to inf on purpose
            with np.errstate(over="ignore"):
                return x * 1e300 + scale
        if kind == "constant":
            return np.full_like(x, scale)
        if kind == "identity":  # every point fixed: singular Newton matrix
            return x.copy()
        if kind == "shift":  # no fixed point at all
            return x + abs(scale) + 1.0
        if kind == "nan_away":  # fails off the start point
            return x if np.all(np.abs(x) < 1e-12) else np.full_like(x, np.nan)
        if kind == "chaotic":
            return np.sin(1e6 * x) * scale
        if kind == "wrong_shape":
            return np.zeros(x.size + 1)
        if kind == "scalar":
            return float(scale)
        raise AssertionError(kind)

    return f


@cfg(60)
@given(
    kind=st.sampled_from(
        [
            "nan",
            "inf",
            "huge",
            "constant",
            "identity",
            "shift",
            "nan_away",
            "chaotic",
            "wrong_shape",
            "scalar",
        ]  # fmt: skip
    ),
    scale=st.floats(-10.0, 10.0),
    x0=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=3),
)
def test_find_fixed_point_on_bad_maps_reports_instead_of_crashing(kind, scale, x0):
    fp = call(find_fixed_point, _bad_map(kind, scale), np.array(x0, dtype=float))
    if fp is not None:
        assert isinstance(fp, FixedPoint)
        assert isinstance(fp.converged, bool) and isinstance(fp.message, str)
        if fp.converged:
            assert np.all(np.isfinite(fp.x))


@pytest.mark.parametrize("x0", [np.zeros((2, 2)), np.array([]), np.array([np.nan, 1.0])])
def test_find_fixed_point_refuses_or_reports_degenerate_starts(x0):
    fp = call(find_fixed_point, lambda x: 0.5 * x, x0)
    assert fp is None or not fp.converged or np.all(np.isfinite(fp.x))
