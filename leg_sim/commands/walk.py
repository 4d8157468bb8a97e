"""``leg-sim walk``: walk the biped over a course with the walking controller (with
``--gait run``, run it with the running controller: :mod:`leg_sim.commands.walk_run`;
with ``--gait run-walk``, ``walk-run`` or ``walk-run-walk``, change gait on command:
:mod:`leg_sim.commands.walk_change`).

This module wires the biped (``leg_sim.biped_physics``) to its controller
(``controllers.walker``); :func:`walk` is the reusable entry point, :func:`summarize`
its JSON summary. The run starts at a VLO of the fitted template's fixed point for the
asked speed (left leg in stance, right leg mid-swing). Summary keys (SI units):
``status``, ``message``, ``distance`` (m), ``sim_time`` (s), ``real_time_factor``,
``strides`` (the walker template's: VLO to VLO, one per touchdown), ``mean_speed``
(m/s), ``step_length`` (m, mean distance between consecutive touchdown feet),
``double_support_fraction`` (stance time with both feet loaded, from the foot forces),
``flight_fraction`` (time with no foot loaded), ``torso_pitch_rms`` (rad, simulator's
pitch), ``vlo_error_rms`` ([m, rad]: measured (y, beta) at each VLO against the fitted
template's prediction from the VLO before), ``vlo`` count, ``energy`` (J, the gait's),
``drives`` (per drive: peak torque, speed and power, electrical energy and mechanical work
beside its ratings; :mod:`leg_sim.drive_energy`), ``cost_of_transport`` (electrical energy
drawn / (m g distance)) and ``mechanical_cost_of_transport`` (positive joint work /
(m g distance)), as ``leg-sim hop`` reports them; with ``--push``, ``push``
(:func:`push_summary`); ``estimator`` (whether the controller saw the state estimator's
torso state, ``--estimator``); with ``--video``, ``video`` (its path) and ``video_frames``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from leg_sim.commands.common import print_json, real
from leg_sim.commands.walk_sensing import biped_rollout
from leg_sim.commands.walk_start import SPEED_RANGE, walking_start
from leg_sim.commands.walk_summary import (
    DEFAULT_COURSE,
    RECOVERY_BAND,
    WalkRun,
    gait_summary,
    push_summary_of,
)
from leg_sim.validation import InputError, check_int, check_real

NAME = "walk"
EXAMPLE = "leg-sim walk --course flat --speed 1.1 --seed 3 --max-time 20 --json"
HELP = (
    "Walk the biped (two jointed legs, free torso pitch) over a course with double "
    "support; exit status 0 when it completes the course or walks until --max-time, 1 when "
    "it falls, 2 on bad input."
)

#: Gaits ``--gait`` accepts: walking, running (:mod:`leg_sim.commands.walk_run`), running
#: then walking from ``--switch-time`` (:mod:`leg_sim.commands.walk_change`), walking then
#: running from ``--switch-time``, and that with the walk again from ``--switch-back-time``.
GAITS = ("walk", "run", "run-walk", "walk-run", "walk-run-walk")
#: The gait changes' schedules: (start, the gaits asked for at the switch times in turn).
CHANGES = {"run-walk": ("run", ("walk",)), "walk-run": ("walk", ("run",)),
           "walk-run-walk": ("walk", ("run", "walk"))}  # fmt: skip
#: The walking touchdown planners of `--planner`.
PLANNERS = ("return-map", "template")
#: ``--speed`` without a value, per gait (m/s).
DEFAULT_SPEED = {"walk": 1.1, "run": 3.0, "run-walk": 2.5, "walk-run": 2.5,
                 "walk-run-walk": 2.5}  # fmt: skip


def walk(
    course=None,
    *,
    speed: float = 1.1,
    seed: int = 0,
    max_time: float | None = None,
    log_path: str | Path | None = None,
    gait_overrides: dict | None = None,
    wrap=None,
    push=None,
    blind: bool = False,
    estimator: bool = False,
    record_estimate: bool = False,
) -> WalkRun:
    """Walk over ``course`` (a ``Course``, a built-in name or a TOML path; None: flat) at
    ``speed`` (m/s, within :data:`SPEED_RANGE`); ``seed`` drives the sensor noise;
    ``max_time`` (s; default: enough for the course, at most 60 s); ``gait_overrides``:
    :class:`~controllers.walker.params.WalkGait` fields to change; ``wrap(controller)``, if
    given, returns the controller the rollout runs instead (e.g. a probe); ``push``: a
    :class:`~leg_sim.biped_push.TorsoPush` on the torso (None: no push); ``blind``: the
    controller gets no course map (the walking controller then walks every step as on
    flat ground); ``estimator``: sense with the encoders, foot forces and torso IMU only
    (``sensing="imu"``) and feed the controller the state estimator's torso state
    (:mod:`controllers.walker.estimator`) instead of the simulator's plus noise
    (``record_estimate`` keeps its history on the result's ``driver``). Every log row's
    state is recorded (the torso pitch rms and a video read it)."""
    from controllers.walker.controller import WalkController
    from leg_sim.biped_physics import biped_scene
    from leg_sim.biped_robot import BipedGeometry
    from leg_sim.terrain import load_course

    speed = check_real("speed", speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1])
    seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
    crs = load_course(DEFAULT_COURSE if course is None else course)
    physics = biped_scene(crs)
    geometry = BipedGeometry.of(physics.model.ptr)
    gait = walking_start(physics, geometry, speed, gait_overrides)
    ctl = WalkController(geometry, gait)
    res, driver = biped_rollout(physics, ctl, crs, geometry, speed=speed, seed=seed,
                                max_time=max_time, log_path=log_path, estimator=estimator,
                                record_estimate=record_estimate, push=push, blind=blind,
                                wrap=wrap)  # fmt: skip
    summary = summarize(res, ctl, physics, gait.energy)
    summary["blind"] = bool(blind)
    summary["estimator"] = bool(estimator)
    summary["planner"] = "template" if ctl.planner.stabiliser is None else "return-map"
    if push is not None:
        summary["push"] = push_summary(ctl, push)
    return WalkRun(res, ctl, physics, summary, driver)


def push_summary(ctl, push) -> dict:
    """The push and the walk's answer to it (:func:`push_summary_of` at the walk's VLOs:
    (y m, beta rad, speed m/s), with ``recovery_strides`` against :data:`RECOVERY_BAND`)."""
    records = ctl.planner.records
    template = ctl.planner.template
    times = np.array([r.time for r in records])
    states = np.array([(r.y, r.beta, template.vlo_speed(r.energy, r.y)) for r in records])
    return push_summary_of((times, states), push, band=RECOVERY_BAND)


def summarize(res, ctl, physics, energy: float) -> dict:
    """The walk's summary (see the module doc)."""
    # The run starts at t = 0 (set_vlo_state resets the state) on the left foot; its
    # first touchdown event is that foot's load being first sensed, no stride.
    summary = gait_summary(res, physics, initially={"left": True}, start_downs=1)
    vlo_y, vlo_beta = ctl.planner.vlo_error_rms()
    raw_y, raw_beta = ctl.planner.vlo_error_rms(fitted=False)
    summary.update(
        vlo_error_rms=[vlo_y, vlo_beta],
        vlo_error_rms_fixed_fit=[raw_y, raw_beta],
        vlo=len(ctl.planner.records),
        energy=energy,
    )
    return summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--course", default=None, metavar="FILE|NAME",
                        help="course TOML file or built-in name (see `leg-sim courses`; "
                        f"default: {DEFAULT_COURSE})")  # fmt: skip
    parser.add_argument("--gait", default="walk",
                        help=f"gait: {', '.join(GAITS)} (run-walk: the run, then the walk "
                        "from the first apex after --switch-time; walk-run: the walk, "
                        "sped up from --switch-time and launched into the run; "
                        "walk-run-walk: that, then the walk from --switch-back-time; see "
                        "controllers.walker.gait_change)"
                        )  # fmt: skip
    parser.add_argument("--speed", type=real, default=None,
                        help=f"walking speed at VLO, m/s, in [{SPEED_RANGE[0]:g}, "
                        f"{SPEED_RANGE[1]:g}] (default {DEFAULT_SPEED['walk']:g}); running "
                        "speed at the apex with --gait run and the gait changes (whose "
                        "walks are at 1.1 m/s)")  # fmt: skip
    parser.add_argument("--switch-time", type=real, default=None, metavar="T",
                        help="with a gait change (run-walk, walk-run, walk-run-walk): "
                        "when the first change is asked for, s (default 4; 2 for "
                        "walk-run, walk-run-walk)")  # fmt: skip
    parser.add_argument("--switch-back-time", type=real, default=None, metavar="T2",
                        help="with --gait walk-run-walk: when the walk is asked for again, "
                        "s, after --switch-time (default: 8 s after it)")  # fmt: skip
    parser.add_argument(
        "--planner",
        default="return-map",
        metavar="NAME",
        help="walking touchdown planner: return-map (an LQR on the biped's "
        "own identified VLO map, where identified: the default walk) or "
        "template (the walker template's two-step deadbeat)",
    )
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    parser.add_argument("--max-time", type=real, default=None, help="simulated time limit, s")
    parser.add_argument("--push", type=real, default=None, metavar="N_S",
                        help="push the torso forward by this impulse, N s (negative: "
                        "backward), over 0.1 s from --push-time")  # fmt: skip
    parser.add_argument("--push-time", type=real, default=None, metavar="T",
                        help="when the push starts, s (needs --push)")  # fmt: skip
    parser.add_argument("--blind", action="store_true",
                        help="hide the course map (the walk takes all ground as flat)")  # fmt: skip
    parser.add_argument("--estimator", action="store_true",
                        help="sense with the encoders, foot forces and torso IMU only and "
                        "feed the controller a state estimator's torso state")  # fmt: skip
    parser.add_argument("--log", default=None, help="CSV log path")
    parser.add_argument("--video", default=None, help="MP4 path (needs OpenGL)")
    parser.add_argument("--fps", type=real, default=30.0, help="video frame rate")
    parser.add_argument("--width", type=int, default=640, help="video width, px")
    parser.add_argument("--height", type=int, default=480, help="video height, px")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _checked_course(spec: str | None):
    from leg_sim.terrain import builtin_courses, load_course

    name = DEFAULT_COURSE if spec is None else spec
    if name not in builtin_courses() and not Path(name).is_file():
        raise InputError(
            f"--course {name!r} is neither a file nor a built-in course "
            f"({', '.join(builtin_courses())})."
        )
    return load_course(name)


