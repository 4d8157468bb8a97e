"""The ground as the rollout loop reads it: a course's height function and end, and the
heights sampled on a fine grid for fast scalar look-ups (fall check, contact interrupt).

A course is any object with ``height(x)`` (m, vectorised over x) and optionally an end
(``end_x``, ``length`` or ``x_end``; a number or a method); none given means flat ground
at z = 0 without end.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

#: Spacing of the sampled ground heights, m.
GROUND_SAMPLE = 0.005


def course_height(course: Any) -> Callable[[Any], Any]:
    """The course's height function ``h(x)`` (m); flat z = 0 for a course without one."""
    h = getattr(course, "height", None)
    if h is None:
        return lambda x: 0.0 * np.asarray(x, dtype=float)
    return h


def course_end(course: Any) -> float | None:
    """Where the course ends (m): its ``end_x``, ``length`` or ``x_end``; None if none."""
    for attr in ("end_x", "length", "x_end"):
        v = getattr(course, attr, None)
        if callable(v):
            v = v()
        if v is not None:
            return float(v)
    return None


class GroundLookup(NamedTuple):
    """``at(x)``: the sampled ground height (m) nearest to ``x``; ``highest``: the highest
    sample (m); ``samples`` (m), ``x_lo`` (m, the first sample's x) and ``inv_dx`` (1/m):
    the grid ``at`` reads, for a compiled look-up of the same sample
    (:func:`leg_sim.rollout_kernels.ground_sample`)."""

    at: Callable[[float], float]
    highest: float
    samples: np.ndarray
    x_lo: float
    inv_dx: float


def ground_lookup(
    height: Callable[[Any], Any], x_lo: float, x_hi: float, dx: float = GROUND_SAMPLE
) -> GroundLookup:
    """The ground sampled every ``dx`` (m) on [x_lo, x_hi]: ``at(x)`` returns the sample
    nearest to ``x`` (clamped to the ends), a Python float from a list, so one look-up
    costs well under a microsecond."""
    xs = x_lo + dx * np.arange(int(math.ceil((x_hi - x_lo) / dx)) + 1)
    table = np.asarray(height(xs), dtype=float).tolist()
    last = len(table) - 1
    inv = 1.0 / dx

    def ground_at(x: float) -> float:
        i = int((x - x_lo) * inv + 0.5)
        return table[0 if i < 0 else (last if i > last else i)]

    return GroundLookup(ground_at, max(table), np.array(table), x_lo, inv)
