"""The walking biped's push recovery: the stabiliser on its own VLO return map
(:mod:`controllers.walker.stabiliser`, ``models/walk_return_map.json``) and the
``recovery_strides`` that ``leg-sim walk --push`` reports."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import load_script

from controllers.walker import push_map
from controllers.walker.push_fit import MIN_SUPPORT, TRUST, PushMap, load_push_map
from controllers.walker.push_map import (
    LIMITS_HIGH,
    MIN_REFERENCE_VLOS,
    MISS_SCALE,
    REFERENCE_VLOS,
    REFITS,
    SETTLE_VLOS,
    STRIDE_BIAS,
    PushPlanner,
)
from controllers.walker.stabiliser import (
    SETTLE_INPUT_COST,
    START_VLOS,
    InputProbe,
    Stabiliser,
    load_return_map,
    lqr_gain,
)
from leg_sim.biped_push import TorsoPush
from leg_sim.cli import main
from leg_sim.commands.walk import walk
from leg_sim.commands.walk_summary import RECOVERY_BAND, SETTLE_REFERENCE, push_summary_of
from leg_sim.rollout_types import STATUSES

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def _vlo_rows(run) -> np.ndarray:
    """(y m, beta rad, E J, alpha rad, E_goal J) at each of a walk's VLOs."""
    recs = run.controller.planner.records
    return np.array([(r.y, r.beta, r.energy, r.alpha, r.energy_goal) for r in recs])


def test_the_stored_return_map_predicts_the_next_vlo_of_a_fresh_walk():
    """A walk the map was not fitted to (noise and input draws of seed 20, the inputs
    nudged by up to 0.01 rad and 2 J each stride as in the identification): the map's
    next-VLO prediction misses the rollout by under a third of what the VLO itself
    changes from stride to stride, in each of y, beta and E."""
    rmap = load_return_map()

    def probe(ctl):
        ctl.planner.stabiliser = InputProbe(rmap.nominal, np.array([0.01, 2.0]), seed=20)
        return ctl

    rows = _vlo_rows(walk(None, seed=20, max_time=12.0, wrap=probe))[6:]
    x, u = rows[:, :3], rows[:, 3:]
    predicted = np.array([rmap.next_vlo(a, b) for a, b in zip(x[:-1], u[:-1], strict=True)])
    miss = np.sqrt(np.mean((predicted - x[1:]) ** 2, axis=0))
    change = np.sqrt(np.mean((x[1:] - x[:-1]) ** 2, axis=0))
    assert len(x) > 15
    assert np.all(miss < change / 3.0), (miss, change)
    assert miss[1] < 0.012  # rad of beta: the template's fit missed by 0.02-0.03


def test_the_stabiliser_contracts_the_identified_map():
    """The biped walking at the fixed nominal inputs is only weakly stable (the stored
    map's eigenvalues near 0.9); the LQR gain on it takes every closed-loop modulus
    under 0.65, and its fixed point is where the stabilised walk settles."""
    rmap = load_return_map()
    open_loop = np.abs(np.linalg.eigvals(rmap.state_jacobian))
    closed = Stabiliser(rmap).closed_loop_moduli()
    assert open_loop.max() > 0.8 and closed.max() < 0.65
    # the gain the file records is the one the stabiliser computes from its weights now
    assert np.allclose(rmap.about["lqr_gain"], Stabiliser(rmap).gain, rtol=1e-9)
    rows = _vlo_rows(walk(None, seed=3, max_time=12.0))[-8:, :3]
    assert np.all(np.abs(rows.mean(axis=0) - rmap.fixed_point) < [0.001, 0.01, 0.5])


def test_the_stored_stabiliser_is_only_for_the_gait_it_was_identified_for():
    at_nominal = walk(None, speed=1.1, max_time=0.5).controller.planner
    elsewhere = walk(None, speed=1.05, max_time=0.5).controller.planner
    fixed = walk(None, max_time=0.5, gait_overrides={"deadbeat": False}).controller.planner
    assert isinstance(at_nominal.stabiliser, Stabiliser)
    assert elsewhere.stabiliser is None and fixed.stabiliser is None


