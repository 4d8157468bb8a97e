"""What `leg-sim hop --json` reports the drives spent: present, within the motors'
ratings, and equal to the integral of the power the log's own columns give."""

from __future__ import annotations

import contextlib
import csv
import io
import json

import mujoco
import numpy as np
import pytest

from leg_sim.cli import main
from leg_sim.commands.hop import hop
from leg_sim.drive_model import motor_drive
from leg_sim.physics import LEG_XML


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 6 s hop on flat ground logged at every control call (the meter's rate), and the
    JSON `leg-sim hop` prints for it."""
    log = tmp_path_factory.mktemp("energy") / "flat.csv"
    hop_run = hop("flat", max_time=6.0, log_path=log, config_overrides={"log_every": 1})
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        main(["hop", "--course", "flat", "--max-time", "6", "--json"])
    printed = json.loads(out.getvalue())
    assert printed["drives"] == hop_run.summary["drives"]  # the log rate changes nothing
    with open(log, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(v) for v in r[:-2]] for r in rows[1:]])
    return printed, {name: data[:, i] for i, name in enumerate(header[:-2])}


def test_drives_and_cost_of_transport_are_reported(run):
    summary, _ = run
    assert set(summary["drives"]) == {"hip", "knee", "thrust"}
    for name, d in summary["drives"].items():
        for key in ("peak_torque", "peak_speed", "peak_power_w", "energy_j", "rated_peak_torque"):
            assert np.isfinite(d[key]), (name, key)
        assert d["peak_torque"] <= d["rated_peak_torque"] * (1 + 1e-9)  # the limit holds
        assert d["energy_j"] >= d["mechanical_work_j"] - 1e-9 or d["model"] != "dcmotor"
    for name in ("hip", "knee", "thrust"):
        d = summary["drives"][name]
        assert d["model"] == "dcmotor" and d["copper_loss_j"] > 0.0
        assert d["peak_speed"] < d["rated_no_load_speed"]
    weight_distance = 80.4 * 9.81 * summary["distance"]  # the leg's 80.4 kg
    total = sum(d["energy_j"] for d in summary["drives"].values())
    assert summary["cost_of_transport"] == pytest.approx(total / weight_distance, rel=1e-3)
    assert 0.0 < summary["mechanical_cost_of_transport"] < summary["cost_of_transport"]


def test_energy_is_the_integral_of_the_logged_power(run):
    summary, col = run
    m = mujoco.MjModel.from_xml_path(str(LEG_XML))
    t = col["time_s"]
    for name, force, speed in (
        ("hip", "hip_torque_n_m", "hip_vel_rad_s"),
        ("knee", "knee_torque_n_m", "knee_vel_rad_s"),
        ("thrust", "thrust_force_n", "thrust_screw_vel_m_s"),
    ):
        drive = motor_drive(m, m.actuator(name).id)
        rotor_torque = col[force] / drive.gear
        rotor_speed = col[speed] * drive.gear
        p = drive.electrical_power(rotor_torque, rotor_speed)
        drawn = np.trapezoid(np.maximum(p, 0.0), t)
        assert summary["drives"][name]["energy_j"] == pytest.approx(drawn, rel=2e-3)
        work = np.trapezoid(np.maximum(col[force] * col[speed], 0.0), t)
        assert summary["drives"][name]["mechanical_work_j"] == pytest.approx(work, rel=2e-3)


def test_the_meter_buffer_grows_and_its_kernel_copies_as_python_does(monkeypatch):
    """A meter whose sample buffer starts at 8 rows (so it doubles many times) reports
    what the default one does over the same states, and the compiled row copy writes
    what its Python source writes, bit for bit."""
    from leg_sim import drive_energy
    from leg_sim.physics import build_scene
    from leg_sim.rollout_kernels import meter_sample

    physics = build_scene("flat")
    spec = physics.rollout_spec()
    m, d = spec.model, spec.data
    meters = [drive_energy.make_meter(spec)]
    monkeypatch.setattr(drive_energy, "_ROWS", 8)
    meters.append(drive_energy.make_meter(spec))
    rng = np.random.default_rng(2)
    for _ in range(100):
        d.ctrl[:] = rng.uniform(-1.0, 1.0, m.nu)
        mujoco.mj_step(m, d, 5)
        for meter in meters:
            meter.sample(float(d.time))
    assert meters[0].report() == meters[1].report()
    ids, dofs = np.array([2, 0]), np.array([1, 3])
    rows = [np.zeros((2, 5)), np.zeros((2, 5))]
    for fn, buf in zip((meter_sample, meter_sample.py_func), rows, strict=True):
        fn(buf, 1, 0.25, d.actuator_force, ids, d.qvel, dofs)
    assert rows[0].tobytes() == rows[1].tobytes()
    assert rows[0][1].tolist() == [0.25, *d.actuator_force[ids], *d.qvel[dofs]]
