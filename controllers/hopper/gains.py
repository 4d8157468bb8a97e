"""Targets and joint-level gains of the jointed leg's phase controller
(:mod:`controllers.hopper.phases`)."""

from __future__ import annotations

from dataclasses import dataclass

from leg_sim.validation import check_positive, check_real


@dataclass(frozen=True)
class PhaseGains:
    """Targets and joint-level gains.

    ``target_apex`` (m above the landing ground) and ``target_speed`` (m/s) of every
    apex; hip/knee PD gains (N m/rad, N m s/rad); ``screw_kp``/``screw_kd`` (N/m,
    N s/m) the thrust screw's servo about its planned nut motion (on the ~74 kg the
    rotor reflects to the nut: about 64 rad/s, its velocity loop's time constant 5 ms);
    ``knee_hold`` (N m) pushes the
    straight knee into its stop in stance and phase III; ``fold_angle`` (rad) of the
    knee in IIa where stair edges lie ahead, ``fold_angle_level`` (rad) elsewhere (a
    small fold swings and settles faster); ``vertical_tol`` (rad) thigh angle ending
    IIa; ``straight_tol`` (rad) knee angle ending IIb; ``touch_force`` (N)
    touchdown/liftoff threshold;
    ``nosing_margin`` (m) clearance of the foothold from any stair edge;
    ``leg_clearance`` (m) the straight leg must keep above a nosing it passes over at
    touchdown; ``fit_gain`` weight of each hop in the residual fit (0 disables it);
    ``refractory`` (s) after liftoff during which foot contact (the foot bouncing off
    the ground) is not a touchdown; ``brush_time`` (s): a contact that ends sooner after
    its touchdown is a brush (the foot clipping a nosing on its way down), not a stance:
    the landing's plan stands and the leg waits for its touchdown (stances last 0.19 s
    or more on the built-in courses, brushes 20-25 ms).
    """

    target_apex: float = 1.1
    target_speed: float = 1.0
    hip_kp: float = 10000.0
    hip_kd: float = 400.0
    knee_kp: float = 3000.0
    knee_kd: float = 80.0
    knee_hold: float = 20.0
    screw_kp: float = 3.0e5
    screw_kd: float = 1.5e4
    fold_angle: float = 1.4
    fold_angle_level: float = 0.5
    vertical_tol: float = 0.08
    straight_tol: float = 0.03
    touch_force: float = 10.0
    nosing_margin: float = 0.06
    leg_clearance: float = 0.08
    fit_gain: float = 0.5
    refractory: float = 0.03
    brush_time: float = 0.05

    def __post_init__(self):
        check_real("target_apex", self.target_apex, lo=0.3, hi=3.0)
        check_real("target_speed", self.target_speed, lo=0.0, hi=6.0)
        for f in ("hip_kp", "hip_kd", "knee_kp", "knee_kd", "screw_kp", "screw_kd"):
            check_positive(f, getattr(self, f))
        check_real("knee_hold", self.knee_hold, lo=0.0, hi=1e3)
        check_real("fold_angle", self.fold_angle, lo=0.0, hi=3.0)
        check_real("fold_angle_level", self.fold_angle_level, lo=0.0, hi=3.0)
        check_positive("vertical_tol", self.vertical_tol)
        check_positive("straight_tol", self.straight_tol)
        check_positive("touch_force", self.touch_force)
        check_real("nosing_margin", self.nosing_margin, lo=0.0, hi=1.0)
        check_real("leg_clearance", self.leg_clearance, lo=0.0, hi=1.0)
        check_real("fit_gain", self.fit_gain, lo=0.0, hi=1.0)
        check_real("brush_time", self.brush_time, lo=0.0, hi=1.0)
