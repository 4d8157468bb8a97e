"""``leg-sim walk --gait run``: the biped runs (flight and single stance) with the
running controller (``controllers.walker.running``).

:func:`run_biped` is the reusable entry point, :func:`summarize_run` its summary: the
keys of ``leg-sim walk`` (:func:`leg_sim.commands.walk.summarize`; ``strides`` counts
touchdowns, one per step as there, and ``vlo_error_rms`` is NaN: running has no
walking VLO) plus the apexes' measures: ``apexes`` (count), ``apex_error_rms``
([m, m/s]: measured apex height and speed against the targets, after the first
:data:`SETTLE_APEXES`), ``apex_prediction_rms`` (m: measured apex height against the
template's prediction from the apex before), ``target_apex_height`` (m) and
``target_speed`` (m/s); with a push, the ``push`` block of ``leg-sim walk`` plus
``recovery_strides`` (:func:`run_recovery_strides`: apexes until the run is back within
:data:`RUN_SETTLE_TOLERANCE` of its apexes before the push; None: not recovered). The
run starts in flight at the target apex, the left leg held at the template's touchdown
angle, the right leg just lifted off behind. SI units.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from leg_sim.commands.walk_sensing import biped_rollout
from leg_sim.commands.walk_summary import (
    DEFAULT_COURSE,
    WalkRun,
    after_push,
    gait_summary,
    push_summary_of,
)
from leg_sim.validation import check_int, check_real

#: Running speeds (m/s) the running controller is asked for.
RUN_SPEED_RANGE = (2.5, 3.5)
#: Apexes left out of the apex error (the start's settling).
SETTLE_APEXES = 4
#: What a pushed run must return to, per apex (height m, speed m/s): within these of its
#: mean over the last :data:`RUN_SETTLE_REFERENCE` apexes before the push (about 2.5
#: times the unpushed run's apex error rms at 3 m/s, 7.7 mm and 0.035 m/s).
RUN_SETTLE_TOLERANCE = (0.02, 0.1)
RUN_SETTLE_REFERENCE = 4


def run_biped(
    course=None,
    *,
    speed: float = 3.0,
    seed: int = 0,
    max_time: float | None = None,
    log_path: str | Path | None = None,
    gait_overrides: dict | None = None,
    push=None,
    blind: bool = False,
    estimator: bool = False,
    record_estimate: bool = False,
) -> WalkRun:
    """Run over ``course`` (as :func:`leg_sim.commands.walk.walk`) at ``speed`` (m/s at
    the apex, within :data:`RUN_SPEED_RANGE`); ``gait_overrides``:
    :class:`~controllers.walker.run_params.RunGait` fields to change; ``push``: a
    :class:`~leg_sim.biped_push.TorsoPush` (None: no push); ``estimator``,
    ``record_estimate``: the controller behind the state estimator, as there."""
    from controllers.walker.run_params import RunGait, run_gait_for_speed
    from controllers.walker.running import RunController
    from leg_sim.biped_physics import biped_scene
    from leg_sim.biped_robot import BipedGeometry
    from leg_sim.terrain import load_course

    speed = check_real("speed", speed, lo=RUN_SPEED_RANGE[0], hi=RUN_SPEED_RANGE[1])
    seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
    crs = load_course(DEFAULT_COURSE if course is None else course)
    physics = biped_scene(crs)
    geometry = BipedGeometry.of(physics.model.ptr)
    gait = replace(run_gait_for_speed(RunGait(), speed), **(gait_overrides or {}))
    ctl = RunController(geometry, gait)
    flight_start(physics, geometry, gait, ctl.alpha)
    res, driver = biped_rollout(
        physics,
        ctl,
        crs,
        geometry,
        speed=speed,
        seed=seed,
        max_time=max_time,
        log_path=log_path,
        estimator=estimator,
        record_estimate=record_estimate,
        push=push,
        blind=blind,
    )
    summary = summarize_run(res, ctl, physics)
    summary["blind"] = bool(blind)
    summary["estimator"] = bool(estimator)
    if push is not None:
        summary["push"] = push_summary_of(apex_states(ctl), push)
        summary["push"]["recovery_strides"] = run_recovery_strides(ctl, push)
    return WalkRun(res, ctl, physics, summary, driver)


def flight_start(physics, geometry, gait, alpha: float) -> None:
    """Put ``physics`` in flight at ``gait``'s apex (its height and speed): the left leg
    straight at the touchdown angle ``alpha`` (rad), the right leg straight behind, mirrored
    (just lifted off)."""
    from controllers.walker.kinematics import hip_for_leg_angle

    ahead = hip_for_leg_angle(geometry, alpha, 0.0, 0.0)
    behind = hip_for_leg_angle(geometry, math.pi - alpha, 0.0, 0.0)
    physics.set_flight_state(x=0.0, height=gait.apex_height, speed=gait.run_speed,
                             hips=(ahead, behind))  # fmt: skip


def apex_states(ctl) -> tuple[np.ndarray, np.ndarray]:
    """(times s, states) of the run's apexes: rows (height m, 0, speed m/s), the columns
    a pushed walk's settling compares (its beta is a walking VLO's; an apex has none)."""
    times = np.array([a.time for a in ctl.apexes])
    states = np.array([(a.height, 0.0, a.speed) for a in ctl.apexes]).reshape(-1, 3)
    return times, states


def run_recovery_strides(ctl, push) -> int | None:
    """How many strides (apexes, one a step) a pushed run took to recover: the count of
    apexes after the push (:func:`~leg_sim.commands.walk_summary.after_push`: its end)
    before the first one from which every later apex has its height and speed within
    :data:`RUN_SETTLE_TOLERANCE` of their mean over the :data:`RUN_SETTLE_REFERENCE`
    apexes before the push (at least three such apexes end the run; None: not
    recovered, or too few apexes before the push)."""
    from leg_sim.walk_metrics import strides_to_settle

    times = np.array([a.time for a in ctl.apexes])
    states = np.array([(a.height, a.speed) for a in ctl.apexes]).reshape(-1, 2)
    before = states[times <= push.time][-RUN_SETTLE_REFERENCE:]
    if len(before) < RUN_SETTLE_REFERENCE:
        return None
    return strides_to_settle(times, states, after_push(push), before.mean(axis=0),
                             np.array(RUN_SETTLE_TOLERANCE))  # fmt: skip


def apex_errors(ctl, gait=None) -> tuple[list[float], float]:
    """([height m, speed m/s] rms of the measured apexes against the targets of ``gait``
    (default the controller's), after the first :data:`SETTLE_APEXES`; the rms (m) of
    each apex height against the template's prediction from the apex before)."""
    g = ctl.gait if gait is None else gait
    later = ctl.apexes[SETTLE_APEXES:]
    if not later:
        return [math.nan, math.nan], math.nan
    dy = np.array([a.height - g.apex_height for a in later])
    dv = np.array([a.speed - g.run_speed for a in later])
    pairs = zip(ctl.apexes[:-1], ctl.apexes[1:], strict=True)
    miss = np.array([b.height - a.predicted for a, b in pairs if math.isfinite(a.predicted)])
    rms = float(np.sqrt(np.mean(miss * miss))) if miss.size else math.nan
    return [float(np.sqrt(np.mean(dy * dy))), float(np.sqrt(np.mean(dv * dv)))], rms


def summarize_run(res, ctl, physics) -> dict:
    """The run's summary (see the module doc)."""
    summary = gait_summary(res, physics, initially={}, start_downs=0)
    errors, prediction = apex_errors(ctl)
    summary.update(
        vlo_error_rms=[math.nan, math.nan],
        vlo_error_rms_fixed_fit=[math.nan, math.nan],
        vlo=0,
        energy=ctl.target_energy,
        apexes=len(ctl.apexes),
        apex_error_rms=errors,
        apex_prediction_rms=prediction,
        target_apex_height=ctl.gait.apex_height,
        target_speed=ctl.gait.run_speed,
    )
    return summary