def test_an_unpushed_walk_stays_within_the_recovery_band():
    """The band ``recovery_strides`` uses is the gait's own noise: an unpushed walk
    (a seed the band was not measured on) keeps every VLO after the start within it of
    the mean of the VLOs before."""
    run = walk(None, seed=8, max_time=20.0)
    assert run.controller.push_brakes == []  # the gait's own noise never brakes
    recs = run.controller.planner.records
    tpl = run.controller.planner.template
    states = np.array([(r.y, r.beta, tpl.vlo_speed(r.energy, r.y)) for r in recs])
    for k in range(8, len(states)):
        ref = states[k - SETTLE_REFERENCE : k].mean(axis=0)
        assert np.all(np.abs(states[k] - ref) <= RECOVERY_BAND), (k, states[k] - ref)


def test_no_landing_brakes_for_a_push_on_the_unpushed_courses():
    """The rough course's bumps and the slope's ramps move the VLO energy (up to 2.2 J
    and 4.0 J over the fixed point's over noise seeds 0-79: seeds 35 and 6, walked here
    end to end), under the 5 J push gate: no landing brakes for a push."""
    for course, seed in (("biped_rough", 35), ("biped_slope", 6)):
        run = walk(course, seed=seed)
        assert run.summary["status"] == "completed"
        assert run.controller.push_brakes == [], course
        fixed = run.controller.planner.stabiliser.rmap.fixed_point[2]
        largest = max(r.energy for r in run.controller.planner.records[6:]) - fixed
        assert 1.5 < largest < run.controller.gait.push_gate, (course, largest)


def test_recovery_strides_counts_vlos_until_the_state_stays_in_the_band():
    times = np.arange(20.0)
    states = np.zeros((20, 3))
    states[[10, 11, 13], 1] = 0.1  # beta knocked out of the band at VLOs 10, 11 and 13
    out = push_summary_of((times, states), TorsoPush(20.0, 9.5), band=RECOVERY_BAND)
    assert out["recovery_strides"] == 4  # VLOs 10-13, then in for good
    assert "recovery_strides" not in push_summary_of((times, states), TorsoPush(20.0, 9.5))


def test_a_vlo_while_the_push_acts_is_no_stride_after_it():
    """The count starts at the push's end: a push from 4 ms before VLO 10 (over 0.1 s)
    and one from 2 ms after it both count VLO 11 as the first stride after the push
    (from the push's start, the first counted VLO 10, 4 ms into the push)."""
    times = np.arange(20.0)
    states = np.zeros((20, 3))
    states[[11, 12], 1] = 0.1
    early, late = (push_summary_of((times, states), TorsoPush(20.0, t), band=RECOVERY_BAND)
                   for t in (9.996, 10.002))  # fmt: skip
    assert early["recovery_strides"] == late["recovery_strides"] == 2


def test_a_pending_push_leaves_the_walk_bit_for_bit_until_it_starts():
    """Same seed, same bits: a walk with a push due at 5.5 s is the unpushed walk until
    then (every VLO's time and state; the push's per-step hook once made the contact
    interrupt watch every foot off the ground, and the VLOs came up to 2.5 ms apart from
    4 s on), and differs after it."""
    push = TorsoPush(20.0, 5.5)
    plain, pushed = (walk(None, seed=64, max_time=7.0, push=p) for p in (None, push))
    rows = [[(r.time, r.y, r.beta, r.energy, r.alpha) for r in run.controller.planner.records]
            for run in (plain, pushed)]  # fmt: skip
    before = [[r for r in run if r[0] <= push.time] for run in rows]
    assert len(before[0]) > 8 and before[0] == before[1]
    assert rows[0][len(before[0])] != rows[1][len(before[1])]


