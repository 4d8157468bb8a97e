"""The basin's attribution by measurement: the same grid again with one part of the leg raised.

The first-departure rule (:func:`leg_sim.commands.studies.basin.cost_of`) names the part
of the jointed leg that first leaves the template in a run; on stairs it charges nearly
every slower start to the thrust limit, since the stairs planner pushes at saturation
from the first hop. A rerun settles it: every start is hopped again (the same seed) with
a part raised (``--rerun``, :data:`RERUNS`: the thrust, the hip and knee drives, the
sensing), and a start the anchor needed more hops for than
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

#: --rerun name -> the parts of the jointed leg (names of the basin's costs) it raises.
RERUNS = {
    "thrust": ("thrust limit",),
    "drives": ("swing time", "knee fold"),
    "estimator": ("estimator",),
}
#: Factor on the thrust force limit and the screw motors' current in the thrust rerun.
THRUST_RAISE = 2.0
#: Factor on the hip and knee motors' current limit (peak torque) in the drives rerun.
DRIVE_RAISE = 2.0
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

    ``thrust``: the thrust force limit (N) :data:`THRUST_RAISE` times the nominal leg's
    (the screw nut's travel grows to match) and the screw motors' current limit as much,
    so that neither the travel nor the motors bound the push at the nominal limit (their
    no-load speed is unchanged). ``drives``: the hip and knee motors' current limit, so
    their peak torque, :data:`DRIVE_RAISE` times (a faster swing and knee fold).
    ``estimator``: no sensor noise, so the apex estimate is off the true apex only by
    the flight estimate's own error.
    """
    if name == "thrust":
        from leg_sim.physics import leg_params, load_robot

        limit = float(leg_params(load_robot()).thrust_force_limit)
        return {"thrust_force_limit": THRUST_RAISE * limit, "screw_current_scale": THRUST_RAISE}, {}
    if name == "drives":
        return {"joint_current_scale": DRIVE_RAISE}, {}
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
    parts: tuple[str, ...],
) -> dict:
    """What raising ``parts`` does to the anchor's gap behind the template.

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
    mine = sum(charged_all[p] for p in parts)
    return {
        "parts": list(parts),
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
        # Of the starts charged to these parts, the share the rerun closed.
        "charge_confirmed_share": (sum(charged_closed[p] for p in parts) / mine if mine else None),
    }


__all__ = [
    "DRIVE_RAISE",
    "NO_NOISE",
    "RERUNS",
    "THRUST_RAISE",
    "attribute",
    "changes_for",
    "parse_reruns",
]
