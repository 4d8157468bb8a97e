"""Walking push recovery on the VLO map identified from pushed walks (:class:`PushPlanner`).

After a forward push the walk's VLO state leaves the region the linear return map
(:mod:`controllers.walker.stabiliser`) was identified in, and the map there is strongly
nonlinear: :mod:`controllers.walker.push_fit` keeps the pushed strides and fits the
map locally at each state (:class:`~controllers.walker.push_fit.PushMap`).

:class:`PushPlanner` answers a push on that map: from the VLO whose energy first crosses
the push gate (the controller's, :meth:`WalkController._push_brake`) until the state is
back within :data:`HANDBACK` of the pre-push gait (or :data:`MAX_STRIDES` VLOs later), each
VLO's inputs are the first of a two-step plan's (the seed of the walker template's
deadbeat, :mod:`controllers.deadbeat.walking`, here on the identified map): the two
strides' inputs whose two VLOs ahead miss the walk's pre-push gait least (the mean of
the :data:`REFERENCE_VLOS` VLOs before the push, not the map's fixed point; in units of
the recovery band, :data:`MISS_SCALE`; the nearer VLO's miss weighted by
:data:`NEXT_WEIGHT`),
the map fitted at the state and at the next VLO it predicts, plus :data:`INPUT_COST`
times the inputs' change in units of :data:`INPUT_SCALE`, each stride's held within
:data:`TRUST` of the inputs the strides near its state had (the map is only known
there) and within the inputs' limits. A one-step plan (the next VLO alone) traded the
energy for beta through the push-off stride after stride (on an earlier map, 8 pushes of
20 N s at 4.9-5.3 s: back within 4-8 strides, against 3-6 with two steps). The return
map's LQR plans every other VLO, so an unpushed walk is bit for bit the one without
this module.

With the refits, of 48 pushes of 20 N s (at the mid-stance VLO nearest 5 s and 2 and 4
ms either side on seeds 0-5, 2 ms either side on seeds 6-11; counted as
``scripts/walk_push_recovery.py`` does) 37 were back within 4 strides, against 26
without; with the stabiliser's settling gain after the hand-back
(:data:`controllers.walker.stabiliser.SETTLE_INPUT_COST`) and the stride bias
(:data:`STRIDE_BIAS`) 45; on pushed walks that are the unpushed ones until the push,
the strides counted from the push's end, 48 (README, "The biped", for every count).
The map is a large part of it: maps drawn again by ``scripts/walk_push_map.py`` read 21
and 24 (17 and 5 without the refits); maps probed about the refitting planner, 9 and 5.

Units: m, rad, J.
"""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np
from scipy.optimize import lsq_linear

from controllers.walker.push_fit import (
    INPUT_SCALE,
    MIN_SUPPORT,
    PUSH_MAP_PATH,
    STATE_SCALE,
    TRUST,
    PushMap,
    stored_push_map,
)
from controllers.walker.stabiliser import START_VLOS
from leg_sim.biped_push import RECOVERY_BAND

