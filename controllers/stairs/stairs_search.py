"""Foothold-first planning on stairs (:class:`StairsSearch`): every safe foothold on a
tread fixes the touchdown angle, the stance energy sets the next apex (the nominal apex
plus room for the next rise) and a two-hop cost picks among them. The candidates come
from the compiled search (:mod:`controllers.stairs.search`) on the planner's terrain map
and stance energy model. Units: m, m/s, rad, J.
"""

from __future__ import annotations

import functools
import math
from bisect import bisect_right
from typing import NamedTuple

import numpy as np

from controllers.stairs import map_queries as mq
from controllers.stairs import search as ss
from controllers.stairs.params import (
    APPROACH_RESERVE,
    APPROACH_SPAN,
    ENERGY_SHARE,
    LOOKAHEAD_CANDIDATES,
    MAX_RISE_PER_HOP,
    NEXT_RISE_SPAN,
    PREFERRED_WEIGHT,
    STAIR_ALPHA_MAX,
    STAIR_ALPHA_MIN,
    STAIR_APEX_DOWN,
    STAIR_APEX_UP,
    STAIR_REACH,
    STALL_SPEED,
    THRUST_ALL_SHARE,
)
from leg_sim.templates.slip import (
    R_APEX_HEIGHT,
    R_NEXT_APEX_X,
    R_SPEED,
    ApexResult,
    apex_result,
)


@functools.lru_cache(maxsize=1)
def design_shank_radius() -> float:
    """The leg design's shank radius (m, :func:`leg_sim.leg_params.shank_radius` of
    ``models/leg.xml``): ``LegParams`` carries no collision geometry (its fields are the
    stance calibration's fingerprint), so the sweep check reads the design's file once."""
    import mujoco

    from leg_sim.leg_params import shank_radius
    from leg_sim.physics import LEG_XML

    return shank_radius(mujoco.MjModel.from_xml_path(str(LEG_XML)))


class StairFoothold(NamedTuple):
    """The foothold a stairs plan lands on, and its template step."""

    foot_x: float  #: absolute foot x (m)
    alpha: float  #: touchdown angle (rad)
    ground: float  #: landing ground relative to the apex's ground (m)
    level: float  #: landing ground, absolute (m)
    apex_target: float  #: next apex target above the landing ground (m)
    energy: float  #: stance energy of the template (J)
    step: ApexResult  #: the template's step with that energy


