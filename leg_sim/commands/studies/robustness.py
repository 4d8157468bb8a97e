"""Robustness of the jointed leg: success over seeded random courses, apex-estimate noise
and template parameter errors, with every failure's cause.

Rows (each ``--trials`` seeded trials; success = the hop run's status "completed"):

* ``stairs``: flat run-in, n up (rise 5-17 cm, tread 0.28-0.6 m, 3-8 steps), a landing,
  n down, flat run-out; the course is known to the controller.
* ``rough``: 8 m of rough ground (amplitude up to 5 cm, wavelength 0.3-1.0 m) between flats.
* ``noise``: the stairs courses again with the body state estimate (position sd ``sigma_x``
  m, velocity sd ``sigma_v`` m/s, from which the controller estimates its apex) at each
  noise level in :data:`NOISE_LEVELS`; the same sds are on the joint encoders' lengths
  and rates too (the springs' and the screw's travels, every joint's rate).
* ``noise_body`` (run only when named): as ``noise`` with the body state's noise alone, the
  joint encoders keeping their own (which parts of the row's noise stop the leg).
* ``params``: the stairs courses with the controller's template built from a leg whose
  spring stiffness (k1, k2) or masses (m1, m2, m3, segments) are off by +-10 % (the
  simulated leg is unchanged).

Trial i of every stairs-based row hops the same course (seeded by ``[seed, 0, i]``) with
sensor-noise seed ``seed + i``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
from collections import Counter
from pathlib import Path

import numpy as np

from leg_sim.commands.studies.rollouts import ROLLOUT_LOCK, error_result, kept_summary
from leg_sim.studies.runner import StudySpec
from leg_sim.validation import InputError, check_int, check_real

HELP = "Success rate of the leg over random stairs, rough ground, noise and model errors."
CHUNK_SIZE = 10
STUDIES = ("stairs", "rough", "noise", "params", "noise_body")
#: The rows run when ``--studies`` is not given.
DEFAULT_STUDIES = ("stairs", "rough", "noise", "params")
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
    """8 m of random rough ground between flats as a course spec."""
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


def course_for(study: str, seed: int, i: int) -> dict:
    """Trial ``i``'s course: the same for trial i in every stairs-based row and level."""
    rng = np.random.default_rng([seed, 1 if study == "rough" else 0, i])
    return rough_course(rng) if study == "rough" else stairs_course(rng)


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


def levels(study: str) -> list[tuple[str, dict]]:
    """(label, level) of every level of one row kind."""
    if study in ("noise", "noise_body"):
        only = {"body_only": True} if study == "noise_body" else {}
        return [(f"sx{sx:g}_sv{sv:g}", {"noise": [sx, sv], **only}) for sx, sv in NOISE_LEVELS]
    if study == "params":
        return [(f"k{fk:g}_m{fm:g}", {"params": [fk, fm]}) for fk, fm in PARAM_ERRORS]
    return [("known", {})]


def noise_overrides(sx: float, sv: float, body_only: bool = False) -> dict:
    """The rollout config overrides of a noise level: position sd ``sx`` (m) and velocity
    sd ``sv`` (m/s) on the joint encoders' lengths and rates, which the body state follows,
    or (``body_only``) on the body state alone."""
    if body_only:
        return {"noise_body_length": sx, "noise_body_rate": sv}
    return {"noise_length": sx, "noise_rate": sv}


def run_trial(spec: dict, level: dict, seed: int, max_time: float | None) -> dict:
    """Hop course ``spec`` at ``level`` (noise, template error); the run's outcome."""
    from leg_sim.commands.hop import hop
    from leg_sim.terrain import Course

    overrides = {}
    if "noise" in level:
        overrides = noise_overrides(*level["noise"], body_only=bool(level.get("body_only")))
    ctx = wrong_template(*level["params"]) if "params" in level else contextlib.nullcontext()
    with ROLLOUT_LOCK:
        try:
            with ctx as used:
                run = hop(
                    Course.from_dict(spec), seed=seed, max_time=max_time, config_overrides=overrides
                )
        except Exception as exc:  # the trial's failure cause, not fatal to the study
            return error_result(exc)
    out = kept_summary(run.summary)
    if "params" in level and not (used and used["calls"]):
        out["status"], out["message"] = "not_applied", "the template error could not be injected"
    return out


def trial(task: dict) -> dict:
    """The study's trial function (one task of :func:`tasks`)."""
    return run_trial(task["spec"], task["level_spec"], task["seed"], task["max_time"])


