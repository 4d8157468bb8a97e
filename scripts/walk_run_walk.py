"""Walk, run, walk (``leg-sim walk --gait walk-run-walk``) over first-change times,
second-change times, running speeds, courses and noise seeds: one Markdown row per
setting (runs without a fall, the launch's time and walking VLO speed, the run's last
apex speed before the walk is asked again, the run's flight and double-support fractions
from a second after the launch, the last 2 s' flight and double support, the falls'
times). A second change at 0 asks for walk to run only (``--gait walk-run``).

Run: ``.venv/bin/python scripts/walk_run_walk.py [--seeds 4] [--speeds 2.5,3]
[--run-at 2] [--walk-at 6,8,10] [--courses flat] [--after 6] [--estimator]``
(``--estimator``: the controllers see the onboard sensors through the state estimator).
Prints Markdown.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from leg_sim.commands.walk_change import change_gaits, phase_fractions  # noqa: E402


def _measures(course: str, speed: float, run_at: float, walk_at: float, seed: int,
              after: float, estimator: bool = False) -> dict:  # fmt: skip
    """One rollout's measures (see the module doc); ``walk_at`` 0: no walk again."""
    schedule = ((run_at, "run"), (walk_at, "walk")) if walk_at > 0 else ((run_at, "run"),)
    end = (walk_at if walk_at > 0 else run_at + 2.0) + after
    out = change_gaits(course, run_speed=speed, schedule=schedule, start="walk", seed=seed,
                       max_time=end, estimator=estimator)  # fmt: skip
    s, ctl = out.summary, out.controller
    m = {"ok": s["status"] in ("timeout", "completed"), "end": s["sim_time"]}
    runs = [c["time"] for c in s["gait_changes"] if c["to"] == "run"]
    if not runs:
        return m
    launch = runs[0]
    back = next((c["time"] for c in s["gait_changes"] if c["to"] == "walk"), s["sim_time"])
    vlo = [r for r in ctl.planner.records if r.time <= launch][-1]
    apexes = [a.speed for a in ctl.apexes if launch < a.time < back]
    m.update(launch=launch, launch_speed=ctl.planner.template.vlo_speed(vlo.energy, vlo.y),
             last_apex=apexes[-1] if apexes else math.nan)  # fmt: skip
    if back > launch + 1.0:
        m["run"] = phase_fractions(out.result, launch + 1.0, back)
    if s["status"] == "timeout":  # (a course's end can come first: "completed")
        m["last"] = phase_fractions(out.result, end - 2.0, end)
    return m


def _row(label: str, ms: list[dict]) -> str:
    def mean(key: str, i: int | None = None) -> str:
        vals = [m[key] if i is None else m[key][i] for m in ms if key in m]
        return f"{np.mean(vals):.2f}" if vals else "-"

    falls = ", ".join(f"{m['end']:.1f}" for m in ms if not m["ok"]) or "-"
    return (
        f"| {label} | {sum(m['ok'] for m in ms)}/{len(ms)} | {mean('launch')} "
        f"| {mean('launch_speed')} | {mean('last_apex')} | {mean('run', 0)} / {mean('run', 1)} "
        f"| {mean('last', 0)} / {mean('last', 1)} | {falls} |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--speeds", default="2.5,3")
    p.add_argument("--run-at", default="2")
    p.add_argument("--walk-at", default="6,8,10")
    p.add_argument("--courses", default="flat")
    p.add_argument("--after", type=float, default=6.0, help="s simulated after the last change")
    p.add_argument("--estimator", action="store_true", help="behind the state estimator")
    args = p.parse_args()
    floats = lambda text: [float(v) for v in text.split(",")]  # noqa: E731
    print(
        "| course, speed, run at / walk at | no fall | launch s | launch VLO m/s "
        "| last run apex m/s | run flight / double | last 2 s flight / double | falls s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for course in args.courses.split(","):
        for speed in floats(args.speeds):
            for run_at in floats(args.run_at):
                for walk_at in floats(args.walk_at):
                    ms = [_measures(course, speed, run_at, walk_at, seed, args.after,
                                    args.estimator)
                          for seed in range(args.seeds)]  # fmt: skip
                    label = f"{course}, {speed:g} m/s, {run_at:g} / {walk_at:g} s"
                    print(_row(label, ms), flush=True)


if __name__ == "__main__":
    main()
