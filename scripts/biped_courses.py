"""The biped's walk over its courses for a set of noise seeds: one table row per course
(completed runs, the least and most distance any run reached, the completed runs' mean
distance, strides, double support, torso pitch rms, fitted VLO error, cost of
transport), and how the failed runs ended.

Run: ``.venv/bin/python scripts/biped_courses.py [--seeds 10] [--courses flat,...]``
(flat: 20 s of walking; the others: to the course's end). Prints Markdown.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from leg_sim.commands.walk import walk  # noqa: E402

COURSES = ("flat", "biped_rough", "biped_slope", "biped_stairs")
#: Simulated time (s) of a run on an open-ended course.
FLAT_TIME = 20.0


def run_course(course: str, seeds: range) -> tuple[str, list[str]]:
    """The course's Markdown row and the endings of its failed runs."""
    rows, failures = [], []
    for seed in seeds:
        s = walk(course, seed=seed, max_time=FLAT_TIME if course == "flat" else None).summary
        ok = s["status"] in ("completed", "timeout")
        rows.append((ok, s))
        if not ok:
            failures.append(f"{course} seed {seed}: {s['status']} at x = {s['distance']:.2f} m "
                            f"({s['message']})")  # fmt: skip
    good = [s for ok, s in rows if ok]

    def mean(key, index=None):
        vals = [s[key] if index is None else s[key][index] for s in good]
        return float(np.mean(vals)) if vals else float("nan")

    reached = [s["distance"] for _, s in rows]
    row = (
        f"| {course} | {len(good)}/{len(rows)} | {min(reached):.2f}-{max(reached):.2f} | "
        f"{mean('distance'):.1f} | "
        f"{mean('strides'):.0f} | {mean('mean_speed'):.2f} | "
        f"{mean('double_support_fraction'):.2f} | {mean('torso_pitch_rms'):.3f} | "
        f"{mean('vlo_error_rms', 0) * 1000:.1f} mm, {mean('vlo_error_rms', 1):.3f} rad | "
        f"{mean('vlo_error_rms_fixed_fit', 1):.3f} rad | {mean('cost_of_transport'):.2f} |"
    )
    return row, failures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="noise seeds 0..N-1")
    ap.add_argument("--courses", default=",".join(COURSES), help="comma-separated")
    args = ap.parse_args()
    print("| course | walked | reached m (all runs) | distance m | strides | speed m/s | "
          "double support | pitch rms rad | VLO error (fitted) | beta error (fixed fit) | "
          "CoT |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    endings = []
    for course in args.courses.split(","):
        row, failures = run_course(course, range(args.seeds))
        print(row, flush=True)
        endings += failures
    for line in endings:
        print(f"- {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
