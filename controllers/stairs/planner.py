"""Foothold planning for the jointed leg's phase controller (:mod:`controllers.hopper.phases`).

At every apex (or at liftoff, for the coming apex) :meth:`FootholdPlanner.plan` picks the
touchdown angle and the stance energy of the next landing: on stairs the foothold-first
search (:class:`controllers.stairs.stairs_search.StairsSearch`), elsewhere (or when it
finds nothing) the running deadbeat of the fitted SLIP template (the landing height at
the predicted foothold found by a fixed point, targets moved when the foothold is
unsafe, the touchdown angle itself moved as a last resort, hopping in place when no
angle gives a step). A flight drifting backwards is braked by the template run in the
mirrored frame (:mod:`controllers.stairs.brake`); where no brake is safe, a moved foot
stays behind the hip and a hop in place aims at rest. A plan asking the thrust for more
than it has gets the most it has.
The planner owns its terrain map (:class:`controllers.stairs.terrain_map.TerrainMap`,
known courses only) and its stance energy model
(:class:`controllers.stairs.energy.StanceEnergy`); the constants are
:mod:`controllers.stairs.params`. Units: m, m/s, rad, J, s.
"""

from __future__ import annotations

import math

from controllers.deadbeat.running import RunningDeadbeat
from controllers.hopper.template_fit import template_step
from controllers.stairs.brake import brake_record
from controllers.stairs.energy import StanceEnergy
from controllers.stairs.params import (
    BACKWARD_BRAKE_REACH,
    BEHIND_MIN_SPEED,
    BRAKE_MIN_SPEED,
    HOP_IN_PLACE_ALPHA,
    MARGIN_SDS,
    MARGIN_SLACK,
    RAIBERT_GAIN,
    SAFE_ALPHA_MAX,
    SAFE_SPEED_MISS,
    STAIR_REACH,
    SWEEP_SDS,
)
from controllers.stairs.records import HopRecord
from controllers.stairs.stairs_search import StairsSearch
from controllers.stairs.terrain_map import TerrainMap

#: Target changes (speed m/s, apex m) tried in turn when the deadbeat's foothold is unsafe.
SAFE_TRIALS = ((0.0, 0.0), (-0.2, 0.0), (0.2, 0.0), (-0.4, 0.05), (0.4, 0.0))