def _checked_push(impulse: float | None, start: float | None):
    """The :class:`~leg_sim.biped_push.TorsoPush` of ``--push``/``--push-time`` (None
    without ``--push``); one error sentence for a bad pair."""
    from leg_sim.biped_push import TorsoPush

    if impulse is None:
        if start is not None:
            raise InputError("--push-time needs --push (the impulse, N s).")
        return None
    check_real("--push", impulse, lo=-1000.0, hi=1000.0)
    if start is None:
        raise InputError("--push needs --push-time (when the push starts, s).")
    check_real("--push-time", start, lo=0.0, hi=1e5)
    return TorsoPush(impulse, start)


def _schedule(args: argparse.Namespace) -> tuple[tuple[float, str], ...]:
    """The gait change's schedule of ``--gait`` from ``--switch-time`` and
    ``--switch-back-time`` (checked; one error sentence for a bad one)."""
    start, gaits = CHANGES[args.gait]
    first = args.switch_time
    if first is None:
        first = 4.0 if start == "run" else 2.0
    check_real("--switch-time", first, lo=0.0, hi=1e5, lo_open=True)
    times = [first]
    if len(gaits) == 2:
        back = first + 8.0 if args.switch_back_time is None else args.switch_back_time
        check_real("--switch-back-time", back, lo=0.0, hi=1e5, lo_open=True)
        if back <= first:
            raise InputError("--switch-back-time must come after --switch-time.")
        times.append(back)
    elif args.switch_back_time is not None:
        raise InputError("--switch-back-time works with --gait walk-run-walk only.")
    return tuple(zip(times, gaits, strict=True))