class StairsSearch:
    """The stairs candidates and the two-hop choice among them, for one terrain map
    (:class:`controllers.stairs.terrain_map.TerrainMap`), stance energy model
    (:class:`controllers.stairs.energy.StanceEnergy`) and the controller's gains.
    ``search``: the search function (default the compiled
    :func:`controllers.stairs.search.stair_search`; its ``py_func`` runs the same source
    in Python). ``shank_radius`` (m): the leg's shank radius for the stance sweep check
    (:func:`leg_sim.leg_params.shank_radius` of the compiled leg; None: the design's,
    :func:`design_shank_radius`)."""

    def __init__(self, terrain_map, energy, leg, gains, search=None, shank_radius=None) -> None:
        self.terrain_map = terrain_map
        self.energy = energy
        self.leg = leg
        self.gains = gains
        self.search = ss.stair_search if search is None else search
        g = gains
        # One keyword per SEARCH_PARAMS entry (duplicates: keyword-call shape only).
        self.params = ss.search_params(
            energy.params,
            target_apex=g.target_apex,
            nosing_margin=g.nosing_margin,
            leg_clearance=g.leg_clearance,
            reach=STAIR_REACH,
            alpha_min=STAIR_ALPHA_MIN,
            alpha_max=STAIR_ALPHA_MAX,
            next_rise_span=NEXT_RISE_SPAN,
            approach_span=APPROACH_SPAN,
            approach_reserve=APPROACH_RESERVE,
            preferred_margin=g.nosing_margin,
            preferred_weight=PREFERRED_WEIGHT,
            foot_radius=leg.foot_radius,
            shank_radius=design_shank_radius() if shank_radius is None else shank_radius,
            sweep_margin=0.0,
        )
        self.opts_up = np.array(STAIR_APEX_UP, dtype=float)
        self.opts_down = np.array(STAIR_APEX_DOWN, dtype=float)
        # target_speed's constants and the map's edges as Python floats (it runs before
        # every search; numpy scalars cost more than the arithmetic).
        tp = energy.template
        self._stance_time = math.pi * math.sqrt(tp.mass / tp.stiffness)  # s
        self._leg_l0, self._leg_gravity = float(leg.l0), float(leg.gravity)
        self._edge_list = terrain_map.edges.tolist()
        self._side_list = terrain_map.sides.tolist()

    def set_preferred_margin(self, margin: float) -> None:
        """Prefer footholds ``margin`` (m) off the stair edges from now on (the score's
        :func:`controllers.stairs.search.edge_cost`; the nosing margin stays the gains')."""
        self.params[ss.P_PREFERRED_MARGIN] = float(margin)

    def set_sweep_margin(self, margin: float) -> None:
        """Keep stance sweeps ``margin`` (m) clear of the nosing ahead from now on
        (:meth:`sweep_clearance`)."""
        self.params[ss.P_SWEEP_MARGIN] = float(margin)

    def sweep_margin(self) -> float:
        """The clearance (m) a stance sweep keeps from the nosing ahead."""
        return float(self.params[ss.P_SWEEP_MARGIN])

    def target_speed(self, x: float) -> float:
        """Target apex speed (m/s) at ``x``: the user's, or less on and before stairs, so a
        hop covers a whole number of treads: as many as keep the height change per hop
        within MAX_RISE_PER_HOP (what the thrust powers, or removes, in one stance)."""
        g = self.gains
        el = self._edge_list
        i = bisect_right(el, x - 0.5)  # the first edge in (x - 0.5, x + APPROACH_SPAN)
        if i >= len(el) or not el[i] < x + APPROACH_SPAN:
            return g.target_speed
        before, after = self._side_list[i]
        rise = abs(after - before)
        tread = el[i + 1] - el[i] if i + 1 < len(el) else math.inf
        if not math.isfinite(tread) or tread > 1.5:
            return g.target_speed
        n = max(1, int(MAX_RISE_PER_HOP / max(rise, 1e-3)))
        apex = g.target_apex + rise
        flight = 2.0 * math.sqrt(2.0 * max(0.01, apex - self._leg_l0) / self._leg_gravity)
        return min(g.target_speed, n * tread / (flight + self._stance_time))

    def approach_rise(self, x: float) -> float:
        """Rise (m) of the first stair edge within APPROACH_SPAN ahead of ``x`` when it goes
        up, plus APPROACH_RESERVE (else 0): approaching stairs up, the apex is built up
        over the run-up."""
        tm = self.terrain_map
        return mq.approach_rise(float(x), tm.edges, tm.sides, APPROACH_SPAN, APPROACH_RESERVE)

    def foothold_ok(self, fx: float, alpha: float, ground: float, apex) -> bool:
        """Is the foothold ``fx`` (m) on ``ground`` (m) at ``alpha`` (rad) safe from the apex
        ``(x, z, vx)``? (:func:`controllers.stairs.map_queries.foothold_ok`)"""
        tm, g = self.terrain_map, self.gains
        return mq.foothold_ok(
            float(fx), float(alpha), float(ground), float(apex[0]), float(apex[1]),
            float(apex[2]), tm.edges, tm.sides, g.nosing_margin, g.leg_clearance,
            float(self.leg.l0), float(self.leg.gravity),
        )  # fmt: skip

    def sweep_clearance(self, fx: float, ground: float, step) -> float:
        """Clearance (m) of the stance leg from the nosing of the riser up ahead of the
        foothold ``fx`` on ``ground`` (m, absolute) as the template's ``step`` (an
        ``ApexResult``) leaves the ground (:func:`map_queries.sweep_clearance`)."""
        tm, leg = self.terrain_map, self.leg
        return mq.sweep_clearance(
            float(fx), float(ground), float(step.liftoff_x - step.foot_x),
            float(leg.l0 + step.rest_length_change), tm.edges, tm.sides,
            float(leg.foot_radius), float(self.params[ss.P_SHANK_RADIUS]),
        )  # fmt: skip

    def candidates(
        self, x, y, v, base, fine: bool, context, energy_share=ENERGY_SHARE, bound=None, keep=1
    ) -> np.ndarray:
        """The candidate table (columns :data:`search.SCORE` ..., the template result from
        :data:`search.RESULT`) from the apex (``x``, ``y`` m above ``base``, ``v`` m/s);
        ``context``: (fit height m, fit speed m/s) of this plan;
        ``bound``: None, or a one-item list updated to the final bound (see
        :func:`search.stair_search`). Points only the map knows are asked of it."""
        fit_h, fit_v = context
        vt = self.target_speed(x)
        while True:
            t = self.terrain_map.search_terrain()
            status, table, b, missing = self.search(
                float(x), float(y), float(v), float(base), bool(fine), float(energy_share),
                bound is not None, math.inf if bound is None else float(bound[0]), int(keep),
                float(vt), float(fit_h), float(fit_v), self.params, self.opts_up,
                self.opts_down, *t,
            )  # fmt: skip
            if status == ss.DONE:
                if bound is not None:
                    bound[0] = b
                return table
            self.terrain_map.learn(missing)

    def plan(self, x: float, y: float, v: float, base: float, context) -> StairFoothold | None:
        """The stairs foothold from the apex (``x``, ``y`` m above ``base``, ``v`` m/s), None
        when no foothold keeps the leg moving (the fallbacks then place the foot). Among
        the LOOKAHEAD_CANDIDATES best, the one whose score plus the best score of the hop
        after it is least."""
        fit_v = context[1]
        n = LOOKAHEAD_CANDIDATES
        scored = self.candidates(x, y, v, base, True, context, bound=[math.inf], keep=n)
        if not len(scored):  # nothing within the thrust's comfortable range: use all it has
            scored = self.candidates(x, y, v, base, True, context, energy_share=THRUST_ALL_SHARE)
        if not len(scored):  # a safe foothold still beats a fall: the apex will fall short
            scored = self.candidates(x, y, v, base, True, context, energy_share=math.inf)
        if not len(scored):
            return None
        # A foothold whose next apex has (almost) stopped is a dead end on stairs: with
        # nothing better, the fallbacks place the foot behind the hip to speed up instead.
        moving = scored[:, ss.RESULT + R_SPEED] + fit_v >= STALL_SPEED
        if not moving.any() and v >= STALL_SPEED:
            return None
        pick = self._two_hop_pick(x, scored, context)
        row = scored[pick].tolist()
        return StairFoothold(
            foot_x=row[ss.FOOT_X],
            alpha=row[ss.ALPHA],
            ground=row[ss.GROUND],
            level=row[ss.LEVEL],
            apex_target=row[ss.APEX_TARGET],
            energy=row[ss.ENERGY],
            step=apex_result(row[ss.RESULT :]),  # the list: numpy scalars cost more
        )

    def _two_hop_pick(self, x: float, scored: np.ndarray, context) -> int:
        """Row of ``scored`` with the least two-hop cost: this hop's score plus the best
        score of the hop after it (from the predicted next apex), so the strides line up
        with the treads a hop ahead. The hops after are planned within the thrust's
        comfortable share; when the pick so found leads to a stall or to no hop at all,
        the choice is made again with each hop after planned as :meth:`plan` would plan
        it there: with all the thrust has where nothing is within the share (a climb onto
        a landing that needs it is no dead end)."""
        pick, stalls = self._lookahead(x, scored, context, thrust_all=False)
        if stalls:
            pick, _ = self._lookahead(x, scored, context, thrust_all=True)
        return pick

    def _lookahead(self, x: float, scored: np.ndarray, context, thrust_all: bool):
        """(row of the least two-hop cost, whether its hop after stalls or is missing):
        :meth:`_two_hop_pick`'s search, the hops after within ENERGY_SHARE, or with
        ``thrust_all`` within THRUST_ALL_SHARE where nothing is within ENERGY_SHARE."""
        fit_h, fit_v = context
        scores = scored[:, ss.SCORE].tolist()
        order = sorted(range(len(scores)), key=scores.__getitem__)  # stable, as list.sort
        pick, best, pick_speed = order[0], math.inf, 0.0
        r = ss.RESULT
        for i in order[:LOOKAHEAD_CANDIDATES]:
            if scores[i] >= best:  # scores are >= 0: no later (worse) candidate can win
                break
            row = scored[i].tolist()  # one list per row: numpy scalars cost more
            # Only next hops that could make this total the best matter (a margin over
            # round-off keeps every one that could).
            room = best - scores[i]
            nxt_apex = (
                x + row[r + R_NEXT_APEX_X],
                row[r + R_APEX_HEIGHT] + fit_h,
                max(0.0, row[r + R_SPEED] + fit_v),
                row[ss.LEVEL],
            )
            bound = room * (1.0 + 1e-12) + 1e-12
            nxt = self.candidates(*nxt_apex, False, context, bound=[bound])
            if thrust_all and not len(nxt) and not len(self.candidates(*nxt_apex, False, context)):
                nxt = self.candidates(
                    *nxt_apex, False, context, energy_share=THRUST_ALL_SHARE, bound=[bound]
                )
            if not len(nxt):
                continue
            nxt_scores = nxt[:, ss.SCORE].tolist()
            j = min(range(len(nxt_scores)), key=nxt_scores.__getitem__)
            total = scores[i] + nxt_scores[j]
            if total < best:
                pick, best, pick_speed = i, total, float(nxt[j, r + R_SPEED])
        return pick, best == math.inf or pick_speed + fit_v < STALL_SPEED
