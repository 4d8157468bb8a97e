"""The anchor's region of attraction: hops back to the nominal apex from a grid of starts.

The jointed leg in MuJoCo starts at an apex (height above the ground, forward speed) on a
grid around its nominal gait (target apex :data:`TARGET_APEX` m, :data:`TARGET_SPEED`
m/s, ``leg-sim hop``'s defaults), with the controller aiming at the nominal apex from the
first hop. Each rollout is scored by the hops it takes to return: the first apex from
which every later apex of the run is within :data:`HEIGHT_TOL` m and
:data:`SPEED_TOL` m/s of its target (true state above the ground the hop landed on, not
the estimate; the target is the controller's for that hop: the nominal one on level
ground, the stairs planner's on stairs), or ``-1`` with the run's status as the cause.
On a course with stairs (``--course``; its first segment must be flat) a third axis
moves the first nosing to each of ``--grid`` distances ahead of the start.

The template's basin at the same parameters (the SLIP fitted to the leg, the one-step
running deadbeat of :mod:`controllers.deadbeat.running` iterated on its own map) is
computed beside it (:mod:`leg_sim.commands.studies.basin_template`), and every start
the anchor needs more hops for than the template is charged to the part of the jointed
leg that first departs from the template in that run (:func:`cost_of`). ``--rerun``
hops the whole grid again with a part raised (the thrust limit, the hip and knee
drives, the sensing: :mod:`leg_sim.commands.studies.basin_reruns`) and measures how much
of the gap that part costs.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import tomllib

from leg_sim.commands.studies.basin_grid import (
    HEIGHT_TOL,
    SPEED_TOL,
    TARGET_APEX,
    TARGET_SPEED,
    grid_axes,
    hops_to_return,
)
from leg_sim.commands.studies.basin_reruns import RERUNS, changes_for, parse_reruns
from leg_sim.commands.studies.rollouts import ROLLOUT_LOCK, design_from, error_result
from leg_sim.studies.runner import StudySpec
from leg_sim.validation import InputError, check_int

HELP = "Region of attraction of the jointed leg (hops back to the nominal apex) vs the template's."
CHUNK_SIZE = 8
#: Seconds simulated per hop allowed (a hop takes about 0.53 s at the nominal gait).
SECONDS_PER_HOP = 0.8
#: What a run must show before it is charged to a part of the leg (the first that applies).
SWING_TOL = math.radians(1.0)  # rad, touchdown angle off its plan: the swing was late
FOOTHOLD_TOL = 0.02  # m, foot down off its planned foothold: it touched while folding
ESTIMATE_TOL = (0.005, 0.03)  # m, m/s: the apex estimate off the true apex
#: "plan limit": the controller's plan cannot reach the target in one hop (its push,
#: pull and leg-angle bounds, which the template deadbeat does not have; "thrust limit"
#: when the thrust force is what limits it). "stance model": the calibrated stance
#: model's next apex off the measured one (the leg's stance is not the template's: knee
#: and foot masses, the two springs, the dampers).
COSTS = (
    "thrust limit",
    "plan limit",
    "swing time",
    "knee fold",
    "estimator",
    "stance model",
    "other",
)
FLAT = {"name": "basin_flat", "segment": [{"kind": "flat", "length": 40.0}]}


def course_spec(path: str | None) -> dict:
    """The course as a spec dict: ``FLAT`` or the TOML file at ``path``."""
    if path is None:
        return dict(FLAT)
    p = Path(path)
    if not p.is_file():
        raise InputError(f"--course {path!r} is not a file.")
    try:
        spec = tomllib.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"--course {path!r} is not a course TOML ({exc}).") from None
    return spec


def has_stairs(spec: dict) -> bool:
    return any(s.get("kind") == "stairs" for s in spec.get("segment", []))


def with_nosing_at(spec: dict, distance: float) -> dict:
    """``spec`` with its first (flat) segment ``distance`` m long: the first nosing is
    ``distance`` ahead of the start."""
    segs = [dict(s) for s in spec["segment"]]
    if not segs or segs[0].get("kind") != "flat":
        raise InputError("--course with stairs must start with a flat segment (the run-in).")
    segs[0]["length"] = float(distance)
    return {**spec, "name": f"{spec.get('name', 'course')}_nosing_{distance:.3f}m", "segment": segs}


def cost_of(hops, start: tuple[float, float], apexes, until: int) -> str:
    """The first departure from the template in the hops before the return (``until``,
    1-based; -1: the whole run): the part of the jointed leg charged for it. ``start``
    and ``apexes``: the true (height m, speed m/s) before the first hop and after each."""
    n = len(hops) if until < 0 else min(len(hops), until)
    before = [start] + list(apexes)
    first = {}
    for k, h in enumerate(hops[:n]):
        true = before[k] if k < len(before) else (math.nan, math.nan)
        checks = {
            "thrust limit": h.saturated or "thrust-limited" in h.message,
            "plan limit": not h.feasible,
            "swing time": abs(h.touchdown_angle - h.alpha) > SWING_TOL,
            "knee fold": abs(h.foothold_x - h.predicted_foothold_x) > FOOTHOLD_TOL,
            "estimator": abs(h.apex_height - true[0]) > ESTIMATE_TOL[0]
            or abs(h.speed - true[1]) > ESTIMATE_TOL[1],
            "stance model": abs(h.measured_apex - h.fitted_apex) > HEIGHT_TOL
            or abs(h.measured_speed - h.fitted_speed) > SPEED_TOL,
        }
        for name, hit in checks.items():
            if hit and name not in first:
                first[name] = k
    return min(first, key=lambda c: (first[c], COSTS.index(c))) if first else "other"


def trial(task: dict) -> dict:
    """Hop from the task's apex toward the nominal one; hops to return and their cost."""
    from controllers.hopper.phases import PhaseGains
    from leg_sim.commands.hop import hop
    from leg_sim.terrain import Course

    target = (task["target_apex"], task["target_speed"])
    course = Course.from_dict(task["course"])
    with ROLLOUT_LOCK:
        try:
            run = hop(
                course,
                apex=task["height"],
                speed=task["speed"],
                seed=task["seed"],
                max_time=task["max_time"],
                gains=PhaseGains(target_apex=target[0], target_speed=target[1]),
                config_overrides=task.get("config") or None,
                leg_edit=design_from(task),
            )
        except Exception as exc:  # the start's failure cause, not fatal to the study
            return {**error_result(exc), "hops_to_return": -1, "cost": "other"}
    apexes, targets = true_apexes(run, course, target)
    n = hops_to_return(apexes, targets)
    return {
        "status": run.summary["status"],
        "hops_to_return": n,
        "apexes": [[h, v] for h, v in apexes],
        "targets": [[h, v] for h, v in targets],
        "cost": cost_of(run.controller.hops, (task["height"], task["speed"]), apexes, n),
    }


