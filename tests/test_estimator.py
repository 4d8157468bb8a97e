"""Onboard sensing and the hip state estimator (docs/sensing.md): the IMU's noise is the
datasheet's, the estimate tracks the simulator's torso on stairs within the stated
bounds, its covariance matches its errors, the controller never sees the true state,
the measured map moves the nosings by the stated sd, and a seed gives the same bits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from leg_sim.commands.hop import hop
from leg_sim.commands.measured_map import measured_map
from leg_sim.sensing import ADIS16448_17BIT, make_imu_sense
from leg_sim.studies.tracking import estimator_probe, tracking_stats
from leg_sim.terrain import Course, Flat, load_course

#: Stated tracking bounds over a stairs run (docs/sensing.md): position m, velocity m/s.
BOUND_X, BOUND_Z, BOUND_V = 0.03, 0.01, 0.03
CONTROL_RATE = 200.0  # Hz: 0.5 ms timestep x 10 substeps


@pytest.fixture(scope="module")
def stairs_run():
    return hop("stairs_human", seed=0, estimator=True, wrap=estimator_probe)


def test_estimator_tracks_the_true_hip_over_the_human_stairs(stairs_run):
    assert stairs_run.summary["status"] == "completed"
    st = tracking_stats(stairs_run.driver)
    assert st["samples"] > 4000
    mx = st["max_abs"]
    assert mx["x"] < BOUND_X and mx["z"] < BOUND_Z, mx
    assert mx["vx"] < BOUND_V and mx["vz"] < BOUND_V, mx


def test_estimator_with_a_measured_map_stays_within_the_bounds():
    run = hop("default", seed=1, estimator=True, map_error=0.005, wrap=estimator_probe)
    assert run.summary["status"] == "completed"
    mx = tracking_stats(run.driver)["max_abs"]
    assert mx["x"] < BOUND_X and mx["z"] < 2 * BOUND_Z, mx
    assert mx["vx"] < BOUND_V and mx["vz"] < BOUND_V, mx


def test_filter_covariance_matches_its_errors_on_a_long_blind_flat_run():
    """Second method: the filter's own sd against the rms of its measured error (after
    the first quarter, once the bias estimate settled), each within a factor of 3.
    Blind, so the height too is the filter's own dead reckoning from the first foothold
    (with a map, the map's stated 1 mm sd bounds it, and the sim's map is exact); it
    stays within 1.5 cm over the 30 m (the midpoint rule on the semi-implicit plant
    drifted 4-5 cm: EstimatorTuning.discrete_plant)."""
    run = hop(Course([Flat(length=30.0)], name="flat"), seed=1, estimator=True, blind=True,
              wrap=estimator_probe)  # fmt: skip
    probe = run.driver
    assert run.summary["status"] == "completed"
    err, sd = np.array(probe.errors), np.array(probe.spreads)
    keep = np.arange(len(err)) >= len(err) // 4
    ratio = np.sqrt((err[keep] ** 2).mean(0)) / np.sqrt((sd[keep] ** 2).mean(0))
    assert np.all(ratio > 1 / 3) and np.all(ratio < 3), ratio
    assert np.abs(err[:, 1]).max() < 0.015, np.abs(err[:, 1]).max()


def test_controller_never_sees_a_true_body_state():
    """Every raw observation of an estimator run has NaN body fields, and the wrapper
    refuses an observation that carries a body state."""
    from controllers.hopper.estimating import EstimatingController

    seen = []

    def spy(driver, physics):
        class Spy:
            phase = ""

            def reset(self, o):
                seen.append(np.isnan(o.body_pos).all() and np.isnan(o.body_vel).all())
                driver.reset(o)

            def act(self, o):
                seen.append(np.isnan(o.body_pos).all() and np.isnan(o.body_vel).all())
                return driver.act(o)

        return Spy()

    run = hop("flat", seed=2, estimator=True, max_time=2.0, wrap=spy)
    assert len(seen) > 300 and all(seen)
    leg = run.controller.leg
    with pytest.raises(ValueError, match="sensing='imu'"):
        hop("flat", seed=2, max_time=0.1,
            wrap=lambda d, p: EstimatingController(d, leg, (0, 1.1, 1, 0)))  # fmt: skip


def test_same_seed_same_bits_and_another_seed_differs(tmp_path):
    def log(seed, name):
        path = tmp_path / name
        hop("default", seed=seed, estimator=True, max_time=3.0, log_path=path)
        return path.read_bytes()

    a, b, c = log(4, "a.csv"), log(4, "b.csv"), log(5, "c.csv")
    assert a == b
    assert a != c


def _imu_readings(seed: int, n: int) -> np.ndarray:
    """``n`` IMU observations of the leg held at rest (frozen sensordata), as rows of
    (accel x, accel z, gyro y)."""
    from leg_sim.physics import build_scene
    from leg_sim.sim import RolloutConfig, robot_spec

    physics = build_scene(load_course("flat"))
    spec = robot_spec(physics)
    frozen = np.array(spec.data.sensordata, dtype=float)
    frozen[:] = 0.0  # at rest: no velocity, no rotation
    cfg = RolloutConfig(sensing="imu", seed=seed)
    gravity = spec.model.opt.gravity[[0, 2]]
    sense = make_imu_sense(spec.imu_observation, frozen, cfg, gravity, CONTROL_RATE, None)
    rows = []
    for k in range(n):
        o = sense(k / CONTROL_RATE)
        rows.append((o.accel[0], o.accel[1], o.gyro[0]))
    return np.array(rows[1:])  # the first accelerometer reading is the instantaneous one


def test_imu_noise_and_quantisation_match_the_adis16448_datasheet():
    m = ADIS16448_17BIT
    r = _imu_readings(seed=7, n=8001)
    # per-sample sd = density x sqrt(rate / 2), plus the LSB's uniform rounding error
    for col, sd, lsb in ((0, m.accel_sd(CONTROL_RATE), m.accel_lsb),
                         (1, m.accel_sd(CONTROL_RATE), m.accel_lsb),
                         (2, m.gyro_sd(CONTROL_RATE), m.gyro_lsb)):  # fmt: skip
        expected = math.sqrt(sd**2 + lsb**2 / 12.0)
        assert abs(r[:, col].std() / expected - 1.0) < 0.05
        steps = r[:, col] / lsb
        assert np.allclose(steps, np.round(steps), atol=1e-6)
    assert abs(m.gyro_sd(CONTROL_RATE) - math.radians(0.0135) * 10.0) < 1e-12
    assert abs(r[:, 1].mean() - 9.80665) < 0.01  # at rest: +g up


def test_imu_bias_is_drawn_per_run_with_the_datasheet_in_run_stability():
    m = ADIS16448_17BIT
    means = np.array([_imu_readings(seed=s, n=1501)[:, 0].mean() for s in range(30)])
    spread = means.std()
    noise_of_mean = math.sqrt(m.accel_sd(CONTROL_RATE) ** 2 + m.accel_lsb**2 / 12) / math.sqrt(1500)
    expected = math.sqrt(m.accel_bias**2 + noise_of_mean**2)
    assert 0.6 < spread / expected < 1.5


def test_map_error_moves_every_nosing_by_the_stated_sd():
    course = load_course("stairs_human")
    nos = course.nosings()
    shifts = []
    for seed in range(40):
        mm = measured_map(nos, course.height, 0.005, seed)
        shifts.append(np.concatenate([mm.dx, mm.dz]))
        assert np.allclose(np.sort(nos[:, 0] + mm.dx), mm.edges)
    pooled = np.concatenate(shifts)
    assert abs(pooled.std() / 0.005 - 1.0) < 0.05
    again = measured_map(nos, course.height, 0.005, 3)
    assert np.array_equal(again.dx, measured_map(nos, course.height, 0.005, 3).dx)


def test_measured_map_height_moves_with_its_nosings():
    course = load_course("stairs_human")
    nos = course.nosings()
    mm = measured_map(nos, course.height, 0.005, 11)
    order = np.argsort(nos[:, 0])
    for i in order:
        x_map = nos[i, 0] + mm.dx[i]
        # the riser now lies at the mapped x: the height changes across it, not elsewhere
        below, above = mm.height(x_map - 1e-4), mm.height(x_map + 1e-4)
        assert abs(above - below) > 0.1
        # the tread the nosing carries is raised by its dz (a landing between two flights
        # carries the first of its two nosings')
        same = mm.dz[np.abs(nos[:, 1] - nos[i, 1]) < 1e-9]
        offsets = np.array([below - nos[i, 1], above - nos[i, 1]])
        assert np.min(np.abs(offsets[:, None] - same[None, :])) < 1e-9


def test_hop_wires_the_measured_map_into_controller_and_observation():
    run = hop("default", seed=6, map_error=0.005, max_time=0.5)
    mm = measured_map(run.course.nosings(), run.course.height, 0.005, 6)
    xs = np.linspace(2.0, 10.0, 400)
    assert np.array_equal(run.driver.height(xs), mm.height(xs))
    assert run.summary["map_error"] == 0.005
    blind = hop("default", seed=6, map_error=0.005, blind=True, max_time=0.5)
    assert blind.driver is blind.controller  # blind stays blind: no map to perturb
    # The plans know the map's stated sd: a foothold's distance to a nosing is off by
    # that and by the foothold's own sd, so both widen the margin the plans prefer.
    planner = run.controller.planner
    assert planner.map_sd == 0.005
    assert planner.edge_sd() == pytest.approx(math.hypot(planner.foothold_sd, 0.005))
    exact = hop("default", seed=6, max_time=0.5).controller.planner
    assert exact.map_sd == 0.0 and exact.edge_sd() == exact.foothold_sd
    assert planner.preferred_margin() > exact.preferred_margin()


def test_human_stairs_with_a_surveyed_map_keep_the_piston_off_the_top_nosing():
    """Human stairs, estimator, 5 mm map error, seed 18: with plans that took the map as
    exact the lower piston touched the top nosing (x = 4.96 m) at 13.2 s; the plans now
    prefer footholds the map's sd further off the nosings, and the run completes."""
    run = hop("stairs_human", seed=18, estimator=True, map_error=0.005)
    assert run.summary["status"] == "completed", run.summary["message"]


