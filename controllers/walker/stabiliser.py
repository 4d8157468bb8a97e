"""The walking stabiliser: an LQR gain on the MuJoCo biped's own VLO return map.

The walker template's deadbeat (:mod:`controllers.walker.vlo`) plans on a model that
misses the biped's next VLO by 0.02-0.03 rad in beta, so it runs at a quarter of its
plan, and a push of 20 N s left beta swinging by 0.3-0.5 rad for more than 15 strides.
This module feeds back on the biped itself instead. :class:`ReturnMap` is the biped's
VLO-to-VLO map linearised about its fixed point,

    x_n+1 - x* = A (x_n - x*) + B (u_n - u0),

identified by least squares over logged strides (``scripts/walk_return_map.py``
regenerates it into ``models/walk_return_map.json``), with

* the state x = (y m, beta rad, E J) at a VLO: the hip's height above the stance sole,
  the torso's velocity angle and the template energy the controller measures;
* the inputs u = (alpha rad, E_goal J): the coming touchdown angle and the energy the
  rear leg's push-off thrust aims at (``thrust_bias + thrust_gain (E_goal - E_vlo)``);
  u0 the gait's nominal ones (``alpha0``, ``energy``) and x* the fixed point under them.

:class:`Stabiliser` applies u = u0 - K (x - x*) (the height's miss clipped to
:data:`HEIGHT_MISS_LIMIT`), each input held within
:data:`ALPHA_SPAN` and :data:`ENERGY_SPAN` of nominal, with K the discrete LQR gain of
(A, B) for the state weight diag(1 / :data:`STATE_SCALE` ^2) and the input weight
:data:`INPUT_COST` diag(1 / :data:`INPUT_SCALE` ^2).

A push is outside the map's reach. At the first VLO after a 20 N s push at mid-stance
(seed 0: y 8 mm low, beta 0.24 rad high, E 24 J high) the next VLO moves with the
touchdown angle by -4 mm and +0.13 rad per degree (66-70 deg, a 3 cm touchdown brake):
4 and 23 times the map's -1.0 mm and 0.0057 rad per degree. Gains that act harder on
the map for the 6 strides after a push (input cost 10 or 30 instead of 100) recovered a
push spanning the VLO in 5-11 strides but fell on one starting just after it (cost 1-3:
fell or 12-14 strides), so the walk answers a push with the nominal gain and a
touchdown brake that sheds the energy (:mod:`controllers.walker.params`, "Pushes").
Over 66-76 deg and brakes of 0-10 cm, where that first stride ends with y within 5 mm
(72 deg, 3-10 cm) beta is still 0.15-0.35 rad high: the beta swing, not the energy, is
what keeps a push's recovery past 4 strides.
After a push :mod:`controllers.walker.push_map` plans in this stabiliser's place, on a map
identified from pushed walks with the brake as a third input, and hands the walk back
within the recovery band; from that hand-back's VLO, for a few VLOs, the stabiliser acts
with a firmer gain (:data:`SETTLE_INPUT_COST`): near the gait the linear map holds, and
the walk's own gain let the hand-back's residue drift out of the band again.

Units: m, rad, J.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.linalg import solve_discrete_are

from leg_sim.blas import one_blas_thread
from leg_sim.physics import MODELS_DIR

#: The stored return map of the default walking gait.
RETURN_MAP_PATH = MODELS_DIR / "walk_return_map.json"
#: Names of the map's state and input components.
STATE = ("y", "beta", "energy")
INPUTS = ("alpha", "energy_goal")
#: How far the applied inputs may stray from the nominal ones (rad, J).
ALPHA_SPAN = 0.12
ENERGY_SPAN = 40.0
#: The LQR's weights: state deviations (m, rad, J) and inputs' (rad, J) of equal cost,
#: and the inputs' cost beside the state's.
STATE_SCALE = np.array([0.002, 0.02, 2.0])
INPUT_SCALE = np.array([0.05, 10.0])
INPUT_COST = 100.0
#: The input cost of the gain the stabiliser plans with at the VLO the push planner hands
#: a pushed walk back at and the :data:`controllers.walker.push_map.SETTLE_VLOS` after:
#: 30, a firmer hold (closed-loop moduli 0.51 against 0.60). At the walk's own 100 the
#: hand-back's residue (the speed's 0.5-1 band, then a height that drifts up by one band
#: over two strides while the torso's pitch rate settles) took 27 of 84 pushes of 20 N s
#: past 4 strides (seeds 0-35 at the mid-stance VLO, seeds 0-11 2 and 4 ms either side);
#: with 30 or 10 from the VLO after the hand-back, 13 of 84. (Acting harder from the push
#: itself fell: see the module doc.)
SETTLE_INPUT_COST = 30.0
#: The most (m) of a VLO height's miss the feedback acts on: on the 2 cm rough course the
#: height above the stance sole jumps with the ground under it, and acting on all of it
#: (the sole-relative height of a step onto a bump is no state to steer back) 2 of 10
#: seeds fell; at 15 mm all 10 finish and a 20 N s push's recovery is one stride longer.
HEIGHT_MISS_LIMIT = 0.015
#: The VLOs of a walk's start from rest, before the LQR has it on its gait: on noise
#: seeds 0-23 the first six VLOs' heights stand up to 5 bands of the recovery band
#: (:data:`leg_sim.biped_push.RECOVERY_BAND`) from the mean the walk settles at over
#: 8-17 s (0.6 band low at the sixth), the seventh within 0.1 band. The map's
#: identification (``scripts/walk_return_map.py``) and the push planner's reference
#: (:data:`controllers.walker.push_map.REFERENCE_VLOS`) leave them out.
START_VLOS = 6
#: How near (J) a gait's energy must be to the stored map's nominal one for the map.
NOMINAL_ENERGY_MATCH = 0.5


@dataclass(frozen=True)
class ReturnMap:
    """The biped's linearised VLO return map (module doc): ``state_jacobian`` A (3 x 3),
    ``input_jacobian`` B (3 x 2), ``fixed_point`` x* (y m, beta rad, E J) under
    ``nominal`` u0 (alpha rad, E_goal J); ``about`` says how it was measured."""

    state_jacobian: np.ndarray
    input_jacobian: np.ndarray
    fixed_point: np.ndarray
    nominal: np.ndarray
    about: dict

    def next_vlo(self, state: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """The next VLO's (y m, beta rad, E J) from ``state`` under ``inputs``."""
        return (
            self.fixed_point
            + self.state_jacobian @ (np.asarray(state) - self.fixed_point)
            + self.input_jacobian @ (np.asarray(inputs) - self.nominal)
        )

    def to_json(self) -> dict:
        """The map as plain JSON values."""
        return {
            "state": list(STATE),
            "inputs": list(INPUTS),
            "state_jacobian": self.state_jacobian.tolist(),
            "input_jacobian": self.input_jacobian.tolist(),
            "fixed_point": self.fixed_point.tolist(),
            "nominal": self.nominal.tolist(),
            "about": self.about,
        }

    @classmethod
    def from_json(cls, data: dict) -> ReturnMap:
        """The map of :meth:`to_json`'s values."""
        if tuple(data["state"]) != STATE or tuple(data["inputs"]) != INPUTS:
            raise ValueError(f"a return map's state must be {STATE} and its inputs {INPUTS}.")
        return cls(
            state_jacobian=np.array(data["state_jacobian"], dtype=float),
            input_jacobian=np.array(data["input_jacobian"], dtype=float),
            fixed_point=np.array(data["fixed_point"], dtype=float),
            nominal=np.array(data["nominal"], dtype=float),
            about=dict(data["about"]),
        )


