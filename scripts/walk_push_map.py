"""Identify the walking biped's VLO map at pushed states (``models/walk_push_map.json``).

The map (:class:`controllers.walker.push_fit.PushMap`) is the pushed strides themselves,
fitted locally at each state. They come from forward pushes (impulse drawn from
:data:`IMPULSES`, starting at a uniform phase of the stride after 4.6 s, noise seeds
0-9) whose first :data:`WINDOW` VLOs after the push get random inputs: the planner's own
(alpha, E_goal, brake) plus uniform draws within ``--spread``. Round 0 probes about the
return map's LQR and the landing brake; each later round about the push planner on the
strides gathered so far (so the strides cover the states that planner visits). The
last ``--wide-rounds`` rounds draw about the planner over ``--wide-spread``, by default
its whole trust region (:data:`controllers.walker.push_fit.TRUST`): the planner works at
the edge of that region, where the response to an input is not the one about the
strides' mean input (the E_goal's on the next VLO's energy, 0.06 J/J about the mean and
0.51 J/J at the planned input at the first planned VLO after 20 N s, the fit 0.24:
``scripts/walk_push_jacobian.py``), and the local fit about a planned input
(:meth:`~controllers.walker.push_fit.PushMap.local`'s ``about``) needs strides there,
drawn independently of the state; yet maps with such a round recovered worse (5 of 48
pushes of 20 N s within 4 strides, :mod:`controllers.walker.push_map`; 0 of 30 with
every round drawn so wide, with or without the refits), so there are none by default.
The rounds probe the planner without its refits (``--refits``; with them the map did
worse too). Every stride from a VLO after the push's end to the next is kept;
``--draw-seed`` draws another realisation of the same rounds (the held-out walks stay).

Identification quality: the next VLO of ``--held-out`` further pushed walks (noise seeds
10-19, random inputs about the final planner) against the local map's prediction, for
each candidate bandwidth (the map keeps the best), beside the linear return map's
(:mod:`controllers.walker.stabiliser`, brake left out). The draws are seeded, so the same
command writes the same file. Run ``python scripts/walk_push_map.py`` (5-15 minutes
on two cores). The stored map was drawn with the push gates at 6 and 9 J and the push
planner of that time; the planner has changed since and both gates stand at 5 J, so
the same command now draws its rounds about today's planner: another map, not
measured.
"""

from __future__ import annotations

import argparse
from multiprocessing import Pool

import numpy as np

from controllers.walker.push_fit import PUSH_MAP_PATH, TRUST, PushMap
from controllers.walker.push_map import PushPlanner
from controllers.walker.stabiliser import load_return_map
from leg_sim.biped_push import TorsoPush
from leg_sim.commands.walk import walk
from leg_sim.fileio import write_json

#: The pushes' impulses (N s), how many VLOs after a push get random inputs, and how
#: long (s) each walk goes on after its push.
IMPULSES = (10.0, 15.0, 20.0, 25.0)
WINDOW = 5
AFTER = 3.5
#: Candidate bandwidths of the local fit (in units of the map's state scale).
BANDWIDTHS = (0.5, 0.75, 1.0, 1.5, 2.0)


