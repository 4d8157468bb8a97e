"""The biped senses through an estimator: its ``sensing="imu"`` observation carries no
torso state, its accelerometer reads in the pitching torso's frame, and with
``estimator=True`` the walking and running controllers, and the gait changes between
them, see the state estimator's torso state (controllers/walker/estimator.py) and still
walk and run; the estimate tracks the simulator's torso within stated bounds."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from controllers.walker.estimating import EstimatingWalker
from controllers.walker.estimator import BipedEstimator
from leg_sim.biped_physics import biped_scene
from leg_sim.biped_robot import BipedGeometry
from leg_sim.cli import main
from leg_sim.commands.walk import walk
from leg_sim.commands.walk_run import run_biped
from leg_sim.log import read_log
from leg_sim.rollout_io import make_sense
from leg_sim.rollout_types import RolloutConfig
from leg_sim.sensing import SensorModel
from leg_sim.terrain import load_course

#: 16 s of walking: about 34 strides, as the truth test (tests/test_biped_walk.py).
WALK_TIME = 16.0
#: A sensor model without noise, bias or quantisation: the readings' equations alone.
EXACT = SensorModel("exact", *([0.0] * 8))


def _pitched_biped_in_the_air(pitch: float = 0.3):
    physics = biped_scene(load_course("flat"))
    spec = physics.rollout_spec()
    m, d, index = spec.model, spec.data, physics.biped_index
    d.qpos[index.qpos["root_z"]] += 0.5
    d.qpos[index.qpos["root_pitch"]] = pitch
    d.qvel[index.dof["root_x"]] = 1.0
    mujoco.mj_forward(m, d)
    return physics, spec


def test_the_imu_observation_has_no_torso_state_and_the_imu_reads_in_the_torso_frame():
    """No x, z, vx, vz or pitch reaches the observation; the accelerometer's period mean,
    with the torso pitched 0.3 rad, matches the mean of MuJoCo's own (torso-frame)
    accelerometer over the period: along x within 0.05 m/s^2, where reading the world
    frame instead would be off by about sin(0.3) times the ~3 m/s^2 specific force."""
    physics, spec = _pitched_biped_in_the_air()
    m, d = spec.model, spec.data
    sense = make_sense(spec, RolloutConfig(max_time=1.0, sensing="imu", sensor_model=EXACT), None)
    o = sense(d.time)
    assert np.isnan(o.body_pos).all() and np.isnan(o.body_vel).all()
    assert np.isnan(o.pitch_state).all()
    adr = physics.biped_index.sensor["imu_accel"]
    for _ in range(4):
        mean = np.zeros(3)
        for _ in range(5):
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            mean += d.sensordata[adr : adr + 3] / 5
        o = sense(d.time)
        assert abs(o.accel[0] - mean[0]) < 0.05
        assert abs(o.accel[1] - mean[2]) < 0.3
        assert mean[2] > 1.0  # the drives push: the x check is not 0 against 0


def test_the_estimating_walker_refuses_the_truth_plus_noise_observation():
    physics = biped_scene(load_course("flat"))
    spec = physics.rollout_spec()
    sense = make_sense(spec, RolloutConfig(max_time=1.0), None)
    geometry = BipedGeometry.of(physics.model.ptr)
    wrapper = EstimatingWalker(None, BipedEstimator(geometry, 0.03), (0.0, 1.0, 1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="sensing='imu'"):
        wrapper.reset(sense(0.0))


@pytest.fixture(scope="module")
def estimated_walk(tmp_path_factory):
    log = tmp_path_factory.mktemp("walk") / "walk.csv"
    out = walk(None, speed=1.1, seed=0, max_time=WALK_TIME, estimator=True,
               record_estimate=True, log_path=log)  # fmt: skip
    return out, log


def test_the_biped_walks_30_strides_on_the_estimate(estimated_walk):
    """The truth test's bounds (tests/test_biped_walk.py) hold on the estimate: no fall,
    30 strides near 1.1 m/s, VLO error within 1 cm and 0.02 rad rms (measured on the
    estimate: 1.0 mm and 0.013 rad; on the truth plus noise 0.9 mm and 0.014 rad)."""
    s = estimated_walk[0].summary
    assert s["estimator"] is True
    assert s["status"] == "timeout", s["message"]
    assert s["strides"] >= 30 and s["vlo"] >= 30
    assert 1.0 <= s["mean_speed"] <= 1.35
    y_rms, beta_rms = s["vlo_error_rms"]
    assert y_rms < 0.01 and beta_rms < 0.02
    assert s["torso_pitch_rms"] < 0.06


def _tracking_errors(out, log) -> np.ndarray:
    """Per logged row: estimate minus truth of (x, z, vx, vz, pitch)."""
    table = read_log(log)
    names = ("x_m", "z_m", "x_vel_m_s", "z_vel_m_s", "root_pitch_rad")
    truth = np.column_stack([table[c] for c in names])
    times = table["time_s"]
    history = np.array(out.driver.history)
    rows = np.searchsorted(history[:, 0], times - 1e-9)
    keep = rows < len(history)
    keep[keep] = np.abs(history[rows[keep], 0] - times[keep]) < 1e-9
    assert keep.sum() > 0.9 * len(times)
    return history[rows[keep], 1:] - truth[keep]


def test_the_estimate_tracks_the_true_torso_over_the_walk(estimated_walk):
    """Over 16 s (about 20 m) the estimate stays within: x 4 cm (never measured, its drift
    the integral of the velocity's error; measured max 1.5 cm), z 3 mm (measured 0.5 mm),
    vx and vz 2 cm/s (measured 5.6 mm/s), pitch 3 mrad (gyro alone; measured 1 mrad)."""
    err = np.abs(_tracking_errors(*estimated_walk)).max(axis=0)
    assert err[0] < 0.04
    assert err[1] < 0.003
    assert err[2] < 0.02 and err[3] < 0.02
    assert err[4] < 0.003


def test_a_20_n_s_push_is_walked_off_on_the_estimate_and_the_estimate_follows_it(tmp_path):
    """Through the estimator, a 20 N s push at the mid-stance VLO (seed 3) is back in the
    band within 4 strides (measured 3, on the VLOs the controller estimates: what
    ``leg-sim walk --estimator --push`` reports; seeds 0-71 all within 4, seed 18 in 4), and the
    estimate follows the pushed torso within the unpushed walk's bounds (measured: x 8
    mm, z 0.4 mm, vx and vz 7 mm/s, pitch 1.2 mrad)."""
    from leg_sim.biped_push import TorsoPush

    plain = walk(None, seed=3, max_time=6.0, estimator=True)
    mid = min((r.time for r in plain.controller.planner.records), key=lambda t: abs(t - 5.0))
    log = tmp_path / "pushed.csv"
    out = walk(None, seed=3, max_time=10.0, push=TorsoPush(20.0, mid), estimator=True,
               record_estimate=True, log_path=log)  # fmt: skip
    assert out.summary["status"] == "timeout", out.summary["message"]
    strides = out.summary["push"]["recovery_strides"]
    assert strides is not None and strides <= 4
    err = np.abs(_tracking_errors(out, log)).max(axis=0)
    assert err[0] < 0.04 and err[1] < 0.003
    assert err[2] < 0.02 and err[3] < 0.02
    assert err[4] < 0.003


def test_the_biped_runs_on_the_estimate_and_the_estimate_tracks_it(tmp_path):
    """The run (flight and single stance) on the estimate: no fall over 10 s, apex errors
    within the truth test's bounds (2 cm, 0.1 m/s rms; measured on the estimate over
    these 10 s 9.1 mm, 0.040 m/s; over 20 s 6.4 mm, 0.028 m/s, on the truth plus noise
    6.3 mm, 0.028 m/s), and the estimate
    within x 4 cm, z 6 mm, vx and vz 0.1 m/s (the flight's integration; measured max
    5.9 cm/s), pitch 6 mrad (measured: x 1.5 cm, z 3.1 mm, vz 1.3 cm/s, pitch 1.7 mrad)."""
    log = tmp_path / "run.csv"
    out = run_biped(None, speed=3.0, seed=0, max_time=10.0, estimator=True,
                    record_estimate=True, log_path=log)  # fmt: skip
    s = out.summary
    assert s["status"] == "timeout", s["message"]
    dy, dv = s["apex_error_rms"]
    assert dy < 0.02 and dv < 0.1
    err = np.abs(_tracking_errors(out, log)).max(axis=0)
    assert err[0] < 0.04 and err[1] < 0.006
    assert err[2] < 0.1 and err[3] < 0.1
    assert err[4] < 0.006


def test_cli_walk_with_the_estimator_says_so(capsys):
    assert main(["walk", "--max-time", "2", "--json", "--estimator"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["estimator"] is True and s["status"] == "timeout"
    assert main(["walk", "--max-time", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["estimator"] is False


def test_the_hoppers_imu_stays_in_world_axes_with_the_same_operations():
    """The hopping leg's IMU layout has no pitch entry: its accelerometer is still
    ``(v - v_before) / dt - g`` of the IMU site's world velocity, bit for bit (its logs
    are unchanged: ``leg-sim hop --course stairs_human --estimator --seed 3 --log`` is
    byte-identical before and after the biped's pitched IMU)."""
    from leg_sim.physics import build_scene
    from leg_sim.sensing import make_imu_sense
    from leg_sim.sim import robot_spec

    physics = build_scene(load_course("flat"))
    spec = robot_spec(physics)
    assert "pitch" not in spec.imu_observation.noise
    data = np.zeros_like(spec.data.sensordata)
    gravity = spec.model.opt.gravity[[0, 2]]
    cfg = RolloutConfig(sensing="imu", sensor_model=EXACT)
    sense = make_imu_sense(spec.imu_observation, data, cfg, gravity, 200.0, None)
    vel = spec.imu_observation.addresses[12]
    rng = np.random.default_rng(1)
    before = np.zeros(2)
    sense(0.0)
    for k in range(1, 5):
        data[vel], data[vel + 2] = now = rng.standard_normal(2)
        o = sense(k * 0.005)
        dt = k * 0.005 - (k - 1) * 0.005
        assert o.accel[0] == (now[0] - before[0]) / dt - gravity[0]
        assert o.accel[1] == (now[1] - before[1]) / dt - gravity[1]
        before = now


