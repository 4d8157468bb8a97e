"""Foothold planning for the jointed leg's phase controller (:mod:`controllers.phases`).

At every apex (or at liftoff, for the coming apex) the planner picks the touchdown angle
and the stance energy of the next landing: the running deadbeat of the fitted SLIP
template on level or rough ground (the landing height at the predicted foothold found
by a fixed point, targets moved when the foothold is unsafe), and on stairs a
foothold-first search: every safe foothold on a tread fixes the angle, the stance energy
sets the next apex, and a two-hop cost picks among them. Ground heights come from the
known course map (tables and per-edge caches built at reset), kept a margin off every
stair edge. :class:`StairsPlanner` is a mixin: it reads the controller's state
(``leg``, ``gains``, ``template``, ``fit``, ``deadbeat``, ``_terrain``, ``_edges``,
``_ground``, ``_stride``, ``_efficiency``) and returns :class:`HopRecord` plans.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from controllers.anchor_template import CONTROL_DT_FACTOR, stance_mass, template_step
from controllers.deadbeat_running import RunningDeadbeat
from leg_sim.templates.slip import MAX_STANCE_HALF_PERIODS, OK, _result, apex_map_kernel

#: Footholds on stairs are searched this far (m) ahead of the apex.
STAIR_REACH = 1.3
#: The apex after a landing is raised by the rise of the ground this far (m) past the foot.
NEXT_RISE_SPAN = 0.35
#: Approaching stairs up, the apex is raised for the first rise this far (m) ahead.
APPROACH_SPAN = 3.0
#: Touchdown angle (rad) of hopping in place when no step is found.
HOP_IN_PLACE_ALPHA = math.radians(88.0)
#: Foot shift (m per m/s of speed shortfall) of hopping in place.
RAIBERT_GAIN = 0.1
#: Apex targets tried after stepping down, above the nominal apex (m): the thrust can
#: remove only part of a rise's energy, so the apex may grow on the way down.
STAIR_APEX_DOWN = (0.0, 0.06, 0.12, 0.2)
#: The same on the way up: a higher apex lands harder, and the deeper compression lets
#: the thrust add the energy of a whole rise in one stance.
STAIR_APEX_UP = (0.06, 0.12, 0.2)
#: Touchdown angles (rad) a stair foothold may be reached with.
STAIR_ALPHA_MIN = 1.13
STAIR_ALPHA_MAX = 1.57  # up to a near-vertical leg: hopping on the same tread when slow
#: Stair footholds (best first) whose next hop is also evaluated.
LOOKAHEAD_CANDIDATES = 15
#: Extra apex height (m) built up before stairs up: an energy reserve for the climb.
APPROACH_RESERVE = 0.2
#: Largest height change (m) per hop on stairs (the thrust's energy per stance).
MAX_RISE_PER_HOP = 0.2
#: Table cells whose two samples are equal are taken as level ground (exact on flat and
#: stairs courses, whose features are far wider than the 5 mm cell); a query this close
#: (in cells) to a sample, or in an unequal cell, asks the map itself.
_CELL_EDGE = 1e-6


@njit(cache=True)
def _foot_offset(a: float, v: float, rel: float, l0: float, g: float) -> float:
    return v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a)) / g, 0.0)) + l0 * math.cos(a)


@njit(cache=True)
def _alpha_for_foot(g: float, l0: float, rel: float, v: float, d: float) -> float:
    """Touchdown angle (rad) that puts the foot ``d`` (m) ahead of the apex ``rel`` (m)
    above the landing ground at speed ``v`` (m/s), NaN when out of reach: bit for bit
    what :func:`controllers.running_course.alpha_for_foot` returns (the same offset
    function and SciPy's Brent iteration, ``xtol`` 1e-14, ``rtol`` 1e-15, compiled)."""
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
            return xcur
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
        fcur = _foot_offset(xcur, v, rel, l0, g) - d
    return xcur


@njit(cache=True)
def _energy_secant(y, v, alpha, h, target, k, m, l0, g, dt, tmax):
    """The secant iteration of :meth:`StairsPlanner._energy_for_apex` on the template's
    kernel (the arithmetic of :func:`template_step` and ``SlipParams.energy``, compiled):
    (found, energy, kernel result tuple)."""
    mg = m * g
    e0 = m * (g * (h + target) + 0.5 * v * v) - m * (g * y + 0.5 * v * v)
    r0 = apex_map_kernel(y, v, alpha, h, 0.0, True, e0, k, m, l0, g, dt, tmax)
    if int(r0[0]) != OK:
        return False, e0, r0
    e1 = e0 + mg * (target - r0[1]) * 1.5
    r1 = apex_map_kernel(y, v, alpha, h, 0.0, True, e1, k, m, l0, g, dt, tmax)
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
        r1 = apex_map_kernel(y, v, alpha, h, 0.0, True, e1, k, m, l0, g, dt, tmax)
    return int(r1[0]) == OK and abs(r1[1] - target) < 2e-3, e1, r1


@dataclass
class HopRecord:
    """One apex-to-apex hop as the controller saw it (m, m/s, rad, J, s)."""

    apex_time: float
    apex_x: float
    apex_height: float  #: above the current ground
    speed: float
    ground: float  #: current ground height (m, absolute)
    landing_ground: float  #: assumed landing ground height (absolute)
    target_apex: float
    target_speed: float
    alpha: float
    energy_input: float
    predicted_apex: float  #: template (raw) next apex above the landing ground
    predicted_speed: float
    fitted_apex: float  #: template + residual fit (what the fitted template predicts)
    fitted_speed: float
    feasible: bool
    message: str
    predicted_foothold_x: float = math.nan  #: where the plan puts the foot (m)
    touchdown_angle: float = math.nan  #: measured leg angle at touchdown
    foothold_x: float = math.nan
    foothold_ground: float = math.nan
    measured_apex: float = math.nan  #: next apex above the actual landing ground
    measured_speed: float = math.nan
    ballistic_apex: float = math.nan  #: next apex predicted from the liftoff state (m)
    ballistic_speed: float = math.nan
    thrust: float = 0.0
    phases: list[str] = field(default_factory=list)


class StairsPlanner:
    """Foothold planning mixed into :class:`controllers.phases.PhaseController` (module doc)."""

    # ----------------------------------------------------------------- terrain map
    def _height(self, x: float) -> float:
        """Ground height (m) at ``x`` from the known map, looked up in a 5 mm table built at
        reset (linear between samples; exact queries near stair edges use the map itself)."""
        tab = self._table
        if tab is None:
            return float(self._terrain(x))
        x0, inv, h = tab
        u = (x - x0) * inv
        i = int(u)
        if i < 0 or i >= len(h) - 1:
            return float(self._terrain(x))
        f = u - i
        return h[i] + f * (h[i + 1] - h[i])

    def _map_heights(self, xs: np.ndarray) -> np.ndarray:
        """Ground heights (m) at ``xs`` (m) as the map gives them: from the reset table
        where a 5 mm cell is level (both samples equal), from the map elsewhere."""
        tab = self._table_np
        if tab is None:
            return np.asarray(self._terrain(xs), dtype=float)
        u = (xs + 5.0) * 200.0
        i = u.astype(np.intp)
        f = u - i
        ok = (u >= 0.0) & (i < tab.size - 1)
        i = np.where(ok, i, 0)
        hs = tab[i]
        ok &= (hs == tab[i + 1]) & (f > _CELL_EDGE) & (f < 1.0 - _CELL_EDGE)
        if not ok.all():
            bad = np.nonzero(~ok)[0].tolist()
            rest = []
            for j in bad:
                h = self._step_height(float(xs[j]))
                if h is None:
                    rest.append(j)
                else:
                    hs[j] = h
            if rest:
                hs[rest] = np.asarray(self._terrain(xs[rest]), dtype=float)
        return hs

    def _step_height(self, x: float) -> float | None:
        """Ground height (m) at ``x`` (m) in a table cell holding one clean stair step
        (level cells on both sides), from the step's location found to the last bit (a
        bisection of the map for all such cells at the first query); None for any other
        cell."""
        steps = self._steps
        if steps is None:
            steps = self._steps = self._find_steps()
        st = steps.get(int((x + 5.0) * 200.0))
        if st is None:
            return None
        ga, a, b, gb, left, right = st
        # a < b are adjacent floats: the left level on [cell start, a], the right one on
        # [b, cell end].
        if ga <= x <= a:
            return left
        if b <= x <= gb:
            return right
        return None

    _steps = None

    def _find_steps(self) -> dict:
        """{cell: (cell start, a, b, cell end, left height, right height)} of every table
        cell holding one clean step: the map gives the left level up to a and the right
        one from b, a and b adjacent floats (m)."""
        h = self._table_np
        xs = self._table_x
        i = np.nonzero(h[1:-2] != h[2:-1])[0] + 1  # cells (i, i + 1) with a change
        i = i[(h[i - 1] == h[i]) & (h[i + 2] == h[i + 1])]
        if not i.size:
            return {}
        left, right = h[i], h[i + 1]
        a, b = xs[i].copy(), xs[i + 1].copy()
        t = self._terrain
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

    def _level_between(self, x0: float, x1: float) -> float | None:
        """The ground height (m) on [x0, x1] (m) when the reset table is level over all
        of it (every sample from the cell of ``x0`` to the cell of ``x1`` equal), else None."""
        if self._table is None:
            return None
        i0 = int((x0 + 5.0) * 200.0)
        i1 = int((x1 + 5.0) * 200.0) + 1
        run_end = self._run_end
        if x0 + 5.0 < 0.0 or i1 >= len(run_end) or run_end[i0] < i1:
            return None
        return self._table[2][i0]

    def _map_height(self, x: float) -> float:
        """Ground height (m) at ``x`` (m) as the map gives it (see :meth:`_map_heights`)."""
        tab = self._table
        if tab is not None:
            h = tab[2]
            u = (x + 5.0) * 200.0
            i = int(u)
            f = u - i
            if u >= 0.0 and i < len(h) - 1 and _CELL_EDGE < f < 1.0 - _CELL_EDGE:
                hi = h[i]
                if hi == h[i + 1]:
                    return hi
            st = self._step_height(x)
            if st is not None:
                return st
        return float(self._terrain(x))

    def _edge_side(self, ex: float, side: int) -> float:
        """Ground height (m) 1 cm before (side -1) or after (side +1) the stair edge at
        ``ex``, from the map, remembered per edge."""
        key = (float(ex), side)
        h = self._edge_cache.get(key)
        if h is None:
            h = float(self._terrain(float(ex) + 0.01 * side))
            self._edge_cache[key] = h
        return h

    def _find_edges(self, terrain) -> np.ndarray:
        xs = np.arange(-2.0, 200.0, 0.005)
        h = np.asarray(terrain(xs), dtype=float)
        jump = np.abs(np.diff(h)) > 0.02
        return 0.5 * (xs[1:][jump] + xs[:-1][jump])

    # ----------------------------------------------------------------- planning
    def _plan(self, x: float, y: float, v: float, o) -> HopRecord:
        g = self.gains
        base = self._ground
        terrain = self._terrain
        if terrain is not None and self._edges_near(x - 0.3, x + STAIR_REACH + 0.5):
            rec = self._plan_stairs(x, y, v, o)
            if rec is not None:
                return rec
        approach = self._approach_rise(x) if terrain is not None else 0.0
        best = None
        trials = [(0.0, 0.0)]
        if terrain is not None and self._edges.size:
            trials += [(-0.2, 0.0), (0.2, 0.0), (-0.4, 0.05), (0.4, 0.0)]
        # Apex-to-apex distance of the last hop (or one stride at the target speed).
        stride = self._stride if self._stride is not None else max(0.3, 0.5 * g.target_speed)
        v_here = self._stair_speed(x) if terrain is not None else g.target_speed
        for dv, dy in trials:
            vt = max(0.05, v_here + dv)
            h = 0.0
            lift = 0.0
            for _ in range(4):  # landing height at the predicted foothold (fixed point)
                yt = g.target_apex + dy + max(lift, approach)
                res = self._solve(y, v, h, yt, vt)
                fx = x + res.foot_x if math.isfinite(res.foot_x) else x
                if terrain is None:
                    break
                h_new = self._height(fx) - base
                # Stairs ahead: the apex after this landing must also clear the next rise.
                lift_new = max(0.0, self._height(fx + stride) - base - h_new)
                if abs(h_new - h) < 1e-6 and abs(lift_new - lift) < 1e-6:
                    break
                h, lift = h_new, lift_new
            safe = (
                self._foothold_ok(fx, res.alpha, base + h, (x, y + base, v))
                if terrain is not None
                else True
            )
            cand = (res, h, yt, vt, fx)
            score = (not res.feasible, not safe)
            if best is None or score < best[0]:
                best = (score, cand)
            if safe and res.feasible:
                break
        res, h, yt, vt, fx = best[1]
        if not math.isfinite(res.predicted_apex):
            # No touchdown angle gives a step at all (too slow for the targets): hop in
            # place, the leg near vertical, with the energy for the target height.
            res = self._hop_in_place(y, v, base, yt, x, res.message)
            fx = x + res.foot_x
            h = self._height(fx) - base if terrain is not None else 0.0
        alpha, message, feasible = float(res.alpha), res.message, bool(res.feasible)
        if best[0][1] and math.isfinite(alpha):
            # No target gives a safe foothold: move the touchdown angle itself (the next
            # apex then misses its target by a little; the next hop corrects it).
            a2, fx2 = self._safe_alpha(x, y, v, base, alpha)
            if a2 is not None:
                alpha, fx, feasible = a2, fx2, False
                h = float(terrain(fx)) - base
                message = f"foothold moved off a stair edge (alpha {math.degrees(a2):.1f} deg)"
        return HopRecord(
            apex_time=float(o.time),
            apex_x=x,
            apex_height=y,
            speed=v,
            ground=base,
            landing_ground=base + h,
            target_apex=yt,
            target_speed=vt,
            alpha=alpha,
            energy_input=float(res.energy_input),
            predicted_apex=float(res.predicted_apex),
            predicted_speed=float(res.predicted_speed),
            fitted_apex=float(res.predicted_apex) + self.fit.height,
            fitted_speed=float(res.predicted_speed) + self.fit.speed,
            feasible=feasible,
            message=message,
            predicted_foothold_x=fx,
        )

    def _hop_in_place(self, y, v, base, yt, x, why):
        """A near-vertical landing (at most :data:`HOP_IN_PLACE_ALPHA` ahead, up to 3 cm
        behind when slow) with the stance energy that brings the next apex to ``yt``, as a
        deadbeat-shaped decision (feasible=False)."""
        # Raibert's foot placement: the neutral point v Ts / 2 ahead, shifted back by a
        # gain times the speed shortfall so a slow hop speeds up (never backwards).
        ts = math.pi * math.sqrt(self.template.mass / self.template.stiffness)
        vt = self._stair_speed(x) if self._terrain is not None else self.gains.target_speed
        off = 0.5 * v * ts + RAIBERT_GAIN * (v - vt)
        a = math.acos(min(max(off / self.leg.l0, -0.05), math.cos(HOP_IN_PLACE_ALPHA)))
        h = 0.0
        if self._terrain is not None:
            h = self._height(x + self.leg.l0 * math.cos(a)) - base
        sol = self._energy_for_apex(y, v, a, h, yt - self.fit.height)
        if sol is None:
            e, r = 0.0, template_step(self.template, y, v, a, h, 0.0)
        else:
            e, r = sol
        return RunningDeadbeat(
            alpha=a,
            rest_length_change=0.0,
            energy_input=float(e),
            predicted_apex=float(r.apex_height),
            predicted_speed=float(r.speed),
            feasible=False,
            message=f"hopping in place ({why})",
            foot_x=float(r.foot_x) if math.isfinite(r.foot_x) else self.leg.l0 * math.cos(a),
        )

    def _stair_speed(self, x: float) -> float:
        """Target apex speed (m/s) at ``x``: the user's, or less on and before stairs, so a
        hop covers a whole number of treads: as many as keep the height change per hop
        within MAX_RISE_PER_HOP (what the thrust powers, or removes, in one stance)."""
        g = self.gains
        e = self._edges
        if not e.size:
            return g.target_speed
        el = self._edge_list
        i = bisect_right(el, x - 0.5)  # the first edge in (x - 0.5, x + APPROACH_SPAN)
        if i >= len(el) or not el[i] < x + APPROACH_SPAN:
            return g.target_speed
        rise = abs(self._edge_side(e[i], 1) - self._edge_side(e[i], -1))
        tread = float(e[i + 1] - e[i]) if i + 1 < e.size else math.inf
        if not math.isfinite(tread) or tread > 1.5:
            return g.target_speed
        n = max(1, int(MAX_RISE_PER_HOP / max(rise, 1e-3)))
        apex = g.target_apex + rise
        flight = 2.0 * math.sqrt(2.0 * max(0.01, apex - self.leg.l0) / self.leg.gravity)
        stance = math.pi * math.sqrt(self.template.mass / self.template.stiffness)
        return min(g.target_speed, n * tread / (flight + stance))

    def _approach_rise(self, x: float) -> float:
        """Rise (m) of the first stair edge within APPROACH_SPAN ahead of ``x`` when it goes
        up (else 0): approaching stairs up, the apex is built up over the run-up (the
        thrust adds only so much energy per stance) to the nominal apex plus that rise."""
        el = self._edge_list
        i = bisect_right(el, x)  # the first edge in (x, x + APPROACH_SPAN)
        if i >= len(el) or not el[i] < x + APPROACH_SPAN:
            return 0.0
        e0 = el[i]
        rise = max(0.0, self._edge_side(e0, 1) - self._edge_side(e0, -1))
        return rise + APPROACH_RESERVE if rise > 0.0 else 0.0

    def _edge_distance(self, x: float) -> float:
        """Distance (m) from ``x`` to the nearest stair edge (inf without edges)."""
        el = self._edge_list
        i = bisect_left(el, x)
        d = math.inf
        if i < len(el):
            d = abs(el[i] - x)
        if i > 0:
            d = min(d, abs(el[i - 1] - x))
        return d

    def _edges_near(self, lo: float, hi: float) -> bool:
        e = self._edges
        return bool(e.size and np.any((e > lo) & (e < hi)))

    def _stance_energy_limit(self, bottom_length: float) -> float:
        """Largest stance energy (J) the thrust can add with the leg at ``bottom_length``
        (m) at maximum compression: the force limit times the upper spring's share of the
        compression (the thrust acts on it from the bottom to liftoff)."""
        lp = self.leg
        c1_b = (lp.series_stiffness / lp.k1) * max(0.0, lp.l0 - bottom_length)
        return lp.thrust_force_limit * c1_b * self._efficiency

    def _stance_removal_limit(self, bottom_length: float) -> float:
        """Largest stance energy (J) a pull of the thrust can remove (see _thrust_for):
        k1 c1_b^2 / 4, c1_b the upper spring's share of the compression."""
        lp = self.leg
        c1_b = (lp.series_stiffness / lp.k1) * max(0.0, lp.l0 - bottom_length)
        return 0.25 * lp.k1 * c1_b * c1_b

    def _energy_for_apex(self, y, v, alpha, h, target):
        """Stance energy (J) that brings the next apex to ``target`` (m above the landing
        ground) at touchdown angle ``alpha``: a secant iteration on the accurate map
        (the next apex grows almost linearly with the energy; :func:`_energy_secant`).
        Returns (energy, result) or None."""
        tp = self.template
        c = self._kernel_consts
        if c is None or c[0] is not tp:
            dt = tp.accurate_dt * CONTROL_DT_FACTOR
            tmax = MAX_STANCE_HALF_PERIODS * math.pi / tp.omega
            c = (tp, tp.stiffness, tp.mass, tp.rest_length, tp.gravity, dt, tmax)
            self._kernel_consts = c
        _, k, m, l0, g, dt, tmax = c
        found, e, out = _energy_secant(
            float(y), float(v), float(alpha), float(h), float(target), k, m, l0, g, dt, tmax
        )
        return (float(e), _result(out)) if found else None

    _kernel_consts = None

    def _stance_losses(self, v_td: float, alpha: float) -> tuple[float, float]:
        """(:func:`impact_loss`, :func:`damping_loss`) in J at touchdown speed ``v_td``
        (m/s) and angle ``alpha`` (rad), the same arithmetic with the constants kept."""
        c = self._loss_consts
        if c is None or c[0] is not self.template:
            leg, k = self.leg, self.template.stiffness
            omega = math.sqrt(k / stance_mass(leg))
            c_eff = leg.c1 * (k / leg.k1) ** 2 + leg.c2 * (k / leg.k2) ** 2
            c = self._loss_consts = (self.template, float(leg.m3), omega, c_eff)
        _, m3, omega, c_eff = c
        u = v_td * math.sin(alpha)
        return 0.5 * m3 * v_td * v_td, c_eff * (0.5 * u * u * math.pi / omega)

    _loss_consts = None

    def _energy_estimate(self, y, v, a, h):
        """The parts of :meth:`_energy_estimate_ok` that do not depend on the apex target:
        (expected losses, energy limit, removal limit) in J."""
        tp = self.template
        drop = max(0.0, y - h - tp.rest_length * math.sin(a))
        u = math.sqrt(2.0 * tp.gravity * drop) * math.sin(a)
        st = tp.mass * tp.gravity / tp.stiffness
        comp = st + math.sqrt(st * st + tp.mass * u * u / tp.stiffness)
        lb = tp.rest_length - comp
        v_td = math.hypot(v, math.sqrt(2.0 * tp.gravity * drop))
        imp, damp = self._stance_losses(v_td, a)
        return (
            imp + damp,
            0.9 * self._stance_energy_limit(lb),
            1.1 * self._stance_removal_limit(lb),
        )

    def _energy_estimate_ok(self, y, v, a, h, yt, parts=None) -> bool:
        """Cheap check that the thrust can power a landing at angle ``a`` on ground ``h``
        (m, relative) to the apex target ``yt``: the energy change at unchanged speed
        against the thrust limit times the upper spring's share of the compression a
        vertical landing would reach. ``parts``: :meth:`_energy_estimate` of (y, v, a, h)
        when known."""
        tp = self.template
        loss, lim_add, lim_rem = parts if parts is not None else self._energy_estimate(y, v, a, h)
        need = tp.mass * tp.gravity * (h + yt - y)
        need += loss
        if need >= 0.0:
            return need <= lim_add
        return -need <= lim_rem

    def _stair_candidates(self, x, y, v, base, fine: bool, bound=None, estimate: bool = True):
        """Footholds on level treads ahead (a margin off every edge), each with the touchdown
        angle that reaches it from the apex (x, y above ``base``, v) and the apex target for
        after it (the nominal apex plus the rise just ahead: room to clear it). A
        generator of (foot x, alpha, relative ground, level, apex target, edge distance).
        ``bound``: as in :meth:`_stair_options` (footholds whose score cannot fall below
        it are left out early); ``estimate``: apply the cheap energy check
        (:meth:`_energy_estimate_ok`)."""
        g = self.gains
        ta = g.target_apex
        tp = self.template
        grav, l0 = tp.gravity, tp.rest_length
        xs = np.arange(x + 0.02, x + STAIR_REACH, 0.005)
        hs = self._map_heights(xs)
        cut = np.nonzero(np.abs(np.diff(hs)) > 1e-6)[0]
        starts = np.concatenate(([0], cut + 1))
        ends = np.concatenate((cut, [xs.size - 1]))
        step = 0.01 if fine else 0.03
        e = self._edges
        for a_i, b_i in zip(starts, ends, strict=True):
            lvl = float(hs[a_i])
            lo = xs[a_i] + (g.nosing_margin if a_i > 0 else 0.0)
            hi = xs[b_i] - (g.nosing_margin if b_i < xs.size - 1 else 0.0)
            if hi < lo:
                continue
            h = lvl - base
            rel = y - h
            # Offsets at the angle limits: the offset falls with the angle, so a foothold
            # outside the reach at STAIR_ALPHA_MAX and STAIR_ALPHA_MIN gives no angle in range.
            d_near = d_far = math.nan
            if rel > 0.0:
                a_hi, a_lo = STAIR_ALPHA_MAX, STAIR_ALPHA_MIN
                d_near = v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a_hi)) / grav, 0.0))
                d_near += l0 * math.cos(a_hi)
                d_far = v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a_lo)) / grav, 0.0))
                d_far += l0 * math.cos(a_lo)
            for xf in np.arange(lo, hi + 1e-9, step).tolist():
                d = xf - x
                if not d_near - 1e-9 <= d <= d_far + 1e-9:
                    continue
                a = _alpha_for_foot(grav, l0, rel, v, d)
                if not (math.isfinite(a) and STAIR_ALPHA_MIN < a < STAIR_ALPHA_MAX):
                    continue
                dist = self._edge_distance(xf) if e.size else 1.0
                if bound is not None and 3.0 * max(0.0, 0.1 - dist) >= bound[0]:
                    continue  # the edge term alone reaches the bound
                # The samples of np.linspace(xf, xf + NEXT_RISE_SPAN, 8), bit for bit.
                xe = xf + NEXT_RISE_SPAN
                sk = (xe - xf) / 7
                top = self._level_between(xf, xe)
                if top is None:
                    top = max(
                        self._map_height(xe), *(self._map_height(k * sk + xf) for k in range(7))
                    )
                rise = max(0.0, top - lvl, self._approach_rise(xf))
                down = self._map_height(xf - 0.3) > lvl + 1e-6  # just stepped down a riser
                opts = STAIR_APEX_UP if rise > 0.0 else (STAIR_APEX_DOWN if down else (0.0,))
                if bound is not None:
                    # The score's lower bound (see _stair_options) at the lowest apex option.
                    yt0 = g.target_apex + rise + opts[0]
                    if 3.0 * max(0.0, 0.1 - dist) + 0.3 * max(0.0, yt0 - ta) >= bound[0]:
                        continue
                if not self._foothold_ok(xf, a, lvl, (x, y + base, v)):
                    continue
                parts = self._energy_estimate(y, v, a, h)
                for dy in opts:
                    yt = g.target_apex + rise + dy
                    if not estimate or self._energy_estimate_ok(y, v, a, h, yt, parts):
                        yield (xf, a, h, lvl, yt, dist)

    def _stair_options(
        self, x, y, v, base, fine: bool, energy_share: float = 0.8, bound=None, keep: int = 1
    ):
        """The candidates of :meth:`_stair_candidates` the thrust can power, with their
        stance energy and template step: (score, foot x, alpha, relative ground, level,
        apex target, energy, ApexResult); lower scores are better (next speed near the
        target, foothold away from the edges, energy well within the thrust's reach).
        ``energy_share``: the fraction of the thrust's estimated stance energy a plan may
        use. ``bound``: None, or a one-item list: then only the ``keep`` least scores
        matter, and those below ``bound[0]``; candidates whose edge and apex terms alone (a
        lower bound of the score: the other terms are >= 0) reach it are skipped, and the
        bound falls to the ``keep``-th least score yielded."""
        kept: list[float] = []  # -score of the keep least scores (a max-heap)
        vt = self._stair_speed(x)
        ta = self.gains.target_apex
        # The last resort (no energy bound) skips the cheap energy estimate as well.
        cands = self._stair_candidates(x, y, v, base, fine, bound, math.isfinite(energy_share))
        for xf, a, h, lvl, yt, dist in cands:
            if bound is not None:
                if 3.0 * max(0.0, 0.1 - dist) + 0.3 * max(0.0, yt - ta) >= bound[0]:
                    continue
            sol = self._energy_for_apex(y, v, a, h, yt - self.fit.height)
            if sol is None:
                continue
            e, r = sol
            drop = max(0.0, y - h - self.leg.l0 * math.sin(a))
            v_td = math.hypot(v, math.sqrt(2.0 * self.leg.gravity * drop))
            imp, damp = self._stance_losses(v_td, a)
            need = e + imp + damp
            if need >= 0.0:
                lim = self._stance_energy_limit(r.bottom_length)
            else:
                lim = self._stance_removal_limit(r.bottom_length)
            if abs(need) > energy_share * lim:
                continue
            score = (
                abs(r.speed + self.fit.speed - vt)
                + 3.0 * max(0.0, 0.1 - dist)
                + 0.5 * max(0.0, abs(need) / max(lim, 1e-9) - 0.5)
                + 0.3 * max(0.0, yt - self.gains.target_apex)
                + 1.0 * max(0.0, abs(r.speed + self.fit.speed - v) - 0.15)
            )
            if bound is not None:
                if keep == 1:
                    bound[0] = min(bound[0], score)
                else:
                    (heapq.heappush if len(kept) < keep else heapq.heappushpop)(kept, -score)
                    if len(kept) == keep:
                        bound[0] = min(bound[0], -kept[0])
            yield (score, xf, a, h, lvl, yt, e, r)

    def _plan_stairs(self, x: float, y: float, v: float, o) -> HopRecord | None:
        """Foothold-first planning on stairs: every safe foothold on a tread fixes the
        touchdown angle; the stance energy then sets the next apex height (the nominal apex
        plus room for the next rise) and the next speed is what remains. The foothold whose
        next speed is nearest the target (and which stays off the edges), among those the
        thrust can power and from whose next apex another safe foothold exists, is taken."""
        base = self._ground
        # Only the LOOKAHEAD_CANDIDATES best are looked at: footholds that cannot be among
        # them are skipped (see _stair_options).
        n = LOOKAHEAD_CANDIDATES
        scored = list(self._stair_options(x, y, v, base, fine=True, bound=[math.inf], keep=n))
        if not scored:  # nothing within the thrust's comfortable range: use all it has
            scored = list(self._stair_options(x, y, v, base, fine=True, energy_share=1.1))
        if not scored:  # a safe foothold still beats a fall: the apex will fall short
            scored = list(self._stair_options(x, y, v, base, fine=True, energy_share=math.inf))
        if not scored:
            return None
        scored.sort(key=lambda c: c[0])
        # Two-hop cost: this hop's score plus the best score of the hop after it (from the
        # predicted next apex), so the strides line up with the treads a hop ahead.
        pick, best = scored[0], math.inf
        for c in scored[:LOOKAHEAD_CANDIDATES]:
            if c[0] >= best:  # scores are >= 0: no later (worse) candidate can win
                break
            r = c[7]
            # Only next hops that could make this total the best matter (a margin over
            # round-off keeps every one that could).
            room = best - c[0]
            nxt = self._stair_options(
                x + r.next_apex_x,
                r.apex_height + self.fit.height,
                max(0.0, r.speed + self.fit.speed),
                c[4],
                fine=False,
                bound=[room * (1.0 + 1e-12) + 1e-12],
            )
            total = c[0] + min((n[0] for n in nxt), default=math.inf)
            if total < best:
                pick, best = c, total
        _, xf, a, h, lvl, yt, e, r = pick
        return HopRecord(
            apex_time=float(o.time),
            apex_x=x,
            apex_height=y,
            speed=v,
            ground=base,
            landing_ground=lvl,
            target_apex=yt,
            target_speed=float(r.speed + self.fit.speed),
            alpha=float(a),
            energy_input=float(e),
            predicted_apex=float(r.apex_height),
            predicted_speed=float(r.speed),
            fitted_apex=float(r.apex_height) + self.fit.height,
            fitted_speed=float(r.speed) + self.fit.speed,
            feasible=True,
            message="ok (stairs: foothold first)",
            predicted_foothold_x=xf,
        )

    def _safe_alpha(self, x, y, v, base, alpha0, span=0.175, step=0.0044):
        """The touchdown angle nearest ``alpha0`` (within ``span`` rad, in ``step`` rad) whose
        ballistic foothold is safe."""
        l0, grav = self.leg.l0, self.leg.gravity
        t = self._terrain
        for k in range(1, int(span / step) + 1):
            for a in (alpha0 - k * step, alpha0 + k * step):
                if not 0.2 < a < 1.55:
                    continue
                fx = x
                for _ in range(3):
                    drop = y - (float(t(fx)) - base) - l0 * math.sin(a)
                    if drop <= 0.0:
                        break
                    fx = x + v * math.sqrt(2.0 * drop / grav) + l0 * math.cos(a)
                else:
                    if self._foothold_ok(fx, a, float(t(fx)), (x, y + base, v)):
                        return a, fx
        return None, None

    def _solve(self, y, v, h, yt, vt):
        # Ask the template for the target corrected by the fitted residual.
        yt_c = yt - self.fit.height
        vt_c = max(0.0, vt - self.fit.speed)
        return self.deadbeat(self.template, y, v, h, yt_c, vt_c)

    def _foothold_ok(self, fx: float, alpha: float, ground: float, apex=None) -> bool:
        """Foothold ``fx`` (m) on ``ground`` (m) with the leg at ``alpha`` is safe: away from
        every stair edge, the straight leg above the nosings it spans, and (given the apex
        ``(x, z, vx)``) the foot's phase-III path above every edge it crosses."""
        g = self.gains
        el = self._edge_list
        if not el:
            return True
        if self._edge_distance(fx) < g.nosing_margin:
            return False
        lp = self.leg
        i_fx = bisect_left(el, fx)  # edges below fx: el[:i_fx]
        if apex is not None:
            x0, z0, v = apex
            reach = lp.l0 * math.cos(alpha)
            for ex in el[bisect_right(el, fx - 0.6) : i_fx]:
                if v <= 0.0:
                    break
                tt = (ex - reach - x0) / v
                if tt < 0.0:
                    continue
                foot_z = z0 - 0.5 * lp.gravity * tt * tt - lp.l0 * math.sin(alpha)
                top = max(self._edge_side(ex, -1), self._edge_side(ex, 1))
                if foot_z < top + g.leg_clearance:
                    return False
        # The straight leg must clear any edge between the hip and the foot at touchdown.
        hip_x = fx - self.leg.l0 * math.cos(alpha)
        between = el[bisect_right(el, hip_x) : i_fx]
        if between:
            for ex in between:
                top = max(self._edge_side(ex, -1), self._edge_side(ex, 1))
                leg_z = ground + (fx - ex) * math.tan(alpha)
                if leg_z < top + g.leg_clearance:
                    return False
        return True