def test_the_lookahead_takes_a_thrust_limited_climb_onto_the_top_landing_over_a_stall(
    monkeypatch,
):
    """Human stairs, estimator, 5 mm map error, seed 7: at the apex over the second-top
    nosing (x = 4.67 m) the best foothold's next apex lies at the top nosing, from where
    the climb onto the top landing needs more than the thrust's comfortable share; the
    lookahead read that as a dead end, took a foothold that stalls (next apex 0.14 m/s),
    and two hops later the shank met the top nosing. Re-chosen with the hop after planned
    as plan() would plan it (all the thrust has), it takes the climb and completes."""
    from controllers.stairs.stairs_search import StairsSearch

    second_pass = []
    lookahead = StairsSearch._lookahead

    def spy(self, x, scored, context, thrust_all):
        out = lookahead(self, x, scored, context, thrust_all)
        if thrust_all:
            second_pass.append(x)
        return out

    monkeypatch.setattr(StairsSearch, "_lookahead", spy)
    run = hop("stairs_human", seed=7, estimator=True, map_error=0.005)
    assert run.summary["status"] == "completed", run.summary["message"]
    assert any(4.6 < x < 4.7 for x in second_pass), second_pass


@pytest.mark.parametrize("flag, value", [("--map-error", "-0.01"), ("--map-error", "0.2")])
def test_cli_rejects_a_bad_map_error(capsys, flag, value):
    from leg_sim.cli import main

    try:
        status = main(["hop", flag, value])
    except SystemExit as exc:
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2 and "--map-error" in err


