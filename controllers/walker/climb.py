"""Walking up and down: each leg's thrust-screw nut as a length offset (m, <= 0) that
makes the ground under the hip look flat to the walking gait (:class:`VirtualGround`).

The nut sits in series with the upper spring: retracted by ``s`` with the foot unloaded
it shortens the leg by ``s`` (the spring pulls the knee's slider up its thigh); moved
under the leg's load ``F`` it lengthens or shortens the loaded leg by as much and does
the work ``F s`` (about 800 N of load: 80 J for 10 cm, the m g dh of a 10 cm stair).

The virtual ground ``G``. Between two footholds (the soles' touchdown points, and the
next ones predicted a step length apart) both legs stand at once, midway: there ``G``
is the lower foothold's ground height (raised by what a height change exceeds the
screw's reach by), and between those midway points it is linear. A stance leg's offset
puts its virtual foot (where a leg of rest length would end) straight below its sole on
``G``: ``s = (G(x_hip) - h_foot) cos(theta)``, ``theta`` the leg's angle from the
vertical (<= 0, as ``G`` is never above a foothold next to it). As ``G`` rises at a
steady rate ``w`` under the moving hip, the hip over its virtual foot moves as over
flat ground seen from a frame rising at ``w``, so the walk's VLO is planned on the
height over ``G`` and the velocity relative to it. The swing leg lands at the angle and
length of the line from the hip, where a full leg would touch ``G``, to the foothold.

So a step up by ``dh`` is walked as a flat step: the swinging leg retracts (it lands
about ``dh`` short, clearing the nosing by as much more) and its stance extends it back,
the hip rising with ``G`` (the nut's work, about ``F dh``, is the climb's); a step down
is the reverse, the stance leg retracting under load (negative work: the energy the
drop would have added) until the full-length swing leg meets the lower ground where it
would meet flat ground. On a slope ``G`` is the slope itself, lowered by half a step's
rise; on the 10 cm stairs of ``biped_stairs`` a landing takes 0.093 m of the screw's
0.1 m.

The brake. Going down, that stance retraction alone does not shed the drop: much of it
comes late in stance, when the load has moved to the other leg, and the walk's VLO energy
rose from 818 J on the top landing to 833-968 J within 1-3 steps down (the push-off can
only add energy), until a foot struck a riser. So a landing planned before a drop
(:attr:`VirtualGround.brake`, set by the controller at the VLO) swings with its nut
extended by the brake on top of its landing offset and, from touchdown, takes the
extension back on a minimum-jerk path over ``brake_time``: the nut retracts under the
landing's load, the leg's heaviest, doing about (load) x (brake) of negative work. The
screw's travel covers it: a landing's offset going down is about 0, and the brake is
taken back before the stance's own retraction gets deep.

A push's brake. The controller also brakes the landing after a push (a VLO energy well
above the gait's, :mod:`controllers.walker.params`, "Pushes"), on any ground, with or
without a map.

Heights are read only from the course map (``terrain``, ``h(x)`` in m); without one
(``--blind``) every offset is 0 (but a push's brake) and the walk is the flat one.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

#: Footholds (touchdowns) kept, and footholds predicted ahead of the last one.
KEPT, AHEAD = 3, 3


def _min_jerk(u: float) -> float:
    """The minimum-jerk blend of ``u`` clipped to [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)


def linspace(start: float, stop: float, num: int) -> np.ndarray:
    """``np.linspace(start, stop, num)`` of two floats (m), ``num`` >= 2, the same bits:
    its ``arange(num) * step + start`` with the last point ``stop``, without its ~6 us of
    dispatch (a zero step, as from a denormal span, takes NumPy's own path)."""
    step = (stop - start) / (num - 1)
    if step == 0.0:
        return np.linspace(start, stop, num)
    y = np.arange(num, dtype=float)
    y *= step
    y += start
    y[-1] = stop
    return y


