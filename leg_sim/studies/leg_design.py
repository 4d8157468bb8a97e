"""Leg designs other than ``models/leg.xml``'s, as edits of its MJCF before compiling.

A :class:`LegDesign` names only what it changes (``None`` keeps the robot file's value),
so the robot file stays the one place the leg's parameters live. It is a frozen,
hashable dataclass: it can be pickled to a worker process and used as a cache key (the
controller's stance calibration is made once per design and process).

Units: N/m (stiffness), kg (masses), N (thrust force limit), m (screw lead); the
current scales are factors.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from leg_sim.validation import InputError, check_real


def series_split(series_stiffness: float, ratio: float) -> tuple[float, float]:
    """(k1, k2) with ``k1 / k2 = ratio`` and ``k1 k2 / (k1 + k2) = series_stiffness`` (N/m)."""
    ks = check_real("series_stiffness", series_stiffness, lo=0.0, lo_open=True)
    r = check_real("ratio", ratio, lo=0.0, lo_open=True)
    return ks * (1.0 + r), ks * (1.0 + r) / r


def _scale_inertial(body, mass: float) -> None:
    """Set the body's mass, its inertia scaled with it (the same shape, another mass)."""
    inertial = body.inertial
    old = float(inertial.mass)
    inertial.mass = mass
    if inertial.diaginertia is not None:
        inertial.diaginertia = [float(v) * mass / old for v in inertial.diaginertia]


def _scale_current_limit(actuator, scale: float) -> None:
    """Multiply a dcmotor's current limit (its ``saturation``'s second entry, A) by
    ``scale``: its peak force or torque scales with it."""
    saturation = actuator.saturation
    if saturation is None and actuator.dclass is not None:
        saturation = actuator.dclass.dcmotor.saturation
    if saturation is None:
        raise InputError(f"actuator {actuator.name!r} has no dcmotor saturation to scale.")
    values = [float(v) for v in saturation]
    values[1] *= scale  # the other entries kept as the class sets them
    actuator.saturation = values


@dataclass(frozen=True)
class LegDesign:
    """The leg's design changes: upper/lower spring stiffness ``k1``/``k2`` (N/m), knee
    mass ``m2`` and foot mass ``m3`` (kg), the thrust's force limit (N: the screw's nut
    travel each way becomes it / k1; the screw motor's peak force still bounds it), the
    ball screw's ``screw_lead`` (m of nut travel per rotor turn), and factors on the
    current limit (so the peak force or torque) of the screw's motors
    (``screw_current_scale``) and of the hip and knee motors (``joint_current_scale``)."""

    k1: float | None = None
    k2: float | None = None
    m2: float | None = None
    m3: float | None = None
    thrust_force_limit: float | None = None
    screw_lead: float | None = None
    screw_current_scale: float | None = None
    joint_current_scale: float | None = None

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if value is not None:
                check_real(f"LegDesign.{name}", value, lo=0.0, lo_open=True, hi=1e7)

    @property
    def is_nominal(self) -> bool:
        """True when nothing is changed."""
        return all(v is None for v in asdict(self).values())

    def changes(self) -> dict:
        """The changed fields by name (for manifests and tables)."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    def __call__(self, root) -> None:
        """Apply the design to a ``dm_control.mjcf`` tree holding the leg (in place)."""

        def find(kind: str, name: str):
            el = root.find(kind, name)
            if el is None:
                raise InputError(f"the model has no {kind} named {name!r}; is it the leg?")
            return el

        spring = find("tendon", "upper_spring_k1")
        if self.k1 is not None:
            spring.stiffness = self.k1
        if self.k2 is not None:
            find("joint", "lower_spring").stiffness = self.k2
        if self.m2 is not None:
            _scale_inertial(find("body", "knee"), self.m2)
        if self.m3 is not None:
            _scale_inertial(find("body", "foot"), self.m3)
        if self.thrust_force_limit is not None:
            travel = self.thrust_force_limit / float(np.atleast_1d(spring.stiffness)[0])
            find("joint", "thrust_screw").range = [-travel, travel]
        if self.screw_lead is not None:
            find("actuator", "thrust").gear = [2.0 * math.pi / self.screw_lead]
        if self.screw_current_scale is not None:
            _scale_current_limit(find("actuator", "thrust"), self.screw_current_scale)
        if self.joint_current_scale is not None:
            for name in ("hip", "knee"):
                _scale_current_limit(find("actuator", name), self.joint_current_scale)


__all__ = ["LegDesign", "series_split"]
