"""The walking controller's compiled control period (:mod:`controllers.walker.walk_core`)
against its Python, to the bit.

Two walking controllers run side by side on the same observations, one compiled and one
in Python (``compiled_core = False``): every control period their commands, phases and
the state the kernel writes (each nut's last offset, when a sole passed its riser) must
be the same bits. On the stairs (swings anchored before a riser and held folded past one,
landings braked ahead of a step down, every nut carrying a ground offset) and on flat
ground after a push (a push's brake). And the kernel's own copies of CPython's
``math.hypot`` and ``x ** 2`` against CPython's, on leg-sized and awkward inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.walker.controller import WalkController
from controllers.walker.walk_kernel import py_hypot, py_square
from leg_sim.commands.walk import walk


def _command_bytes(cmd) -> bytes:
    return b"".join(a.tobytes() for a in (cmd.force, cmd.target, cmd.velocity, cmd.kp, cmd.kd))


def _state(ctl: WalkController) -> tuple:
    g = ctl.ground
    return (_command_bytes(ctl.command), ctl.phase, list(ctl.phases),
            np.array(g.last_offset).tobytes(), np.array(ctl._crossed).tobytes(),
            ctl.alpha, ctl._vlo_energy)  # fmt: skip


class _Lockstep:
    """Runs the compiled controller and a Python twin on each observation; the rollout
    gets the compiled one's command."""

    def __init__(self, ctl: WalkController):
        self.ctl = ctl
        self.twin = WalkController(ctl.geometry, ctl.gait)
        self.twin.compiled_core = False
        self.twin._core_on = False
        self.periods = 0
        self.swings = {"anchored": 0, "riser": 0, "braked": 0}

    @property
    def phase(self) -> str:
        return self.ctl.phase

    def reset(self, obs) -> None:
        self.ctl.reset(obs)
        self.twin.reset(obs)
        assert _state(self.ctl) == _state(self.twin)

    def act(self, obs):
        out = self.ctl.act(obs)
        self.twin.act(obs)
        assert _state(self.ctl) == _state(self.twin), f"period {self.periods} at {obs.time}"
        self.periods += 1
        self.swings["anchored"] += sum(map(bool, self.ctl._stair_lift))
        self.swings["riser"] += sum(r is not None for r in self.ctl._riser)
        g = self.ctl.ground
        self.swings["braked"] += g.brake > 0.0 or max(g._brake) > 0.0
        return out


def _lockstep_walk(course, **kw) -> _Lockstep:
    seen: list[_Lockstep] = []

    def wrap(ctl):
        assert ctl._core_on  # the walking controller's own period is compiled
        seen.append(_Lockstep(ctl))
        return seen[-1]

    walk(course, wrap=wrap, **kw)
    return seen[0]


def test_compiled_period_matches_python_on_stairs() -> None:
    run = _lockstep_walk("biped_stairs", seed=2, max_time=9.0)
    assert run.periods > 1000
    assert all(n > 10 for n in run.swings.values()), run.swings


def test_compiled_period_matches_python_after_a_push() -> None:
    from leg_sim.biped_push import TorsoPush

    run = _lockstep_walk(None, seed=1, max_time=5.0, push=TorsoPush(impulse=20.0, time=2.0))
    assert run.periods > 900 and run.swings["braked"] > 0


def test_a_subclass_or_a_probe_runs_the_python(monkeypatch: pytest.MonkeyPatch) -> None:
    from controllers.walker.running import RunController
    from leg_sim.biped_physics import biped_scene
    from leg_sim.biped_robot import BipedGeometry
    from leg_sim.terrain import load_course

    geometry = BipedGeometry.of(biped_scene(load_course("flat")).model.ptr)
    assert WalkController(geometry)._core_on
    assert not RunController(geometry)._core_on
    monkeypatch.setattr(WalkController, "_stance", lambda self, i, torque, time: None)
    assert not WalkController(geometry)._core_on


def test_hypot_is_cpythons() -> None:
    rng = np.random.default_rng(11)
    odd_x = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, 1e308, 3.0]
    odd_y = [0.0, 1.0, math.nan, 2.0, math.inf, 5e-324, 1e308, 4.0]
    tiny = rng.normal(size=(2, 2000)) * 1e-300  # subnormal and near it
    xs = np.concatenate([rng.uniform(-0.6, 0.6, 200_000), tiny[0], odd_x])
    ys = np.concatenate([rng.uniform(-1.1, -0.6, 200_000), tiny[1], odd_y])
    got = np.array([py_hypot(x, y) for x, y in zip(xs.tolist(), ys.tolist(), strict=True)])
    want = np.array([math.hypot(x, y) for x, y in zip(xs.tolist(), ys.tolist(), strict=True)])
    assert got.tobytes() == want.tobytes()


def test_square_is_pythons_power() -> None:
    xs = np.random.default_rng(12).uniform(0.0, 1.0, 200_000).tolist() + [0.0, 1.0, -0.5]
    got = np.array([py_square(x, 2.0) for x in xs])
    assert got.tobytes() == np.array([x**2 for x in xs]).tobytes()
    # (x * x, what a compiled constant square is, is not Python's x ** 2)
    assert any(x * x != x**2 for x in xs)
