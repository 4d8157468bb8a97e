"""leg-sim: compliant-legged robots simulated in MuJoCo, driven by spring-mass templates.

Simulation side of the project: templates (reduced-order models), terrain, physics,
rollouts and rendering. Decisions live in the sibling package ``controllers``.
"""

__version__ = "0.1.0"
