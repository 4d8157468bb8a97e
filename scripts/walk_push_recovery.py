"""The walking biped's steady noise band and its recovery from torso pushes.

1. The band: over ``--seeds`` unpushed flat walks (noise seeds ``--first-seed`` on) of
   ``--max-time`` s, each VLO's (y m, beta rad, speed m/s) against the mean of the
   :data:`~leg_sim.commands.walk_summary.SETTLE_REFERENCE` VLOs before it (the reference
   a push's recovery is measured from), from the 8th VLO on: the largest deviation per
   component (what ``RECOVERY_BAND`` in ``leg_sim/biped_push.py`` holds,
   rounded up).
2. The recovery: forward pushes of 5, 10 and 20 N s (``--impulses``) starting at the
   mid-stance VLO nearest 5 s (or ``--push-shifts`` ms from it: a recovery that holds
   only for one push time is luck of the phase), per seed: the walk's
   ``recovery_strides`` (against ``RECOVERY_BAND``) and the same count against the band
   just measured (the gait's own: they differ for ``--template``), with the stabiliser
   on the biped's return map (the default) or the walker template's deadbeat instead
   (``--template``).
3. What keeps a push out of the band: per VLO after the push, each state component's
   deviation from the pre-push mean in units of the band just measured (the mean over
   the seeds of its absolute value), the VLO energy over the pre-push mean (J) and the
   touchdown brake the controller set there (cm, :mod:`controllers.walker.params`,
   "Pushes"), for the last impulse and push time.

Run ``python scripts/walk_push_recovery.py`` (a few minutes).
"""

from __future__ import annotations

import argparse

import numpy as np

from leg_sim.biped_push import TorsoPush
from leg_sim.commands.walk import walk
from leg_sim.commands.walk_summary import SETTLE_REFERENCE, after_push, push_summary_of

#: VLOs after a push the excursions are listed for.
LISTED = 8

#: The VLO the band is measured from (the start's transient before it).
BAND_FROM = 8


def vlo_states(run) -> tuple[np.ndarray, np.ndarray]:
    """(times s, rows of (y m, beta rad, speed m/s)) at a walk's VLOs."""
    recs = run.controller.planner.records
    tpl = run.controller.planner.template
    times = np.array([r.time for r in recs])
    return times, np.array([(r.y, r.beta, tpl.vlo_speed(r.energy, r.y)) for r in recs])


def template_only(ctl):
    """Plan with the walker template's deadbeat (no stabiliser)."""
    ctl.planner.stabiliser = None
    return ctl


def lqr_and_brake(ctl):
    """Answer a push with the return map's LQR and the landing brake (no push map)."""
    ctl.planner.push = None
    return ctl


def band(seeds, max_time: float, wrap) -> np.ndarray:
    """The largest deviation (y, beta, speed) of a VLO from the mean of the ones before,
    over the walks of noise seeds ``seeds`` (an iterable of ints)."""
    worst = np.zeros(3)
    for seed in seeds:
        _, states = vlo_states(walk(None, seed=seed, max_time=max_time, wrap=wrap))
        for k in range(max(BAND_FROM, SETTLE_REFERENCE), len(states)):
            ref = states[k - SETTLE_REFERENCE : k].mean(axis=0)
            worst = np.maximum(worst, np.abs(states[k] - ref))
    return worst


def mid_stance_time(wrap, seed: int, near: float = 5.0) -> float:
    """The time (s) of the VLO nearest ``near`` in the unpushed walk (the same until then)."""
    times, _ = vlo_states(walk(None, seed=seed, max_time=near + 1.0, wrap=wrap))
    return float(times[np.argmin(np.abs(times - near))])


def excursions(run, push, own: np.ndarray) -> np.ndarray:
    """Rows per VLO after ``push`` has ended (the first :data:`LISTED`): |y|, |beta|, |speed|
    deviation from the pre-push mean in band units (``own``), the energy over the
    pre-push mean (J) and the brake set at that VLO (cm; 0: none)."""
    times, states = vlo_states(run)
    energy = np.array([r.energy for r in run.controller.planner.records])
    before = times <= push.time
    ref = states[before][-SETTLE_REFERENCE:].mean(axis=0)
    e_ref = energy[before][-SETTLE_REFERENCE:].mean()
    brakes = dict(run.controller.push_brakes)
    after = np.flatnonzero(times > after_push(push))[:LISTED]
    return np.array([(*np.abs(states[k] - ref) / own, energy[k] - e_ref,
                      100.0 * brakes.get(float(times[k]), 0.0)) for k in after])  # fmt: skip


def print_excursions(rows: list[np.ndarray], impulse: float) -> None:
    """The seeds' mean of :func:`excursions`' rows."""
    mean = np.mean(rows, axis=0)
    print(f"{impulse:.0f} N s, mean over seeds per VLO after the push: "
          "|y|, |beta|, |speed| in bands; E - E_before (J); brake (cm)")  # fmt: skip
    for k, row in enumerate(mean, start=1):
        print(f"  {k}: " + "  ".join(f"{v:6.1f}" for v in row))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--first-seed", type=int, default=0, help="the seeds: this one on")
    ap.add_argument("--max-time", type=float, default=30.0)
    ap.add_argument("--template", action="store_true", help="the template's deadbeat instead")
    ap.add_argument("--no-push-map", action="store_true", help="the LQR and brake alone")
    ap.add_argument("--impulses", type=float, nargs="+", default=(5.0, 10.0, 20.0),
                    help="impulses (N s), in order; the excursions: the last's")  # fmt: skip
    ap.add_argument("--push-shifts", type=float, nargs="+", default=(0.0,),
                    help="push times (ms) from the mid-stance VLO, each per seed")  # fmt: skip
    args = ap.parse_args(argv)
    wrap = template_only if args.template else lqr_and_brake if args.no_push_map else None
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    own = band(seeds, args.max_time, wrap)
    print("band (y m, beta rad, speed m/s):", np.array2string(own, precision=5))
    print("per seed: status, recovery_strides, the count against the band above")
    mids = [mid_stance_time(wrap, seed) for seed in seeds]
    for impulse in args.impulses:
        for shift in args.push_shifts:
            counts, rows = [], []
            for seed, mid in zip(seeds, mids, strict=True):
                push = TorsoPush(impulse, mid + 1e-3 * shift)
                run = walk(None, seed=seed, max_time=push.time + 12.0, wrap=wrap, push=push)
                mine = push_summary_of(vlo_states(run), push, band=own)["recovery_strides"]
                counts.append((run.summary["status"], run.summary["push"]["recovery_strides"],
                               mine))  # fmt: skip
                rows.append(excursions(run, push, own))
            at = f" at {shift:+g} ms" if shift else ""
            print(f"{impulse:4.0f} N s{at}: " + ", ".join(f"{s}:{c}/{m}" for s, c, m in counts))
    print_excursions(rows, impulse)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
