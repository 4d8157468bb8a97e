"""Where the walking push map's one-step error comes from, along real recoveries.

Pushes the walk as ``scripts/walk_push_recovery.py`` does (``--impulse`` N s at the
mid-stance VLO nearest 5 s, shifted by each of ``--push-shifts`` ms, seeds ``--seeds``)
and logs, at every VLO the push planner plans (:class:`controllers.walker.push_map.
PushPlanner`), the state, the inputs it chose and the map's prediction of the next VLO;
the next planned VLO is what happened. Prints, per stride after the push, the mean and
sd over the pushes of the prediction's miss (y, beta, E in units of the planner's
``MISS_SCALE``: the recovery band and the energy of its speed), the inputs' offset from
the mean input of the strides near the state (in units of ``TRUST``, the planner's
trust region: 1 is its edge), and how much of the miss a linear function of those
offsets explains (least squares over every logged stride). The map's prediction is its
own, without the planner's stride bias (``STRIDE_BIAS``, which these misses measure:
``--stride-bias-weight 0`` walks the planner without it, as it was measured).

Run ``python scripts/walk_push_residuals.py`` (about a minute for 30 pushes).
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

import numpy as np

from controllers.walker.push_fit import INPUT_SCALE, TRUST, PushMap, load_push_map
from controllers.walker.push_map import MISS_SCALE, STRIDE_BIAS_WEIGHT, PushPlanner
from leg_sim.biped_push import TorsoPush
from leg_sim.commands.walk import walk


def _recovery_script():
    """``scripts/walk_push_recovery.py``, whose push times these pushes share."""
    here = Path(__file__).with_name("walk_push_recovery.py")
    spec = importlib.util.spec_from_file_location("walk_push_recovery", here)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def planned_strides(seed: int, push: TorsoPush, pmap: PushMap | None = None,
                    bias_weight: float = STRIDE_BIAS_WEIGHT):  # fmt: skip
    """(per VLO the push planner planned in the walk pushed by ``push``: (state, inputs,
    the map's prediction of the next VLO, the mean input of the strides near the state)
    in the map's units (m, rad, J; rad, J, m); the walk's run, as walked without the
    log), the planner on ``pmap`` (None: the stored map) with ``bias_weight`` of its
    stride bias."""
    log: list[tuple[np.ndarray, ...]] = []

    def logging(ctl):
        if pmap is not None or bias_weight != STRIDE_BIAS_WEIGHT:
            chosen = pmap if pmap is not None else load_push_map()
            ctl.planner.push = PushPlanner(chosen, bias_weight=bias_weight)
        planner = ctl.planner.push
        command = planner.command

        def logged(state: np.ndarray) -> np.ndarray:
            inputs = command(state)
            s = np.asarray(state, float)
            prediction = planner.pmap.next_vlo(s, inputs)
            log.append((s, np.asarray(inputs, float), prediction, planner.pmap.local(s)[3]))
            return inputs

        planner.command = logged
        return ctl

    run = walk(None, seed=seed, max_time=push.time + 12.0, wrap=logging, push=push)
    return log, run


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--impulse", type=float, default=20.0, help="N s, forward")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(6)))
    ap.add_argument("--push-shifts", type=float, nargs="+", default=(-4.0, -2.0, 0.0, 2.0, 4.0),
                    help="push times (ms) from the mid-stance VLO")  # fmt: skip
    ap.add_argument("--map", default=None, help="a push map file (default: the stored one)")
    ap.add_argument("--stride-bias-weight", type=float, default=STRIDE_BIAS_WEIGHT,
                    help="the planner's weight of its stride bias (0: without it)")  # fmt: skip
    args = ap.parse_args(argv)
    pmap = load_push_map(Path(args.map)) if args.map else None
    by_stride: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    mid_stance_time = _recovery_script().mid_stance_time
    for seed in args.seeds:
        mid = mid_stance_time(None, seed)
        for shift in args.push_shifts:
            push = TorsoPush(args.impulse, mid + 1e-3 * shift)
            log, _ = planned_strides(seed, push, pmap, args.stride_bias_weight)
            for k in range(len(log) - 1):
                state, inputs, prediction, mean_input = log[k]
                miss = (log[k + 1][0] - prediction) / MISS_SCALE
                by_stride.setdefault(k + 1, []).append((miss, (inputs - mean_input) / TRUST))
    if not by_stride:
        print("the planner planned no two VLOs in a row: nothing to compare")
        return 0
    print(f"{args.impulse:g} N s, {len(args.seeds)} seeds x {len(args.push_shifts)} push times")
    print("stride: the next VLO's miss, mean (sd), in bands (y, beta, E); input offset / TRUST")
    for k, rows in sorted(by_stride.items()):
        miss = np.array([r[0] for r in rows])
        offset = np.array([r[1] for r in rows])
        cells = zip(miss.mean(0), miss.std(0), strict=True)
        print(f"  {k} -> {k + 1} (n {len(rows)}): "
              + "  ".join(f"{m:+.2f} ({s:.2f})" for m, s in cells)
              + "; offsets " + " ".join(f"{o:+.2f}" for o in offset.mean(0)))  # fmt: skip
    miss = np.array([r[0] for rows in by_stride.values() for r in rows])
    offset = np.array([r[1] for rows in by_stride.values() for r in rows])
    design = np.hstack([offset * TRUST / INPUT_SCALE, np.ones((len(offset), 1))])
    coef, *_ = np.linalg.lstsq(design, miss, rcond=None)
    left = miss - design @ coef
    rms = np.sqrt(np.mean(miss**2, axis=0))
    rest = np.sqrt(np.mean(left**2, axis=0))
    print("miss rms " + " ".join(f"{v:.2f}" for v in rms) + "; left by a linear fit on"
          " the input offsets " + " ".join(f"{v:.2f}" for v in rest))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
