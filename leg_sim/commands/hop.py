"""``leg-sim hop``: hop the jointed leg over a course with the phase I-III controller.

This module is where the simulation (``leg_sim``) and the controller (``controllers``)
are wired together; :func:`hop` is the reusable entry point (the demo and the
scripts call it); :func:`leg_sim.commands.hop_summary.summarize` turns a finished rollout
into the JSON summary.
The summary's keys and units, and the CSV log's columns: ``docs/log_format.md``.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from leg_sim.commands.common import print_json, progress_bar, real
from leg_sim.commands.hop_summary import summarize
from leg_sim.commands.hop_video import render_run  # noqa: F401  (the demo uses it from here)
from leg_sim.commands.rollout_setup import sensor_noise
from leg_sim.validation import InputError, check_int, check_real

NAME = "hop"
EXAMPLE = "leg-sim hop --course stairs_human --speed 1.0 --seed 3 --log hop.csv --json"
HELP = (
    "Hop the compliant jointed leg over a course (stairs, rough ground) and report the run; "
    "exit status 0 when it completes the course, 1 when it falls/stops, 2 on bad input."
)

#: Default course (a built-in name understood by leg_sim.physics.build_scene).
DEFAULT_COURSE = "default"

#: Target apex height (m above the ground) when the course is known: the stairs planner
#: raises it before a climb where it needs to.
DEFAULT_APEX = 1.1
#: Target apex height (m) when blind. Unable to see a rise, the leg's only defence is foot
#: clearance: the straight 1 m leg's foot is apex - 1 m above the take-off ground at the
#: top of the flight, so 1.2 m clears an unseen 10 cm rise with 10 cm to spare. At 1.1 m an
#: unseen 10 cm rise stops the leg at 1 m/s (every one of seeds 0-5; at 2 m/s one of them;
#: tests/test_blind_steps.py).
BLIND_APEX = 1.2


def default_apex(blind: bool) -> float:
    """The target apex height (m) a hop uses when none is given: :data:`BLIND_APEX` when
    ``blind``, else :data:`DEFAULT_APEX`."""
    return BLIND_APEX if blind else DEFAULT_APEX


@dataclass
class HopRun:
    """A finished hop: the rollout result, the controller (its hop records), the summary,
    and ``driver``: the controller the rollout ran (the same, or its wrappers: estimator,
    measured map, ``wrap``)."""

    result: Any
    controller: Any
    physics: Any
    course: Any
    summary: dict
    driver: Any = None


def _load_course(course):
    if course is not None and hasattr(course, "height") and hasattr(course, "add_to"):
        return course  # already a course object
    from leg_sim.terrain import load_course

    return load_course(DEFAULT_COURSE if course is None else course)


def hop(
    course=None,
    *,
    speed: float = 1.0,
    apex: float | None = None,
    seed: int = 0,
    blind: bool = False,
    max_time: float | None = None,
    log_path: str | Path | None = None,
    record_qpos: bool = False,
    progress=None,
    gains=None,
    fault=None,
    config_overrides: dict | None = None,
    leg_edit=None,
    estimator: bool = False,
    map_error: float = 0.0,
    wrap=None,
) -> HopRun:
    """Hop over ``course`` (a ``Course``, a built-in name or a TOML path; None = default).

    ``speed`` (m/s) and ``apex`` (m above the ground; None: :func:`default_apex`, 1.1 m,
    or 1.2 m when blind) are the targets of every apex and the initial state; ``seed``
    drives the sensor noise; ``blind`` hides the course height map from the controller;
    ``max_time`` (s, default: enough for the course at the target speed). ``leg_edit``: a
    hashable callable that edits the leg's MJCF before it is compiled (another leg design;
    the controller gets that leg's parameters and a calibration made for it).
    ``estimator``: sense with the torso IMU and encoders only
    (``sensing="imu"``) and feed the controller a Kalman filter's body state
    (docs/sensing.md) instead of the true state plus noise; ``map_error`` (m): sd of the
    seeded error of each mapped nosing in x and z (a known course's map is measured, not
    exact; :mod:`leg_sim.commands.measured_map`); ``wrap(controller, physics)``, if
    given, returns the controller the rollout runs instead (e.g. a probe that records the
    estimate against the simulator's state). Returns a :class:`HopRun`.
    """
    from controllers.hopper.phases import PhaseGains
    from leg_sim.physics import build_scene, leg_params
    from leg_sim.sim import RolloutConfig, rollout

    speed = check_real("speed", speed, lo=0.0, hi=5.0)
    apex = default_apex(blind) if apex is None else check_real("apex", apex, lo=1.0, hi=1.6)
    seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
    crs = _load_course(course)
    physics = _scene(crs, build_scene, leg_edit)
    max_time = _max_time(crs, speed, max_time)
    x0 = _course_start(crs)
    physics.set_apex_state(x=x0, apex_height=apex, speed=speed, leg_angle=math.pi / 2)
    leg = leg_params(physics)
    if gains is None:
        gains = PhaseGains(target_apex=apex, target_speed=speed)
    seen, edges = _course_map(crs, blind, map_error, seed)
    surveyed = map_error if seen is not None and seen.dx.size else 0.0  # nosings moved
    ctl = phase_controller(physics, leg, gains, edges, leg_edit, map_sd=surveyed)
    launch = (x0, float(crs.height(x0)) + apex, speed, 0.0)  # what set_apex_state set
    driver = _driver(ctl, leg, launch, float(crs.height(x0)), estimator, seen, surveyed)
    cfg_kw = dict(max_time=max_time, seed=seed, **sensor_noise())
    cfg_kw.update({"sensing": "imu"} if estimator else {})
    cfg_kw.update(config_overrides or {})
    cfg = RolloutConfig(**cfg_kw)
    driver = wrap(driver, physics) if wrap is not None else driver
    res = rollout(
        physics,
        driver,
        crs,
        config=cfg,
        known_course=not blind,
        log_path=log_path,
        record_qpos=record_qpos,
        progress=progress,
        fault=fault,
    )
    summary = summarize(res, ctl, crs, target_apex=apex, target_speed=speed)
    summary["course"] = getattr(crs, "name", str(course))
    summary["blind"] = bool(blind)
    summary["seed"] = seed
    summary["estimator"] = bool(estimator)
    summary["map_error"] = map_error
    return HopRun(res, ctl, physics, crs, summary, driver)


def _max_time(course, speed: float, max_time: float | None) -> float:
    """``max_time`` (s) checked, or by default enough for ``course`` at ``speed`` (m/s)."""
    if max_time is None:
        end = _course_end(course)
        length = (end if end is not None else 10.0) - _course_start(course)
        max_time = 10.0 + 2.0 * length / max(speed, 0.3)
    return check_real("max_time", max_time, lo=0.0, hi=1e5, lo_open=True)


def phase_controller(physics, leg, gains, edges, leg_edit=None, map_sd: float = 0.0):
    """The phase controller for the compiled leg ``physics`` (its ``LegParams`` ``leg``, its
    shank for the stairs plans, a calibration made for the design ``leg_edit``; the map's
    stated nosing sd ``map_sd``, m)."""
    from controllers.hopper.phases import PhaseController
    from leg_sim.commands.calibrate import calibration_for
    from leg_sim.leg_params import shank_radius

    return PhaseController(
        leg,
        gains,
        edges=edges,
        calibration=calibration_for(leg, leg_edit),
        shank_radius=shank_radius(physics),
        map_sd=map_sd,
    )


def _scene(course, build_scene, leg_edit=None):
    """Compile the scene; any object with ``height``/``add_to`` works as a course."""
    try:
        from leg_sim.terrain import Course
    except ImportError:  # pragma: no cover - terrain module not installed
        Course = None
    if Course is not None and isinstance(course, Course):
        return build_scene(course, edit=leg_edit)
    from leg_sim.physics import LegPhysics, scene_mjcf

    physics = LegPhysics.from_mjcf_model(scene_mjcf(course, leg_edit))
    physics.course = course
    if hasattr(course, "write_hfields"):
        course.write_hfields(physics)
    return physics


def _course_start(course) -> float:
    for attr in ("start_x", "x0", "start"):
        v = getattr(course, attr, None)
        if isinstance(v, (int, float)):
            return float(v)
    return 0.0


def _course_end(course) -> float | None:
    from leg_sim.ground import course_end as end

    return end(course)


def _driver(ctl, leg, launch, start_ground: float, estimator: bool, seen, surveyed: float):
    """The controller the rollout runs: ``ctl``, behind the state estimator (launched
    from ``launch``: hip x, z, vx, vz; ``surveyed``: the sd, m, of the measured map's
    nosings, 0 when they are exact) when ``estimator``, behind the measured map ``seen``
    when there is one."""
    driver = ctl
    if estimator:
        from controllers.hopper.estimating import EstimatingController
        from controllers.hopper.estimator import EstimatorTuning

        tuning = EstimatorTuning(map_sd=max(surveyed, EstimatorTuning.map_sd))
        driver = EstimatingController(ctl, leg, launch, start_ground=start_ground, tuning=tuning)
    if seen is not None:
        from leg_sim.commands.measured_map import MapSeen

        driver = MapSeen(driver, seen.height)
    return driver


def _course_map(course, blind: bool, map_error: float, seed: int):
    """(the measured map or None, the nosing x the controller gets or None): blind, no
    map; with ``map_error`` > 0 (m), the nosings off by that sd (seeded)."""
    from leg_sim.commands.measured_map import measured_map

    map_error = check_real("map_error", map_error, lo=0.0, hi=0.05)
    if blind:
        return None, None
    if map_error == 0.0:
        return None, _edges(course)
    f = getattr(course, "nosings", None)
    nosings = np.zeros((0, 2)) if f is None else np.asarray(f(), dtype=float).reshape(-1, 2)
    seen = measured_map(nosings, course.height, map_error, seed)
    return seen, seen.edges


def _edges(course):
    f = getattr(course, "nosings", None)
    if f is None:
        return None
    e = f()
    e = np.asarray(e, dtype=float)
    if e.ndim == 2:  # (x, z) pairs
        e = e[:, 0]
    return e


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default=None, metavar="FILE|NAME",
                        help="course TOML file or built-in name (see `leg-sim courses`; "
                        f"default: {DEFAULT_COURSE})")  # fmt: skip
    parser.add_argument("--speed", type=real, default=1.0, help="target apex speed, m/s")
    parser.add_argument("--apex", type=real, default=None,
                        help=f"target apex height, m (default {DEFAULT_APEX}; "
                        f"{BLIND_APEX} with --blind)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    parser.add_argument("--blind", action="store_true", help="hide the course map")
    parser.add_argument("--estimator", action="store_true",
                        help="sense with the torso IMU and encoders; the controller sees a "
                        "Kalman filter's body state (docs/sensing.md)")  # fmt: skip
    parser.add_argument("--map-error", type=real, default=0.0, metavar="SD",
                        help="sd (m) of each mapped nosing's x and z error")  # fmt: skip
    parser.add_argument("--max-time", type=real, default=None, help="simulated time limit, s")
    parser.add_argument("--log", default=None, help="CSV log path")
    parser.add_argument("--video", default=None, help="MP4 path (needs OpenGL)")
    parser.add_argument("--fps", type=real, default=30.0, help="video frame rate")
    parser.add_argument("--width", type=int, default=640, help="video width, px")
    parser.add_argument("--height", type=int, default=480, help="video height, px")
    parser.add_argument(
        "--overlay",
        default="none",
        help="video overlays: a comma list of phase,speed,apex,foothold,force, or all/none",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def leg_limits(apex: float):
    """The leg's :class:`~leg_sim.course_limits.LegLimits` under the stairs plan at target
    apex ``apex`` (m): the apex it can count on for a climb is the target plus the
    planner's energy reserve and its highest apex option up (0.4 m; the estimate the
    course_limits docstring checks against runs), its flattest touchdown the planner's."""
    from controllers.stairs.params import APPROACH_RESERVE, STAIR_ALPHA_MIN, STAIR_APEX_UP
    from leg_sim.course_limits import LegLimits
    from leg_sim.physics import leg_params, load_robot

    highest = apex + APPROACH_RESERVE + max(STAIR_APEX_UP)
    return LegLimits.of(
        leg_params(load_robot()), highest_apex=highest, flattest_touchdown=STAIR_ALPHA_MIN
    )


