"""The walking push map: the strides of pushed walks and the map fitted locally on them
(:class:`PushMap`), which :mod:`controllers.walker.push_map`'s planner plans on.

After a forward push the walk's VLO state leaves the region the linear return map
(:mod:`controllers.walker.stabiliser`) was identified in: at the first VLO after a 20 N s
push at mid-stance the state is about (y -7 mm, beta +0.24 rad, E +24 J) off the fixed
point, and there one degree of touchdown angle moves the next VLO by -4 mm and +0.13 rad
where the linear map says -1.0 mm and 0.0057 rad. A single affine map fitted over the
states pushes produce does little better: fitted to 423 pushed strides with random inputs
(an exploration before ``scripts/walk_push_map.py``) it left 6.4 mm and 0.11 rad of the
next VLO of held-out pushed walks unexplained (the band a recovery is counted
in is 1.3 mm and 0.03 rad). The map is that nonlinear, so this module keeps the pushed
strides themselves and fits the map locally at each state (locally weighted least
squares, Cleveland & Devlin, J. Am. Stat. Assoc. 83, 1988): :class:`PushMap`.

The map: x_n+1 = f(x_n, u_n), with

* x = (y m, beta rad, E J) at a VLO, as the stabiliser's (sensed: the hip's height over
  the stance sole, the velocity angle, the template energy);
* u = (alpha rad, E_goal J, brake m): the coming touchdown angle, the push-off's energy
  goal and the coming landing's brake (its nut extended at touchdown and taken back
  under the load: :mod:`controllers.walker.climb`, "The brake"), the third input a push
  needs (it sheds 4-6 J and moves y by about -7 mm per cm).

At a state x the strides are weighted by exp(-|S^-1 (x_i - x)|^2 / 2 h^2) (S:
:data:`STATE_SCALE`, h: the map's ``bandwidth``) and an affine map in (x, u) is fitted
about their weighted mean input: its constant and input Jacobian give the next VLO for
inputs near the ones the strides there had (:meth:`PushMap.local`).

That response is not affine across the planner's trust region, and the planner works at
its edge. At the first VLO it plans after a 20 N s push (seeds 0-4, 2 ms either side of
mid-stance; ``scripts/walk_push_jacobian.py`` re-runs the walk with one input nudged),
15 J of E_goal raise the next VLO's energy by 7.7 J about the planned input (the
push-off then works) and by 1.0 J about the strides' mean input, where the fit about
that mean says 3.6 J (of the 50 strides that weigh there, 4 have inputs within half the
trust region of the planned ones; their inputs hardly follow the state, R^2 under
0.4). So with ``about`` an input the fit also weighs the strides by their inputs'
distance from it (:data:`INPUT_BANDWIDTH`), and the planner makes its plan again on the
fits about its last plan's inputs (``REFITS`` times in :mod:`controllers.walker.push_map`;
each stride's trust region stays about its state's mean input).

``scripts/walk_push_map.py`` identifies the map (pushed walks with random inputs, then
walks under the push planner with random inputs) into ``models/walk_push_map.json``: 1506
strides of 240 pushes (10-25 N s); on 185 strides of 30 held-out pushed walks (noise
seeds 10-19) it predicts the next VLO within 1.4 mm, 0.025 rad and 1.1 J rms at its
bandwidth of 0.5 (their spread: 3.9 mm, 0.084 rad, 2.9 J), where the linear return map
misses by 4.1 mm, 0.155 rad and 8.4 J.

Units: m, rad, J.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from controllers.walker.stabiliser import STATE
from leg_sim.physics import MODELS_DIR

#: The stored push map of the default walking gait.
PUSH_MAP_PATH = MODELS_DIR / "walk_push_map.json"
INPUTS = ("alpha", "energy_goal", "brake")
#: The units (m, rad, J) state distances are measured in, and the inputs' (rad, J, m).
STATE_SCALE = np.array([0.01, 0.1, 10.0])
INPUT_SCALE = np.array([0.02, 10.0, 0.02])
#: How far (rad, J, m) a planned input may stray from the mean input of the strides near
#: the state (the planner's trust region: the map is known there), and the unit of the
#: fit's input kernel.
TRUST = np.array([0.03, 15.0, 0.03])
#: The width of the input kernel (units of :data:`TRUST`) of a fit about given inputs
#: (:meth:`PushMap.local`).
INPUT_BANDWIDTH = 0.5
#: Tikhonov weight of the local fits (keeps a fit with few strides near it well posed).
RIDGE = 1e-3
#: The least support (the sum of the strides' kernel weights at a state: about how many
#: strides the fit there stands on) the push planner plans on. Below it the map knows nothing
#: there (far enough off, every weight underflows to 0 and the fit is 0 / 0), so the
#: planner does not start, hands back, or plans one stride instead of two. On the
#: pushes of 10 and 20 N s (seeds 0-23, 0 and 4 ms either side of mid-stance) the
#: planned VLOs' support is 21-280; a stairs walk with a 6 cm brake met a VLO with none.
MIN_SUPPORT = 1.0


@dataclass(frozen=True)
class PushMap:
    """The pushed strides (``states``, ``inputs``, ``following``: n x 3 each, module
    doc's x, u and the next x) and the local fit's ``bandwidth`` (in units of
    :data:`STATE_SCALE`), about the return map's ``fixed_point`` (y m, beta rad, E J)
    and ``nominal`` inputs (alpha rad, E_goal J, brake m); ``about``: how measured."""

    states: np.ndarray
    inputs: np.ndarray
    following: np.ndarray
    fixed_point: np.ndarray
    nominal: np.ndarray
    bandwidth: float
    about: dict

    def __post_init__(self) -> None:
        # The strides in the local fit's units, worked out once.
        scaled = ((self.states - self.fixed_point) / STATE_SCALE,
                  (self.inputs - self.nominal) / INPUT_SCALE,
                  (self.following - self.fixed_point) / STATE_SCALE)  # fmt: skip
        object.__setattr__(self, "_scaled", scaled)

    def state_weights(self, state: np.ndarray) -> np.ndarray:
        """The strides' kernel weights (n) at ``state`` (y m, beta rad, E J): their state's
        distance from it in units of :data:`STATE_SCALE` over the ``bandwidth``."""
        d = (np.asarray(state, float) - self.fixed_point) / STATE_SCALE
        return np.exp(-0.5 * np.sum((self._scaled[0] - d) ** 2, axis=1) / self.bandwidth**2)

    def support(self, state: np.ndarray) -> float:
        """The sum of the strides' kernel weights at ``state`` (y m, beta rad, E J):
        about how many strides a fit there stands on (:data:`MIN_SUPPORT`)."""
        return float(self.state_weights(state).sum())

    def local(self, state: np.ndarray, about: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """The map fitted at ``state`` (y m, beta rad, E J): (the next VLO's state at the
        strides' weighted mean input, the state Jacobian (3 x 3), the input Jacobian
        (3 x 3), that mean input), in the map's units (m, rad, J; rad, J, m). With
        ``about`` (rad, J, m) the strides are weighted by their inputs' distance from it
        too (:data:`INPUT_BANDWIDTH`): the fit then holds near those inputs (where no
        stride near the state has inputs near them, the fit about their mean input).
        ValueError where no stride weighs at ``state`` at all (:meth:`support` 0)."""
        x, u, nxt = self._scaled
        d = (np.asarray(state, float) - self.fixed_point) / STATE_SCALE
        w = self.state_weights(state)
        if not w.sum() > 0.0:
            raise ValueError(f"no pushed stride of the map weighs at the state {state}.")
        if about is not None:
            du = (self.inputs - np.asarray(about, float)) / (INPUT_BANDWIDTH * TRUST)
            near = w * np.exp(-0.5 * np.sum(du**2, axis=1))
            if near.sum() > 0.0:
                w = near
        ubar = (w @ u) / w.sum()
        root = np.sqrt(w)[:, None]
        design = np.hstack([x - d, u - ubar, np.ones((len(w), 1))]) * root
        coef = np.linalg.solve(design.T @ design + RIDGE * np.eye(7), design.T @ (nxt * root))
        following = self.fixed_point + coef[6] * STATE_SCALE
        state_jacobian = (coef[:3].T * STATE_SCALE[:, None]) / STATE_SCALE[None, :]
        input_jacobian = (coef[3:6].T * STATE_SCALE[:, None]) / INPUT_SCALE[None, :]
        return following, state_jacobian, input_jacobian, self.nominal + ubar * INPUT_SCALE

    def next_vlo(self, state: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """The next VLO's (y m, beta rad, E J) from ``state`` under ``inputs`` (the fit
        about those inputs, :meth:`local`)."""
        following, _, jacobian, ubar = self.local(state, about=inputs)
        return following + jacobian @ (np.asarray(inputs, float) - ubar)

    def to_json(self) -> dict:
        """The map as plain JSON values."""
        return {
            "state": list(STATE),
            "inputs": list(INPUTS),
            "fixed_point": self.fixed_point.tolist(),
            "nominal": self.nominal.tolist(),
            "bandwidth": self.bandwidth,
            "about": self.about,
            "strides": np.hstack([self.states, self.inputs, self.following]).tolist(),
        }

    @classmethod
    def from_json(cls, data: dict) -> PushMap:
        """The map of :meth:`to_json`'s values."""
        if tuple(data["state"]) != STATE or tuple(data["inputs"]) != INPUTS:
            raise ValueError(f"a push map's state must be {STATE} and its inputs {INPUTS}.")
        rows = np.array(data["strides"], dtype=float).reshape(-1, 9)
        return cls(
            states=rows[:, :3],
            inputs=rows[:, 3:6],
            following=rows[:, 6:],
            fixed_point=np.array(data["fixed_point"], dtype=float),
            nominal=np.array(data["nominal"], dtype=float),
            bandwidth=float(data["bandwidth"]),
            about=dict(data["about"]),
        )


def load_push_map(path: Path = PUSH_MAP_PATH) -> PushMap:
    """The stored push map (``models/walk_push_map.json``)."""
    return PushMap.from_json(json.loads(Path(path).read_text()))


@lru_cache(maxsize=4)
def stored_push_map(path: Path = PUSH_MAP_PATH) -> PushMap:
    """:func:`load_push_map`, read once per path (the map is never changed in place)."""
    return load_push_map(path)