def fit_return_map(states: np.ndarray, inputs: np.ndarray, following: np.ndarray,
                   nominal: np.ndarray, about: dict) -> ReturnMap:  # fmt: skip
    """The least-squares affine map from the VLO ``states`` (n x 3) and ``inputs``
    (n x 2) to the ``following`` VLOs (n x 3), as its Jacobians and its fixed point
    under ``nominal``; ValueError when the map has no fixed point (A - I singular)."""
    states, inputs = np.asarray(states, float), np.asarray(inputs, float)
    nominal = np.asarray(nominal, dtype=float)
    centre = states.mean(axis=0)
    design = np.hstack([states - centre, inputs - nominal, np.ones((len(states), 1))])
    coef = np.linalg.lstsq(design, np.asarray(following, float) - centre, rcond=None)[0]
    a, b, offset = coef[:3].T, coef[3:5].T, coef[5]
    # x* - centre = A (x* - centre) + offset
    try:
        fixed = centre + np.linalg.solve(np.eye(3) - a, offset)
    except np.linalg.LinAlgError:
        raise ValueError("the fitted return map has no fixed point (A - I is singular).") from None
    return ReturnMap(a, b, fixed, nominal, about)


def lqr_gain(rmap: ReturnMap, input_cost: float = INPUT_COST) -> np.ndarray:
    """The discrete LQR gain K (2 x 3: rad and J per (m, rad, J)) of ``rmap`` for the
    module's weights, the inputs' at ``input_cost``."""
    a, b = rmap.state_jacobian, rmap.input_jacobian
    q = np.diag(1.0 / STATE_SCALE**2)
    r = input_cost * np.diag(1.0 / INPUT_SCALE**2)
    with one_blas_thread():  # a 3-state DARE: threads only spin afterwards
        p = solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


