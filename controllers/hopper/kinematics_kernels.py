"""The jointed leg's centre of mass from its sensors as a compiled kernel
(:meth:`controllers.hopper.kinematics.LegKinematics.com`): near every apex the controller
needs it each control call, and the Python arithmetic costs a few microseconds a call.
The kernel is that arithmetic, in the same order (the same bits;
``tests/test_estimator.py`` checks it against its ``py_func``). Units: m, m/s, rad, kg.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def sole_xz(joint_pos, body_pos, design):  # pragma: no cover - compiled
    """The sole's position (x, z, m): ``joint_pos`` hip, upper spring, knee, lower spring
    (rad, m), ``body_pos`` the hip's x, z (m), ``design`` as :func:`com_state`'s."""
    hip, upper_comp, knee, lower_comp = joint_pos[0], joint_pos[1], joint_pos[2], joint_pos[3]
    lu = design[0] - upper_comp
    ll = design[1] - lower_comp
    x = body_pos[0] + lu * math.sin(hip) + ll * math.sin(hip - knee)
    z = body_pos[1] - lu * math.cos(hip) - ll * math.cos(hip - knee)
    return x, z


@njit(cache=True)
def com_state(joint_pos, joint_vel, body_pos, body_vel, design):  # pragma: no cover
    """Centre of mass (x, z) and velocity (vx, vz) of the leg: ``joint_pos``/``joint_vel``
    hip, upper spring, knee, lower spring (rad, m; rad/s, m/s); ``body_pos``/``body_vel``
    the hip's x, z (m, m/s); ``design``: upper length, lower length, foot radius (m), the
    lumped masses at the hip, knee and foot centre (kg)."""
    hip, upper_comp, knee, lower_comp = joint_pos[0], joint_pos[1], joint_pos[2], joint_pos[3]
    dhip, upper_rate, dknee, lower_rate = joint_vel[0], joint_vel[1], joint_vel[2], joint_vel[3]
    lu = design[0] - upper_comp
    ll = design[1] - design[2] - lower_comp
    sin_u, cos_u = math.sin(hip), math.cos(hip)  # thigh direction
    sin_l, cos_l = math.sin(hip - knee), math.cos(hip - knee)  # shank direction
    kx, kz = lu * sin_u, -lu * cos_u
    kvx, kvz = -upper_rate * sin_u + lu * cos_u * dhip, upper_rate * cos_u + lu * sin_u * dhip
    w = dhip - dknee
    fx, fz = kx + ll * sin_l, kz - ll * cos_l
    fvx = kvx - lower_rate * sin_l + ll * cos_l * w
    fvz = kvz + lower_rate * cos_l + ll * sin_l * w
    mh, mk, mf = design[3], design[4], design[5]
    M = mh + mk + mf
    return (
        body_pos[0] + (mk * kx + mf * fx) / M,
        body_pos[1] + (mk * kz + mf * fz) / M,
        body_vel[0] + (mk * kvx + mf * fvx) / M,
        body_vel[1] + (mk * kvz + mf * fvz) / M,
    )
