"""Brent's root-finding step as SciPy's ``brentq`` takes it (inverse quadratic
interpolation or secant where it is safe, else bisection), for compiled kernels that
evaluate their own function: :func:`brent_next` takes one step from the bracket's state and
says where to evaluate next (reverse communication), so that the arithmetic, and with it
the bits of every root, has one copy. A caller starts from a bracket ``[x_pre, x_cur]``
with values of opposite signs, ``x_blk = f_blk = s_pre = s_cur = 0``, and loops::

    done, xpre, xcur, xblk, fpre, fblk, spre, scur = brent_next(
        xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol)
    if done: root = xcur
    else: fcur = f(xcur)
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def brent_next(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol):
    """One Brent step. Returns (converged, x_pre, x_cur, x_blk, f_pre, f_blk, s_pre,
    s_cur): converged, ``x_cur`` is the root within ``xtol + rtol |x|``; else the caller
    evaluates the function at the new ``x_cur`` as the next ``f_cur``."""
    if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
        xblk = xpre
        fblk = fpre
        spre = scur = xcur - xpre
    if abs(fblk) < abs(fcur):
        xpre = xcur
        xcur = xblk
        xblk = xpre
        fpre = fcur
        fcur = fblk
        fblk = fpre
    delta = (xtol + rtol * abs(xcur)) / 2
    sbis = (xblk - xcur) / 2
    if fcur == 0.0 or abs(sbis) < delta:
        return True, xpre, xcur, xblk, fpre, fblk, spre, scur
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:
            stry = -fcur * (xcur - xpre) / (fcur - fpre)
        else:
            dpre = (fpre - fcur) / (xpre - xcur)
            dblk = (fblk - fcur) / (xblk - xcur)
            stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
        if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
            spre = scur
            scur = stry
        else:
            spre = sbis
            scur = sbis
    else:
        spre = sbis
        scur = sbis
    xpre = xcur
    fpre = fcur
    if abs(scur) > delta:
        xcur += scur
    else:
        xcur += delta if sbis > 0 else -delta
    return False, xpre, xcur, xblk, fpre, fblk, spre, scur
