"""Benchmark: the biped's closed-loop walk against bare ``mj_step`` on the same model.

Prints physics steps/s of the closed-loop walk (walking controller, drives, events,
recorded frames; CPU time of the loop) against bare ``mj_step`` replaying the walk's own
logged states (each log row's qpos and qvel restored, its drive forces as plain motor
controls, then the steps to the next row, one ``mj_step`` per physics step; only the
stepping timed), in the same run, best of interleaved repeats (the issue's target: a
ratio of 0.75 or more). Usage: ``python scripts/bench_biped.py [--time 10] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import mujoco  # noqa: E402
from bench_anchor import bare_replay_rate  # noqa: E402

from leg_sim.biped_robot import DRIVES  # noqa: E402
from leg_sim.commands.walk import walk  # noqa: E402
from leg_sim.log import read_log  # noqa: E402
from leg_sim.sim import RolloutConfig  # noqa: E402


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time", type=float, default=10.0, help="simulated s per walk")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    cfg = RolloutConfig()
    rows_k = cfg.control_substeps * cfg.log_every
    walk(None, max_time=1.0)  # warm-up
    closed, bare, bare_skip = [], [], []
    for _ in range(args.repeats):
        plain = walk(None, max_time=args.time)
        with tempfile.TemporaryDirectory() as tmp:
            logged = walk(None, max_time=args.time, log_path=Path(tmp) / "log.csv")
            log = read_log(Path(tmp) / "log.csv")
        if plain.result.steps != logged.result.steps:
            raise RuntimeError("logged and unlogged walks differ: not deterministic")
        closed.append(plain.result.steps / plain.result.cpu_time)
        m = plain.physics.model.ptr
        bare.append(bare_replay_rate(m, log, rows_k, drives=DRIVES))
        k = cfg.control_substeps  # the loop computes the sensors on a period's last step
        bare_skip.append(bare_replay_rate(m, log, rows_k, drives=DRIVES, sensor_period=k))
    res = {
        "closed_loop_steps_per_s": max(closed),
        "bare_mj_step_per_s": max(bare),
        "closed_loop_ratio": max(closed) / max(bare),
        "closed_loop_ratio_per_repeat": [c / b for c, b in zip(closed, bare, strict=True)],
        "bare_mj_step_sensor_skip_per_s": max(bare_skip),
        "closed_loop_ratio_vs_sensor_skip": max(closed) / max(bare_skip),
        "real_time_factor": max(closed) * plain.result.timestep,
    }
    res.update(render_ratio(plain))
    per = res["closed_loop_ratio_per_repeat"]
    print(
        f"biped walk, flat, {args.time:g} s: closed loop {res['closed_loop_steps_per_s']:,.0f} "
        f"steps/s vs bare mj_step {res['bare_mj_step_per_s']:,.0f} steps/s: ratio "
        f"{res['closed_loop_ratio']:.2f} (target >= 0.75; per repeat {min(per):.2f}-"
        f"{max(per):.2f}); vs bare steps skipping the sensors as the loop does "
        f"{res['closed_loop_ratio_vs_sensor_skip']:.2f}; real-time factor "
        f"{res['real_time_factor']:.1f}"
    )
    if "video_fps" in res:
        print(
            f"biped video {res['video_fps']:.1f} frames/s vs bare Renderer "
            f"{res['bare_renderer_fps']:.1f} frames/s at 640x480: ratio "
            f"{res['render_ratio']:.2f} (target >= 0.80)"
        )
    return res


def render_ratio(run, frames: int = 150, width: int = 640, height: int = 480) -> dict:
    """Frames/s of the biped's video through the whole pipeline (``leg-sim walk
    --video``'s renderer: torso-tracking side camera, H.264) against one bare
    ``mujoco.Renderer`` at one state, same run; empty where no OpenGL context exists."""

    from leg_sim import render
    from leg_sim.render_frame import CameraSpec

    if not render.gl_available():
        print("no OpenGL context: biped render benchmark skipped")
        return {}
    model = run.physics.model.ptr
    torso = mujoco.mj_id2name(
        model, mujoco.mjtObj.mjOBJ_BODY, run.physics.biped_index.body["torso"]
    )
    t, q = run.result.frames
    idx = render.frame_indices(t, 30.0)[:frames]
    with tempfile.TemporaryDirectory() as tmp:
        st = render.render_states(model, q[idx], Path(tmp) / "b.mp4", width=width,
                                  height=height, times=t[idx],
                                  camera=CameraSpec(track_body=torso))  # fmt: skip
    base = render.bare_renderer_fps(model, q[idx[0]], width=width, height=height,
                                    frames=len(idx))  # fmt: skip
    return {"video_fps": st.frames_per_second, "bare_renderer_fps": base,
            "render_ratio": st.frames_per_second / base}  # fmt: skip


if __name__ == "__main__":
    main()
