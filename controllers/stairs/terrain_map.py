"""The known course map as the foothold planner queries it (:mod:`controllers.stairs.planner`).

:class:`TerrainMap` samples the course once (a table every
:data:`~controllers.stairs.map_queries.MAP_SPACING` from
:data:`~controllers.stairs.map_queries.MAP_ORIGIN`), finds the stair edges (or takes
them given) and the map's height beside each, locates every clean stair step to the last
bit, and remembers the points where only the map itself knows the height. The compiled
queries are :mod:`controllers.stairs.map_queries`; :meth:`TerrainMap.search_terrain`
hands their arrays to the compiled search. Units: m.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from typing import NamedTuple

import numpy as np

from controllers.stairs import map_queries as mq

#: Stair edges are looked for on this grid (m: start, end, spacing) as jumps of more than
#: EDGE_JUMP (m) between neighbouring samples.
EDGE_SCAN = (-2.0, 200.0, 0.005)
EDGE_JUMP = 0.02
#: The map's height beside a stair edge is taken this far (m) before and after it.
EDGE_SIDE_OFFSET = 0.01


class SearchTerrain(NamedTuple):
    """The course map as the compiled queries read it (module doc of
    :mod:`controllers.stairs.map_queries`)."""

    table: np.ndarray  #: (n,) ground heights (m) of the table
    run_end: np.ndarray  #: (n,) int64: last sample of the level run each sample is in
    step_index: np.ndarray  #: (n,) int64: the cell's row in ``steps``, -1 if not a clean step
    steps: np.ndarray  #: (k, 6): cell start, a, b, cell end, left, right height (m)
    known_x: np.ndarray  #: sorted points (m) where the map itself was asked
    known_h: np.ndarray  #: its heights there (m)
    edges: np.ndarray  #: (e,) sorted stair edges (m)
    sides: np.ndarray  #: (e, 2): map height before / after each edge (m)


def find_edges(terrain) -> np.ndarray:
    """Stair edges (m) of a map ``terrain(x)``: midpoints of jumps over EDGE_JUMP."""
    xs = np.arange(*EDGE_SCAN)
    h = np.asarray(terrain(xs), dtype=float)
    jump = np.abs(np.diff(h)) > EDGE_JUMP
    return 0.5 * (xs[1:][jump] + xs[:-1][jump])


class TerrainMap:
    """Ground-height and stair-edge queries of a known course ``terrain(x)`` (module doc);
    ``edges``: the stair edges (m) to keep footholds away from, None: found on the map."""

    def __init__(self, terrain, edges=None) -> None:
        self.terrain = terrain
        found = find_edges(terrain) if edges is None else np.asarray(edges, dtype=float)
        self.edges = np.sort(found)
        self.edge_list = self.edges.tolist()  #: the same edges, for bisect
        self.sides = np.array(
            [[self._exact(ex - EDGE_SIDE_OFFSET), self._exact(ex + EDGE_SIDE_OFFSET)]
             for ex in self.edge_list],
            dtype=float,
        ).reshape(len(self.edge_list), 2)  # fmt: skip
        #: The edges and the heights beside them seen from the other side (x' = -x): a
        #: backward drift's brake checks its foothold on them (controllers.stairs.brake).
        self.mirrored_edges = np.ascontiguousarray(-self.edges[::-1])
        self.mirrored_sides = np.ascontiguousarray(self.sides[::-1, ::-1])
        self.table_x = mq.table_points()
        self.table = np.asarray(terrain(self.table_x), dtype=float)
        self._heights = self.table.tolist()
        breaks = np.nonzero(self.table[1:] != self.table[:-1])[0]
        breaks = np.append(breaks, self.table.size - 1)
        self.run_end = breaks[np.searchsorted(breaks, np.arange(self.table.size))]
        self._known: dict[float, float] = {}
        self._search: SearchTerrain | None = None

    def _exact(self, x: float) -> float:
        return float(self.terrain(float(x)))

    def height(self, x: float) -> float:
        """Ground height (m) at ``x``, linear between the table's samples (the map itself
        outside the table)."""
        h = self._heights
        u = mq.map_position(x)
        i = int(u)
        if i < 0 or i >= len(h) - 1:
            return self._exact(x)
        f = u - i
        return h[i] + f * (h[i + 1] - h[i])

    def edge_side(self, i: int, side: int) -> float:
        """The map's height (m) just before (``side`` -1) or after (+1) edge number ``i``."""
        return float(self.sides[i, 0 if side < 0 else 1])

    def edge_distance(self, x: float) -> float:
        """Distance (m) from ``x`` to the nearest stair edge (inf without edges)."""
        return mq.edge_distance(float(x), self.edges)

    def edges_near(self, lo: float, hi: float) -> bool:
        """Is there a stair edge in (``lo``, ``hi``) (m)?"""
        e = self.edges
        return bool(e.size and np.any((e > lo) & (e < hi)))

    def edge_within(self, x: float, distance: float) -> bool:
        """Is a stair edge closer than ``distance`` (m) to ``x`` (m)?"""
        e = self.edges
        return bool(e.size and np.any(np.abs(e - x) < distance))

    def first_edge_in(self, lo: float, hi: float) -> int | None:
        """Index of the first edge in (``lo``, ``hi``) (m), None if there is none."""
        i = bisect_right(self.edge_list, lo)
        if i >= len(self.edge_list) or not self.edge_list[i] < hi:
            return None
        return i

    def highest_before_edges(self, lo: float, hi: float) -> float:
        """Highest ground (m) just before the edges in [``lo``, ``hi``); -inf if none."""
        el = self.edge_list
        return max(
            (float(self.sides[i, 0]) for i in range(bisect_right(el, lo), bisect_left(el, hi))),
            default=-math.inf,
        )

    def rises_ahead(self, x: float, span: float) -> int:
        """How many edges in [``x``, ``x + span``) (m) go up."""
        e = self.edges
        idx = np.nonzero((e >= x) & (e < x + span))[0]
        return int(np.count_nonzero(self.sides[idx, 1] > self.sides[idx, 0]))

    def learn(self, xs) -> None:
        """Ask the map for the heights at ``xs`` (m) the table does not know."""
        for x in np.asarray(xs, dtype=float).tolist():
            if x not in self._known:
                self._known[x] = self._exact(x)
        self._search = None

    def search_terrain(self) -> SearchTerrain:
        """The map's arrays for the compiled queries (rebuilt after :meth:`learn`)."""
        if self._search is None:
            steps = self._steps() if self._search_steps is None else self._search_steps
            self._search_steps = steps
            step_index = np.full(self.table.size, -1, dtype=np.int64)
            rows = np.empty((len(steps), 6))
            for k, (c, st) in enumerate(steps.items()):
                step_index[c] = k
                rows[k] = st
            known_x = np.array(sorted(self._known), dtype=float)
            known_h = np.array([self._known[x] for x in known_x.tolist()], dtype=float)
            self._search = SearchTerrain(
                np.ascontiguousarray(self.table, dtype=np.float64),
                np.asarray(self.run_end, dtype=np.int64),
                step_index,
                rows,
                known_x,
                known_h,
                np.ascontiguousarray(self.edges, dtype=np.float64),
                np.ascontiguousarray(self.sides, dtype=np.float64),
            )
        return self._search

    _search_steps = None

    def _steps(self) -> dict:
        """{cell: (cell start, a, b, cell end, left height, right height)} of every table
        cell holding one clean step: the map gives the left level up to a and the right
        one from b, a and b adjacent floats (m), found by bisecting the map."""
        h = self.table
        xs = self.table_x
        i = np.nonzero(h[1:-2] != h[2:-1])[0] + 1  # cells (i, i + 1) with a change
        i = i[(h[i - 1] == h[i]) & (h[i + 2] == h[i + 1])]
        if not i.size:
            return {}
        left, right = h[i], h[i + 1]
        a, b = xs[i].copy(), xs[i + 1].copy()
        t = self.terrain
        ok = (np.asarray(t(a), dtype=float) == left) & (np.asarray(t(b), dtype=float) == right)
        for _ in range(80):
            m = 0.5 * (a + b)
            live = ok & (m > a) & (m < b)
            if not live.any():
                break
            hm = np.asarray(t(m[live]), dtype=float)
            il = np.nonzero(live)[0]
            to_left = hm == left[il]
            to_right = hm == right[il]
            ok[il[~(to_left | to_right)]] = False  # not a clean step
            a[il[to_left]] = m[il[to_left]]
            b[il[to_right]] = m[il[to_right]]
        else:
            ok &= ~((0.5 * (a + b) > a) & (0.5 * (a + b) < b))
        out = {}
        for k, c in enumerate(i.tolist()):
            if ok[k]:
                out[c] = (float(xs[c]), float(a[k]), float(b[k]), float(xs[c + 1]))
                out[c] += (float(left[k]), float(right[k]))
        return out