def test_cli_hop_runs_with_the_estimator_and_a_map_error(capsys):
    import json

    from leg_sim.cli import main

    status = main(["hop", "--course", "default", "--estimator", "--map-error", "0.005",
                   "--max-time", "2", "--json"])  # fmt: skip
    s = json.loads(capsys.readouterr().out)
    assert status in (0, 1)  # 2 s is not the whole course: a timeout, not a bad input
    assert s["estimator"] is True and s["map_error"] == 0.005 and s["hops"] >= 3


def test_default_sensing_has_no_imu_fields_and_the_true_body_state():
    run = hop("flat", seed=1, max_time=0.3, wrap=lambda d, p: _Recorder(d))
    o = run.driver.seen
    assert o.accel is None and o.gyro is None
    assert np.isfinite(o.body_pos).all() and np.isfinite(o.body_vel).all()


class _Recorder:
    """Runs ``inner`` and keeps the last observation it was given."""

    phase = ""

    def __init__(self, inner):
        self.inner = inner
        self.seen = None

    def reset(self, o):
        self.seen = o
        self.inner.reset(o)

    def act(self, o):
        self.seen = o
        return self.inner.act(o)


def test_the_compiled_filter_steps_are_the_filters_matrix_equations():
    """The kernels against F P F^T + Q and the Joseph-form update written out in NumPy."""
    from controllers.hopper import estimator_kernels as kernels

    rng = np.random.default_rng(0)
    a = rng.standard_normal((8, 8))
    cov0 = a @ a.T + 8 * np.eye(8)
    state0 = rng.standard_normal(8)
    dt, ax, az, qa, qb, step = 0.005, 0.3, -9.5, 0.0025, 1e-10, 0.0005
    state, cov = state0.copy(), cov0.copy()
    kernels.predict(state, cov, dt, ax, az, qa, qb, step)
    h = 0.5 * dt * (dt + step)
    f = np.eye(8)
    g = np.zeros((8, 2))
    for i in (0, 1):
        f[i, i + 2], f[i, i + 4], f[i + 2, i + 4] = dt, -h, -dt
        g[i, i], g[i + 2, i] = h, dt
    q = qa * g @ g.T
    q[4, 4] = q[5, 5] = qb
    np.testing.assert_allclose(cov, f @ cov0 @ f.T + q, rtol=1e-12, atol=1e-14)
    u = np.array([ax, az])
    want = f @ state0 + g @ u
    np.testing.assert_allclose(state, want, rtol=1e-12, atol=1e-14)

    hm = np.zeros((4, 8))
    hm[0, 0], hm[0, 6], hm[1, 1], hm[1, 7], hm[2, 2], hm[3, 3] = 1, -1, 1, -1, 1, 1
    r = np.diag([1e-6, 1e-6, 4e-4, 4e-4])
    y = rng.standard_normal(4)
    state, cov = state0.copy(), cov0.copy()
    kernels.measure(state, cov, y, hm, r)
    k = cov0 @ hm.T @ np.linalg.inv(hm @ cov0 @ hm.T + r)
    i_kh = np.eye(8) - k @ hm
    np.testing.assert_allclose(state, state0 + k @ (y - hm @ state0), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cov, i_kh @ cov0 @ i_kh.T + k @ r @ k.T, rtol=1e-9, atol=1e-12)


