"""Phase I-III state machine and joint-level tracking for the jointed leg (seed section 4.2).

Phases (names as logged):

* ``I`` stance: the knee motor holds the knee straight (PD pushing into the straight
  stop), the hip is free (zero torque) so the leg pivots on the foot; at maximum
  compression (the springs' compression rate turns negative) the thrust actuator
  applies ``F = E_in / c1_b`` until liftoff, ``c1_b`` the upper spring's compression
  at the bottom: the work ``F c1_b`` is the energy the deadbeat asked for plus the
  expected loss. ``F / k1`` is the rest-length shift of the series leg.
* ``IIa`` flight after liftoff: the knee rotor folds the shank while the hip drives
  the thigh to vertical (stair clearance).
* ``IIb``: swing the thigh to the touchdown angle and extend the knee.
* ``III``: straight leg held at the touchdown angle; free fall to contact.

Transitions use sensed quantities only: foot touch force (touchdown/liftoff), spring
compression and rate (bottom of stance), joint angles (II a -> II b -> III) and the
sign of the body's vertical velocity (apex). At every apex the running deadbeat of the
SLIP template fitted to this leg (:mod:`controllers.anchor_template`) picks the
touchdown angle and the energy for the landing ground at the predicted foothold
(the course height when the course is known; the last sensed foothold height when
blind). On stairs the foothold is kept a margin away from nosings/risers by adjusting
the speed/height targets of this hop. Per hop the controller records the template's
predicted next apex and the measured one (:attr:`PhaseController.hops`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controllers.anchor_template import (
    ResidualFit,
    WarmDeadbeat,
    damping_loss,
    impact_loss,
    slip_params_for,
    template_step,
)
from controllers.deadbeat_running import RunningDeadbeat
from controllers.running_course import alpha_for_foot
from leg_sim.sim import JointCommand
from leg_sim.validation import check_positive, check_real

PHASES = ("I", "IIa", "IIb", "III")
#: Footholds on stairs are searched this far (m) ahead of the apex.
STAIR_REACH = 1.3
#: The apex after a landing is raised by the rise of the ground this far (m) past the foot.
NEXT_RISE_SPAN = 0.35
#: Approaching stairs up, the apex is raised for the first rise this far (m) ahead.
APPROACH_SPAN = 3.0
#: Time (s) over which the stance thrust ramps in.
THRUST_RAMP = 0.015
#: Thrust work (J) above which a hop updates the fitted thrust efficiency.
EFFICIENCY_MIN_WORK = 60.0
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
#: Stair footholds (best first) whose next hop is also evaluated.
LOOKAHEAD_CANDIDATES = 15
#: Extra apex height (m) built up before stairs up: an energy reserve for the climb.
APPROACH_RESERVE = 0.2
#: Largest height change (m) per hop on stairs (the thrust's energy per stance).
MAX_RISE_PER_HOP = 0.2


@dataclass(frozen=True)
class PhaseGains:
    """Targets and joint-level gains.

    ``target_apex`` (m above the landing ground) and ``target_speed`` (m/s) of every
    apex; hip/knee PD gains (N m/rad, N m s/rad); ``knee_hold`` (N m) pushes the
    straight knee into its stop in stance and phase III; ``fold_angle`` (rad) of the
    knee in IIa where stair edges lie ahead, ``fold_angle_level`` (rad) elsewhere (a
    small fold swings and settles faster); ``vertical_tol`` (rad) thigh angle ending
    IIa; ``straight_tol`` (rad) knee angle ending IIb; ``touch_force`` (N)
    touchdown/liftoff threshold;
    ``nosing_margin`` (m) clearance of the foothold from any stair edge;
    ``leg_clearance`` (m) the straight leg must keep above a nosing it passes over at
    touchdown; ``fit_gain`` weight of each hop in the residual fit (0 disables it);
    ``refractory`` (s) after liftoff during which foot contact (the foot bouncing off
    the ground) is not a touchdown.
    """

    target_apex: float = 1.1
    target_speed: float = 1.0
    hip_kp: float = 10000.0
    hip_kd: float = 400.0
    knee_kp: float = 3000.0
    knee_kd: float = 80.0
    knee_hold: float = 20.0
    fold_angle: float = 1.4
    fold_angle_level: float = 0.5
    vertical_tol: float = 0.08
    straight_tol: float = 0.03
    touch_force: float = 10.0
    nosing_margin: float = 0.06
    leg_clearance: float = 0.08
    fit_gain: float = 0.5
    refractory: float = 0.03

    def __post_init__(self):
        check_real("target_apex", self.target_apex, lo=0.3, hi=3.0)
        check_real("target_speed", self.target_speed, lo=0.0, hi=6.0)
        for f in ("hip_kp", "hip_kd", "knee_kp", "knee_kd"):
            check_positive(f, getattr(self, f))
        check_real("knee_hold", self.knee_hold, lo=0.0, hi=1e3)
        check_real("fold_angle", self.fold_angle, lo=0.0, hi=3.0)
        check_real("fold_angle_level", self.fold_angle_level, lo=0.0, hi=3.0)
        check_positive("vertical_tol", self.vertical_tol)
        check_positive("straight_tol", self.straight_tol)
        check_positive("touch_force", self.touch_force)
        check_real("nosing_margin", self.nosing_margin, lo=0.0, hi=1.0)
        check_real("leg_clearance", self.leg_clearance, lo=0.0, hi=1.0)
        check_real("fit_gain", self.fit_gain, lo=0.0, hi=1.0)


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


class PhaseController:
    """The jointed leg's hopping controller (see the module doc).

    ``leg``: the robot's ``LegParams`` (design data a robot knows about itself);
    ``gains``: :class:`PhaseGains`; ``edges``: x positions (m) of stair nosings/risers
    to keep footholds away from (None: found from the terrain map when one is given);
    ``deadbeat``: a callable with :func:`running_deadbeat`'s signature (a
    ``RunningDeadbeatTable`` is faster).
    """

    def __init__(self, leg, gains: PhaseGains | None = None, *, edges=None, deadbeat=None):
        self.leg = leg
        self.gains = gains or PhaseGains()
        self.template = slip_params_for(leg)
        self.deadbeat = deadbeat or WarmDeadbeat()
        self._edges_given = None if edges is None else np.sort(np.asarray(edges, dtype=float))
        self.fit = ResidualFit(gain=self.gains.fit_gain)
        self.phase = "III"
        self.hops: list[HopRecord] = []
        lp = leg
        self._masses = (lp.m1 + 0.5 * lp.segment_mass, lp.m2 + 0.5 * lp.segment_mass, lp.m3)
        mh, mk, mf = self._masses
        # Hip minus CoM height with the straight leg vertical: the template's point mass
        # is the hip, its flight is the CoM's, so apex heights are CoM + this offset.
        self._hip_offset = (mk * lp.upper_length + mf * (lp.l0 - lp.foot_radius)) / (mh + mk + mf)
        self.phase_log: list[tuple[float, str]] = []

    # ----------------------------------------------------------------- helpers
    def _leg_geometry(self, o) -> tuple[float, float]:
        """Straight-leg length (m) and angle from the horizontal (rad), from the joints."""
        length = self.leg.l0 - o.joint_pos[1] - o.joint_pos[3]
        return length, math.pi / 2 - o.joint_pos[0]

    def _foot_xz(self, o) -> tuple[float, float]:
        """Sole position from the torso estimate and the joint angles (m)."""
        lp = self.leg
        hip, c1, knee, c2 = o.joint_pos
        lu = lp.upper_length - c1
        ll = lp.lower_length - c2
        x = o.body_pos[0] + lu * math.sin(hip) + ll * math.sin(hip - knee)
        z = o.body_pos[1] - lu * math.cos(hip) - ll * math.cos(hip - knee)
        return x, z

    def _com(self, o) -> tuple[float, float, float, float]:
        """Centre of mass (x, z) and velocity (vx, vz) from the torso estimate and the joints.

        The masses sit at the hip (m1 and the thigh), knee (m2 and the shank) and foot
        centre (m3), as the leg's design places them (LegParams).
        """
        lp = self.leg
        hip, c1, knee, c2 = o.joint_pos.tolist()
        dhip, dc1, dknee, dc2 = o.joint_vel.tolist()
        lu = lp.upper_length - c1
        ll = lp.lower_length - lp.foot_radius - c2
        s1, k1 = math.sin(hip), math.cos(hip)
        s2, k2 = math.sin(hip - knee), math.cos(hip - knee)
        kx, kz = lu * s1, -lu * k1
        kvx, kvz = -dc1 * s1 + lu * k1 * dhip, dc1 * k1 + lu * s1 * dhip
        w = dhip - dknee
        fx, fz = kx + ll * s2, kz - ll * k2
        fvx, fvz = kvx - dc2 * s2 + ll * k2 * w, kvz + dc2 * k2 + ll * s2 * w
        mh, mk, mf = self._masses
        M = mh + mk + mf
        bx, bz = o.body_pos
        bvx, bvz = o.body_vel
        return (
            bx + (mk * kx + mf * fx) / M,
            bz + (mk * kz + mf * fz) / M,
            bvx + (mk * kvx + mf * fvx) / M,
            bvz + (mk * kvz + mf * fvz) / M,
        )

    def _fold_clear(self, o) -> bool:
        """May the knee fold? Folding swings the foot back: with a known course, wait until
        the sole is above the terrain behind it (a riser behind the foot on the way down)."""
        t = self._terrain
        if t is None or self._edges.size == 0:
            return True
        fx, fz = self._foot_xz(o)
        reach = self.leg.lower_length
        behind = self._edges[(self._edges > fx - reach) & (self._edges < fx)]
        if behind.size == 0:
            return True
        top = max(self._edge_side(ex, -1) for ex in behind)
        return fz > top + self.gains.leg_clearance

    def _fold_for(self, x: float) -> float:
        """Knee fold for this flight (liftoff at hip ``x``): the full fold with a rise up to
        1 m ahead or a stair edge within 0.3 m, the small level fold elsewhere."""
        e = self._edges
        if e.size:
            if np.any(np.abs(e - x) < 0.3):
                return self.gains.fold_angle
            for ex in e[(e >= x) & (e < x + 1.0)]:
                if self._edge_side(ex, 1) > self._edge_side(ex, -1):
                    return self.gains.fold_angle
        return self.gains.fold_angle_level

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

    # ----------------------------------------------------------------- protocol
    def reset(self, o) -> None:
        self.phase = "III" if o.foot_force < self.gains.touch_force else "I"
        self.phase_log = [(float(o.time), self.phase)]
        self.hops = []
        self.fit = ResidualFit(gain=self.gains.fit_gain)
        self._terrain = o.terrain
        if self._edges_given is not None:
            self._edges = self._edges_given
        elif o.terrain is not None:
            self._edges = self._find_edges(o.terrain)
        else:
            self._edges = np.zeros(0)
        fx, fz = self._foot_xz(o)
        self._edge_cache: dict = {}
        self._table = None
        if o.terrain is not None:
            xs = np.arange(-5.0, 205.0, 0.005)
            self._table = (-5.0, 200.0, np.asarray(o.terrain(xs), dtype=float).tolist())
        self._ground = float(o.terrain(o.body_pos[0])) if o.terrain is not None else 0.0
        self._landing = self._ground
        self._alpha = math.radians(75.0)
        self._energy = 0.0
        self._thrust = 0.0
        self._bottom = False
        self._rate_prev = 0.0
        self._current: HopRecord | None = None
        self._stride: float | None = None
        self._pending: HopRecord | None = None
        self._td_speed = 0.0
        self._liftoff_time = -math.inf
        self._planned = False
        self._efficiency = 1.0  #: fitted share of the thrust's work the stance keeps
        self._work = 0.0
        self._bottom_time = 0.0
        self._ramped = False
        self._thrust_full = 0.0
        self._fold = self.gains.fold_angle_level
        self.touchdown_errors: list[float] = []
        self.cmd = JointCommand()
        self._cmd_key = None
        com = self._com(o)
        self._vz_prev = com[3]
        if self.phase != "I" and com[3] <= 0.0:
            self._on_apex(o, com)  # starting at (or after) an apex: plan this flight now

    def act(self, o) -> JointCommand:
        g = self.gains
        # Fast paths: the long stretches where nothing can change (phase III away from the
        # apex, waiting for touchdown; stance after the thrust ramp, waiting for liftoff).
        ph = self.phase
        if ph == "III":
            if o.foot_force <= g.touch_force:
                bvz = o.body_vel[1]
                if not -0.4 < bvz < 0.4:
                    self._vz_prev = float(bvz)
                    return self.cmd
        elif ph == "I" and self._ramped and o.foot_force > g.touch_force:
            return self.cmd
        hip, c1, knee, c2 = o.joint_pos.tolist()
        touching = o.foot_force > g.touch_force
        # The CoM's vertical velocity is needed only near an apex: elsewhere its sign is
        # the torso's (the swinging leg's masses move the CoM by well under 0.4 m/s).
        bvz = float(o.body_vel[1])
        if self.phase != "I" and -0.4 < bvz < 0.4:
            com = self._com(o)
            vz = com[3]
        else:
            com = None
            vz = bvz

        # ---- transitions -------------------------------------------------------
        if self.phase != "I" and touching and o.time - self._liftoff_time > g.refractory:
            self._on_touchdown(o)
        elif self.phase == "I" and not touching and self._bottom:
            self._enter("IIa", o.time)
            self._thrust = 0.0
            self._liftoff_time = float(o.time)
            self._planned = False
            self._fold = self._fold_for(float(o.body_pos[0]))
        if not self._planned and self.phase == "IIa" and o.foot_force <= 0.5 * g.touch_force:
            self._on_liftoff(o)  # ballistic from here: plan the next landing now
        if self.phase != "I" and self._vz_prev > 0.0 >= vz:
            self._on_apex(o, com if com is not None else self._com(o))
        self._vz_prev = vz
        if (
            self.phase == "IIa"
            and abs(hip) < g.vertical_tol
            and (knee > 0.35 * self._fold or o.time - self._liftoff_time > 0.08)
        ):
            self._enter("IIb", o.time)
        target_hip = math.pi / 2 - self._alpha
        if self.phase == "IIb" and knee < g.straight_tol and abs(hip - target_hip) < g.straight_tol:
            self._enter("III", o.time)

        # ---- joint-level set-points (the drives run the servos every physics step) --
        ph = self.phase
        if ph == "I":
            rate = o.joint_vel[1] + o.joint_vel[3]
            if not self._bottom and self._rate_prev > 0.0 >= rate and c1 + c2 > 0.005:
                self._bottom = True
                self._bottom_time = float(o.time)
                self._thrust_full = self._thrust_for(c1)
            self._rate_prev = rate
            if self._bottom:
                # Ramp the thrust in over THRUST_RAMP (about the knee mode's period) so the
                # knee mass between the springs is not set ringing by a force step.
                ramp = min(1.0, (o.time - self._bottom_time) / THRUST_RAMP)
                self._thrust = ramp * self._thrust_full
                self._ramped = ramp >= 1.0
            key = (ph, self._thrust)
        elif ph == "IIa":
            fold = self._fold if self._fold_clear(o) else 0.0
            key = (ph, fold)
        else:
            key = (ph, target_hip)
        if key != self._cmd_key:
            self._cmd_key = key
            self._set_command(ph, key[1])
        return self.cmd

    def _set_command(self, ph: str, value: float) -> None:
        """Servo set-points and gains for phase ``ph`` (actuator order hip, knee, thrust)."""
        g = self.gains
        c = self.cmd
        f, t, kp, kd = c.force, c.target, c.kp, c.kd
        f[:] = 0.0
        t[:] = 0.0
        kp[:] = 0.0
        kd[:] = 0.0
        # knee: straight (target 0) unless folding in IIa
        kp[1], kd[1] = g.knee_kp, g.knee_kd
        if ph == "I":
            f[1] = -g.knee_hold  # press the straight knee onto its stop; hip free
            f[2] = value  # thrust
        elif ph == "IIa":
            kp[0], kd[0] = g.hip_kp, g.hip_kd  # thigh to vertical
            t[1] = value
        else:
            kp[0], kd[0] = g.hip_kp, g.hip_kd
            t[0] = value
            if ph == "III":
                f[1] = -g.knee_hold
        c.changed()

    # ----------------------------------------------------------------- events
    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self.phase_log.append((float(t), phase))
        if self._current is not None:
            self._current.phases.append(phase)

    def _thrust_for(self, c1_bottom: float) -> float:
        """Thrust (N) from the bottom of stance to liftoff: its work ``F c1_b`` times the
        fitted efficiency is the stance energy asked for."""
        lim = self.leg.thrust_force_limit
        e = self._energy
        if c1_bottom < 1e-4:
            return 0.0
        if e >= 0.0:
            f = float(min(e / (self._efficiency * c1_bottom), lim))
            self._work = f * c1_bottom
            return f
        # Removing energy: a pull F holds the upper spring at F / k1 at liftoff, so its
        # work is -F (c1_b - F / k1): the smaller root, at most k1 c1_b^2 / 4.
        kc = self.leg.k1 * c1_bottom
        disc = kc * kc - 4.0 * self.leg.k1 * (-e)
        f = 0.5 * (kc - math.sqrt(disc)) if disc > 0.0 else 0.5 * kc
        f = min(f, lim)
        self._work = -f * (c1_bottom - f / self.leg.k1)
        return -float(f)

    def _on_touchdown(self, o) -> None:
        self._enter("I", o.time)
        length, alpha_meas = self._leg_geometry(o)
        fx, fz = self._foot_xz(o)
        ground = float(o.terrain(fx)) if o.terrain is not None else fz
        v = math.hypot(o.body_vel[0], o.body_vel[1])
        self._td_speed = v
        self._bottom = False
        self._ramped = False
        self._rate_prev = 0.0
        self._work = 0.0
        # Energy for this stance: template input plus the expected losses.
        self._energy = (
            self._template_energy
            + impact_loss(self.leg, v)
            + damping_loss(self.leg, self.template, v, alpha_meas)
        )
        rec = self._current
        if rec is not None:
            rec.touchdown_angle = alpha_meas
            rec.foothold_x = fx
            rec.foothold_ground = ground
            self.touchdown_errors.append(alpha_meas - rec.alpha)
        self._ground = ground
        self._pending = rec

    @property
    def _template_energy(self) -> float:
        return self._current.energy_input if self._current is not None else 0.0

    def _on_apex(self, o, com) -> None:
        """Apex: record MuJoCo's apex for the hop that landed last (template-anchor check)."""
        z = com[1] + self._hip_offset
        prev = self._pending
        if prev is not None:
            prev.measured_apex = z - self._ground
            prev.measured_speed = max(0.0, com[2])
            self._pending = None
        if not self._planned:  # no liftoff plan (the start): plan from this apex
            self._plan_from(float(o.body_pos[0]), z - self._ground, max(0.0, com[2]), o)

    def _on_liftoff(self, o) -> None:
        """First ballistic tick after liftoff: the coming apex is known exactly (the CoM
        flies a parabola), so the fit is updated and the next landing planned now, a whole
        flight before touchdown, leaving the swing time to settle on the angle."""
        cx, cz, cvx, cvz = self._com(o)
        grav = self.leg.gravity
        t_up = max(0.0, cvz) / grav
        z = cz + 0.5 * max(0.0, cvz) ** 2 / grav + self._hip_offset
        vx = max(0.0, cvx)
        x = float(o.body_pos[0]) + cvx * t_up
        prev = self._pending
        if prev is not None:
            prev.ballistic_apex = z - self._ground
            prev.ballistic_speed = vx
            # Efficiency of the thrust's work: the stance's energy error against the work
            # done, learnt from hops that did real work (stairs up), smoothed.
            tp = self.template
            err = tp.energy(prev.ballistic_apex, vx) - tp.energy(
                prev.predicted_apex, prev.predicted_speed
            )
            w = self._work
            if w > EFFICIENCY_MIN_WORK:
                eta = min(1.2, max(0.5, (self._efficiency * w + err) / w))
                self._efficiency += 0.5 * (eta - self._efficiency)
            self.fit.update(
                prev.ballistic_apex - prev.predicted_apex,
                prev.ballistic_speed - prev.predicted_speed,
            )
        self._plan_from(x, z - self._ground, vx, o, apex_time=float(o.time) + t_up)

    def _plan_from(self, x: float, y: float, vx: float, o, apex_time: float | None = None):
        if self.hops:
            self._stride = min(2.0, max(0.2, x - self.hops[-1].apex_x))
        rec = self._plan(x, y, vx, o)
        if apex_time is not None:
            rec.apex_time = apex_time
        rec.phases.append(self.phase)  # the phase the plan was made in
        self.hops.append(rec)
        self._current = rec
        self._alpha = rec.alpha
        self._planned = True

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
        near = np.nonzero((e > x - 0.5) & (e < x + APPROACH_SPAN))[0]
        if not near.size:
            return g.target_speed
        i = int(near[0])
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
        e = self._edges
        if not e.size:
            return 0.0
        ahead = e[(e > x) & (e < x + APPROACH_SPAN)]
        if not ahead.size:
            return 0.0
        e0 = float(ahead[0])
        rise = max(0.0, self._edge_side(e0, 1) - self._edge_side(e0, -1))
        return rise + APPROACH_RESERVE if rise > 0.0 else 0.0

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
        (the next apex grows almost linearly with the energy). Returns (energy, result) or
        None."""
        tp = self.template
        mg = tp.mass * tp.gravity
        e0 = tp.energy(h + target, v) - tp.energy(y, v)  # first guess: all energy to height
        r0 = template_step(tp, y, v, alpha, h, e0)
        if not r0.ok:
            return None
        e1 = e0 + mg * (target - r0.apex_height) * 1.5
        r1 = template_step(tp, y, v, alpha, h, e1)
        for _ in range(6):
            if not r1.ok:
                return None
            if abs(r1.apex_height - target) < 2e-4:
                return e1, r1
            dy = r1.apex_height - r0.apex_height
            if dy == 0.0:
                return None
            e2 = e1 + (target - r1.apex_height) * (e1 - e0) / dy
            e0, r0 = e1, r1
            e1 = e2
            r1 = template_step(tp, y, v, alpha, h, e1)
        return (e1, r1) if r1.ok and abs(r1.apex_height - target) < 2e-3 else None

    def _energy_estimate_ok(self, y, v, a, h, yt) -> bool:
        """Cheap check that the thrust can power a landing at angle ``a`` on ground ``h``
        (m, relative) to the apex target ``yt``: the energy change at unchanged speed
        against the thrust limit times the upper spring's share of the compression a
        vertical landing would reach."""
        tp = self.template
        need = tp.mass * tp.gravity * (h + yt - y)
        drop = max(0.0, y - h - tp.rest_length * math.sin(a))
        u = math.sqrt(2.0 * tp.gravity * drop) * math.sin(a)
        st = tp.mass * tp.gravity / tp.stiffness
        comp = st + math.sqrt(st * st + tp.mass * u * u / tp.stiffness)
        lb = tp.rest_length - comp
        v_td = math.hypot(v, math.sqrt(2.0 * tp.gravity * drop))
        need += impact_loss(self.leg, v_td) + damping_loss(self.leg, tp, v_td, a)
        if need >= 0.0:
            return need <= 0.9 * self._stance_energy_limit(lb)
        return -need <= 1.1 * self._stance_removal_limit(lb)

    def _stair_candidates(self, x, y, v, base, fine: bool):
        """Footholds on level treads ahead (a margin off every edge), each with the touchdown
        angle that reaches it from the apex (x, y above ``base``, v) and the apex target for
        after it (the nominal apex plus the rise just ahead: room to clear it). A
        generator of (foot x, alpha, relative ground, level, apex target, edge distance)."""
        g = self.gains
        t = self._terrain
        tp = self.template
        xs = np.arange(x + 0.02, x + STAIR_REACH, 0.005)
        hs = np.asarray(t(xs), dtype=float)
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
            for xf in np.arange(lo, hi + 1e-9, step):
                xf = float(xf)
                a = alpha_for_foot(tp, y, v, h, xf - x)
                if not (math.isfinite(a) and 1.13 < a < 1.55):
                    continue
                ahead = np.asarray(t(np.linspace(xf, xf + NEXT_RISE_SPAN, 8)), dtype=float)
                rise = max(0.0, float(ahead.max()) - lvl, self._approach_rise(xf))
                if not self._foothold_ok(xf, a, lvl, (x, y + base, v)):
                    continue
                dist = float(np.min(np.abs(e - xf))) if e.size else 1.0
                down = float(t(xf - 0.3)) > lvl + 1e-6  # just stepped down a riser
                opts = STAIR_APEX_UP if rise > 0.0 else (STAIR_APEX_DOWN if down else (0.0,))
                for dy in opts:
                    yt = g.target_apex + rise + dy
                    if self._energy_estimate_ok(y, v, a, h, yt):
                        yield (xf, a, h, lvl, yt, dist)

    def _stair_options(self, x, y, v, base, fine: bool, energy_share: float = 0.8):
        """The candidates of :meth:`_stair_candidates` the thrust can power, with their
        stance energy and template step: (score, foot x, alpha, relative ground, level,
        apex target, energy, ApexResult); lower scores are better (next speed near the
        target, foothold away from the edges, energy well within the thrust's reach).
        ``energy_share``: the fraction of the thrust's estimated stance energy a plan may
        use."""
        vt = self._stair_speed(x)
        for xf, a, h, lvl, yt, dist in self._stair_candidates(x, y, v, base, fine):
            sol = self._energy_for_apex(y, v, a, h, yt - self.fit.height)
            if sol is None:
                continue
            e, r = sol
            drop = max(0.0, y - h - self.leg.l0 * math.sin(a))
            v_td = math.hypot(v, math.sqrt(2.0 * self.leg.gravity * drop))
            need = e + impact_loss(self.leg, v_td) + damping_loss(self.leg, self.template, v_td, a)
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
            yield (score, xf, a, h, lvl, yt, e, r)

    def _plan_stairs(self, x: float, y: float, v: float, o) -> HopRecord | None:
        """Foothold-first planning on stairs: every safe foothold on a tread fixes the
        touchdown angle; the stance energy then sets the next apex height (the nominal apex
        plus room for the next rise) and the next speed is what remains. The foothold whose
        next speed is nearest the target (and which stays off the edges), among those the
        thrust can power and from whose next apex another safe foothold exists, is taken."""
        base = self._ground
        scored = list(self._stair_options(x, y, v, base, fine=True))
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
            r = c[7]
            nxt = self._stair_options(
                x + r.next_apex_x,
                r.apex_height + self.fit.height,
                max(0.0, r.speed + self.fit.speed),
                c[4],
                fine=False,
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
        e = self._edges
        if e.size == 0:
            return True
        if np.min(np.abs(e - fx)) < g.nosing_margin:
            return False
        lp = self.leg
        if apex is not None:
            x0, z0, v = apex
            reach = lp.l0 * math.cos(alpha)
            for ex in e[(e > fx - 0.6) & (e < fx)]:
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
        between = e[(e > hip_x) & (e < fx)]
        if between.size:
            for ex in between:
                top = max(self._edge_side(ex, -1), self._edge_side(ex, 1))
                leg_z = ground + (fx - ex) * math.tan(alpha)
                if leg_z < top + g.leg_clearance:
                    return False
        return True
