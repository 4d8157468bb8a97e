"""The SLIP template fitted to the jointed leg (the anchor), from its LegParams.

Fit, derived from the leg's design parameters (no copied numbers):

* stiffness: the two springs in series, ``k = k1 k2 / (k1 + k2)`` (the knee held straight);
* rest length: hip to sole with springs at rest, ``l0 = upper_length + lower_length``;
* mass: the whole robot flies together, so flight and potential energy use the total
  mass; in stance the foot is at rest and the knee moves with the fraction
  ``k1 / (k1 + k2)`` of the hip's displacement (the series split), so the mass the
  spring carries is ``m1 + thigh + (m2 + shank) (k1/(k1+k2))^2``; the template uses the
  total mass (energy bookkeeping in flight dominates the apex) and accounts the stance
  difference as part of the energy loss below;
* energy loss per stance: the foot's kinetic energy ``m3 |v_td|^2 / 2`` is lost in the
  (inelastic) foot impact, ``v_td`` the body velocity at touchdown (the straight leg is
  held rigid in phase III, so the foot moves with the body), plus the spring dampers'
  work, estimated from the template's stance (``(c1 (k/k1)^2 + c2 (k/k2)^2) * integral of
  the squared compression rate``, the series split of the compression rate).

A residual per-hop bias (next-apex height and speed, anchor minus template) is fitted
online by :class:`ResidualFit` from the hops already made - a calibration that needs no
privileged state, only the apexes the robot measures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from leg_sim.templates.slip import SlipParams
from leg_sim.validation import check_real


def slip_params_for(leg) -> SlipParams:
    """The template :class:`SlipParams` fitted to a ``LegParams`` (see module doc)."""
    return SlipParams(
        mass=float(leg.total_mass),
        stiffness=float(leg.series_stiffness),
        rest_length=float(leg.l0),
        gravity=float(leg.gravity),
    )


def stance_mass(leg) -> float:
    """Mass carried by the leg spring in stance (kg): hip side plus the knee's series share."""
    share = leg.k1 / (leg.k1 + leg.k2)
    return leg.m1 + 0.5 * leg.segment_mass + (leg.m2 + 0.5 * leg.segment_mass) * share**2


def impact_loss(leg, touchdown_speed: float) -> float:
    """Energy (J) the foot impact dissipates at touchdown at ``touchdown_speed`` (m/s)."""
    v = check_real("touchdown_speed", touchdown_speed, lo=0.0)
    return 0.5 * leg.m3 * v * v


def damping_loss(leg, params: SlipParams, touchdown_speed: float, alpha: float) -> float:
    """Estimated spring-damper dissipation over one stance (J).

    The leg's compression rate in stance is about ``u sin(omega t)`` with ``u`` the radial
    touchdown speed and ``omega = sqrt(k/m)``; each spring takes the share ``k/k_i`` of it.
    """
    k = params.stiffness
    u = touchdown_speed * math.sin(alpha)  # radial component (vertical-ish impact)
    omega = math.sqrt(k / stance_mass(leg))
    integral = 0.5 * u * u * math.pi / omega  # int_0^{pi/omega} (u sin wt)^2 dt
    c_eff = leg.c1 * (k / leg.k1) ** 2 + leg.c2 * (k / leg.k2) ** 2
    return c_eff * integral


@dataclass
class ResidualFit:
    """Online fit of the anchor-minus-template next-apex residual (height m, speed m/s).

    An exponential average with weight ``gain`` per hop; ``height``/``speed`` start at 0.
    """

    gain: float = 0.5
    height: float = 0.0
    speed: float = 0.0
    samples: int = 0

    def update(self, height_error: float, speed_error: float) -> None:
        if not (math.isfinite(height_error) and math.isfinite(speed_error)):
            return
        g = 1.0 if self.samples == 0 else self.gain
        self.height += g * (height_error - self.height)
        self.speed += g * (speed_error - self.speed)
        self.samples += 1
