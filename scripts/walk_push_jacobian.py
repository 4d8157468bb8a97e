"""Is the walking push map's input response right where the push planner drives it?

For pushes as ``scripts/walk_push_residuals.py`` makes them (``--impulse`` N s at the
mid-stance VLO nearest 5 s shifted by ``--push-shifts`` ms, seeds ``--seeds``), at each of
the first ``--strides`` VLOs the push planner plans:

1. the strides of the map near the state (its kernel weights at the map's bandwidth):
   their effective number (Kish: (sum w)^2 / sum w^2), the effective number of those
   whose inputs lie within half of ``TRUST`` of the planned input in every component,
   each input's weighted sd (units of ``TRUST``) and how much of each input's weighted
   variance the state explains there (R^2 of a weighted affine fit of the input on the
   state: near 1, the input moved with the state and the fit cannot tell their effects
   apart);
2. the input response measured in MuJoCo: the walk is deterministic per seed, so it is
   walked again from the start with one input at that VLO moved by +-``--step`` of
   ``TRUST`` (only up: the brake at 0) and everything else the walk's own; the central
   difference of the next VLO (y, beta, E) per unit input (about the planned input, or
   with ``--at-mean`` about the mean input of the map's strides there) against the
   local fit's input Jacobian (:meth:`controllers.walker.push_fit.PushMap.local`) about
   the strides' mean input and about the input the response is measured at (its
   ``about``), all as the next VLO's change (units of ``MISS_SCALE``) per ``TRUST`` of
   input.

Run ``python scripts/walk_push_jacobian.py`` (2-5 minutes on two cores for its 10 pushes).
"""

from __future__ import annotations

import argparse
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from walk_push_residuals import _recovery_script, planned_strides

from controllers.walker.push_fit import STATE_SCALE, TRUST, PushMap, load_push_map
from controllers.walker.push_map import MISS_SCALE, PushPlanner
from leg_sim.biped_push import TorsoPush
from leg_sim.commands.walk import walk


def neighbourhood(pmap: PushMap, state: np.ndarray, planned: np.ndarray) -> np.ndarray:
    """(Kish effective number of the strides near ``state``, that of those whose inputs
    lie within TRUST / 2 of ``planned``, each input's weighted sd / TRUST (3), each
    input's R^2 on the state (3))."""
    x = (pmap.states - state) / STATE_SCALE
    w = pmap.state_weights(state)
    near = np.all(np.abs(pmap.inputs - planned) <= 0.5 * TRUST, axis=1)
    kish = w.sum() ** 2 / np.sum(w**2)
    wn = w * near
    kish_near = wn.sum() ** 2 / max(np.sum(wn**2), 1e-300)
    mean = (w @ pmap.inputs) / w.sum()
    var = (w @ (pmap.inputs - mean) ** 2) / w.sum()
    design = np.hstack([x, np.ones((len(w), 1))]) * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(design, pmap.inputs * np.sqrt(w)[:, None], rcond=None)
    left = (w @ (pmap.inputs - np.hstack([x, np.ones((len(w), 1))]) @ coef) ** 2) / w.sum()
    return np.array([kish, kish_near, *(np.sqrt(var) / TRUST), *(1.0 - left / var)])


def nudged_next(seed: int, push: TorsoPush, k: int, nudge: np.ndarray, until: float,
                pmap: PushMap):  # fmt: skip
    """The VLO records of the pushed walk (the planner on ``pmap``) with the inputs of
    its ``k``-th planned VLO (from 0) moved by ``nudge`` (rad, J, m), up to ``until`` s."""
    calls = [0]

    def nudging(ctl):
        ctl.planner.push = PushPlanner(pmap)
        command = ctl.planner.push.command

        def nudged(state: np.ndarray) -> np.ndarray:
            inputs = command(state)
            calls[0] += 1
            return inputs + nudge if calls[0] == k + 1 else inputs

        ctl.planner.push.command = nudged
        return ctl

    return walk(None, seed=seed, max_time=until, wrap=nudging, push=push).controller.planner.records


def _vlo(record) -> np.ndarray:
    return np.array([record.y, record.beta, record.energy])


def measured_response(seed, push, k, inputs, at, recs, step, shift, pmap) -> np.ndarray:
    """The next VLO's change (y m, beta rad, E J) per unit input (3 x 3, rad, J, m) at
    the ``k``-th planned VLO (record ``at`` of ``recs``, the unnudged walk's), by central
    differences of +-``step`` TRUST about ``inputs`` + ``shift`` (rad, J, m; forward
    where the brake would go below 0)."""
    until = recs[at + 1].time + 0.05
    centre = inputs + shift
    base = _vlo(recs[at + 1]) if not np.any(shift) else None
    measured = np.zeros((3, 3))
    for j in range(3):
        delta = np.zeros(3)
        delta[j] = step * TRUST[j]
        up = _vlo(nudged_next(seed, push, k, shift + delta, until, pmap)[at + 1])
        if centre[2] - delta[2] < 0.0 and j == 2:
            if base is None:
                base = _vlo(nudged_next(seed, push, k, shift, until, pmap)[at + 1])
            measured[:, j] = (up - base) / delta[j]
        else:
            down = _vlo(nudged_next(seed, push, k, shift - delta, until, pmap)[at + 1])
            measured[:, j] = (up - down) / (2.0 * delta[j])
    return measured


