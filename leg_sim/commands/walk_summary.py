"""What every gait of ``leg-sim walk`` reports: the finished run (:class:`WalkRun`), the
summary keys common to walking and running (:func:`gait_summary`) and a push's answer
(:func:`push_summary_of`); the keys are described in :mod:`leg_sim.commands.walk`.
SI units."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from leg_sim.biped_push import RECOVERY_BAND  # noqa: F401  (the push summary's band, re-exported)

#: The course a walk or run takes without ``--course``.
DEFAULT_COURSE = "flat"


@dataclass
class WalkRun:
    """A finished walk: the rollout result, the controller, the physics, the summary and
    the driver the rollout ran (the controller, or it behind the state estimator)."""

    result: Any
    controller: Any
    physics: Any
    summary: dict
    driver: Any = None


#: What a pushed walk must return to, per VLO (y m, beta rad, speed m/s): within these of
#: its mean over the last :data:`SETTLE_REFERENCE` VLOs before the push.
SETTLE_TOLERANCE = (0.01, 0.05, 0.05)
SETTLE_REFERENCE = 4


def push_summary_of(gait_states: tuple[np.ndarray, np.ndarray], push, band=None) -> dict:
    """The push and the gait's answer to it: ``impulse`` (N s), ``time`` (s),
    ``duration`` (s), ``strides_to_recover`` (of the (times s, states) ``gait_states``
    (rows: height m, angle rad, speed m/s), the count after the push until every later
    one stays within :data:`SETTLE_TOLERANCE` of the mean of the
    :data:`SETTLE_REFERENCE` before it; None: not recovered by the end) and, with a
    ``band`` (the gait's own noise band, per state column, e.g. :data:`RECOVERY_BAND`),
    ``recovery_strides``: the same count with the band as the tolerance (the VLOs after
    the push until every later one, at least three to the end, is back within the
    band of the pre-push mean; None: not by the end). Both count the VLOs after the
    push has ended (:func:`after_push`)."""
    from leg_sim.walk_metrics import strides_to_settle

    times, states = gait_states
    before = states[times <= push.time][-SETTLE_REFERENCE:]
    out = {"impulse": push.impulse, "time": push.time, "duration": push.duration}
    bands = {"strides_to_recover": SETTLE_TOLERANCE}
    if band is not None:
        bands["recovery_strides"] = band
    for key, tolerance in bands.items():
        out[key] = None
        if len(before) == SETTLE_REFERENCE:
            out[key] = strides_to_settle(times, states, after_push(push), before.mean(axis=0),
                                         np.array(tolerance))  # fmt: skip
    return out


def after_push(push) -> float:
    """The time (s) from which a push's recovery counts strides: its end. The reference
    is the gait before its start, so a VLO (or apex) while the push acts is neither: it
    is no stride after the push. (Counted from the start, a push 4 ms before a VLO had one
    stride less than one 2 ms after it, the VLO 4 ms into the push counted as the first.)"""
    return push.time + push.duration


def gait_summary(res, physics, initially: dict[str, bool], start_downs: int) -> dict:
    """The summary keys any gait of the biped reports (see the module doc):
    ``initially`` says which feet were loaded at t = 0, ``start_downs`` how many of the
    first touchdown events are no stride (a foot loaded at the start being sensed)."""
    from leg_sim.biped_model import SIDES
    from leg_sim.drive_energy import cost_of_transport
    from leg_sim.walk_metrics import rms_of_joint, support_fractions

    fractions = support_fractions(res.events, SIDES, 0.0, res.end_time, initially)
    downs = res.of_kind("touchdown")
    feet_x = [e.foot_x for e in downs]
    times, frames = res.frames
    pitch = rms_of_joint(frames, physics.biped_index.qpos["root_pitch"])
    distance = res.end_x - res.start_x
    return {
        "status": res.status,
        "message": res.message,
        "distance": distance,
        "sim_time": res.end_time,
        "real_time_factor": res.end_time / res.wall_time if res.wall_time > 0 else None,
        "strides": max(len(downs) - start_downs, 0),
        "mean_speed": distance / res.end_time if res.end_time > 0 else None,
        "step_length": float(np.mean(np.diff(feet_x))) if len(feet_x) > 2 else None,
        "double_support_fraction": fractions.double_support,
        "flight_fraction": fractions.flight,
        "torso_pitch_rms": pitch,
        "drives": res.drives,
        **cost_of_transport(res.drives, res.robot_mass, res.gravity, distance),
    }