def checked_course(spec: str | None, apex: float = DEFAULT_APEX, flag: str = "--course"):
    """The course of a ``--course`` value (a TOML file or a built-in name; None = the
    default), with one warning line on stderr per thing it asks beyond the leg hopping at
    target apex ``apex`` (m; :mod:`leg_sim.course_limits`); an unknown course is an
    InputError naming ``flag``. Returns (course, warnings)."""
    from leg_sim.course_limits import course_warnings
    from leg_sim.terrain import builtin_courses, load_course

    name = DEFAULT_COURSE if spec is None else spec
    if name not in builtin_courses() and not Path(name).is_file():
        raise InputError(
            f"{flag} {name!r} is neither a file nor a built-in course "
            f"({', '.join(builtin_courses())})."
        )
    course = load_course(name)
    warnings = course_warnings(course, leg_limits(apex))
    for w in warnings:
        print(f"leg-sim: warning: course {course.name!r} {w}", file=sys.stderr)
    return course, warnings


def run(args: argparse.Namespace) -> int:
    check_int("--seed", args.seed, lo=0, hi=2**63 - 1)
    check_real("--speed", args.speed, lo=0.0, hi=5.0)
    if args.apex is None:
        args.apex = default_apex(args.blind)
    check_real("--apex", args.apex, lo=1.0, hi=1.6)
    check_real("--map-error", args.map_error, lo=0.0, hi=0.05)
    if args.max_time is not None:
        check_real("--max-time", args.max_time, lo=0.0, hi=1e5, lo_open=True)
    if args.video is not None:
        from leg_sim import render
        from leg_sim.render_overlay import parse_overlay

        render.validate_video(args.width, args.height, args.fps)
        overlay = parse_overlay(args.overlay)
        render.check_video_output(args.video)
        render.check_gl_available()
    quiet = bool(args.json)
    show = not quiet and sys.stderr.isatty()
    mt = args.max_time if args.max_time is not None else 60.0
    course, warnings = checked_course(args.course, args.apex)
    update, close = progress_bar(show, mt, "hop")
    try:
        out = hop(
            course,
            speed=args.speed,
            apex=args.apex,
            seed=args.seed,
            blind=args.blind,
            max_time=args.max_time,
            log_path=args.log,
            record_qpos=args.video is not None,
            progress=update,
            estimator=args.estimator,
            map_error=args.map_error,
        )
    finally:
        close()
    s = out.summary
    s["course_warnings"] = warnings
    if args.video is not None:
        st = render_run(
            out,
            args.video,
            fps=args.fps,
            width=args.width,
            height=args.height,
            quiet=quiet,
            overlay=overlay,
        )
        s["video"] = str(st.path)
        s["video_frames"] = st.frames
    if args.json:
        print_json(s)
    else:
        print(
            f"{s['status']}: {s['distance']:.2f} m in {s['hops']} hops, "
            f"{s['sim_time']:.2f} s simulated ({s['real_time_factor']:.1f}x real time); "
            f"apex error rms {_fmt(s['apex_error_rms'])} m, touchdown angle error max "
            f"{_fmt(s['touchdown_angle_error_max_deg'])} deg; max step climbed "
            f"{s['max_step_climbed']:.3f} m. {s['message']}."
            + "".join(f" Wrote {s[k]}." for k in ("log", "video") if s.get(k))
        )
    return 0 if s["status"] == "completed" else 1


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.4f}"