def test_the_prediction_integrates_as_the_simulated_plant_does():
    """A ballistic flight stepped by semi-implicit Euler (MuJoCo's: each step's position
    advances with the step's end velocity) at 0.5 ms, read by the filter every 10 steps
    through the period-mean specific force (the IMU's): the prediction at the plant's
    step follows the plant's positions to round-off; the midpoint rule (step 0, a
    continuous plant) falls behind by g step / 2 per second of flight."""
    from controllers.hopper import estimator_kernels as kernels

    h, k, g = 0.0005, 10, 9.81
    dt = h * k
    for step, want_drift in ((h, 0.0), (0.0, 0.5 * g * h)):
        z, vz = 1.0, 1.5
        state, cov = np.array([0.0, z, 0.0, vz, 0, 0, 0, 0], dtype=float), np.eye(8)
        for _ in range(120):  # 0.6 s of flight
            for _ in range(k):
                vz -= g * h
                z += vz * h
            kernels.predict(state, cov, dt, 0.0, -g, 0.0, 0.0, step)
            assert abs(state[3] - vz) < 1e-12  # the velocity is exact either way
        drift = (state[1] - z) / 0.6  # the position's error per second (m/s)
        assert abs(drift - want_drift) < 1e-9, (step, drift)


def test_the_compiled_stance_measurement_is_the_encoders_kinematics_and_measures_update():
    """stance_measure forms (x - fx, z - fz, vx, vz) from the encoders' foot vector and
    the foot's roll as the Python arithmetic does (the same bits; the kinematics themselves
    are checked by the estimator tracking the true state), and its written-out update
    (Cholesky gain, Joseph form) is measure's with the general H and R within round-off."""
    from types import SimpleNamespace

    from controllers.hopper import estimator_kernels as kernels
    from controllers.hopper.estimator import HipEstimator
    from leg_sim.physics import build_scene, leg_params

    leg = leg_params(build_scene("flat"))
    est = HipEstimator(leg)
    rng = np.random.default_rng(3)
    a = rng.standard_normal((8, 8))
    cov0, state0 = a @ a.T + 8 * np.eye(8), rng.standard_normal(8)
    hm = np.zeros((4, 8))
    hm[0, 0], hm[0, 6], hm[1, 1], hm[1, 7], hm[2, 2], hm[3, 3] = 1, -1, 1, -1, 1, 1
    rm = np.diag([1e-6, 1e-6, 4e-4, 4e-4])
    for k in range(30):
        if k % 3 == 2:  # a covariance with exact zeros, as the filter's reset gives
            cov0 = np.diag(rng.uniform(1e-6, 1.0, 8))
            cov0[6, 0] = cov0[0, 6] = -0.5 * cov0[0, 0]  # a foot pinned to the hip
        elif k % 3 == 1:
            a = rng.standard_normal((8, 8))
            cov0 = a @ a.T + 8 * np.eye(8)
        o = SimpleNamespace(
            joint_pos=np.array([0.3, 0.01, 0.2, 0.005]) + 0.1 * rng.standard_normal(4),
            joint_vel=rng.standard_normal(4),
        )
        psi0 = float(rng.standard_normal())
        fx, fz, fvx, fvz = est.foot_vector(o)
        hip, _, knee, _ = o.joint_pos.tolist()
        dhip, _, dknee, _ = o.joint_vel.tolist()
        r = leg.foot_radius
        y = np.array([r * (knee - hip - psi0) - fx, -fz, r * (dknee - dhip) - fvx, -fvz])
        want_s, want_c = state0.copy(), cov0.copy()
        kernels.measure(want_s, want_c, y, hm, rm)
        got_s, got_c, got_y = state0.copy(), cov0.copy(), np.zeros(4)
        lengths = np.array([leg.upper_length, leg.lower_length, leg.foot_radius])
        kernels.stance_measure(got_s, got_c, o.joint_pos, o.joint_vel, lengths, psi0, got_y, rm)
        assert got_y.tolist() == y.tolist()
        scale = np.abs(want_c).max()
        np.testing.assert_allclose(got_c, want_c, rtol=0.0, atol=1e-12 * scale)
        np.testing.assert_allclose(got_s, want_s, rtol=1e-12, atol=1e-12 * np.abs(want_s).max())


