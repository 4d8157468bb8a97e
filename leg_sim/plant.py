"""The simulated plant seen by the rollout: raw MuJoCo handles, sensor and actuator
addresses resolved once by name, and the course-height helpers the loop uses.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from leg_sim.rollout_types import ACTUATORS, LEG_JOINTS
from leg_sim.validation import InputError


def _raw(physics: Any) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """(MjModel, MjData) from a dm_control Physics, a (model, data) pair, or an object with
    ``model``/``data`` attributes."""
    if isinstance(physics, tuple) and len(physics) == 2:
        m, d = physics
    else:
        m, d = physics.model, physics.data
    m = getattr(m, "ptr", m)
    d = getattr(d, "ptr", d)
    if not isinstance(m, mujoco.MjModel) or not isinstance(d, mujoco.MjData):
        raise InputError("physics must be a dm_control Physics or a (MjModel, MjData) pair.")
    return m, d


def _find(m: mujoco.MjModel, objtype, name: str, what: str) -> int:
    """Id of ``name``, accepting a ``prefix/name`` from dm_control's attach."""
    i = mujoco.mj_name2id(m, objtype, name)
    if i >= 0:
        return i
    n = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor,
        mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite,
    }[objtype]
    for j in range(n):
        full = mujoco.mj_id2name(m, objtype, j) or ""
        if full.endswith("/" + name):
            return j
    raise InputError(f"the model has no {what} named {name!r}.")


class Plant:
    """Named indices into a compiled leg scene (sensors, actuators, geoms), resolved once."""

    def __init__(self, physics: Any):
        m, d = _raw(physics)
        self.model, self.data = m, d
        S = mujoco.mjtObj.mjOBJ_SENSOR

        def sens(name):
            i = _find(m, S, name, "sensor")
            return int(m.sensor_adr[i]), int(m.sensor_dim[i])

        self.jpos_adr = np.array([sens(f"{j}_pos")[0] for j in LEG_JOINTS])
        self.jvel_adr = np.array([sens(f"{j}_vel")[0] for j in LEG_JOINTS])
        self.touch_adr = sens("foot_touch")[0]
        self.pos_adr = sens("torso_pos")[0]
        self.vel_adr = sens("torso_vel")[0]
        self.act_ids = np.array(
            [_find(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a, "actuator") for a in ACTUATORS]
        )
        self.act_index = {a: int(i) for a, i in zip(ACTUATORS, self.act_ids, strict=True)}
        self.torso = _find(m, mujoco.mjtObj.mjOBJ_BODY, "torso", "body")
        self.foot_body = _find(m, mujoco.mjtObj.mjOBJ_BODY, "foot", "body")
        root = int(m.body_rootid[self.torso])
        robot = m.body_rootid[m.geom_bodyid] == root
        self.robot_geom = robot.copy()
        self.robot_geom_list = robot.tolist()
        self.foot_geom = np.zeros(m.ngeom, dtype=bool)
        self.foot_geom[m.geom_bodyid == self.foot_body] = True
        self.foot_geom_list = self.foot_geom.tolist()
        self.qpos_names = _dof_names(m, "qpos")
        self.qvel_names = _dof_names(m, "qvel")
        self.root_x_qpos = int(
            m.jnt_qposadr[_find(m, mujoco.mjtObj.mjOBJ_JOINT, "root_x", "joint")]
        )
        self.gear = m.actuator_gear[self.act_ids, 0].copy()
        foot_geoms = np.nonzero(self.foot_geom & ((m.geom_contype | m.geom_conaffinity) > 0))[0]
        self.foot_radius = float(m.geom_size[foot_geoms[0], 0]) if foot_geoms.size else 0.0
        collides = (m.geom_contype | m.geom_conaffinity) > 0
        #: Can any robot geom other than the foot touch the terrain at all?
        self.nonfoot_collides = bool((robot & ~self.foot_geom & collides).any())


def _dof_names(m: mujoco.MjModel, kind: str) -> list[str]:
    names = []
    for j in range(m.njnt):
        base = (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}").split("/")[-1]
        t = m.jnt_type[j]
        if kind == "qpos":
            n = {0: 7, 1: 4, 2: 1, 3: 1}[int(t)]
        else:
            n = {0: 6, 1: 3, 2: 1, 3: 1}[int(t)]
        names += [base] if n == 1 else [f"{base}_{i}" for i in range(n)]
    return names


def _course_height(course: Any) -> Callable[[Any], Any]:
    h = getattr(course, "height", None)
    if h is None:
        return lambda x: 0.0 * np.asarray(x, dtype=float)
    return h


def _course_end(course: Any) -> float | None:
    for attr in ("end_x", "length", "x_end"):
        v = getattr(course, attr, None)
        if callable(v):
            v = v()
        if v is not None:
            return float(v)
    return None


def _ground_table(height: Callable[[Any], Any], x_lo: float, x_hi: float, dx: float):
    """Ground heights sampled every ``dx`` on [x_lo, x_hi] as a list (fast scalar lookups)."""
    xs = x_lo + dx * np.arange(int(math.ceil((x_hi - x_lo) / dx)) + 1)
    return np.asarray(height(xs), dtype=float).tolist()
