"""leg-sim: compliant-legged robots simulated in MuJoCo, driven by spring-mass templates.

Simulation side of the project: templates (reduced-order models), terrain, physics,
rollouts and rendering. Decisions live in the sibling package ``controllers``.
"""

import os

# Headless by default: off-screen rendering goes through EGL unless a display exists or
# the user chose a backend. Must happen before anything imports mujoco's GL layer.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

__version__ = "0.1.0"
