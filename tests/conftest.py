"""Shared pytest settings (headless GL for rendering tests) and shared fixtures."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")


import pytest  # noqa: E402


@pytest.fixture(scope="module")
def human_stairs_controller():
    """A hopping controller reset on the known stairs_human course (8 x 17 cm / 28 cm up
    and down), for calling its planner at chosen apex states."""
    from leg_sim.commands.hop import hop

    return hop("stairs_human", speed=1.0, max_time=0.05).controller
