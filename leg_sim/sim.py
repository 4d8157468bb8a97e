"""The rollout loop: a controller drives the jointed leg over a course in MuJoCo.

Data flow: the scene's physics -> :class:`Observation` (sensors only) -> the
controller's ``act`` -> actuator controls -> ``mj_step`` -> event detection ->
the log. Any object with ``reset(observation)`` and ``act(observation)`` is a
controller (:class:`Controller`); ``act`` returns controls either as a mapping
``{"hip": N m, "knee": N m, "thrust": N}`` (missing names are 0) or as an array
in actuator order. An optional ``phase`` attribute (a short string) is logged.
This module never imports :mod:`controllers`; the CLI and scripts wire them.

Observations hold what a robot senses: the leg's joint angles and rates (the
``<joint>_pos``/``<joint>_vel`` sensors of hip, upper_spring, knee,
lower_spring), the foot touch force, the torso position/velocity estimate
(``torso_pos``/``torso_vel``, x and z), the time, and the course height
function ``terrain(x)`` when the course is declared known (``None`` when blind).
Optional Gaussian sensor noise is drawn from ``numpy.random.default_rng(seed)``,
so the same seed gives a bit-identical log.

Events (simulator side, from contacts and states, not from the controller):
``touchdown``/``liftoff`` (foot contact with the terrain starts/ends), ``apex``
(torso vertical velocity crosses zero downward in flight), and the terminal
ones: ``completed`` (torso past the course end), ``fell`` (hip lower than
``fall_height`` above the ground under it), ``hit_riser`` (any non-foot robot
geom touches the terrain, or the foot touches a face steeper than
``riser_normal`` - a riser or a nosing corner), ``diverged`` (NaN/Inf state or a
MuJoCo warning such as bad qacc) and ``timeout``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import mujoco
import numpy as np

from leg_sim.log import LogWriter
from leg_sim.validation import InputError, check_int, check_positive, check_real

#: Leg joints a controller senses, in observation order.
LEG_JOINTS = ("hip", "upper_spring", "knee", "lower_spring")
#: Actuators in control-array order.
ACTUATORS = ("hip", "knee", "thrust")
STATUSES = ("completed", "fell", "diverged", "timeout", "hit_riser")

_WARN_DIVERGE = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


class Controller(Protocol):
    """What :func:`rollout` needs from a controller."""

    def reset(self, observation: Observation) -> None: ...

    def act(self, observation: Observation) -> Mapping[str, float] | np.ndarray: ...


@dataclass
class Observation:
    """One sensor reading. Units: rad, rad/s, m, m/s, N, s.

    ``joint_pos``/``joint_vel`` are in :data:`LEG_JOINTS` order; ``body_pos`` and
    ``body_vel`` are the torso (hip) x and z; ``terrain`` is ``h(x)`` (m) or None.
    """

    time: float
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    foot_force: float
    body_pos: np.ndarray
    body_vel: np.ndarray
    terrain: Callable[[Any], Any] | None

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


@dataclass(frozen=True)
class RolloutConfig:
    """Rollout settings.

    ``max_time`` (s) of simulated time; ``control_substeps`` physics steps per
    controller call (the controller runs at 1/(timestep*substeps) Hz);
    ``log_every`` controller calls per log row; ``seed`` for sensor noise;
    ``noise_angle`` (rad), ``noise_length`` (m), ``noise_rate`` (rad/s or m/s),
    ``noise_force`` (N): standard deviations of the sensor noise;
    ``fall_height`` (m): the hip below this height above the ground ends the run
    as "fell"; ``riser_normal``: the foot touching a face whose normal has
    |n_x| above this is a riser/nosing hit; ``touch_threshold`` (N) for the
    touchdown/liftoff events, which need the new contact state to persist
    ``debounce`` (s) (a foot bouncing at liftoff is one liftoff); ``end_x`` (m)
    overrides the course end.
    """

    max_time: float = 30.0
    control_substeps: int = 2
    log_every: int = 5
    seed: int = 0
    noise_angle: float = 0.0
    noise_length: float = 0.0
    noise_rate: float = 0.0
    noise_force: float = 0.0
    fall_height: float = 0.5
    riser_normal: float = 0.8
    touch_threshold: float = 1.0
    debounce: float = 0.004
    end_x: float | None = None

    def __post_init__(self):
        check_real("max_time", self.max_time, lo=0.0, hi=1e5, lo_open=True)
        check_int("control_substeps", self.control_substeps, lo=1, hi=1000)
        check_int("log_every", self.log_every, lo=1, hi=1_000_000)
        check_int("seed", self.seed, lo=0, hi=2**63 - 1)
        for f in ("noise_angle", "noise_length", "noise_rate", "noise_force"):
            check_real(f, getattr(self, f), lo=0.0, hi=1e3)
        check_positive("fall_height", self.fall_height)
        check_real("riser_normal", self.riser_normal, lo=0.0, hi=1.0, lo_open=True)
        check_real("touch_threshold", self.touch_threshold, lo=0.0, hi=1e5)
        check_real("debounce", self.debounce, lo=0.0, hi=1.0)
        if self.end_x is not None:
            check_real("end_x", self.end_x)


@dataclass(frozen=True)
class Event:
    """A detected event: ``kind``, ``time`` (s), torso ``x``/``z`` (m), foot x (m), and
    ``vx``/``vz`` of the torso (m/s)."""

    kind: str
    time: float
    x: float
    z: float
    foot_x: float
    vx: float
    vz: float


@dataclass
class RolloutResult:
    """How a rollout ended and what it measured.

    ``status`` in :data:`STATUSES`; ``end_time`` (s) and ``end_x`` (m, torso) where it
    ended; ``message`` says why; ``events`` every :class:`Event` in order;
    ``wall_time`` (s); ``steps`` physics steps taken; ``log_path`` the CSV if any.
    """

    status: str
    end_time: float
    end_x: float
    start_x: float
    message: str
    events: list[Event] = field(default_factory=list)
    wall_time: float = 0.0
    steps: int = 0
    timestep: float = 0.0
    log_path: Path | None = None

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
        self.foot_geom = np.zeros(m.ngeom, dtype=bool)
        self.foot_geom[m.geom_bodyid == self.foot_body] = True
        self.qpos_names = _dof_names(m, "qpos")
        self.qvel_names = _dof_names(m, "qvel")
        self.root_x_qpos = int(
            m.jnt_qposadr[_find(m, mujoco.mjtObj.mjOBJ_JOINT, "root_x", "joint")]
        )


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


def rollout(
    physics: Any,
    controller: Controller,
    course: Any = None,
    *,
    config: RolloutConfig | None = None,
    known_course: bool = True,
    log_path: str | os.PathLike | None = None,
    record_qpos: bool = False,
    progress: Callable[[float], None] | None = None,
    fault: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
) -> RolloutResult:
    """Run ``controller`` on ``physics`` from its current state until a terminal event.

    ``course`` provides ``height(x)`` (m) and its end (``end_x``/``length``);
    ``known_course`` shows the height function to the controller (else None).
    ``log_path`` writes the CSV log (time, qpos, qvel, controls, phase, events),
    atomically and incrementally, kept whatever ends the run. ``record_qpos``
    keeps every log row's (time, qpos) in ``result.frames`` for rendering.
    ``progress(t)`` is called about 10 times per simulated second. ``fault(m, d)``
    is called before every physics step (for fault-injection tests).
    """
    cfg = config or RolloutConfig()
    plant = Plant(physics)
    m, d = plant.model, plant.data
    height = _course_height(course)
    end_x = cfg.end_x if cfg.end_x is not None else _course_end(course)
    rng = np.random.default_rng(cfg.seed)
    noisy = any((cfg.noise_angle, cfg.noise_length, cfg.noise_rate, cfg.noise_force))
    pos_sd = np.array([cfg.noise_angle, cfg.noise_length, cfg.noise_angle, cfg.noise_length])
    vel_sd = np.full(4, cfg.noise_rate)

    mujoco.mj_forward(m, d)
    sd = d.sensordata
    obs = Observation(
        time=float(d.time),
        joint_pos=np.zeros(4),
        joint_vel=np.zeros(4),
        foot_force=0.0,
        body_pos=np.zeros(2),
        body_vel=np.zeros(2),
        terrain=height if known_course else None,
    )

    def sense() -> Observation:
        obs.time = float(d.time)
        np.take(sd, plant.jpos_adr, out=obs.joint_pos)
        np.take(sd, plant.jvel_adr, out=obs.joint_vel)
        obs.foot_force = float(sd[plant.touch_adr])
        obs.body_pos[0] = sd[plant.pos_adr]
        obs.body_pos[1] = sd[plant.pos_adr + 2]
        obs.body_vel[0] = sd[plant.vel_adr]
        obs.body_vel[1] = sd[plant.vel_adr + 2]
        if noisy:
            obs.joint_pos += rng.standard_normal(4) * pos_sd
            obs.joint_vel += rng.standard_normal(4) * vel_sd
            obs.body_pos += rng.standard_normal(2) * cfg.noise_length
            obs.body_vel += rng.standard_normal(2) * cfg.noise_rate
            obs.foot_force = max(0.0, obs.foot_force + rng.standard_normal() * cfg.noise_force)
        return obs

    columns = (
        ["time"]
        + [f"qpos_{n}" for n in plant.qpos_names]
        + [f"qvel_{n}" for n in plant.qvel_names]
        + [f"ctrl_{a}" for a in ACTUATORS]
    )
    row = np.zeros(len(columns))
    nq, nv = m.nq, m.nv
    writer = LogWriter(log_path, columns) if log_path is not None else None
    frames_t: list[float] = []
    frames_q: list[np.ndarray] = []

    events: list[Event] = []
    pending: list[str] = []
    start_x = float(d.qpos[plant.root_x_qpos])
    warn0 = [int(d.warning[w].number) for w in _WARN_DIVERGE]
    ctrl = d.ctrl
    act_ids = plant.act_ids
    act_index = plant.act_index
    robot_geom, foot_geom = plant.robot_geom, plant.foot_geom
    foot_xpos = d.xpos[plant.foot_body]
    torso_xpos = d.xpos[plant.torso]

    def event(kind: str) -> None:
        ev = Event(
            kind,
            float(d.time),
            float(torso_xpos[0]),
            float(torso_xpos[2]),
            float(foot_xpos[0]),
            float(sd[plant.vel_adr]),
            float(sd[plant.vel_adr + 2]),
        )
        events.append(ev)
        pending.append(kind)

    def log_row(phase: str) -> None:
        row[0] = d.time
        row[1 : 1 + nq] = d.qpos
        row[1 + nq : 1 + nq + nv] = d.qvel
        row[1 + nq + nv :] = ctrl[act_ids]
        if writer is not None:
            writer.write(row, phase, ";".join(pending))
        if record_qpos:
            frames_t.append(float(d.time))
            frames_q.append(d.qpos.copy())
        pending.clear()

    in_contact = sd[plant.touch_adr] > cfg.touch_threshold
    change_since: float | None = None
    vz_prev = float(sd[plant.vel_adr + 2])
    status, message = "timeout", f"max_time {cfg.max_time:g} s reached"
    steps = 0
    calls = 0
    diverged_at: tuple[float, float] | None = None
    next_progress = 0.0
    t_end = float(d.time) + cfg.max_time
    wall0 = time.perf_counter()
    try:
        controller.reset(sense())
        while True:
            u = controller.act(sense())
            if isinstance(u, Mapping):
                ctrl[:] = 0.0
                for k, v in u.items():
                    try:
                        ctrl[act_index[k]] = v
                    except KeyError:
                        raise InputError(
                            f"controller returned unknown actuator {k!r}; "
                            f"allowed: {', '.join(ACTUATORS)}."
                        ) from None
            else:
                ctrl[act_ids] = u
            if calls % cfg.log_every == 0:
                log_row(getattr(controller, "phase", ""))
            calls += 1
            t_before = float(d.time)
            x_before = float(d.qpos[plant.root_x_qpos])
            for _ in range(cfg.control_substeps):
                if fault is not None:
                    fault(m, d)
                mujoco.mj_step(m, d)
            steps += cfg.control_substeps

            # --- events -------------------------------------------------------
            if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
                status, message = "diverged", "the state became NaN or Inf"
                diverged_at = (t_before, x_before)
                break
            warn = [int(d.warning[w].number) for w in _WARN_DIVERGE]
            if warn != warn0:
                which = [
                    mujoco.mjtWarning(w).name
                    for w, a, b in zip(_WARN_DIVERGE, warn, warn0, strict=True)
                    if a != b
                ]
                status, message = "diverged", f"MuJoCo warned {', '.join(which)}"
                diverged_at = (t_before, x_before)  # MuJoCo reset the state after the warning
                break
            touch = sd[plant.touch_adr] > cfg.touch_threshold
            vz = float(sd[plant.vel_adr + 2])
            if touch != in_contact:  # debounced: the new state must persist
                if change_since is None:
                    change_since = float(d.time)
                if d.time - change_since >= cfg.debounce:
                    in_contact = touch
                    event("touchdown" if touch else "liftoff")
                    change_since = None
            else:
                change_since = None
            if not in_contact and vz_prev > 0.0 >= vz:
                event("apex")
            vz_prev = vz
            hit = _riser_hit(d, robot_geom, foot_geom, cfg.riser_normal)
            if hit:
                event("hit_riser")
                status, message = "hit_riser", hit
                break
            x = float(torso_xpos[0])
            ground = float(height(x))
            if torso_xpos[2] - ground < cfg.fall_height:
                event("fell")
                status = "fell"
                message = f"the hip dropped below {cfg.fall_height:g} m above the ground"
                break
            if end_x is not None and x >= end_x:
                event("completed")
                status, message = "completed", f"reached the course end x = {end_x:g} m"
                break
            if d.time >= t_end:
                event("timeout")
                break
            if progress is not None and d.time >= next_progress:
                progress(float(d.time))
                next_progress = float(d.time) + 0.1
        if diverged_at is None:
            log_row(getattr(controller, "phase", ""))
        else:
            pending.append("diverged")
            row[0] = diverged_at[0]
            row[1:] = np.nan
            if writer is not None:
                writer.write(row, getattr(controller, "phase", ""), ";".join(pending))
    finally:
        wall = time.perf_counter() - wall0
        if writer is not None:
            writer.close()
    end_t, end_x_ = (
        diverged_at
        if diverged_at is not None
        else (float(d.time), float(d.qpos[plant.root_x_qpos]))
    )
    res = RolloutResult(
        status=status,
        end_time=end_t,
        end_x=end_x_,
        start_x=start_x,
        message=message,
        events=events,
        wall_time=wall,
        steps=steps,
        timestep=float(m.opt.timestep),
        log_path=Path(log_path) if log_path is not None else None,
    )
    if record_qpos:
        res.frames = (np.array(frames_t), np.array(frames_q))  # type: ignore[attr-defined]
    return res


def _riser_hit(
    d: mujoco.MjData, robot_geom: np.ndarray, foot_geom: np.ndarray, riser_normal: float
) -> str:
    """Describe a contact that counts as hitting a riser/nosing, or '' when none."""
    n = d.ncon
    if n == 0:
        return ""
    con = d.contact
    g = con.geom[:n]
    r = robot_geom[g]
    terrain = r[:, 0] != r[:, 1]  # robot against the world (not a self-contact)
    if not terrain.any():
        return ""
    f = foot_geom[g]
    nonfoot = terrain & ~(f[:, 0] | f[:, 1])
    if nonfoot.any():
        return "a leg part other than the foot touched the terrain"
    nx = np.abs(con.frame[:n, 0])
    steep = terrain & (nx > riser_normal)
    if steep.any():
        return (
            f"the foot hit a riser or nosing (contact normal |n_x| = {float(nx[steep].max()):.2f})"
        )
    return ""