def test_the_fused_filter_step_is_predict_then_the_stance_measurement_bit_for_bit():
    """filter_step (one compiled call a control period) against predict and
    stance_measure called in turn, in flight and in stance, with and without a period."""
    from controllers.hopper import estimator_kernels as kernels

    rng = np.random.default_rng(5)
    lengths = np.array([0.5, 0.52, 0.03])
    rm = np.diag([2.25e-6, 2.25e-6, 4e-4, 4e-4])
    for k in range(24):
        a = rng.standard_normal((8, 8))
        cov0, state0 = a @ a.T + 8 * np.eye(8), rng.standard_normal(8)
        q, dq = 0.1 * rng.standard_normal(4), rng.standard_normal(4)
        dt = 0.0 if k % 4 == 3 else 0.005
        ax, az, psi0 = (float(v) for v in rng.standard_normal(3))
        stance = bool(k % 2)
        want_s, want_c, want_y = state0.copy(), cov0.copy(), np.zeros(4)
        if dt > 0.0:
            kernels.predict(want_s, want_c, dt, ax, az, 0.0025, 1e-8 * dt, 5e-4)
        if stance:
            kernels.stance_measure(want_s, want_c, q, dq, lengths, psi0, want_y, rm)
        got_s, got_c, got_y = state0.copy(), cov0.copy(), np.zeros(4)
        kernels.filter_step(
            got_s, got_c, dt, ax, az, 0.0025, 1e-8 * dt, 5e-4, stance, q, dq, lengths, psi0,
            got_y, rm,
        )  # fmt: skip
        assert got_s.tobytes() == want_s.tobytes() and got_c.tobytes() == want_c.tobytes()
        assert got_y.tobytes() == want_y.tobytes()


