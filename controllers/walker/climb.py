"""Walking up and down: each leg's thrust-screw nut as a length offset (m, <= 0) that
makes the ground under the hip look flat to the walking gait (:class:`VirtualGround`).

The nut sits in series with the upper spring: retracted by ``s`` with the foot unloaded
it shortens the leg by ``s`` (the spring pulls the knee's slider up its thigh); moved
under the leg's load ``F`` it lengthens or shortens the loaded leg by as much and does
the work ``F s`` (about 800 N of load: 80 J for 10 cm, the m g dh of a 10 cm stair).

The virtual ground. Through the footholds (the soles' touchdown points, and the next
ones predicted a step length apart) runs a line of their ground heights, lowered by
half the largest height change of the steps next to each foothold. A leg of length
``l0 + s`` on its foothold holds the hip where a leg of length ``l0`` on that line
would: ``s = G(x_hip) - h_foot`` (<= 0 by the lowering). So a step up by ``dh`` is
walked as a flat step: the swinging leg retracts (it lands ``dh`` short, clearing the
nosing by as much more), and its stance extends it back across its stance, the hip
rising with the line; a step down is the reverse, the stance leg retracting under load
(negative work: the energy the drop would have added) until the full-length swing leg
meets the lower ground where it would meet flat ground. On a slope the line is the
slope itself, lowered by half a step's rise.

Heights are read only from the course map (``terrain``, ``h(x)`` in m); without one
(``--blind``) every offset is 0 and the walk is the flat one.
"""

from __future__ import annotations

import math

import numpy as np

#: Footholds (touchdowns) kept, and footholds predicted ahead of the last one.
KEPT, AHEAD = 3, 3


def _min_jerk(u: float) -> float:
    """The minimum-jerk blend of ``u`` clipped to [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


class VirtualGround:
    """The flat-looking ground of the module doc and each leg's nut offset on it.

    ``step``: the step length (m) the next footholds are predicted at, updated from the
    measured steps; ``limit``: the most (m) a nut may be retracted (the screw's travel
    less a margin); ``retract_time``: the time (s) a lifted leg's nut takes to reach the
    swing's offset (a minimum-jerk move from where it lifted off).
    """

    def __init__(self, step: float = 0.52, limit: float = 0.095, retract_time: float = 0.15):
        self.step = step
        self.limit = limit
        self.retract_time = retract_time
        self.terrain = None
        self.feet: list[tuple[float, float]] = []
        self.foot_height = [0.0, 0.0]
        self._lift = [(-math.inf, 0.0), (-math.inf, 0.0)]  # (time s, offset m) at liftoff
        self._line: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: The offset (m) each leg was last commanded.
        self.last_offset = [0.0, 0.0]

    def start(self, terrain, stance: int, foot_x: float) -> None:
        """Begin on the stance leg ``stance``'s sole at ``foot_x`` (m), the footholds
        before it taken a step length apart behind it."""
        self.terrain = terrain
        self.feet = [(foot_x - k * self.step, self._height(foot_x - k * self.step))
                     for k in range(KEPT - 1, -1, -1)]  # fmt: skip
        self.foot_height = [self.feet[-1][1]] * 2
        self.foot_height[1 - stance] = self.feet[-2][1]
        self._line = None

    def _height(self, x: float) -> float:
        return float(self.terrain(x)) if self.terrain is not None else 0.0

    def touch_down(self, i: int, foot_x: float) -> None:
        """Leg ``i`` landed at ``foot_x`` (m): a new foothold; the step length follows
        the measured one."""
        last = self.feet[-1][0]
        if 0.3 < foot_x - last < 0.8:
            self.step += 0.3 * (foot_x - last - self.step)
        self.feet = [*self.feet[1 - KEPT :], (foot_x, self._height(foot_x))]
        self.foot_height[i] = self.feet[-1][1]
        self._line = None

    def lift_off(self, i: int, time: float) -> None:
        """Leg ``i`` lifted at ``time`` (s): its nut moves to the swing's offset."""
        self._lift[i] = (time, self.last_offset[i])

    def next_height(self) -> float:
        """The ground height (m) at the next foothold predicted."""
        return float(self._points()[1][KEPT])

    def _points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The footholds' x (m), heights (m) and the line's lowering at each (m)."""
        if self._line is None:
            x = [f[0] for f in self.feet]
            x += [x[-1] + k * self.step for k in range(1, AHEAD + 1)]
            h = [f[1] for f in self.feet] + [self._height(v) for v in x[KEPT:]]
            change = np.abs(np.diff(h))
            lower = 0.5 * np.maximum(np.r_[change[0], change], np.r_[change, change[-1]])
            self._line = (np.array(x), np.array(h), np.minimum(lower, 0.5 * self.limit))
        return self._line

    def line(self, x: float) -> float:
        """The virtual ground's height (m) under the hip at ``x`` (m)."""
        px, ph, lower = self._points()
        return float(np.interp(x, px, ph) - np.interp(x, px, lower))

    def offset(self, i: int, stance: bool, time: float, hip_x: float, hip_vx: float):
        """Leg ``i``'s nut offset (m, in [-limit, 0]) and its rate (m/s) at ``time`` (s)
        with the hip at ``hip_x`` (m) moving at ``hip_vx`` (m/s): on its foothold in
        stance, on the next foothold in swing (reached from the liftoff's offset by a
        minimum-jerk move over ``retract_time``)."""
        if self.terrain is None:
            return 0.0, 0.0
        base = self.foot_height[i] if stance else self.next_height()
        dx = 1e-3

        def at(x: float) -> float:
            return min(max(self.line(x) - base, -self.limit), 0.0)

        value = at(hip_x)
        rate = (at(hip_x + dx) - at(hip_x - dx)) / (2.0 * dx) * hip_vx
        if not stance:
            t0, s0 = self._lift[i]
            u = (time - t0) / self.retract_time
            if u < 1.0:
                b = _min_jerk(u)
                slope = 30.0 * u * u * (1.0 - u) ** 2 / self.retract_time if u > 0 else 0.0
                rate = b * rate + (value - s0) * slope
                value = s0 + (value - s0) * b
        self.last_offset[i] = value
        return value, rate
