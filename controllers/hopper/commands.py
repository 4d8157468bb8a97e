"""The joint command of each phase of the hopping leg's controller
(:mod:`controllers.hopper.phases`): servo set-points, gains and forces, and the knee fold
of a flight. Units: rad, N, N m, m."""

from __future__ import annotations

from controllers.hopper import fold_kernels
from leg_sim.sim import JointCommand


def set_command(c: JointCommand, g, ph: str, value: float, thrust: float) -> None:
    """Servo set-points and ``g`` (:class:`PhaseGains`) gains in ``c`` for phase ``ph``
    (actuator order hip, knee, thrust):
    ``value`` the thrust in stance, the knee fold in IIa, the hip target after;
    ``thrust`` (N) the thrust ramping out in flight."""
    f, t, kp, kd = c.force, c.target, c.kp, c.kd
    f[:] = 0.0
    t[:] = 0.0
    kp[:] = 0.0
    kd[:] = 0.0
    # knee: straight (target 0) unless folding in IIa
    kp[1], kd[1] = g.knee_kp, g.knee_kd
    if ph == "I":
        f[1] = -g.knee_hold  # press the straight knee onto its stop; hip free
        f[2] = value  # thrust
        c.changed()
        return
    f[2] = thrust
    if ph == "IIa":
        kp[0], kd[0] = g.hip_kp, g.hip_kd  # thigh to vertical
        t[1] = value
    else:
        kp[0], kd[0] = g.hip_kp, g.hip_kd
        t[0] = value
        if ph == "III":
            f[1] = -g.knee_hold
    c.changed()


def fold_clear(terrain_map, kinematics, g, o) -> bool:
    """May the knee fold? Folding swings the foot back: with a known course
    (``terrain_map``, None: blind), wait until the sole (from ``kinematics`` and the
    observation ``o``) is above the terrain behind it (a riser behind the foot on the way
    down: the highest ground just before the edges within the shank's length behind the
    sole), by the gains' ``g`` leg clearance (compiled:
    :func:`controllers.hopper.fold_kernels.fold_clear`)."""
    if terrain_map is None or terrain_map.edges.size == 0:
        return True
    return fold_kernels.fold_clear(
        o.joint_pos, o.body_pos, kinematics.design, terrain_map.edges, terrain_map.sides,
        g.leg_clearance,
    )  # fmt: skip


def fold_for(terrain_map, g, x: float) -> float:
    """Knee fold (rad) for the flight after a liftoff at hip ``x`` (m): the full fold with a
    rise up to 1 m ahead or a stair edge within 0.3 m, the small level fold elsewhere
    (compiled: :func:`controllers.hopper.fold_kernels.fold_for`)."""
    if terrain_map is not None and fold_kernels.fold_for(
        terrain_map.edges, terrain_map.sides, float(x), 0.3, 1.0
    ):
        return g.fold_angle
    return g.fold_angle_level