def test_a_20_n_s_push_at_mid_stance_is_walked_off(capsys):
    """``leg-sim walk --push 20 --push-time 5``: the 0.1 s push spans the mid-stance VLO
    at 5.05 s; the biped walks on and is back within its noise band after 5 strides in
    a 14 s walk (measured; 9 with the LQR and the brake alone, 13 without the brake; the
    walker template's deadbeat alone: not within the 12 s left)."""
    rc = main(["walk", "--push", "20", "--push-time", "5", "--max-time", "17", "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["status"] == "timeout"
    assert s["push"]["recovery_strides"] is not None and s["push"]["recovery_strides"] <= 10


def _energy_after(run, time: float) -> float:
    """The measured energy (J) at the first VLO after ``time`` (s)."""
    return next(r.energy for r in run.controller.planner.records if r.time > time)


def test_a_push_brakes_the_next_landing_and_sheds_its_energy_within_a_stride():
    """Without the push map: a 20 N s push starting just after a mid-stance VLO (seed 1,
    5.053 s): the first
    VLO after it, 20-25 J over the gait's, brakes the coming landing, the only landing
    braked; the VLO after that is back within the push gate of the return map's fixed
    point, where the same walk without the brake is still over 10 J above it. Walked
    on to the end either way."""
    push = TorsoPush(20.0, 5.053)
    lqr = {"push_map": False}  # the return map's LQR and the brake (no push planner)
    braked = walk(None, seed=1, max_time=7.5, push=push, gait_overrides=lqr)
    unbraked = walk(None, seed=1, max_time=7.5, push=push,
                    gait_overrides={**lqr, "push_brake_max": 0.0})  # fmt: skip
    ctl = braked.controller
    fixed = float(ctl.planner.stabiliser.rmap.fixed_point[2])
    first = next(r for r in ctl.planner.records if r.time > push.time)
    assert 20.0 < first.energy - fixed < 30.0
    assert [t for t, _ in ctl.push_brakes] == [first.time]
    assert 0.03 < ctl.push_brakes[0][1] <= ctl.gait.push_brake_max
    assert unbraked.controller.push_brakes == []
    after = _energy_after(braked, first.time) - fixed
    assert abs(after) < ctl.gait.push_gate
    assert _energy_after(unbraked, first.time) - fixed > 10.0
    assert braked.summary["status"] == unbraked.summary["status"] == "timeout"


def test_the_push_brake_works_without_the_course_map():
    """``--blind`` on flat ground: every nut offset is 0 but the push's brake, so the
    pushed walk (``--push 20 --push-time 5``, its landings braked by the push planner)
    is the mapped one."""
    push = TorsoPush(20.0, 5.0)
    runs = [walk(None, seed=0, max_time=6.5, push=push, blind=b) for b in (False, True)]
    mapped, blind = (r.controller for r in runs)
    assert len(mapped.push_brakes) >= 2 and blind.push_brakes == mapped.push_brakes
    assert [r.energy for r in blind.planner.records] == [r.energy for r in mapped.planner.records]


def test_20_n_s_pushes_recover_faster_with_the_brake_on_two_seeds():
    """A 20 N s push from 5.053 s, within 2 ms of the mid-stance VLO (the script's push
    time: 5.053 s on seed 0, 5.055 s on seed 2), the LQR and the brake without the push
    map: back within the band in at most 12
    strides with the brake (measured 12 on both), where all six seeds of
    ``scripts/walk_push_recovery.py`` took 13 without it."""
    for seed in (0, 2):
        push = TorsoPush(20.0, 5.053)
        run = walk(None, seed=seed, max_time=push.time + 12.0, push=push,
                   gait_overrides={"push_map": False})  # fmt: skip
        assert run.summary["status"] == "timeout"
        strides = run.summary["push"]["recovery_strides"]
        assert strides is not None and strides <= 12, (seed, strides)


def _push_map_script():
    spec = importlib.util.spec_from_file_location("walk_push_map", SCRIPTS / "walk_push_map.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_an_unpushed_walk_is_bit_for_bit_the_one_without_the_push_map():
    """The push planner starts only at the push gate, which the gait's own noise never
    crosses: an unpushed walk's every VLO and input is the one walked without it."""
    on, off = (walk(None, seed=4, max_time=10.0, gait_overrides={"push_map": m})
               for m in (True, False))  # fmt: skip
    assert isinstance(on.controller.planner.push, PushPlanner)
    assert off.controller.planner.push is None
    rows = [[(r.time, r.y, r.beta, r.energy, r.alpha, r.energy_goal)
             for r in run.controller.planner.records] for run in (on, off)]  # fmt: skip
    assert len(rows[0]) > 15 and rows[0] == rows[1]
    assert on.controller.push_brakes == off.controller.push_brakes == []


def test_the_push_planner_starts_at_the_gate_and_hands_back_near_the_fixed_point():
    pmap = load_push_map()
    planner, fixed = PushPlanner(pmap), pmap.fixed_point
    pushed = fixed + [-0.008, 0.24, 24.0]
    assert not planner.engage(False, pushed) and planner.strides == 0
    assert planner.engage(True, pushed) and planner.strides == 1
    alpha, goal, brake = planner.command(pushed)
    assert abs(alpha - pmap.nominal[0]) <= LIMITS_HIGH[0] and 0.0 <= brake <= LIMITS_HIGH[2]
    assert brake > 0.02  # a push's 24 J is braked off
    assert planner.engage(False, fixed + [0.005, 0.1, 2.0]) and planner.strides == 2
    assert not planner.engage(False, fixed) and planner.strides == 0


def test_the_push_planner_plans_only_where_the_map_has_strides():
    """Far from every pushed stride (a VLO whose velocity points 1.5 rad down, as a
    stairs walk met on its way to a fall) the map has no support: its fit refuses with
    one sentence, the planner does not start there, and a plan that reaches such a state
    is handed back. Near a push's state the support is that of tens of strides."""
    pmap = load_push_map()
    fixed = pmap.fixed_point
    pushed = fixed + [-0.008, 0.24, 24.0]
    lost = np.array([0.9906, -1.5423, 902.3])
    assert pmap.support(pushed) > 10.0
    assert pmap.support(lost) < MIN_SUPPORT
    with pytest.raises(ValueError, match="no pushed stride"):
        pmap.local(np.array([0.99, 2.46, 827.3]))
    planner = PushPlanner(pmap)
    assert not planner.engage(True, lost) and planner.strides == 0 and not planner.settling
    assert planner.engage(True, pushed) and planner.strides == 1
    assert not planner.engage(False, lost) and planner.strides == 0


def test_a_stairs_walk_into_states_no_push_reached_ends_with_a_status():
    """Seed 7 on ``biped_stairs`` with a 6 cm landing brake crosses the push gate at VLOs
    no pushed stride is near (beta -1.54 and +2.46 rad); the walk ends with its status
    (measured: fell at 13.2 m) where the map's fit had divided 0 by 0 and the rollout
    raised numpy's LinAlgError."""
    out = walk("biped_stairs", seed=7, gait_overrides={"brake_drop": 0.06})
    assert out.summary["status"] in STATUSES
    assert out.summary["sim_time"] > 8.0


def test_the_vlos_after_a_hand_back_are_the_settling_window_and_a_new_push_ends_it():
    """The hand-back's own VLO (in the band) and the :data:`SETTLE_VLOS` after it are
    ``settling``, then none; a push inside the window starts the planner and ends the
    window."""
    pmap = load_push_map()
    fixed = pmap.fixed_point
    pushed = fixed + [-0.008, 0.24, 24.0]
    planner = PushPlanner(pmap)
    assert not planner.engage(False, fixed) and not planner.settling
    assert planner.engage(True, pushed) and not planner.settling
    assert not planner.engage(False, fixed) and planner.settling  # the hand-back
    window = []
    for _ in range(SETTLE_VLOS + 2):
        assert not planner.engage(False, fixed)
        window.append(planner.settling)
    assert window == [True] * SETTLE_VLOS + [False, False]
    planner.engage(True, pushed)
    planner.engage(False, fixed)  # handed back again
    assert planner.settling
    planner.engage(False, fixed)
    assert planner.settling
    assert planner.engage(True, pushed) and not planner.settling
    assert planner.engage(False, pushed) and not planner.settling  # planned, not settling


def test_the_stride_bias_plans_as_a_map_that_predicts_that_much_more():
    """A bias of d at every planned stride (weight 1) plans exactly as the unbiased
    planner on a map whose every next VLO is d higher; the stored bias is half-weighted
    by default and left out past its last stride."""
    pmap = load_push_map()
    d = np.array([0.5, -0.3, 1.2])  # bands
    shifted = PushMap(pmap.states, pmap.inputs, pmap.following + d * MISS_SCALE,
                      pmap.fixed_point, pmap.nominal, pmap.bandwidth, {})  # fmt: skip
    biased = PushPlanner(pmap, stride_bias=np.tile(d, (6, 1)), bias_weight=1.0)
    plain = PushPlanner(shifted, stride_bias=STRIDE_BIAS, bias_weight=0.0)
    pushed = pmap.fixed_point + [-0.008, 0.24, 24.0]
    for planner in (biased, plain):
        planner.engage(True, pushed)
    # the ridge of the local fits shrinks a shift of the map by under 1e-3 of it
    assert np.allclose(biased.command(pushed), plain.command(pushed), rtol=0, atol=2e-4)
    unbiased = PushPlanner(pmap, bias_weight=0.0)
    unbiased.engage(True, pushed)
    assert not np.allclose(biased.command(pushed), unbiased.command(pushed), atol=1e-3)
    default = PushPlanner(pmap)
    assert np.allclose(default.stride_bias, 0.5 * STRIDE_BIAS * MISS_SCALE)
    assert np.array_equal(default._bias(len(STRIDE_BIAS) + 1), np.zeros(3))


def test_the_settling_gain_is_the_firmer_lqr_of_the_same_map():
    """The settling gain is the LQR of the stored map at :data:`SETTLE_INPUT_COST`: it
    contracts the map faster than the walk's own gain, and the stabiliser uses it only
    when asked (the same state, different inputs)."""
    rmap = load_return_map()
    stab = Stabiliser(rmap)
    assert np.allclose(stab.settle_gain, lqr_gain(rmap, SETTLE_INPUT_COST), rtol=1e-12)
    a, b = rmap.state_jacobian, rmap.input_jacobian
    firm = np.abs(np.linalg.eigvals(a - b @ stab.settle_gain)).max()
    assert firm < stab.closed_loop_moduli().max() - 0.05
    state = rmap.fixed_point + [0.001, 0.02, 1.0]
    assert stab.command(*state, settling=True) != stab.command(*state)
    assert stab.command(*rmap.fixed_point, settling=True) == stab.command(*rmap.fixed_point)


def test_the_settling_gain_holds_a_pushed_walk_in_the_band_after_the_hand_back():
    """A 20 N s push 0.5 ms after seed 12's mid-stance VLO (5.0525 s), the push planner
    without its stride bias (which alone brings this push back in 3): it hands back at
    the 5th VLO after the push; with the settling gain the walk is back within the band
    after 4 strides, and with the walk's own gain in its place the height's residue
    drifts out again and it takes 8 (measured)."""
    push = TorsoPush(20.0, 5.053)

    def unbiased(ctl):
        ctl.planner.push = PushPlanner(load_push_map(), bias_weight=0.0)
        return ctl

    def own_gain(ctl):
        ctl.planner.stabiliser.settle_gain = ctl.planner.stabiliser.gain
        return unbiased(ctl)

    settled = walk(None, seed=12, max_time=push.time + 12.0, push=push, wrap=unbiased)
    lazy = walk(None, seed=12, max_time=push.time + 12.0, push=push, wrap=own_gain)
    assert settled.summary["status"] == lazy.summary["status"] == "timeout"
    assert settled.summary["push"]["recovery_strides"] <= 4
    assert lazy.summary["push"]["recovery_strides"] > 4


@pytest.mark.parametrize(("seed", "shift"), [(71, 0.002), (125, 0.0)])
def test_the_hand_back_vlo_is_planned_with_the_settling_gain(monkeypatch, seed, shift):
    """20 N s pushes (seed 71 2 ms after its mid-stance VLO nearest 5 s, seed 125 at it)
    handed back at the 4th VLO within the band: with the settling gain from that VLO on
    they are back within 4 strides (measured 3 and 3); with the walk's own gain at the
    hand-back's VLO, as before, its next VLO lands 1.2 bands of beta low and they take 5
    (measured)."""
    when = load_script("walk_push_recovery").mid_stance_time(None, seed) + shift
    push = TorsoPush(20.0, when)
    now = walk(None, seed=seed, max_time=when + 12.0, push=push)
    engage = PushPlanner.engage

    def own_gain_at_the_hand_back(planner, pushed, state):
        planning = planner.strides > 0
        planned = engage(planner, pushed, state)
        if planning and not planned:
            planner.settling = False
        return planned

    monkeypatch.setattr(PushPlanner, "engage", own_gain_at_the_hand_back)
    before = walk(None, seed=seed, max_time=when + 12.0, push=push)
    assert now.summary["status"] == before.summary["status"] == "timeout"
    assert now.summary["push"]["recovery_strides"] <= 4
    assert before.summary["push"]["recovery_strides"] == 5


def test_the_hand_back_leaves_the_lqr_a_height_it_holds(monkeypatch):
    """A 20 N s push 4 ms before seed 193's mid-stance VLO nearest 5 s is back within 4
    strides with :data:`HANDBACK`'s 1.0 mm of height (measured 3); handed back at the
    earlier 1.3 mm, within the band's height, the LQR lets the height climb out of the
    band again and it takes 6 (measured; at 1 J in place of 2 J too)."""
    when = load_script("walk_push_recovery").mid_stance_time(None, 193) - 0.004
    push = TorsoPush(20.0, when)
    now = walk(None, seed=193, max_time=when + 12.0, push=push)
    monkeypatch.setattr(push_map, "HANDBACK", push_map.HANDBACK * [1.3, 1.0, 1.0])
    before = walk(None, seed=193, max_time=when + 12.0, push=push)
    assert now.summary["status"] == before.summary["status"] == "timeout"
    assert now.summary["push"]["recovery_strides"] <= 4
    assert before.summary["push"]["recovery_strides"] == 6


def test_the_push_planner_steers_to_the_gait_the_walk_had_before_the_push():
    """The planner aims at the mean of the last :data:`REFERENCE_VLOS` VLOs it was shown
    before the push, past the walk's first :data:`START_VLOS` (the map's fixed point
    where it saw fewer than :data:`MIN_REFERENCE_VLOS` past them) and hands back near
    that: a state within the band of the fixed point but not of that mean is planned
    on. A push before that many more were seen keeps the last push's target."""
    pmap = load_push_map()
    fixed = pmap.fixed_point
    pushed = fixed + [-0.008, 0.24, 24.0]
    start = fixed + [-0.006, 0.03, -2.0]  # the walk's start: 5 bands low, as from rest
    short = PushPlanner(pmap)
    for k in range(START_VLOS + MIN_REFERENCE_VLOS - 1):
        assert not short.engage(False, start if k < START_VLOS else fixed + [0.002, 0.0, 0.0])
    assert short.engage(True, pushed) and np.array_equal(short.target, fixed)
    walked = fixed + [0.001 * np.array([2.0, 20.0, 2000.0]) * (1 + k % 2)
                      for k in range(REFERENCE_VLOS + 3)]  # fmt: skip
    planner = PushPlanner(pmap)
    for state in [start] * START_VLOS + list(walked):
        assert not planner.engage(False, state)
    assert planner.engage(True, pushed)
    first = np.mean(walked[-REFERENCE_VLOS:], axis=0)
    assert np.allclose(planner.target, first)
    assert planner.engage(False, fixed)  # 3 mm, 0.03 rad and 3 J below the walk's gait
    assert not planner.engage(False, planner.target) and planner.strides == 0
    for _ in range(MIN_REFERENCE_VLOS - 1):
        planner.engage(False, fixed)
    assert planner.engage(True, pushed) and np.array_equal(planner.target, first)
    for _ in range(MIN_REFERENCE_VLOS + 1):
        planner.engage(False, planner.target)  # handed back, then walked at the gait
    planner.engage(False, fixed)
    assert planner.strides == 0
    assert planner.engage(True, pushed)
    assert np.allclose(planner.target, np.mean([first] * MIN_REFERENCE_VLOS + [fixed], axis=0))


def test_the_push_planners_reference_is_the_gait_the_walk_settles_at_not_its_start():
    """The VLOs of noise seed 0's unpushed walk before 5 s (the push time of
    ``scripts/walk_push_recovery.py``), shown to a fresh planner: the target it would
    steer a push to stands within 0.25 band of y and beta of the mean the walk settles
    at over 8-17 s (measured 0.08 and 0.04 band), where the mean of the 8 VLOs before
    5 s, the walk's start among them, stands a band of height low (measured 0.97)."""
    run = walk(None, seed=0, max_time=17.0)
    t = np.array([r.time for r in run.controller.planner.records])
    states = _vlo_rows(run)[:, :3]
    settled = states[(t > 8.0) & (t < 17.0)].mean(axis=0)
    before = states[t < 5.0]
    planner = PushPlanner(load_push_map())
    for state in before:
        planner.engage(False, state)
    planner.engage(True, planner.pmap.fixed_point + [-0.008, 0.24, 24.0])
    band = np.array(RECOVERY_BAND[:2])
    assert np.all(np.abs(planner.target[:2] - settled[:2]) < 0.25 * band)
    assert (settled[0] - before[-REFERENCE_VLOS:].mean(axis=0)[0]) / band[0] > 0.8


@pytest.mark.parametrize(("seed", "shift"), [(99, 0.0), (156, -0.004)])
def test_a_push_at_5_s_is_answered_toward_the_gait_not_the_walks_start(monkeypatch, seed, shift):
    """20 N s pushes as ``scripts/walk_push_recovery.py`` times them (seed 99 at its
    mid-stance VLO nearest 5 s, seed 156 4 ms before it) that took 6 strides while the
    planner's reference counted the walk's start are back within 4 (measured 3 and 4);
    with the start counted again they take 6 (measured)."""
    when = load_script("walk_push_recovery").mid_stance_time(None, seed) + shift
    push = TorsoPush(20.0, when)
    now = walk(None, seed=seed, max_time=when + 12.0, push=push)
    monkeypatch.setattr(push_map, "START_VLOS", 0)
    monkeypatch.setattr(push_map, "MIN_REFERENCE_VLOS", REFERENCE_VLOS)
    before = walk(None, seed=seed, max_time=when + 12.0, push=push)
    assert now.summary["status"] == before.summary["status"] == "timeout"
    assert now.summary["push"]["recovery_strides"] <= 4
    assert before.summary["push"]["recovery_strides"] == 6


def test_the_push_map_predicts_a_held_out_pushed_walk_better_than_the_return_map():
    """A pushed walk none of the map's strides came from (noise seed 23, 20 N s at
    4.8 s), its inputs drawn about the push planner's as in the identification: the
    push map's next-VLO prediction misses by under half the linear return map's in y
    and beta (measured 1.7 mm and 0.033 rad against 4.3 mm and 0.19 rad, 6 strides)."""
    script = _push_map_script()
    rows, status = script.pushed_walk((23, 4.8, 20.0, 424242, (0.01, 5.0, 0.012),
                                       load_push_map(), REFITS))  # fmt: skip
    assert status == "timeout" and len(rows) >= 5
    ours, linear = script.prediction_rms(load_push_map(), rows), script.linear_rms(rows)
    assert np.all(ours[:2] < 0.5 * linear[:2]), (ours, linear)


def test_pushes_at_mid_stance_recover_in_a_few_strides_with_the_push_map():
    """``scripts/walk_push_recovery.py``'s pushes (from the mid-stance VLO nearest 5 s:
    5.053 s on seed 0, 5.055 s on seed 2; 12 s of walking after): 20 N s back within
    the band after at most 4 strides, the issue's target, and 10 N s after at most 3
    (measured 3 and 3, 3 and 1; all six seeds of the script: 3 and 1-3, and with the
    push 4 or 2 ms earlier or later 3-4 and 1-3; 11-12 and 7-8 with the LQR and the
    brake alone). While the planner's reference counted the walk's start, 10 N s read 1
    on every seed at 5 s, but 1-5 (mean 2.6) on 168 pushes at 8 s, where it did not."""
    for seed, when in ((0, 5.053), (2, 5.055)):
        for impulse, most in ((20.0, 4), (10.0, 3)):
            push = TorsoPush(impulse, when)
            run = walk(None, seed=seed, max_time=when + 12.0, push=push)
            assert run.summary["status"] == "timeout"
            strides = run.summary["push"]["recovery_strides"]
            assert strides is not None and strides <= most, (seed, impulse, strides)


def test_a_5_n_s_push_crosses_the_gates_and_is_planned_back_within_3_strides():
    """A 5 N s push at mid-stance lifts the VLO energy over the 5 J gates: the push
    planner answers it and the walk is back in its band within 3 strides. Under the
    earlier gates (6 J for the brake, 9 J for the planner) the LQR alone took 7-8."""
    for seed, when in ((0, 5.053), (2, 5.055)):
        push = TorsoPush(5.0, when)
        run = walk(None, seed=seed, max_time=when + 12.0, push=push)
        assert run.summary["status"] == "timeout"
        assert run.controller.push_brakes  # the gate crossed: the next landing brakes
        strides = run.summary["push"]["recovery_strides"]
        assert strides is not None and strides <= 3, (seed, strides)
        earlier = {"push_gate": 6.0, "push_map_gate": 9.0}
        slow = walk(None, seed=seed, max_time=when + 12.0, push=push, gait_overrides=earlier)
        assert slow.summary["push"]["recovery_strides"] >= 6, seed


def test_the_residual_script_logs_the_planned_vlos_in_order_without_changing_the_walk():
    """``scripts/walk_push_residuals.py`` compares each planned VLO's prediction with the
    next planned VLO: those must be the walk's consecutive VLOs, and logging them must
    leave the walk as it is (20 N s on seed 0 at its mid-stance VLO, 5.053 s)."""
    spec = importlib.util.spec_from_file_location(
        "walk_push_residuals", SCRIPTS / "walk_push_residuals.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    push = TorsoPush(20.0, 5.053)
    log, run = script.planned_strides(0, push)
    plain = walk(None, seed=0, max_time=push.time + 12.0, push=push)
    assert run.summary["push"] == plain.summary["push"]
    assert run.summary["distance"] == plain.summary["distance"]
    vlos = np.array([(r.y, r.beta, r.energy) for r in run.controller.planner.records])
    first = int(np.flatnonzero(np.all(vlos == log[0][0], axis=1))[0])
    assert len(log) >= 3
    for k, (state, *_rest) in enumerate(log):
        assert np.array_equal(state, vlos[first + k])


def test_a_fit_about_an_input_follows_a_response_that_bends_across_the_trust_region():
    """Strides whose next energy answers E_goal only above a hinge (as the push-off
    does: it cannot take energy out), inputs drawn over the trust region: the fit about
    the strides' mean input has the chord's slope, the fit about an input past the
    hinge (:meth:`PushMap.local`'s ``about``) the slope there, and predicts there."""
    pmap = load_push_map()
    rng = np.random.default_rng(7)
    n = 600
    states = pmap.fixed_point + rng.normal(0.0, 1.0, (n, 3)) * [0.002, 0.02, 2.0]
    inputs = pmap.nominal + rng.uniform(-1.0, 1.0, (n, 3)) * TRUST
    goal = inputs[:, 1] - pmap.nominal[1]
    following = pmap.fixed_point + np.zeros((n, 3))
    following[:, 2] += 0.5 * np.maximum(goal, 0.0) + 0.5 * (states[:, 2] - pmap.fixed_point[2])
    fake = PushMap(states, inputs, following, pmap.fixed_point, pmap.nominal, 1.0, {})
    slope_mean = fake.local(pmap.fixed_point)[2][2, 1]
    edge = pmap.nominal + [0.0, 0.8 * TRUST[1], 0.0]
    slope_edge = fake.local(pmap.fixed_point, about=edge)[2][2, 1]
    assert 0.15 < slope_mean < 0.35 and abs(slope_edge - 0.5) < 0.1, (slope_mean, slope_edge)
    at_mean = fake.local(pmap.fixed_point)
    chord = at_mean[0] + at_mean[2] @ (edge - at_mean[3])
    true = 0.5 * 0.8 * TRUST[1]  # J: 6
    predicted = fake.next_vlo(pmap.fixed_point, edge)[2] - pmap.fixed_point[2]
    ours, chords = abs(predicted - true), abs(chord[2] - pmap.fixed_point[2] - true)
    assert ours < 0.5 and ours < chords / 3.0, (ours, chords)


def test_the_jacobian_script_nudges_only_the_planned_vlo_it_is_told():
    """``scripts/walk_push_jacobian.py`` re-walks a pushed walk with one planned VLO's
    input moved: unmoved it is the walk itself; moved (E_goal +5 J at the first planned
    VLO) every VLO up to that one is the same bits and the next one's energy differs."""
    sys_path = list(sys.path)
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location(
            "walk_push_jacobian", SCRIPTS / "walk_push_jacobian.py"
        )
        script = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(script)
    finally:
        sys.path[:] = sys_path
    push, pmap = TorsoPush(20.0, 5.053), load_push_map()
    plain = walk(None, seed=0, max_time=7.0, push=push).controller.planner.records
    same = script.nudged_next(0, push, 0, np.zeros(3), 7.0, pmap)
    moved = script.nudged_next(0, push, 0, np.array([0.0, 5.0, 0.0]), 7.0, pmap)
    rows = [[(r.time, r.y, r.beta, r.energy) for r in recs] for recs in (plain, same, moved)]
    assert rows[0] == rows[1]
    first = next(k for k, r in enumerate(plain) if r.time > push.time + push.duration)
    assert rows[2][: first + 1] == rows[0][: first + 1]
    assert abs(rows[2][first + 1][3] - rows[0][first + 1][3]) > 0.5  # J
