"""Hop one course over many sensor-noise seeds: how often it completes, and why not.

The stairs courses are run slowly near the thrust's limits, and a run is chaotic (a
1e-16 change in one decision changes the rest of it), so a single seed says little;
this is the per-course success rate the README quotes. Writes results.json (one summary
per seed) and prints one line per seed and a total.
Usage: ``python scripts/hop_seeds.py --course stairs_human --seeds 20 --out out/hop_seeds``
(``--estimator``: the controller sees the IMU/encoder state estimate, docs/sensing.md;
``--map-error SD``: the known map's nosings off by sd SD m).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path


def main(argv=None) -> dict:
    from leg_sim.commands.common import to_jsonable
    from leg_sim.commands.hop import hop
    from leg_sim.commands.hop_summary import on_target
    from leg_sim.fileio import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--course", default="stairs_human", help="built-in course name or TOML")
    ap.add_argument("--seeds", type=int, default=20, help="noise seeds 0 .. N-1")
    ap.add_argument("--speed", type=float, default=1.0, help="target speed, m/s")
    ap.add_argument("--out", default="out/hop_seeds")
    ap.add_argument("--estimator", action="store_true",
                    help="the controller sees the IMU/encoder state estimate")  # fmt: skip
    ap.add_argument("--map-error", type=float, default=0.0, help="nosing map error sd, m")
    ap.add_argument("--blind", action="store_true", help="hide the course map")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rows = []
    for seed in range(args.seeds):
        s = hop(
            args.course,
            speed=args.speed,
            seed=seed,
            blind=args.blind,
            estimator=args.estimator,
            map_error=args.map_error,
        ).summary
        td = s["touchdown_angle_error_max_deg"]
        ok = on_target(s)
        rows.append(dict(s, seed=seed, ok=ok))
        ta = s["template_anchor"]["fitted_height"]
        print(
            f"seed {seed}: {s['status']} at x = {s['end_x']:.2f} m, {s['hops']} hops, "
            f"touchdown-angle error max {td if td is not None else math.nan:.2f} deg, "
            f"template-anchor height p95 {ta['p95_abs'] or math.nan:.4f} m",
            flush=True,
        )
    n_ok = sum(r["ok"] for r in rows)
    result = {
        "course": args.course,
        "speed": args.speed,
        "seeds": args.seeds,
        "estimator": args.estimator,
        "map_error": args.map_error,
        "blind": args.blind,
        "completed_within_1_deg": n_ok,
        "failures": {r["seed"]: r["message"] for r in rows if not r["ok"]},
        "runs": rows,
    }
    write_json(out / "results.json", to_jsonable(result))
    print(f"{args.course}: {n_ok} of {args.seeds} seeds complete with every touchdown within 1 deg")
    return result


if __name__ == "__main__":
    main()