def load_return_map(path: Path = RETURN_MAP_PATH) -> ReturnMap:
    """The stored return map (``models/walk_return_map.json``)."""
    return ReturnMap.from_json(json.loads(Path(path).read_text()))


@lru_cache(maxsize=4)
def _stored(path: Path) -> ReturnMap:
    return load_return_map(path)


def stored_stabiliser(gait, path: Path = RETURN_MAP_PATH) -> Stabiliser | None:
    """A :class:`Stabiliser` on the stored map where it was identified for ``gait``'s
    nominal inputs (``alpha0`` within 1e-6 rad, ``energy`` within
    :data:`NOMINAL_ENERGY_MATCH`) with ``gait.deadbeat`` and ``gait.return_map`` on; None
    otherwise (another speed, the template asked for, or no stored map)."""
    if not (gait.deadbeat and gait.return_map) or not Path(path).is_file():
        return None
    rmap = _stored(Path(path))
    alpha, energy = rmap.nominal
    if abs(gait.alpha0 - alpha) > 1e-6 or abs(gait.energy - energy) > NOMINAL_ENERGY_MATCH:
        return None
    return Stabiliser(rmap)


class Stabiliser:
    """The state feedback u = u0 - K (x - x*) on ``rmap`` (module doc); K is ``gain``,
    or ``settle_gain`` (input cost :data:`SETTLE_INPUT_COST`) while a pushed walk
    settles."""

    def __init__(self, rmap: ReturnMap):
        self.rmap = rmap
        self.gain = lqr_gain(rmap)
        self.settle_gain = lqr_gain(rmap, SETTLE_INPUT_COST)
        self.span = np.array([ALPHA_SPAN, ENERGY_SPAN])

    def command(self, y: float, beta: float, energy: float,
                settling: bool = False) -> tuple[float, float]:  # fmt: skip
        """(touchdown angle rad, energy goal J) for the stride from the VLO (``y`` m,
        ``beta`` rad, ``energy`` J) now; ``settling``: the push planner has just handed
        the walk back (:attr:`controllers.walker.push_map.PushPlanner.settling`), so the
        firmer ``settle_gain`` acts."""
        miss = np.array([y, beta, energy]) - self.rmap.fixed_point
        miss[0] = min(max(miss[0], -HEIGHT_MISS_LIMIT), HEIGHT_MISS_LIMIT)
        gain = self.settle_gain if settling else self.gain
        change = np.clip(-gain @ miss, -self.span, self.span)
        alpha, goal = self.rmap.nominal + change
        return float(alpha), float(goal)

    def closed_loop_moduli(self) -> np.ndarray:
        """The moduli of A - B K's eigenvalues, largest first (the linear map's)."""
        m = self.rmap
        eig = np.linalg.eigvals(m.state_jacobian - m.input_jacobian @ self.gain)
        return np.sort(np.abs(eig))[::-1]


class InputProbe:
    """The inputs for identifying the map: ``nominal`` (alpha rad, E_goal J) plus
    uniform noise within ``spread`` (rad, J) at every stride, seeded by ``seed``; it
    takes a :class:`Stabiliser`'s place on a planner."""

    def __init__(self, nominal: np.ndarray, spread: np.ndarray, seed: int):
        self.nominal = np.asarray(nominal, dtype=float)
        self.spread = np.asarray(spread, dtype=float)
        self.rng = np.random.default_rng(seed)

    def command(self, y: float, beta: float, energy: float,
                settling: bool = False) -> tuple[float, float]:  # fmt: skip
        """The nominal inputs plus this stride's draw (the state is not read)."""
        alpha, goal = self.nominal + self.rng.uniform(-1.0, 1.0, 2) * self.spread
        return float(alpha), float(goal)
