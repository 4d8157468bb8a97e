"""The stepper computes the sensors on each control period's last step only: the logs,
events and drive totals of a biped walk and of a hop are the same bits as with the
sensors computed on every step; a model whose sensors keep state between steps is
stepped with them on."""

from __future__ import annotations

import mujoco
import pytest

import leg_sim.rollout_stepper as stepper
from leg_sim.commands.hop import hop
from leg_sim.commands.walk import walk


def _walk(path):
    return walk(None, max_time=1.0, log_path=path).result


def _hop(path):
    return hop("stairs_human", speed=1.0, max_time=1.5, log_path=path)


@pytest.mark.parametrize("run", [_walk, _hop], ids=["walk", "hop"])
def test_skipping_the_unread_sensors_leaves_the_run_the_same(run, tmp_path, monkeypatch):
    skipped = run(tmp_path / "skipped.csv")
    monkeypatch.setattr(stepper, "sensors_skippable", lambda m: False)
    every = run(tmp_path / "every.csv")
    assert (tmp_path / "skipped.csv").read_bytes() == (tmp_path / "every.csv").read_bytes()
    if hasattr(skipped, "summary"):  # the hop's Run
        skipped, every = skipped.summary, every.summary
        for key in ("wall_time", "cpu_time", "real_time_factor", "log"):
            skipped.pop(key, None), every.pop(key, None)
        assert skipped == every
    else:
        assert skipped.events == every.events and skipped.drives == every.drives


def test_the_models_sensors_may_be_skipped_unless_they_keep_state() -> None:
    biped = walk(None, max_time=0.01).physics.model.ptr
    assert stepper.sensors_skippable(biped)
    delayed = mujoco.MjModel.from_xml_string(
        """<mujoco><worldbody><body><joint name="j"/><geom size="0.1"/></body></worldbody>
        <sensor><jointpos joint="j" delay="0.01" nsample="4"/></sensor></mujoco>"""
    )
    assert not stepper.sensors_skippable(delayed)
    assert not stepper.sensors_skippable(mujoco.MjModel.from_xml_string("<mujoco/>"))
