"""The known course map's queries, compiled: the map's sample grid (origin and spacing, in
one place), ground heights from the reset table, level runs, stair-edge distances, the
rise ahead and the foothold check. The stairs planner (:mod:`controllers.stairs.planner`)
and its compiled search (:mod:`controllers.stairs.search`) both call these.

The table holds the map's height every :data:`MAP_SPACING` from :data:`MAP_ORIGIN`; a
height is known where a cell is level (its two samples equal), in a cell holding one
clean stair step (``steps``: cell start, a, b, cell end, left, right height; the left
level on [start, a], the right one on [b, end]) and at the points the map itself was
asked for (``known_x`` sorted, ``known_h``). Edges: sorted stair edges (m) with
``sides`` the map's height 1 cm before and after each. Units: m, m/s, rad.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The reset table's first sample (m) and its spacing (m).
MAP_ORIGIN = -5.0
MAP_SPACING = 0.005
#: Samples per metre (1 / MAP_SPACING).
MAP_RATE = 200.0
#: End (m, exclusive) of the reset table.
MAP_END = 205.0
#: Table cells whose two samples are equal are taken as level ground (exact on flat and
#: stairs courses, whose features are far wider than a cell); a query this close (in
#: cells) to a sample, or in an unequal cell, needs another answer.
CELL_EDGE = 1e-6
#: Height (m) above a foothold's ground from which the ground beside an edge counts as a
#: riser up (map round-off is far smaller; the lowest stair rise far larger).
RISER_TOLERANCE = 1e-3


@njit(cache=True)
def map_position(x):
    """Position of ``x`` (m) in the reset table, in samples from its first."""
    return (x - MAP_ORIGIN) * MAP_RATE


def table_points() -> np.ndarray:
    """The x (m) of the reset table's samples."""
    return np.arange(MAP_ORIGIN, MAP_END, MAP_SPACING)


@njit(cache=True)
def bisect_left(a, x):
    """Python's ``bisect.bisect_left`` on the sorted array ``a``."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def bisect_right(a, x):
    """Python's ``bisect.bisect_right`` on the sorted array ``a``."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def table_height(x, table, step_index, steps):
    """(known, ground height m) at ``x`` (m) from the table and its clean steps (module
    doc); known False where the table cannot tell (then :func:`known_height`)."""
    n = table.size
    u = map_position(x)
    if not (u >= 0.0 and u < n):
        return False, math.nan
    i = int(u)
    f = u - i
    if i < n - 1 and CELL_EDGE < f < 1.0 - CELL_EDGE:
        level = table[i]
        if level == table[i + 1]:
            return True, level
    k = step_index[i]
    if k >= 0:
        if steps[k, 0] <= x <= steps[k, 1]:
            return True, steps[k, 4]
        if steps[k, 2] <= x <= steps[k, 3]:
            return True, steps[k, 5]
    return False, math.nan


@njit(cache=True)
def known_height(x, known_x, known_h):
    """(known, ground height m) at ``x`` (m) among the points the map itself was asked for.
    Kept apart from :func:`table_height` (callers ask it only where the table cannot
    tell): the table lookup then compiles into its callers' loops, about 40 % faster."""
    j = bisect_left(known_x, x)
    if j < known_x.size and known_x[j] == x:
        return True, known_h[j]
    return False, math.nan


@njit(cache=True)
def level_between(x0, x1, table, run_end):
    """(level, height m): whether the table is level from the cell of ``x0`` to that of
    ``x1`` (m), and its height there."""
    i0 = int(map_position(x0))
    i1 = int(map_position(x1)) + 1
    if map_position(x0) < 0.0 or i1 >= run_end.size or run_end[i0] < i1:
        return False, math.nan
    return True, table[i0]


@njit(cache=True)
def edge_distance(x, edges):
    """Distance (m) from ``x`` to the nearest stair edge (inf without edges)."""
    i = bisect_left(edges, x)
    d = math.inf
    if i < edges.size:
        d = abs(edges[i] - x)
    if i > 0:
        d = min(d, abs(edges[i - 1] - x))
    return d


