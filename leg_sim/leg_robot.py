"""The jointed leg's names, the ids they resolve to in a compiled scene, and its rollout spec.

:class:`LegIndex` is the one resolver of the leg's sensors, joints, actuators, bodies and
geoms (through :mod:`leg_sim.model_ids`); ``LegPhysics`` (its accessors),
:func:`leg_sim.leg_params.leg_params` and :func:`leg_spec` (what the rollout loop needs,
a :class:`leg_sim.robot_spec.RobotSpec`) all read it. :class:`Observation` is what the
leg's controllers see.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from leg_sim.log import log_columns
from leg_sim.model_ids import find_id, sensor_span
from leg_sim.robot_spec import DriveSpec, FootSpec, ObservationSpec, RobotSpec
from leg_sim.validation import InputError

#: Joint names in qpos order.
JOINTS = ("root_x", "root_z", "hip", "upper_spring", "knee", "lower_spring", "thrust_screw")
#: Leg joints a controller senses, in observation order.
LEG_JOINTS = ("hip", "upper_spring", "knee", "lower_spring")
#: Actuator names in ctrl (and command) order.
ACTUATORS = ("hip", "knee", "thrust")
#: The slides of the two series springs, upper first (the upper spring's stiffness is
#: the tendon :data:`UPPER_SPRING_TENDON`, the lower's its joint's).
SPRINGS = ("upper_spring", "lower_spring")
#: The upper spring k1: a tendon over the knee's slider and the thrust screw's nut.
UPPER_SPRING_TENDON = "upper_spring_k1"
#: Bodies of the leg, hip first.
BODIES = ("torso", "thigh", "knee", "shank", "foot", "screw_nut")
#: Sensors the leg must have: each joint's ``_pos``/``_vel``, the foot's touch sensor and
#: the torso's frame position/velocity.
SENSORS = tuple(f"{j}_{s}" for j in JOINTS for s in ("pos", "vel")) + (
    "foot_touch",
    "torso_pos",
    "torso_vel",
)

#: The torso IMU's sensors (optional: a model without them has no ``sensing="imu"``).
IMU_SENSORS = ("imu_accel", "imu_gyro", "imu_vel")

_ROBOT = "the jointed leg"


@dataclass(frozen=True)
class LegIndex:
    """Ids and addresses of the leg in one compiled model (resolve with :meth:`of`).

    ``sensor``: name -> (sensordata address, dimension) for :data:`SENSORS` and those of
    :data:`IMU_SENSORS` the model has;
    ``joint``/``qpos``/``dof``: joint name -> joint id, qpos address, dof address;
    ``actuator``: name -> id; ``body``: name -> id for :data:`BODIES`; ``foot_geom``: the
    geom named ``foot`` (the sole); ``hip_site``: the ``hip`` site; ``robot_geom``/
    ``foot_geoms``: per geom id, whether it belongs to the robot (the torso's tree) / is
    the sole (the foot body's piston is no foot: its touching the terrain is a hit).
    """

    sensor: dict[str, tuple[int, int]]
    joint: dict[str, int]
    qpos: dict[str, int]
    dof: dict[str, int]
    actuator: dict[str, int]
    body: dict[str, int]
    foot_geom: int
    hip_site: int
    robot_geom: np.ndarray
    foot_geoms: np.ndarray

    @classmethod
    def of(cls, m: mujoco.MjModel) -> LegIndex:
        """Resolve every name of the leg in ``m``; InputError names what is missing."""
        sensor = {}
        for name in SENSORS:
            try:
                sensor[name] = sensor_span(m, name)
            except InputError:
                pass
        missing = [n for n in SENSORS if n not in sensor]
        for name in IMU_SENSORS:
            try:
                sensor[name] = sensor_span(m, name)
            except InputError:
                pass
        if missing:
            raise InputError(f"the model lacks the leg sensors {', '.join(missing)}.")
        joint = {j: find_id(m, mujoco.mjtObj.mjOBJ_JOINT, j, _ROBOT) for j in JOINTS}
        body = {b: find_id(m, mujoco.mjtObj.mjOBJ_BODY, b, _ROBOT) for b in BODIES}
        root = int(m.body_rootid[body["torso"]])
        foot_geom = find_id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot", _ROBOT)
        return cls(
            sensor=sensor,
            joint=joint,
            qpos={j: int(m.jnt_qposadr[i]) for j, i in joint.items()},
            dof={j: int(m.jnt_dofadr[i]) for j, i in joint.items()},
            actuator={a: find_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a, _ROBOT) for a in ACTUATORS},
            body=body,
            foot_geom=foot_geom,
            hip_site=find_id(m, mujoco.mjtObj.mjOBJ_SITE, "hip", _ROBOT),
            robot_geom=m.body_rootid[m.geom_bodyid] == root,
            foot_geoms=np.arange(m.ngeom) == foot_geom,
        )

    def sensor_adr(self, name: str) -> int:
        """The ``sensordata`` address of the sensor ``name``."""
        return self.sensor[name][0]


@dataclass
class Observation:
    """One sensor reading of the leg. Units: rad, rad/s, m, m/s, N, s.

    ``joint_pos``/``joint_vel`` are in :data:`LEG_JOINTS` order; ``body_pos`` and
    ``body_vel`` are the torso (hip) x and z (NaN with ``sensing="imu"``: no body state
    is sensed then); ``terrain`` is ``h(x)`` (m) or None; ``accel`` (m/s^2: the torso
    IMU's specific force, x and z, +g up at rest) and ``gyro`` (rad/s: its pitch rate
    about y) are None unless the rollout senses with ``sensing="imu"``; ``screw`` (m,
    m/s) the thrust screw's encoder: its nut's travel and rate (+ toward the knee), None
    for a robot without one.
    """

    time: float
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    foot_force: float
    body_pos: np.ndarray
    body_vel: np.ndarray
    terrain: Callable[[Any], Any] | None
    accel: np.ndarray | None = None
    gyro: np.ndarray | None = None
    screw: np.ndarray | None = None

    @property
    def hip(self) -> float:
        return float(self.joint_pos[0])

    @property
    def upper_spring(self) -> float:
        return float(self.joint_pos[1])

    @property
    def knee(self) -> float:
        return float(self.joint_pos[2])

    @property
    def lower_spring(self) -> float:
        return float(self.joint_pos[3])

    @property
    def hip_rate(self) -> float:
        return float(self.joint_vel[0])

    @property
    def knee_rate(self) -> float:
        return float(self.joint_vel[2])


def leg_observation(gather: np.ndarray, terrain: Callable[[Any], Any] | None) -> Observation:
    """The leg's :class:`Observation` over the gather of :func:`leg_spec` (joint pos 0-3,
    joint vel 4-7, torso x, z, vx, vz 8-11, touch 12, screw travel and rate 13-14), its
    arrays views into ``gather``."""
    return Observation(
        time=0.0,
        joint_pos=gather[0:4],
        joint_vel=gather[4:8],
        foot_force=0.0,
        body_pos=gather[8:10],
        body_vel=gather[10:12],
        terrain=terrain,
        screw=gather[13:15],
    )


def leg_imu_observation(gather: np.ndarray, terrain: Callable[[Any], Any] | None) -> Observation:
    """The leg's :class:`Observation` with ``sensing="imu"`` over the gather of
    :func:`imu_observation_spec` (joint pos 0-3, joint vel 4-7, accel x, z 8-9, gyro y 10,
    touch 11; the IMU site's velocity x, z 12-13 is the sensing stage's, not shown; screw
    travel and rate 14-15): no body state (NaN), the IMU readings instead."""
    return Observation(
        time=0.0,
        joint_pos=gather[0:4],
        joint_vel=gather[4:8],
        foot_force=0.0,
        body_pos=np.full(2, np.nan),
        body_vel=np.full(2, np.nan),
        terrain=terrain,
        accel=gather[8:10],
        gyro=gather[10:11],
        screw=gather[14:16],
    )


def _screw_encoder(index: LegIndex) -> tuple[int, int]:
    """The ``sensordata`` addresses of the thrust screw's encoder (travel, rate)."""
    return index.sensor_adr("thrust_screw_pos"), index.sensor_adr("thrust_screw_vel")


def imu_observation_spec(index: LegIndex) -> ObservationSpec | None:
    """The leg's observation with ``sensing="imu"`` (encoders, rates, IMU, touch), or None
    when the model has no torso IMU."""
    if any(n not in index.sensor for n in IMU_SENSORS):
        return None
    acc, gyro = index.sensor_adr("imu_accel"), index.sensor_adr("imu_gyro")
    vel = index.sensor_adr("imu_vel")
    return ObservationSpec(
        addresses=tuple(index.sensor_adr(f"{j}_pos") for j in LEG_JOINTS)
        + tuple(index.sensor_adr(f"{j}_vel") for j in LEG_JOINTS)
        + (acc, acc + 2, gyro + 1, index.sensor_adr("foot_touch"), vel, vel + 2)
        + _screw_encoder(index),
        noise=("angle", "length", "angle", "length")
        + ("rate",) * 4
        + ("accel", "accel", "gyro", "force", "velocity", "velocity", "length", "rate"),
        scalars=(("foot_force", 11),),
        build=leg_imu_observation,
    )


def leg_spec(index: LegIndex, m: mujoco.MjModel, d: mujoco.MjData) -> RobotSpec:
    """The leg's :class:`RobotSpec`: observation of the four leg joints' angles and rates,
    the torso's x/z position and velocity, the foot force and the thrust screw's encoder;
    one foot; three drives."""
    pos, vel = index.sensor_adr("torso_pos"), index.sensor_adr("torso_vel")
    touch = index.sensor_adr("foot_touch")
    observation = ObservationSpec(
        addresses=tuple(index.sensor_adr(f"{j}_pos") for j in LEG_JOINTS)
        + tuple(index.sensor_adr(f"{j}_vel") for j in LEG_JOINTS)
        + (pos, pos + 2, vel, vel + 2, touch)
        + _screw_encoder(index),
        noise=("angle", "length", "angle", "length")
        + ("rate",) * 4
        + ("body_length",) * 2
        + ("body_rate",) * 2
        + ("force", "length", "rate"),
        scalars=(("foot_force", 12),),
        build=leg_observation,
    )
    colliding = (m.geom_contype | m.geom_conaffinity) > 0
    sole = np.nonzero(index.foot_geoms & colliding)[0]
    foot = FootSpec(
        name="foot",
        touch_adr=touch,
        body=index.body["foot"],
        radius=float(m.geom_size[sole[0], 0]) if sole.size else 0.0,
    )
    ids = tuple(index.actuator[a] for a in ACTUATORS)
    drives = DriveSpec(
        ids=ids, names=ACTUATORS, gears=tuple(float(m.actuator_gear[i, 0]) for i in ids)
    )
    return RobotSpec(
        model=m,
        data=d,
        observation=observation,
        feet=(foot,),
        drives=drives,
        body=index.body["torso"],
        body_vx_adr=vel,
        body_vz_adr=vel + 2,
        root_x_qpos=index.qpos["root_x"],
        root_x_dof=index.dof["root_x"],
        robot_geom=tuple(index.robot_geom.tolist()),
        foot_geom=tuple(index.foot_geoms.tolist()),
        log_columns=tuple(log_columns(m, ACTUATORS)),
        body_name="hip",
        imu_observation=imu_observation_spec(index),
    )
