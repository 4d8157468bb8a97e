"""Benchmark: closed-loop rollout vs bare mj_step, and rendering vs bare mujoco.Renderer.

Prints steps/s of the closed-loop hop (controller + events; and again with the CSV log
written) against bare ``mj_step`` on the same compiled model over the same states in the
same run (target >= 75 %), on flat ground and the two built-in stairs courses, the
real-time factor, and video frames/s (render + H.264 encode) against bare ``Renderer``
frames/s at the same resolution (target >= 80 %).
Usage: ``python scripts/bench_anchor.py [--no-render] [--course NAME]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np


def bare_replay_rate(
    model: mujoco.MjModel,
    log: dict,
    steps_per_row: int,
    nstep: int = 1,
    clock=time.process_time,
    drives: tuple[str, ...] | None = None,
    sensor_period: int = 0,
) -> float:
    """Physics steps/s of bare ``mj_step`` over the closed loop's own states.

    For every log row the logged (qpos, qvel) is restored with the logged forces of
    ``drives`` (actuator names; default the leg's) as plain motor controls, then
    ``steps_per_row`` steps run (``nstep`` per ``mj_step`` call); only the stepping is
    timed (``clock``: process CPU time by default, which a busy machine disturbs less than
    wall time), so both runs step the same contact situations. ``sensor_period`` > 0:
    the sensors are computed on every ``sensor_period``-th step only (``mjDSBL_SENSOR``
    over the others), as the rollout computes them on each control period's last step
    (``leg_sim.rollout_stepper``): the like-for-like physics cost of the loop's steps.
    """
    d = mujoco.MjData(model)
    from leg_sim.drive_model import plain_force_controls
    from leg_sim.log import actuator_columns, position_columns, velocity_columns
    from leg_sim.model_ids import find_id
    from leg_sim.rollout_types import ACTUATORS

    drives = ACTUATORS if drives is None else drives
    qpos = np.column_stack([log[c] for c in position_columns(model)])
    qvel = np.column_stack([log[c] for c in velocity_columns(model)])
    force = np.column_stack([log[c] for c in actuator_columns(model, drives)])
    ids = [find_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in drives]
    where, div = plain_force_controls(model, ids)  # the logged joint forces as controls
    total = 0.0
    n = 0
    calls = max(1, steps_per_row // nstep)
    for q, v, f in zip(qpos, qvel, force, strict=True):
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            continue
        d.qpos[:] = q
        d.qvel[:] = v
        d.ctrl[where] = f / div
        t0 = clock()
        if sensor_period > 0:
            _sensor_skip_steps(model, d, calls, sensor_period)
        elif nstep == 1:
            for _ in range(calls):
                mujoco.mj_step(model, d)
        else:
            for _ in range(calls):
                mujoco.mj_step(model, d, nstep)
        total += clock() - t0
        n += calls * nstep
    return n / total


def _sensor_skip_steps(model: mujoco.MjModel, d: mujoco.MjData, steps: int, k: int) -> None:
    """``steps`` single ``mj_step`` calls, the sensors off on all but every ``k``-th (the
    flags set once per ``k`` steps, as the rollout's stepper sets them)."""
    opt = model.opt
    flags = int(opt.disableflags)
    off = flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    step = mujoco.mj_step
    for _ in range(steps // k):
        opt.disableflags = off
        for _ in range(k - 1):
            step(model, d)
        opt.disableflags = flags
        step(model, d)
    for _ in range(steps % k):
        step(model, d)


def measure(
    course, speed: float, max_time: float | None, repeats: int, record: bool, estimator=False
) -> dict:
    """Closed-loop steps/s (with and without the CSV log) against bare ``mj_step`` over the
    same states, best of ``repeats`` interleaved runs; ``record`` keeps the first run's
    frames (``result["frames"]``) and model for the render benchmark; ``estimator``: the
    controller sees the Kalman filter's state from the IMU and encoders."""
    from leg_sim.commands.hop import hop
    from leg_sim.log import read_log
    from leg_sim.sim import RolloutConfig

    cfg = RolloutConfig()
    hop(course, speed=speed, max_time=1.0, estimator=estimator)  # warm-up: caches, imports
    keys = ("closed", "logged", "bare", "batched", "wall", "bare_skip")
    rates: dict[str, list[float]] = {k: [] for k in keys}
    rows_k = cfg.control_substeps * cfg.log_every
    first = None
    for rep in range(repeats):  # interleaved, best of n: robust to a busy machine
        # The rollout is deterministic, so the unlogged run steps the states the log holds.
        kw = dict(speed=speed, max_time=max_time, estimator=estimator)
        plain = hop(course, record_qpos=record and rep == 0, **kw)
        with tempfile.TemporaryDirectory() as tmp:
            run = hop(course, log_path=Path(tmp) / "log.csv", **kw)
            log = read_log(Path(tmp) / "log.csv")
        if plain.result.steps != run.result.steps:
            raise RuntimeError("logged and unlogged rollouts differ: not deterministic")
        if first is None:
            first = plain
        m = run.physics.model.ptr
        rates["closed"].append(plain.result.steps / plain.result.cpu_time)
        rates["wall"].append(plain.result.steps / plain.result.wall_time)
        rates["logged"].append(run.result.steps / run.result.cpu_time)
        rates["bare"].append(bare_replay_rate(m, log, rows_k, nstep=1))
        rates["batched"].append(bare_replay_rate(m, log, rows_k, nstep=rows_k))
        k = cfg.control_substeps
        rates["bare_skip"].append(bare_replay_rate(m, log, rows_k, sensor_period=k))
    best = {k: max(v) for k, v in rates.items()}
    res = first.result
    closed, bare = best["closed"], best["bare"]
    return {
        "course": getattr(course, "name", "course") + (" (estimator)" if estimator else ""),
        "speed": speed,
        "status": res.status,
        "closed_loop_steps_per_s": closed,
        "closed_loop_logged_steps_per_s": best["logged"],
        "bare_mj_step_per_s": bare,
        "bare_mj_step_batched_per_s": best["batched"],
        "closed_loop_ratio": closed / bare,
        "closed_loop_logged_ratio": best["logged"] / bare,
        # The same ratio per repeat (each closed loop against the bare replay timed right
        # after it): its median and spread show how much the machine moved meanwhile.
        "closed_loop_ratio_per_repeat": [
            c / b for c, b in zip(rates["closed"], rates["bare"], strict=True)
        ],
        "closed_loop_ratio_vs_batched": closed / best["batched"],
        # Against bare steps that skip the sensors as the loop does (like for like).
        "bare_mj_step_sensor_skip_per_s": best["bare_skip"],
        "closed_loop_ratio_vs_sensor_skip": closed / best["bare_skip"],
        "real_time_factor": closed * res.timestep,
        "real_time_factor_wall": best["wall"] * res.timestep,
        "repeats": repeats,
        "control_rate_hz": 1.0 / (res.timestep * cfg.control_substeps),
        "physics_rate_hz": 1.0 / res.timestep,
        "frames": getattr(res, "frames", None),
        "model": first.physics.model.ptr,
    }


def _report(r: dict) -> None:
    per = r["closed_loop_ratio_per_repeat"]
    print(
        f"{r['course']} at {r['speed']:g} m/s ({r['status']}): closed loop "
        f"{r['closed_loop_steps_per_s']:,.0f} steps/s vs bare mj_step "
        f"{r['bare_mj_step_per_s']:,.0f} steps/s (one call per step): ratio "
        f"{r['closed_loop_ratio']:.2f} (target >= 0.80; per repeat {min(per):.2f}-"
        f"{max(per):.2f}, median {float(np.median(per)):.2f}); with the CSV log "
        f"{r['closed_loop_logged_ratio']:.2f}; vs bare mj_step(nstep=50) "
        f"{r['closed_loop_ratio_vs_batched']:.2f}; vs bare steps skipping the sensors as "
        f"the loop does {r['closed_loop_ratio_vs_sensor_skip']:.2f}; real-time factor "
        f"{r['real_time_factor']:.1f} (CPU time; {r['real_time_factor_wall']:.1f} by wall "
        f"clock; best of {r['repeats']} interleaved runs); controller at "
        f"{r['control_rate_hz']:g} Hz, servos and physics at {r['physics_rate_hz']:g} Hz",
        flush=True,
    )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-time", type=float, default=10.0, help="flat run length, s")
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--course",
        default=None,
        help="one built-in course name or TOML (default: 50 m flat at 2 m/s, then the "
        "default and stairs_human courses at 1 m/s)",
    )
    ap.add_argument("--estimator", action="store_true", help="with --course: sense via the KF")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    args = ap.parse_args(argv)

    from leg_sim.terrain import Course, Flat, load_course

    runs = []
    if args.course is None:
        runs.append((Course([Flat(length=50.0)], name="flat"), 2.0, args.sim_time, False))
        runs += [(load_course(name), 1.0, None, False) for name in ("default", "stairs_human")]
        runs += [(load_course(name), 1.0, None, True) for name in ("default", "stairs_human")]
    else:
        runs.append((load_course(args.course), 1.0, None, args.estimator))
    results = []
    for i, (course, speed, max_time, estimator) in enumerate(runs):
        render_frames = i == 0 and not args.no_render
        results.append(measure(course, speed, max_time, args.repeats, render_frames, estimator))
        _report(results[-1])
    first = results[0]
    frames, m = first.pop("frames"), first.pop("model")
    for r in results[1:]:
        r.pop("frames")
        r.pop("model")
    out = dict(first)  # the first run's figures at the top level, as before
    out["courses"] = {r["course"]: r for r in results}
    if not args.no_render:
        from leg_sim import render

        if not render.gl_available():
            print("no OpenGL context: render benchmark skipped")
            return out
        t, q = frames
        idx = render.frame_indices(t, 30.0)[:150]
        with tempfile.TemporaryDirectory() as tmp:
            st = render.render_states(
                m, q[idx], Path(tmp) / "b.mp4", width=args.width, height=args.height
            )
        base = render.bare_renderer_fps(
            m, q[idx[0]], width=args.width, height=args.height, frames=len(idx)
        )
        out.update(
            video_fps=st.frames_per_second,
            bare_renderer_fps=base,
            render_ratio=st.frames_per_second / base,
        )
        print(
            f"video {st.frames_per_second:.1f} frames/s vs bare Renderer {base:.1f} frames/s "
            f"at {args.width}x{args.height}: ratio {st.frames_per_second / base:.2f} "
            f"(target >= 0.80)"
        )
    return out


if __name__ == "__main__":
    main()
