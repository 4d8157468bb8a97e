"""The biped over its courses, to the course's end for 10 of 10 noise seeds and still a
walk (a third of stance in double support, the torso upright): 10 m of smooth random
ground (amplitude 2 cm, ``biped_rough``; the bumps throw in brief flights: up to 6.5 % of
the time, 0 for most seeds) and the 5 % slope up and down (``biped_slope``: 8 m up, a
landing, 8 m down) and the 8 stairs up and down (``biped_stairs``), which the walking
controller walks on its virtual ground
(:mod:`controllers.walker.climb`: the thrust screws lengthen the stance leg going up and
shorten it under load going down, a landing before a step down braking on its nut)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.deadbeat.walking import walking_target
from controllers.walker import footholds
from controllers.walker.climb import VirtualGround
from controllers.walker.footholds import FALLBACK_SLOPE, PROBE, FootholdPlanner
from controllers.walker.params import WalkGait
from leg_sim.commands.walk import walk
from leg_sim.templates.walker import WalkerParams, stride_length
from leg_sim.terrain import load_course
from leg_sim.validation import InputError


@pytest.mark.parametrize("seed", range(10))
def test_the_biped_walks_over_2_cm_rough_ground(seed):
    s = walk("biped_rough", seed=seed).summary
    assert s["status"] == "completed", s["message"]
    assert s["distance"] >= 16.0
    assert s["double_support_fraction"] > 0.2 and s["flight_fraction"] < 0.1
    assert s["torso_pitch_rms"] < 0.06


@pytest.mark.parametrize("seed", range(10))
def test_the_biped_walks_up_and_down_the_5_percent_slope(seed):
    """Measured over the 10 seeds: 43 strides at 1.23 m/s, double support 0.32-0.33,
    no flight, torso pitch rms 0.022 rad, cost of transport 0.77 (0.59 on rough
    ground): the climb's work goes through the screws."""
    s = walk("biped_slope", seed=seed).summary
    assert s["status"] == "completed", s["message"]
    assert s["distance"] >= 24.0  # the whole course: 3 m flat, 8 up, 2, 8 down, 3
    assert s["double_support_fraction"] > 0.2 and s["flight_fraction"] < 0.01
    assert s["torso_pitch_rms"] < 0.06


def test_without_the_map_the_slope_is_walked_as_flat_ground_and_the_walk_falls():
    """--blind: no map, every nut offset 0; the uphill then costs energy the flat gait
    never puts in, and the biped falls a few steps up the slope (measured: at 3.2 m)."""
    s = walk("biped_slope", seed=0, blind=True).summary
    assert s["status"] == "fell"
    assert s["distance"] < 8.0


STAIRS_ANGLE = math.radians(69.0)


def _on_stairs(foot_x: float) -> VirtualGround:
    """A virtual ground over the stairs course, the left sole at ``foot_x`` (m), 0.5 m
    steps (one per tread)."""
    ground = VirtualGround(step=0.5)
    ground.start(load_course("biped_stairs").height, 0, foot_x)
    return ground


def test_the_virtual_ground_is_flat_and_every_offset_zero_without_a_map():
    ground = VirtualGround()
    ground.start(None, 0, 1.0)
    assert ground.offset(0, True, 0.0, 1.2, 1.1, 0.95, STAIRS_ANGLE) == (0.0, 0.0)
    assert ground.offset(1, False, 0.0, 1.2, 1.1, 0.95, STAIRS_ANGLE) == (0.0, 0.0)
    assert ground.landing(STAIRS_ANGLE) == (STAIRS_ANGLE, 0.0)


