"""What the drives spent: peak torque, speed and power per drive, and the energy drawn
from the bus (electrical, copper loss included) and done on the joints (mechanical), as
legged-robotics papers report them (cost of transport).

:func:`make_meter` samples the drives once per control period (the rollout loop's rate)
and integrates by the trapezoid rule at the end (the drive forces of the last physics step with the
joint speeds after it: the pairs the log's rows hold). A dcmotor's electrical power is
its copper loss ``R i^2`` plus its mechanical power (:meth:`leg_sim.drive_model.MotorDrive.
electrical_power`); an ideal force source (a drive without a motor model) has no losses,
so its electrical power is its mechanical power. ``energy_j`` counts only power drawn
(no credit for regenerated power: most robots' drives dump it in a brake resistor);
``energy_net_j`` is the signed integral (a bus that takes regenerated power back).

Units: N m or N, rad/s or m/s, W, J.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from leg_sim.drive_model import is_dcmotor, motor_drive
from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_kernels import meter_sample

#: Rows of the drive meter's first sample buffer (control calls; it doubles when full).
_ROWS = 4096


class Meter(NamedTuple):
    """``sample(t)`` after each control period (``t`` s); ``report()`` the totals."""

    sample: Callable[[float], None]
    report: Callable[[], dict]


def make_meter(spec: RobotSpec) -> Meter:
    """The drive meter of ``spec``'s drives (module doc)."""
    m, d = spec.model, spec.data
    ids = np.array(spec.drives.ids)
    gear = np.array(spec.drives.gears)
    motors = [motor_drive(m, int(a)) if is_dcmotor(m, int(a)) else None for a in ids]
    k = np.array([mo.torque_constant if mo else 1.0 for mo in motors])
    r = np.array([mo.resistance if mo else 0.0 for mo in motors])
    # actuator force -> joint force, actuator velocity -> joint speed
    to_joint_force = np.array([g if mo else abs(g) for g, mo in zip(gear, motors, strict=True)])
    to_joint_speed = np.array(
        [1.0 / g if mo else np.sign(g) for g, mo in zip(gear, motors, strict=True)]
    )
    # the joint each drive moves: its rotor (or control) speed is gear x that joint's
    # qvel, read as the log reads it (MuJoCo's actuator_velocity is a step older)
    dofs = np.array([m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in ids])
    force, qvel = d.actuator_force, d.qvel
    # One preallocated row per sample (time, forces, speeds), doubled when full: a compiled
    # copy costs less than two ``take`` arrays and three list appends a control call.
    nd = ids.size
    buf = np.empty((_ROWS, 1 + 2 * nd))
    rows = _ROWS
    n = 0

    def sample(t: float) -> None:
        nonlocal buf, rows, n
        if n == rows:
            buf = np.concatenate((buf, np.empty_like(buf)))
            rows = buf.shape[0]
        meter_sample(buf, n, t, force, ids, qvel, dofs)
        n += 1

    def totals() -> dict[str, np.ndarray]:
        if n == 0:
            zero = np.zeros(nd)
            return {k: zero for k in ("force", "speed", "power", "drawn", "net", "mech", "cu")}
        t = buf[:n, 0].copy()
        f_act = buf[:n, 1 : 1 + nd].copy()  # rotor N m for a motor, control units for a source
        v_act = buf[:n, 1 + nd :].copy() * gear  # rotor rad/s, or gear x joint speed
        p_mech = f_act * v_act  # the same power in any units
        p_cu = r * (f_act / k) ** 2
        p_el = p_cu + p_mech

        def integral(p: np.ndarray) -> np.ndarray:
            return np.trapezoid(p, t, axis=0) if t.size > 1 else np.zeros(nd)

        return {
            "force": np.abs(f_act * to_joint_force).max(axis=0),
            "speed": np.abs(v_act * to_joint_speed).max(axis=0),
            "power": np.abs(p_mech).max(axis=0),
            "drawn": integral(np.maximum(p_el, 0.0)),
            "net": integral(p_el),
            "mech": integral(np.maximum(p_mech, 0.0)),
            "cu": integral(p_cu),
        }

    def report() -> dict:
        return _report(spec, motors, totals())

    return Meter(sample, report)


def _report(spec: RobotSpec, motors: list, tot: dict[str, np.ndarray]) -> dict:
    """Per drive name, what it spent (``tot``: the meter's totals) beside its ratings."""
    m = spec.model
    ids, gear = spec.drives.ids, spec.drives.gears
    out = {}
    for i, name in enumerate(spec.drives.names):
        mo = motors[i]
        row = {
            "peak_torque": float(tot["force"][i]),
            "peak_speed": float(tot["speed"][i]),
            "peak_power_w": float(tot["power"][i]),
            "energy_j": float(tot["drawn"][i]),
            "energy_net_j": float(tot["net"][i]),
            "copper_loss_j": float(tot["cu"][i]),
            "mechanical_work_j": float(tot["mech"][i]),
            "model": "dcmotor" if mo else "ideal force source",
        }
        if mo is not None:
            row.update(
                rated_peak_torque=mo.peak_force,
                rated_no_load_speed=mo.no_load_speed,
                rated_peak_power_w=mo.peak_power,
                rated_current_a=mo.current_limit,
            )
        else:
            lo, hi = m.actuator_ctrlrange[m.actuator_ctrladr[ids[i]]]
            row.update(rated_peak_torque=float(min(-lo, hi) * abs(gear[i])))
        out[name] = row
    return out


def cost_of_transport(drives: dict, mass: float, gravity: float, distance: float) -> dict:
    """``cost_of_transport``: electrical energy drawn / (m g distance);
    ``mechanical_cost_of_transport``: positive joint work / (m g distance). None where the
    robot went nowhere. ``mass`` kg, ``gravity`` m/s^2, ``distance`` m."""
    weight_distance = mass * gravity * distance
    if not distance > 0.0:
        return {"cost_of_transport": None, "mechanical_cost_of_transport": None}
    electrical = sum(v["energy_j"] for v in drives.values())
    mechanical = sum(v["mechanical_work_j"] for v in drives.values())
    return {
        "cost_of_transport": electrical / weight_distance,
        "mechanical_cost_of_transport": mechanical / weight_distance,
    }
