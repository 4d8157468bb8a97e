"""``scripts/state_offset.py``: the sensed hip position offset the controller plans with."""

from __future__ import annotations

import pytest
from conftest import load_script

from leg_sim.commands.hop import hop


@pytest.fixture(scope="module")
def offset_sensing():
    return load_script("state_offset").OffsetSensing


def _run(wrap=None):
    return hop("stairs_human", speed=1.0, seed=3, max_time=1.5, wrap=wrap)


def test_a_zero_offset_leaves_the_run_as_it_is(offset_sensing):
    plain = _run()
    same = _run(lambda d, _p: offset_sensing(d, (0.0, 0.0)))
    assert same.summary["end_x"] == plain.summary["end_x"]
    assert [h.alpha for h in same.controller.hops] == [h.alpha for h in plain.controller.hops]


def test_the_controller_plans_from_the_offset_position(offset_sensing):
    """The first apex is planned from the launch's sensed state: 1 cm more sensed x and
    2 mm more sensed height move it by exactly that (the truth, the noise draws alike)."""
    plain = _run().controller.hops[0]
    moved = _run(lambda d, _p: offset_sensing(d, (0.01, 0.002))).controller.hops[0]
    assert moved.apex_x - plain.apex_x == pytest.approx(0.01, abs=1e-12)
    assert moved.apex_height - plain.apex_height == pytest.approx(0.002, abs=1e-12)
