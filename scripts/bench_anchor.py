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


def bare_step_rate(model: mujoco.MjModel, qpos0: np.ndarray, qvel0: np.ndarray, n: int) -> float:
    d = mujoco.MjData(model)
    d.qpos[:] = qpos0
    d.qvel[:] = qvel0
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, d)
    return n / (time.perf_counter() - t0)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-time", type=float, default=10.0)
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    args = ap.parse_args(argv)

    from leg_sim.commands.hop import hop
    from leg_sim.terrain import Course, Flat

    course = Course([Flat(length=50.0)], name="flat")
    with tempfile.TemporaryDirectory() as tmp:
        run = hop(
            course,
            speed=2.0,
            max_time=args.sim_time,
            log_path=Path(tmp) / "log.csv",
            record_qpos=not args.no_render,
        )
    res = run.result
    closed = res.steps / res.wall_time
    m = run.physics.model.ptr
    q0 = run.result.frames[1][0] if not args.no_render else np.zeros(m.nq)
    bare = bare_step_rate(m, q0, np.zeros(m.nv), res.steps)
    out = {
        "closed_loop_steps_per_s": closed,
        "bare_mj_step_per_s": bare,
        "closed_loop_ratio": closed / bare,
        "real_time_factor": res.real_time_factor,
        "control_substeps": 2,
    }
    print(
        f"closed loop {closed:,.0f} steps/s vs bare mj_step {bare:,.0f} steps/s: "
        f"ratio {closed / bare:.2f} (target >= 0.75); real-time factor "
        f"{res.real_time_factor:.1f}"
    )
    if not args.no_render:
        from leg_sim import render

        if not render.gl_available():
            print("no OpenGL context: render benchmark skipped")
            return out
        t, q = run.result.frames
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
