"""What the hopping leg's controller learns from each stance
(:mod:`controllers.hopper.phases`): the delivered energy and the residual fit of the
template's next apex. Units: m, m/s, J."""

from __future__ import annotations

import math

from controllers.hopper.template_fit import template_step


def learn_from_stance(prev, vx: float, ground: float, tp, cal, fit) -> None:
    """Record the stance just ended on its plan ``prev`` (a ``HopRecord``: the ballistic
    apex it reached, the thrust's work and the loss estimates set; ``vx`` m/s, ``ground``
    m the ground it left) and update the residual ``fit`` (template ``tp``, calibration
    ``cal``): the reached apex against the
    template's step for the energy the calibrated model says was delivered, at the
    measured touchdown angle and landing ground, plus the calibrated apex offset. A plan
    made from a flight drifting backwards leaves the fit as it is: the template cannot
    run backwards, its step from the speed clipped at 0 is not the anchor's, and the
    miss (a stairs stall: 2.2 m/s predicted, 0.8 m/s reached) would teach the fit a
    speed offset of -0.7 m/s that the next plans then step with.
    """
    # The template's energy change from the apex before to the ballistic apex after
    # (heights from a common datum: the grounds they were measured above).
    prev.delivered_energy = tp.energy(prev.ballistic_apex + ground, vx) - tp.energy(
        prev.apex_height + prev.ground, prev.speed
    )
    model = cal.delivered(prev.thrust_work, abs(prev.thrust), prev.loss_impact, prev.loss_damping)
    prev.model_energy = model
    if prev.drifting_back:
        return
    alpha = prev.touchdown_angle if math.isfinite(prev.touchdown_angle) else prev.alpha
    land = prev.foothold_ground if math.isfinite(prev.foothold_ground) else prev.landing_ground
    step = template_step(tp, prev.apex_height, prev.speed, alpha, land - prev.ground, model)
    if math.isfinite(step.apex_height):
        offset = cal.apex_height_offset(step.speed)
        fit.update(prev.ballistic_apex - step.apex_height - offset, vx - step.speed)
    else:
        offset = cal.apex_height_offset(max(0.0, prev.predicted_speed))
        fit.update(prev.ballistic_apex - prev.predicted_apex - offset, vx - prev.predicted_speed)
