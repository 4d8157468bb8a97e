"""Deadbeat running control on the SLIP: exactness, stairs, footholds, blind running, noise."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

from controllers.deadbeat import (
    AngleSchedule,
    RunningDeadbeatTable,
    Staircase,
    blind_run,
    choose_foothold,
    largest_survived_step,
    run_course,
    run_ground_steps,
    running_deadbeat,
    time_based_schedule,
)
from leg_sim.templates.slip import SlipParams, apex_map
from leg_sim.validation import InputError

P = SlipParams()


@pytest.mark.parametrize(
    "state",
    [(1.0, 5.0, 0.0), (1.15, 5.0, 0.1), (1.0, 5.3, -0.2), (1.2, 4.0, 0.05), (1.0, 6.0, -0.5)],
)
def test_deadbeat_resimulated_hits_the_target(state):
    y, v, h = state
    r = running_deadbeat(P, y, v, h, 1.05)
    assert r.feasible and r.rest_length_change == 0.0
    sim = apex_map(P, y, v, r.alpha, h)
    assert abs(sim.apex_height - 1.05) < 1e-6
    assert abs(sim.apex_height - r.predicted_apex) < 1e-9
    # energy conservation decides the speed when no energy is added
    assert sim.speed == pytest.approx(P.speed_at(P.energy(y - h, v), 1.05), abs=1e-6)


@pytest.mark.parametrize("state", [(1.1, 5.0, 0.1), (1.1, 5.0, -0.1), (1.0, 4.5, -0.3)])
def test_deadbeat_with_target_speed_holds_height_and_speed(state):
    y, v, h = state
    r = running_deadbeat(P, y, v, h, 1.1, 5.2)
    assert r.feasible
    sim = apex_map(P, y, v, r.alpha, h, r.rest_length_change)
    assert abs(sim.apex_height - 1.1) < 1e-6
    assert abs(sim.speed - 5.2) < 1e-6
    assert sim.energy_input == pytest.approx(r.energy_input, abs=1e-6)
    assert r.energy_input == pytest.approx(P.energy(h + 1.1, 5.2) - P.energy(y, v), abs=1e-9)


def test_one_step_convergence_from_perturbed_apexes():
    rng = np.random.default_rng(3)
    for _ in range(8):
        y = 1.1 + rng.uniform(-0.08, 0.08)
        v = 5.0 + rng.uniform(-0.4, 0.4)
        r = running_deadbeat(P, y, v, 0.0, 1.1, 5.0)
        assert r.feasible
        nxt = apex_map(P, y, v, r.alpha, 0.0, r.rest_length_change)
        assert abs(nxt.apex_height - 1.1) < 1e-6 and abs(nxt.speed - 5.0) < 1e-6


@pytest.mark.parametrize("rise", [0.1, -0.1])
def test_twenty_stairs_hold_apex_and_speed(rise):
    log = run_ground_steps(P, [rise] * 20, 1.1, 5.0, 1.1, 5.0)
    assert log.ok and log.hops == 20
    assert np.max(np.abs(log.apex_height - 1.1)) < 0.01
    assert np.max(np.abs(log.speed - 5.0)) < 0.05
    assert log.ground[-1] == pytest.approx(20 * rise)


def test_infeasible_targets_are_flagged_not_raised():
    # the next apex cannot be higher than the energy allows
    r = running_deadbeat(P, 1.0, 5.0, 0.0, 3.0)
    assert not r.feasible and r.predicted_apex < 3.0 and "unreachable" in r.message
    # the best it can do really is what it predicts
    sim = apex_map(P, 1.0, 5.0, r.alpha, 0.0)
    assert sim.apex_height == pytest.approx(r.predicted_apex, abs=1e-9)
    # a step up taller than the apex: no angle touches down
    r = running_deadbeat(P, 1.0, 5.0, 0.5, 1.0, 5.0)
    assert not r.feasible and math.isnan(r.predicted_apex)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(apex_height=float("nan")), "apex_height"),
        (dict(speed=-0.1), "speed"),
        (dict(ground_height=float("inf")), "ground_height"),
        (dict(target_apex=0.0), "target_apex"),
        (dict(target_speed=-2.0), "target_speed"),
    ],
)
def test_bad_inputs_raise_input_error_naming_the_field(kwargs, field):
    args = dict(params=P, apex_height=1.0, speed=5.0, ground_height=0.0, target_apex=1.0)
    args.update(kwargs)
    with pytest.raises(InputError, match=field):
        running_deadbeat(**args)


@pytest.fixture(scope="module")
def table():
    return RunningDeadbeatTable(P, relative_apex=(0.95, 1.3), speed=(4.5, 5.5),
                                target_apex=(1.1, 1.1), target_speed=(5.0, 5.0),
                                nodes=(15, 11, 1, 1))  # fmt: skip


def test_table_matches_the_exact_deadbeat(table):
    err_alpha, err_apex = table.max_error(n_samples=60, seed=1)
    assert err_alpha < 1e-3
    assert err_apex < 5e-3
    # same signature as running_deadbeat; queries outside fall back to the exact solver
    r = table(P, 1.1, 5.0, 0.05, 1.1, 5.0)
    ex = running_deadbeat(P, 1.1, 5.0, 0.05, 1.1, 5.0)
    assert r.feasible and abs(r.alpha - ex.alpha) < 1e-3
    misses = table.misses
    far = table(P, 2.0, 3.0, 0.0, 1.1, 5.0)
    assert table.misses == misses + 1
    assert far == running_deadbeat(P, 2.0, 3.0, 0.0, 1.1, 5.0)
    with pytest.raises(InputError, match="params"):
        table(SlipParams(stiffness=1e4), 1.1, 5.0, 0.0, 1.1, 5.0)


def test_table_controller_runs_random_stairs(table):
    rng = np.random.default_rng(0)
    log = run_ground_steps(P, rng.uniform(-0.1, 0.1, 30), 1.1, 5.0, 1.1, 5.0, policy=table)
    assert log.ok
    assert np.max(np.abs(log.apex_height - 1.1)) < 0.01


def test_noisy_runs_are_reproducible_from_the_seed(table):
    def run(seed):
        rng = np.random.default_rng(seed)
        steps = rng.uniform(-0.1, 0.1, 20)
        return run_ground_steps(P, steps, 1.1, 5.0, 1.1, 5.0, policy=table, noise=(0.02, 0.1),
                                rng=rng)  # fmt: skip

    a, b = run(7), run(7)
    assert np.array_equal(a.apex_height, b.apex_height) and a.status == b.status
    with pytest.raises(InputError, match="rng"):
        run_ground_steps(P, [0.0], 1.1, 5.0, 1.1, 5.0, noise=(0.01, 0.0))


def _check_footholds(stairs: Staircase, log, margin: float):
    edges = stairs.nosings
    for fx, lvl in zip(log.foot_x, log.ground, strict=True):
        assert np.min(np.abs(edges - fx)) >= margin - 1e-9
        assert stairs.height(fx) == pytest.approx(lvl, abs=1e-12)


@pytest.mark.parametrize(
    "rise, tread, speed, apex",
    [
        (0.1, 0.5, 5.0, 1.3),  # 10 cm / 0.5 m at running speed, up and down
        (-0.1, 0.5, 5.0, 1.1),
        (0.17, 0.28, 1.0, 1.4),  # human stairs: slow bounding, several treads a hop
        (-0.17, 0.28, 1.0, 1.0),
    ],
)
def test_footholds_keep_clear_of_nosings(rise, tread, speed, apex):
    stairs = Staircase(rise, tread, 12, 1.0)
    top = 1.0 + 12 * tread
    log, plans = run_course(P, stairs, 0.0, apex, speed, apex, speed, x_end=top + 3.0,
                            margin=0.05)  # fmt: skip
    assert log.ok and log.ground[-1] == pytest.approx(12 * rise)
    _check_footholds(stairs, log, 0.05)
    assert all(p.edge_distance >= 0.05 for p in plans)
    # the step length comes from speed changes; the speed stays within a factor 2 of target
    assert np.all((log.speed > 0.25 * speed) & (log.speed < 2.0 * speed))
    # and the apex is held above the ground it was aimed over
    assert np.all(log.apex_height >= apex - 1e-6)


def test_foothold_is_the_plain_deadbeat_when_it_is_clear_of_edges():
    flat = Staircase(0.0, 100.0, 1, 50.0)  # level ground, no edge within reach
    plan = choose_foothold(P, flat, 0.0, 0.0, 1.1, 5.0, 1.1, 5.0, lookahead=False)
    ex = running_deadbeat(P, 1.1, 5.0, 0.0, 1.1, 5.0)
    assert plan.found
    assert abs(plan.decision.alpha - ex.alpha) < 1e-6
    assert abs(plan.decision.predicted_speed - 5.0) < 1e-5
    assert abs(plan.foot_x - ex.foot_x) < 1e-5


def test_time_based_blind_policy_beats_a_fixed_angle_on_unknown_steps():
    y, v = 1.0, 5.0
    nom = running_deadbeat(P, y, v, 0.0, y, v)
    fixed = AngleSchedule(np.array([0.0, 1.0]), np.array([nom.alpha, nom.alpha]))

    @lru_cache(maxsize=64)
    def schedule(yy, vv):
        return time_based_schedule(P, yy, vv, y, v, nodes=25)

    def survives(policy, energy):
        def f(h):
            target = (y, v) if energy else None
            log = blind_run(P, [h] + [0.0] * 4, y, v, policy, energy_target=target,
                            min_leg_length=0.5)  # fmt: skip
            return log.ok

        return f

    tb = survives(lambda yy, vv: schedule(round(yy, 9), round(vv, 9)), True)
    up_fixed = largest_survived_step(survives(lambda yy, vv: fixed, False), +1, step=0.05)
    up_tb = largest_survived_step(tb, +1, step=0.05, limit=0.5)
    assert up_fixed < 0.1 <= up_tb
    # on flat ground after a surprise 20 cm drop the time-based policy is back on target
    log = blind_run(P, [-0.2, 0.0, 0.0], y, v, lambda yy, vv: schedule(round(yy, 9), round(vv, 9)),
                    energy_target=(y, v))  # fmt: skip
    assert log.ok and np.allclose(log.apex_height, y, atol=1e-3)
