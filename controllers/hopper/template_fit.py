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

import numpy as np

from controllers.hopper.kinematics import lumped_masses
from controllers.hopper.stance_physics import stance_losses
from leg_sim.templates.slip import (
    MAX_STANCE_HALF_PERIODS,
    RESULT_FIELDS,
    SlipParams,
    apex_map_kernel,
    apex_result,
)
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
    masses = lumped_masses(leg)
    return masses.hip + masses.knee * share**2


@dataclass(frozen=True)
class StanceLosses:
    """The stance loss model of a leg (module doc): the foot impact's loss and the
    dampers' work, from the touchdown speed and angle
    (:func:`controllers.hopper.stance_physics.stance_losses`)."""

    foot_mass: float  #: m3 (kg)
    omega: float  #: the stance's angular frequency sqrt(k / stance mass) (rad/s)
    damping_coefficient: float  #: c1 (k/k1)^2 + c2 (k/k2)^2 (N s/m)

    @classmethod
    def for_leg(cls, leg, params: SlipParams) -> StanceLosses:
        """The model of ``leg`` (``LegParams``) with its template ``params``."""
        k = params.stiffness
        omega = math.sqrt(k / stance_mass(leg))
        c_eff = leg.c1 * (k / leg.k1) ** 2 + leg.c2 * (k / leg.k2) ** 2
        return cls(float(leg.m3), float(omega), float(c_eff))

    def losses(self, touchdown_speed: float, alpha: float) -> tuple[float, float]:
        """(impact loss, damping loss) in J at ``touchdown_speed`` (m/s, >= 0) and touchdown
        angle ``alpha`` (rad)."""
        v = check_real("touchdown_speed", touchdown_speed, lo=0.0)
        return stance_losses(v, float(alpha), self.foot_mass, self.omega, self.damping_coefficient)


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


#: The controller's template map steps stance this many times coarser than the accurate
#: map (RK4: the next apex changes by ~1e-9 m, the map runs ~7x faster).
CONTROL_DT_FACTOR = 8.0


def template_step(params: SlipParams, y0, v0, alpha, h, energy_input=None, dt_factor=None):
    """One apex-to-apex step of the template for the controller: the accurate map's kernel
    at ``dt_factor`` (default :data:`CONTROL_DT_FACTOR`) times its stance step, with the
    energy input (J) delivered at the bottom (None: no input). Returns an ApexResult."""
    f = CONTROL_DT_FACTOR if dt_factor is None else dt_factor
    p = params
    out = apex_map_kernel(
        float(y0),
        float(v0),
        float(alpha),
        float(h),
        0.0,
        energy_input is not None,
        0.0 if energy_input is None else float(energy_input),
        p.stiffness,
        p.mass,
        p.rest_length,
        p.gravity,
        p.accurate_dt * f,
        MAX_STANCE_HALF_PERIODS * math.pi / p.omega,
    )
    return apex_result(out)


class WarmDeadbeat:
    """:func:`~controllers.deadbeat.running.running_deadbeat` with a warm start (same call
    signature and result type).

    Consecutive hops ask nearly the same question, so a secant iteration on the touchdown
    angle started from the previous answer converges in a few evaluations of the apex map
    (one compiled call, :func:`controllers.deadbeat.solver.warm_secant`; ~30 us instead
    of the full search's ~0.3 ms). The answer is accepted only when it meets
    the target to ``FEASIBLE_TOL`` on the ordinary (falling) branch of the map; anything
    else falls back to the full solver, so the decisions are the solver's. Both step stance
    :data:`CONTROL_DT_FACTOR` times coarser than the accurate map.
    """

    def __init__(self, max_iter: int = 8):
        self.max_iter = max_iter
        self.last_alpha: float | None = None
        self.last_slope: float | None = None  #: d(next apex)/d(alpha) there (m/rad)
        self.fallbacks = 0

    def __call__(self, params, apex_height, speed, ground_height, target_apex, target_speed=None):
        from controllers.deadbeat.running import (
            ALPHA_SEARCH,
            ApexMapAt,
            deadbeat_decision,
            required_energy_input,
            running_deadbeat,
        )
        from controllers.deadbeat.solver import warm_secant

        y0, v0, h, yt = float(apex_height), float(speed), float(ground_height), float(target_apex)
        vt = None if target_speed is None else float(target_speed)
        if self.last_alpha is not None and v0 >= 0.0 and yt > 0.0 and (vt is None or vt >= 0):
            mode = vt is not None
            dE = required_energy_input(params, y0, v0, h, yt, vt) if mode else 0.0
            # The coarser stance step of CONTROL_DT_FACTOR.
            tp = ApexMapAt(params, y0, v0, h, mode, dE, CONTROL_DT_FACTOR).args
            slope0 = math.nan if self.last_slope is None else self.last_slope
            out = np.empty(len(RESULT_FIELDS))
            lo, hi = ALPHA_SEARCH
            ok, a, slope = warm_secant(
                self.last_alpha, slope0, lo, hi, self.max_iter, y0, v0, h, yt, mode, dE, tp, out
            )
            if ok:
                self.last_alpha = a
                self.last_slope = slope
                return deadbeat_decision(a, out, True, "ok")
        self.fallbacks += 1
        r = running_deadbeat(params, y0, v0, h, yt, vt, dt_factor=CONTROL_DT_FACTOR)
        if r.feasible:
            self.last_alpha = r.alpha
            self.last_slope = None
        return r
