"""The running deadbeat's root finding as compiled kernels
(:func:`controllers.deadbeat.running.running_deadbeat` and the controller's warm start,
:class:`controllers.hopper.template_fit.WarmDeadbeat`).

The solver's procedure is unchanged: a scan of the touchdown angle, Brent's root finding
on the first bracket of the falling branch (else of the rising one), and when no root
meets the target, the bounded minimisation of the apex error around the scan's closest
point. What moves is where it runs: one compiled call instead of a Python loop that calls
the compiled apex map 60-100 times (each call boxing its 16-float result). The root
finders are SciPy's, step for step and in the same floating-point operations:
:func:`brent_root` is ``scipy.optimize.brentq`` (its C ``brentq`` with the NaN check of
its Python wrapper), :func:`bounded_minimum` is ``minimize_scalar(method="bounded")``
(``_minimize_scalar_bounded``), so the decisions are bit for bit those of the SciPy
procedure (:func:`controllers.deadbeat.running.running_deadbeat_reference`; the tests
compare both on many states). Units: m, m/s, rad, J, s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from leg_sim.templates.brent import brent_next
from leg_sim.templates.slip import OK, R_APEX_HEIGHT, R_ENERGY_INPUT, R_STATUS, apex_map_kernel

#: Outcomes of :func:`solve`: a root that meets the target; no usable angle at all; the
#: closest reachable apex (infeasible target); a root finder did not converge (the
#: SciPy procedure raises there: the caller reruns it to raise the same error).
FOUND, NO_VALID_STEP, CLOSEST, NOT_CONVERGED = 0, 1, 2, 3
#: :func:`brent_root`'s outcomes: converged; a NaN (SciPy: ValueError); no sign change
#: (ValueError); not converged in ``maxiter`` (RuntimeError).
ROOT, ROOT_NAN, ROOT_SIGN, ROOT_MAXITER = 0, 1, 2, 3
#: A solution counts as feasible when the predicted apex is this close to the target (m).
FEASIBLE_TOL = 1e-6


@njit(cache=True)
def map_at(a, y0, v0, h, mode, dE, tp):
    """The apex map's result tuple at touchdown angle ``a`` (rad) from the apex ``y0`` (m),
    ``v0`` (m/s) to ground ``h`` (m); ``mode``/``dE``: deliver the stance energy ``dE``
    (J); ``tp``: (stiffness, mass, rest length, gravity, stance step, stance time limit)."""
    return apex_map_kernel(y0, v0, a, h, 0.0, mode, dE, tp[0], tp[1], tp[2], tp[3], tp[4], tp[5])


@njit(cache=True)
def usable(out, mode, dE):
    """Reached the apex, and (energy mode) delivered the requested energy ``dE`` (J)."""
    if int(out[R_STATUS]) != OK:
        return False
    de = out[R_ENERGY_INPUT] - dE
    return not mode or abs(de) <= 1e-9 * max(1.0, abs(dE))


@njit(cache=True)
def brent_root(xa, xb, fpre, fcur, yt, y0, v0, h, mode, dE, tp, xtol, rtol, maxiter):
    """SciPy's ``brentq`` of ``apex(a) - yt`` (NaN where the map fails) on ``[xa, xb]``
    whose end values ``fpre``, ``fcur`` are given. Returns (outcome :data:`ROOT` ...,
    root rad)."""
    xpre, xcur = xa, xb
    xblk = fblk = spre = scur = 0.0
    if math.isnan(fpre) or math.isnan(fcur):
        return ROOT_NAN, xcur
    if fpre == 0.0:
        return ROOT, xpre
    if fcur == 0.0:
        return ROOT, xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):  # C signbit(fpre) == signbit(fcur)
        return ROOT_SIGN, xcur
    for _ in range(maxiter):
        done, xpre, xcur, xblk, fpre, fblk, spre, scur = brent_next(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return ROOT, xcur
        out = map_at(xcur, y0, v0, h, mode, dE, tp)
        fcur = out[R_APEX_HEIGHT] - yt if int(out[R_STATUS]) == OK else math.nan
        if math.isnan(fcur):
            return ROOT_NAN, xcur
    return ROOT_MAXITER, xcur


@njit(cache=True)
def _apex_miss(x, yt, y0, v0, h, mode, dE, tp):
    out = map_at(x, y0, v0, h, mode, dE, tp)
    return abs(out[R_APEX_HEIGHT] - yt) if usable(out, mode, dE) else 1e9


@njit(cache=True)
def bounded_minimum(x1, x2, yt, y0, v0, h, mode, dE, tp, xatol, maxfun):
    """SciPy's ``minimize_scalar(method="bounded")`` of ``|apex(a) - yt|`` (1e9 where the
    map is not usable) on ``[x1, x2]``. Returns (x, f(x)) as its ``res.x``, ``res.fun``."""
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = x1, x2
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = _apex_miss(x, yt, y0, v0, h, mode, dE, tp)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:  # a parabolic fit
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if (abs(p) < abs(0.5 * q * r)) and (p > q * (a - xf)) and (p < q * (b - xf)):
                rat = (p + 0.0) / q
                x = xf + rat
                if ((x - a) < tol2) or ((b - x) < tol2):
                    si = np.sign(xm - xf) + ((xm - xf) == 0)
                    rat = tol1 * si
            else:
                golden = True
        if golden:
            e = a - xf if xf >= xm else b - xf
            rat = golden_mean * e
        si = np.sign(rat) + (rat == 0)
        x = xf + si * max(abs(rat), tol1)
        fu = _apex_miss(x, yt, y0, v0, h, mode, dE, tp)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if (fu <= fnfc) or (nfc == xf):
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif (fu <= ffulc) or (fulc == xf) or (fulc == nfc):
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxfun:
            break
    return xf, fx


@njit(cache=True)
def _try_bracket(grid, err, i, yt, y0, v0, h, mode, dE, tp, out):
    """Brent's root in the scan bracket ``i`` (``err``: the scan's apex errors, m); fills
    ``out`` with its map result. Returns (outcome: FOUND, -1 try the next, or
    NOT_CONVERGED; the root rad)."""
    st, a = brent_root(
        grid[i], grid[i + 1], err[i], err[i + 1], yt, y0, v0, h, mode, dE, tp, 1e-14, 1e-15, 200
    )
    if st == ROOT_MAXITER:
        return NOT_CONVERGED, a
    if st != ROOT:  # NaN inside the bracket: try the next one
        return -1, a
    r = map_at(a, y0, v0, h, mode, dE, tp)
    for k in range(len(r)):
        out[k] = r[k]
    if usable(r, mode, dE) and abs(r[R_APEX_HEIGHT] - yt) <= FEASIBLE_TOL:
        return FOUND, a
    return -1, a


@njit(cache=True)
def _is_bracket(use, err, i):
    return use[i] and use[i + 1] and (err[i] == 0.0 or err[i] * err[i + 1] < 0.0)


@njit(cache=True)
def solve(grid, y0, v0, h, yt, mode, dE, tp, outs, out):
    """The deadbeat's search (module doc) over the scan ``grid`` (rad) from the apex
    (``y0`` m, ``v0`` m/s) to ground ``h`` (m) for the next apex ``yt`` (m), the stance
    energy ``dE`` (J) in ``mode``; ``tp`` as :func:`map_at`'s. Fills ``outs`` (one scan
    point's map result per row: all rows unless FOUND) and ``out`` (the answer's map
    result). Returns (outcome :data:`FOUND` ..., touchdown angle rad).

    The falling branch's brackets come first in angle order, so each is tried as soon as
    the scan has found it, and the scan stops at the first that gives the root: the same
    bracket, the same root as the full scan's."""
    n = grid.size
    use = np.zeros(n, dtype=np.bool_)
    err = np.full(n, np.nan)
    for j in range(n):
        r = map_at(grid[j], y0, v0, h, mode, dE, tp)
        for k in range(len(r)):
            outs[j, k] = r[k]
        use[j] = usable(r, mode, dE)
        if use[j]:
            err[j] = r[R_APEX_HEIGHT] - yt
        i = j - 1
        if i >= 0 and err[i] >= 0.0 and _is_bracket(use, err, i):
            st, a = _try_bracket(grid, err, i, yt, y0, v0, h, mode, dE, tp, out)
            if st >= 0:
                return st, a
    for i in range(n - 1):  # the rising branch (near-vertical legs at low speed)
        if not err[i] >= 0.0 and _is_bracket(use, err, i):
            st, a = _try_bracket(grid, err, i, yt, y0, v0, h, mode, dE, tp, out)
            if st >= 0:
                return st, a
    if not use.any():
        return NO_VALID_STEP, math.nan
    best = -1  # the first least |err| (np.nanargmin)
    for j in range(n):
        if not math.isnan(err[j]) and (best < 0 or abs(err[j]) < abs(err[best])):
            best = j
    lo_i, hi_i = max(best - 1, 0), min(best + 1, n - 1)
    x, fx = bounded_minimum(grid[lo_i], grid[hi_i], yt, y0, v0, h, mode, dE, tp, 1e-10, 500)
    a = x if fx <= abs(err[best]) else grid[best]
    r = map_at(a, y0, v0, h, mode, dE, tp)
    for k in range(len(r)):
        out[k] = r[k]
    return CLOSEST, a


