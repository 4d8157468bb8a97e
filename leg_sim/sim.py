"""The rollout loop: a controller drives a robot over a course in MuJoCo.

One loop for any robot: each control period it runs the stages sense -> the
controller's ``act`` -> actuate -> log -> step -> detect events (built by
:mod:`leg_sim.rollout_io`, :mod:`leg_sim.rollout_stepper` and
:mod:`leg_sim.rollout_events`). What is particular to a robot (its observation, feet,
non-foot geoms, drives, log columns) comes from its Physics class as a
:class:`leg_sim.robot_spec.RobotSpec` (``physics.rollout_spec()``; the jointed leg's
``LegPhysics`` supplies one), never from branches in the loop.

Any object with ``reset(observation)`` and ``act(observation)`` is a controller
(:class:`Controller`). ``act`` returns either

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
``mj_step(model, data, nstep)`` call. Contact interrupt: while falling, once a foot off
the ground is within about one control period of it the rollout steps one physics step
at a time and calls the controller at the first step whose foot force reaches
``interrupt_force`` (as a contact switch would interrupt a robot's controller), so
touchdown is seen within one physics step (0.5 ms), not one control period.

The jointed leg's observations hold what it senses: its joint angles and rates (the
``<joint>_pos``/``<joint>_vel`` sensors of hip, upper_spring, knee,
lower_spring), the foot touch force, the torso position/velocity estimate
(``torso_pos``/``torso_vel``, x and z), the time, and the course height
function ``terrain(x)`` when the course is declared known (``None`` when blind).
Optional Gaussian sensor noise is drawn from ``numpy.random.default_rng(seed)``,
so the same seed gives a bit-identical log.

Events (simulator side, from contacts and states, not from the controller), checked
once per control call: ``touchdown``/``liftoff`` per foot (foot contact with the terrain
starts/ends; stamped with the time and state where the new contact state was first
seen; ``Event.foot`` names the foot, and with several feet the log labels them
``touchdown:<foot>``), ``apex`` (torso vertical velocity crosses zero downward with no
foot down), and the terminal ones: ``completed`` (torso past the course end), ``fell``
(hip lower than ``fall_height`` above the ground under it), ``hit_riser`` (any non-foot
robot geom touches the terrain, or a foot touches a face steeper than ``riser_normal`` -
a riser or a nosing corner), ``diverged`` (a MuJoCo warning such as bad qacc or a NaN
state, after which MuJoCo resets the state) and ``timeout``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from leg_sim.blas import one_blas_thread
from leg_sim.drive_energy import Meter, make_meter
from leg_sim.ground import course_end, course_height, ground_lookup
from leg_sim.leg_robot import LegIndex, leg_spec
from leg_sim.log import LogWriter
from leg_sim.model_ids import raw_model_data
from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_events import Ending, EventRecord, foot_trackers, make_detector
from leg_sim.rollout_io import Drives, Logger, make_drives, make_logger, make_sense
from leg_sim.rollout_stepper import make_stepper
from leg_sim.rollout_types import (  # noqa: F401  (re-exported: the public API)
    ACTUATORS,
    DIVERGENCE_WARNINGS,
    LEG_JOINTS,
    STATUSES,
    Controller,
    Event,
    JointCommand,
    Observation,
    RolloutConfig,
    RolloutResult,
)

#: Margin of the sampled ground beyond the start and the course end (m); without an end,
#: the ground is sampled this far past the start.
_GROUND_MARGIN = 20.0
_GROUND_OPEN_END = 500.0


class _Stages(NamedTuple):
    sense: Callable[[float], Any]
    drives: Drives
    advance: Callable[[], int]
    detect: Callable[[float, float, int], Ending | None]


class _Outcome(NamedTuple):
    ending: Ending
    steps: int  # physics steps taken
    last_valid: tuple[float, float] | None  # (time s, x m) before a divergence, else None


def robot_spec(physics: Any) -> RobotSpec:
    """The :class:`RobotSpec` of ``physics``: its ``rollout_spec()``, or for a plain
    (MjModel, MjData) pair or Physics without one, the jointed leg's (names resolved)."""
    supply = getattr(physics, "rollout_spec", None)
    if supply is not None:
        return supply()
    m, d = raw_model_data(physics)
    return leg_spec(LegIndex.of(m), m, d)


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

    ``physics``: an object with ``rollout_spec()`` (e.g. ``LegPhysics``), or the leg as a
    dm_control Physics or (MjModel, MjData) pair.
    ``course`` provides ``height(x)`` (m) and its end (``end_x``/``length``);
    ``known_course`` shows the height function to the controller (else None).
    ``log_path`` writes the CSV log (time, qpos, qvel, drive forces, phase, events),
    atomically and incrementally, kept whatever ends the run. ``record_qpos``
    keeps every log row's (time, qpos) in ``result.frames`` for rendering, and (phase,
    foot force N, torso x velocity m/s) in ``result.frame_state``.
    ``progress(t)`` is called about 10 times per simulated second. ``fault(m, d)``
    is called before every physics step (for fault-injection tests; the steps then
    run one at a time).
    """
    cfg = config or RolloutConfig()
    spec = robot_spec(physics)
    m, d = spec.model, spec.data
    height = course_height(course)
    end_x = cfg.end_x if cfg.end_x is not None else course_end(course)
    mujoco.mj_forward(m, d)
    start_x = float(d.qpos[spec.root_x_qpos])
    far = end_x if end_x is not None else start_x + _GROUND_OPEN_END
    ground = ground_lookup(height, start_x - _GROUND_MARGIN, far + _GROUND_MARGIN)
    record = EventRecord()
    feet = foot_trackers(spec, cfg)
    near = [0]  # the feet the contact interrupt watches (one bit each), set by detect
    stages = _Stages(
        sense=make_sense(spec, cfg, height if known_course else None),
        drives=make_drives(spec),
        advance=make_stepper(spec, cfg, near, fault),
        detect=make_detector(
            spec, cfg, feet, ground, end_x, float(d.time) + cfg.max_time, record, near,
            fault_injected=fault is not None,
        ),
    )  # fmt: skip
    writer = LogWriter(log_path, spec.log_columns) if log_path is not None else None
    logger = make_logger(spec, writer, record_qpos, record.pending)
    meter = make_meter(spec)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        outcome = _run(spec, controller, stages, logger, meter, cfg, progress)
    finally:
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        stages.drives.restore()
        if writer is not None:
            writer.close()
    end_t, end_at = outcome.last_valid or (float(d.time), float(d.qpos[spec.root_x_qpos]))
    res = RolloutResult(
        status=outcome.ending.status,
        end_time=end_t,
        end_x=end_at,
        start_x=start_x,
        message=outcome.ending.message,
        events=record.events,
        wall_time=wall,
        cpu_time=cpu,
        steps=outcome.steps,
        timestep=float(m.opt.timestep),
        log_path=Path(log_path) if log_path is not None else None,
        drives=meter.report(),
        robot_mass=float(m.body_subtreemass[spec.body]),
        gravity=float(np.linalg.norm(m.opt.gravity)),
    )
    if record_qpos:
        res.frames = logger.frames()  # type: ignore[attr-defined]
        # per frame: the controller's phase, the true foot force (N), torso speed (m/s)
        res.frame_state = logger.frame_state()  # type: ignore[attr-defined]
    return res


def _run(*args) -> _Outcome:
    """:func:`_loop` with one BLAS thread for the controllers' small solves (leg_sim.blas)."""
    with one_blas_thread():
        return _loop(*args)


