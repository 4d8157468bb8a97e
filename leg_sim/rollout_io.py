"""The rollout loop's stages that talk to the robot: sense, actuate, log.

Each ``make_*`` builds one stage for a :class:`leg_sim.robot_spec.RobotSpec` as a closure
over the arrays it touches (bound methods, Python floats, views into ``sensordata``), so
a call costs a microsecond or two; :func:`leg_sim.sim.rollout` calls them in order once
per control period.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np

from leg_sim.drive_model import KD, KP, is_dcmotor, plain_force_controls
from leg_sim.log import LogWriter
from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_kernels import APPLIED_COLUMNS, apply_servo_block
from leg_sim.rollout_types import JointCommand, RolloutConfig
from leg_sim.sensing import NOISE_BLOCK, make_imu_sense
from leg_sim.sensing_kernel import gather_noisy
from leg_sim.validation import InputError


def make_sense(
    spec: RobotSpec, cfg: RolloutConfig, terrain: Callable[[Any], Any] | None
) -> Callable[[float], Any]:
    """``sense(t)``: at simulated time ``t`` (s), gather the observation's sensor entries
    (plus noise drawn from ``default_rng(cfg.seed)`` in blocks of :data:`NOISE_BLOCK`),
    refresh its time and scalar fields and return it (one object, refreshed in place).
    With ``cfg.sensing == "imu"`` the robot's IMU observation instead
    (:func:`leg_sim.sensing.make_imu_sense`)."""
    d = spec.data
    if cfg.sensing == "imu":
        if spec.imu_observation is None:
            raise InputError("sensing 'imu' needs a robot model with a torso IMU.")
        rate = 1.0 / (spec.model.opt.timestep * cfg.control_substeps)
        gravity = spec.model.opt.gravity[[0, 2]]  # the IMU's x and z axes: the world's
        return make_imu_sense(spec.imu_observation, d.sensordata, cfg, gravity, rate, terrain)
    layout = spec.observation
    adr = np.array(layout.addresses, dtype=np.intp)
    gather = np.zeros(adr.size)
    obs = layout.build(gather, terrain)
    scalars = layout.scalars
    take = d.sensordata.take  # the bound method: np.take adds a Python-level dispatch
    by_class = cfg.white_noise()
    noise_sd = np.array([by_class[c] for c in layout.noise])
    # One scalar (a one-foot robot's force) is set without the loop over the pairs.
    single = scalars[0] if len(scalars) == 1 else None
    if not noise_sd.any():

        def sense_exact(t: float) -> Any:
            obs.time = t
            take(adr, out=gather)
            for name, i in scalars:
                setattr(obs, name, gather[i])
            return obs

        return sense_exact
    rng = np.random.default_rng(cfg.seed)
    sensordata = d.sensordata
    rows: list[np.ndarray] = []  # the rows of a block of noise, as views
    row = NOISE_BLOCK

    def sense_noisy(t: float) -> Any:
        nonlocal rows, row
        obs.time = t
        if row >= NOISE_BLOCK:
            rows = list(rng.standard_normal((NOISE_BLOCK, noise_sd.size)) * noise_sd)
            row = 0
        gather_noisy(sensordata, adr, gather, rows[row])  # take, then add the noise row
        row += 1
        if single is not None:
            f = gather[single[1]]
            setattr(obs, single[0], f if f > 0.0 else 0.0)
        else:
            for name, i in scalars:
                f = gather[i]
                setattr(obs, name, f if f > 0.0 else 0.0)
        return obs

    return sense_noisy


class Drives(NamedTuple):
    """The actuate stage: ``actuate(command)`` applies what ``act`` returned,
    ``motor_mode()`` makes the drives plain torque/force motors, ``restore()`` puts back
    the model's own drive gains (the rollout changes them for servo commands)."""

    actuate: Callable[[Any], None]
    motor_mode: Callable[[], None]
    restore: Callable[[], None]


def _servo_writers(m, d, act_list, gear, motor, adr):
    """(``motor_mode()``, ``apply_command(c)``, ``forget()``) over the drives ``act_list``
    (gears, whether each is a dcmotor, its first control's address): see
    :func:`make_drives`; ``forget()`` after the gains were changed behind their back."""
    gainprm, biasprm, ctrl = m.actuator_gainprm, m.actuator_biasprm, d.ctrl
    # What each drive was last set to: a command usually changes one drive (the screw's
    # profile moves every control call, the hip and knee hold), so the rest are skipped.
    applied = np.zeros((len(act_list), APPLIED_COLUMNS))
    drives = np.array([(a, j, int(mo)) for a, j, mo in zip(act_list, adr, motor, strict=True)],
                      dtype=np.intp).reshape(-1, 3)  # fmt: skip
    gears = np.array(gear, dtype=float)

    def forget() -> None:
        applied[:, APPLIED_COLUMNS - 1] = 0.0

    def motor_mode() -> None:
        forget()
        for a, mo in zip(act_list, motor, strict=True):
            if mo:
                gainprm[a, KP] = 0.0
                gainprm[a, KD] = 0.0
            else:
                gainprm[a, 0] = 1.0
                biasprm[a, 0:3] = 0.0
        ctrl[:] = 0.0

    def apply_command(c: JointCommand) -> None:
        apply_servo_block(c.block, applied, drives, gears, gainprm, biasprm, ctrl)

    return motor_mode, apply_command, forget


