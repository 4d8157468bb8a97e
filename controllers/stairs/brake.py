"""Braking a backward drift with the mirrored template (:mod:`controllers.stairs.planner`).

A leg that stalls before a riser can leave its stance moving backwards. The SLIP template
and its deadbeat run forward only, so a plan made from the clipped speed (0) is blind to
the drift: a foot placed as for a leg at rest speeds the drift up (on human stairs such
drifts grew to 1.3 m/s down four treads), and the hop that finally catches it sends the
leg on at several times the stairs speed. The template is symmetric under x -> -x, so a
leg drifting back at ``w`` is a leg running forward at ``w`` in the mirrored frame: there
the deadbeat places the foot (ahead, which is behind the hip) for the apex target and a
slow next speed, still backwards, and the drift all but stops in one stance. It aims
short of a full stop because its outcome scatters with the state's noise, and a slow
backward hop is safe where a forward one by a riser is not. Its foothold is checked on
the mirrored map as every forward foothold is: off the nosings, the foot's path and the
straight leg above the edges it passes.
Units: m, m/s, rad, J, s.
"""

from __future__ import annotations

import math

from controllers.stairs import map_queries as mq
from controllers.stairs.params import BRAKE_AIM, BRAKE_KEEP, BRAKE_SPEED_STEP
from controllers.stairs.records import HopRecord


def brake_plan(planner, x: float, y: float, w: float, base: float, target_apex: float):
    """The landing that slows a backward drift (module doc) from the apex (``x`` m, ``y``
    m above ``base`` m, drifting back at ``w`` > 0 m/s), for the next apex
    ``target_apex`` (m above the landing ground, the planner's fit offset already taken
    off): the mirrored deadbeat for next speeds from :data:`BRAKE_AIM` up in
    :data:`BRAKE_SPEED_STEP` to :data:`BRAKE_KEEP` x ``w`` in turn until its foothold is
    safe. Returns (decision in the mirrored frame, real touchdown angle rad, foot x m,
    landing ground m above ``base``) or None when no target gives a safe foothold."""
    tm, gains, leg = planner.terrain_map, planner.gains, planner.leg
    last = int(BRAKE_KEEP * w / BRAKE_SPEED_STEP)
    for k in range(min(round(BRAKE_AIM / BRAKE_SPEED_STEP), last), last + 1):
        vb = k * BRAKE_SPEED_STEP
        h, landed = 0.0, False
        for _ in range(4):  # the landing height at the foothold it gives: a fixed point
            res = planner.deadbeat(planner.template, y, w, h, target_apex, vb)
            if not math.isfinite(res.predicted_apex):
                break
            fx = x - res.foot_x
            h_new = tm.height(fx) - base if tm is not None else 0.0
            landed = abs(h_new - h) < 1e-6
            if landed:
                break
            h = h_new
        if not landed:
            continue
        if tm is not None and not mq.foothold_ok(
            -fx, res.alpha, base + h, -x, y + base, w, tm.mirrored_edges, tm.mirrored_sides,
            gains.nosing_margin, gains.leg_clearance, float(leg.l0), float(leg.gravity),
        ):  # fmt: skip
            continue
        return res, math.pi - res.alpha, fx, h
    return None


def brake_record(planner, x, y, v, time, base, w, fit_h) -> HopRecord | None:
    """The plan (a :class:`HopRecord`) that brakes a backward drift at ``w`` (m/s) from the
    apex (``time`` s, ``x`` m, ``y`` m above ``base`` m, ``v`` the clipped speed, m/s)
    with the plan's height offset ``fit_h`` (m; :func:`brake_plan`), the thrust's limit
    applied in the mirrored frame; its predicted speed is signed (backwards < 0). None:
    no safe brake."""
    yt = planner.gains.target_apex
    found = brake_plan(planner, x, y, w, base, yt - fit_h)
    if found is None:
        return None
    res, alpha, fx, h = found
    rec = HopRecord(
        apex_time=float(time), apex_x=x, apex_height=y, speed=v, ground=base,
        landing_ground=base + h, target_apex=yt, target_speed=0.0, alpha=alpha,
        energy_input=float(res.energy_input), predicted_apex=float(res.predicted_apex),
        predicted_speed=-float(res.predicted_speed), fitted_apex=math.nan,
        fitted_speed=math.nan, feasible=bool(res.feasible),
        message=f"braking a backward drift of {w:.2f} m/s", predicted_foothold_x=fx,
    )  # fmt: skip
    if planner.limit_to_thrust(rec, mirrored=True):
        rec.feasible = False
    return rec
