"""Robustness of the jointed leg: success rate over seeded random courses, apex-estimate
noise and template parameter errors, with every failure's cause.

Usage::

    python scripts/robustness.py --out out/robustness [--trials 100] [--seed 0]
                                 [--studies stairs,rough,noise,params]

Studies (each ``--trials`` seeded trials; success = the hop run's status "completed"):

* ``stairs``: flat run-in, n up (rise 5-17 cm, tread 0.28-0.6 m, 3-8 steps), a landing,
  n down, flat run-out; the course is known to the controller.
* ``rough``: 8 m of rough ground (amplitude up to 5 cm, wavelength 0.3-1.0 m) between flats.
* ``noise``: the stairs courses again with the body state estimate (position sd ``sigma_x``
  m, velocity sd ``sigma_v`` m/s, from which the controller estimates its apex) at each
  noise level in ``NOISE_LEVELS``.
* ``params``: the stairs courses with the controller's template built from a leg whose
  spring stiffness (k1, k2) or masses (m1, m2, m3, segments) are off by +-10 % (the
  simulated leg is unchanged).

Files in ``--out``: ``trials.jsonl`` (one JSON object per finished trial, appended and
fsynced as it finishes, so a killed run keeps every finished trial) and ``summary.json``
(success rates and failure causes per study and level, rewritten atomically after each
trial). The heavy lifting is ``leg_sim.commands.hop.hop``, imported lazily.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

STUDIES = ("stairs", "rough", "noise", "params")
#: (sigma_x m, sigma_v m/s) of the body state estimate (the apex estimate's inputs).
NOISE_LEVELS = ((0.002, 0.01), (0.005, 0.03), (0.01, 0.05), (0.02, 0.1))
#: (stiffness factor, mass factor) of the controller's model of the leg.
PARAM_ERRORS = ((0.9, 1.0), (1.1, 1.0), (1.0, 0.9), (1.0, 1.1))
FAILURE_KEYS = ("trial", "course", "status", "end_x", "end_time", "message")
RISE = (0.05, 0.17)  # m
TREAD = (0.28, 0.6)  # m
ROUGH_AMPLITUDE = 0.05  # m, largest


def stairs_course(rng: np.random.Generator) -> dict:
    """A random up-and-down staircase as a course spec (TOML-shaped dict)."""
    rise = float(rng.uniform(*RISE))
    tread = float(rng.uniform(*TREAD))
    n = int(rng.integers(3, 9))
    return {
        "name": f"stairs_{rise * 100:.1f}cm_{tread * 100:.0f}cm_x{n}",
        "segment": [
            {"kind": "flat", "length": 2.5},
            {"kind": "stairs", "rise": rise, "tread": tread, "count": n},
            {"kind": "flat", "length": 1.5},
            {"kind": "stairs", "rise": -rise, "tread": tread, "count": n},
            {"kind": "flat", "length": 3.0},
        ],
    }


def rough_course(rng: np.random.Generator) -> dict:
    amp = float(rng.uniform(0.005, ROUGH_AMPLITUDE))
    wl = float(rng.uniform(0.3, 1.0))
    seed = int(rng.integers(0, 2**31))
    return {
        "name": f"rough_{amp * 100:.1f}cm_{wl:.2f}m",
        "segment": [
            {"kind": "flat", "length": 2.5},
            {"kind": "rough", "length": 8.0, "amplitude": amp, "wavelength": wl, "seed": seed},
            {"kind": "flat", "length": 3.0},
        ],
    }


@contextlib.contextmanager
def wrong_template(stiffness: float, mass: float):
    """Make the controller see a leg with stiffness and masses scaled (the physics unchanged).

    ``hop`` builds the controller from ``leg_sim.physics.leg_params(physics)``; this wraps that
    function for the duration. Yields a counter so the caller can check it was applied.
    """
    import leg_sim.physics as phys

    original = phys.leg_params
    used = Counter()

    def scaled(physics_or_model):
        leg = original(physics_or_model)
        used["calls"] += 1
        return dataclasses.replace(
            leg,
            k1=leg.k1 * stiffness,
            k2=leg.k2 * stiffness,
            m1=leg.m1 * mass,
            m2=leg.m2 * mass,
            m3=leg.m3 * mass,
            segment_mass=leg.segment_mass * mass,
        )

    phys.leg_params = scaled
    try:
        yield used
    finally:
        phys.leg_params = original


def trials(study: str, n: int, seed: int):
    """(level label, level dict, trial index, course spec) of every trial of ``study``."""
    courses = rough_course if study == "rough" else stairs_course
    levels = {"stairs": [("known", {})], "rough": [("known", {})]}.get(study)
    if study == "noise":
        levels = [(f"sx{sx:g}_sv{sv:g}", {"noise": (sx, sv)}) for sx, sv in NOISE_LEVELS]
    elif study == "params":
        levels = [(f"k{fk:g}_m{fm:g}", {"params": (fk, fm)}) for fk, fm in PARAM_ERRORS]
    for label, level in levels:
        for i in range(n):
            # The same course for trial i in every stairs-based study and level.
            rng = np.random.default_rng([seed, 1 if study == "rough" else 0, i])
            yield label, level, i, courses(rng)


def run_trial(spec: dict, level: dict, seed: int, max_time: float | None) -> dict:
    from leg_sim.commands.hop import hop
    from leg_sim.terrain import Course

    course = Course.from_dict(spec)
    overrides = {}
    if "noise" in level:
        sx, sv = level["noise"]
        overrides = {"noise_length": sx, "noise_rate": sv}
    ctx = wrong_template(*level["params"]) if "params" in level else contextlib.nullcontext()
    t0 = time.perf_counter()
    try:
        with ctx as used:
            run = hop(course, seed=seed, max_time=max_time, config_overrides=overrides)
    except Exception as exc:  # recorded as the trial's failure cause, not fatal to the study
        return {"status": "error", "message": f"{type(exc).__name__}: {exc}",
                "wall_time": time.perf_counter() - t0}  # fmt: skip
    s = run.summary
    out = {k: s.get(k) for k in ("status", "message", "end_x", "end_time", "distance", "hops")}
    out["wall_time"] = time.perf_counter() - t0
    if "params" in level and not (used and used["calls"]):
        out["status"], out["message"] = "not_applied", "the template error could not be injected"
    return out


def summarize(records: list[dict]) -> dict:
    """Success rate and failure causes per study and level."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["study"], r["level"]), []).append(r)
    table = []
    for (study, level), rs in groups.items():
        ok = sum(r["status"] == "completed" for r in rs)
        failed = [r for r in rs if r["status"] != "completed"]
        table.append(
            {
                "study": study,
                "level": level,
                "trials": len(rs),
                "completed": ok,
                "success_rate": ok / len(rs),
                "failure_causes": dict(Counter(r["status"] for r in failed)),
                "failures": [{k: r.get(k) for k in FAILURE_KEYS} for r in failed],
            }
        )  # fmt: skip
    return {"n_trials": len(records), "table": table}


