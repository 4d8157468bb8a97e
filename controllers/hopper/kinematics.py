"""Where the jointed leg's parts are, from what the robot senses (its joint encoders and
the torso estimate) and its design data (``LegParams``): straight-leg length and angle,
the sole position, the centre of mass and its velocity. Units: m, m/s, rad."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from controllers.hopper.kinematics_kernels import com_state, sole_xz


class LumpedMasses(NamedTuple):
    """The leg's masses (kg) lumped at three points, as its design places them."""

    hip: float  #: m1 and half the segments (the thigh)
    knee: float  #: m2 and the other half (the shank)
    foot: float  #: m3, at the foot centre


def lumped_masses(leg) -> LumpedMasses:
    """:class:`LumpedMasses` of a ``LegParams`` (kg)."""
    half = 0.5 * leg.segment_mass
    return LumpedMasses(leg.m1 + half, leg.m2 + half, leg.m3)


class LegKinematics:
    """Planar kinematics of the leg (hip, upper spring, knee, lower spring joints).

    The masses sit at the hip (m1 and half the segments), the knee (m2 and the shank's
    half) and the foot centre (m3), as the leg's design places them.
    """

    def __init__(self, leg) -> None:
        self.leg = leg
        self.masses = lumped_masses(leg)
        mh, mk, mf = self.masses
        #: Hip minus CoM height (m) with the straight leg vertical: the template's point
        #: mass is the hip, its flight is the CoM's, so apex heights are CoM + this offset.
        self.hip_offset = (mk * leg.upper_length + mf * (leg.l0 - leg.foot_radius)) / (mh + mk + mf)
        #: What :meth:`com` (and the fold check) needs: upper, lower length, foot radius
        #: (m), the masses (kg).
        self.design = np.array(
            [leg.upper_length, leg.lower_length, leg.foot_radius, mh, mk, mf], dtype=float
        )

    def geometry(self, o) -> tuple[float, float]:
        """Straight-leg length (m) and angle from the horizontal (rad), from the joints."""
        length = self.leg.l0 - o.joint_pos[1] - o.joint_pos[3]
        return length, math.pi / 2 - o.joint_pos[0]

    def foot_xz(self, o) -> tuple[float, float]:
        """Sole position from the torso estimate and the joint angles (m; the compiled
        :func:`controllers.hopper.kinematics_kernels.sole_xz`)."""
        return sole_xz(o.joint_pos, o.body_pos, self.design)

    def com(self, o) -> tuple[float, float, float, float]:
        """Centre of mass (x, z) and velocity (vx, vz) from the torso estimate and the joints.

        The masses sit at the hip (m1 and the thigh), knee (m2 and the shank) and foot
        centre (m3), as the leg's design places them (LegParams); the arithmetic is the
        compiled :func:`controllers.hopper.kinematics_kernels.com_state`.
        """
        return com_state(o.joint_pos, o.joint_vel, o.body_pos, o.body_vel, self.design)