def test_walk_run_walk_on_the_estimate_without_a_fall_and_the_estimate_tracks_it(tmp_path):
    """The gait changes through the estimator (seed 0): walk, run from 2 s (launched at
    3.15 s), walk again from 8 s, no fall; double support in the last walk, flight in
    the run; the estimate within the run's bounds (measured over seeds 0-7: x 3.1 cm,
    z 1.9 mm, vx 4.3 cm/s, vz 1.2 cm/s, pitch 2.7 mrad)."""
    from leg_sim.commands.walk_change import change_gaits, phase_fractions

    log = tmp_path / "wrw.csv"
    out = change_gaits(None, run_speed=2.5, schedule=((2.0, "run"), (8.0, "walk")),
                       start="walk", seed=0, max_time=12.0, estimator=True,
                       record_estimate=True, log_path=log)  # fmt: skip
    s = out.summary
    assert s["status"] == "timeout", s["message"]
    assert s["estimator"] is True and s["final_gait"] == "walk"
    (launch, _), (back, _) = s["switches"]
    flight, double = phase_fractions(out.result, launch + 1.0, back)
    assert flight > 0.3 and double == 0.0, (flight, double)
    flight, double = phase_fractions(out.result, 10.0, 12.0)
    assert flight < 0.05 and double > 0.2, (flight, double)
    err = np.abs(_tracking_errors(out, log)).max(axis=0)
    assert err[0] < 0.04 and err[1] < 0.006
    assert err[2] < 0.1 and err[3] < 0.1
    assert err[4] < 0.006


def test_cli_gait_change_with_the_estimator_says_so(capsys):
    assert main(["walk", "--gait", "run-walk", "--estimator", "--max-time", "1", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["estimator"] is True and s["status"] == "timeout"
