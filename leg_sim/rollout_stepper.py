"""The rollout loop's stage that runs the physics between two control calls (``advance``),
with the contact interrupt, for any :class:`leg_sim.robot_spec.RobotSpec`."""

from __future__ import annotations

from collections.abc import Callable

import mujoco

from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_types import RolloutConfig


def make_stepper(
    spec: RobotSpec,
    cfg: RolloutConfig,
    near: list[int],
    fault: Callable[[mujoco.MjModel, mujoco.MjData], None] | None,
) -> Callable[[], int]:
    """``advance()``: run the physics steps up to the next control call and return how many.

    Normally ``control_substeps`` steps, the sensors computed on the last one only (MuJoCo's
    ``mjDSBL_SENSOR`` over the others: the rollout reads the sensors between control calls
    only, and a sensor reads the state of the step it is computed on; see
    :func:`sensors_skippable`). Contact interrupt: while the body
    falls and a foot off the ground is within about one control period of it, one step at
    a time until that foot's force reaches ``interrupt_force`` (the controller is then
    called early). Which feet to watch is ``near[0]`` (a mask, one bit per foot), which the
    detector leaves after each period (:func:`leg_sim.rollout_kernels.near_feet`). With
    ``fault``, it is called before every step (steps one at a time, sensors on), under
    the same contact interrupt: until ``fault`` first changes the state, the run is the
    one without it, bit for bit (a walk pushed at 15 s walks as the unpushed one until
    then; the interrupt once watched every foot off the ground under a fault, and a
    pushed walk's VLOs came up to 2.5 ms apart from the unpushed walk's seconds before
    the push).
    """
    m, d = spec.model, spec.data
    sd = d.sensordata
    step = mujoco.mj_step
    k = cfg.control_substeps
    irq = cfg.interrupt_force
    touch = [f.touch_adr for f in spec.feet]

    if fault is not None:
        return _fault_stepper(m, d, k, irq, touch, near, fault)

    many = len(touch) > 1

    def watch(mask: int) -> int:
        """Step one at a time until the near foot's force (with several feet: any near
        foot's) reaches the interrupt force."""
        if many:
            watched = [a for i, a in enumerate(touch) if mask >> i & 1]
            for n in range(1, k + 1):
                step(m, d)
                for b in watched:
                    if sd[b] >= irq:
                        return n
            return k
        a = touch[0]
        for n in range(1, k + 1):
            step(m, d)
            if sd[a] >= irq:
                return n
        return k

    opt = m.opt
    flags = int(opt.disableflags)
    no_sensors = flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    skip = k > 1 and no_sensors != flags and sensors_skippable(m)

    def advance() -> int:
        mask = near[0]
        if mask:
            return watch(mask)  # contact interrupt: watch the feet every step
        if not skip:
            step(m, d, k)
            return k
        opt.disableflags = no_sensors  # no one reads the sensors of the first k - 1 steps
        try:
            step(m, d, k - 1)
        finally:
            opt.disableflags = flags
        step(m, d)
        return k

    return advance


def sensors_skippable(m: mujoco.MjModel) -> bool:
    """Whether ``m``'s sensors may go uncomputed on steps whose readings no one reads: each
    reading is then a function of the step it is computed on alone (no sensor with a
    delay, an interval, a history or a plugin's state), so the readings after the last
    step and every other quantity are the same bits."""
    return bool(
        m.nsensor
        and not m.sensor_delay.any()
        and not m.sensor_interval.any()
        and not m.sensor_history.any()
        and (m.sensor_plugin < 0).all()
    )


def _fault_stepper(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    k: int,
    irq: float,
    touch: list[int],
    near: list[int],
    fault: Callable[[mujoco.MjModel, mujoco.MjData], None],
) -> Callable[[], int]:
    """``advance()`` with ``fault(m, d)`` called before every step: up to ``k`` steps, one
    at a time, sensors on, ending after the first whose force reaches ``irq`` (N) at a
    foot the contact interrupt watches (``near[0]``'s bits over ``touch``, the feet's
    touch addresses), as :func:`make_stepper`'s own steps do."""
    sd = d.sensordata
    step = mujoco.mj_step

    def advance_with_fault() -> int:
        mask = near[0]
        watched = [a for i, a in enumerate(touch) if mask >> i & 1]
        for n in range(1, k + 1):
            fault(m, d)
            step(m, d)
            for b in watched:
                if sd[b] >= irq:
                    return n
        return k

    return advance_with_fault
