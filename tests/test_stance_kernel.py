"""The compiled thrust-screw set-points and stance tick (controllers.hopper.stance_kernel)
against their Python source (``py_func``) and the Python they replaced, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.hopper import stance_kernel as sk
from controllers.hopper.screw import ScrewMotion, ScrewProfile
from leg_sim.physics import build_scene
from leg_sim.rollout_types import JointCommand


@pytest.fixture(scope="module")
def leg():
    return build_scene().params


def _profiles(rng, n):
    for _ in range(n):
        t0 = rng.uniform(0.0, 1.0)
        p0, p1 = rng.uniform(-0.03, 0.06, 2)
        yield ScrewProfile(t0, rng.uniform(0.03, 0.2), p0, p1, rng.normal(), rng.normal() * 20)


def _times(profile, rng):
    """Before, at, inside and after the profile, at and around its end."""
    t0, end = profile.t0, profile.end
    return [t0 - 0.01, t0, end, end + 1e-9, *rng.uniform(t0, end, 6)]


def test_the_compiled_screw_setpoints_are_the_profiles_python_bit_for_bit(leg):
    """ScrewMotion.command's kernel against ScrewProfile.at and the set-points it wrote."""
    rng = np.random.default_rng(3)
    motion = ScrewMotion(leg)
    for profile in _profiles(rng, 300):
        motion.profile = profile
        for t in _times(profile, rng):
            t -= motion.ahead  # the set-points are the profile's at t + ahead
            load, kp, kd = rng.normal() * 1e3, rng.uniform(1e4, 1e6), rng.uniform(1e2, 1e4)
            got, ref = JointCommand(), JointCommand()
            sk.screw_command(motion.plan, t, load, kp, kd, got.block, 2)
            sk.screw_command.py_func(motion.plan, t, load, kp, kd, ref.block, 2)
            p, v, a = profile.at(t + motion.ahead)
            want = JointCommand()
            want.target[2], want.velocity[2] = p, v
            want.force[2] = load + leg.screw_mass * a
            want.kp[2], want.kd[2] = kp, kd
            assert got.block.tobytes() == want.block.tobytes() == ref.block.tobytes()


def _stance_state(rng, k1):
    q = np.array([rng.normal() * 0.3, rng.uniform(-0.01, 0.04), 0.0, rng.uniform(-0.01, 0.03)])
    dq = rng.normal(size=4)
    screw = np.array([rng.uniform(-0.02, 0.05), rng.normal()])
    tick = np.array([rng.normal(), k1, rng.uniform(1e4, 1e6), rng.uniform(1e2, 1e4)])
    return q, dq, screw, tick


def test_the_stance_tick_is_its_python_and_stops_at_the_bottom_unchanged(leg):
    """The kernel against its py_func (state and set-points, bit for bit); at the bottom
    of stance (the rate turning negative with the slides compressed) it changes nothing,
    and it otherwise writes the screw's set-points at the sensed spring load."""
    rng = np.random.default_rng(5)
    motion = ScrewMotion(leg)
    seen = {True: 0, False: 0}
    for profile in _profiles(rng, 400):
        motion.profile = profile
        q, dq, screw, tick = _stance_state(rng, leg.k1)
        t, bottom = rng.uniform(profile.t0 - 0.05, profile.end + 0.05), bool(rng.random() < 0.3)
        results = []
        for kernel in (sk.stance_tick, sk.stance_tick.py_func):
            tk, cmd = tick.copy(), JointCommand()
            stop = kernel(q, dq, screw, t, bottom, tk, motion.plan, cmd.block)
            results.append((bool(stop), tk.tobytes(), cmd.block.tobytes()))
        assert results[0] == results[1]
        rate = dq[1] + dq[3]
        want_stop = not bottom and tick[0] > 0.0 >= rate and q[1] + q[3] > 0.005
        stop, tk, block = results[0]
        assert stop == want_stop
        seen[stop] += 1
        want = JointCommand()
        if not stop:
            load = leg.k1 * (q[1] + screw[0])
            sk.screw_command.py_func(motion.plan, t, load, tick[2], tick[3], want.block, 2)
        assert block == want.block.tobytes()
        assert tk == (tick if stop else np.array([rate, *tick[1:]])).tobytes()
    assert min(seen.values()) > 10  # both outcomes were exercised
