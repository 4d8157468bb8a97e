"""The biped runs: 30 strides at 3 m/s on flat ground, the legs alternating flight and
single stance (flight present, no double support, measured from the foot forces), the
torso upright, each apex near the running target that the SLIP deadbeat steers to."""

from __future__ import annotations

import json
import math

import pytest

from controllers.walker.run_params import RunGait
from leg_sim.biped_physics import biped_scene
from leg_sim.biped_push import TorsoPush
from leg_sim.cli import main
from leg_sim.commands.walk_run import run_biped
from leg_sim.validation import InputError
from leg_sim.walk_metrics import contact_intervals

#: 14 s of running: about 30 steps (a step, stance and flight, takes about 0.46 s).
RUN_TIME = 14.0
#: The pushes come at the first mid-stance after this (s): the run has settled.
PUSH_AFTER = 8.0
#: How long (s) a pushed run goes on after its push: about 9 steps.
AFTER_PUSH = 4.5


@pytest.fixture(scope="module")
def flat_run():
    return run_biped(None, speed=3.0, seed=0, max_time=RUN_TIME)


def _stance_after(result, time: float) -> tuple[float, float]:
    """(touchdown, liftoff) times (s) of the first stance that starts after ``time``."""
    down = next(e.time for e in result.of_kind("touchdown") if e.time > time)
    return down, next(e.time for e in result.of_kind("liftoff") if e.time > down)


@pytest.fixture(scope="module")
def mid_stance_pushes(flat_run):
    """A forward 20 N s push starting at mid-stance (the unpushed run's, same seed up to
    the push), seeds 0 and 1."""
    down, up = _stance_after(flat_run.result, PUSH_AFTER)
    push = TorsoPush(20.0, 0.5 * (down + up))
    return {seed: run_biped(None, speed=3.0, seed=seed, max_time=push.time + AFTER_PUSH,
                            push=push) for seed in (0, 1)}  # fmt: skip


def test_the_biped_runs_30_strides_at_3_m_s_without_a_fall(flat_run):
    s = flat_run.summary
    assert s["status"] == "timeout", s["message"]  # still running when time ran out
    assert s["strides"] >= 30
    assert 2.8 <= s["mean_speed"] <= 3.2


def test_running_has_flight_and_no_double_support(flat_run):
    """From the touch sensors' events: the feet are both off the ground for a large part
    of the time and never both loaded; every touchdown lands out of a flight."""
    s = flat_run.summary
    assert s["flight_fraction"] > 0.3
    assert s["double_support_fraction"] == 0.0
    res = flat_run.result
    loaded = contact_intervals(res.events, ("left", "right"), 0.0, res.end_time, {})
    downs = res.of_kind("touchdown")
    assert len(downs) >= 30
    for e in downs:
        other = "right" if e.foot == "left" else "left"
        assert not any(a <= e.time <= b for a, b in loaded[other]), e
    # The legs alternate: no foot lands twice in a row.
    feet = [e.foot for e in downs]
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False))


def test_the_torso_stays_upright_when_running(flat_run):
    assert flat_run.summary["torso_pitch_rms"] < 0.06  # rad (measured 0.027)


def test_each_apex_meets_the_running_target(flat_run):
    """The apexes after the start's settling hold the target height and speed (within
    2 cm and 0.1 m/s rms; measured 7.6 mm and 0.034 m/s), the SLIP template predicts each
    next apex within 2 cm rms (measured 11 mm), and the touchdown angles stay near the
    template's own for the target (69.5 deg)."""
    s = flat_run.summary
    dy, dv = s["apex_error_rms"]
    assert dy < 0.02 and dv < 0.1
    assert s["apex_prediction_rms"] < 0.02
    assert s["apexes"] >= 30
    nominal = flat_run.controller.nominal_alpha()
    assert math.degrees(nominal) == pytest.approx(69.5, abs=0.1)
    for a in flat_run.controller.apexes:
        assert abs(a.alpha - nominal) < math.radians(3.0), a


