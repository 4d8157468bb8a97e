"""Robustness of the jointed leg: success rate over seeded random courses, apex-estimate
noise and template parameter errors, with every failure's cause.

Usage::

    python scripts/robustness.py --out out/robustness [--trials 100] [--seed 0]
                                 [--studies stairs,rough,noise,params] [--levels LABELS]

One row alone, with more trials: ``--studies noise --levels sx0.02_sv0.1 --trials 1000``
(trial i is the same course and seed whatever the trial count).

Studies (each ``--trials`` seeded trials; success = the hop run's status "completed"):

* ``stairs``: flat run-in, n up (rise 5-17 cm, tread 0.28-0.6 m, 3-8 steps), a landing,
  n down, flat run-out; the course is known to the controller.
* ``rough``: 8 m of rough ground (amplitude up to 5 cm, wavelength 0.3-1.0 m) between flats.
* ``noise``: the stairs courses again with the body state estimate (position sd ``sigma_x``
  m, velocity sd ``sigma_v`` m/s, from which the controller estimates its apex) at each
  noise level in ``NOISE_LEVELS`` (the same sds on the joint encoders' lengths and rates).
* ``params``: the stairs courses with the controller's template built from a leg whose
  spring stiffness (k1, k2) or masses (m1, m2, m3, segments) are off by +-10 % (the
  simulated leg is unchanged).
* ``noise_body`` (only when named): the ``noise`` row with the body state's noise alone
  (the joint encoders keep their own).

Files in ``--out``: ``trials.jsonl`` (one JSON object per finished trial, appended and
fsynced as it finishes, so a killed run keeps every finished trial) and ``summary.json``
(success rates and failure causes per study and level, rewritten atomically after each
trial). The courses, levels and the trial itself are
:mod:`leg_sim.commands.studies.robustness`'s, the study ``leg-sim study robustness`` runs
in resumable chunks on a process pool or a Dask cluster; this script runs the same trials
one after another into the files above.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from leg_sim.commands.studies.robustness import (  # noqa: F401  (re-exported for scripts)
    DEFAULT_STUDIES,
    FAILURE_KEYS,
    NOISE_LEVELS,
    PARAM_ERRORS,
    STUDIES,
    course_for,
    levels,
    parse_studies,
    rough_course,
    row_text,
    run_trial,
    stairs_course,
    wrong_template,
)
from leg_sim.commands.studies.robustness import summarize_records as summarize


def trials(study: str, n: int, seed: int, only: set[str] | None = None):
    """(level label, level dict, trial index, course spec) of every trial of ``study``
    (of its levels labelled in ``only`` when given)."""
    for label, level in levels(study):
        if only is not None and label not in only:
            continue
        for i in range(n):
            yield label, level, i, course_for(study, seed, i)


def _parse_levels(text: str | None, studies: list[str]) -> set[str] | None:
    """``--levels``: labels of levels of the chosen studies (None: every level)."""
    from leg_sim.validation import InputError

    if text is None:
        return None
    known = {label for s in studies for label, _ in levels(s)}
    only = {t.strip() for t in text.split(",") if t.strip()}
    if not only or only - known:
        raise InputError(f"--levels must name some of {', '.join(sorted(known))}, got {text!r}.")
    return only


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
    ap.add_argument("--studies", default=",".join(DEFAULT_STUDIES),
                    help=f"comma-separated subset of {', '.join(STUDIES)}")  # fmt: skip
    ap.add_argument("--max-time", type=float, default=None, help="simulated time limit per run, s")
    ap.add_argument(
        "--levels", default=None, help="comma-separated level labels to run (default: all)"
    )
    args = ap.parse_args(argv)
    try:
        n = check_int("--trials", args.trials, lo=1, hi=100_000)
        seed = check_int("--seed", args.seed, lo=0, hi=2**32 - 1)
        if args.max_time is not None:
            check_real("--max-time", args.max_time, lo=0.0, lo_open=True, hi=1e4)
        studies = parse_studies(args.studies)
        only = _parse_levels(args.levels, studies)
        args.out.mkdir(parents=True, exist_ok=True)
        jsonl = args.out / "trials.jsonl"
        jsonl.write_text("")  # a fresh run; every finished trial is appended
    except (InputError, OSError) as exc:
        print(f"robustness: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None

    records: list[dict] = []
    summary: dict = {}
    t_start = time.perf_counter()
    todo = [(s, *t) for s in studies for t in trials(s, n, seed, only)]
    for k, (study, label, level, i, spec) in enumerate(todo):
        t0 = time.perf_counter()
        res = run_trial(spec, level, seed=seed + i, max_time=args.max_time)
        res["wall_time"] = time.perf_counter() - t0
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
        print(
            f"[{k + 1}/{len(todo)}] {study} {label} #{i} {spec['name']}: {res['status']} "
            f"at x = {res.get('end_x')}",
            file=sys.stderr,
            flush=True,
        )
    for row in summary.get("table", []):
        print(row_text(row))
    return summary


if __name__ == "__main__":
    main()
