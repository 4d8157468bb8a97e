"""The knee fold's terrain checks of a flight as compiled kernels
(:func:`controllers.hopper.commands.fold_clear`, :func:`~controllers.hopper.commands.fold_for`).

Phase IIa asks every control call whether the sole is above the terrain behind it
(the sole from the torso estimate and the encoders, the highest ground just before the
stair edges within a shank's length behind it); in Python, through the map's queries,
that costs several microseconds a call. :func:`fold_clear` is that arithmetic and those
comparisons in the same order (the same bits, the same answer): the edges strictly
between the two bounds, which is what the map's ``bisect`` range over its sorted edges
selects, and their highest height as ``max`` keeps it (the first of equals, a NaN only
where ``max`` would keep one). :func:`fold_for` is the liftoff's choice of fold (an edge
within a distance, an edge going up ahead). ``tests/test_fold_kernels.py`` checks both
against the :class:`~controllers.stairs.terrain_map.TerrainMap` queries they replace and
against their ``py_func``.

``edges`` (e,): the map's sorted stair edges (m); ``sides`` (e, 2): its heights just
before and after each (m). Units: m, rad.
"""

from __future__ import annotations

import math

from numba import njit

from controllers.hopper.kinematics_kernels import sole_xz


@njit(cache=True)
def fold_clear(joint_pos, body_pos, lengths, edges, sides, clearance):  # pragma: no cover
    """Is the sole higher than ``clearance`` (m) above the highest ground just before the
    edges in the shank's length behind it? ``joint_pos``: hip, upper spring, knee, lower
    spring (rad, m); ``body_pos``: the hip's x, z (m); ``lengths``: the leg's design array
    (:attr:`~controllers.hopper.kinematics.LegKinematics.design`: the upper and lower
    segment's lengths first). No edge there: True unless the sole's height is NaN."""
    fx, fz = sole_xz(joint_pos, body_pos, lengths)
    lo = fx - lengths[1]
    top = -math.inf
    found = False
    for i in range(edges.size):
        e = edges[i]
        if lo < e and e < fx:
            h = sides[i, 0]
            if not found:
                top = h
                found = True
            elif h > top:
                top = h
    return fz > top + clearance


@njit(cache=True)
def fold_for(edges, sides, x, within, ahead):  # pragma: no cover - compiled
    """Does the flight after a liftoff at hip ``x`` (m) need the full fold: an edge closer
    than ``within`` (m) to ``x``, or an edge in [``x``, ``x + ahead``) going up?"""
    for i in range(edges.size):
        if abs(edges[i] - x) < within:
            return True
    stop = x + ahead
    for i in range(edges.size):
        e = edges[i]
        if e >= x and e < stop and sides[i, 1] > sides[i, 0]:
            return True
    return False
