"""``scripts/noise_row_misses.py`` splits the noise row's sensing by source: each source
must put the row's sds where README says (body state, joint encoders) and nowhere else."""

from __future__ import annotations

import pytest
from conftest import load_script

from leg_sim.rollout_types import RolloutConfig


@pytest.fixture(scope="module")
def script():
    return load_script("noise_row_misses")


@pytest.mark.parametrize(
    "source, body, encoders",
    [("none", (0.0, 0.0), (0.0, 0.0)), ("row", (0.02, 0.1), (0.02, 0.1)),
     ("body", (0.02, 0.1), (0.0, 0.0)), ("encoders", (0.0, 0.0), (0.02, 0.1))],
)  # fmt: skip
def test_each_source_puts_the_rows_noise_only_where_it_says(script, source, body, encoders):
    noise = RolloutConfig(**script.overrides(source, 0.02, 0.1)).white_noise()
    assert (noise["body_length"], noise["body_rate"]) == body
    assert (noise["length"], noise["rate"]) == encoders


def test_an_unknown_source_is_refused_by_name(script):
    with pytest.raises(ValueError, match="source must be one of none, row, body, encoders"):
        script.overrides("imu", 0.02, 0.1)
