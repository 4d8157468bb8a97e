"""Footholds on stairs: where on a tread the next foot should land, and the touchdown
angle that puts it there (:class:`FootholdPlanner`).

A foot on a tread must land far enough past the nosing to stand on it (``land``, m)
and lift off far enough before the next riser to clear it as it swings forward
(``lift``, m). The walk's steps are 0.52-0.57 m; on 0.5 m treads the footholds drift
forward by some centimetres a step unless each step is steered (unsteered, the
biped's feet reach a nosing or a riser by the second or third tread). At each VLO near
stairs the planner predicts the foothold of the deadbeat's touchdown angle: the stance
sole plus the walker template's stride from the measured VLO (height and velocity
angle over the virtual ground, template energy), plus a residual learnt from the last
touchdowns (what the biped's steps exceed the template's by). It aims at the middle of
the nearest tread's usable stretch (or at the nearest point of open ground before or
past the stairs, where the prediction is not on it already) and turns the angle by one
secant on the template's stride (about -1.7 m/rad: a steeper touchdown lands nearer),
within ``span`` (rad). Away from stairs (no edge on the map within ``lookahead`` ahead
or a step behind) it changes nothing.

Edges come only from the course map (``terrain``, ``h(x)`` in m): a height change of
more than ``edge`` (m) between samples ``resolution`` (m) apart.
"""

from __future__ import annotations

import math

import numpy as np

from leg_sim.templates.walker import WalkerParams, stride_length

#: The angle step (rad) of the secant on the template's stride length.
PROBE = 0.03
#: The stride's sensitivity to the touchdown angle (m/rad) a step is steered by where
#: the template has no stride at the probe's angle: the median secant of the steered
#: steps where it has one, -1.71 m/rad (quartiles -1.82 and -1.62; 271 steps of
#: ``biped_stairs``, noise seeds 0-19). Going down, a VLO high over the virtual ground
#: (0.98-1.0 m) and descending at 0.2-0.4 rad has no template stride 0.03 rad steeper;
#: unsteered there, its foot landed at the tread's end, the next step reached for the
#: tread after and struck a riser (noise seeds 0-159 of ``biped_stairs``, before the
#: two-step look window of :meth:`FootholdPlanner.target`: 143 complete without this,
#: 158 with it, the same at -1.4 and -2.2 m/rad, 155 at -3).
FALLBACK_SLOPE = -1.7


def _stride(template: WalkerParams, energy: float, alpha: float,
            psi: tuple[float, float]) -> float:  # fmt: skip
    """The template's stride (m) from the VLO ``psi`` at ``energy`` (J) and touchdown
    angle ``alpha`` (rad); NaN where that VLO is no template state (the hip above the
    rest length, or the energy below its potential)."""
    y, beta = psi
    feasible = 0.0 < y < template.rest_length and abs(beta) < 0.5 * math.pi
    if not feasible or energy <= template.potential_energy(y):
        return math.nan
    return stride_length(template, energy, alpha, np.asarray(psi))


