"""Identify the MuJoCo biped's VLO return map and store it (``models/walk_return_map.json``).

The map (:class:`controllers.walker.stabiliser.ReturnMap`: its Jacobians about its
fixed point) is fitted by least squares to logged strides: the VLO state (y, beta, E)
and the stride's inputs (touchdown angle, push-off energy goal) against the next VLO's
state. The strides come from ``--walks`` flat walks (noise seeds 0, 1, ...) of
``--max-time`` s whose every stride's inputs are drawn uniformly within
``--alpha-spread`` rad and ``--energy-spread`` J of the nominal ones (small enough for
the map to stay linear: at 0.03 rad and 8 J a linear fit leaves 0.06 rad of beta
unexplained, at 0.01 rad and 2 J 0.008). The first :data:`START_VLOS` VLOs of each
walk (the start's transient) are left out. The draws are seeded, so the same command
writes the same file. Run ``python scripts/walk_return_map.py`` (about a minute).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from controllers.walker.stabiliser import (
    INPUT_COST,
    INPUT_SCALE,
    RETURN_MAP_PATH,
    START_VLOS,
    STATE_SCALE,
    InputProbe,
    Stabiliser,
    fit_return_map,
)
from leg_sim.commands.walk import walk
from leg_sim.fileio import write_json

#: The seed of walk ``i``'s input draws: DRAW_SEED + i.
DRAW_SEED = 7919


def logged_strides(seed: int, spread: np.ndarray, max_time: float):
    """(states, inputs, next states, status, nominal inputs) of one probed flat walk:
    VLO (y m, beta rad, E J), (alpha rad, E_goal J)."""
    nominal = {}

    def wrap(ctl):
        nominal["u0"] = np.array([ctl.gait.alpha0, ctl.gait.energy])
        ctl.planner.stabiliser = InputProbe(nominal["u0"], spread, DRAW_SEED + seed)
        return ctl

    run = walk(None, seed=seed, max_time=max_time, wrap=wrap)
    recs = run.controller.planner.records[START_VLOS:]
    x = np.array([(r.y, r.beta, r.energy) for r in recs])
    u = np.array([(r.alpha, r.energy_goal) for r in recs])
    return x[:-1], u[:-1], x[1:], run.summary["status"], nominal["u0"]


def identify(walks: int, max_time: float, spread: np.ndarray):
    """The fitted map and its one-step prediction rms (y m, beta rad, E J)."""
    rows = [logged_strides(seed, spread, max_time) for seed in range(walks)]
    x, u, nxt = (np.vstack([r[i] for r in rows]) for i in range(3))
    about = {"course": "flat", "walks": walks, "walk_time_s": max_time,
             "spread_alpha_rad": float(spread[0]), "spread_energy_j": float(spread[1]),
             "skipped_start_vlos": START_VLOS, "strides": int(len(x)),
             "falls": sum(r[3] == "fell" for r in rows),
             "script": "scripts/walk_return_map.py"}  # fmt: skip
    rmap = fit_return_map(x, u, nxt, rows[0][4], about)
    pred = np.array([rmap.next_vlo(a, b) for a, b in zip(x, u, strict=True)])
    rms = np.sqrt(np.mean((pred - nxt) ** 2, axis=0))
    about.update(fit_rms=rms.tolist(), next_state_sd=nxt.std(axis=0).tolist())
    return rmap, rms


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walks", type=int, default=8, help="probed walks (noise seeds 0..)")
    ap.add_argument("--max-time", type=float, default=30.0, help="each walk's length, s")
    ap.add_argument("--alpha-spread", type=float, default=0.01, help="rad")
    ap.add_argument("--energy-spread", type=float, default=2.0, help="J")
    ap.add_argument("--out", type=Path, default=RETURN_MAP_PATH)
    args = ap.parse_args(argv)
    rmap, rms = identify(args.walks, args.max_time,
                         np.array([args.alpha_spread, args.energy_spread]))  # fmt: skip
    stab = Stabiliser(rmap)
    rmap.about.update(
        open_loop_moduli=sorted(np.abs(np.linalg.eigvals(rmap.state_jacobian)).tolist())[::-1],
        lqr_weights={
            "state_scale": STATE_SCALE.tolist(),
            "input_scale": INPUT_SCALE.tolist(),
            "input_cost": INPUT_COST,
        },
        lqr_gain=stab.gain.tolist(),
        closed_loop_moduli=stab.closed_loop_moduli().tolist(),
    )
    write_json(args.out, rmap.to_json())
    print(
        f"{rmap.about['strides']} strides, fit rms (y, beta, E) "
        f"{np.array2string(rms, precision=4)}, fixed point "
        f"{np.array2string(rmap.fixed_point, precision=4)}, closed-loop moduli "
        f"{np.array2string(stab.closed_loop_moduli(), precision=3)}; wrote {args.out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
