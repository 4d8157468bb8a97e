"""Rollout interface types: the controller protocol, joint commands, rollout settings,
events and results (see :mod:`leg_sim.sim` for the loop; the leg's observation is
:class:`leg_sim.leg_robot.Observation`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import mujoco
import numpy as np

from leg_sim.leg_robot import ACTUATORS, LEG_JOINTS, Observation  # noqa: F401  (re-exported)
from leg_sim.sensing import ADIS16448_17BIT, SENSING_MODES, SensorModel
from leg_sim.validation import InputError, check_int, check_positive, check_real

STATUSES = ("completed", "fell", "diverged", "timeout", "hit_riser")

#: MuJoCo warnings that end a rollout as "diverged".
DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


class Controller(Protocol):
    """What :func:`rollout` needs from a controller."""

    def reset(self, observation: Observation) -> None: ...

    def act(self, observation: Observation) -> JointCommand | Mapping[str, float] | np.ndarray:
        """The drive command for this control period (see :mod:`leg_sim.sim`)."""
        ...


class JointCommand:
    """Set-points for the joint drives, in the robot's drive order (the leg's:
    :data:`ACTUATORS`; ``JointCommand(n)`` for a robot with ``n`` drives).

    Per actuator: ``force`` feed-forward in the actuator's control units (N m for hip and
    knee, N on the thrust screw's nut, positive extending the leg), ``target`` the servo
    set-point in joint coordinates (rad, m), ``velocity`` its rate set-point (rad/s,
    m/s), ``kp`` (N m/rad or N/m) and ``kd`` (N m s/rad or N s/m) the servo gains in
    joint coordinates (0 and 0: a pure force/torque): the drive applies
    ``force + kp (target - q) + kd (velocity - dq/dt)`` within its limits. Mutate the
    arrays in place (they are the rows of ``block``, which the drives read) and call
    :meth:`changed` (it bumps ``revision``) whenever a value changes.
    """

    __slots__ = ("force", "target", "velocity", "kp", "kd", "revision", "block")

    def __init__(self, n: int = len(ACTUATORS)):
        #: The five arrays as the rows of one (5, n) array (force, target, velocity, kp,
        #: kd), for a compiled controller stage to write in one argument.
        self.block = np.zeros((5, n))
        self.force, self.target, self.velocity, self.kp, self.kd = self.block
        self.revision = 0

    def changed(self) -> None:
        self.revision += 1


@dataclass(frozen=True)
class RolloutConfig:
    """Rollout settings.

    ``max_time`` (s) of simulated time; ``control_substeps`` physics steps per
    controller call (the controller runs at 1/(timestep*substeps) Hz, 200 Hz by
    default; the joint servos run at every physics step);
    ``log_every`` controller calls per log row (40 Hz rows by default);
    ``interrupt_force`` (N): foot force at which a contact interrupt calls the
    controller early (0 disables the interrupt); ``seed`` for sensor noise;
    ``noise_angle`` (rad), ``noise_length`` (m), ``noise_rate`` (rad/s or m/s),
    ``noise_force`` (N): standard deviations of the sensor noise; ``noise_body_length``
    (m) and ``noise_body_rate`` (m/s): those of the truth-plus-noise body state (torso
    position and velocity; None: ``noise_length`` / ``noise_rate``, as for the encoders);
    ``fall_height`` (m): the hip below this height above the ground ends the run
    as "fell"; ``riser_normal``: the foot touching a face whose normal has
    |n_x| above this is a riser/nosing hit; ``touch_threshold`` (N) for the
    touchdown/liftoff events, which need the new contact state to persist
    ``debounce`` (s) (a foot bouncing at liftoff is one liftoff); ``end_x`` (m)
    overrides the course end; ``sensing``: ``"truth_noise"`` (the observation's body
    state is the simulator's plus the white noise above) or ``"imu"`` (no body state:
    the torso IMU and the joint encoders with ``sensor_model``'s noise, bias and
    quantisation, :mod:`leg_sim.sensing`).
    """

    max_time: float = 30.0
    control_substeps: int = 10
    log_every: int = 5
    seed: int = 0
    noise_angle: float = 0.0
    noise_length: float = 0.0
    noise_rate: float = 0.0
    noise_force: float = 0.0
    noise_body_length: float | None = None
    noise_body_rate: float | None = None
    fall_height: float = 0.5
    riser_normal: float = 0.8
    touch_threshold: float = 1.0
    debounce: float = 0.004
    end_x: float | None = None
    interrupt_force: float = 20.0
    sensing: str = "truth_noise"
    sensor_model: SensorModel = ADIS16448_17BIT

    def __post_init__(self):
        if self.sensing not in SENSING_MODES:
            raise InputError(
                f"sensing must be one of {', '.join(SENSING_MODES)}; got {self.sensing!r}."
            )
        check_real("max_time", self.max_time, lo=0.0, hi=1e5, lo_open=True)
        check_int("control_substeps", self.control_substeps, lo=1, hi=1000)
        check_int("log_every", self.log_every, lo=1, hi=1_000_000)
        check_int("seed", self.seed, lo=0, hi=2**63 - 1)
        for f in ("noise_angle", "noise_length", "noise_rate", "noise_force"):
            check_real(f, getattr(self, f), lo=0.0, hi=1e3)
        for f in ("noise_body_length", "noise_body_rate"):
            if getattr(self, f) is not None:
                check_real(f, getattr(self, f), lo=0.0, hi=1e3)
        check_positive("fall_height", self.fall_height)
        check_real("riser_normal", self.riser_normal, lo=0.0, hi=1.0, lo_open=True)
        check_real("touch_threshold", self.touch_threshold, lo=0.0, hi=1e5)
        check_real("debounce", self.debounce, lo=0.0, hi=1.0)
        check_real("interrupt_force", self.interrupt_force, lo=0.0, hi=1e5)
        if self.end_x is not None:
            check_real("end_x", self.end_x)

    def white_noise(self) -> dict[str, float]:
        """Per-sample white-noise sd of each sensor class: angles (rad), lengths (m),
        rates (rad/s, m/s), forces (N); the body state's position (m) and velocity (m/s)."""
        body_length, body_rate = self.noise_body_length, self.noise_body_rate
        return {
            "angle": self.noise_angle,
            "length": self.noise_length,
            "rate": self.noise_rate,
            "force": self.noise_force,
            "body_length": self.noise_length if body_length is None else body_length,
            "body_rate": self.noise_rate if body_rate is None else body_rate,
        }


