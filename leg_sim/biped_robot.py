"""The biped in a compiled scene: its ids (:class:`BipedIndex`), what its controller sees
(:class:`BipedObservation`), its rollout spec and a Physics with a few named accessors.

Names are the leg's with a side prefix (``left_hip``, ``right_foot_touch``; see
:mod:`leg_sim.biped_model`); every id is resolved once here through
:mod:`leg_sim.model_ids` (the scene's ``biped/`` namespace is found without being named).
The observation (``sensing="truth_noise"``): both legs' joint encoders (angles and rates
of :data:`leg_sim.leg_robot.LEG_JOINTS`), both feet's touch forces, and the torso's x, z,
vx, vz, pitch and pitch rate from the simulator plus the rollout's white noise. With
``sensing="imu"`` the observation is the onboard sensors' instead (encoders, foot forces,
the torso IMU in the torso's frame, :func:`biped_imu_spec`): the body state then comes
from the estimator of ``controllers/walker/estimator.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from leg_sim.biped_model import PITCH_JOINT, SIDES, TORSO
from leg_sim.drive_model import MotorDrive, is_dcmotor, motor_drive
from leg_sim.leg_robot import ACTUATORS, LEG_JOINTS
from leg_sim.log import log_columns
from leg_sim.model_ids import find_id, sensor_span
from leg_sim.robot_spec import DriveSpec, FootSpec, ObservationSpec, RobotSpec

_ROBOT = "the biped"
#: Drive names in command order: per side (left first) the leg's drives.
DRIVES = tuple(f"{side}_{a}" for side in SIDES for a in ACTUATORS)
#: The torso IMU's sensors (the leg file's): accelerometer, gyro, the site's velocity.
IMU_SENSORS = ("imu_accel", "imu_gyro", "imu_vel")
#: Root joints of the torso.
ROOT_JOINTS = ("root_x", "root_z", PITCH_JOINT)


@dataclass(frozen=True)
class BipedIndex:
    """Ids and addresses of the biped in one compiled model (:meth:`of`).

    ``sensor``: name -> sensordata address; ``qpos``/``dof``: joint name -> address;
    ``body``: ``torso`` and ``<side>_foot`` -> id; ``sole``: side -> the foot's sole geom
    id; ``robot_geom``: per geom, whether it is the biped's.
    """

    sensor: dict[str, int]
    qpos: dict[str, int]
    dof: dict[str, int]
    body: dict[str, int]
    sole: dict[str, int]
    robot_geom: np.ndarray

    @classmethod
    def of(cls, m: mujoco.MjModel) -> BipedIndex:
        """Resolve every name of the biped in ``m``; InputError names what is missing."""
        joints = list(ROOT_JOINTS) + [f"{s}_{j}" for s in SIDES for j in LEG_JOINTS]
        sensors = [f"{j}_{k}" for j in joints for k in ("pos", "vel")]
        sensors += [f"{s}_thrust_screw_{k}" for s in SIDES for k in ("pos", "vel")]
        sensors += [f"{s}_foot_touch" for s in SIDES] + ["torso_pos", "torso_vel"]
        sensors += list(IMU_SENSORS)
        jid = {j: find_id(m, mujoco.mjtObj.mjOBJ_JOINT, j, _ROBOT) for j in joints}
        bodies = [TORSO] + [f"{s}_foot" for s in SIDES]
        body = {b: find_id(m, mujoco.mjtObj.mjOBJ_BODY, b, _ROBOT) for b in bodies}
        root = int(m.body_rootid[body[TORSO]])
        return cls(
            sensor={n: sensor_span(m, n, _ROBOT)[0] for n in sensors},
            qpos={j: int(m.jnt_qposadr[i]) for j, i in jid.items()},
            dof={j: int(m.jnt_dofadr[i]) for j, i in jid.items()},
            body=body,
            sole={s: find_id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_foot", _ROBOT) for s in SIDES},
            robot_geom=m.body_rootid[m.geom_bodyid] == root,
        )


@dataclass
class BipedObservation:
    """One reading of the biped (rad, rad/s, m, m/s, N, s).

    ``joint_pos``/``joint_vel``: shape (2, 4), row 0 the left leg, columns in
    :data:`LEG_JOINTS` order; ``body_pos``/``body_vel``: torso (hip) x, z and vx, vz;
    ``pitch``/``pitch_rate``: torso pitch (+ = leaning forward) and its rate, shape (1,);
    ``forces``: (left, right) foot touch forces (also ``left_force``/``right_force``);
    ``terrain``: ``h(x)`` (m) or None. With ``sensing="imu"`` (:func:`biped_imu_spec`)
    ``body_pos``, ``body_vel`` and ``pitch_state`` are NaN and ``accel`` (the torso IMU's
    specific force along the torso's x, z, m/s^2, +g up at rest), ``gyro`` (its pitch
    rate, rad/s, shape (1,)) and ``screws`` (per side the thrust screw's travel m and rate
    m/s, shape (2, 2)) are the readings; otherwise they are None.
    """

    time: float
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    body_pos: np.ndarray
    body_vel: np.ndarray
    pitch_state: np.ndarray
    terrain: Callable[[Any], Any] | None
    left_force: float = 0.0
    right_force: float = 0.0
    accel: np.ndarray | None = None
    gyro: np.ndarray | None = None
    screws: np.ndarray | None = None

    @property
    def pitch(self) -> float:
        return self.pitch_state.item(0)  # a Python float, as float(...) of the entry

    @property
    def pitch_rate(self) -> float:
        return self.pitch_state.item(1)

    def force(self, side: int) -> float:
        """Foot force (N) of leg ``side`` (0 left, 1 right)."""
        return self.left_force if side == 0 else self.right_force


def _observation(gather: np.ndarray, terrain: Callable[[Any], Any] | None) -> BipedObservation:
    """Views into the gather of :func:`biped_spec_of`: legs' pos 0-7, vel 8-15, torso x, z,
    vx, vz 16-19, pitch and rate 20-21, touch 22-23."""
    return BipedObservation(
        time=0.0,
        joint_pos=gather[0:8].reshape(2, 4),
        joint_vel=gather[8:16].reshape(2, 4),
        body_pos=gather[16:18],
        body_vel=gather[18:20],
        pitch_state=gather[20:22],
        terrain=terrain,
    )


def _imu_observation(gather: np.ndarray, terrain: Callable[[Any], Any] | None) -> BipedObservation:
    """Views into the gather of :func:`biped_imu_spec`: legs' pos 0-7, vel 8-15, accel x, z
    16-17, gyro 18, touch 19-20, screws (left travel, rate, right travel, rate) 23-26; the
    IMU site's velocity 21-22 and the true pitch 27 are the sensing stage's, not shown."""
    return BipedObservation(
        time=0.0,
        joint_pos=gather[0:8].reshape(2, 4),
        joint_vel=gather[8:16].reshape(2, 4),
        body_pos=np.full(2, np.nan),
        body_vel=np.full(2, np.nan),
        pitch_state=np.full(2, np.nan),
        terrain=terrain,
        accel=gather[16:18],
        gyro=gather[18:19],
        screws=gather[23:27].reshape(2, 2),
    )


def biped_imu_spec(index: BipedIndex) -> ObservationSpec:
    """The biped's observation with ``sensing="imu"``: both legs' encoders and rates, the
    torso IMU (accelerometer x, z in the torso's frame, gyro pitch axis), both foot forces
    and both screws' encoders; no torso position, velocity or pitch. The sensing stage
    also gathers the IMU site's world velocity and the true pitch to make the
    accelerometer's torso-frame period mean (:func:`leg_sim.sensing.make_imu_sense`)."""
    s = index.sensor
    legs = [f"{side}_{j}" for side in SIDES for j in LEG_JOINTS]
    noise_of = {"hip": "angle", "knee": "angle"}
    leg_noise = tuple(noise_of.get(j, "length") for _ in SIDES for j in LEG_JOINTS)
    acc, gyro, vel = (s[n] for n in IMU_SENSORS)
    screws = tuple(s[f"{side}_thrust_screw_{k}"] for side in SIDES for k in ("pos", "vel"))
    return ObservationSpec(
        addresses=tuple(s[f"{j}_pos"] for j in legs)
        + tuple(s[f"{j}_vel"] for j in legs)
        + (acc, acc + 2, gyro + 1)
        + tuple(s[f"{side}_foot_touch"] for side in SIDES)
        + (vel, vel + 2) + screws + (s["root_pitch_pos"],),
        noise=leg_noise + ("rate",) * 8 + ("accel", "accel", "gyro", "force", "force")
        + ("velocity", "velocity") + ("length", "rate") * 2 + ("pitch",),
        scalars=(("left_force", 19), ("right_force", 20)),
        build=_imu_observation,
    )  # fmt: skip


def biped_spec_of(index: BipedIndex, m: mujoco.MjModel, d: mujoco.MjData) -> RobotSpec:
    """The biped's :class:`RobotSpec`: the observation above, two feet, six drives."""
    s = index.sensor
    legs = [f"{side}_{j}" for side in SIDES for j in LEG_JOINTS]
    pos, vel = s["torso_pos"], s["torso_vel"]
    noise_of = {"hip": "angle", "knee": "angle"}
    leg_noise = tuple(noise_of.get(j, "length") for _ in SIDES for j in LEG_JOINTS)
    observation = ObservationSpec(
        addresses=tuple(s[f"{j}_pos"] for j in legs)
        + tuple(s[f"{j}_vel"] for j in legs)
        + (pos, pos + 2, vel, vel + 2, s["root_pitch_pos"], s["root_pitch_vel"])
        + tuple(s[f"{side}_foot_touch"] for side in SIDES),
        noise=leg_noise + ("rate",) * 8 + ("body_length",) * 2 + ("body_rate",) * 2
        + ("angle", "rate", "force", "force"),
        scalars=(("left_force", 22), ("right_force", 23)),
        build=_observation,
    )  # fmt: skip
    feet = tuple(
        FootSpec(side, s[f"{side}_foot_touch"], index.body[f"{side}_foot"],
                 float(m.geom_size[index.sole[side], 0]))
        for side in SIDES
    )  # fmt: skip
    ids = tuple(find_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a, _ROBOT) for a in DRIVES)
    soles = set(index.sole.values())
    return RobotSpec(
        model=m,
        data=d,
        observation=observation,
        feet=feet,
        drives=DriveSpec(ids, DRIVES, tuple(float(m.actuator_gear[i, 0]) for i in ids)),
        body=index.body[TORSO],
        body_vx_adr=vel,
        body_vz_adr=vel + 2,
        root_x_qpos=index.qpos["root_x"],
        root_x_dof=index.dof["root_x"],
        robot_geom=tuple(index.robot_geom.tolist()),
        foot_geom=tuple(g in soles for g in range(m.ngeom)),
        log_columns=tuple(log_columns(m, DRIVES)),
        body_name="torso",
        imu_observation=biped_imu_spec(index),
    )


