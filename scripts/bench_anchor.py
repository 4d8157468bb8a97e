"""Benchmark: closed-loop rollout vs bare mj_step, and rendering vs bare mujoco.Renderer.

Prints steps/s of the closed-loop hop (controller + events + log) against bare
``mj_step`` on the same compiled model in the same run (target >= 75 %), the real-time
factor, and video frames/s (render + H.264 encode) against bare ``Renderer`` frames/s at
the same resolution (target >= 80 %). Usage: ``python scripts/bench_anchor.py [--no-render]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np


def bare_replay_rate(
    model: mujoco.MjModel, log: dict, steps_per_row: int, nstep: int = 1, clock=time.process_time
) -> float:
    """Physics steps/s of bare ``mj_step`` over the closed loop's own states.

    For every log row the logged (qpos, qvel) is restored with the logged drive forces as
    plain motor controls, then ``steps_per_row`` steps run (``nstep`` per ``mj_step``
    call); only the stepping is timed (``clock``: process CPU time by default, which a busy
    machine disturbs less than wall time), so both runs step the same contact situations.
    """
    d = mujoco.MjData(model)
    qpos = np.column_stack([log[c] for c in log if c.startswith("qpos_")])
    qvel = np.column_stack([log[c] for c in log if c.startswith("qvel_")])
    force = np.column_stack([log[c] for c in log if c.startswith("force_")])
    total = 0.0
    n = 0
    calls = max(1, steps_per_row // nstep)
    for q, v, f in zip(qpos, qvel, force, strict=True):
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            continue
        d.qpos[:] = q
        d.qvel[:] = v
        d.ctrl[:] = f
        t0 = clock()
        if nstep == 1:
            for _ in range(calls):
                mujoco.mj_step(model, d)
        else:
            for _ in range(calls):
                mujoco.mj_step(model, d, nstep)
        total += clock() - t0
        n += calls * nstep
    return n / total


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-time", type=float, default=10.0)
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--course",
        default=None,
        help="built-in course name or TOML (default: 50 m flat at 2 m/s; courses run at 1 m/s)",
    )
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    args = ap.parse_args(argv)

    from leg_sim.commands.hop import hop
    from leg_sim.log import read_log
    from leg_sim.sim import RolloutConfig
    from leg_sim.terrain import Course, Flat, load_course

    course = Course([Flat(length=50.0)], name="flat") if args.course is None else None
    speed = 2.0
    if course is None:
        course, speed = load_course(args.course), 1.0
    cfg = RolloutConfig()
    hop(course, speed=speed, max_time=1.0)  # warm-up: numba caches, imports
    closed_rates, bare_rates, batched_rates, wall_rates = [], [], [], []
    rows_k = cfg.control_substeps * cfg.log_every
    for rep in range(args.repeats):  # interleaved, best of n: robust to a busy machine
        with tempfile.TemporaryDirectory() as tmp:
            run = hop(
                course,
                speed=speed,
                max_time=args.sim_time if args.course is None else None,
                log_path=Path(tmp) / "log.csv",
                record_qpos=not args.no_render and rep == 0,
            )
            log = read_log(Path(tmp) / "log.csv")
        if rep == 0:
            res0 = run.result
            frames = getattr(run.result, "frames", None)
        m = run.physics.model.ptr
        closed_rates.append(run.result.steps / run.result.cpu_time)
        wall_rates.append(run.result.steps / run.result.wall_time)
        bare_rates.append(bare_replay_rate(m, log, rows_k, nstep=1))
        batched_rates.append(bare_replay_rate(m, log, rows_k, nstep=rows_k))
    res = res0
    closed, bare, batched = max(closed_rates), max(bare_rates), max(batched_rates)
    rate = 1.0 / (res.timestep * cfg.control_substeps)
    out = {
        "closed_loop_steps_per_s": closed,
        "bare_mj_step_per_s": bare,
        "bare_mj_step_batched_per_s": batched,
        "closed_loop_ratio": closed / bare,
        "closed_loop_ratio_vs_batched": closed / batched,
        "real_time_factor": closed * res.timestep,
        "real_time_factor_wall": max(wall_rates) * res.timestep,
        "repeats": args.repeats,
        "control_rate_hz": rate,
        "physics_rate_hz": 1.0 / res.timestep,
        "status": res.status,
        "course": getattr(course, "name", "flat"),
    }
    print(
        f"closed loop {closed:,.0f} steps/s vs bare mj_step {bare:,.0f} steps/s (one call per "
        f"step): ratio {closed / bare:.2f} (target >= 0.75); vs bare mj_step(nstep={rows_k}) "
        f"{batched:,.0f} steps/s: ratio {closed / batched:.2f}; real-time factor "
        f"{closed * res.timestep:.1f} (CPU time; {max(wall_rates) * res.timestep:.1f} by wall "
        f"clock; best of {args.repeats} interleaved runs); controller "
        f"at {rate:g} Hz, servos and physics at {1.0 / res.timestep:g} Hz"
    )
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