@njit(cache=True)
def approach_rise(x, edges, sides, span, reserve):
    """Rise (m) of the first stair edge within ``span`` (m) ahead of ``x`` when it goes up,
    plus ``reserve`` (m); 0 otherwise: approaching stairs up, the apex is built up over
    the run-up (the thrust adds only so much energy per stance)."""
    i = bisect_right(edges, x)
    if i >= edges.size or not edges[i] < x + span:
        return 0.0
    rise = max(0.0, sides[i, 1] - sides[i, 0])
    return rise + reserve if rise > 0.0 else 0.0


@njit(cache=True)
def foothold_ok(
    fx, alpha, ground, apex_x, apex_z, speed, edges, sides, margin, clearance, l0, gravity
):
    """Is the foothold ``fx`` (m) on ``ground`` (m) with the leg at ``alpha`` (rad) safe
    from the apex (``apex_x``, ``apex_z`` m, ``speed`` m/s)? Away from every stair edge
    by the nosing margin, the foot's phase-III path above every edge it crosses and the
    straight leg above the nosings it spans, by the leg clearance, and a foot behind the
    hip (``alpha`` past the vertical) on the tread under the apex or a higher one unless
    drifting back (``speed`` is signed; the foot's path is checked moving forward only):
    ``margin``, ``clearance`` (m) the gains', ``l0`` (m) the straight leg's length,
    ``gravity`` (m/s^2)."""
    if edges.size == 0:
        return True
    if edge_distance(fx, edges) < margin:
        return False
    i_fx = bisect_left(edges, fx)  # edges below fx: edges[:i_fx]
    reach = l0 * math.cos(alpha)
    for j in range(bisect_right(edges, fx - 0.6), i_fx):
        if speed <= 0.0:
            break
        tt = (edges[j] - reach - apex_x) / speed
        if tt < 0.0:
            continue
        foot_z = apex_z - 0.5 * gravity * tt * tt - l0 * math.sin(alpha)
        if foot_z < max(sides[j, 0], sides[j, 1]) + clearance:
            return False
    hip_x = fx - l0 * math.cos(alpha)
    for j in range(bisect_right(edges, hip_x), i_fx):
        leg_z = ground + (fx - edges[j]) * math.tan(alpha)
        if leg_z < max(sides[j, 0], sides[j, 1]) + clearance:
            return False
    if reach < 0.0 and speed >= 0.0:
        # A foot behind the hip (alpha past the vertical) of a leg not drifting back stays
        # on the tread under the apex or a higher one: below a riser between it and the
        # apex, the stance rotates the compressed leg forward and its shank onto that
        # riser's nosing (the straight leg at touchdown clears the nosing by far).
        # Drifting back (``speed`` < 0), a foot ahead of the hip would only speed the
        # drift up: braking behind the hip is the way out, whatever the tread.
        for j in range(i_fx, bisect_left(edges, apex_x)):
            if max(sides[j, 0], sides[j, 1]) > ground + RISER_TOLERANCE:
                return False
    return True


@njit(cache=True)
def sweep_clearance(fx, ground, ahead, length, edges, sides, foot_radius, shank_radius):
    """Clearance (m) of the stance leg from the nosing of a riser up just ahead of the
    foothold ``fx`` on ``ground`` (m), inf without one: the straight leg of ``length`` (m)
    leaving the ground with the hip ``ahead`` (m) of the foot, its axis through the sole's
    centre (``foot_radius`` above the tread), its surface ``shank_radius`` (m) off the
    axis. The leg leans further forward all through the stance, so the liftoff lean is
    the sweep's furthest; a fast stance from a foothold just before a riser brings the
    shank (the lower spring compressed, down at the nosing's height) onto that nosing."""
    j = bisect_left(edges, fx)
    if j >= edges.size:
        return math.inf
    nose = max(sides[j, 0], sides[j, 1]) - ground - foot_radius  # above the sole's centre
    if not (nose > 0.0 and length > 0.0 and abs(ahead) < length):
        return math.inf
    s_lean = ahead / length
    return (edges[j] - fx) * math.sqrt(1.0 - s_lean * s_lean) - nose * s_lean - shank_radius