def test_a_step_up_is_landed_short_and_climbed_by_the_stance_nut():
    """Onto a 10 cm stair: the swing leg lands at the length of the line from where a
    full leg would meet the virtual ground to the tread (0.907 m, within the screw's
    0.1 m), and the stance nut on the tread extends by the rise across its stance
    (midway point to midway point)."""
    ground = _on_stairs(2.75)  # the last flat foothold; the next is on the first tread
    alpha, offset = ground.landing(STAIRS_ANGLE)
    d = 0.1 - ground.line(3.0)  # the tread above the virtual ground where the leg lands
    assert offset == pytest.approx(math.hypot(math.cos(STAIRS_ANGLE),
                                              math.sin(STAIRS_ANGLE) - d) - 1.0)  # fmt: skip
    assert -0.1 < offset < -0.085 and alpha < STAIRS_ANGLE
    ground.touch_down(1, 3.25)  # on the first tread
    start, _ = ground.offset(1, True, 0.0, 3.0, 1.1, 1.0, STAIRS_ANGLE)
    end, rate = ground.offset(1, True, 0.0, 3.5, 1.1, 1.0, STAIRS_ANGLE)
    assert start == pytest.approx(offset, abs=0.01) and end >= 0.0
    assert end - start == pytest.approx(0.1, abs=0.01) and rate > 0.0


def test_a_step_down_is_shed_by_the_stance_nut_and_landed_at_full_length():
    """Off the top landing: the stance leg on it shortens across its stance by the
    10 cm drop ahead (under load: negative work), and the swing leg lands at full
    length on the lower tread."""
    ground = _on_stairs(8.75)  # the last foothold on the landing (the edge at 9.0 m)
    assert ground.landing(STAIRS_ANGLE) == (pytest.approx(STAIRS_ANGLE, abs=0.01), 0.0)
    before, _ = ground.offset(0, True, 0.0, 8.5, 1.1, 1.0, STAIRS_ANGLE)
    after, rate = ground.offset(0, True, 0.0, 9.0, 1.1, 1.0, STAIRS_ANGLE)
    assert before == pytest.approx(0.0, abs=1e-9)
    assert after == pytest.approx(-0.095, abs=0.006) and rate < 0.0


def test_a_landing_before_a_drop_brakes_on_the_stance_nut():
    """A landing with a brake set touches down with its nut extended by the brake, and
    under the stance load the nut takes it back over ``brake_time`` (the retraction is
    the negative work); the next landing has no brake unless one is set again."""
    ground = _on_stairs(8.75)
    ground.brake = 0.07
    ground.lift_off(1, 0.0)
    swing, _ = ground.offset(1, False, 1.0, 8.9, 1.1, 1.0, STAIRS_ANGLE)
    assert swing == pytest.approx(ground.landing(STAIRS_ANGLE)[1] + 0.07, abs=1e-9)
    ground.touch_down(1, 9.3, time=1.0)
    hip, axis = 9.3, 1.0  # the hip over the sole: the stance nut already shortening
    plain = ground.line(hip) - ground.foot_height[1]
    start, rate = ground.offset(1, True, 1.0, hip, 1.1, axis, STAIRS_ANGLE)
    mid, mid_rate = ground.offset(1, True, 1.06, hip, 1.1, axis, STAIRS_ANGLE)
    end, _ = ground.offset(1, True, 1.0 + ground.brake_time, hip, 1.1, axis, STAIRS_ANGLE)
    assert start == pytest.approx(plain + 0.07, abs=1e-9)
    assert plain < mid < start and mid_rate < 0.0
    assert end == pytest.approx(plain, abs=1e-9)
    assert ground.brake == 0.0


def test_a_foothold_is_aimed_at_the_middle_of_its_treads_usable_stretch():
    """On 0.5 m treads a foot lands >= 0.1 m past the nosing and lifts >= 0.2 m before
    the next riser: the aim is 0.2 m past the nosing, for a foothold predicted just
    short of a riser or just past a nosing alike; on open ground (flat before the
    stairs, the landing, no map) nothing is steered."""
    stairs = load_course("biped_stairs").height
    plan = FootholdPlanner()
    for predicted in (3.48, 3.52, 3.75):  # the first riser is at 3.0 m, the second 3.5
        assert plan.target(stairs, predicted, 0.56) == pytest.approx(3.7, abs=0.011)
    # Going down a foot lands 0.25 m clear of the riser behind it (it slides back
    # against a nearer one) and may stand up to 0.05 m short of the next drop.
    assert plan.target(stairs, 9.2, 0.56) == pytest.approx(9.35, abs=0.011)
    # Just past a tread's usable end, mid-flight: that tread's middle, not the point past
    # the next riser where a window of one step either side ends (seed 20's fourth step
    # up through the estimator: aimed at 4.6 m, the full span's turn, it struck a riser).
    assert plan.target(stairs, 4.402, 0.56) == pytest.approx(4.2, abs=0.011)
    assert plan.target(stairs, 2.9, 0.56) == pytest.approx(2.8, abs=0.011)  # before the stairs
    assert plan.target(stairs, 2.0, 0.56) is None  # a step and more before the stairs
    assert plan.target(stairs, 8.0, 0.56) is None  # the landing, 7 m to 9 m
    assert plan.target(None, 3.48, 0.56) is None


