"""The truth-plus-noise body state has noise classes of its own (``body_length``,
``body_rate``), apart from the joint encoders' ``length``/``rate``: the robustness study's
``noise_body`` row perturbs the state estimate alone, the ``noise`` row both."""

import numpy as np
import pytest

from leg_sim.commands.hop import hop
from leg_sim.model_ids import raw_model_data, sensor_span
from leg_sim.rollout_types import RolloutConfig
from leg_sim.validation import InputError


class _ErrorProbe:
    """Runs ``inner``; per call, the observed minus the true torso x, z and upper-spring
    travel (m)."""

    phase = ""

    def __init__(self, inner, physics):
        self.inner = inner
        m, d = raw_model_data(physics)
        self._sd = d.sensordata
        pos = sensor_span(m, "torso_pos")[0]
        self._truth = np.array([pos, pos + 2, sensor_span(m, "upper_spring_pos")[0]])
        self.errors = []

    def reset(self, o):
        self.inner.reset(o)

    def act(self, o):
        seen = (o.body_pos[0], o.body_pos[1], o.joint_pos[1])
        self.errors.append(np.array(seen) - self._sd[self._truth])
        return self.inner.act(o)


def _errors(**noise) -> np.ndarray:
    run = hop("flat", seed=3, max_time=1.0, config_overrides=noise, wrap=_ErrorProbe)
    return np.array(run.driver.errors)


def test_the_body_state_noise_follows_the_encoders_unless_set():
    cfg = RolloutConfig(noise_length=0.02, noise_rate=0.1)
    white = cfg.white_noise()
    assert (white["body_length"], white["body_rate"]) == (0.02, 0.1)
    white = RolloutConfig(noise_length=0.02, noise_body_length=0.005).white_noise()
    assert (white["length"], white["body_length"]) == (0.02, 0.005)
    with pytest.raises(InputError, match="noise_body_rate"):
        RolloutConfig(noise_body_rate=-1.0)


def test_body_noise_alone_leaves_the_encoders_at_their_own():
    """2 cm on the body state alone: the torso's observed x and z scatter by ~2 cm sd, the
    spring encoder by its own 0.1 mm (``sensor_noise``); with the encoders' class at 2 cm
    as well (the ``noise`` row), the spring's travel scatters by 2 cm too."""
    body = _errors(noise_body_length=0.02, noise_body_rate=0.1)
    sd = body.std(axis=0)
    assert np.all(np.abs(sd[:2] - 0.02) < 0.004), sd
    assert sd[2] < 3e-4, sd
    both = _errors(noise_length=0.02, noise_rate=0.1)
    assert abs(both.std(axis=0)[2] - 0.02) < 0.004


def test_the_noise_body_row_has_the_noise_rows_levels_on_the_body_alone():
    from leg_sim.commands.studies.robustness import DEFAULT_STUDIES, levels

    noise, body = levels("noise"), levels("noise_body")
    assert [label for label, _ in body] == [label for label, _ in noise]
    assert all(
        lv["body_only"] and lv["noise"] == n["noise"]
        for (_, lv), (_, n) in zip(body, noise, strict=True)
    )
    assert not any("body_only" in lv for _, lv in noise) and "noise_body" not in DEFAULT_STUDIES
