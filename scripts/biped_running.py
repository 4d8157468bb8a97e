"""The biped's running on flat ground for a set of speeds and noise seeds, and its
run-to-walk change: one Markdown table row per speed (runs without a fall, strides,
mean speed, flight and double-support fractions, torso pitch rms, apex errors, cost of
transport, peak hip and knee torques) and one per run-walk speed (from 2.5 m/s, the walk
asked at 4 s: the walk after the run goes on to the end on seeds 0-3); then one
row per speed of a 20 N s forward push at the first mid-stance after 8 s (runs without a
fall, the strides each took to recover, ``recovery_strides``).

Run: ``.venv/bin/python scripts/biped_running.py [--seeds 4] [--speeds 2.5,3,3.5]
[--time 14]``. Prints Markdown.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from leg_sim.biped_push import TorsoPush  # noqa: E402
from leg_sim.commands.walk_change import change_gaits  # noqa: E402
from leg_sim.commands.walk_run import run_biped  # noqa: E402

#: When the run-walk runs ask for the walk (s).
SWITCH_TIME = 4.0
#: The pushes come at the first mid-stance after this (s), with this impulse (N s).
PUSH_AFTER, PUSH_IMPULSE = 8.0, 20.0


def _row(label: str, summaries: list[dict]) -> str:
    ok = [s for s in summaries if s["status"] in ("timeout", "completed")]
    mean = lambda key: float(np.mean([s[key] for s in summaries]))  # noqa: E731
    apex = np.mean([s["apex_error_rms"] for s in summaries], axis=0)
    hip = max(
        s["drives"][f"{side}_hip"]["peak_torque"] for s in summaries for side in ("left", "right")
    )
    knee = max(
        s["drives"][f"{side}_knee"]["peak_torque"] for s in summaries for side in ("left", "right")
    )
    return (
        f"| {label} | {len(ok)}/{len(summaries)} | {mean('strides'):.0f} "
        f"| {mean('mean_speed'):.2f} "
        f"| {mean('flight_fraction'):.2f} | {mean('double_support_fraction'):.2f} "
        f"| {mean('torso_pitch_rms'):.3f} | {apex[0] * 1000:.1f} mm, {apex[1]:.3f} m/s "
        f"| {mean('cost_of_transport'):.2f} | {hip:.0f} / {knee:.0f} |"
    )


def _pushed(speed: float, seed: int, duration: float) -> dict:
    """The summary of a run at ``speed`` (m/s) pushed at its first mid-stance after
    :data:`PUSH_AFTER` (found on the same seed's unpushed run, identical up to the push)."""
    plain = run_biped(None, speed=speed, seed=seed, max_time=PUSH_AFTER + 1.0).result
    down = next(e.time for e in plain.of_kind("touchdown") if e.time > PUSH_AFTER)
    up = next(e.time for e in plain.of_kind("liftoff") if e.time > down)
    push = TorsoPush(PUSH_IMPULSE, 0.5 * (down + up))
    return run_biped(None, speed=speed, seed=seed, max_time=duration, push=push).summary


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--speeds", default="2.5,3,3.5")
    p.add_argument("--time", type=float, default=14.0)
    args = p.parse_args()
    seeds = range(args.seeds)
    print(
        "| gait, speed | no fall | strides | mean speed m/s | flight | double support "
        "| pitch rms rad | apex error rms | CoT | peak hip / knee N m |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for speed in (float(v) for v in args.speeds.split(",")):
        runs = [run_biped(None, speed=speed, seed=s, max_time=args.time).summary for s in seeds]
        print(_row(f"run {speed:g} m/s", runs), flush=True)
    schedule = ((SWITCH_TIME, "walk"),)
    changes = [
        change_gaits(None, run_speed=2.5, schedule=schedule, start="run", seed=s,
                     max_time=args.time).summary
        for s in seeds
    ]  # fmt: skip
    print(_row(f"run 2.5 m/s, walk from {SWITCH_TIME:g} s", changes), flush=True)
    print(f"\n| {PUSH_IMPULSE:g} N s at mid-stance | no fall | recovery strides (seeds) |")
    print("|---|---|---|")
    for speed in (float(v) for v in args.speeds.split(",")):
        pushed = [_pushed(speed, s, max(args.time, PUSH_AFTER + 5.0)) for s in seeds]
        ok = sum(p["status"] in ("timeout", "completed") for p in pushed)
        strides = ", ".join(str(p["push"]["recovery_strides"]) for p in pushed)
        print(f"| run {speed:g} m/s | {ok}/{len(pushed)} | {strides} |", flush=True)


if __name__ == "__main__":
    main()
