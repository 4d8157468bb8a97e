"""The jointed leg's calibrated stance model (:mod:`controllers.hopper.calibration`): the
stored calibration is what the calibration run makes, the thrust inverts the model, the
limits are the model's maxima, and bad calibration files get one clear error."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from controllers.hopper.calibration import (
    CALIBRATION_PATH,
    PRIOR,
    AnchorCalibration,
    leg_fingerprint,
)
from controllers.hopper.phases import PhaseController
from leg_sim.cli import main
from leg_sim.physics import leg_params, load_robot
from leg_sim.validation import InputError


@pytest.fixture(scope="module")
def leg():
    return leg_params(load_robot())


@pytest.fixture(scope="module")
def stored(leg):
    return AnchorCalibration.load(CALIBRATION_PATH)


def test_stored_calibration_is_the_calibration_run_of_this_leg(leg, stored):
    """models/leg_calibration.json is for models/leg.xml and is reproduced by the run that
    made it (so it cannot go stale or be edited by hand unnoticed)."""
    from leg_sim.commands.calibrate import calibrate

    assert stored.matches(leg)
    fresh = calibrate()
    # Same MuJoCo, same bits; across MuJoCo's releases the solver's round-off moves the
    # fit's coefficients in their 8th digit (4.0.1 against 4.1.0: 1.3e-8 relative), while
    # a stale file or a hand edit moves them by far more.
    for name in ("push", "pull", "apex_offset", "compression"):
        np.testing.assert_allclose(
            getattr(fresh, name), getattr(stored, name), rtol=1e-6, atol=1e-9
        )
    assert fresh.stances == stored.stances >= 100
    # The fit explains the calibration stances to about a joule (push, pull) and their
    # apexes to under a millimetre.
    assert fresh.residual_sd["push"] < 2.5 and fresh.residual_sd["pull"] < 2.5
    assert fresh.residual_sd["apex_offset"] < 1e-3


def test_controller_uses_the_stored_calibration_only_for_its_leg(leg, stored):
    assert PhaseController(leg).calibration == stored
    other = dataclasses.replace(leg, k1=leg.k1 * 1.1)
    cal = PhaseController(other).calibration
    assert cal.stances == 0 and cal.push == PRIOR and cal.k1 == other.k1


def _states(rng, n):
    for _ in range(n):
        c1b = rng.uniform(0.02, 0.15)
        imp, damp = rng.uniform(0.0, 20.0), rng.uniform(0.0, 40.0)
        yield c1b, imp, damp, rng.normal(0.0, 150.0)


def test_thrust_delivers_the_energy_asked_for_or_is_saturated(stored):
    rng = np.random.default_rng(3)
    n_sat = n_ok = 0
    for c1b, imp, damp, e in _states(rng, 5000):
        f, w, sat = stored.thrust_for(e, c1b, imp, damp)
        lp, lq = stored.zero_thrust(imp, damp)
        if lq < e < lp:
            assert f == 0.0 and w == 0.0 and not sat
            continue
        if sat:
            n_sat += 1
            limit = stored.push_limit(c1b) if f > 0 else stored.pull_limit(c1b)
            assert abs(f) == pytest.approx(limit, rel=1e-12)
            reach = stored.push_capacity(c1b) if e >= lp else stored.pull_capacity(c1b)
            assert (e - lp if e >= lp else lq - e) > reach * (1.0 - 1e-9)
        else:
            n_ok += 1
            assert stored.delivered(w, abs(f), imp, damp) == pytest.approx(e, abs=1e-8)
            # The work is the formula's for the thrust returned.
            want = f * c1b if f > 0 else f * (c1b + f / stored.k1)
            assert w == pytest.approx(want, rel=1e-12)
    assert n_sat > 100 and n_ok > 1000


def test_limits_are_the_models_maxima_over_the_thrusts_range(stored):
    """The push/pull capacity is the largest energy change over every thrust the model
    is used for (up to the limit, the pull up to k1 c1_b / 2), found on a fine grid."""
    a_push, b_push = stored.push[:2]
    a_pull, b_pull = stored.pull[:2]
    k1 = stored.k1
    for c1b in (0.02, 0.05, 0.08, 0.12, 0.15):
        f = np.linspace(0.0, stored.thrust_limit, 30001)
        push = a_push * f * c1b + b_push * f * f / k1
        assert stored.push_capacity(c1b) == pytest.approx(push.max(), rel=1e-6)
        f = f[f <= 0.5 * k1 * c1b]
        pull = a_pull * f * (c1b - f / k1) - b_pull * f * f / k1
        assert stored.pull_capacity(c1b) == pytest.approx(pull.max(), rel=1e-6)


def test_prior_is_the_lossless_actuator(leg):
    """Uncalibrated: the work F c1_b reaches the template less the loss estimates."""
    prior = AnchorCalibration.prior(leg)
    f, w, sat = prior.thrust_for(100.0, 0.1, 5.0, 10.0)
    assert f == pytest.approx(115.0 / 0.1) and w == pytest.approx(115.0) and not sat
    assert prior.apex_height_offset(2.0) == 0.0
    assert prior.upper_compression(0.07) == 0.07


def test_calibration_round_trips_through_json(stored, tmp_path):
    p = tmp_path / "cal.json"
    p.write_text(json.dumps(stored.to_dict()))
    assert AnchorCalibration.load(p) == stored


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda d: d.pop("push"), "push"),
        (lambda d: d.update(pull=[1.0, 2.0]), "pull"),
        (lambda d: d.update(apex_offset=["a", 0.0]), "apex_offset"),
        (lambda d: d.update(k1=-5.0), "k1"),
        (lambda d: d.update(compression=[0.0, math.inf]), "compression"),
    ],
)
def test_a_bad_calibration_file_names_the_field(stored, tmp_path, change, field):
    d = json.loads(json.dumps(stored.to_dict()))
    change(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match=field):
        AnchorCalibration.load(p)


def test_calibrate_command_writes_a_calibration_the_controller_loads(leg, tmp_path, capsys):
    out = tmp_path / "cal.json"
    assert main(["calibrate", "--hops", "45", "--out", str(out)]) == 0
    cal = AnchorCalibration.load(out)
    assert cal.matches(leg) and cal.stances >= 40
    assert AnchorCalibration.for_leg(leg, out) == cal
    assert main(["calibrate", "--hops", "3", "--out", str(out)]) == 2
    assert "--hops" in capsys.readouterr().err
    # An output that cannot be written is refused before the calibration runs.
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["calibrate", "--out", str(blocker / "cal.json")]) == 2
    assert "not writable" in capsys.readouterr().err


def test_fingerprint_reads_back_from_json(leg):
    fp = leg_fingerprint(leg)
    assert json.loads(json.dumps(fp)) == fp
    assert "k1" in fp and "knee_range" in fp


def test_a_plan_beyond_the_thrust_gets_the_most_it_has_and_its_prediction(leg):
    """A plan asking more than the thrust can add (the level-ground deadbeat does not check)
    is cut to the model's reach at the planned compression, and its prediction is the
    template's for the energy that is left; a plan within reach is left alone."""
    import types

    from controllers.hopper.template_fit import template_step
    from controllers.stairs.energy import stance_need
    from controllers.stairs.planner import HopRecord

    ctl = PhaseController(leg)
    ctl.reset(
        types.SimpleNamespace(
            time=0.0,
            foot_force=0.0,
            terrain=None,
            body_pos=np.array([0.0, 1.1]),
            body_vel=np.array([1.0, 0.0]),
            joint_pos=np.array([0.0, 0.0, 0.0, 0.0]),
            joint_vel=np.zeros(4),
        )
    )

    def plan(energy):
        step = template_step(ctl.template, 1.1, 1.0, 1.45, 0.0, energy)
        return HopRecord(
            0.0, 0.0, 1.1, 1.0, 0.0, 0.0, 1.1, 1.0, 1.45, energy,
            step.apex_height, step.speed, step.apex_height, step.speed, True, "ok",
        )  # fmt: skip

    within = plan(50.0)
    before = dataclasses.astuple(within)
    ctl.planner.limit_to_thrust(within)
    assert dataclasses.astuple(within) == before
    big = plan(400.0)
    ctl.planner.limit_to_thrust(big)
    assert big.energy_input < 400.0 and big.message.endswith("thrust-limited")
    step = template_step(ctl.template, 1.1, 1.0, 1.45, 0.0, big.energy_input)
    assert big.predicted_apex == step.apex_height and big.predicted_speed == step.speed
    # Exactly at the reach: the stance model's zero-thrust energy plus the push's most.
    need, lim = stance_need(
        1.1, 1.0, 1.45, 0.0, big.energy_input, step.bottom_length, ctl.planner.energy.params
    )
    assert need == pytest.approx(lim, rel=1e-12)