#: The planner's unit of a VLO's miss (m, rad, J): the recovery band's y and beta
#: (:data:`leg_sim.biped_push.RECOVERY_BAND`) and the energy of its speed, 0.009 m/s at
#: 1.1 m/s in 80 kg (0.8 J; at 3 J the plan let the energy drift 10 J low while it
#: steered beta).
MISS_SCALE = np.array([RECOVERY_BAND[0], RECOVERY_BAND[1], 0.8])
#: The weight of the next VLO's miss beside that of the one after it: equal, as the
#: recovery counts every VLO out of the band alike. At 0.25 the plan at the fourth VLO
#: after a 20 N s push took a 0.45-band beta miss at the fifth to meet the sixth, then
#: handed back at the fifth, so the sixth's half of the plan was never walked; the map's
#: own miss there (0.3-0.6 band) took the fifth out of the band (seeds 0 and 1).
NEXT_WEIGHT = 1.0
#: The inputs' cost beside the miss's (per :data:`INPUT_SCALE` of change).
INPUT_COST = 0.1
#: The map's mean one-step miss (the VLO walked less the map's prediction; rows: the 1st,
#: 2nd and 3rd VLO planned after a push; columns y, beta, E in :data:`MISS_SCALE` units)
#: along the planner's recoveries from 20 N s (seeds 0-5, 5 push times:
#: ``scripts/walk_push_residuals.py --stride-bias-weight 0``; sd 0.09-0.34 band). The
#: planner adds :data:`STRIDE_BIAS_WEIGHT` of it to those strides' predictions: half, as
#: an iterative learning update would, since the correction moves the path it was measured
#: on (README, "The biped", for the counts). A re-identified map needs it measured again.
#: (Measured again on pushed walks that are the unpushed ones until the push: within 0.7
#: sd of these, and planning with it was no better, 163 of 168 within 4 against 165.
#: Measured again with the reference past the walk's start, :data:`REFERENCE_VLOS`:
#: 0.29, -0.04, -1.33 / 0.69, 0.25, 2.51 / 1.40, 0.88, 1.01; planning with half of that
#: read 168 of 168 as these do, in 3.12 strides on average against 3.02, with all of it 157.)
STRIDE_BIAS = np.array([[0.05, 0.02, -1.29], [0.42, 0.08, 2.28], [1.37, 0.84, 1.18]])
STRIDE_BIAS_WEIGHT = 0.5
#: The inputs' own limits about the nominal ones (the brake from 0).
LIMITS_LOW = np.array([-0.12, -40.0, 0.0])
LIMITS_HIGH = np.array([0.12, 40.0, 0.08])
#: The state (in units of :data:`STATE_SCALE`: 1.0 mm, 0.03 rad, 2 J) within which, about
#: :attr:`PushPlanner.target`, the planner hands the walk back to the return map's LQR,
#: and the most VLOs it plans after a push (planning on to the last of those, 30 pushes
#: of 20 N s took 4-12 strides against 2-6: the map is poorer near the gait than the
#: LQR; handing back only where the map also predicts the LQR's next VLO within this
#: changed none of the 60 counts of ``scripts/walk_push_recovery.py --push-shifts -4 -2 0
#: 2 4``). Handing back at 3 mm, 0.06 rad and 3 J left the LQR a height drift of about 2
#: mm for 3 strides (its height gain is weak). The height's 1.0 mm is under the recovery
#: band's 1.3: handed back at 1.3 mm, within the band, the LQR let the height climb a
#: band higher still (seed 193 4 ms before mid-stance: 6 strides, against 3). The
#: energy's 2 J is over the band's (0.8 J of speed): the LQR holds the energy through the
#: thrust's goal. Both were chosen while the planner's reference still counted the walk's
#: start (:data:`REFERENCE_VLOS`), which put its target a band of height low; with the
#: reference fixed the earlier 1.3 mm and 1 J read 789 of 792 pushes of 20 N s within 4
#: strides, these 790 (README, "The biped", for the pushes).
HANDBACK = np.array([0.10, 0.3, 0.2])
MAX_STRIDES = 8
#: The VLOs after the hand-back's that the stabiliser plans with its settling gain
#: (:data:`controllers.walker.stabiliser.SETTLE_INPUT_COST`), as it plans the hand-back's
#: own: four of each leg. Held for the rest of the walk instead, 84 pushes' counts were
#: the same. The hand-back's own VLO was planned with the walk's gain until the planner's
#: reference left out the walk's start (:data:`REFERENCE_VLOS`; with the start counted,
#: the settling gain there read 99 of 120 pushes of 20 N s within 4 against 100, and 164
#: of 168 against 165); with the reference fixed it brings the two pushes of 792 left
#: past 4 strides back in 3: 792 of 792 (README, "The biped").
SETTLE_VLOS = 8
#: The VLOs before a push whose sensed mean the planner steers back to (and measures the
#: hand-back from) in place of the map's fixed point: the LQR-stabilised walk settles
#: about 0.4 band of y, 0.3 of beta and 0.3 J above that point (noise seeds 0-2, 20 s
#: each: the same on each seed to 0.05 band, a VLO's own spread 0.1-0.2 band), so a
#: plan aimed at the fixed point lands that far from where the walk settles, and from
#: the gait the recovery is counted against. Up to eight VLOs (four of each leg: their y
#: and beta means differ by under 0.1 band), none of the walk's start
#: (:data:`controllers.walker.stabiliser.START_VLOS`): counting those, the eight before a
#: push at 5 s stood 1.07 band of y low, 0.28 band of beta high and 0.7 J low against
#: the mean of the walk's VLOs over 8-17 s (noise seeds 0-23, each within 0.12 band of
#: that mean); without them the five left stand within 0.1 band of it.
REFERENCE_VLOS = 8
#: The fewest such VLOs the planner takes the mean of (two of each leg); with fewer seen
#: since the walk's start or the last push it keeps the target it had (the map's fixed
#: point before the first push).
MIN_REFERENCE_VLOS = 4
#: How many times the plan is made again on the fits about the last plan's inputs
#: (:meth:`PushPlanner.command`).
REFITS = 2


