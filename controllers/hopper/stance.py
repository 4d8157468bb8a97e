"""The stance's events and thrust decisions of the jointed leg's phase controller
(:class:`controllers.hopper.phases.PhaseController` inherits them): the touchdown, a
brush on a nosing that is no stance, the thrust decided at touchdown for the template's
predicted bottom, decided again at the bottom of stance, and the state of the compiled
stance tick (:mod:`controllers.hopper.stance_kernel`). Units: N, m, m/s, s, J.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.hopper import stance_kernel as sk
from controllers.hopper.screw import RETURN_TIME, touchdown_thrust


def stance_tick_state(leg, gains) -> np.ndarray:
    """The compiled stance tick's ``tick`` array for ``leg`` (LegParams) and ``gains``
    (:class:`PhaseGains`): the last compression rate (0), ``k1``, the screw servo's gains."""
    tick = np.zeros(sk.TICK_SIZE)
    tick[sk.K1] = leg.k1
    tick[sk.SCREW_KP], tick[sk.SCREW_KD] = gains.screw_kp, gains.screw_kd
    return tick


class StanceThrust:
    """The stance's event and thrust methods of
    :class:`~controllers.hopper.phases.PhaseController` (a mixin: they read and set the
    controller's stance state)."""

    def _on_touchdown(self, o) -> None:
        rec = self._current
        # What a brush (:meth:`_on_brush`) gives back: the time, and the state before.
        before = None if rec is None else (rec.touchdown_angle, rec.foothold_x, rec.foothold_ground)
        self._touchdown = (float(o.time), before, self._ground, self._pending)
        self._enter("I", o.time)
        _, alpha_meas = self.kinematics.geometry(o)
        fx, fz = self.kinematics.foot_xz(o)
        ground = float(o.terrain(fx)) if o.terrain is not None else fz
        v = math.hypot(o.body_vel[0], o.body_vel[1])
        self._sampling = False
        self._released = True
        self._bottom = False
        self._tick[sk.RATE_PREV] = 0.0
        self._work = 0.0
        self._bottom_compression = math.nan
        # The stance energy the template asked for and the loss estimates the calibrated
        # stance model reads (at the sensed touchdown speed and angle).
        self._energy = rec.energy_input if rec is not None else 0.0
        self._impact, self._damping = self.losses.losses(v, alpha_meas)
        self._plan_screw(o, rec, alpha_meas)
        if rec is not None:
            rec.touchdown_angle = alpha_meas
            rec.foothold_x = fx
            rec.foothold_ground = ground
            self.touchdown_errors.append(alpha_meas - rec.alpha)
        self._ground = ground
        self._pending = rec

    def _on_brush(self, o) -> None:
        """The contact since the last touchdown was a brush (shorter than
        ``gains.brush_time``): back to phase III with the landing's plan, the record and
        the touchdown error as before it, the nut returning; the touchdown comes next."""
        t0, before, ground, pending = self._touchdown
        self._enter("III", o.time)
        rec = self._current
        if rec is not None and before is not None:
            rec.touchdown_angle, rec.foothold_x, rec.foothold_ground = before
            self.touchdown_errors.pop()
        self._ground, self._pending = ground, pending
        self._bottom = False
        self.screw.move_to(float(o.time), 0.0, end=float(o.time) + RETURN_TIME)
        self._released = False
        self.brushes.append(t0)

    def _set_tick_gains(self) -> None:
        """The tick's screw gains from the controller's (new) gains."""
        g = self._gains
        self._tick[sk.SCREW_KP], self._tick[sk.SCREW_KD] = g.screw_kp, g.screw_kd

    def _stance_thrust(self, o, upper_comp: float, lower_comp: float) -> float:
        """The stance thrust (N) of this call: the one decided at touchdown, decided again
        at the bottom of stance (the slides' compression rate turning negative,
        ``upper_comp``/``lower_comp`` m) from the upper spring's sensed compression there
        (its slide plus the screw's travel), the nut's move re-planned to it."""
        _, upper_rate, _, lower_rate = o.joint_vel.tolist()  # Python floats: faster
        rate = upper_rate + lower_rate
        tick = self._tick
        turned = tick[sk.RATE_PREV] > 0.0 >= rate
        if not self._bottom and turned and upper_comp + lower_comp > sk.BOTTOM_COMPRESSION:
            self._bottom = True
            self._thrust_full = self._thrust_for(upper_comp + float(o.screw[0]))
            t, end = float(o.time), self.screw.profile.end
            self.screw.move_to(t, self._thrust_full / self.leg.k1, end=end)
            rec = self._pending
            if rec is not None:
                rec.thrust = self._thrust_full
                rec.saturated = self._saturated
        tick[sk.RATE_PREV] = rate
        self._thrust = self.leg.k1 * self.screw.target
        return self._thrust

    def _thrust_for(self, bottom_compression: float) -> float:
        """Thrust (N) from the bottom of stance to liftoff, at the upper spring's compression
        ``bottom_compression`` (m): the calibrated model's thrust for the energy asked."""
        self._bottom_compression = bottom_compression
        f, self._work, self._saturated = self.calibration.thrust_for(
            self._energy, bottom_compression, self._impact, self._damping
        )
        return f

    def _plan_screw(self, o, rec, alpha: float) -> None:
        """At touchdown: the nut's move to the thrust for the bottom compression the
        template predicts (landing at ``alpha`` rad), straddling the predicted bottom."""
        f = 0.0
        if rec is not None:
            args = (self._energy, self._impact, self._damping)
            f = touchdown_thrust(self.calibration, self.leg, self.template, rec, alpha, *args)
        self.screw.plan_stance(float(o.time), f / self.leg.k1, -float(o.body_vel[1]))