def test_a_steered_touchdown_angle_puts_the_templates_stride_on_the_aim():
    """From the fixed-point VLO, a stride predicted to end near a nosing is turned
    (within the 0.12 rad span) so that the template's stride ends on the foothold the
    planner aims at, inside the tread's usable stretch; far from stairs the angle is
    the deadbeat's."""
    stairs = load_course("biped_stairs").height
    template = WalkerParams(80.0, 14000.0, 1.0, 9.81)
    psi = tuple(walking_target(template, 816.0, STAIRS_ANGLE).x)
    stride = stride_length(template, 816.0, STAIRS_ANGLE, np.asarray(psi))
    plan = FootholdPlanner()
    foot = 3.52 - stride  # the stride alone would end 2 cm past the second nosing
    alpha, aim = plan.steer(stairs, template, foot, 816.0, psi, STAIRS_ANGLE)
    assert 0.0 < STAIRS_ANGLE - alpha <= plan.span + 1e-12  # shallower: a longer step
    assert 3.6 <= aim <= 3.8
    landed = foot + stride_length(template, 816.0, alpha, np.asarray(psi))
    assert landed == pytest.approx(aim, abs=0.02)
    assert plan.steer(stairs, template, 1.0, 816.0, psi, STAIRS_ANGLE)[0] == STAIRS_ANGLE


def test_a_step_the_template_has_no_secant_for_is_steered_by_the_fallback_slope():
    """Going down, a VLO high over the virtual ground and descending (seed 12's fifth
    step down) has no template stride 0.03 rad steeper: the step is still turned, by
    the miss over the stride's usual sensitivity, so its foot is aimed at the tread's
    usable stretch and not at the tread's end (unsteered it landed 1 cm short of the
    drop and the next step struck a riser)."""
    stairs = load_course("biped_stairs").height
    template = WalkerParams(80.0, 14000.0, 1.0, 9.81)
    psi, energy, alpha = (0.9857, -0.394), 830.6, 1.172
    step = stride_length(template, energy, alpha, np.asarray(psi))
    assert math.isfinite(step)
    assert math.isnan(stride_length(template, energy, alpha + PROBE, np.asarray(psi)))
    plan = FootholdPlanner()
    plan.residual = 0.113
    foot = 10.883
    predicted = foot + step + plan.residual  # 11.49 m: 1 cm before the drop at 11.5 m
    goal = plan.target(stairs, predicted, plan.natural_step)
    assert 11.25 <= goal <= 11.45  # 0.25 m past the drop behind, 0.05 m before the next
    turned, aim = plan.steer(stairs, template, foot, energy, psi, alpha)
    assert turned - alpha == pytest.approx((goal - predicted) / FALLBACK_SLOPE, abs=1e-12)
    assert aim == pytest.approx(goal, abs=1e-9)


def test_a_level_step_past_a_flight_of_stairs_is_known_from_the_map():
    """The top landing's steps (their foothold, the one before and the next level, the
    climb behind) are level steps past stairs; the step onto the landing, the last one
    before the drop and the level approach before the first riser are not."""
    stairs = load_course("biped_stairs").height
    plan = FootholdPlanner()
    for foot, level in ((7.75, True), (7.25, True), (6.75, False), (8.75, False),
                        (3.25, False), (1.5, True)):  # fmt: skip
        assert _on_stairs(foot).level(0.01) is level, foot
    assert plan.past_edges(stairs, 7.75)  # the last riser, 6.5 m, is 1.25 m behind
    assert plan.past_edges(stairs, 15.5)  # the last drop, 13 m
    assert not plan.past_edges(stairs, 1.5)  # the approach: the stairs are ahead
    assert not plan.past_edges(None, 7.75)