class FootholdPlanner:
    """Plans each landing (module doc) for the leg ``leg`` (``LegParams``), its ``gains``,
    fitted ``template`` (``SlipParams``), ``calibration`` and ``deadbeat`` (a callable
    with :func:`running_deadbeat`'s signature). ``edges``: stair edges (m) to keep
    footholds off, None: found on the map. ``shank_radius`` (m): the compiled leg's
    (:func:`leg_sim.leg_params.shank_radius`; None: the design's). ``map_sd`` (m): the
    stated sd of the map's nosing positions (a surveyed map; 0: exact). :meth:`reset`
    takes the course map."""

    def __init__(
        self,
        leg,
        gains,
        template,
        calibration,
        deadbeat,
        edges=None,
        shank_radius=None,
        map_sd: float = 0.0,
    ) -> None:
        self.leg = leg
        self.shank_radius = shank_radius
        self.map_sd = float(map_sd)
        self._gains = gains
        self.template = template
        self.calibration = calibration
        self.deadbeat = deadbeat
        self.edges = edges
        self.energy = StanceEnergy(leg, template, calibration)
        self.terrain_map: TerrainMap | None = None
        self.stairs: StairsSearch | None = None
        self.foothold_sd = 0.0  #: the estimated sd (m) of where a planned foot lands
        self._fit_h = 0.0  #: the height offset (m) the plan being made aims with
        self._fit_v = 0.0  #: and its speed offset (m/s)
        self._liftoff_vx = 0.0  #: the signed CoM speed at the last liftoff (m/s)

    @property
    def gains(self):
        """The controller's ``PhaseGains`` the plans use (targets, margins)."""
        return self._gains

    @gains.setter
    def gains(self, gains) -> None:
        self._gains = gains
        if self.terrain_map is not None:
            self.stairs = self._search(gains)
            self.set_foothold_sd(self.foothold_sd)

    def _search(self, gains) -> StairsSearch:
        """The stairs search on the current map with ``gains``."""
        return StairsSearch(
            self.terrain_map, self.energy, self.leg, gains, shank_radius=self.shank_radius
        )

    def edge_sd(self) -> float:
        """The sd (m) of a planned foothold's distance to a nosing: the foothold's own
        (:attr:`foothold_sd`) and the map's nosing position (:attr:`map_sd`), independent."""
        return math.hypot(self.foothold_sd, self.map_sd)

    def preferred_margin(self) -> float:
        """The margin (m) off the stair edges the stairs plans prefer: the gains' nosing
        margin, plus :data:`MARGIN_SDS` sd of the foothold's distance to the edge
        (:meth:`edge_sd`) less :data:`MARGIN_SLACK` when that is more (a noisy state
        estimate, a surveyed map; :func:`controllers.stairs.search.edge_cost`)."""
        extra = MARGIN_SDS * self.edge_sd() - MARGIN_SLACK
        return self.gains.nosing_margin + (extra if extra > 0.0 else 0.0)

    def set_foothold_sd(self, sd: float) -> None:
        """The sd (m) of where a planned foot lands, from the state estimate's noise: the
        plans from now on prefer :meth:`preferred_margin` off the stair edges and stance
        sweeps :data:`SWEEP_SDS` sd (:meth:`edge_sd`) clear of the nosing ahead."""
        self.foothold_sd = float(sd) if math.isfinite(sd) and sd > 0.0 else 0.0
        if self.stairs is not None:
            self.stairs.set_preferred_margin(self.preferred_margin())
            self.stairs.set_sweep_margin(SWEEP_SDS * self.edge_sd())

    def reset(self, terrain) -> None:
        """Start a run on the course map ``terrain(x)`` (m; None: blind)."""
        if terrain is None:
            self.terrain_map = self.stairs = None
            return
        self.terrain_map = TerrainMap(terrain, self.edges)
        self.stairs = self._search(self.gains)
        self.set_foothold_sd(0.0)

    def target_speed(self, x: float) -> float:
        """Target apex speed (m/s) at ``x`` (less on and before stairs)."""
        if self.stairs is None:
            return self.gains.target_speed
        return self.stairs.target_speed(x)

    def fitted_apex(self, apex: float, speed: float, fit) -> float:
        """The fitted template's next apex (m) for the template's ``apex`` (m) and ``speed``
        (m/s): plus the calibrated apex offset at that speed and the residual ``fit``."""
        return apex + fit.height + self.calibration.apex_height_offset(max(0.0, speed))

    def plan(self, x, y, v, time, ground, fit, stride=None, liftoff_vx=0.0) -> HopRecord:
        """The plan of the landing after the apex (``x`` m, ``y`` m above ``ground``, ``v``
        m/s) at ``time`` (s), with the residual ``fit`` (``ResidualFit``); ``stride``: the
        last apex-to-apex distance (m, None: unknown); ``liftoff_vx``: the signed CoM speed
        at the last liftoff (m/s; drifting back, hopping in place brakes)."""
        # The calibrated apex offset grows with the next apex's speed: plans aim with it at
        # this hop's target speed; the record predicts with the speed the plan gives.
        self._fit_h = fit.height + self.calibration.apex_height_offset(self.target_speed(x))
        self._fit_v = fit.speed
        self._liftoff_vx = liftoff_vx
        rec = None
        tm = self.terrain_map
        if liftoff_vx < -BRAKE_MIN_SPEED:
            rec = brake_record(self, x, y, v, time, ground, -liftoff_vx, self._fit_h)
            if rec is not None:
                rec.fitted_apex = self.fitted_apex(rec.predicted_apex, 0.0, fit)
                rec.fitted_speed = rec.predicted_speed
                return rec
        if tm is not None and tm.edges_near(x - 0.3, x + STAIR_REACH + 0.5):
            f = self.stairs.plan(x, y, v, ground, (self._fit_h, self._fit_v))
            if f is not None:
                r = f.step
                rec = self._record(
                    x, y, v, time, ground, f.level, f.apex_target, r.speed + fit.speed,
                    f.alpha, f.energy,
                )  # fmt: skip
                rec.predicted_apex, rec.predicted_speed = float(r.apex_height), float(r.speed)
                rec.feasible, rec.message = True, "ok (stairs: foothold first)"
                rec.predicted_foothold_x = f.foot_x
        if rec is None:
            rec = self._deadbeat_plan(x, y, v, time, ground, stride)
        self.limit_to_thrust(rec)
        rec.fitted_apex = self.fitted_apex(rec.predicted_apex, rec.predicted_speed, fit)
        rec.fitted_speed = rec.predicted_speed + fit.speed
        return rec

    def _record(self, x, y, v, time, ground, landing, yt, vt, alpha, energy) -> HopRecord:
        return HopRecord(
            apex_time=float(time), apex_x=x, apex_height=y, speed=v, ground=ground,
            landing_ground=landing, target_apex=yt, target_speed=float(vt),
            alpha=float(alpha), energy_input=float(energy), predicted_apex=math.nan,
            predicted_speed=math.nan, fitted_apex=math.nan, fitted_speed=math.nan,
            feasible=False, message="",
        )  # fmt: skip

    def limit_to_thrust(self, rec: HopRecord, mirrored: bool = False) -> bool:
        """A plan asking the thrust for more than it has (level-ground deadbeat, moved
        footholds and the stairs' last resorts do not check) gets the most it has, and the
        template's prediction for that: the landing is the same, the prediction honest.
        ``mirrored``: a brake's plan (:mod:`controllers.stairs.brake`), judged in the
        mirrored frame at the drift's speed, its predicted speed signed. True if capped."""
        speed, alpha, sign = rec.speed, rec.alpha, 1.0
        if mirrored:
            speed, alpha, sign = -self._liftoff_vx, math.pi - rec.alpha, -1.0
        capped = self.energy.thrust_capped(
            rec.apex_height, speed, alpha, rec.landing_ground - rec.ground, rec.energy_input
        )
        if capped is None:
            return False
        rec.energy_input, step = capped
        rec.predicted_apex = float(step.apex_height)
        rec.predicted_speed = sign * float(step.speed)
        rec.message += "; thrust-limited"
        return True

    def _foothold_ok(self, fx, alpha, ground, apex) -> bool:
        if self.stairs is None:
            return True
        if self._liftoff_vx < 0.0:  # drifting back: the check takes the signed speed
            apex = (apex[0], apex[1], self._liftoff_vx)
        return self.stairs.foothold_ok(fx, alpha, ground, apex)

    def _sweep_ok(self, fx: float, ground: float, step) -> bool:
        """Does the template's ``step`` (an ``ApexResult``) from the foothold ``fx`` on
        ``ground`` (m, absolute) keep the stance leg off the nosing of the riser ahead, the
        foot landing as planned? (:meth:`StairsSearch.sweep_clearance`; the stairs search
        checks its own candidates in its kernel. The fallbacks keep no sweep margin: one
        of 3 sd of the foothold refused moved footholds and hops in place the noise row's
        climbs needed, and broke 2 of its first 82 trials that completed without it.)"""
        if self.stairs is None:
            return True
        return self.stairs.sweep_clearance(fx, ground, step) >= 0.0

    def _deadbeat_plan(self, x, y, v, time, base, stride) -> HopRecord:
        """The running deadbeat's plan (module doc)."""
        g, tm = self.gains, self.terrain_map
        approach = self.stairs.approach_rise(x) if tm is not None else 0.0
        trials = SAFE_TRIALS if tm is not None and tm.edges.size else SAFE_TRIALS[:1]
        # Apex-to-apex distance of the last hop (or one stride at the target speed).
        stride = stride if stride is not None else max(0.3, 0.5 * g.target_speed)
        v_here = self.target_speed(x)
        best = None
        for dv, dy in trials:
            vt = max(0.05, v_here + dv)
            res, h, yt, fx = self._landing_fixed_point(x, y, v, base, vt, dy, approach, stride)
            safe = self._foothold_ok(fx, res.alpha, base + h, (x, y + base, v))
            score = (not res.feasible, not safe)
            if best is None or score < best[0]:
                best = (score, (res, h, yt, vt, fx))
            if safe and res.feasible:
                break
        (_, unsafe), (res, h, yt, vt, fx) = best
        if not math.isfinite(res.predicted_apex):
            # No touchdown angle gives a step at all (too slow for the targets): hop in
            # place, the leg near vertical, with the energy for the target height.
            res = self._hop_in_place(y, v, base, yt, x, res.message)
            fx = x + res.foot_x
            h = tm.height(fx) - base if tm is not None else 0.0
            unsafe = not self._foothold_ok(fx, res.alpha, base + h, (x, y + base, v))
            step = template_step(self.template, y, v, res.alpha, h, res.energy_input)
            unsafe = unsafe or not self._sweep_ok(fx, base + h, step)
        rec = self._record(x, y, v, time, base, base + h, yt, vt, res.alpha, res.energy_input)
        rec.predicted_apex, rec.predicted_speed = (
            float(res.predicted_apex),
            float(res.predicted_speed),
        )
        rec.feasible, rec.message, rec.predicted_foothold_x = bool(res.feasible), res.message, fx
        if unsafe and math.isfinite(rec.alpha):
            self._move_off_edges(rec, x, y, v, base, yt, v_here)
        return rec

    def _landing_fixed_point(self, x, y, v, base, vt, dy, approach, stride):
        """The deadbeat for the target speed ``vt`` and apex ``dy`` over the nominal, with
        the landing height at its own predicted foothold (a fixed point; the apex after
        it raised to clear the rise a ``stride`` further): (decision, relative ground,
        apex target, foot x)."""
        g, tm = self.gains, self.terrain_map
        h = lift = 0.0
        for _ in range(4):
            yt = g.target_apex + dy + max(lift, approach)
            res = self.deadbeat(
                self.template, y, v, h, yt - self._fit_h, max(0.0, vt - self._fit_v)
            )
            fx = x + res.foot_x if math.isfinite(res.foot_x) else x
            if tm is None:
                break
            h_new = tm.height(fx) - base
            lift_new = max(0.0, tm.height(fx + stride) - base - h_new)
            if abs(h_new - h) < 1e-6 and abs(lift_new - lift) < 1e-6:
                break
            h, lift = h_new, lift_new
        return res, h, yt, fx

    def _move_off_edges(self, rec: HopRecord, x, y, v, base, yt, v_here) -> None:
        """No target gives a safe foothold: move the touchdown angle itself
        (:meth:`_safe_alpha`), and give that landing the stance energy for the apex target
        (its speed then differs; the next hop corrects it)."""
        target = yt - self._fit_h
        a2, fx2 = self._safe_alpha(
            x, y, v, base, rec.alpha, target, v_here - self._fit_v, rec.energy_input,
            behind=self._liftoff_vx < -BEHIND_MIN_SPEED,
        )  # fmt: skip
        if a2 is None:
            return
        h = float(self.terrain_map.terrain(fx2)) - base
        rec.alpha, rec.predicted_foothold_x, rec.feasible = a2, fx2, False
        rec.landing_ground = base + h
        rec.message = f"foothold moved off a stair edge (alpha {math.degrees(a2):.1f} deg)"
        sol = self.energy.energy_for_apex(y, v, a2, h, target)
        if sol is not None:
            rec.energy_input, r2 = sol
        else:  # the template cannot reach the target from there: predict as is
            r2 = template_step(self.template, y, v, a2, h, rec.energy_input)
        rec.predicted_apex, rec.predicted_speed = float(r2.apex_height), float(r2.speed)

    def _hop_in_place(self, y, v, base, yt, x, why) -> RunningDeadbeat:
        """A near-vertical landing (at most :data:`HOP_IN_PLACE_ALPHA` ahead, up to 3 cm
        behind when slow) with the stance energy that brings the next apex to ``yt``, as a
        deadbeat-shaped decision (feasible=False)."""
        # Raibert's foot placement: the neutral point v Ts / 2 ahead, shifted back by a
        # gain times the speed shortfall so a slow hop speeds up (never backwards).
        # Drifting backwards (the planner's speeds are clipped at 0), the neutral point is
        # behind the hip: place the foot behind it, up to BACKWARD_BRAKE_REACH, to brake.
        # A drift the brake was asked to stop (faster than BRAKE_MIN_SPEED) but could not
        # aims at rest, not at the stairs speed: from 0.3-0.6 m/s back, aiming on at the
        # stairs speed sent the leg forward at 0.9-1.3 m/s into the next riser.
        ts = math.pi * math.sqrt(self.template.mass / self.template.stiffness)
        vt = 0.0 if self._liftoff_vx < -BRAKE_MIN_SPEED else self.target_speed(x)
        back = self._liftoff_vx < 0.0
        vs = self._liftoff_vx if back else v
        off = 0.5 * vs * ts + RAIBERT_GAIN * (vs - vt)
        lo = -BACKWARD_BRAKE_REACH if back else -0.05
        a = math.acos(min(max(off / self.leg.l0, lo), math.cos(HOP_IN_PLACE_ALPHA)))
        h = 0.0
        if self.terrain_map is not None:
            h = self.terrain_map.height(x + self.leg.l0 * math.cos(a)) - base
        sol = self.energy.energy_for_apex(y, v, a, h, yt - self._fit_h)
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

    def _safe_alpha(
        self, x, y, v, base, alpha0, target, speed, energy, span=0.175, step=0.0044, behind=False
    ):
        """A touchdown angle within ``span`` rad of ``alpha0`` (in ``step`` rad) whose
        ballistic foothold is safe: the one from which the template reaches the apex
        ``target`` (m above the landing ground) moving forward with the next speed nearest
        ``speed`` (m/s; ties: the nearer angle) when that is within SAFE_SPEED_MISS, else
        the nearest safe one whose step (with the energy for ``target``, or where none
        reaches it the ``energy`` planned, J) is not predicted more than SAFE_SPEED_MISS
        above ``speed`` where two risers up lie within STAIR_REACH of its foothold, else
        the nearest safe one; ``behind``: the foot behind the hip only (drifting back, a
        foot ahead speeds the drift up). Returns (alpha, foot x) or (None, None)."""
        l0, grav = self.leg.l0, self.leg.gravity
        t = self.terrain_map.terrain
        nearest = first = (None, None)
        best, best_err = (None, None), math.inf
        for k in range(1, int(span / step) + 1):
            for a in (alpha0 - k * step, alpha0 + k * step):
                if not (0.2 < a < SAFE_ALPHA_MAX and (a >= 0.5 * math.pi or not behind)):
                    continue
                fx = x
                for _ in range(3):
                    drop = y - (float(t(fx)) - base) - l0 * math.sin(a)
                    if drop <= 0.0:
                        break
                    fx = x + v * math.sqrt(2.0 * drop / grav) + l0 * math.cos(a)
                else:
                    ground = float(t(fx))
                    if not self._foothold_ok(fx, a, ground, (x, y + base, v)):
                        continue
                    sol = self.energy.energy_for_apex(y, v, a, ground - base, target)
                    if sol is not None and not self._sweep_ok(fx, ground, sol[1]):
                        continue  # the stance would sweep the shank onto the nosing ahead
                    if first[0] is None:
                        first = (a, fx)
                    if nearest[0] is None:
                        # A step far above the stairs speed overshoots the tread past the
                        # next riser up into the one after it (where there is one); a slow
                        # one (or none: no next apex) leaves the next hop to recover.
                        h = ground - base
                        r = (
                            sol[1]
                            if sol is not None
                            else template_step(self.template, y, v, a, h, energy)
                        )
                        fast = r.speed > speed + SAFE_SPEED_MISS
                        if not (fast and self.terrain_map.rises_ahead(fx, STAIR_REACH) >= 2):
                            nearest = (a, fx)
                    if sol is not None and sol[1].speed >= 0.0:
                        err = abs(sol[1].speed - speed)
                        if err < best_err:
                            best, best_err = (a, fx), err
        if best_err <= SAFE_SPEED_MISS:
            return best
        return nearest if nearest[0] is not None else first
