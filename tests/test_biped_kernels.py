"""The biped walk's compiled pieces against the Python they replace: the same bits.

The actuate stage's servo writes (:func:`leg_sim.rollout_kernels.apply_servo`) against
their Python reference (commands that repeat, change, carry NaN and signed zeros).

Each swing command of a walk on the stairs (where swings lift before a riser, anchored to
their liftoff point, and keep the knee folded past one) is worked out twice, through
:func:`controllers.walker.swing_path.swing_command` and through the Python path
(``_swing_targets`` at three times), and must agree to the bit: command arrays, returned
torque and phase.
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers.walker.controller import WalkController
from leg_sim.commands.walk import walk


def _command_bytes(cmd) -> bytes:
    return b"".join(a.tobytes() for a in (cmd.force, cmd.target, cmd.velocity, cmd.kp, cmd.kd))


def test_compiled_swing_matches_python(monkeypatch: pytest.MonkeyPatch) -> None:
    swing = WalkController._swing
    seen = {"swings": 0, "anchored": 0, "riser": 0}

    def both(self: WalkController, obs, i: int) -> float:
        assert self._compiled_swing  # the walking controller's own path is compiled
        self._compiled_swing = False
        ref = swing(self, obs, i)
        ref_cmd, ref_phase = _command_bytes(self.command), self.phases[i]
        self._compiled_swing = True
        out = swing(self, obs, i)
        assert np.float64(out).tobytes() == np.float64(ref).tobytes()
        assert _command_bytes(self.command) == ref_cmd
        assert self.phases[i] == ref_phase
        seen["swings"] += 1
        seen["anchored"] += bool(self._stair_lift[i])
        seen["riser"] += self._riser[i] is not None
        return out

    monkeypatch.setattr(WalkController, "_swing", both)
    run = walk("biped_stairs", seed=2, max_time=4.0)
    assert run.summary["status"] == "timeout"
    assert seen["swings"] > 300 and seen["anchored"] > 10 and seen["riser"] > 10


def test_subclass_path_stays_python() -> None:
    """A controller whose swing path is its own (the running one's) is not compiled."""
    from controllers.walker.running import RunController
    from leg_sim.biped_physics import biped_scene
    from leg_sim.biped_robot import BipedGeometry
    from leg_sim.terrain import load_course

    geometry = BipedGeometry.of(biped_scene(load_course("flat")).model.ptr)
    assert WalkController(geometry)._compiled_swing
    assert not RunController(geometry)._compiled_swing


def test_apply_servo_matches_python() -> None:
    """The actuate kernel against its Python reference, on the biped's drives: commands
    that repeat (skipped), change one drive, carry NaN and signed zeros; and after
    ``forget`` (everything written again)."""
    from leg_sim.biped_physics import biped_scene
    from leg_sim.drive_model import is_dcmotor
    from leg_sim.rollout_kernels import APPLIED_COLUMNS, apply_servo, apply_servo_block
    from leg_sim.terrain import load_course

    spec = biped_scene(load_course("flat")).rollout_spec()
    m, d = spec.model, spec.data
    ids = list(spec.drives.ids)
    drives = np.array(
        [(a, int(m.actuator_ctrladr[a]), int(is_dcmotor(m, a))) for a in ids], dtype=np.intp
    )
    gears = np.array(spec.drives.gears, dtype=float)
    states = {}

    def block(*args):  # the rollout's call: the command's five arrays as one
        apply_servo_block(np.array(args[:5]), *args[5:])

    kernels = (("compiled", apply_servo), ("python", apply_servo.py_func), ("block", block))
    for name, fn in kernels:
        gain, bias, ctrl = m.actuator_gainprm.copy(), m.actuator_biasprm.copy(), d.ctrl.copy()
        applied = np.zeros((len(ids), APPLIED_COLUMNS))
        trace = []
        cmd = np.random.default_rng(5).normal(size=(5, len(ids))) * 100.0
        local = np.random.default_rng(7)
        for k in range(60):
            if k % 3 == 1:  # one drive changes
                cmd[local.integers(5), local.integers(len(ids))] = local.normal()
            elif k % 3 == 2:
                cmd[0, 0], cmd[1, 1], cmd[3, 2] = np.nan, -0.0, 0.0
            if k == 40:
                applied[:, -1] = 0.0
            fn(*cmd, applied, drives, gears, gain, bias, ctrl)
            trace.append(gain.tobytes() + bias.tobytes() + ctrl.tobytes() + applied.tobytes())
        states[name] = trace
    assert states["compiled"] == states["python"] == states["block"]


def test_gather_noisy_matches_take_and_add() -> None:
    """The truth_noise sensing gather: ``take`` then ``add`` of the noise row, bit for bit."""
    from leg_sim.sensing_kernel import gather_noisy

    rng = np.random.default_rng(3)
    sensordata = rng.normal(size=40) * 10.0
    sensordata[[3, 7]] = -0.0, np.nan
    adr = rng.permutation(40)[:24].astype(np.intp)
    adr[:2] = 3, 7
    noise = rng.normal(size=24)
    noise[0] = 0.0
    got = np.empty(24)
    gather_noisy(sensordata, adr, got, noise)
    want = np.add(sensordata.take(adr), noise)
    assert got.tobytes() == want.tobytes()


def test_sense_step_compiled_is_its_python_source_bit_for_bit() -> None:
    """The IMU sensing stage's kernel against its own Python (``py_func``) over a run of
    calls: the gathers, the velocities it keeps and the clamped force it returns (NaN and
    -0 give 0), with and without a pitched torso and a returned force."""
    from leg_sim.sensing_kernel import sense_step

    rng = np.random.default_rng(4)
    adr = np.arange(12, dtype=np.intp)
    acc, vel = np.array([2, 4], dtype=np.intp), np.array([4, 6], dtype=np.intp)
    runs, lsb = np.array([[0, 4]], dtype=np.intp), np.full(12, 1e-3)
    g_axes = np.array([0.0, -9.81])
    noise = rng.normal(size=(6, 12)) * 0.01
    frames = rng.normal(size=(6, 12)) * 5.0
    frames[0] = 0.0
    noise[:, 7] = 0.0  # the force as sensed: NaN, -0 and -3 N come back as 0
    frames[:, 7] = np.nan, -0.0, -3.0, 4.0, 0.0, 250.0
    for pitch, force in ((-1, 7), (6, 7), (-1, -1)):
        out = {}
        for name, fn in (("compiled", sense_step), ("python", sense_step.py_func)):
            gather, last_v, trace = np.zeros(12), np.zeros(2), []
            for row, sensordata in enumerate(frames):
                dt = 0.0 if row == 0 else 0.005
                f = fn(sensordata, adr, gather, acc, vel, last_v, dt, g_axes, noise, row,
                       runs, lsb, pitch, force)  # fmt: skip
                trace.append((gather.tobytes(), last_v.tobytes(), np.float64(f).tobytes()))
            out[name] = trace
        assert out["compiled"] == out["python"]
        assert [t[2] for t in out["compiled"]][:3] == [np.float64(0.0).tobytes()] * 3


def test_sense_call_is_sense_step_over_its_packed_layout_bit_for_bit() -> None:
    """The packed IMU stage's kernel (the layout in two arrays, the period kept there)
    against sense_step given the period the stage formed in Python (``t - last_t`` when
    later, 0 on the first call and when time does not advance), over a run of calls;
    and its ``py_func``."""
    from leg_sim.sensing_kernel import pack_layout, sense_call, sense_step

    rng = np.random.default_rng(5)
    adr = rng.permutation(20)[:12].astype(np.intp)
    acc, vel = np.array([2, 4], dtype=np.intp), np.array([4, 6], dtype=np.intp)
    runs, lsb = np.array([[0, 4], [8, 10]], dtype=np.intp), np.full(12, 1e-3)
    lsb[[4, 5, 6, 7, 10, 11]] = 0.0
    g_axes = np.array([0.0, -9.81])
    noise = rng.normal(size=(7, 12)) * 0.01
    frames = rng.normal(size=(7, 20)) * 5.0
    times = [0.0, 0.005, 0.005, 0.0125, 0.01, 0.02, 0.025]  # repeated, then backwards
    for pitch, force in ((-1, 7), (6, 7), (-1, -1)):
        want_g, want_v, last_t, want = np.zeros(12), np.zeros(2), None, []
        for row, (t, sensordata) in enumerate(zip(times, frames, strict=True)):
            dt = t - last_t if last_t is not None and t > last_t else 0.0
            f = sense_step(sensordata, adr, want_g, acc, vel, want_v, dt, g_axes, noise, row,
                           runs, lsb, pitch, force)  # fmt: skip
            last_t = t
            want.append((want_g.tobytes(), want_v.tobytes(), np.float64(f).tobytes()))
        for fn in (sense_call, sense_call.py_func):
            ints, reals = pack_layout(adr, acc, vel, runs, lsb, g_axes, pitch, force)
            gather, got = np.zeros(12), []
            for row, (t, sensordata) in enumerate(zip(times, frames, strict=True)):
                f = fn(sensordata, gather, noise, row, t, ints, reals)
                got.append((gather.tobytes(), reals[-2:].tobytes(), np.float64(f).tobytes()))
            assert got == want
