"""The baseline policy of the learning environments (:mod:`leg_sim.env`): the project's
phase controller, wired as ``leg-sim hop`` wires it, driving an environment through its
observations (:class:`controllers.hopper.env_policy.EnvPhasePolicy`); and the episode
returns of it and of a uniform random policy, so a learner has numbers to beat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leg_sim.validation import check_int


@dataclass(frozen=True)
class EpisodeResult:
    """One episode: ``ret`` the sum of rewards, ``steps`` actions taken, ``time`` (s)
    simulated, ``distance`` (m) the hip moved forward, ``ending``: ``"fell"`` (discount
    0) or ``"time_limit"``; ``passed_end``: the hip got past the course's end (the
    course completed; a fall ends the episode, so it came first)."""

    ret: float
    steps: int
    time: float
    distance: float
    ending: str
    passed_end: bool


def baseline_policy(env, *, target_apex: float = 1.1):
    """The phase controller as a policy of ``env`` (a hopping task of ``leg_sim.env``),
    aiming at apexes ``target_apex`` m above the ground at the task's target speed."""
    from controllers.hopper.env_policy import EnvPhasePolicy
    from controllers.hopper.phases import PhaseGains
    from leg_sim.commands.hop import phase_controller
    from leg_sim.env_tasks.drives import command_gears, drive_force_limits
    from leg_sim.physics import leg_params

    physics, task = env.physics, env.task
    leg = leg_params(physics)
    gains = PhaseGains(target_apex=target_apex, target_speed=task.target_speed)
    course = physics.course
    edges = course.nosings()[:, 0]  # the known course's stair edges (m), as `hop` uses them
    ctl = phase_controller(physics, leg, gains, edges)
    limits = drive_force_limits(physics)
    return EnvPhasePolicy(
        ctl,
        course=course,
        start_x=task.start_x,
        control_timestep=env.control_timestep(),
        drive=task.drive,
        gear=command_gears(physics),
        ctrl_range=(-limits, limits),
    )


def walk_baseline_policy(env):
    """The walking controller as a policy of ``env`` (a walking task of ``leg_sim.env``),
    at the task's target speed, wired as ``leg-sim walk`` wires it. The walking tasks take
    forces, so the policy runs the servo itself: give the env a 0.5 ms control timestep."""
    from dataclasses import replace

    from controllers.walker.controller import WalkController
    from controllers.walker.env_policy import WalkerEnvPolicy
    from controllers.walker.params import WalkGait
    from controllers.walker.vlo import energy_for_speed
    from leg_sim.biped_robot import DRIVES, BipedGeometry
    from leg_sim.drive_model import command_gear
    from leg_sim.env_tasks.walk import START_X
    from leg_sim.templates.walker import WalkerParams

    physics, task = env.physics, env.task
    m = physics.model.ptr
    geometry = BipedGeometry.of(m)
    base = WalkGait()
    template = WalkerParams(geometry.mass, geometry.series_stiffness, geometry.rest_length,
                            geometry.gravity)  # fmt: skip
    fitted = energy_for_speed(template, task.target_speed, base.alpha0)
    ctl = WalkController(geometry, replace(base, energy=fitted - base.energy_offset))
    ids = [physics.model.name2id(f"biped/{a}", "actuator") for a in DRIVES]
    gear = np.array([command_gear(m, a) for a in ids])
    spec = env.action_spec()
    return WalkerEnvPolicy(
        ctl,
        course=physics.course,
        start_x=START_X,
        control_timestep=env.control_timestep(),
        drives=DRIVES,
        gear=gear,
        limits=(spec.minimum, spec.maximum),
    )


def random_policy(env, seed: int = 0):
    """Uniform random actions within ``env``'s action spec, from ``default_rng(seed)``."""
    seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
    spec = env.action_spec()
    rng = np.random.default_rng(seed)

    def act(time_step) -> np.ndarray:
        return rng.uniform(spec.minimum, spec.maximum)

    return act


def run_episode(env, policy) -> EpisodeResult:
    """Run one episode of ``env`` under ``policy`` (``time_step -> action``)."""
    ts = env.reset()
    physics = env.physics
    x0 = physics.torso_x()
    end = physics.course_end()
    ret, steps, passed = 0.0, 0, False
    while True:
        ts = env.step(policy(ts))
        ret += ts.reward
        steps += 1
        passed = passed or physics.torso_x() >= end
        if ts.last():
            break
    fell = ts.discount == 0.0
    return EpisodeResult(
        ret=float(ret),
        steps=steps,
        time=float(physics.time()),
        distance=physics.torso_x() - x0,
        ending="fell" if fell else "time_limit",
        passed_end=passed,
    )
