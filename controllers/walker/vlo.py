"""Touchdown angles from the walker template's two-step deadbeat at each measured VLO.

At a VLO (single support, the hip straight above the stance sole) the controller
measures psi = (y, beta): y the hip's height above the stance sole (m), beta the torso's
velocity angle (rad), and the template energy E = m v^2 / 2 + m g y + k (l0 - y)^2 / 2
(J). :class:`VloPlanner` plans (theta_n, theta_n+1) that bring psi to the fixed point psi*
of the gait's nominal angle in two strides (the two-step deadbeat of
:mod:`controllers.deadbeat.walking` at the measured energy, solved as the angle pair of
least miss: see :meth:`VloPlanner._least_miss`), hands back theta_n for the coming
touchdown and keeps what the template predicts for the next VLO, so the walk can be
compared with it (:attr:`VloPlanner.records`). That prediction (one accurate template
stride, ~0.5 ms of CPU) steers nothing: it is worked out when the records are read, not
in the control period of the VLO (the same numbers, in the same order).

For the gait the biped's own return map was identified for (the default walk at
1.1 m/s), :attr:`VloPlanner.stabiliser` replaces that plan: an LQR gain on the map
(:mod:`controllers.walker.stabiliser`) sets both the touchdown angle and the energy the
push-off thrust aims at (:attr:`VloPlanner.energy_goal`; the gait's ``energy``
otherwise). The template's predictions are still recorded. After a push
(:mod:`controllers.walker.push_map`) :attr:`VloPlanner.push` plans in the stabiliser's
place until the state is back near the fixed point, the landing's brake included
(:meth:`VloPlanner.landing_brake`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.deadbeat.walking import two_step, walking_target
from controllers.walker.params import WalkGait
from controllers.walker.push_map import stored_push_planner
from controllers.walker.stabiliser import stored_stabiliser
from leg_sim.templates.walker import WalkerParams, stride_map

#: How far (rad) a planned touchdown angle may stray from the nominal one.
ANGLE_SPAN = 0.15
#: Gauss-Newton steps of a plan, its finite-difference step (rad) and the most one step
#: may turn an angle (rad).
PLAN_STEPS = 2
FD_STEP = 1e-5
MAX_STEP = 0.05
#: Touchdown angles tried where the last plan's strides fail, and the scale (y m,
#: beta rad) their misses are compared in.
SCAN_ANGLES = 7
MISS_SCALE = np.array([0.01, 0.05])


@dataclass(frozen=True)
class VloRecord:
    """One measured VLO: ``time`` (s), ``y`` (m), ``beta`` (rad), ``energy`` (J), the
    touchdown angle planned at it (``alpha``, rad) and the template's predictions of the
    next VLO ((y m, beta rad); NaN when the stride fails in the template): ``raw`` from
    the fixed fit (the energy offset) alone, ``predicted`` with the online residual
    added (the fitted template); ``energy_goal`` (J), the measured energy the coming
    push-off thrust aims at."""

    time: float
    y: float
    beta: float
    energy: float
    alpha: float
    predicted: tuple[float, float]
    raw: tuple[float, float] = (math.nan, math.nan)
    energy_goal: float = math.nan


class VloPlanner:
    """The deadbeat at each VLO toward the fixed point of ``gait``'s nominal angle."""

    def __init__(self, template: WalkerParams, gait: WalkGait):
        self.template = template
        self.gait = gait
        #: psi* = (y*, beta*), the fixed point of the fixed-angle policy alpha0.
        self.target = walking_target(template, gait.energy + gait.energy_offset, gait.alpha0).x
        self._records: list[VloRecord] = []
        #: The VLOs planned whose records are not yet made (:meth:`_settle`).
        self._pending: list[tuple] = []
        #: The online residual (y m, beta rad) added to the template's next-VLO prediction
        #: (as of the last record made).
        self.residual = np.zeros(2)
        self._residual_samples = 0
        self._guess = np.array([gait.alpha0, gait.alpha0])
        #: The feedback on the biped's own return map that replaces the template's deadbeat
        #: (:class:`controllers.walker.stabiliser.Stabiliser`, or anything with its
        #: ``command(y, beta, energy, settling) -> (alpha, energy_goal)``); None: the
        #: template's.
        #: The stored map's where it was identified for this gait.
        self.stabiliser = stored_stabiliser(gait)
        #: The planner on the map identified from pushed walks that plans the VLOs after a
        #: push in the stabiliser's place (:mod:`controllers.walker.push_map`); None: none.
        self.push = None
        if self.stabiliser is not None and gait.push_map:
            self.push = stored_push_planner(self.stabiliser.rmap.fixed_point)
        #: The coming landing's brake (m) the push planner set at the last VLO (None: it
        #: did not plan that VLO).
        self.planned_brake: float | None = None
        #: The measured energy (J) the rear leg's push-off thrust aims at this stride.
        self.energy_goal = gait.energy

    @property
    def records(self) -> list[VloRecord]:
        """Every VLO planned, in order (:class:`VloRecord`)."""
        if self._pending:
            self._settle()
        return self._records

    def _settle(self) -> None:
        """Make the records of the VLOs planned since the last: each one's residual update
        and the template's prediction of the next VLO, in order, as :meth:`plan` made them
        at the VLO (with the residual gain it had then)."""
        for time, y, beta, energy, alpha, fitted, goal, gain in self._pending:
            self._update_residual(y, beta, gain)
            raw = (math.nan, math.nan)
            if 0.0 < y < self.template.rest_length:
                nxt = stride_map(self.template, fitted, alpha, np.array([y, beta]))
                raw = (float(nxt[0]), float(nxt[1]))
            predicted = (raw[0] + float(self.residual[0]), raw[1] + float(self.residual[1]))
            self._records.append(VloRecord(time, y, beta, energy, alpha, predicted, raw, goal))
        self._pending.clear()

    def _update_residual(self, y: float, beta: float, gain: float) -> None:
        """Fold what this VLO missed the last fixed-fit prediction by into the residual
        (``gain``: the weight of a miss after the first)."""
        if not self._records or not math.isfinite(self._records[-1].raw[0]):
            return
        miss = np.array([y, beta]) - np.array(self._records[-1].raw)
        weight = 1.0 if self._residual_samples == 0 else gain
        self.residual += weight * (miss - self.residual)
        self._residual_samples += 1

    def energy(self, y: float, vx: float, vz: float) -> float:
        """The template energy (J) of a VLO at height ``y`` (m), velocity (vx, vz) (m/s)."""
        return self.template.energy(y, math.hypot(vx, vz))

    def plan(self, time: float, y: float, vx: float, vz: float, stabilise: bool = True,
             shed: float = 0.0) -> float:  # fmt: skip
        """The touchdown angle (rad) for the coming step, planned at a VLO now; with
        ``stabilise`` False the template's deadbeat plans even where the return map's
        stabiliser is on (a step whose foothold is steered onto a tread: the map was
        identified on open ground, and its feedback fights the steering's turn; the
        controller keeps it True on a level step past stairs, its gait's
        ``landing_stabiliser``);
        ``shed`` (J): what the coming landing's brake will take, which the stabiliser
        plans as gone (the map was identified without a brake). Where ``shed`` is over
        the gait's ``push_map_gate`` (a push) the push planner (:attr:`push`) plans
        this VLO and the ones after it until the state is back near the fixed point,
        its brake included (:meth:`landing_brake`)."""
        beta = math.atan2(vz, vx)
        energy = self.energy(y, vx, vz)
        fitted = energy + self.gait.energy_offset
        psi = np.array([y, beta])
        alpha0 = self.gait.alpha0
        alpha = alpha0
        self.energy_goal = self.gait.energy
        self.planned_brake = None
        state = (y, beta, energy)
        if self.gait.deadbeat and stabilise and self.stabiliser is not None:
            pushed = shed > self.gait.push_map_gate
            if self.push is not None and self.push.engage(pushed, state):
                alpha, self.energy_goal, self.planned_brake = self.push.command(state).tolist()
            else:
                settling = self.push is not None and self.push.settling
                alpha, self.energy_goal = self.stabiliser.command(y, beta, energy - shed,
                                                                  settling)  # fmt: skip
        elif self.gait.deadbeat and 0.0 < y < self.template.rest_length:
            angles = self._least_miss(fitted, psi)
            if np.all(np.isfinite(angles)):
                self._guess = np.clip(angles, alpha0 - ANGLE_SPAN, alpha0 + ANGLE_SPAN)
                alpha = alpha0 + self.gait.deadbeat_gain * (float(self._guess[0]) - alpha0)
        self._pending.append((time, y, beta, energy, alpha, fitted, self.energy_goal,
                              self.gait.residual_gain))  # fmt: skip
        return alpha

    def landing_brake(self, brake: float) -> float:
        """The coming landing's brake (m): the push planner's where it planned the last
        VLO, else ``brake`` (the controller's own)."""
        return brake if self.planned_brake is None else self.planned_brake

    def _least_miss(self, energy: float, psi: np.ndarray) -> np.ndarray:
        """The angle pair (rad) whose two template strides from ``psi`` end nearest the
        target: Gauss-Newton on the two-step miss, :data:`PLAN_STEPS` steps from the last
        plan (each with a forward-difference Jacobian: three two-step maps), within
        :data:`ANGLE_SPAN` of the nominal angle, each step kept only if both strides still
        work; where the last plan's strides fail, from :meth:`_one_step_angles` (NaN
        when no single stride works either). Where the target
        is reachable in two strides this is the two-step deadbeat; the walk's VLOs mostly
        lie outside that domain (at the gait's energy even (y*, 0.02 rad) and
        (y* - 6 mm, 0) are), so the plan is the least miss, warm-started stride to
        stride: :func:`controllers.deadbeat.walking.walking_deadbeat`'s Newton
        iterated there to its limit (0.15 s of CPU per VLO: the closed loop ran at 0.07
        of bare ``mj_step``, 0.57 with this; the fitted VLO error within 0.004 rad of
        it over four seeds)."""
        lo, hi = self.gait.alpha0 - ANGLE_SPAN, self.gait.alpha0 + ANGLE_SPAN
        angles = self._guess.copy()
        miss = self._two_step_miss(energy, psi, angles)
        if miss is None:
            angles = self._one_step_angles(energy, psi)
            miss = self._two_step_miss(energy, psi, angles) if np.isfinite(angles[0]) else None
            if miss is None:
                return angles  # the best single stride's angle (NaN: none works)
        for _ in range(PLAN_STEPS):
            if float(np.max(np.abs(miss))) < 1e-9:
                break
            jac = np.empty((2, 2))
            for j in range(2):
                nudged = angles.copy()
                nudged[j] += FD_STEP
                ahead = self._two_step_miss(energy, psi, nudged)
                if ahead is None:
                    return angles
                jac[:, j] = (ahead - miss) / FD_STEP
            step = np.linalg.lstsq(jac, -miss, rcond=None)[0]
            moved = np.clip(angles + np.clip(step, -MAX_STEP, MAX_STEP), lo, hi)
            moved_miss = self._two_step_miss(energy, psi, moved)
            if moved_miss is None:  # the step left the strides' domain: keep the last
                break
            angles, miss = moved, moved_miss
        return angles

    def _two_step_miss(self, energy: float, psi: np.ndarray, angles: np.ndarray):
        """Two template strides' end minus the target (y m, beta rad); None if one fails."""
        miss = two_step(self.template, energy, psi, angles) - self.target
        return miss if np.all(np.isfinite(miss)) else None

    def _one_step_angles(self, energy: float, psi: np.ndarray) -> np.ndarray:
        """A start for the plan where the last one's two strides fail in the template:
        of :data:`SCAN_ANGLES` touchdown angles across the span, the one whose next VLO
        lands nearest the target (y and beta in units of :data:`MISS_SCALE`), taken for
        both strides; NaN when every stride fails."""
        best, best_miss = math.nan, math.inf
        for a in self.gait.alpha0 + np.linspace(-ANGLE_SPAN, ANGLE_SPAN, SCAN_ANGLES):
            nxt = stride_map(self.template, energy, float(a), psi)
            miss = float(np.max(np.abs((nxt - self.target) / MISS_SCALE)))
            if math.isfinite(miss) and miss < best_miss:
                best, best_miss = float(a), miss
        return np.array([best, best])

    def vlo_error_rms(self, fitted: bool = True) -> tuple[float, float]:
        """RMS of measured minus predicted (y m, beta rad) over the VLOs that had a
        prediction (NaN, NaN with fewer than two VLOs): the fitted template's
        (``fitted``) or the fixed fit's alone."""
        errs = [
            (b.y - p[0], b.beta - p[1])
            for a, b in zip(self.records, self.records[1:], strict=False)
            if math.isfinite((p := a.predicted if fitted else a.raw)[0])
        ]
        if not errs:
            return math.nan, math.nan
        e = np.array(errs)
        return float(np.sqrt(np.mean(e[:, 0] ** 2))), float(np.sqrt(np.mean(e[:, 1] ** 2)))


def energy_for_speed(template: WalkerParams, speed: float, alpha0: float) -> float:
    """The template energy (J) whose fixed point at the fixed angle ``alpha0`` (rad) passes
    its VLO at ``speed`` (m/s), by the secant method from 816 J; NaN when none is found."""

    def miss(energy: float) -> float:
        try:
            y = walking_target(template, energy, alpha0).x[0]
        except ValueError:
            return math.nan
        return template.vlo_speed(energy, float(y)) - speed if math.isfinite(y) else math.nan

    e0, e1 = 816.0, 826.0
    f0, f1 = miss(e0), miss(e1)
    for _ in range(20):
        if not (math.isfinite(f0) and math.isfinite(f1)) or f1 == f0:
            return math.nan
        e0, e1 = e1, e1 - f1 * (e1 - e0) / (f1 - f0)
        f0, f1 = f1, miss(e1)
        if math.isfinite(f1) and abs(f1) < 1e-6:
            return e1
    return math.nan
