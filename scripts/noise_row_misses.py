"""The stairs hops' next-apex miss on the robustness study's noise courses, by noise source.

For each stairs plan of trials ``--first``..``--last`` (the study's ``noise`` courses and
seeds), the miss is the measured next apex (height m, speed m/s) less the template's
prediction; the residual fit absorbs its mean, so the spread is what a plan cannot know.
Sources, at ``--sx`` m and ``--sv`` m/s (default the row's 2 cm / 0.1 m/s):

* ``none``: the rollout's default sensor noise only;
* ``row``: the noise row itself (body state and joint encoders);
* ``body``: the body state's noise alone (``noise_body_length`` / ``_rate``);
* ``encoders``: the joint encoders' alone (the body state exact).

Prints, per source, the hop count, the speed and height misses' mean and sd, and the
height miss's 1st and 99th percentiles. Usage::

    python scripts/noise_row_misses.py [--first 0] [--last 10] [--sources none row body encoders]

About 15 s for 10 trials and the four sources on 2 cores.
"""

from __future__ import annotations

import argparse
import math
from multiprocessing import Pool

import numpy as np

from leg_sim.commands.studies.robustness import noise_overrides

SOURCES = ("none", "row", "body", "encoders")


def overrides(source: str, sx: float, sv: float) -> dict:
    """The rollout config overrides (m, m/s) of one noise source."""
    if source == "none":
        return {}
    if source == "row":
        return noise_overrides(sx, sv)
    if source == "body":
        return noise_overrides(sx, sv, body_only=True)
    if source == "encoders":
        return {**noise_overrides(sx, sv), "noise_body_length": 0.0, "noise_body_rate": 0.0}
    raise ValueError(f"source must be one of {', '.join(SOURCES)}; got {source!r}.")


def trial_misses(job: tuple[int, dict]) -> list[tuple[float, float]]:
    """(speed miss m/s, height miss m) of each stairs plan of one trial."""
    from leg_sim.commands.hop import hop
    from leg_sim.commands.studies.robustness import course_for
    from leg_sim.terrain import Course

    i, config = job
    run = hop(Course.from_dict(course_for("noise", 0, i)), seed=i, max_time=None,
              config_overrides=config)  # fmt: skip
    return [
        (r.measured_speed - r.predicted_speed, r.measured_apex - r.predicted_apex)
        for r in run.controller.hops
        if "stairs" in r.message and math.isfinite(r.measured_speed + r.predicted_speed)
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--first", type=int, default=0, help="first trial")
    ap.add_argument("--last", type=int, default=10, help="one past the last trial")
    ap.add_argument("--sx", type=float, default=0.02, help="position sd (m)")
    ap.add_argument("--sv", type=float, default=0.1, help="velocity sd (m/s)")
    ap.add_argument("--sources", nargs="+", choices=SOURCES, default=list(SOURCES))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    print("source: hops; speed miss mean, sd (m/s); height miss mean, sd, 1st/99th pct (m)")
    with Pool(args.workers) as pool:
        for source in args.sources:
            config = overrides(source, args.sx, args.sv)
            jobs = [(i, config) for i in range(args.first, args.last)]
            rows = [m for misses in pool.map(trial_misses, jobs) for m in misses]
            a = np.array(rows).reshape(-1, 2)
            lo, hi = np.percentile(a[:, 1], [1, 99]) if len(a) else (math.nan, math.nan)
            print(f"{source:9s}: {len(a):4d}; {a[:, 0].mean():+.3f}, {a[:, 0].std():.3f}; "
                  f"{a[:, 1].mean():+.4f}, {a[:, 1].std():.4f}, {lo:+.3f}/{hi:+.3f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