def make_drives(spec: RobotSpec) -> Drives:
    """The drives of ``spec``: a :class:`JointCommand` becomes each drive's servo,
    ``force + kp (target - q) + kd (velocity - qdot)`` in joint units, only when its ``revision``
    changed: a dcmotor's on-board controller gains and set-points
    (:mod:`leg_sim.drive_model`), a force source's affine gain and bias. A mapping
    name -> value or an array sets plain forces (servo gains zero): joint N m for a
    dcmotor, control units for a force source."""
    m, d = spec.model, spec.data
    act_list = list(spec.drives.ids)
    act_ids = np.array(act_list)
    names = spec.drives.names
    index = {n: i for i, n in enumerate(names)}
    gear = list(spec.drives.gears)
    motor = [is_dcmotor(m, a) for a in act_list]
    adr = [int(m.actuator_ctrladr[a]) for a in act_list]
    force_adr, force_div = plain_force_controls(m, act_list)
    gainprm, biasprm = m.actuator_gainprm, m.actuator_biasprm
    saved_gain = gainprm[act_ids].copy()
    saved_bias = biasprm[act_ids].copy()
    ctrl = d.ctrl
    last_rev = None
    motor_mode, apply_command, forget = _servo_writers(m, d, act_list, gear, motor, adr)

    def actuate(u: Any) -> None:
        nonlocal last_rev
        if type(u) is JointCommand:
            if u.revision != last_rev:
                apply_command(u)
                last_rev = u.revision
            return
        if last_rev is not None:
            motor_mode()
            last_rev = None
        if isinstance(u, Mapping):
            ctrl[force_adr] = 0.0
            for key, v in u.items():
                try:
                    i = index[key]
                except KeyError:
                    raise InputError(
                        f"controller returned unknown actuator {key!r}; "
                        f"allowed: {', '.join(names)}."
                    ) from None
                ctrl[force_adr[i]] = v / force_div[i]
        else:
            ctrl[force_adr] = np.asarray(u, dtype=float) / force_div

    def restore() -> None:
        gainprm[act_ids] = saved_gain
        biasprm[act_ids] = saved_bias
        forget()

    return Drives(actuate, motor_mode, restore)


class Logger(NamedTuple):
    """The log stage: ``row(phase)`` writes one row (time, qpos, qvel, drive forces, phase,
    the events since the last row) and keeps (time, qpos) when frames are recorded;
    ``diverged(time, phase)`` writes the last row of a diverged run (NaN state);
    ``frames()`` returns the recorded (times, qpos rows); ``frame_state()`` per recorded
    frame (phase, the first foot's touch force in N, the body's x velocity in m/s from
    qvel), for overlays on a video."""

    row: Callable[[str], None]
    diverged: Callable[[float, str], None]
    frames: Callable[[], tuple[np.ndarray, np.ndarray]]
    frame_state: Callable[[], list[tuple[str, float, float]]]


def make_logger(
    spec: RobotSpec, writer: LogWriter | None, record_qpos: bool, pending: list[str]
) -> Logger:
    """The log stage over ``writer`` (None: no file); ``pending`` holds the labels of the
    events detected since the last row (cleared by every row)."""
    m, d = spec.model, spec.data
    row = np.zeros(len(spec.log_columns))
    nq, nv = m.nq, m.nv
    qpos, qvel = d.qpos, d.qvel
    act_list = list(spec.drives.ids)
    act_ids = np.array(act_list)
    act_force = d.actuator_force
    # actuator force -> the logged drive force (a dcmotor's rotor torque x its gear)
    scale = plain_force_controls(m, act_list)[1]
    nf = 1 + nq + nv
    frames_t: list[float] = []
    frames_q: list[np.ndarray] = []
    frames_state: list[tuple[str, float, float]] = []
    sd, touch_adr, vx_dof = d.sensordata, spec.feet[0].touch_adr, spec.root_x_dof

    def log_row(phase: str) -> None:
        if writer is not None:  # the row is the file's (frames keep their own copies)
            row[0] = d.time
            row[1 : 1 + nq] = qpos
            row[1 + nq : 1 + nq + nv] = qvel
            np.multiply(act_force[act_ids], scale, out=row[nf:])
            writer.write(row, phase, ";".join(pending))
        if record_qpos:
            frames_t.append(float(d.time))
            frames_q.append(qpos.copy())
            frames_state.append((phase, float(sd[touch_adr]), float(qvel[vx_dof])))
        pending.clear()

    def forget(phase: str) -> None:  # no file, no frames: only drop the labels
        pending.clear()

    def log_diverged(t: float, phase: str) -> None:
        pending.append("diverged")
        row[0] = t
        row[1:] = np.nan
        if writer is not None:
            writer.write(row, phase, ";".join(pending))

    def frames() -> tuple[np.ndarray, np.ndarray]:
        return np.array(frames_t), np.array(frames_q)

    keep = writer is not None or record_qpos
    return Logger(log_row if keep else forget, log_diverged, frames, lambda: frames_state)