def probe_push(job) -> list[np.ndarray]:
    """Per planned VLO (the first ``strides``) of one push ``job`` = (seed, push time s,
    impulse N s, strides, step, about the mean input, map file or None):
    (:func:`neighbourhood` (8), the measured response and the map's input Jacobian (3 x 3
    each, raveled), as the next VLO's change in units of ``MISS_SCALE`` per ``TRUST`` of
    input)."""
    seed, when, impulse, strides, step, at_mean, path = job
    pmap = load_push_map(Path(path)) if path else load_push_map()
    push = TorsoPush(impulse, when)
    log, run = planned_strides(seed, push, pmap)
    recs = run.controller.planner.records
    out = []
    for k in range(min(strides, len(log) - 1)):
        state, inputs, _, mean_input = log[k]
        at = next(i for i, r in enumerate(recs) if np.array_equal(_vlo(r), state))
        shift = mean_input - inputs if at_mean else np.zeros(3)
        measured = measured_response(seed, push, k, inputs, at, recs, step, shift, pmap)
        jac, near = pmap.local(state)[2], pmap.local(state, about=inputs + shift)[2]
        unit = TRUST[None, :] / MISS_SCALE[:, None]
        out.append(np.concatenate([neighbourhood(pmap, state, inputs), (measured * unit).ravel(),
                                   (jac * unit).ravel(), (near * unit).ravel()]))  # fmt: skip
    return out


def print_responses(rows: np.ndarray) -> None:
    """Per input, the next VLO's response (:func:`probe_push`'s rows, one planned VLO)."""
    meas, fits = rows[:, 8:17], (rows[:, 17:26], rows[:, 26:35])
    print(
        "  next VLO (y, beta, E) per TRUST of input, bands: measured mean (sd) | the fit"
        " about the mean input: mean, rms miss | the fit about the input: mean, rms miss"
    )
    for j, name in enumerate(("alpha", "E_goal", "brake")):
        cols = [3 * i + j for i in range(3)]
        m = meas[:, cols]
        cells = []
        for i in range(3):
            errs = [f[:, cols[i]] - m[:, i] for f in fits]
            cells.append(
                f"{m[:, i].mean():+6.2f} ({m[:, i].std():.2f}) | "
                + " | ".join(
                    f"{f[:, cols[i]].mean():+6.2f} {np.sqrt(np.mean(e**2)):.2f}"
                    for f, e in zip(fits, errs, strict=True)
                )
            )
        print(f"    {name:7s} " + "   ".join(cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--impulse", type=float, default=20.0, help="N s, forward")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(5)))
    ap.add_argument("--push-shifts", type=float, nargs="+", default=(-2.0, 2.0),
                    help="push times (ms) from the mid-stance VLO")  # fmt: skip
    ap.add_argument("--strides", type=int, default=3, help="planned VLOs probed per push")
    ap.add_argument("--step", type=float, default=0.5, help="input step, units of TRUST")
    ap.add_argument("--at-mean", action="store_true",
                    help="about the strides' mean input there, not the planned one")  # fmt: skip
    ap.add_argument("--map", default=None, help="a push map file (default: the stored one)")
    args = ap.parse_args(argv)
    mid = _recovery_script().mid_stance_time
    work = [(seed, mid(None, seed) + 1e-3 * shift, args.impulse, args.strides, args.step,
             args.at_mean, args.map)
            for seed in args.seeds for shift in args.push_shifts]  # fmt: skip
    with Pool(2) as pool:
        per_push = pool.map(probe_push, work)
    for k in range(args.strides):
        rows = np.array([p[k] for p in per_push if len(p) > k])
        if not len(rows):
            break
        hood = rows[:, :8]
        print(f"planned VLO {k + 1} (n {len(rows)}): effective strides {hood[:, 0].mean():.1f},"
              f" within TRUST/2 of the planned input {hood[:, 1].mean():.1f}; input sd / TRUST "
              + " ".join(f"{v:.2f}" for v in hood[:, 2:5].mean(0)) + "; R^2 on the state "
              + " ".join(f"{v:.2f}" for v in hood[:, 5:8].mean(0)))  # fmt: skip
        print_responses(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
