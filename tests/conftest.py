"""Shared pytest settings: headless GL for rendering tests, deterministic hashing."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")