def test_a_leg_with_too_few_pulls_hops_more_calibration_runs(monkeypatch):
    """A leg design whose first run shows too few pulls (or ends early) gets further
    first-stage runs with new seeds instead of a failed calibration; one that never does
    still fails with the fit's one sentence."""
    from leg_sim.commands import calibrate as cal_cmd
    from leg_sim.validation import InputError

    seeds: list[int] = []
    monkeypatch.setattr(
        cal_cmd, "calibration_run", lambda cal, *, hops, seed, leg_edit: seeds.append(seed) or []
    )
    monkeypatch.setattr(cal_cmd, "stance_samples", lambda hops, leg, template: [object()])
    fits: list[int] = []

    def fit(samples, leg):
        fits.append(len(samples))
        if len(samples) < 3:
            raise InputError(
                "calibration: 1 pull stances with |work| >= 5.0 J; at least 15 are needed"
            )
        return "fitted"

    monkeypatch.setattr("controllers.hopper.calibration.fit_calibration", fit)
    assert cal_cmd.calibrate(hops=4, seed=7) == "fitted"
    step = cal_cmd.EXTRA_SEED_STEP
    assert seeds == [7, 7 + step, 7 + 2 * step, 8]  # two extra first-stage runs, then the second
    assert fits == [1, 2, 3, 4]
    seeds.clear()
    monkeypatch.setattr(cal_cmd, "stance_samples", lambda hops, leg, template: [])
    with pytest.raises(InputError, match="pull stances"):
        cal_cmd.calibrate(hops=4, seed=7)
    assert len(seeds) == 1 + cal_cmd.EXTRA_RUNS


def test_a_leg_design_is_calibrated_once_per_process(monkeypatch):
    """Every rollout of a study asks for its design's calibration: it is made once."""
    from leg_sim.commands import calibrate as cal_cmd

    calls = []
    monkeypatch.setattr(cal_cmd, "calibrate", lambda **kw: calls.append(kw) or "cal")
    cal_cmd.calibrated_once.cache_clear()
    try:
        for _ in range(3):
            assert cal_cmd.calibrated_once('{"k1": 1}', "a test", leg_edit="design") == "cal"
        assert len(calls) == 1
    finally:
        cal_cmd.calibrated_once.cache_clear()
