"""The basin's attribution by measurement: the same grid again with one part of the leg raised.

The first-departure rule (:func:`leg_sim.commands.studies.basin.cost_of`) names the part
of the jointed leg that first leaves the template in a run; on stairs it charges nearly
every slower start to the thrust limit, since the stairs planner pushes at saturation
from the first hop. A rerun settles it: every start is hopped again with that part
raised (``--rerun``, :data:`RERUNS`), and a start the anchor needed more hops for than
the template is *closed* by the rerun when the raised leg needs no more than the
template. Per rerun the summary gives how many of the slower starts it closes, how many
it speeds up or slows down, the share of the hop gap it removes (a failed start counts
``max_hops + 1`` hops), and, for each part the first-departure rule charged, how many of
those charged starts the rerun closed (so "thrust limit" charges are confirmed only as
far as raising the thrust limit closes them).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

#: --rerun name -> the part raised and how: leg design changes (``LegDesign`` fields, set
#: from the nominal leg by :func:`changes_for`) and rollout config overrides.
RERUNS = {
    "thrust": "thrust limit",
    "estimator": "estimator",
}
#: Sensor noise of the estimator rerun: none (the hop command's noise keys).
NO_NOISE = {"noise_angle": 0.0, "noise_length": 0.0, "noise_rate": 0.0, "noise_force": 0.0}


def parse_reruns(text: str | None) -> list[str]:
    """``--rerun``: a comma-separated subset of :data:`RERUNS` (empty: none)."""
    from leg_sim.validation import InputError

    names = [s.strip() for s in (text or "").split(",") if s.strip()]
    bad = [n for n in names if n not in RERUNS]
    if bad or len(set(names)) != len(names):
        raise InputError(f"--rerun must name some of {', '.join(RERUNS)} once each, got {text!r}.")
    return names


def changes_for(name: str) -> tuple[dict, dict]:
    """(leg design changes, rollout config overrides) of rerun ``name``.

    ``thrust``: the thrust force limit (N) raised from the screw nut's travel times k1 to
    the screw motors' peak force (the nut's travel grows to match; the motors' current
    limit then bounds the push). ``estimator``: no sensor noise, so the apex estimate is
    off the true apex only by the flight estimate's own error.
    """
    if name == "thrust":
        from leg_sim.physics import leg_params, load_robot

        leg = leg_params(load_robot())
        return {"thrust_force_limit": float(leg.screw_force)}, {}
    if name == "estimator":
        return {}, dict(NO_NOISE)
    raise KeyError(name)


def _hops(h: int, max_hops: int) -> int:
    """Hops to return with a failure counted as one more than the run allowed."""
    return h if h >= 1 else max_hops + 1


def attribute(
    nominal: np.ndarray,
    rerun: np.ndarray,
    template: np.ndarray,
    charged: np.ndarray,
    max_hops: int,
    part: str,
) -> dict:
    """What raising ``part`` does to the anchor's gap behind the template.

    ``nominal``, ``rerun``: anchor hops to return (-1 failed, -2 missing), shape
    (slices, n, n); ``template``: (n, n); ``charged``: the first-departure part of each
    nominal start (same shape as ``nominal``, "" where not charged). Counts of faster
    and slower starts are over every start; the gaps are hops behind the template summed
    over the starts the template returns from: ``hop_gap`` the nominal leg's,
    ``hop_gap_closed`` the part of it the rerun removes, ``hop_gap_rerun`` the raised
    leg's own (a rerun can also open gaps elsewhere)."""
    worse = closed = faster = slower = 0
    gap = gap_closed = gap_rerun = 0
    charged_closed: Counter = Counter()
    charged_all: Counter = Counter()
    for idx in np.ndindex(nominal.shape):
        a, r = int(nominal[idx]), int(rerun[idx])
        t = int(template[idx[1:]])
        if a == -2 or r == -2:
            continue
        a_h, r_h = _hops(a, max_hops), _hops(r, max_hops)
        faster += r_h < a_h
        slower += r_h > a_h
        if t >= 1:
            gap_rerun += max(0, r_h - t)
        if t < 1 or a_h <= t:
            continue
        worse += 1
        cause = str(charged[idx])
        charged_all[cause] += 1
        gap += a_h - t
        gap_closed += max(0, a_h - max(r_h, t))
        if r_h <= t:
            closed += 1
            charged_closed[cause] += 1
    return {
        "part": part,
        "n_anchor_worse": worse,
        "n_worse_closed": closed,
        "n_faster": faster,
        "n_slower": slower,
        "hop_gap": gap,
        "hop_gap_closed": gap_closed,
        "gap_share_closed": gap_closed / gap if gap else 0.0,
        "hop_gap_rerun": gap_rerun,
        "charged_closed": {c: charged_closed[c] for c in charged_all},
        "charged": dict(charged_all),
        "charge_confirmed_share": (
            charged_closed[part] / charged_all[part] if charged_all[part] else None
        ),
    }


__all__ = ["NO_NOISE", "RERUNS", "attribute", "changes_for", "parse_reruns"]
