"""The jointed leg's physical parameters (:class:`LegParams`), read from the compiled MJCF
by :func:`leg_params` (one place: the model file ``models/leg.xml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from leg_sim.drive_model import is_dcmotor, motor_drive
from leg_sim.leg_robot import SPRINGS, UPPER_SPRING_TENDON, LegIndex
from leg_sim.model_ids import find_id, raw_model
from leg_sim.validation import InputError, check_real


@dataclass(frozen=True)
class LegParams:
    """Physical parameters of the jointed leg, as compiled from the MJCF.

    Masses in kg, stiffness in N/m, damping in N s/m, lengths in m, torques in N m,
    forces in N, inertia in kg m^2, timestep in s.
    """

    m1: float  #: torso / hip mass
    m2: float  #: knee mass (carries the rotor)
    m3: float  #: foot mass
    segment_mass: float  #: thigh + shank + the screw's nut (nearly massless)
    k1: float  #: upper spring stiffness
    k2: float  #: lower spring stiffness
    c1: float  #: upper spring damping
    c2: float  #: lower spring damping
    upper_length: float  #: hip -> knee at rest
    lower_length: float  #: knee -> foot sole at rest (foot radius included)
    foot_radius: float
    spring_travel: float  #: maximum compression of each spring
    knee_armature: float  #: rotor inertia reflected to the knee
    knee_range: tuple[float, float]  #: knee limits (rad)
    hip_torque_limit: float  #: the hip motor's peak torque (its current limit)
    knee_torque_limit: float  #: the knee motor's peak torque
    #: the largest thrust the screw exerts on the knee: k1 times the nut's travel, or the
    #: screw motor's peak force if lower
    thrust_force_limit: float
    screw_travel: float  #: the thrust screw's nut travel each way from its base (m)
    screw_mass: float  #: the screw motor's rotor inertia reflected to the nut (kg)
    screw_speed: float  #: the screw's no-load nut speed at the supply voltage (m/s)
    screw_force: float  #: the screw motor's peak force on the nut (its current limit, N)
    gravity: float  #: magnitude of gravity, m/s^2
    timestep: float

    def __post_init__(self) -> None:
        for name in (
            "m1",
            "m2",
            "m3",
            "k1",
            "k2",
            "upper_length",
            "lower_length",
            "foot_radius",
            "spring_travel",
            "hip_torque_limit",
            "knee_torque_limit",
            "thrust_force_limit",
            "screw_travel",
            "screw_mass",
            "screw_speed",
            "screw_force",
            "gravity",
            "timestep",
        ):
            check_real(f"LegParams.{name}", getattr(self, name), lo=0.0, lo_open=True)
        for name in ("segment_mass", "c1", "c2", "knee_armature"):
            check_real(f"LegParams.{name}", getattr(self, name), lo=0.0)
        if self.foot_radius >= self.lower_length:
            raise InputError(
                f"LegParams.foot_radius must be < lower_length ({self.lower_length:g} m), "
                f"got {self.foot_radius:g}."
            )
        lo, hi = self.knee_range
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= 0.0 < hi):
            raise InputError(
                f"LegParams.knee_range must contain 0 (straight) and fold positively, "
                f"got ({lo:g}, {hi:g})."
            )

    @property
    def l0(self) -> float:
        """Rest length hip -> foot sole, knee straight, springs at rest (m)."""
        return self.upper_length + self.lower_length

    @property
    def rest_length(self) -> float:
        """Alias of :attr:`l0` (the template's name)."""
        return self.l0

    @property
    def series_stiffness(self) -> float:
        """k1 k2 / (k1 + k2): the straight leg's axial stiffness (N/m)."""
        return self.k1 * self.k2 / (self.k1 + self.k2)

    @property
    def total_mass(self) -> float:
        """Mass of the whole robot (kg)."""
        return self.m1 + self.m2 + self.m3 + self.segment_mass


def leg_params(physics_or_model) -> LegParams:
    """Read :class:`LegParams` from a compiled model (an ``mjcf.Physics`` or ``MjModel``)."""
    m = raw_model(physics_or_model)
    ix = getattr(physics_or_model, "leg_index", None)
    if ix is None:
        ix = LegIndex.of(m)
    body, jnt, act, foot_geom = ix.body, ix.joint, ix.actuator, ix.foot_geom

    def dof(j: str) -> int:
        return int(m.jnt_dofadr[jnt[j]])

    def limit(a: str) -> float:
        i = act[a]
        if is_dcmotor(m, i):
            return motor_drive(m, i).peak_force
        c = int(m.actuator_ctrladr[i])  # ctrlrange is per control, not per actuator
        lo, hi = m.actuator_ctrlrange[c]
        if not m.actuator_ctrllimited[c]:
            raise InputError(f"actuator {a!r} must be control-limited (ctrlrange) in the MJCF.")
        return float(min(-lo, hi) * abs(m.actuator_gear[i, 0]))

    spring = find_id(m, mujoco.mjtObj.mjOBJ_TENDON, UPPER_SPRING_TENDON, "the jointed leg")
    k1 = float(m.tendon_stiffness[spring])
    travel_lo, travel_hi = m.jnt_range[jnt["thrust_screw"]]
    # The screw pushes the knee with k1 times its nut's travel, at most its motor's peak.
    screw = motor_drive(m, act["thrust"])
    thrust_limit = min(k1 * float(min(-travel_lo, travel_hi)), screw.peak_force)
    r = float(m.geom_size[foot_geom, 0])
    travel = min(float(m.jnt_range[jnt[s], 1]) for s in SPRINGS)
    return LegParams(
        m1=float(m.body_mass[body["torso"]]),
        m2=float(m.body_mass[body["knee"]]),
        m3=float(m.body_mass[body["foot"]]),
        segment_mass=float(
            m.body_mass[body["thigh"]] + m.body_mass[body["shank"]] + m.body_mass[body["screw_nut"]]
        ),
        k1=k1,
        k2=float(m.jnt_stiffness[jnt["lower_spring"]]),
        c1=float(m.tendon_damping[spring]),
        c2=float(m.dof_damping[dof("lower_spring")]),
        upper_length=float(np.linalg.norm(m.body_pos[body["knee"]])),
        lower_length=float(np.linalg.norm(m.body_pos[body["foot"]])) + r,
        foot_radius=r,
        spring_travel=travel,
        knee_armature=float(m.dof_armature[dof("knee")])
        + float(m.actuator_armature[act["knee"]] * m.actuator_gear[act["knee"], 0] ** 2),
        knee_range=(float(m.jnt_range[jnt["knee"], 0]), float(m.jnt_range[jnt["knee"], 1])),
        hip_torque_limit=limit("hip"),
        knee_torque_limit=limit("knee"),
        thrust_force_limit=thrust_limit,
        screw_travel=float(min(-travel_lo, travel_hi)),
        screw_mass=screw.reflected_inertia,
        screw_speed=screw.no_load_speed,
        screw_force=screw.peak_force,
        gravity=float(np.linalg.norm(m.opt.gravity)),
        timestep=float(m.opt.timestep),
    )


def shank_radius(physics_or_model) -> float:
    """The widest radius (m) of the jointed leg's colliding capsules and cylinders between
    the knee and the sole (the shank and the lower piston; the sole's sphere excluded), from
    a compiled model (an ``mjcf.Physics`` or ``MjModel``): how close the straight leg's
    axis may pass a nosing. 0 when the leg has no such geom."""
    m = raw_model(physics_or_model)
    ix = getattr(physics_or_model, "leg_index", None)
    if ix is None:
        ix = LegIndex.of(m)
    bodies = (ix.body["shank"], ix.body["foot"])
    shapes = (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER))
    radii = [
        float(m.geom_size[g, 0])
        for g in range(m.ngeom)
        if int(m.geom_bodyid[g]) in bodies
        and g != ix.foot_geom
        and int(m.geom_type[g]) in shapes
        and (m.geom_contype[g] | m.geom_conaffinity[g])
    ]
    return max(radii, default=0.0)