def test_the_compiled_centre_of_mass_is_its_python_arithmetic_bit_for_bit():
    """LegKinematics.com's kernel against its own Python source (``py_func``: the
    arithmetic it replaced, libm's sin and cos included) on random leg states."""
    from controllers.hopper.kinematics import LegKinematics
    from controllers.hopper.kinematics_kernels import com_state
    from leg_sim.physics import build_scene, leg_params

    design = LegKinematics(leg_params(build_scene("flat"))).design
    rng = np.random.default_rng(8)
    for _ in range(2000):
        q = np.array([1.5, 0.02, 1.5, 0.02]) * rng.uniform(-1.0, 1.0, 4)
        dq, body, vel = rng.normal(size=4) * 3.0, rng.normal(size=2), rng.normal(size=2)
        got = com_state(q, dq, body, vel, design)
        want = com_state.py_func(q, dq, body, vel, design)
        assert np.array(got).tobytes() == np.array(want).tobytes()


def test_the_imu_kernels_are_the_filter_steps_of_the_readings_python_arithmetic():
    """imu_predict and imu_step (the IMU's reading passed as its array) against predict
    and filter_step called with the inputs the estimator formed in Python (``az - g``,
    the bias walk's ``qb dt``), bit for bit, with and without a period; and against their
    ``py_func``."""
    from controllers.hopper import estimator_kernels as kernels

    rng = np.random.default_rng(6)
    lengths = np.array([0.5, 0.52, 0.03])
    rm = np.diag([2.25e-6, 2.25e-6, 4e-4, 4e-4])
    g, qb_rate, step = 9.81, 1e-8, 5e-4
    for k in range(24):
        a = rng.standard_normal((8, 8))
        cov0, state0 = a @ a.T + 8 * np.eye(8), rng.standard_normal(8)
        q, dq = 0.1 * rng.standard_normal(4), rng.standard_normal(4)
        dt = 0.0 if k % 4 == 3 else float(rng.uniform(0.001, 0.006))
        accel = rng.standard_normal(2) * 3.0 + np.array([0.0, g])
        ax, az = accel.tolist()
        psi0 = float(rng.standard_normal())
        want_s, want_c = state0.copy(), cov0.copy()
        if dt > 0.0:
            kernels.predict(want_s, want_c, dt, ax, az - g, 0.0025, qb_rate * dt, step)
        for f in (kernels.imu_predict, kernels.imu_predict.py_func):
            got_s, got_c = state0.copy(), cov0.copy()
            f(got_s, got_c, dt, accel, g, 0.0025, qb_rate, step)
            assert got_s.tobytes() == want_s.tobytes() and got_c.tobytes() == want_c.tobytes()
        want_s, want_c, want_y = state0.copy(), cov0.copy(), np.zeros(4)
        kernels.filter_step(
            want_s, want_c, dt, ax, az - g, 0.0025, qb_rate * dt, step, True, q, dq, lengths,
            psi0, want_y, rm,
        )  # fmt: skip
        for f in (kernels.imu_step, kernels.imu_step.py_func):
            got_s, got_c, got_y = state0.copy(), cov0.copy(), np.zeros(4)
            f(got_s, got_c, dt, accel, g, 0.0025, qb_rate, step, q, dq, lengths, psi0, got_y, rm)
            assert got_s.tobytes() == want_s.tobytes() and got_c.tobytes() == want_c.tobytes()
            assert got_y.tobytes() == want_y.tobytes()
