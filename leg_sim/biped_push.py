"""A push on the biped's torso (:class:`TorsoPush`) and the rollout hook that applies it
(:func:`push_hook`).

The push is a horizontal force on the torso body (MuJoCo's ``xfrc_applied``, at the
torso's centre of mass, so it adds no pitch torque) held constant for ``duration``
seconds from ``time``: its impulse is ``force x duration``. It is applied through the
rollout's per-step hook (:func:`leg_sim.sim.rollout`'s ``fault``), which runs before
every physics step, so the push starts and ends within one step (0.5 ms). The
controller is not told: it sees the push only through what the robot senses.

Units: N s, s, N.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco

from leg_sim.validation import check_real

#: How long (s) a push's force is held: 0.1 s, a shove rather than a kick.
PUSH_DURATION = 0.1

#: The walking gait's own noise band (y m, beta rad, speed m/s): 1.25 times the largest
#: deviation of an unpushed flat walk's VLO from the mean of the 4 VLOs before it
#: (``leg_sim.commands.walk_summary.SETTLE_REFERENCE``), over noise seeds 0-5 and 30 s
#: each (``scripts/walk_push_recovery.py``; measured (0.00103, 0.0235, 0.0071) with the
#: stabiliser on the biped's return map), rounded up; the margin keeps a rare noise
#: excursion past the six seeds' largest (seed 3 reached 1.02 times it in beta, 11 s after
#: a push) from counting as no recovery. (The walker template's deadbeat alone wanders 5
#: times as far: (0.0054, 0.105, 0.032).)
RECOVERY_BAND = (0.0013, 0.03, 0.009)


@dataclass(frozen=True)
class TorsoPush:
    """``impulse`` (N s, + forward) delivered from ``time`` (s) over ``duration`` (s)."""

    impulse: float
    time: float
    duration: float = PUSH_DURATION

    def __post_init__(self) -> None:
        check_real("push impulse", self.impulse, lo=-1000.0, hi=1000.0)
        check_real("push time", self.time, lo=0.0, hi=1e5)
        check_real("push duration", self.duration, lo=0.001, hi=1.0)

    @property
    def force(self) -> float:
        """The push's force (N) while it lasts."""
        return self.impulse / self.duration

    def force_at(self, t: float) -> float:
        """The push's force (N) at time ``t`` (s)."""
        return self.force if self.time <= t < self.time + self.duration else 0.0


def push_hook(body: int, push: TorsoPush) -> Callable[[mujoco.MjModel, mujoco.MjData], None]:
    """The rollout hook that applies ``push`` to body id ``body`` (the torso) before each
    physics step (it sets, then clears, the body's x force)."""

    def apply(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        d.xfrc_applied[body, 0] = push.force_at(float(d.time))

    return apply