class VirtualGround:
    """The flat-looking ground of the module doc and each leg's nut offset on it.

    ``step``: the step length (m) the next footholds are predicted at, updated from the
    measured steps; ``limit``: the most (m) a nut may be retracted (the screw's travel
    less a margin); ``raise_limit``: the most (m) a stance nut may be extended past its
    rest; ``retract_time``: the time (s) a lifted leg's nut takes to reach the
    swing's offset (a minimum-jerk move from where it lifted off); ``brake_time``: the
    time (s) a landing's :attr:`brake` takes to go after touchdown (module doc).
    """

    def __init__(self, step: float = 0.52, limit: float = 0.095, raise_limit: float = 0.02,
                 retract_time: float = 0.15, brake_time: float = 0.12):  # fmt: skip
        self.step = step
        #: The extension (m, >= 0) the next landing leg's nut gets on top of its offset,
        #: taken back under the load over ``brake_time`` (s) after touchdown (a brake:
        #: the nut retracting under load does negative work, about the load times it).
        self.brake = 0.0
        self.brake_time = brake_time
        self._brake = [0.0, 0.0]
        self._touch_time = [-math.inf, -math.inf]
        self.limit = limit
        self.raise_limit = raise_limit
        self.retract_time = retract_time
        self.terrain = None
        self.feet: list[tuple[float, float]] = []
        #: The next foothold (m) aimed at (a foothold planner's), or None: a step on.
        self.planned: float | None = None
        self.foot_height = [0.0, 0.0]
        self._lift = [(-math.inf, 0.0), (-math.inf, 0.0)]  # (time s, offset m) at liftoff
        self._line: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: The last landing asked for: (alpha rad, the virtual ground it was on, result).
        self._landed: tuple | None = None
        #: The virtual ground's knots (midway x m, height m) as Python floats.
        self._knots: tuple[list[float], list[float]] = ([], [])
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

    def touch_down(self, i: int, foot_x: float, time: float = 0.0) -> None:
        """Leg ``i`` landed at ``foot_x`` (m) at ``time`` (s): a new foothold; the step
        length follows the measured one; the landing's :attr:`brake` starts to go."""
        self._brake[i], self._touch_time[i] = self.brake, time
        self.brake = 0.0
        last = self.feet[-1][0] if self.feet else math.nan
        if 0.3 < foot_x - last < 0.8:
            self.step += 0.3 * (foot_x - last - self.step)
        self.feet = [*self.feet[1 - KEPT :], (foot_x, self._height(foot_x))]
        self.foot_height[i] = self.feet[-1][1]
        self.planned = None
        self._line = None

    def aim(self, foot_x: float) -> None:
        """The next foothold is aimed at ``foot_x`` (m): the virtual ground is planned
        over it (the later ones a step length on from it)."""
        self.planned = foot_x
        self._line = None

    def lift_off(self, i: int, time: float) -> None:
        """Leg ``i`` lifted at ``time`` (s): from its last offset its nut moves to the
        swing's."""
        self._lift[i] = (time, self.last_offset[i])

    def riser_ahead(self, foot_x: float, reach: float, rise: float) -> bool:
        """Whether the map's ground rises above the sole at ``foot_x`` (m) by more than
        ``rise`` (m) within ``reach`` (m) ahead of it: a riser the lifting foot could
        strike as it swings forward (False without a map)."""
        if self.terrain is None:
            return False
        here = self._height(foot_x)
        ahead = linspace(foot_x, foot_x + reach, 26)
        # One vectorised look-up of the map (a Course's scalar and vectorised heights are
        # the same arithmetic), not 26 scalar ones (~10 us each).
        return float(np.asarray(self.terrain(ahead), dtype=float).max()) > here + rise

    def last_riser(self, x0: float, x1: float, rise: float) -> float | None:
        """The x (m) of the last riser (the map's ground stepping up by more than
        ``rise`` m within 1 cm) between ``x0`` and ``x1`` (m); None if none or no map."""
        if self.terrain is None or x1 <= x0:
            return None
        xs = np.arange(x0, x1 + 0.01, 0.01)
        h = np.asarray(self.terrain(xs), dtype=float)  # the map's vectorised height
        up = ((h[1:] - h[:-1]) > rise).nonzero()[0]  # (np.diff and flatnonzero, undispatched)
        return float(0.5 * (xs[up[-1]] + xs[up[-1] + 1])) if len(up) else None

    def level(self, tolerance: float) -> bool:
        """Whether the foothold before the stance one and the next predicted (or aimed
        at) each stand within ``tolerance`` (m) of the stance foothold's height: a level
        step."""
        if len(self.feet) < 2:
            return False
        here = self.feet[-1][1]
        return (abs(self.feet[-2][1] - here) <= tolerance
                and abs(self.next_height() - here) <= tolerance)  # fmt: skip

    def next_foothold(self) -> float:
        """The x (m) of the next foothold predicted (or aimed at)."""
        return float(self._points()[0][KEPT])

    def next_height(self) -> float:
        """The ground height (m) at the next foothold predicted."""
        return float(self._points()[1][KEPT])

    def _points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The footholds' x (m) and heights (m), and the virtual ground's height (m) at
        each midway point between two (the lower foothold's: both legs stand there)."""
        if self._line is None:
            x = [f[0] for f in self.feet]
            first = x[-1] + self.step if self.planned is None else self.planned
            x += [first + k * self.step for k in range(AHEAD)]
            h = np.array([f[1] for f in self.feet] + [self._height(v) for v in x[KEPT:]])
            change = np.abs(np.diff(h))
            over = np.maximum(change - self.limit, 0.0)
            px, mid = np.array(x), np.minimum(h[1:], h[:-1]) + over
            self._line = (px, h, mid)
            self._knots = ((0.5 * (px[1:] + px[:-1])).tolist(), mid.tolist())
        return self._line

    def knot_arrays(self) -> np.ndarray:
        """The knots :meth:`line` interpolates: rows midway x (m), virtual ground height
        (m)."""
        self._points()
        return np.array(self._knots, dtype=float)

    def line(self, x: float) -> float:
        """The virtual ground's height (m) under the hip at ``x`` (m): linear between
        the midway points (``np.interp``'s arithmetic on Python floats: the controller
        asks several times a control period, where a numpy call costs ~10 us)."""
        self._points()
        xs, ys = self._knots
        if x != x:
            return math.nan
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        j = bisect_right(xs, x) - 1
        slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
        value = slope * (x - xs[j]) + ys[j]
        if value != value:  # as np.interp: the other end where the slope is infinite
            value = slope * (x - xs[j + 1]) + ys[j + 1]
            if value != value and ys[j] == ys[j + 1]:
                value = ys[j]
        return value

    def rise_rate(self, hip_x: float, hip_vx: float) -> float:
        """How fast (m/s) the virtual ground under the hip rises: its slope at ``hip_x``
        (m) times the hip's speed ``hip_vx`` (m/s); 0 without a map."""
        if self.terrain is None:
            return 0.0
        dx = 1e-3
        return (self.line(hip_x + dx) - self.line(hip_x - dx)) / (2.0 * dx) * hip_vx

    def landing(self, alpha: float) -> tuple[float, float]:
        """(touchdown angle rad from the horizontal, nut offset m) of the swing leg for
        the touchdown angle ``alpha`` (rad) on the virtual ground: the sole meets the
        next foothold, ``d`` above the virtual ground where the leg lands (midway to
        it), just where a full leg at ``alpha`` would meet the virtual ground, at the
        angle and length of the line from the hip to it (``d`` = 0: ``alpha``, 0)."""
        if self.terrain is None:
            return alpha, 0.0
        px, ph, _ = self._points()
        cached = self._landed
        if cached is not None and cached[0] == alpha and cached[1] is self._line:
            return cached[2]  # the swing path asks three times a period (its rates)
        d = ph[KEPT] - self.line(0.5 * (px[KEPT - 1] + px[KEPT]))
        down, ahead = math.sin(alpha) - d, math.cos(alpha)
        offset = min(max(math.hypot(down, ahead) - 1.0, -self.limit), 0.0)
        landed = (math.atan2(down, ahead), offset)
        self._landed = (alpha, self._line, landed)
        return landed

    def _braking(self, i: int, stance: bool, time: float) -> bool:
        """Whether leg ``i``'s nut carries a brake at ``time`` (s): in stance one not yet
        taken back, in swing the coming landing's."""
        if stance:
            return self._brake[i] > 0.0 and time - self._touch_time[i] < self.brake_time
        return self.brake > 0.0

    def offset(self, i: int, stance: bool, time: float, hip_x: float, hip_vx: float,
               axis: float, alpha: float) -> tuple[float, float]:  # fmt: skip
        """Leg ``i``'s nut offset (m, in [-limit, raise_limit]) and its rate (m/s) at
        ``time`` (s) with the hip at ``hip_x`` (m) moving at ``hip_vx`` (m/s). In stance
        the offset moves the leg's virtual foot (where a full leg would end) straight
        below the sole onto the virtual ground: the virtual ground under the hip less
        the foothold's height times ``axis``, the cosine of the leg's angle from the
        vertical; in swing it is :meth:`landing`'s for the touchdown angle ``alpha``
        (rad), reached from the liftoff's offset by a minimum-jerk move over
        ``retract_time``. Without a map every offset is 0 but a landing's brake's."""
        if self.terrain is None and not self._braking(i, stance, time):
            self.last_offset[i] = 0.0
            return 0.0, 0.0
        if stance:
            base, dx = self.foot_height[i], 1e-3
            value = (self.line(hip_x) - base) * axis
            rise = (self.line(hip_x + dx) - self.line(hip_x - dx)) / (2.0 * dx)
            rate = rise * hip_vx * axis
            extra = 0.0
            u = (time - self._touch_time[i]) / self.brake_time
            if self._brake[i] > 0.0 and u < 1.0:
                extra = self._brake[i] * (1.0 - _min_jerk(u))
                rate -= self._brake[i] * 30.0 * u * u * (1.0 - u) ** 2 / self.brake_time
            top = max(self.raise_limit, extra)
            self.last_offset[i] = min(max(value + extra, -self.limit), top)
            return self.last_offset[i], rate
        value, rate = self.landing(alpha)[1] + self.brake, 0.0
        t0, s0 = self._lift[i]
        u = (time - t0) / self.retract_time
        if u < 1.0:
            rate = (value - s0) * 30.0 * u * u * (1.0 - u) ** 2 / self.retract_time
            value = s0 + (value - s0) * _min_jerk(u)
        self.last_offset[i] = value
        return value, rate