def _loop(
    spec: RobotSpec,
    controller: Controller,
    stages: _Stages,
    logger: Logger,
    meter: Meter,
    cfg: RolloutConfig,
    progress: Callable[[float], None] | None,
) -> _Outcome:
    """The loop itself, until a stage reports how the run ends."""
    d = spec.data
    qpos, rx = d.qpos, spec.root_x_qpos
    sense, act, actuate = stages.sense, controller.act, stages.drives.actuate
    advance, detect, log_row, meter_sample = stages.advance, stages.detect, logger.row, meter.sample
    log_every = cfg.log_every
    phase_of = getattr
    steps = calls = 0
    next_progress = 0.0
    stages.drives.motor_mode()
    t = d.time  # read once per control period: MjData.time is a slow property
    controller.reset(sense(t))
    meter_sample(t)
    while True:
        actuate(act(sense(t)))
        if calls % log_every == 0:
            log_row(phase_of(controller, "phase", ""))
        calls += 1
        t_before = t
        x_before = qpos[rx]
        steps += advance()
        t = d.time
        ending = detect(t_before, t, calls)
        if ending is not None:
            break
        meter_sample(t)
        if progress is not None and t >= next_progress:
            progress(float(t))
            next_progress = float(t) + 0.1
    if ending.status == "diverged":  # MuJoCo reset the state: report where it was valid
        logger.diverged(float(t_before), phase_of(controller, "phase", ""))
        return _Outcome(ending, steps, (float(t_before), float(x_before)))
    meter_sample(t)
    log_row(phase_of(controller, "phase", ""))
    return _Outcome(ending, steps, None)