@dataclass(frozen=True)
class BipedGeometry:
    """What a biped controller may know of its own build (from the compiled model):
    ``thigh``/``shank`` (m): hip to knee, knee to sole at rest; ``rest_length`` (m) their
    sum; ``upper_stiffness`` (N/m) the upper spring's (the thrust shifts its rest length by
    force / it); ``lower_stiffness`` (N/m) the lower spring's (its compression times it is
    the leg's axial force); ``series_stiffness`` (N/m) a leg's, hip to foot; ``mass`` (kg)
    the whole biped's; ``gravity`` (m/s^2); ``hip_rotor_inertia``/``knee_rotor_inertia``
    (kg m^2) the drive's rotor inertia reflected to the joint (0 for a drive without a
    motor model)."""

    thigh: float
    shank: float
    rest_length: float
    upper_stiffness: float
    series_stiffness: float
    mass: float
    gravity: float
    lower_stiffness: float = math.inf
    hip_rotor_inertia: float = 0.0
    knee_rotor_inertia: float = 0.0

    @classmethod
    def of(cls, m: mujoco.MjModel) -> BipedGeometry:
        """Read from ``m`` (the left leg stands for both: they are one definition)."""
        body = {b: find_id(m, mujoco.mjtObj.mjOBJ_BODY, f"left_{b}", _ROBOT)
                for b in ("knee", "foot")}  # fmt: skip
        thigh = float(np.linalg.norm(m.body_pos[body["knee"]]))
        sole = find_id(m, mujoco.mjtObj.mjOBJ_GEOM, "left_foot", _ROBOT)
        shank = float(np.linalg.norm(m.body_pos[body["foot"]])) + float(m.geom_size[sole, 0])
        k1, k2 = (float(m.jnt_stiffness[find_id(m, mujoco.mjtObj.mjOBJ_JOINT, f"left_{j}")])
                  for j in ("upper_spring", "lower_spring"))  # fmt: skip
        for t in range(m.ntendon):  # an upper spring over the knee's slide and a screw's nut
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, t) or ""
            if name.endswith("left_upper_spring_k1"):
                k1 = float(m.tendon_stiffness[t])
        drives = {j: _motor_of(m, f"left_{j}") for j in ("hip", "knee")}
        return cls(
            thigh=thigh,
            shank=shank,
            rest_length=thigh + shank,
            upper_stiffness=k1,
            series_stiffness=k1 * k2 / (k1 + k2),
            mass=float(m.body_mass.sum()),
            gravity=float(-m.opt.gravity[2]),
            lower_stiffness=k2,
            hip_rotor_inertia=drives["hip"].reflected_inertia if drives["hip"] else 0.0,
            knee_rotor_inertia=drives["knee"].reflected_inertia if drives["knee"] else 0.0,
        )


def _motor_of(m: mujoco.MjModel, actuator: str) -> MotorDrive | None:
    """The dcmotor named ``actuator`` in ``m`` (None when that drive is no motor model)."""
    a = find_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator, _ROBOT)
    return motor_drive(m, a) if is_dcmotor(m, a) else None