@njit(cache=True)
def _apex_error(a, yt, y0, v0, h, mode, dE, tp, out):
    r = map_at(a, y0, v0, h, mode, dE, tp)
    for k in range(len(r)):
        out[k] = r[k]
    return r[R_APEX_HEIGHT] - yt if usable(r, mode, dE) else math.nan


@njit(cache=True)
def warm_secant(a0, slope0, lo, hi, max_iter, y0, v0, h, yt, mode, dE, tp, out):
    """The warm start's secant iteration on the touchdown angle from the last answer
    ``a0`` (rad) and the slope there ``slope0`` (m/rad, NaN: unknown), inside ``[lo,
    hi]``: (converged to 0.1 FEASIBLE_TOL on the falling branch, the angle rad, the last
    slope m/rad); ``out`` takes the answer's map result."""
    f0 = _apex_error(a0, yt, y0, v0, h, mode, dE, tp, out)
    if math.isfinite(f0) and not math.isnan(slope0) and slope0 < 0.0:
        a1 = min(max(a0 - f0 / slope0, lo), hi)  # Newton step with the last slope
        if abs(a1 - a0) < 1e-9:
            a1 = a0 - 1e-4
    else:
        a1 = a0 - 0.01
    f1 = _apex_error(a1, yt, y0, v0, h, mode, dE, tp, out)
    for _ in range(max_iter):
        if not (math.isfinite(f0) and math.isfinite(f1)) or f1 == f0:
            break
        slope = (f1 - f0) / (a1 - a0)
        if slope >= 0.0:  # rising branch: let the exact solver choose
            break
        a2 = a1 - f1 / slope
        if not lo <= a2 <= hi:
            break
        a0, f0 = a1, f1
        a1 = a2
        f1 = _apex_error(a1, yt, y0, v0, h, mode, dE, tp, out)
        if math.isfinite(f1) and abs(f1) <= 0.1 * FEASIBLE_TOL:
            return True, a1, slope
    return False, math.nan, math.nan
