"""The phase I-III state machine of the jointed leg and its touchdown-angle tracking."""

from __future__ import annotations

import math

import pytest

from leg_sim.commands.hop import hop


@pytest.fixture(scope="module")
def flat_run():
    from leg_sim.terrain import Course, Flat

    return hop(Course([Flat(length=8.0)], name="flat"), speed=1.5, max_time=5.0)


def test_every_hop_goes_through_I_IIa_IIb_III_in_order(flat_run):
    phases = [p for _, p in flat_run.controller.phase_log]
    cycle = ["I", "IIa", "IIb", "III"]
    start = phases.index("I")
    seq = phases[start:]
    assert len(seq) >= 4 * 6
    for i, p in enumerate(seq):
        assert p == cycle[i % 4], seq


def test_touchdown_angle_tracked_within_1_degree(flat_run):
    errs = flat_run.controller.touchdown_errors
    assert len(errs) >= 6
    assert max(abs(e) for e in errs) < math.radians(1.0)


def test_template_prediction_after_fitting_is_close(flat_run):
    ta = flat_run.summary["template_anchor"]
    assert ta["fitted_height"]["max_abs"] < 0.01
    assert ta["fitted_speed"]["max_abs"] < 0.05


@pytest.mark.parametrize(
    "lift, dz, dv, replanned",
    [
        (0.1, 0.001, 0.002, False),
        (0.1, 0.02, 0.0, True),
        (0.1, 0.0, 0.05, True),
    ],
)
def test_a_flight_that_left_its_liftoff_plan_is_planned_again_at_the_apex(lift, dz, dv, replanned):
    """The landing is planned at liftoff from the ballistic apex; when the apex reached is
    centimetres off (the foot touched the tread again as it left) it is planned again
    from the apex, replacing the liftoff plan (one record per flight). ``lift`` (m) raises
    the planned apex of the recorded state."""
    import types

    import numpy as np

    from leg_sim.terrain import Course, Flat

    run = hop(Course([Flat(length=8.0)], name="flat"), speed=1.0, max_time=1.2)
    c = run.controller
    c._planned, c._pending = True, None
    rec = c._current
    rec.apex_height += lift
    n = len(c.hops)
    z = rec.apex_height + c._ground - c._hip_offset + dz  # CoM height of the apex reached
    o = types.SimpleNamespace(time=rec.apex_time, body_pos=np.array([rec.apex_x, z]))
    c._on_apex(o, (rec.apex_x, z, rec.speed + dv, 0.0))
    assert len(c.hops) == n
    assert c.hops[-1].replanned is replanned
    if replanned:
        assert c.hops[-1] is c._current and c._current is not rec
        assert c._current.apex_height == pytest.approx(rec.apex_height + dz, abs=1e-12)
        assert c._current.speed == pytest.approx(rec.speed + dv, abs=1e-12)
        assert c._alpha == c._current.alpha
    else:
        assert c.hops[-1] is rec