class InputProbe:
    """Takes the place of a VLO planner's push planner (:attr:`VloPlanner.push`): the
    first :data:`WINDOW` VLOs after ``push_time`` (s) it plans, with ``planner``'s
    inputs where that push planner would plan (None: never) and the LQR's with the
    controller's landing brake otherwise, plus uniform draws within ``spread``
    (rad, J, m) seeded by ``seed``; every other VLO is the walk's own."""

    def __init__(self, ctl, planner: PushPlanner | None, push_time: float, spread, seed: int):
        self.ctl, self.planner, self.push_time = ctl, planner, push_time
        self.spread = np.asarray(spread, dtype=float)
        self.rng = np.random.default_rng(seed)
        self.count, self.time, self._planned = 0, 0.0, False
        plan = ctl.planner.plan

        def timed_plan(time: float, *args, **kwargs) -> float:
            self.time = time
            return plan(time, *args, **kwargs)

        ctl.planner.plan = timed_plan

    def engage(self, pushed: bool, state) -> bool:
        self._planned = self.planner is not None and self.planner.engage(pushed, state)
        probing = self.time > self.push_time and self.count < WINDOW
        return self._planned or probing

    @property
    def settling(self) -> bool:
        """The push planner's settling window (the stabiliser's firmer gain), as walked."""
        return self.planner is not None and self.planner.settling

    def command(self, state) -> np.ndarray:
        g, stab = self.ctl.gait, self.ctl.planner.stabiliser
        if self._planned:
            base = self.planner.command(state)
        else:  # the controller's own answer (WalkController._push_brake, the LQR)
            excess = state[2] - float(stab.rmap.fixed_point[2])
            brake = 0.0
            if excess > g.push_gate:
                brake = min(excess / g.push_brake_work, g.push_brake_max)
            shed = brake * g.push_brake_work
            base = np.array([*stab.command(state[0], state[1], state[2] - shed), brake])
        if self.time <= self.push_time or self.count >= WINDOW:
            return base
        self.count += 1
        drawn = base + self.rng.uniform(-1.0, 1.0, 3) * self.spread
        return np.maximum(drawn, [-np.inf, -np.inf, 0.0])


def pushed_walk(job) -> tuple[np.ndarray, str]:
    """(rows of (y, beta, E, alpha, E_goal, brake, next y, next beta, next E) of the
    strides from each VLO after the push's end, the walk's status) of one probed walk;
    ``job`` = (noise seed, push time s, impulse N s, draw seed, spread, push map or None,
    the push planner's refits)."""
    seed, when, impulse, draw, spread, pmap, refits = job
    push = TorsoPush(impulse, when)

    def wrap(ctl):
        planner = PushPlanner(pmap, refits) if pmap is not None else None
        ctl.planner.push = InputProbe(ctl, planner, when, spread, draw)
        return ctl

    run = walk(None, seed=seed, max_time=when + AFTER, push=push, wrap=wrap)
    recs = run.controller.planner.records
    brakes = dict(run.controller.push_brakes)
    rows = [(a.y, a.beta, a.energy, a.alpha, a.energy_goal, brakes.get(a.time, 0.0),
             b.y, b.beta, b.energy)
            for a, b in zip(recs, recs[1:], strict=False)
            if a.time >= when + push.duration]  # fmt: skip
    return np.array(rows).reshape(-1, 9), run.summary["status"]


def jobs(first: int, count: int, spread, pmap, seeds: range, refits: int) -> list[tuple]:
    """``count`` seeded pushes (walk ``first`` on): impulse, phase and draws."""
    rng = np.random.default_rng(first)
    return [(seeds[j % len(seeds)], 4.6 + float(rng.uniform(0.0, 0.46)),
             float(rng.choice(IMPULSES)), first + j, spread, pmap, refits)
            for j in range(count)]  # fmt: skip


def gather(work: list[tuple]) -> tuple[np.ndarray, int]:
    """The strides of the walks ``work`` (two processes) and how many fell."""
    with Pool(2) as pool:
        out = pool.map(pushed_walk, work)
    return np.vstack([rows for rows, _ in out]), sum(status == "fell" for _, status in out)


def make_map(rows: np.ndarray, bandwidth: float, about: dict) -> PushMap:
    rmap = load_return_map()
    nominal = np.array([*rmap.nominal, 0.0])
    return PushMap(rows[:, :3], rows[:, 3:6], rows[:, 6:], rmap.fixed_point, nominal,
                   bandwidth, about)  # fmt: skip


