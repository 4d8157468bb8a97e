"""The stance leg's ball screw as a damper on the body's rise (:class:`RiseDamper`): the
walk after a run sheds the running energy with it.

While the body rises in stance faster than :data:`RISE_FREE` the nut retracts at
``gain`` times the excess rise speed (m/s of nut per m/s of the torso's vertical speed),
down to :data:`NUT_FLOOR`, and holds where it got to until the leg lifts; the next
stance starts from the nut at rest (0). The leg's load does negative work on the
retracting nut, about (foot force) x (nut travel), so the stance's rebound, not its
support, is what is given up: the nut moves only as the body rises, so it cannot drop
the leg's force at once as a pull stepped in at the VLO did (1.9 to 0.2 kN within 50 ms:
the body left the ground before the other foot landed).

Units: m, m/s, s.
"""

from __future__ import annotations

#: The rise speed (m/s) below which the damper lets the body be.
RISE_FREE = 0.1
#: The deepest the damper retracts the nut (m; its travel is +-0.1 m).
NUT_FLOOR = -0.09


class RiseDamper:
    """Per leg (0, 1): the nut position (m) the damper holds. ``gain``: m/s of nut per
    m/s of rise above :data:`RISE_FREE`."""

    def __init__(self, gain: float):
        self.gain = gain
        self.nut = [0.0, 0.0]

    def touchdown(self, i: int) -> None:
        """Leg ``i`` landed: its stance starts from the nut at rest."""
        self.nut[i] = 0.0

    def step(self, i: int, rise: float, dt: float) -> tuple[float, float]:
        """Advance leg ``i``'s nut over ``dt`` (s) with the torso rising at ``rise``
        (m/s); return (nut position m, nut speed m/s)."""
        speed = -self.gain * (rise - RISE_FREE) if rise > RISE_FREE else 0.0
        nut = max(self.nut[i] + speed * dt, NUT_FLOOR)
        if nut <= NUT_FLOOR:
            speed = 0.0
        self.nut[i] = nut
        return nut, speed
