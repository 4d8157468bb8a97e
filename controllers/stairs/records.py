"""The record of one planned hop (:class:`HopRecord`): what the planner decided and what the
phase controller then measured. Units: m, m/s, rad, J, s, N."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class HopRecord:
    """One apex-to-apex hop as the controller saw it (m, m/s, rad, J, s)."""

    apex_time: float
    apex_x: float
    apex_height: float  #: above the current ground
    speed: float
    ground: float  #: current ground height (m, absolute)
    landing_ground: float  #: assumed landing ground height (absolute)
    target_apex: float
    target_speed: float
    alpha: float
    energy_input: float
    predicted_apex: float  #: template (raw) next apex above the landing ground
    predicted_speed: float
    fitted_apex: float  #: template + residual fit (what the fitted template predicts)
    fitted_speed: float
    feasible: bool
    message: str
    predicted_foothold_x: float = math.nan  #: where the plan puts the foot (m)
    touchdown_angle: float = math.nan  #: measured leg angle at touchdown
    foothold_x: float = math.nan
    foothold_ground: float = math.nan
    measured_apex: float = math.nan  #: next apex above the actual landing ground
    measured_speed: float = math.nan
    ballistic_apex: float = math.nan  #: next apex predicted from the liftoff state (m)
    ballistic_speed: float = math.nan
    thrust: float = 0.0  #: thrust commanded from the bottom of stance (N)
    saturated: bool = False  #: the stance asked the thrust for more than its limit
    replanned: bool = False  #: planned again at the apex (the flight left the liftoff plan)
    #: planned from a flight drifting backwards (its forward speed, ``speed``, clipped at 0)
    drifting_back: bool = False
    thrust_work: float = math.nan  #: the thrust's work as the stance model reckons it (J)
    bottom_compression: float = math.nan  #: the upper spring's sensed compression at the bottom (m)
    loss_impact: float = math.nan  #: the foot impact's loss estimate at touchdown (J)
    loss_damping: float = math.nan  #: the dampers' loss estimate (J)
    #: template energy change from this apex to the ballistic apex after the stance (J)
    delivered_energy: float = math.nan
    model_energy: float = math.nan  #: the calibrated model's estimate of it (J)
    phases: list[str] = field(default_factory=list)

    def fall_time(self, apex: float, ground: float, l0: float, gravity: float) -> float:
        """Time (s) from an apex ``apex`` (m above ``ground``, m) to this plan's touchdown
        (its landing ground and angle, the straight leg ``l0`` m long; ``gravity`` m/s^2)."""
        drop = apex - l0 * math.sin(self.alpha)
        drop -= self.landing_ground - ground
        return math.sqrt(2.0 * max(drop, 0.0) / gravity)