def tasks(studies: list[str], n: int, seed: int, max_time: float | None) -> list[dict]:
    """Every trial of the named rows, in order."""
    out = []
    for study in studies:
        for label, level in levels(study):
            for i in range(n):
                spec = course_for(study, seed, i)
                out.append(
                    {
                        "study": study,
                        "level": label,
                        "level_spec": level,
                        "trial": i,
                        "course": spec["name"],
                        "spec": spec,
                        "seed": seed + i,
                        "max_time": max_time,
                    }
                )
    return out


#: The two-sided 95% quantile of the standard normal, for :func:`wilson_interval`.
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval (fractions, default 95%) of a success rate of
    ``successes`` in ``trials``: at n = 100 a row's rate is known to about +-4 points, so a
    threshold such as 95% is judged by the interval, not the rate alone."""
    n = check_int("trials", trials, lo=1)
    k = check_int("successes", successes, lo=0, hi=n)
    p, zz = k / n, z * z
    centre = (p + zz / (2 * n)) / (1 + zz / n)
    half = z * ((p * (1 - p) / n + zz / (4 * n * n)) ** 0.5) / (1 + zz / n)
    # At k = 0 (k = n) the bound is 0 (1) exactly; the formula leaves round-off there.
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def rate_text(row: dict) -> str:
    """A summary row's rate and its 95% interval, in percent (``95.0 % (89.0-97.9)``)."""
    lo, hi = row["success_interval_95"]
    return f"{100 * row['success_rate']:5.1f} % ({100 * lo:.1f}-{100 * hi:.1f})"


def row_text(row: dict) -> str:
    """One summary row as a line: row, level, completed of trials, rate and interval, causes."""
    causes = ", ".join(f"{c} {m}" for c, m in row["failure_causes"].items()) or "-"
    return (
        f"{row['study']:7s} {row['level']:14s} {row['completed']:4d}/"
        f"{row['trials']:<4d} {rate_text(row)}  failures: {causes}"
    )


def summarize_records(records: list[dict]) -> dict:
    """Success rate, its 95% Wilson interval (``success_interval_95``, fractions) and
    failure causes per row and level (records: task keys + result)."""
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
                "success_interval_95": list(wilson_interval(ok, len(rs))),
                "failure_causes": dict(Counter(r["status"] for r in failed)),
                "failures": [{k: r.get(k) for k in FAILURE_KEYS} for r in failed],
            }
        )
    return {"n_trials": len(records), "table": table}


def parse_studies(text: str) -> list[str]:
    """``--studies``: a comma-separated subset of :data:`STUDIES`."""
    studies = [s.strip() for s in text.split(",") if s.strip()]
    if not studies or [s for s in studies if s not in STUDIES]:
        raise InputError(f"--studies must name some of {', '.join(STUDIES)}, got {text!r}.")
    return studies


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trials", type=int, default=100, help="trials per row and level")
    p.add_argument("--studies", default=",".join(DEFAULT_STUDIES),
                   help=f"comma-separated subset of {', '.join(STUDIES)}")  # fmt: skip
    p.add_argument("--max-time", type=float, default=None, help="simulated time limit per run, s")


def build(args: argparse.Namespace) -> StudySpec:
    n = check_int("--trials", args.trials, lo=1, hi=100_000)
    if args.max_time is not None:
        check_real("--max-time", args.max_time, lo=0.0, lo_open=True, hi=1e4)
    studies = parse_studies(args.studies)
    inputs = {"trials": n, "studies": studies, "seed": args.seed, "max_time": args.max_time}
    return StudySpec(
        "robustness", inputs, tasks(studies, n, args.seed, args.max_time), trial, args.chunk_size
    )


def _records(spec: StudySpec, results: list) -> list[dict]:
    keep = ("study", "level", "trial", "course")
    return [
        {**{k: t[k] for k in keep}, **r}
        for t, r in zip(spec.tasks, results, strict=True)
        if r is not None
    ]


def summarize(spec: StudySpec, results: list) -> dict:
    s = summarize_records(_records(spec, results))
    s.pop("n_trials")
    s.update(
        seed=spec.inputs["seed"],
        trials_per_level=spec.inputs["trials"],
        studies=spec.inputs["studies"],
    )
    return s


def figures(out: Path, spec: StudySpec, results: list, summary: dict) -> list[Path]:
    from leg_sim.commands.studies.figures import success_bars

    rows = [
        (f"{r['study']} {r['level']}", r["success_rate"], r["trials"]) for r in summary["table"]
    ]
    return [success_bars(Path(out) / "success_rate.png", rows, "Robustness of the jointed leg")]


def describe(summary: dict) -> str:
    lines = [row_text(row) for row in summary.get("table", [])]
    lines.append(
        f"{summary['n_completed']}/{summary['n_trials']} trials in "
        f"{summary['seconds']:.1f} s ({summary['workers']} workers, {summary['backend']})"
    )
    return "\n".join(lines)
