"""Shared pytest settings (headless GL for rendering tests) and shared fixtures."""

import importlib.util
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")


import pytest  # noqa: E402


@pytest.fixture(scope="module")
def human_stairs_controller():
    """A hopping controller reset on the known stairs_human course (8 x 17 cm / 28 cm up
    and down), for calling its planner at chosen apex states."""
    from leg_sim.commands.hop import hop

    return hop("stairs_human", speed=1.0, max_time=0.05).controller


SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def load_script(name: str):
    """The module of ``scripts/<name>.py`` (scripts are no package: loaded by path)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