def stored_push_planner(fixed_point: np.ndarray, path: Path = PUSH_MAP_PATH):
    """A :class:`PushPlanner` on the stored map where it was identified about
    ``fixed_point`` (the return map's, within 1e-9 of it); None otherwise."""
    if not Path(path).is_file():
        return None
    pmap = stored_push_map(Path(path))
    if not np.allclose(pmap.fixed_point, fixed_point, rtol=0.0, atol=1e-9):
        return None
    return PushPlanner(pmap)


class PushPlanner:
    """The inputs after a push on ``pmap`` (module doc), the plan made ``refits`` times
    again on the fits about its inputs (:meth:`command`), ``bias_weight`` of the map's
    ``stride_bias`` (rows per planned VLO, units of :data:`MISS_SCALE`) added to its
    predictions."""

    def __init__(self, pmap: PushMap, refits: int = REFITS,
                 stride_bias: np.ndarray = STRIDE_BIAS,
                 bias_weight: float = STRIDE_BIAS_WEIGHT):  # fmt: skip
        self.pmap = pmap
        self.refits = refits
        self.stride_bias = bias_weight * np.asarray(stride_bias, float) * MISS_SCALE
        #: VLOs planned since the push was detected (0: not planning).
        self.strides = 0
        #: The states (y m, beta rad, E J) of the last VLOs not planned here, past the
        #: walk's start.
        self._recent: deque[np.ndarray] = deque(maxlen=REFERENCE_VLOS)
        #: How many VLOs not planned here were seen (the first :data:`START_VLOS` are
        #: the walk's start).
        self._seen = 0
        #: The state the plan steers to: the mean of the last :data:`REFERENCE_VLOS`
        #: VLOs past the walk's start before the push (kept from the last push where
        #: fewer than :data:`MIN_REFERENCE_VLOS` were seen since; the map's fixed point
        #: before the first).
        self.target = pmap.fixed_point.copy()
        #: Whether the VLO :meth:`engage` was last asked about is a hand-back's or one of
        #: the :data:`SETTLE_VLOS` after it (not planned here: the stabiliser plans it
        #: with its firmer gain).
        self.settling = False
        #: VLOs of that window still to come.
        self._settle_left = 0

    def engage(self, pushed: bool, state: np.ndarray) -> bool:
        """Whether this planner plans the VLO at ``state`` (y m, beta rad, E J):
        ``pushed`` (the push gate crossed) starts it, aimed at the mean of the
        :data:`REFERENCE_VLOS` VLOs seen before, past the walk's first
        :data:`~controllers.walker.stabiliser.START_VLOS` (:attr:`target`); it goes on until the
        state is within :data:`HANDBACK` of that or after :data:`MAX_STRIDES` VLOs, and
        that hand-back's VLO and the :data:`SETTLE_VLOS` after it are :attr:`settling`."""
        if self.strides == 0:
            self.settling = not pushed and self._settle_left > 0
            if pushed and not self._known(state):
                return False  # no map there: the stabiliser and the brake answer alone
            if not pushed:
                self._seen += 1
                if self._seen > START_VLOS:
                    self._recent.append(np.asarray(state, float))
                self._settle_left = max(self._settle_left - 1, 0)
                return False
            self._settle_left = 0
            self.strides = 1
            if len(self._recent) >= MIN_REFERENCE_VLOS:
                self.target = np.mean(self._recent, axis=0)
            self._recent.clear()
            return True
        miss = np.abs(np.asarray(state, float) - self.target) / STATE_SCALE
        self.settling = False
        if np.all(miss < HANDBACK) or self.strides >= MAX_STRIDES or not self._known(state):
            self.strides = 0
            self.settling = True  # the hand-back's VLO is the settling window's first
            self._settle_left = SETTLE_VLOS
            return False
        self.strides += 1
        return True

    def command(self, state: np.ndarray) -> np.ndarray:
        """(alpha rad, E_goal J, brake m) for the stride from the VLO ``state``: the
        first of the two strides' inputs that bring the next two VLOs to :attr:`target`
        (the nearer one's miss weighted by :data:`NEXT_WEIGHT`) on the map fitted
        at ``state`` and at the next VLO it predicts (the one-step plan's); then
        :attr:`refits` times again on the fits about the last plan's inputs (the map's
        response to an input is not linear over the trust region), each stride's inputs
        still held within :data:`TRUST` of the mean input of the strides near its state.
        Each fit of the stride from the k-th planned VLO is shifted by that stride's
        bias (:data:`STRIDE_BIAS`)."""
        now, after = self._bias(self.strides), self._bias(self.strides + 1)

        def fit(at: np.ndarray, bias: np.ndarray, about: np.ndarray | None = None):
            following, *rest = self.pmap.local(at, about)
            return (following + bias, *rest)

        first = fit(state, now)
        step = self._one_step(first) * INPUT_SCALE
        ahead = first[0] + first[2] @ step
        if not self._known(ahead):
            # The map does not reach the next VLO: plan the coming stride alone.
            return first[3] + step
        second = fit(ahead, after)
        plan = self._two_step(first, second, ahead, first[3], second[3])
        centre = first[3]
        for _ in range(self.refits):
            u0, u1 = first[3] + plan[:3] * INPUT_SCALE, second[3] + plan[3:] * INPUT_SCALE
            near0 = fit(state, now, u0)
            ahead = near0[0] + near0[2] @ (u0 - near0[3])
            if not self._known(ahead):
                break
            second = fit(ahead, after)
            near1 = fit(ahead, after, u1)
            plan = self._two_step(near0, near1, ahead, centre, second[3])
        return centre + plan[:3] * INPUT_SCALE

    def _known(self, state: np.ndarray) -> bool:
        """Whether the map has strides enough near ``state`` to fit on (:data:`MIN_SUPPORT`)."""
        return self.pmap.support(state) >= MIN_SUPPORT

    def _bias(self, stride: int) -> np.ndarray:
        """What (m, rad, J) the planner adds to the map's prediction of the stride from
        its ``stride``-th planned VLO (1 the first; zero past :attr:`stride_bias`)."""
        if 1 <= stride <= len(self.stride_bias):
            return self.stride_bias[stride - 1]
        return np.zeros(3)

    def _two_step(self, first, second, ahead, centre0, centre1) -> np.ndarray:
        """The two-step plan (units of :data:`INPUT_SCALE` from the trust centres
        ``centre0`` and ``centre1``, rad, J, m) on the fits ``first`` at the state and
        ``second`` at ``ahead`` (:meth:`PushMap.local`'s, each re-centred here)."""
        weight = 1.0 / MISS_SCALE
        f0 = first[0] + first[2] @ (centre0 - first[3])
        f1 = second[0] + second[2] @ (centre1 - second[3])
        # x2 = f1 + A1 (x1 - ahead) + B1 v1 with x1 = f0 + B0 v0: in v = (v0, v1),
        b0 = first[2] * INPUT_SCALE
        b1 = second[2] * INPUT_SCALE
        miss1 = (f0 - self.target) * weight
        miss2 = (f1 + second[1] @ (f0 - ahead) - self.target) * weight
        lhs = np.vstack([
            np.hstack([math.sqrt(NEXT_WEIGHT) * b0 * weight[:, None], np.zeros((3, 3))]),
            np.hstack([(second[1] @ b0) * weight[:, None], b1 * weight[:, None]]),
            math.sqrt(INPUT_COST) * np.eye(6),
        ])  # fmt: skip
        rhs = np.concatenate([-math.sqrt(NEXT_WEIGHT) * miss1, -miss2, np.zeros(6)])
        bounds = [self._bounds(centre0), self._bounds(centre1)]
        low = np.concatenate([b[0] for b in bounds])
        high = np.concatenate([b[1] for b in bounds])
        return lsq_linear(lhs, rhs, bounds=(low, high)).x

    def _one_step(self, fit: tuple[np.ndarray, ...]) -> np.ndarray:
        """The one-step plan on the local ``fit`` (:meth:`PushMap.local`'s), in units of
        :data:`INPUT_SCALE` from its mean input: the least-squares cancelling of the next
        VLO's miss of :attr:`target`."""
        weight = 1.0 / MISS_SCALE
        lhs = np.vstack([fit[2] * INPUT_SCALE * weight[:, None],
                         math.sqrt(INPUT_COST) * np.eye(3)])  # fmt: skip
        rhs = np.concatenate([-(fit[0] - self.target) * weight, np.zeros(3)])
        return lsq_linear(lhs, rhs, bounds=self._bounds(fit[3])).x

    def _bounds(self, ubar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inputs' bounds (units of :data:`INPUT_SCALE` from ``ubar``)."""
        nominal = self.pmap.nominal
        low = np.maximum(-TRUST, nominal + LIMITS_LOW - ubar) / INPUT_SCALE
        high = np.minimum(TRUST, nominal + LIMITS_HIGH - ubar) / INPUT_SCALE
        return low, high