def test_run_json_reports_the_gait(capsys):
    rc = main(["walk", "--gait", "run", "--max-time", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0, out
    assert out["gait"] == "run" and out["status"] == "timeout"
    assert out["flight_fraction"] > 0.3 and out["double_support_fraction"] == 0.0
    assert out["target_speed"] == 3.0 and len(out["apex_error_rms"]) == 2
    assert out["strides"] >= 3 and out["cost_of_transport"] > 0.0
    assert set(out["drives"]) == {f"{s}_{d}" for s in ("left", "right")
                                  for d in ("hip", "knee", "thrust")}  # fmt: skip


def test_run_settings_refuse_values_out_of_range():
    with pytest.raises(InputError, match="apex_height"):
        RunGait(apex_height=2.0)
    with pytest.raises(InputError, match="run_speed"):
        RunGait(run_speed=-1.0)


def test_a_flight_start_refuses_feet_in_the_ground():
    physics = biped_scene()
    with pytest.raises(InputError, match="left foot"):
        physics.set_flight_state(height=0.8, hips=(0.0, 0.6))


def test_a_20_n_s_push_at_mid_stance_is_recovered_within_4_strides(mid_stance_pushes):
    """The push moves the next apex's speed well out of the band (measured +0.25 m/s);
    the stance's brake sheds the extra energy and the apexes are back within 2 cm and
    0.1 m/s of their pre-push mean within 4 strides (measured 2, seeds 0-3)."""
    for seed, run in mid_stance_pushes.items():
        s = run.summary
        assert s["status"] == "timeout", (seed, s["message"])
        push = s["push"]
        after = [a for a in run.controller.apexes if a.time > push["time"]]
        before = [a for a in run.controller.apexes if a.time <= push["time"]][-4:]
        mean_speed = sum(a.speed for a in before) / len(before)
        assert after[0].speed > mean_speed + 0.15, seed  # the push did throw it
        assert push["recovery_strides"] is not None and push["recovery_strides"] <= 4, seed


def test_a_pushed_run_holds_its_apex_height_while_the_brake_sheds_the_energy(
    mid_stance_pushes,
):
    """The push's energy (over 40 J above the target at the next apex) goes into speed,
    not height: the stance's brake takes it out over the next apexes as the deadbeat
    planned, so every apex stays within 2 cm of the height before the push (without the
    brake, the plan asking the stance for energy it could not take, they rose 4 cm), and
    the excess is under 15 J three apexes on."""
    run = mid_stance_pushes[0]
    ctl, t = run.controller, run.summary["push"]["time"]
    before = [a.height for a in ctl.apexes if a.time <= t][-4:]
    after = [a for a in ctl.apexes if a.time > t]
    assert after[0].energy - ctl.target_energy > 40.0
    assert after[3].energy - ctl.target_energy < 15.0
    reference = sum(before) / len(before)
    assert max(abs(a.height - reference) for a in after) < 0.02


def test_at_2_5_m_s_the_run_is_steady_and_a_push_is_recovered_within_4_strides():
    """At 2.5 m/s the run's apex is 1.025 m (the apex blends from the slow run's 1.05 m
    at 2 m/s to the default 1.0 m at 3 m/s: run_params.APEX_BLEND_SPEEDS): the unpushed
    run's apexes stay within 1 cm and 0.05 m/s rms of the target (measured 2.3 mm and
    0.014 m/s, seeds 0-3; at the 1.0 m apex 21 mm and 0.107 m/s), and a 20 N s push at
    mid-stance on seed 1 is back within 4 strides (measured 2, seeds 0-7; at 1.0 m 5)."""
    plain = run_biped(None, speed=2.5, seed=1, max_time=RUN_TIME)
    assert plain.controller.gait.apex_height == pytest.approx(1.025)
    dy, dv = plain.summary["apex_error_rms"]
    assert dy < 0.01 and dv < 0.05
    down, up = _stance_after(plain.result, PUSH_AFTER)
    push = TorsoPush(20.0, 0.5 * (down + up))
    run = run_biped(None, speed=2.5, seed=1, max_time=push.time + AFTER_PUSH, push=push)
    assert run.summary["status"] == "timeout", run.summary["message"]
    strides = run.summary["push"]["recovery_strides"]
    assert strides is not None and strides <= 4
