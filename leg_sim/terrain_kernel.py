"""The course's vectorised ground height (:meth:`leg_sim.terrain.Course.height` of an
array) as one compiled loop: the controllers' look-aheads ask for 26-360 points a step,
where NumPy's dozen whole-array operations cost ~50-80 us a call whatever the size.

The same floating-point operations in the same order as the NumPy expression it
replaced, with NumPy's comparison rules, so the heights are the same bits: ``clip(u, 0,
1)`` is ``0 if u < 0 else 1 if u > 1 else u`` (NaN and -0.0 pass), ``maximum(a, b)`` is
``a if a > b or a is NaN else b`` (a NaN on either side wins; of two zeros, ``b``), the
piece is found as ``searchsorted(xa, x, side="right") - 1`` clipped to the pieces, and
``0 / 0`` on a zero-length piece is NaN (``error_model="numpy"``). Units: m.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def _maximum(a: float, b: float) -> float:  # pragma: no cover - compiled
    """``np.maximum(a, b)`` of two floats (NaN propagates; equal values give ``b``)."""
    return a if (a > b or a != a) else b


@njit(cache=True, error_model="numpy")
def heights(pieces, extra, floor, x, out):  # pragma: no cover - compiled
    """``out`` (1-D, ``x``'s size) := the ground heights (m) at the points ``x`` (m,
    1-D; an array passed in costs less than one returned): ``pieces`` is the (4, n) array of
    the pieces' ``xa, xb, za, zb`` (``xa`` sorted), ``extra`` the (m, 4) extra faces,
    ``floor`` the floor's height. At a piece's start the higher of it and the piece
    before; outside every piece the floor; NaN in, NaN out."""
    xa, xb, za, zb = pieces[0], pieces[1], pieces[2], pieces[3]
    n = xa.size
    for j in range(x.size):
        xj = x[j]
        if xj != xj:
            out[j] = np.nan
            continue
        lo, hi = 0, n  # the first index with xa > xj (searchsorted, side="right")
        while lo < hi:
            mid = (lo + hi) >> 1
            if xj < xa[mid]:
                hi = mid
            else:
                lo = mid + 1
        k = min(max(lo - 1, 0), n - 1)
        if xa[k] <= xj and xj <= xb[k]:
            u = (xj - xa[k]) / (xb[k] - xa[k])
            u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            z = za[k] + (zb[k] - za[k]) * u
        else:
            z = floor
        if k > 0 and xj == xa[k]:
            z = _maximum(z, zb[k - 1])
        for e in range(extra.shape[0]):
            ea, eb, ez0, ez1 = extra[e, 0], extra[e, 1], extra[e, 2], extra[e, 3]
            # Python's min and max of two floats, as the loop over the rows took them
            if (eb if eb < ea else ea) <= xj and xj <= (eb if eb > ea else ea):
                z = _maximum(z, ez0 + (ez1 - ez0) * (xj - ea) / (eb - ea))
        out[j] = _maximum(z, floor)