def prediction_rms(pmap: PushMap, rows: np.ndarray) -> np.ndarray:
    """RMS (y m, beta rad, E J) of ``pmap``'s next-VLO prediction over ``rows``."""
    pred = np.array([pmap.next_vlo(r[:3], r[3:6]) for r in rows])
    return np.sqrt(np.mean((pred - rows[:, 6:]) ** 2, axis=0))


def linear_rms(rows: np.ndarray) -> np.ndarray:
    """The same for the linear return map (the brake not one of its inputs)."""
    rmap = load_return_map()
    pred = np.array([rmap.next_vlo(r[:3], r[3:5]) for r in rows])
    return np.sqrt(np.mean((pred - rows[:, 6:]) ** 2, axis=0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="probing rounds (the first: the LQR)")
    ap.add_argument("--walks", type=int, default=80, help="pushed walks per round")
    ap.add_argument("--held-out", type=int, default=30, help="pushed walks to test on")
    ap.add_argument("--spread", type=float, nargs=3, default=(0.01, 5.0, 0.012),
                    help="input draws: alpha rad, E_goal J, brake m")  # fmt: skip
    ap.add_argument("--refits", type=int, default=0,
                    help="the probing push planner's refits (PushPlanner.refits)")  # fmt: skip
    ap.add_argument("--wide-rounds", type=int, default=0,
                    help="later rounds about the planner, drawn over its trust region")  # fmt: skip
    ap.add_argument("--wide-spread", type=float, nargs=3, default=tuple(TRUST.tolist()),
                    help="those rounds' draws (default: the planner's TRUST)")  # fmt: skip
    ap.add_argument("--draw-seed", type=int, default=0,
                    help="the rounds' pushes and draws (the held-out ones stay)")  # fmt: skip
    ap.add_argument("--out", default=str(PUSH_MAP_PATH))
    args = ap.parse_args(argv)
    spread = tuple(args.spread)
    about = {"course": "flat", "impulses_n_s": list(IMPULSES), "window_vlos": WINDOW,
             "spread": list(spread), "wide_spread": list(args.wide_spread),
             "wide_rounds": args.wide_rounds, "draw_seed": args.draw_seed, "refits": args.refits,
             "walks_per_round": args.walks, "rounds": args.rounds,
             "script": "scripts/walk_push_map.py", "falls": []}  # fmt: skip
    rows, pmap = np.empty((0, 9)), None
    for k in range(args.rounds + args.wide_rounds):
        first = 1000 * (k + 1) + 100000 * args.draw_seed
        drawn = spread if k < args.rounds else tuple(args.wide_spread)
        new, fell = gather(jobs(first, args.walks, drawn, pmap, range(10), args.refits))
        rows = np.vstack([rows, new])
        about["falls"].append(int(fell))
        pmap = make_map(rows, 1.0, about)
        print(f"round {k}: {len(new)} strides ({fell} walks fell), {len(rows)} in all")
    test, _ = gather(jobs(90000, args.held_out, spread, pmap, range(10, 20), args.refits))
    scores = {h: prediction_rms(make_map(rows, h, about), test) for h in BANDWIDTHS}
    best = min(BANDWIDTHS, key=lambda h: float(np.sum(scores[h] / [0.0013, 0.03, 3.0])))
    about.update(strides=len(rows), held_out_strides=len(test),
                 held_out_rms={str(h): v.tolist() for h, v in scores.items()},
                 held_out_rms_linear_return_map=linear_rms(test).tolist(),
                 held_out_next_state_sd=test[:, 6:].std(axis=0).tolist())  # fmt: skip
    write_json(args.out, make_map(rows, best, about).to_json())
    for h in BANDWIDTHS:
        print(f"bandwidth {h}: held-out rms (y, beta, E) {np.array2string(scores[h], precision=4)}")
    print(
        f"linear return map: {np.array2string(linear_rms(test), precision=4)}; "
        f"next-state sd {np.array2string(test[:, 6:].std(axis=0), precision=4)}; "
        f"bandwidth {best}; wrote {args.out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