def _append_line(path: Path, obj: dict) -> None:
    from leg_sim.commands.common import to_jsonable

    with open(path, "a") as fh:
        fh.write(json.dumps(to_jsonable(obj)) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def main(argv=None) -> dict:
    from leg_sim.fileio import write_json
    from leg_sim.validation import InputError, check_int, check_real

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--trials", type=int, default=100, help="trials per study and level")
    ap.add_argument("--seed", type=int, default=0, help="course seed (and sensor-noise seed base)")
    ap.add_argument("--studies", default=",".join(STUDIES), help="comma-separated subset")
    ap.add_argument("--max-time", type=float, default=None, help="simulated time limit per run, s")
    args = ap.parse_args(argv)
    try:
        n = check_int("--trials", args.trials, lo=1, hi=100_000)
        seed = check_int("--seed", args.seed, lo=0, hi=2**32 - 1)
        if args.max_time is not None:
            check_real("--max-time", args.max_time, lo=0.0, lo_open=True, hi=1e4)
        studies = [s.strip() for s in args.studies.split(",") if s.strip()]
        bad = [s for s in studies if s not in STUDIES]
        if bad or not studies:
            raise InputError(
                f"--studies must name some of {', '.join(STUDIES)}, got {args.studies!r}."
            )
        args.out.mkdir(parents=True, exist_ok=True)
        jsonl = args.out / "trials.jsonl"
        jsonl.write_text("")  # a fresh run; every finished trial is appended
    except (InputError, OSError) as exc:
        print(f"robustness: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None

    records: list[dict] = []
    summary: dict = {}
    t_start = time.perf_counter()
    todo = [(s, *t) for s in studies for t in trials(s, n, seed)]
    for k, (study, label, level, i, spec) in enumerate(todo):
        res = run_trial(spec, level, seed=seed + i, max_time=args.max_time)
        rec = {
            "study": study,
            "level": label,
            "trial": i,
            "course": spec["name"],
            "spec": spec,
            **res,
        }
        records.append(rec)
        _append_line(jsonl, rec)
        summary = summarize(records)
        summary.update(seed=seed, trials_per_level=n, studies=studies, finished=k + 1 == len(todo))
        summary["seconds"] = time.perf_counter() - t_start
        write_json(args.out / "summary.json", summary)
        print(f"[{k + 1}/{len(todo)}] {study} {label} #{i} {spec['name']}: {res['status']} "
              f"at x = {res.get('end_x')}", file=sys.stderr, flush=True)  # fmt: skip
    for row in summary.get("table", []):
        causes = ", ".join(f"{c} {m}" for c, m in row["failure_causes"].items()) or "-"
        print(f"{row['study']:7s} {row['level']:14s} {row['completed']:4d}/{row['trials']:<4d} "
              f"{100 * row['success_rate']:5.1f} %  failures: {causes}")  # fmt: skip
    return summary


if __name__ == "__main__":
    main()