@dataclass(frozen=True)
class Event:
    """A detected event: ``kind``, ``time`` (s), the robot body's ``x``/``z`` (m), foot x
    (m: the event's foot, or the robot's first foot for events of the body), ``vx``/``vz``
    of the body (m/s), and ``foot``: the foot's name for touchdown/liftoff, else ''."""

    kind: str
    time: float
    x: float
    z: float
    foot_x: float
    vx: float
    vz: float
    foot: str = ""


@dataclass
class RolloutResult:
    """How a rollout ended and what it measured.

    ``status`` in :data:`STATUSES`; ``end_time`` (s) and ``end_x`` (m, torso) where it
    ended; ``message`` says why; ``events`` every :class:`Event` in order;
    ``wall_time`` (s) and ``cpu_time`` (s, this process) of the loop; ``steps`` physics
    steps taken; ``log_path`` the CSV if any; ``drives`` what each drive spent
    (:mod:`leg_sim.drive_energy`); ``robot_mass`` (kg) and ``gravity`` (m/s^2), for the
    cost of transport.
    """

    status: str
    end_time: float
    end_x: float
    start_x: float
    message: str
    events: list[Event] = field(default_factory=list)
    wall_time: float = 0.0
    cpu_time: float = 0.0
    steps: int = 0
    timestep: float = 0.0
    log_path: Path | None = None
    drives: dict = field(default_factory=dict)
    robot_mass: float = 0.0
    gravity: float = 0.0

    @property
    def distance(self) -> float:
        return self.end_x - self.start_x

    @property
    def real_time_factor(self) -> float:
        return self.end_time / self.wall_time if self.wall_time > 0 else math.inf

    def of_kind(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]

    @property
    def hops(self) -> int:
        return len(self.of_kind("liftoff"))