def true_apexes(run, course, nominal: tuple[float, float]):
    """The true (height above the landing ground m, speed m/s) of every apex of the run,
    and the controller's target for it (the stairs planner sets its own on stairs; the
    nominal one where the hop has no record)."""
    hops = run.controller.hops
    apexes, targets = [], []
    for k, e in enumerate(ev for ev in run.result.events if ev.kind == "apex"):
        h = hops[k] if k < len(hops) else None
        ground = h.foothold_ground if h is not None else math.nan
        if not math.isfinite(ground):
            ground = float(course.height(e.x))
        apexes.append((e.z - ground, e.vx))
        targets.append((h.target_apex, h.target_speed) if h is not None else nominal)
    return apexes, targets


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--course", default=None, help="course TOML (default: 40 m of flat ground)")
    p.add_argument("--grid", type=int, default=11, help="grid points per axis")
    p.add_argument("--max-hops", type=int, default=8, help="hops simulated from each start")
    p.add_argument(
        "--rerun",
        default="",
        help="hop the grid again with parts raised, to measure what each costs: "
        f"comma-separated subset of {', '.join(RERUNS)} (default: none)",
    )


def build(args: argparse.Namespace) -> StudySpec:
    n = check_int("--grid", args.grid, lo=2, hi=200)
    max_hops = check_int("--max-hops", args.max_hops, lo=2, hi=100)
    spec = course_spec(args.course)
    heights, speeds, distances = grid_axes(n)
    stairs = has_stairs(spec)
    courses = [with_nosing_at(spec, d) for d in distances] if stairs else [spec]
    reruns = parse_reruns(getattr(args, "rerun", ""))
    per_grid = len(courses) * n * n
    tasks = []
    for rerun in [None, *reruns]:
        design, config = changes_for(rerun) if rerun else ({}, {})
        for c, course in enumerate(courses):
            for i, h in enumerate(heights):
                for j, v in enumerate(speeds):
                    tasks.append(
                        {
                            "height": float(h),
                            "speed": float(v),
                            "index": [c, i, j],
                            "distance": float(distances[c]) if stairs else None,
                            "course": course,
                            "seed": args.seed + len(tasks) % per_grid,  # a rerun: the same noise
                            "target_apex": TARGET_APEX,
                            "target_speed": TARGET_SPEED,
                            "max_time": SECONDS_PER_HOP * max_hops,
                            "rerun": rerun,
                            "design": design,
                            "config": config,
                        }
                    )
    inputs = {
        "grid": n,
        "max_hops": max_hops,
        "course": spec,
        "seed": args.seed,
        "stairs": stairs,
        "reruns": reruns,
    }
    return StudySpec("basin", inputs, tasks, trial, args.chunk_size)


def summarize(spec: StudySpec, results: list) -> dict:
    from leg_sim.commands.studies.basin_template import compare

    return compare(spec, results)


def figures(out: Path, spec: StudySpec, results: list, summary: dict) -> list[Path]:
    from leg_sim.commands.studies.basin_template import draw

    return draw(Path(out), spec, results, summary)


def describe(summary: dict) -> str:
    a, t = summary["anchor_area_within"], summary["template_area_within"]
    lines = [
        f"basin area (m x m/s) within {summary['max_hops']} hops: anchor "
        f"{summary['anchor_area']:.4f}, template {summary['template_area']:.4f} of "
        f"{summary['grid_area']:.4f} gridded; within 1 hop: {a['1']:.4f} vs {t['1']:.4f}, "
        f"2 hops: {a['2']:.4f} vs {t['2']:.4f}",
        f"starts the anchor needs more hops for: {summary['n_anchor_worse']}; charged to: "
        + (", ".join(f"{k} {v}" for k, v in summary["cost_counts"].items()) or "-"),
    ]
    for name, r in summary.get("reruns", {}).items():
        confirmed = r["charge_confirmed_share"]
        parts = " and ".join(r["parts"])
        lines.append(
            f"rerun {name} ({parts} raised: {r['change']}): closes {r['n_worse_closed']} "
            f"of {r['n_anchor_worse']} slower starts, {100 * r['gap_share_closed']:.0f} % of "
            f"the {r['hop_gap']}-hop gap (its own gap {r['hop_gap_rerun']}); "
            f"{r['n_faster']} starts faster, {r['n_slower']} slower"
            + (
                f"; of the starts charged to the {parts}, {100 * confirmed:.0f} % closed"
                if confirmed is not None
                else ""
            )
        )
    lines.append(
        f"{summary['n_completed']}/{summary['n_trials']} starts in {summary['seconds']:.1f} s"
    )
    return "\n".join(lines)
