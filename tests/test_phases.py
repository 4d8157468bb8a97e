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
