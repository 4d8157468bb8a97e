"""How much a constant error in the sensed hip position costs a course: success over seeds.

The leg's controller sees the true hip state plus the rollout's small sensor noise (the
truth-plus-noise sensing), here with a constant offset added to the sensed hip x (m)
and z (m) by :class:`OffsetSensing`; a constant position error is what an estimate that
has drifted looks like to the plans (the IMU/encoder estimator's x error on the human
stairs grows to 1-1.6 cm over a run: x is never measured absolutely, docs/sensing.md).
Prints one line per offset: seeds completed with every touchdown within 1 deg, and the
failed seeds; writes results.json.
Usage: ``python scripts/state_offset.py --course stairs_human --seeds 50 --x-offsets -0.02
-0.01 0 0.01 0.02 --out out/state_offset`` (two worker processes).
"""

from __future__ import annotations

import argparse
import copy
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np


class OffsetSensing:
    """``inner`` (a controller) fed each observation with ``offset`` (x, z; m) added to
    its sensed hip position; the velocity, the encoders and everything else as sensed."""

    def __init__(self, inner: Any, offset: tuple[float, float]) -> None:
        self.inner = inner
        self.offset = np.asarray(offset, dtype=float)

    @property
    def phase(self) -> str:
        return getattr(self.inner, "phase", "")

    def _seen(self, o):
        seen = copy.copy(o)
        seen.body_pos = o.body_pos + self.offset
        return seen

    def reset(self, o) -> None:
        self.inner.reset(self._seen(o))

    def act(self, o) -> Any:
        return self.inner.act(self._seen(o))


def run_one(job: tuple) -> dict:
    """One seed's summary (status, message, ``ok``) of ``job`` = (course, speed, seed, x
    offset m, z offset m)."""
    from leg_sim.commands.hop import hop
    from leg_sim.commands.hop_summary import on_target

    course, speed, seed, dx, dz = job
    s = hop(course, speed=speed, seed=seed, wrap=lambda d, _p: OffsetSensing(d, (dx, dz))).summary
    return {"seed": seed, "x_offset": dx, "z_offset": dz, "status": s["status"],
            "message": s["message"], "ok": on_target(s)}  # fmt: skip


def main(argv=None) -> dict:
    from leg_sim.commands.common import to_jsonable
    from leg_sim.fileio import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--course", default="stairs_human", help="built-in course name or TOML")
    ap.add_argument("--seeds", type=int, default=50, help="noise seeds 0 .. N-1")
    ap.add_argument("--speed", type=float, default=1.0, help="target speed, m/s")
    ap.add_argument("--x-offsets", type=float, nargs="+", default=(-0.02, -0.01, 0.0, 0.01, 0.02),
                    help="sensed hip x offsets, m")  # fmt: skip
    ap.add_argument("--z-offset", type=float, default=0.0, help="sensed hip z offset, m")
    ap.add_argument("--out", default="out/state_offset")
    args = ap.parse_args(argv)
    jobs = [(args.course, args.speed, s, dx, args.z_offset)
            for dx in args.x_offsets for s in range(args.seeds)]  # fmt: skip
    with Pool(2) as pool:
        rows = pool.map(run_one, jobs)
    result = {"course": args.course, "speed": args.speed, "seeds": args.seeds,
              "z_offset": args.z_offset, "by_offset": {}}  # fmt: skip
    for dx in args.x_offsets:
        mine = [r for r in rows if r["x_offset"] == dx]
        failed = [r["seed"] for r in mine if not r["ok"]]
        done = len(mine) - len(failed)
        result["by_offset"][str(dx)] = {"completed": done, "failed": failed}
        print(f"x offset {dx:+.3f} m: {done} of {len(mine)} seeds; failed {failed}")
    result["runs"] = rows
    write_json(Path(args.out) / "results.json", to_jsonable(result))
    return result


if __name__ == "__main__":
    main()
