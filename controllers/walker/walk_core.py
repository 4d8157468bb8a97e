"""The walking controller's compiled control period (:class:`CompiledWalk`, mixed into
:class:`~controllers.walker.controller.WalkController`): its ``act`` through
:func:`controllers.walker.walk_kernel.walk_core` between phase events (on the flat walk
~10 us a control call, the events' Python included, where the Python took ~45 us).

The controller's Python attributes stay the truth. The kernel reads them from one state
array (:data:`~controllers.walker.walk_kernel.N_STATE` slots, then the gait's and the
geometry's numbers, rewritten whenever ``gait`` is another object), loaded
(:meth:`CompiledWalk._core_load`) after ``reset`` and after every period with a phase
event: the events (a liftoff, a VLO, a touchdown) run in Python
(:meth:`WalkController._advance_phases`), and nothing else changes that state between
them. Code that does (a hook changing a leg's record, the ground's footholds or the
energy goal outside an event) must call ``_core_load`` after it. What the kernel changes
(the swing phases, each nut's last offset, when a swinging sole passed its riser) is
written back every period. A controller whose phase, swing, stance or nut methods are not
the walking controller's own (a subclass, a probe patching one), or whose ground is not a
:class:`~controllers.walker.climb.VirtualGround`, runs the Python: the reference
``tests/test_walk_core.py`` checks the kernel against, to the bit.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.walker import walk_kernel as K
from controllers.walker.climb import VirtualGround
from controllers.walker.swing import HIP_LIMIT, RATE_STEP
from controllers.walker.swing_path import PHASES
from controllers.walker.walk_kernel import CROSSED, CROSSED_FLAG, walk_core
from leg_sim.biped_robot import BipedObservation
from leg_sim.rollout_types import JointCommand

#: The methods the kernel stands for (a controller overriding one runs the Python).
CORE_METHODS = ("reset", "act", "_advance_phases", "_offset", "_swing", "_swing_inputs",
                "_swing_targets", "_swing_joints", "_anchored_start", "_stance",
                "_thrust_command", "_ground_offset")  # fmt: skip
#: The phase names by kernel code, and their codes.
NAMES = (*PHASES, "stance")
CODES = {name: code for code, name in enumerate(NAMES)}


class CompiledWalk:
    """The compiled ``act`` of the walking controller (see the module doc)."""

    #: Whether the walking controller's own ``act`` runs compiled (False: the Python).
    compiled_core = True

    def _core_setup(self, own: bool, constants: tuple[float, float, float]) -> None:
        """Ready the kernel's arrays; ``own``: the core methods are the walking
        controller's; ``constants``: its stance knee (rad) and screw servo gains (N/m,
        N s/m). The kernel writes the command's rows through its ``block`` (the one array
        the drives read)."""
        self._core_constants = constants
        self._core_on = bool(self.compiled_core and own and self._compiled_swing
                             and type(self.ground) is VirtualGround)  # fmt: skip
        cmd: JointCommand = self.command
        self._core_cmd = cmd.block
        #: The kernel's state, then its parameters (:func:`~controllers.walker.
        #: walk_kernel.walk_core`'s ``st``).
        self._core_state = np.zeros(K.N_STATE + K.N_PARAMS)
        self._core_gait = None
        self._core_knots = np.zeros((2, 1))
        #: The code of the phases last mirrored (-1: mirror now; None: load first).
        self._core_code: int | None = None

    def _core_params(self) -> None:
        """The parameter array for the gait now."""
        g, geo = self.gait, self.geometry
        self._core_state[K.N_STATE :] = [
            g.pitch_kp, g.pitch_kd, g.swing_share, g.load, g.hip_kp, g.hip_kd, g.knee_kp,
            g.knee_kd, 1.0 if g.rotor_feedforward else 0.0, g.swing_time, g.knee_rise,
            g.knee_fall, g.stair_knee_rise, g.stair_knee_fall, g.stair_margin,
            g.thrust_bias, g.thrust_gain, g.thrust_max, g.thrust_ramp, geo.thigh,
            geo.shank, geo.hip_rotor_inertia, geo.knee_rotor_inertia, geo.upper_stiffness,
            self._fold, self._stair_fold, *self._core_constants, RATE_STEP, HIP_LIMIT, 2.0,
        ]  # fmt: skip
        self._core_gait = g

    def _core_load(self) -> None:
        """The state array from the controller's and its ground's attributes."""
        ground = self.ground
        if ground.feet:  # (none before ``reset``: no knots, as ``line`` has none)
            self._core_knots = ground.knot_arrays()
        landing = ground.landing(self.alpha)
        riser = [math.nan if r is None else r for r in self._riser]
        self._core_state[: K.N_STATE] = [
            *(CODES[p] for p in self.phases), *(1.0 if p else 0.0 for p in self._past_vlo),
            *self._push_start, *self._lift_time, *self._lift_angle,
            *(f[0] for f in self._lift_foot), *(f[1] for f in self._lift_foot),
            *(1.0 if s else 0.0 for s in self._stair_lift), *riser,
            *(0.0 if r is None else 1.0 for r in self._riser), *self._crossed,
            *ground.foot_height, *ground._brake, *ground._touch_time,
            *(lift[0] for lift in ground._lift), *(lift[1] for lift in ground._lift),
            *ground.last_offset, self._vlo_energy, self.planner.energy_goal, ground.brake,
            0.0 if ground.terrain is None else 1.0, math.pi / 2 - landing[0], landing[1],
            ground.limit, ground.raise_limit, ground.retract_time, ground.brake_time,
        ]  # fmt: skip
        self._core_code = -1

    def _core_act(self, obs: BipedObservation) -> JointCommand:
        """``act`` through the kernel: a period with a phase event runs the events in
        Python first."""
        self._obs = obs
        if self.gait is not self._core_gait:
            self._core_params()
        if self._core_code is None:  # (an ``act`` before any ``reset``)
            self._core_load()
        st, cmd = self._core_state, self._core_cmd
        args = (obs.time, obs.left_force, obs.right_force, obs.joint_pos, obs.joint_vel,
                obs.body_pos, obs.body_vel, obs.pitch_state, st)  # fmt: skip
        code, left, right = walk_core(*args, self._core_knots, cmd, True)
        if code < 0:
            self._advance_phases(obs)
            self._core_load()  # (the knots may be new)
            code, left, right = walk_core(*args, self._core_knots, cmd, False)
        self.ground.last_offset = [left, right]
        if code & CROSSED_FLAG:
            self._crossed[:] = st[CROSSED : CROSSED + 2].tolist()
            code -= CROSSED_FLAG
        if code != self._core_code:
            self._core_code = code
            phases = self.phases
            phases[0], phases[1] = NAMES[code & 3], NAMES[code >> 2]
            self.phase = f"{phases[0]}/{phases[1]}"
        command = self.command
        command.changed()
        return command
