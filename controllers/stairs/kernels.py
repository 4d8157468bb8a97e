"""Compiled template geometry and energy of the foothold planning: the touchdown angle
that reaches a foothold (also :func:`controllers.deadbeat.footholds.alpha_for_foot`'s) and
the stance-energy secant iteration on the template's apex map (the arithmetic of
``template_step``). Units: m, m/s, rad, J."""

from __future__ import annotations

import math

from numba import njit

from leg_sim.templates.brent import brent_next
from leg_sim.templates.slip import OK, apex_map_bottom, apex_map_from_bottom


@njit(cache=True)
def _foot_offset(a: float, v: float, rel: float, l0: float, g: float) -> float:
    return v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a)) / g, 0.0)) + l0 * math.cos(a)


@njit(cache=True)
def alpha_for_foot(g: float, l0: float, rel: float, v: float, d: float) -> float:
    """Touchdown angle (rad) that puts the foot ``d`` (m) ahead of the apex ``rel`` (m)
    above the landing ground at speed ``v`` (m/s), gravity ``g`` (m/s^2) and leg length
    ``l0`` (m), NaN when out of reach. The offset ``v t_td(a) + l0 cos(a)`` falls strictly
    as the angle grows, so the angle is unique; found by Brent's iteration (SciPy's
    ``brentq`` steps, ``xtol`` 1e-14, ``rtol`` 1e-15)."""
    if rel <= 0.0:
        return math.nan
    a_max = math.asin(min(rel / l0, 1.0)) - 1e-12
    a_min = 1e-6
    fpre = _foot_offset(a_min, v, rel, l0, g) - d
    fcur = _foot_offset(a_max, v, rel, l0, g) - d
    if fpre < 0.0 or fcur > 0.0:
        return math.nan
    xtol, rtol = 1e-14, 1e-15
    xpre, xcur = a_min, a_max
    xblk = fblk = spre = scur = 0.0
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if (fpre < 0.0) == (fcur < 0.0):
        return math.nan
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fblk, spre, scur = brent_next(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return xcur
        fcur = _foot_offset(xcur, v, rel, l0, g) - d
    return xcur


@njit(cache=True)
def energy_secant(y, v, alpha, h, target, k, m, l0, g, dt, tmax):
    """Stance energy (J) that brings the template's next apex from the apex (``y`` m, ``v``
    m/s) landing at ``alpha`` (rad) on ground ``h`` (m, relative) to ``target`` (m above
    the landing ground): a secant iteration on the apex map (the next apex grows almost
    linearly with the energy) with the template's ``k``, ``m``, ``l0``, ``g`` and stance
    step ``dt``, ``tmax`` (s). Returns (found, energy, the map's result tuple). The
    flight and the compression do not depend on the energy input, so they are integrated
    once for all the iterations."""
    b = apex_map_bottom(y, v, alpha, h, k, m, l0, g, dt, tmax)
    return energy_secant_from_bottom(b, y, v, h, target, k, m, l0, g, dt, tmax)


@njit(cache=True)
def energy_secant_from_bottom(b, y, v, h, target, k, m, l0, g, dt, tmax):
    """:func:`energy_secant` from the bottom state ``b`` (:func:`apex_map_bottom` of the
    same apex, angle and ground), shared by every apex target of one foothold."""
    mg = m * g
    e0 = m * (g * (h + target) + 0.5 * v * v) - m * (g * y + 0.5 * v * v)
    r0 = apex_map_from_bottom(b, 0.0, True, e0, k, m, l0, g, dt, tmax)
    if int(r0[0]) != OK:
        return False, e0, r0
    e1 = e0 + mg * (target - r0[1]) * 1.5
    r1 = apex_map_from_bottom(b, 0.0, True, e1, k, m, l0, g, dt, tmax)
    for _ in range(6):
        if int(r1[0]) != OK:
            return False, e1, r1
        if abs(r1[1] - target) < 2e-4:
            return True, e1, r1
        dy = r1[1] - r0[1]
        if dy == 0.0:
            return False, e1, r1
        e2 = e1 + (target - r1[1]) * (e1 - e0) / dy
        e0, r0 = e1, r1
        e1 = e2
        r1 = apex_map_from_bottom(b, 0.0, True, e1, k, m, l0, g, dt, tmax)
    return int(r1[0]) == OK and abs(r1[1] - target) < 2e-3, e1, r1
