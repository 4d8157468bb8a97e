"""The compiled deadbeat search (controllers.deadbeat.solver) against the SciPy procedure
it replaced: the same decisions, bit for bit, on random states of every outcome."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from controllers.deadbeat.running import (
    ALPHA_SEARCH,
    FEASIBLE_TOL,
    ApexMapAt,
    deadbeat_decision,
    running_deadbeat,
    running_deadbeat_reference,
)
from controllers.hopper.template_fit import CONTROL_DT_FACTOR, WarmDeadbeat
from leg_sim.templates.slip import R_APEX_HEIGHT, SlipParams

HOPPER = SlipParams(mass=80.4, stiffness=20000.0, rest_length=1.0, gravity=9.81)


def bits(r) -> tuple:
    """A decision's fields, floats as their exact hex (NaN equal to NaN)."""
    return tuple(v.hex() if isinstance(v, float) else v for v in dataclasses.astuple(r))


def random_states(n: int, seed: int):
    """Hopper apexes and targets (m, m/s): slow to brisk, up and down a stair, targets
    from easy to unreachable, with and without a target speed."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        y = float(rng.uniform(0.95, 1.5))
        v = float(rng.uniform(0.0, 2.5))
        h = float(rng.choice([0.0, 0.17, -0.17, rng.uniform(-0.3, 0.3)]))
        yt = float(rng.uniform(1.0, 1.5))
        vt = None if rng.random() < 0.25 else float(rng.uniform(0.0, 2.0))
        yield y, v, h, yt, vt


def test_compiled_search_matches_the_scipy_procedure_bit_for_bit():
    seen = set()
    for y, v, h, yt, vt in random_states(120, seed=3):
        new = running_deadbeat(HOPPER, y, v, h, yt, vt, dt_factor=CONTROL_DT_FACTOR)
        ref = running_deadbeat_reference(HOPPER, y, v, h, yt, vt, dt_factor=CONTROL_DT_FACTOR)
        assert bits(new) == bits(ref), (y, v, h, yt, vt)
        seen.add(ref.message.split(";")[0].split(" (")[0])
    # every outcome was exercised: roots, closest apexes, no valid step
    assert {"ok", "target apex unreachable"} <= seen
    assert any(m.startswith("no touchdown angle") or "energy" in m for m in seen), seen


def test_compiled_search_matches_at_the_accurate_step_and_running_speeds():
    p = SlipParams()
    for y, v, h in ((1.0, 5.0, 0.0), (1.15, 5.0, 0.1), (1.2, 4.0, 0.05), (1.0, 6.0, -0.5)):
        for yt, vt in ((1.05, None), (1.0, 5.0), (1.6, 5.0)):
            new = running_deadbeat(p, y, v, h, yt, vt)
            assert bits(new) == bits(running_deadbeat_reference(p, y, v, h, yt, vt))


def _warm_reference(wd: WarmDeadbeat, p, y0, v0, h, yt, vt):
    """The warm start's secant as Python calls of the apex map (its form before it was
    compiled): the decision, or None where it hands over to the full solver."""
    from controllers.deadbeat.running import required_energy_input

    mode = vt is not None
    dE = required_energy_input(p, y0, v0, h, yt, vt) if mode else 0.0
    fmap = ApexMapAt(p, y0, v0, h, mode, dE, CONTROL_DT_FACTOR)
    lo, hi = ALPHA_SEARCH

    def f(a):
        o = fmap(a)
        return (o[R_APEX_HEIGHT] - yt if fmap.usable(o) else math.nan), o

    a0, slope0 = wd.last_alpha, wd.last_slope
    f0, _ = f(a0)
    if math.isfinite(f0) and slope0 is not None and slope0 < 0.0:
        a1 = min(max(a0 - f0 / slope0, lo), hi)
        if abs(a1 - a0) < 1e-9:
            a1 = a0 - 1e-4
    else:
        a1 = a0 - 0.01
    f1, o1 = f(a1)
    for _ in range(wd.max_iter):
        if not (math.isfinite(f0) and math.isfinite(f1)) or f1 == f0:
            return None
        slope = (f1 - f0) / (a1 - a0)
        if slope >= 0.0:
            return None
        a2 = a1 - f1 / slope
        if not lo <= a2 <= hi:
            return None
        a0, f0 = a1, f1
        a1 = a2
        f1, o1 = f(a1)
        if math.isfinite(f1) and abs(f1) <= 0.1 * FEASIBLE_TOL:
            return deadbeat_decision(a1, o1, True, "ok"), slope
    return None


def test_warm_secant_matches_its_python_form():
    rng = np.random.default_rng(5)
    warm_hits = 0
    for y, v, h, yt, vt in random_states(80, seed=11):
        wd = WarmDeadbeat()
        wd.last_alpha = float(rng.uniform(math.radians(60.0), math.radians(88.0)))
        wd.last_slope = None if rng.random() < 0.3 else float(rng.uniform(-1.5, -0.2))
        ref = _warm_reference(wd, HOPPER, y, v, h, yt, vt)
        r = wd(HOPPER, y, v, h, yt, vt)
        if ref is None:
            assert wd.fallbacks == 1
            continue
        warm_hits += 1
        assert wd.fallbacks == 0 and bits(r) == bits(ref[0])
        assert (wd.last_alpha, wd.last_slope) == (r.alpha, ref[1])
    assert warm_hits >= 10