def _change(args: argparse.Namespace, course, speed: float, push):
    """A gait change's rollout (:func:`~leg_sim.commands.walk_change.change_gaits`)."""
    from leg_sim.commands.walk_change import change_gaits

    if push is not None:
        raise InputError(f"--push works with --gait walk or run, not {args.gait}.")
    schedule = _schedule(args)
    start = CHANGES[args.gait][0]
    max_time = args.max_time
    if max_time is None:
        max_time = 20.0 if start == "run" else schedule[-1][0] + 8.0
    return change_gaits(course, run_speed=speed, schedule=schedule, start=start,
                        seed=args.seed, log_path=args.log, blind=args.blind,
                        max_time=max_time, estimator=args.estimator)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from leg_sim.commands.walk_run import RUN_SPEED_RANGE, run_biped

    if args.gait not in GAITS:
        raise InputError(f"--gait must be one of {', '.join(GAITS)}, got {args.gait!r}.")
    check_int("--seed", args.seed, lo=0, hi=2**63 - 1)
    speed = DEFAULT_SPEED[args.gait] if args.speed is None else args.speed
    lo, hi = SPEED_RANGE if args.gait == "walk" else RUN_SPEED_RANGE
    check_real("--speed", speed, lo=lo, hi=hi)
    if args.max_time is not None:
        check_real("--max-time", args.max_time, lo=0.0, hi=1e5, lo_open=True)
    push = _checked_push(args.push, args.push_time)
    if args.planner not in PLANNERS:
        raise InputError(f"--planner must be one of {', '.join(PLANNERS)}, got {args.planner!r}.")
    if args.planner != "return-map" and args.gait != "walk":
        raise InputError("--planner works with --gait walk only.")
    if args.video is not None:
        from leg_sim import render

        render.validate_video(args.width, args.height, args.fps)
        render.check_video_output(args.video)
        render.check_gl_available()
    course = _checked_course(args.course)
    if args.gait in CHANGES:
        out = _change(args, course, speed, push)
    else:
        extra = {}
        if args.gait == "walk":
            extra["gait_overrides"] = {"return_map": args.planner == "return-map"}
        entry = walk if args.gait == "walk" else run_biped
        out = entry(course, speed=speed, seed=args.seed, max_time=args.max_time,
                    log_path=args.log, push=push, blind=args.blind,
                    estimator=args.estimator, **extra)  # fmt: skip
    s = out.summary
    if args.video is not None:
        from leg_sim.commands.walk_video import render_walk

        st = render_walk(out, args.video, fps=args.fps, width=args.width, height=args.height,
                         quiet=bool(args.json))  # fmt: skip
        s["video"] = str(st.path)
        s["video_frames"] = st.frames
    s["course"] = course.name
    s["seed"] = args.seed
    s["gait"] = args.gait
    if args.log:
        s["log"] = str(args.log)
    if args.json:
        print_json(s)
    else:
        print(one_line(s))
    return 0 if s["status"] in ("completed", "timeout") else 1


def one_line(s: dict) -> str:
    """The summary ``s`` as one line of text (a walk's VLO errors, a run's apex errors)."""
    if "apex_error_rms" in s:
        dy, dv = s["apex_error_rms"]
        errors = f"flight {s['flight_fraction']:.2f}, apex error rms {dy:.4f} m, {dv:.4f} m/s"
    else:
        y, beta = s["vlo_error_rms"]
        errors = f"VLO error rms {y:.4f} m, {beta:.4f} rad"
    return (
        f"{s['status']}: {s['distance']:.2f} m in {s['strides']} strides, "
        f"{s['sim_time']:.2f} s simulated ({s['real_time_factor']:.1f}x real time); "
        f"double support {s['double_support_fraction']:.2f}, torso pitch rms "
        f"{s['torso_pitch_rms']:.4f} rad, {errors}. {s['message']}."
        + "".join(f" Wrote {s[k]}." for k in ("log", "video") if s.get(k))
    )