def _landing_vlo_angles(run) -> list[float]:
    """The VLO angles (rad, over the virtual ground) of the steps whose stance foot is
    on the top landing (7 m to 9 m), in order."""
    touchdowns = [(e.time, e.foot_x) for e in run.result.of_kind("touchdown")]
    angles = []
    for record in run.controller.planner.records:
        feet = [x for t, x in touchdowns if t < record.time]
        if feet and 7.0 <= feet[-1] < 9.0:
            angles.append(record.beta)
    return angles


@pytest.mark.parametrize("seed", [10, 49])
def test_the_landing_between_the_flights_is_walked_on_the_return_map(seed):
    """The return map's LQR plans the landing's level steps (their angles still
    steered): the walk comes off the climb descending over the virtual ground (VLO
    angle -0.3 to -0.5 rad), and by the fourth landing VLO, the last before the drop,
    it is back above -0.15 rad; the template's deadbeat, at a quarter of its plan,
    carried the descent across (-0.35 rad or below there), and these seeds struck the
    first riser down."""
    run = walk("biped_stairs", seed=seed)
    assert run.summary["status"] == "completed", run.summary["message"]
    landing = _landing_vlo_angles(run)
    assert landing[0] < -0.3 and landing[3] > -0.15
    deadbeat = walk("biped_stairs", seed=seed, gait_overrides={"landing_stabiliser": False})
    assert _landing_vlo_angles(deadbeat)[3] < -0.35


def test_a_step_whose_stride_does_not_shorten_when_steeper_is_not_steered(monkeypatch):
    """Where the template's stride is finite at the probe's angle but no shorter there
    (a secant above -0.1 m/rad) the steering leaves the angle alone, and the fallback
    slope is kept for a stride the template has none for."""
    stairs = load_course("biped_stairs").height
    monkeypatch.setattr(footholds, "_stride", lambda template, energy, alpha, psi: 0.5)
    plan = FootholdPlanner()
    template = WalkerParams(80.0, 14000.0, 1.0, 9.81)
    alpha, aim = plan.steer(stairs, template, 10.99, 830.0, (0.98, -0.3), 1.2)
    assert alpha == 1.2 and aim == pytest.approx(11.49, abs=1e-12)


def test_a_gait_switch_must_be_a_bool():
    """``landing_stabiliser="False"`` (a truthy string) is refused naming the field, as
    is a level tolerance of a whole stair."""
    with pytest.raises(InputError, match="landing_stabiliser must be true or false"):
        WalkGait(landing_stabiliser="False")
    with pytest.raises(InputError, match="level_tolerance"):
        WalkGait(level_tolerance=0.1)


def test_the_map_tells_a_lifting_foot_of_the_riser_ahead():
    stairs = _on_stairs(3.25)
    assert stairs.riser_ahead(3.85, 0.25, 0.05)  # 0.15 m before the riser at 4.0 m
    assert not stairs.riser_ahead(3.6, 0.25, 0.05)
    assert stairs.last_riser(3.3, 4.3, 0.05) == pytest.approx(4.0, abs=0.01)
    assert stairs.last_riser(9.5, 11.0, 0.05) is None  # going down: drops, no riser
    slope = VirtualGround()
    slope.start(load_course("biped_slope").height, 0, 1.0)
    assert not any(slope.riser_ahead(x, 0.25, 0.05) for x in np.arange(0.0, 24.0, 0.1))


@pytest.mark.parametrize("seed", range(10))
def test_the_biped_walks_up_and_down_8_stairs(seed):
    """The whole course: 8 stairs up (3 m to 7 m), the top landing (to 9 m), 8 stairs
    down (to 13 m) and the flat to its end, for all 10 seeds, the walk's VLO energy
    held within 25 J of its 820 J all the way down (each landing on a step down
    brakes: without it the energy rose to 833-968 J within 1-3 steps down and the walk
    ended on the stairs down, hip at 10.32-11.92 m)."""
    run = walk("biped_stairs", seed=seed)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    assert s["distance"] >= 16.0
    assert s["double_support_fraction"] > 0.2 and s["flight_fraction"] < 0.05
    assert s["torso_pitch_rms"] < 0.06
    energies = [r.energy for r in run.controller.planner.records]
    assert max(energies) < 845.0
