"""The rollout loop: a controller drives the jointed leg over a course in MuJoCo.

Data flow: the scene's physics -> :class:`Observation` (sensors only) -> the
controller's ``act`` -> the joint drives -> ``mj_step`` -> event detection ->
the log. Any object with ``reset(observation)`` and ``act(observation)`` is a
controller (:class:`Controller`). ``act`` returns either

* a :class:`JointCommand`: per actuator a feed-forward force, a servo set-point and
  servo gains. The drives (the MJCF's affine ``general`` actuators) then apply
  ``force + kp (target - q) - kd qdot`` at every physics step inside MuJoCo, as a real
  robot's motor drivers run the joint servo loop; the controller only updates the
  set-points at the control rate. The command's ``revision`` counter tells the rollout
  when the set-points changed (a controller mutates one command and bumps it), so an
  unchanged command costs nothing; or
* plain torques/forces: a mapping ``{"hip": N m, "knee": N m, "thrust": N}`` (missing
  names are 0) or an array in actuator order (the drives act as torque motors).

An optional ``phase`` attribute (a short string) is logged.
This module never imports :mod:`controllers`; the CLI and scripts wire them.

Control rate: the controller is called every ``control_substeps`` physics steps
(default 10: 200 Hz at the 0.5 ms timestep), and the steps between two calls run in one
``mj_step(model, data, nstep)`` call. Contact interrupt: in flight, once the foot is
within about one control period of the ground the rollout steps one physics step at
a time and calls the controller at the first step whose foot force reaches
``interrupt_force`` (as a contact switch would interrupt a robot's controller), so
touchdown is seen within one physics step (0.5 ms), not one control period.

Observations hold what a robot senses: the leg's joint angles and rates (the
``<joint>_pos``/``<joint>_vel`` sensors of hip, upper_spring, knee,
lower_spring), the foot touch force, the torso position/velocity estimate
(``torso_pos``/``torso_vel``, x and z), the time, and the course height
function ``terrain(x)`` when the course is declared known (``None`` when blind).
Optional Gaussian sensor noise is drawn from ``numpy.random.default_rng(seed)``,
so the same seed gives a bit-identical log.

Events (simulator side, from contacts and states, not from the controller), checked
once per control call: ``touchdown``/``liftoff`` (foot contact with the terrain
starts/ends; stamped with the time and state where the new contact state was first
seen), ``apex`` (torso vertical velocity crosses zero downward in flight), and the
terminal ones: ``completed`` (torso past the course end), ``fell`` (hip lower than
``fall_height`` above the ground under it), ``hit_riser`` (any non-foot robot
geom touches the terrain, or the foot touches a face steeper than
``riser_normal`` - a riser or a nosing corner), ``diverged`` (a MuJoCo warning such as
bad qacc or a NaN state, after which MuJoCo resets the state) and ``timeout``.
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


class JointCommand:
    """Set-points for the joint drives, in actuator order (:data:`ACTUATORS`).

    Per actuator: ``force`` feed-forward in the actuator's control units (N m for hip and
    knee, N for thrust, positive extending the leg), ``target`` the servo set-point in
    joint coordinates (rad, m), ``kp`` (N m/rad or N/m) and ``kd`` (N m s/rad or N s/m)
    the servo gains in joint coordinates (0 and 0: a pure force/torque). The drive's
    output is limited to the actuator's ctrlrange. Mutate the arrays in place and call
    :meth:`changed` (it bumps ``revision``) whenever a value changes.
    """

    __slots__ = ("force", "target", "kp", "kd", "revision")

    def __init__(self, n: int = len(ACTUATORS)):
        self.force = np.zeros(n)
        self.target = np.zeros(n)
        self.kp = np.zeros(n)
        self.kd = np.zeros(n)
        self.revision = 0

    def changed(self) -> None:
        self.revision += 1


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
    controller call (the controller runs at 1/(timestep*substeps) Hz, 200 Hz by
    default; the joint servos run at every physics step);
    ``log_every`` controller calls per log row (40 Hz rows by default);
    ``interrupt_force`` (N): foot force at which a contact interrupt calls the
    controller early (0 disables the interrupt); ``seed`` for sensor noise;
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
    control_substeps: int = 10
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
    interrupt_force: float = 20.0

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
        check_real("interrupt_force", self.interrupt_force, lo=0.0, hi=1e5)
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
    ``wall_time`` (s) and ``cpu_time`` (s, this process) of the loop; ``steps`` physics
    steps taken; ``log_path`` the CSV if any.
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
    ``log_path`` writes the CSV log (time, qpos, qvel, drive forces, phase, events),
    atomically and incrementally, kept whatever ends the run. ``record_qpos``
    keeps every log row's (time, qpos) in ``result.frames`` for rendering.
    ``progress(t)`` is called about 10 times per simulated second. ``fault(m, d)``
    is called before every physics step (for fault-injection tests; the steps then
    run one at a time).
    """
    cfg = config or RolloutConfig()
    plant = Plant(physics)
    m, d = plant.model, plant.data
    height = _course_height(course)
    end_x = cfg.end_x if cfg.end_x is not None else _course_end(course)
    rng = np.random.default_rng(cfg.seed)
    noisy = any((cfg.noise_angle, cfg.noise_length, cfg.noise_rate, cfg.noise_force))
    noise_sd = np.array(
        [cfg.noise_angle, cfg.noise_length, cfg.noise_angle, cfg.noise_length]
        + [cfg.noise_rate] * 4
        + [cfg.noise_length] * 2
        + [cfg.noise_rate] * 2
        + [cfg.noise_force]
    )
    noise_block = 512  # control calls per block of pre-drawn noise
    noise = np.zeros((0, noise_sd.size))
    noise_i = noise_block

    mujoco.mj_forward(m, d)
    sd = d.sensordata
    # One gather per call: joint pos (4), joint vel (4), torso x, z, vx, vz, foot force;
    # the observation's arrays are views into it.
    adr = np.concatenate(
        [
            plant.jpos_adr,
            plant.jvel_adr,
            [plant.pos_adr, plant.pos_adr + 2, plant.vel_adr, plant.vel_adr + 2],
            [plant.touch_adr],
        ]
    ).astype(np.intp)
    raw = np.zeros(adr.size)
    obs = Observation(
        time=float(d.time),
        joint_pos=raw[0:4],
        joint_vel=raw[4:8],
        foot_force=0.0,
        body_pos=raw[8:10],
        body_vel=raw[10:12],
        terrain=height if known_course else None,
    )
    touch_adr, vel_adr = plant.touch_adr, plant.vel_adr
    take = np.take

    def sense() -> Observation:
        nonlocal noise, noise_i
        obs.time = d.time
        take(sd, adr, out=raw)
        if noisy:
            if noise_i >= noise_block:
                noise = rng.standard_normal((noise_block, noise_sd.size)) * noise_sd
                noise_i = 0
            np.add(raw, noise[noise_i], out=raw)
            noise_i += 1
            f = raw[12]
            obs.foot_force = f if f > 0.0 else 0.0
        else:
            obs.foot_force = raw[12]
        return obs

    columns = (
        ["time"]
        + [f"qpos_{n}" for n in plant.qpos_names]
        + [f"qvel_{n}" for n in plant.qvel_names]
        + [f"force_{a}" for a in ACTUATORS]
    )
    row = np.zeros(len(columns))
    nq, nv = m.nq, m.nv
    writer = LogWriter(log_path, columns) if log_path is not None else None
    frames_t: list[float] = []
    frames_q: list[np.ndarray] = []

    events: list[Event] = []
    pending: list[str] = []
    start_x = float(d.qpos[plant.root_x_qpos])
    wnum = d.warning.number
    wsel = [int(w) for w in _WARN_DIVERGE]
    warn0 = [int(wnum[w]) for w in wsel]
    warn0_sum = sum(warn0)
    ctrl = d.ctrl
    act_ids = plant.act_ids
    act_list = act_ids.tolist()
    act_index = plant.act_index
    gear = plant.gear.tolist()
    gainprm, biasprm = m.actuator_gainprm, m.actuator_biasprm
    saved_gain = gainprm[act_ids].copy()
    saved_bias = biasprm[act_ids].copy()
    foot_xpos = d.xpos[plant.foot_body]
    torso_xpos = d.xpos[plant.torso]
    qpos, qvel = d.qpos, d.qvel
    rx = plant.root_x_qpos
    robot_geom_list, foot_geom_list = plant.robot_geom_list, plant.foot_geom_list
    nonfoot_collides = plant.nonfoot_collides
    riser_normal = cfg.riser_normal
    foot_r = plant.foot_radius

    # Ground heights for the fall check and the contact interrupt (5 mm samples).
    x_lo = start_x - 20.0
    x_hi = (end_x if end_x is not None else start_x + 500.0) + 20.0
    gdx = 0.005
    ground_tab = _ground_table(height, x_lo, x_hi, gdx)
    g_last = len(ground_tab) - 1
    g_inv = 1.0 / gdx

    fall_above = max(ground_tab) + cfg.fall_height  # no fall possible above this hip z

    def ground_at(x: float) -> float:
        i = int((x - x_lo) * g_inv + 0.5)
        return ground_tab[0 if i < 0 else (g_last if i > g_last else i)]

    def motor_mode() -> None:
        for a in act_list:
            gainprm[a, 0] = 1.0
            biasprm[a, 0:3] = 0.0

    def apply_command(c: JointCommand) -> None:
        f, tg, kp, kd = c.force.tolist(), c.target.tolist(), c.kp.tolist(), c.kd.tolist()
        for i, a in enumerate(act_list):
            g = gear[i]
            g2 = g * g
            gainprm[a, 0] = kp[i] / g2
            b = biasprm[a]
            b[0] = f[i]
            b[1] = -kp[i] / g2
            b[2] = -kd[i] / g2
            ctrl[a] = g * tg[i]

    def snapshot(kind: str) -> Event:
        return Event(
            kind,
            float(d.time),
            float(torso_xpos[0]),
            float(torso_xpos[2]),
            float(foot_xpos[0]),
            float(sd[vel_adr]),
            float(sd[vel_adr + 2]),
        )

    def event(ev: Event) -> None:
        events.append(ev)
        pending.append(ev.kind)

    def log_row(phase: str) -> None:
        row[0] = d.time
        row[1 : 1 + nq] = qpos
        row[1 + nq : 1 + nq + nv] = qvel
        row[1 + nq + nv :] = d.actuator_force[act_ids]
        if writer is not None:
            writer.write(row, phase, ";".join(pending))
        if record_qpos:
            frames_t.append(float(d.time))
            frames_q.append(qpos.copy())
        pending.clear()

    thr = cfg.touch_threshold
    vz_adr = vel_adr + 2
    irq = cfg.interrupt_force
    k = cfg.control_substeps
    dt = float(m.opt.timestep)
    tick = k * dt
    in_contact = sd[touch_adr] > thr
    change_since: float | None = None
    change_event: Event | None = None
    debounce = cfg.debounce
    fall_height = cfg.fall_height
    vz_prev = float(sd[vel_adr + 2])
    status, message = "timeout", f"max_time {cfg.max_time:g} s reached"
    steps = 0
    calls = 0
    log_every = cfg.log_every
    last_rev = None
    diverged_at: tuple[float, float] | None = None
    next_progress = 0.0
    t_end = float(d.time) + cfg.max_time
    end = math.inf if end_x is None else end_x
    step = mujoco.mj_step
    phase_of = getattr
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    try:
        motor_mode()
        controller.reset(sense())
        while True:
            u = controller.act(sense())
            if type(u) is JointCommand:
                if u.revision != last_rev:
                    apply_command(u)
                    last_rev = u.revision
            elif isinstance(u, Mapping):
                if last_rev is not None:
                    motor_mode()
                    last_rev = None
                ctrl[:] = 0.0
                for key, v in u.items():
                    try:
                        ctrl[act_index[key]] = v
                    except KeyError:
                        raise InputError(
                            f"controller returned unknown actuator {key!r}; "
                            f"allowed: {', '.join(ACTUATORS)}."
                        ) from None
            else:
                if last_rev is not None:
                    motor_mode()
                    last_rev = None
                ctrl[act_ids] = u
            if calls % log_every == 0:
                log_row(phase_of(controller, "phase", ""))
            calls += 1
            t_before = d.time
            x_before = qpos[rx]

            # --- physics steps until the next control call ---------------------
            if fault is not None:
                for _ in range(k):
                    fault(m, d)
                    step(m, d)
                    steps += 1
                    if irq and not in_contact and sd[touch_adr] >= irq:
                        break
            else:
                vz0 = sd[vz_adr]
                if (
                    irq
                    and not in_contact
                    and vz0 < 0.0
                    and foot_xpos[2] - foot_r - ground_at(foot_xpos[0]) < 0.005 - 1.2 * vz0 * tick
                ):
                    for _ in range(k):  # contact interrupt: watch the foot every step
                        step(m, d)
                        steps += 1
                        if sd[touch_adr] >= irq:
                            break
                else:
                    step(m, d, k)
                    steps += k

            # --- events -------------------------------------------------------
            # MuJoCo resets the state after a bad-state warning (time jumps back); other
            # divergence warnings are polled every 8 control calls.
            if d.time < t_before or (
                not calls & 7
                and wnum[wsel[0]] + wnum[wsel[1]] + wnum[wsel[2]] + wnum[wsel[3]] != warn0_sum
            ):
                warn = [int(wnum[w]) for w in wsel]
                which = [
                    mujoco.mjtWarning(w).name
                    for w, a, b in zip(_WARN_DIVERGE, warn, warn0, strict=True)
                    if a != b
                ]
                status = "diverged"
                message = f"MuJoCo warned {', '.join(which) or 'and reset the state'}"
                if fault is not None and not which:
                    message = "the state became NaN or Inf"
                diverged_at = (float(t_before), float(x_before))  # MuJoCo reset the state
                break
            touch = sd[touch_adr] > thr
            vz = sd[vz_adr]
            if touch != in_contact:  # debounced: the new state must persist
                if change_since is None:
                    change_since = d.time
                    change_event = snapshot("touchdown" if touch else "liftoff")
                if d.time - change_since >= debounce:
                    in_contact = touch
                    event(change_event)
                    change_since = None
            else:
                change_since = None
            if not in_contact and vz_prev > 0.0 >= vz:
                event(snapshot("apex"))
            vz_prev = vz
            n_con = d.ncon
            if n_con:
                if nonfoot_collides:
                    hit = _riser_hit(
                        d, robot_geom_list, foot_geom_list, riser_normal, nonfoot_collides
                    )
                else:  # only the foot can touch anything: look at the contact normals alone
                    fr = d.contact.frame
                    nx = abs(fr[0, 0]) if n_con == 1 else float(np.abs(fr[:, 0]).max())
                    hit = (
                        f"the foot hit a riser or nosing (contact normal |n_x| = {nx:.2f})"
                        if nx > riser_normal
                        else ""
                    )
                if hit:
                    event(snapshot("hit_riser"))
                    status, message = "hit_riser", hit
                    break
            x = torso_xpos[0]
            z = torso_xpos[2]
            if z < fall_above and z - ground_at(x) < fall_height:
                event(snapshot("fell"))
                status = "fell"
                message = f"the hip dropped below {fall_height:g} m above the ground"
                break
            if x >= end:
                event(snapshot("completed"))
                status, message = "completed", f"reached the course end x = {end_x:g} m"
                break
            if d.time >= t_end:
                event(snapshot("timeout"))
                break
            if progress is not None and d.time >= next_progress:
                progress(float(d.time))
                next_progress = float(d.time) + 0.1
        if diverged_at is None:
            log_row(phase_of(controller, "phase", ""))
        else:
            pending.append("diverged")
            row[0] = diverged_at[0]
            row[1:] = np.nan
            if writer is not None:
                writer.write(row, phase_of(controller, "phase", ""), ";".join(pending))
    finally:
        wall = time.perf_counter() - wall0
        cpu = time.process_time() - cpu0
        gainprm[act_ids] = saved_gain
        biasprm[act_ids] = saved_bias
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
        cpu_time=cpu,
        steps=steps,
        timestep=dt,
        log_path=Path(log_path) if log_path is not None else None,
    )
    if record_qpos:
        res.frames = (np.array(frames_t), np.array(frames_q))  # type: ignore[attr-defined]
    return res


def _riser_hit(
    d: mujoco.MjData,
    robot_geom: list[bool],
    foot_geom: list[bool],
    riser_normal: float,
    nonfoot_collides: bool = True,
) -> str:
    """Describe a contact that counts as hitting a riser/nosing, or '' when none."""
    n = d.ncon
    if n == 0:
        return ""
    con = d.contact
    geoms = con.geom.tolist()
    nxs = con.frame[:, 0].tolist()
    for (g0, g1), nx in zip(geoms, nxs, strict=True):
        if robot_geom[g0] == robot_geom[g1]:
            continue  # a self-contact or two world geoms
        if nonfoot_collides and not (foot_geom[g0] or foot_geom[g1]):
            return "a leg part other than the foot touched the terrain"
        if abs(nx) > riser_normal:
            return f"the foot hit a riser or nosing (contact normal |n_x| = {abs(nx):.2f})"
    return ""
