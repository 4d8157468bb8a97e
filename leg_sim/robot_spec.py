"""What a robot tells the rollout loop about itself (:class:`RobotSpec`).

:func:`leg_sim.sim.rollout` runs one loop for any robot in MuJoCo; everything that is
particular to a robot comes from its Physics class as a :class:`RobotSpec` (the jointed
leg's is built by :func:`leg_sim.leg_robot.leg_spec`, returned by
``LegPhysics.rollout_spec()``):

* which ``sensordata`` entries form the observation, with what noise, and the
  observation object whose arrays are views into that gather (:class:`ObservationSpec`);
* the feet: each foot's touch sensor gives its own touchdown/liftoff stream (events
  tagged with the foot's name), its body and sole radius feed the contact interrupt
  (:class:`FootSpec`);
* which geoms belong to the robot and which of them are feet (any other robot geom
  touching the terrain is a ``hit_riser``);
* the drives (actuator ids in command order, names for mapping commands, gears);
* the body whose position ends the run (course end, fall) and stamps events, and the
  log's column names.

All ids and addresses are resolved once by the robot's index (:mod:`leg_sim.model_ids`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

#: Noise classes of observation entries; each maps to ``RolloutConfig.noise_<class>``.
#: ``accel``/``gyro`` (IMU readings) take the rollout's ``sensor_model`` instead;
#: ``velocity`` entries are not shown: the IMU's sensing stage differentiates them;
#: ``pitch`` (the true torso pitch, no noise) is not shown either: the stage turns a
#: pitching torso's accelerometer into the torso's frame with it. ``body_length`` /
#: ``body_rate``: the truth-plus-noise body state (torso position / velocity), apart from
#: the joint encoders' ``length``/``rate`` so that a state-estimate error can be studied
#: without degrading the encoders (``RolloutConfig.noise_body_length``/``_rate``).
NOISE_CLASSES = (
    "angle", "length", "rate", "force", "accel", "gyro", "velocity", "pitch",
    "body_length", "body_rate",
)  # fmt: skip


@dataclass(frozen=True)
class ObservationSpec:
    """The sensor readings a controller sees.

    ``addresses``: ``sensordata`` indices gathered into one float array per control call;
    ``noise``: per entry its class in :data:`NOISE_CLASSES` (the standard deviation is the
    rollout's ``noise_<class>``); ``scalars``: (attribute, gather index) pairs copied as
    Python floats onto the observation after every gather, clamped at 0 when noise is on
    (they are forces, >= 0); ``build(gather, terrain)``: the observation object (it must
    have a ``time`` attribute), its arrays views into ``gather`` so they refresh in place.
    """

    addresses: tuple[int, ...]
    noise: tuple[str, ...]
    scalars: tuple[tuple[str, int], ...]
    build: Callable[[np.ndarray, Callable[[Any], Any] | None], Any]

    def __post_init__(self) -> None:
        if len(self.noise) != len(self.addresses):
            raise ValueError("ObservationSpec.noise needs one class per address.")
        bad = sorted(set(self.noise) - set(NOISE_CLASSES))
        if bad:
            raise ValueError(f"ObservationSpec.noise classes must be in {NOISE_CLASSES}: {bad}")


@dataclass(frozen=True)
class FootSpec:
    """One foot: ``name`` tags its touchdown/liftoff events; ``touch_adr`` is the
    ``sensordata`` index of its touch sensor (normal force, N); ``body`` the body id whose
    frame origin is the foot centre; ``radius`` (m) the sole's distance below it."""

    name: str
    touch_adr: int
    body: int
    radius: float


@dataclass(frozen=True)
class DriveSpec:
    """The drives a command sets: actuator ``ids`` in command order, their ``names`` (the
    keys a mapping command may use) and ``gears`` (joint units per control unit)."""

    ids: tuple[int, ...]
    names: tuple[str, ...]
    gears: tuple[float, ...]


@dataclass(frozen=True)
class RobotSpec:
    """A robot in a compiled scene, as the rollout loop needs it (see module doc).

    ``body``: the body id whose origin is "the robot's position" (events' x/z, the fall
    and course-end checks); ``body_vx_adr``/``body_vz_adr``: ``sensordata`` indices of its
    horizontal/vertical velocity (m/s); ``root_x_qpos``/``root_x_dof``: the qpos/qvel
    index of its x;
    ``robot_geom``/``foot_geom``: per geom id, whether it is the robot's / a foot's;
    ``log_columns``: the log's numeric columns, ``time`` then one per qpos, qvel and drive;
    ``body_name``: what the body is called in messages ("the hip dropped below ...");
    ``imu_observation``: the observation with ``RolloutConfig(sensing="imu")`` (onboard
    sensors only, :mod:`leg_sim.sensing`), None when the robot has no IMU.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    observation: ObservationSpec
    feet: tuple[FootSpec, ...]
    drives: DriveSpec
    body: int
    body_vx_adr: int
    body_vz_adr: int
    root_x_qpos: int
    root_x_dof: int
    robot_geom: tuple[bool, ...]
    foot_geom: tuple[bool, ...]
    log_columns: tuple[str, ...]
    body_name: str = "body"
    imu_observation: ObservationSpec | None = None

    def __post_init__(self) -> None:
        m = self.model
        if not self.feet:
            raise ValueError("RobotSpec.feet needs at least one foot.")
        if len(self.log_columns) != 1 + m.nq + m.nv + len(self.drives.ids):
            raise ValueError("RobotSpec.log_columns must name time, every qpos, qvel, drive.")
        if len(self.robot_geom) != m.ngeom or len(self.foot_geom) != m.ngeom:
            raise ValueError("RobotSpec.robot_geom/foot_geom need one flag per geom.")

    @property
    def nonfoot_collides(self) -> bool:
        """Whether any robot geom other than a foot can touch anything at all."""
        m = self.model
        collides = (m.geom_contype | m.geom_conaffinity) > 0
        robot, foot = np.array(self.robot_geom), np.array(self.foot_geom)
        return bool((robot & ~foot & collides).any())
