"""``leg-sim walk --gait run-walk``: the biped runs, then walks on command; more
generally it changes gait on a schedule (``controllers.walker.gait_change``).

:func:`change_gaits` is the entry point, its summary the keys of ``leg-sim walk``
(walking's VLO errors over the walking VLOs, running's apex errors over the apexes)
plus ``switches`` (list of [time s, gait]: when each change was made), ``gait_changes``
(the same as a list of {``time`` s, ``from``, ``to``}), ``final_gait`` (the gait in force
at the end), ``schedule`` (the changes asked for), ``start`` (the first gait) and
``estimator`` (whether the controllers saw the state estimator's torso state).
Starting in walk, the run starts at a walking VLO as ``leg-sim walk`` does; starting in
run, in flight at the running apex as ``leg-sim walk --gait run`` does. SI units.

Known limits (measured in :mod:`controllers.walker.gait_change`): the walk after a
run-to-walk change goes on without a fall from 2.5 or 3 m/s asked at 4 s (seeds 0-3)
and from 2.5 m/s at 5 s, but 3 of 4 seeds fall asked at 3 s, and within 6 s of the
switch it is not yet a settled walk (beta +-0.3-0.5 rad). Walk to run (asked at 2 s, to
2.5 or 3 m/s, seeds 0-3) launches at about 3.15 s and runs to the end (12 s), and walk,
run from 2 s, walk from 8 or 10 s walks on to the end (6 s after it; 8 of 8).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from leg_sim.commands.walk_summary import DEFAULT_COURSE, WalkRun, gait_summary
from leg_sim.validation import InputError, check_int, check_real

#: The default schedule (time s, gait): from the start's run, walk from 4 s.
DEFAULT_SCHEDULE = ((4.0, "walk"),)


def change_gaits(
    course=None,
    *,
    walk_speed: float = 1.1,
    run_speed: float = 3.0,
    schedule: tuple[tuple[float, str], ...] = DEFAULT_SCHEDULE,
    start: str = "run",
    seed: int = 0,
    max_time: float = 18.0,
    log_path: str | Path | None = None,
    run_overrides: dict | None = None,
    blind: bool = False,
    estimator: bool = False,
    record_estimate: bool = False,
) -> WalkRun:
    """Start in ``start`` (``"walk"`` or ``"run"``) and change gait per ``schedule``
    ((time s, gait) pairs), walking at ``walk_speed`` (m/s, in
    :data:`leg_sim.commands.walk.SPEED_RANGE`) and running toward ``run_speed`` (m/s, in
    :data:`leg_sim.commands.walk_run.RUN_SPEED_RANGE`), for ``max_time`` (s) over
    ``course`` (as ``leg-sim walk``; ``blind``: no course map for the controllers;
    ``estimator``: the controllers behind the state estimator, ``record_estimate``
    keeping its history, as :func:`leg_sim.commands.walk.walk`; ``run_overrides``:
    :class:`~controllers.walker.run_params.RunGait` fields of the base run gait, whose
    apex and swing at a speed blend from them as
    :func:`~controllers.walker.run_params.run_gait_for_speed` says)."""
    from controllers.walker.gait_change import GaitChangeController
    from controllers.walker.run_params import RunGait
    from leg_sim.biped_physics import biped_scene
    from leg_sim.biped_robot import BipedGeometry
    from leg_sim.commands.walk_run import RUN_SPEED_RANGE, apex_errors, flight_start
    from leg_sim.commands.walk_sensing import biped_rollout
    from leg_sim.commands.walk_start import SPEED_RANGE, walking_start
    from leg_sim.terrain import load_course

    walk_speed = check_real("walk_speed", walk_speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1])
    run_speed = check_real("run_speed", run_speed, lo=RUN_SPEED_RANGE[0], hi=RUN_SPEED_RANGE[1])
    seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
    max_time = check_real("max_time", max_time, lo=0.0, hi=1e5, lo_open=True)
    if not schedule:
        raise InputError("schedule must name at least one gait change.")
    crs = load_course(DEFAULT_COURSE if course is None else course)
    physics = biped_scene(crs)
    geometry = BipedGeometry.of(physics.model.ptr)
    walk_gait = walking_start(physics, geometry, walk_speed)
    run_gait = replace(RunGait(), run_speed=run_speed, **(run_overrides or {}))
    ctl = GaitChangeController(geometry, walk_gait, run_gait, schedule, start=start)
    if start == "run":
        flight_start(physics, geometry, ctl.gaits["run"], ctl.alpha)
    res, driver = biped_rollout(physics, ctl, crs, geometry, speed=run_speed, seed=seed,
                                max_time=max_time, log_path=log_path, estimator=estimator,
                                record_estimate=record_estimate, push=None,
                                blind=blind)  # fmt: skip
    walking = start == "walk"
    summary = gait_summary(res, physics, initially={"left": walking}, start_downs=int(walking))
    summary["blind"] = bool(blind)
    summary["estimator"] = bool(estimator)
    errors, prediction = apex_errors(ctl, ctl.gaits["run"])
    summary.update(
        vlo_error_rms=list(ctl.planner.vlo_error_rms()),
        vlo=len(ctl.planner.records),
        energy=walk_gait.energy,
        apexes=len(ctl.apexes),
        apex_error_rms=errors,
        apex_prediction_rms=prediction,
        target_speed=run_speed,
        schedule=[list(c) for c in schedule],
        start=start,
        switches=[list(c) for c in ctl.switches],
        gait_changes=gait_changes(start, ctl.switches),
        final_gait=ctl.switches[-1][1] if ctl.switches else start,
    )
    return WalkRun(res, ctl, physics, summary, driver)


def gait_changes(start: str, switches) -> list[dict]:
    """The changes made, from ``start`` through ``switches`` ((time s, gait) pairs), as
    {``time``, ``from``, ``to``} dicts."""
    out, gait = [], start
    for time, to in switches:
        out.append({"time": float(time), "from": gait, "to": to})
        gait = to
    return out


def phase_fractions(result, start: float, end: float) -> tuple[float, float]:
    """(flight: the fraction of the time with no foot loaded, double support: the
    fraction of the loaded time with both) between ``start`` and ``end`` (s) of a
    rollout's ``result``, from its feet's touchdown and liftoff events, on a 1 ms grid
    (:func:`leg_sim.walk_metrics.support_fractions` over that window; a foot counts as
    loaded from its first touchdown event)."""
    from leg_sim.biped_model import SIDES
    from leg_sim.walk_metrics import support_fractions

    fractions = support_fractions(result.events, SIDES, start, end, {}, resolution=1e-3)
    return fractions.flight, fractions.double_support
