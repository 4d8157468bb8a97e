"""The thrust screw's motion: what the phase controller (:mod:`controllers.hopper.phases`)
commands of the series ball screw that carries the upper spring's base.

A thrust ``F`` is the nut moved by ``s = F / k1`` toward the knee (``models/leg.xml``).
The nut and the rotor reflected to it (``LegParams.screw_mass``, tens of kg) cannot jump
there as the ideal force source's 15 ms ramp did: the screw's motor must hold the
spring's load and accelerate that mass within its peak force, and its speed is bounded
by the back-EMF. So the nut moves along a quintic (minimum-jerk) profile whose duration
the screw can follow (:func:`move_time`), planned at touchdown to straddle the predicted
bottom of stance (:func:`bottom_time`) and re-planned from its current state when the
thrust is decided again, at the bottom and at liftoff (back to zero).

Each control call sends the screw's servo the profile's position and velocity at the
middle of the coming control period (the drive holds them for the period), its
feedforward the sensed spring load ``k1 (c1)`` plus the profile's ``M a``, so the servo's
PD gains only correct errors. Units: m, m/s, m/s^2, s, N, kg.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.hopper import stance_kernel as sk
from controllers.hopper.calibration import upper_spring_share
from controllers.hopper.template_fit import template_step

#: Share of the screw's no-load speed and of its peak force a planned move may use at
#: its peak. The spring's load comes on top, so the screw saturates briefly at the start
#: of a large push and catches up; moves planned within what is left beside the load
#: are slower and deliver less (measured: 105 J instead of 127 J for a 3 kN push).
SPEED_SHARE = 0.8
FORCE_SHARE = 0.6
#: Shortest planned move (s): about the knee mode's period, as the old thrust ramp.
MIN_MOVE = 0.03
#: Time (s) after liftoff over which the nut returns to its base (the spring unloads).
RETURN_TIME = 0.12
#: Where a stance move sits against the predicted bottom of stance: its start is this
#: share of its duration before the bottom, for a push and for a pull. Measured on flat
#: ground: a 3 kN push delivers 127, 137, 139, 137 and 99 J at 0.4, 0.5, 0.6, 0.7 and
#: 1.0, but the calibrated stance model fits the later starts best (push residual sd
#: 2.3, 2.6, 3.3 and 4.2 J at 0.4, 0.5, 0.55 and 0.6), and with 0.4 the stairs and
#: default courses complete most often (79 of 80 seeded runs, with and without the
#: estimator, against 76-78 at 0.35-0.55). The pull's start gives its smallest residual.
PUSH_LEAD = 0.4
PULL_LEAD = 0.2
#: The profile's peak speed and acceleration per metre over a unit time (quintic).
_PEAK_SPEED, _PEAK_ACCEL = 1.875, 5.7735


def move_time(leg, distance: float) -> float:
    """Shortest time (s) the screw moves its nut ``distance`` (m) from rest to rest along
    the quintic within :data:`SPEED_SHARE` of its no-load speed and :data:`FORCE_SHARE` of
    its peak force on the reflected mass (``leg``: LegParams)."""
    d = abs(distance)
    by_speed = _PEAK_SPEED * d / (SPEED_SHARE * leg.screw_speed)
    by_force = math.sqrt(_PEAK_ACCEL * d * leg.screw_mass / (FORCE_SHARE * leg.screw_force))
    return max(MIN_MOVE, by_speed, by_force)


def bottom_time(leg, sink_speed: float) -> float:
    """Time (s) from touchdown to the bottom of stance of the leg's series spring-mass
    landing at vertical speed ``sink_speed`` (m/s, >= 0 downward) under gravity."""
    m = leg.total_mass
    omega = math.sqrt(leg.series_stiffness / m)
    static = m * leg.gravity / leg.series_stiffness  # the spring's static deflection
    return (math.pi - math.atan2(max(sink_speed, 0.0) / omega, static)) / omega


class ScrewProfile:
    """A quintic from position ``p0`` (m), velocity ``v0`` (m/s), acceleration ``a0``
    (m/s^2) at ``t0`` (s) to rest at ``p1`` after ``duration`` (s); held before and
    after."""

    __slots__ = ("t0", "duration", "p1", "_c", "end")

    def __init__(self, t0: float, duration: float, p0: float, p1: float, v0=0.0, a0=0.0):
        self.t0, self.duration, self.p1 = float(t0), max(float(duration), 1e-6), float(p1)
        T = self.duration
        d = p1 - p0 - v0 * T - 0.5 * a0 * T * T
        dv = -v0 - a0 * T
        da = -a0
        c3 = (10.0 * d - 4.0 * dv * T + 0.5 * da * T * T) / T**3
        c4 = (-15.0 * d + 7.0 * dv * T - da * T * T) / T**4
        c5 = (6.0 * d - 3.0 * dv * T + 0.5 * da * T * T) / T**5
        self._c = (float(p0), float(v0), 0.5 * float(a0), c3, c4, c5)
        self.end = self.t0 + self.duration  #: when the nut arrives (s)

    def pack(self, plan: np.ndarray) -> None:
        """Write the profile into a compiled kernel's ``plan`` array
        (:mod:`controllers.hopper.stance_kernel`: start, end, final position, coefficients)."""
        plan[sk.T0], plan[sk.END], plan[sk.P1] = self.t0, self.end, self.p1
        plan[sk.C0 : sk.C0 + 6] = self._c

    def at(self, t: float) -> tuple[float, float, float]:
        """(position m, velocity m/s, acceleration m/s^2) at time ``t`` (s)."""
        c0, c1, c2, c3, c4, c5 = self._c
        if t <= self.t0:
            return c0, (c1 if t == self.t0 else 0.0), 0.0
        if t >= self.end:
            return self.p1, 0.0, 0.0
        x = t - self.t0
        p = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
        v = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)))
        a = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5))
        return p, v, a


class ScrewMotion:
    """The nut's planned motion over a hop and the screw's servo command from it.

    ``leg``: LegParams; ``period`` (s): the control period (the set-points are those of
    its middle, the bus delay ``delay`` s added).
    """

    def __init__(self, leg, period: float = 0.005, delay: float = 0.001):
        self.leg = leg
        self.ahead = 0.5 * period + delay
        #: The current profile, the look-ahead and the reflected mass for the compiled
        #: set-points (:mod:`controllers.hopper.stance_kernel`), kept with :attr:`profile`.
        self.plan = np.zeros(sk.PLAN_SIZE)
        self.plan[sk.AHEAD], self.plan[sk.MASS] = self.ahead, leg.screw_mass
        self.profile = ScrewProfile(0.0, MIN_MOVE, 0.0, 0.0)

    @property
    def profile(self) -> ScrewProfile:
        """The nut's planned move (setting it also packs it into :attr:`plan`)."""
        return self._profile

    @profile.setter
    def profile(self, profile: ScrewProfile) -> None:
        self._profile = profile
        profile.pack(self.plan)

    def reset(self) -> None:
        self.profile = ScrewProfile(0.0, MIN_MOVE, 0.0, 0.0)

    @property
    def target(self) -> float:
        """Where the current profile ends (m)."""
        return self.profile.p1

    def move_to(self, t: float, target: float, *, start: float | None = None, end=None) -> None:
        """Re-plan: from the profile's state at ``t`` (s) to ``target`` (m), starting at
        ``start`` (s, default ``t``) and arriving no sooner than the screw can, nor
        before ``end`` (s) when given."""
        p, v, a = self.profile.at(t)
        t0 = t if start is None or start < t else start
        if t0 > t:
            v = a = 0.0
        duration = move_time(self.leg, target - p)
        if end is not None:
            duration = max(duration, end - t0)
        self.profile = ScrewProfile(t0, duration, p, target, v, a)

    def plan_stance(self, t: float, target: float, sink_speed: float) -> None:
        """At touchdown (``t`` s, sinking at ``sink_speed`` m/s): the move to ``target``
        (m), its start :data:`PUSH_LEAD` (or :data:`PULL_LEAD`) of its duration before
        the predicted bottom."""
        bottom = t + bottom_time(self.leg, sink_speed)
        lead = PUSH_LEAD if target >= 0.0 else PULL_LEAD
        start = bottom - lead * move_time(self.leg, target - self.profile.at(t)[0])
        self.move_to(t, target, start=start)

    def command(self, c, i: int, gains, t: float, spring_load: float) -> None:
        """Write drive ``i``'s set-points in the JointCommand ``c`` at time ``t`` (s):
        the profile's position and velocity, feedforward ``spring_load`` (N, the sensed
        ``k1 c1`` the nut holds) plus the profile's ``M a``, ``gains``' screw PD (compiled:
        :func:`~controllers.hopper.stance_kernel.screw_command`)."""
        sk.screw_command(self.plan, t, spring_load, gains.screw_kp, gains.screw_kd, c.block, i)


def touchdown_thrust(calibration, leg, template, rec, alpha, energy, impact, damping) -> float:
    """The thrust (N) decided at touchdown: ``calibration``'s for the stance ``energy``
    (J) and losses ``impact``, ``damping`` (J) at the upper spring's compression it
    predicts from the bottom of ``template`` (the SLIP of ``leg``: its step from the hop
    record ``rec``'s apex, landing at ``alpha`` rad)."""
    step = template_step(
        template,
        rec.apex_height,
        rec.speed,
        alpha,
        rec.landing_ground - rec.ground,
        rec.energy_input,
    )
    if not math.isfinite(step.bottom_length):
        return 0.0
    compression = calibration.upper_compression(upper_spring_share(leg, step.bottom_length))
    force, _, _ = calibration.thrust_for(energy, compression, impact, damping)
    return force
