"""The running controller's settings (:class:`RunGait`), in one place.

Running is a walking gait's phase machine with other timing and a different energy and
touchdown policy, so :class:`RunGait` extends :class:`~controllers.walker.params.WalkGait`
(the swing path, servos and torso PD fields keep their meaning) with the running
template's targets and the stance thrust's energy loop.

The target. The SLIP template of the biped (80 kg, 14 kN/m, l0 = 1 m) running at 3 m/s
with its apex at 1.0 m touches down at 69.5 deg, 0.114 s after the apex (the running
deadbeat without energy input, :func:`controllers.deadbeat.running.running_deadbeat`).

What was measured (flat ground, 3 m/s, seed 0). A step (stance and flight) takes about
0.46 s, so each leg is off the ground for about 0.69 s (a stance and two flights).
With ``swing_time`` = 0.40 s the swinging leg passed under the hip early and straightened
while the other leg was at the bottom of its stance: its foot struck the ground (double
support 0.73 in 4 s). ``swing_time`` = 0.60 s with the knee folded from 0.3 to 0.65 of
it passes the leg under the hip at about the other leg's mid-stance. With the walking
controller's pitch PD (300, 40) the torso pitched up to 0.5 rad in flight and the run
fell in 4 s; (1500, 150) holds 0.028 rad rms, and leaving the swing hip's reaction to
the PD (``swing_share`` = 0) did better than cancelling it (0.09 rad rms at 1). The
learned apex miss at 0.3 per apex oscillated at 2.5 m/s (fell at 3.6 s), none left 1.3
cm apex error at 3 m/s; 0.1 runs 2.5, 3.0 and 3.5 m/s (6 mm at 3 m/s). At 2.0 m/s the run
falls within 4 s (the swing timing is the 3 m/s one; :data:`SLOW_RUN` holds it). (Those
were measured with the thrust an ideal force source.)

The thrust on the leg's series ball screw (its nut servoed to thrust / k1, k1 = 28 kN/m,
74 kg of rotor reflected to the nut). The same settings (bias 300 N, 10 N/J) fell at 2.5
m/s on 3 of 4 seeds (an apex height/speed swing of +-4 cm growing in the first 4 s) and
at 3 m/s one touchdown in 14 s bounced (the foot unloaded 10 ms after landing, so a leg
landed twice in a row). The bias the loop learns is about 180 N on either thrust, so
starting there removes the start's transient; with 10 N/J 2.5 m/s still fell on 3 of 4
seeds, 5-7 N/J runs all of them, and 6 N/J keeps every 3 m/s touchdown clean (seeds
0-3, 14 s: 31 strides, flight 0.47, no double support, pitch 0.027 rad rms, apex error
7.7 mm / 0.035 m/s, template miss 11 mm; 2.5 m/s: 20-22 mm / 0.10-0.11 m/s at the 1.0 m
apex, 2.3 mm / 0.014 m/s at the 1.025 m it now runs at (:data:`APEX_BLEND_SPEEDS`);
3.5 m/s: 3.3 mm / 0.009 m/s). Cost of transport 0.25-0.27 (0.13-0.16 with the force source: the
screw's motors are counted now). At 10 N/J a longer ``thrust_ramp`` (0.04-0.1 s) left
2.5 m/s falls (1-2 of 4 seeds) and a 3 m/s bounce (1 of 4); at 7 N/J, 0.03 s ran as well
as the 20 ms kept here. ``thrust_max`` is the nut's travel (0.1 m) times k1 less a
margin; the runs' pushes stay under 350 N (12 mm of nut, 0.6 m/s on the 20 ms ramp, the
screw's no-load speed 2.63 m/s; seed 0 at 2.5-3.5 m/s).

The brake and a push (3 m/s, flat, 20 N s forward over 0.1 s). The thrust was floored at
0 N, so an apex with too much energy could shed it only through the losses, while the
deadbeat planned for the stance taking up to ``energy_step``: after a push the apexes rose
(4 cm after a mid-stance push) and a push in late flight ended the run (at 5.0, 8.2 and
8.68 s, seed 0: the angle pinned at ``alpha_step`` a stride, the apex climbing past 1.1
m). Now the nut retracts under the stance load when the apex has too much energy (down to
``-brake_max``: negative work, the leg giving on its way up), the deadbeat is asked for
the energy the thrust will change (``thrust_work`` = 0.07 J/N beyond the bias, from the
measured apex energy steps: 0.06 J/N pushing, 0.09 braking), and the angle may move
``alpha_step_far`` a stride while the apex energy is 30 J or more off (``alpha_step`` =
0.1 everywhere lost 2.5 m/s on seed 3: a rotor touched at 5.3 s); a push in flight has
the angle planned again in the descent (:class:`~controllers.walker.running.RunController`).
A mid-stance push after 8 s then recovers in 2 strides at 3 and 3.5 m/s (seeds 0-3; 3
before, seeds 0-1), pushes at 12 phases over a stride (8.20-8.73 s, flight and stance,
seed 0) in 2-4 (those at 8.20, 8.28 and 8.68 s fell before), backward ones (-20 N s) in
3; at 2.5 m/s a mid-stance push took 2, 5, 5 and 7 strides (seeds 0-3) at the 1.0 m
apex, whose unpushed apex speed swung 0.107 m/s rms, the recovery band's own size; at
the 1.025 m apex it takes 2 on seeds 0-7, and the unpushed runs read 0.

Units: J, rad, m, s, N m/rad, N m s/rad, N, N/J, J/N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from controllers.walker.params import WalkGait
from leg_sim.validation import check_real


@dataclass(frozen=True)
class RunGait(WalkGait):
    """What the running controller does (the :class:`WalkGait` fields as there).

    Targets: ``apex_height`` (m, the hip above the ground at the flight's apex) and
    ``run_speed`` (m/s, the forward speed there); each apex's touchdown angle is the
    running deadbeat's for ``apex_height`` less the learned miss (``apex_residual_gain``
    in [0, 1]: the weight per apex of the template's latest miss of the next apex height),
    at most ``alpha_step`` (rad) from the angle that the last apex planned.

    Energy: from the stance's mid-point (the sole under the hip) to liftoff the thrust
    pushes ``thrust_bias + thrust_gain (E* - E_apex)`` (N, capped at ``thrust_max``,
    ramped in over ``thrust_ramp``) with E = m g y + m v^2 / 2 at the apex; the bias
    learns ``thrust_learn`` (N/J) of each apex's deficit. Below, the thrust goes down to
    ``-brake_max`` (N: the nut retracting under the load sheds energy); the deadbeat plans
    with ``thrust_work`` (J/N) times the thrust beyond the bias as the stance's energy
    change, and while an apex is 30 J or more off the angle may move ``alpha_step_far``.
    """

    apex_height: float = 1.0
    run_speed: float = 3.0
    apex_residual_gain: float = 0.1
    alpha_step: float = 0.05
    alpha_step_far: float = 0.10
    thrust_learn: float = 2.0
    swing_time: float = 0.60
    clearance: float = 0.25
    knee_rise: float = 0.30
    energy_step: float = 80.0
    knee_fall: float = 0.35
    thrust_bias: float = 180.0
    thrust_gain: float = 6.0
    thrust_max: float = 2700.0
    thrust_ramp: float = 0.02
    pitch_kp: float = 1500.0
    pitch_kd: float = 150.0
    brake_max: float = 2700.0
    thrust_work: float = 0.07

    def __post_init__(self) -> None:
        super().__post_init__()
        check_real("apex_height", self.apex_height, lo=0.8, hi=1.3)
        check_real("run_speed", self.run_speed, lo=0.5, hi=6.0)
        check_real("apex_residual_gain", self.apex_residual_gain, lo=0.0, hi=1.0)
        check_real("alpha_step", self.alpha_step, lo=0.0, hi=0.5)
        check_real("alpha_step_far", self.alpha_step_far, lo=0.0, hi=0.5)
        check_real("thrust_learn", self.thrust_learn, lo=0.0, hi=1e3)
        check_real("energy_step", self.energy_step, lo=0.0, hi=1000.0)
        check_real("brake_max", self.brake_max, lo=0.0, hi=1e5)
        check_real("thrust_work", self.thrust_work, lo=0.0, hi=1.0)


#: The slow run (apex height m, swing time s): held from 1.2 to 2.5 m/s. With the
#: default 1.0 m and 0.6 s the run falls below 2.5 m/s: its touchdown angle steepens with
#: less speed (74 deg at 2 m/s, 69.5 at 3), so the fall from the apex to touchdown, and
#: with it the time each leg has for its swing, shrinks, and the swinging foot struck
#: the ground. A higher apex gives that time back. Measured (flat, 12 s, seeds 0-2, the
#: rest of RunGait's defaults): (1.05, 0.7) runs at 1.5, 1.7, 2.0 and 2.5 m/s (no double
#: support, pitch 0.015-0.028 rad rms, apex speed error 0.015-0.10 m/s rms), at 1.2 m/s
#: a rotor touched at 6.9 s (seed 0); (1.07, 0.75) ran at 1.2 and 1.35 m/s (seed 0,
#: 10 s); (1.03, 0.65) fell at 1.5 m/s; (1.0, 0.6) fell at 1.7 and 2.0 m/s.
SLOW_RUN = (1.05, 0.70)
#: The speeds (m/s) between which the swing time blends from the slow run's to the
#: default run's, and those the apex height blends over. The apex blends on to 3 m/s:
#: at 2.5 m/s the default 1.0 m left each leg's flight short and the apex wandering
#: (seeds 0-7, 14 s: 21 mm and 0.107 m/s rms about the target, the unpushed runs' own
#: swing as wide as a push's recovery band); at 1.02-1.04 m it held 4.1-2.0 mm and
#: 0.025-0.010 m/s, at 1.01 m 10.7 mm and 0.056 m/s. With 1.03 m at every speed 3.5 m/s
#: fell (0 of 4), so from 3 m/s on the apex stays the default's. At 2.5 m/s the blend's
#: 1.025 m costs torso pitch (0.052 rad rms against 0.027) and some cost of transport
#: (0.29 against 0.26), seeds 0-3.
BLEND_SPEEDS = (2.0, 2.5)
APEX_BLEND_SPEEDS = (2.0, 3.0)


def _blend(slow: float, own: float, speed: float, speeds: tuple[float, float]) -> float:
    """``slow`` at ``speeds[0]`` (m/s) and below, ``own`` at ``speeds[1]`` and above
    (exactly), linear in ``speed`` between."""
    lo, hi = speeds
    w = (speed - lo) / (hi - lo)
    if w >= 1.0:
        return own
    return slow + max(w, 0.0) * (own - slow)


def run_gait_for_speed(gait: RunGait, speed: float) -> RunGait:
    """``gait`` asked to run at ``speed`` (m/s): the slow run's apex height and swing
    time (:data:`SLOW_RUN`) at the low end, ``gait``'s own above
    :data:`APEX_BLEND_SPEEDS` and :data:`BLEND_SPEEDS`, linear in the speed between."""
    height = _blend(SLOW_RUN[0], gait.apex_height, speed, APEX_BLEND_SPEEDS)
    swing = _blend(SLOW_RUN[1], gait.swing_time, speed, BLEND_SPEEDS)
    return replace(gait, run_speed=speed, apex_height=height, swing_time=swing)