class FootholdPlanner:
    """Steers each foothold into the usable part of its tread (see the module doc).
    ``land``/``lift``: the margins (m) past a riser to land and before the next to lift
    off (``drop_land``/``drop_lift`` at a drop: going down a foot lands clear of the
    riser behind it, which it may slide back against); ``span``: the most (rad) a
    touchdown angle is turned; ``edge``: the height change (m) between map samples
    ``resolution`` (m) apart that is an edge;
    ``residual_gain``: the weight of each touchdown's miss in the learnt residual."""

    def __init__(self, land: float = 0.1, lift: float = 0.2, span: float = 0.12,
                 edge: float = 0.03, resolution: float = 0.01, natural_step: float = 0.56,
                 lookahead: float = 3.0, residual_gain: float = 0.3,
                 drop_land: float = 0.25, drop_lift: float = 0.05):  # fmt: skip
        self.land = land
        self.lift = lift
        self.drop_land = drop_land
        self.drop_lift = drop_lift
        self.span = span
        self.edge = edge
        self.resolution = resolution
        #: The walk's own step (m): how far around a foothold edges are looked for.
        self.natural_step = natural_step
        self.lookahead = lookahead
        self.residual_gain = residual_gain
        #: What the biped's steps exceed the template's by (m), learnt at touchdowns.
        self.residual = 0.0
        self._predicted: float | None = None

    def edges(self, terrain, x0: float, x1: float) -> np.ndarray:
        """The x (m) of the map's edges (risers and drops) between ``x0`` and ``x1``."""
        xs = np.arange(x0, x1 + self.resolution, self.resolution)
        h = np.asarray(terrain(xs), dtype=float)  # the map's vectorised height
        # np.diff and flatnonzero written out (their dispatch costs more than the work)
        jumps = (np.abs(h[1:] - h[:-1]) > self.edge).nonzero()[0]
        return 0.5 * (xs[jumps] + xs[jumps + 1])

    def past_edges(self, terrain, foot_x: float) -> bool:
        """Whether the map has an edge within ``lookahead`` (m) behind ``foot_x`` (m): a
        flight of stairs just walked (False without a map)."""
        if terrain is None:
            return False
        return len(self.edges(terrain, foot_x - self.lookahead, foot_x)) > 0

    def target(self, terrain, predicted: float, step: float) -> float | None:
        """The foothold (m) to aim for instead of ``predicted`` (m): the middle of the
        nearest usable stretch of a tread (from an edge plus ``land`` to the next edge
        less ``lift``; ``drop_land`` and ``drop_lift`` at a drop), or the nearest point
        of open ground (at least ``step`` m without an edge) before the stairs' first
        edge or past their last; None where ``predicted`` is on open ground or no edge
        lies within a step of it (no stairs: the walk's step). Edges are looked for two
        steps either side, so that a tread cut by one step's window is not taken for
        open ground (with one, a foothold predicted 0.1 m past a tread's usable end
        was aimed 0.1 m past the next riser, the whole span's turn away)."""
        if terrain is None or len(self.edges(terrain, predicted - step, predicted + step)) == 0:
            return None
        lo, hi = predicted - 2.0 * step, predicted + 2.0 * step
        edges = self.edges(terrain, lo, hi)
        rises = [float(terrain(float(x) + 0.02)) > float(terrain(float(x) - 0.02)) for x in edges]
        past = [
            e + (self.land if up else self.drop_land) for e, up in zip(edges, rises, strict=True)
        ]
        short = [
            e - (self.lift if up else self.drop_lift) for e, up in zip(edges, rises, strict=True)
        ]
        open_before, open_after = edges[0] - lo > step, hi - edges[-1] > step
        if (open_before and predicted <= short[0]) or (open_after and predicted >= past[-1]):
            return None
        goals = [0.5 * (a + b) for a, b in zip(past[:-1], short[1:], strict=True) if b > a]
        goals += [short[0]] if open_before else []
        goals += [past[-1]] if open_after else []
        if not goals:
            return None
        return float(min(goals, key=lambda c: abs(c - predicted)))

    def near_edges(self, terrain, foot_x: float) -> bool:
        """Whether the map has an edge within ``lookahead`` (m) ahead of ``foot_x`` (m)
        or a step behind it (the planner then predicts and steers)."""
        if terrain is None:
            return False
        return len(self.edges(terrain, foot_x - self.natural_step, foot_x + self.lookahead)) > 0

    def steer(self, terrain, template: WalkerParams, foot_x: float, energy: float,
              psi: tuple[float, float], alpha: float) -> tuple[float, float]:  # fmt: skip
        """(touchdown angle rad, foothold m aimed at) for the step from the stance sole
        at ``foot_x`` (m), the VLO ``psi`` = (y m, beta rad) over the virtual ground at
        the template energy ``energy`` (J), the deadbeat's angle ``alpha`` (rad): the
        foothold predicted is the template's stride at ``alpha`` plus the residual of
        the last ones; where :meth:`target` asks for another, the angle turns by the
        miss over the template's stride sensitivity (one secant; :data:`FALLBACK_SLOPE`
        where the template has no stride at the probe's angle), within ``span``."""
        step = _stride(template, energy, alpha, psi)
        if not math.isfinite(step):
            self._predicted = None
            return alpha, foot_x + self.natural_step
        predicted = foot_x + step + self.residual
        goal = self.target(terrain, predicted, self.natural_step)
        if goal is None:
            self._predicted = predicted
            return alpha, predicted
        probe = alpha + PROBE if goal < predicted else alpha - PROBE
        other = _stride(template, energy, probe, psi)
        fallback = not math.isfinite(other)
        slope = FALLBACK_SLOPE if fallback else (other - step) / (probe - alpha)
        if not math.isfinite(slope) or slope >= -0.1:
            # The template's stride does not shorten with a steeper touchdown here.
            self._predicted = predicted
            return alpha, predicted
        turn = min(max((goal - predicted) / slope, -self.span), self.span)
        aim = predicted + slope * turn
        # A fallback's aim is no template stride: its miss does not teach the residual.
        self._predicted = None if fallback else aim
        return alpha + turn, aim

    def landed(self, foot_x: float) -> None:
        """A foot landed at ``foot_x`` (m): its miss from the prediction (if one was
        made) updates the residual by ``residual_gain``."""
        if self._predicted is not None:
            miss = foot_x - self._predicted
            if abs(miss) < 0.3:
                self.residual += self.residual_gain * miss
        self._predicted = None
