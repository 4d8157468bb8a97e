"""Blind, the leg crosses an unseen single step: a 20 cm drop and a 10 cm rise at 1, 2 and
3 m/s, sensing through the IMU/encoder estimator (issue "A leg a lab could build").

Blind, the controller plans every landing on flat ground; what lets it meet a rise it
cannot see is foot clearance, so a blind hop's default target apex is
:data:`~leg_sim.commands.hop.BLIND_APEX` (1.2 m: the straight 1 m leg's foot is 20 cm above
the take-off ground at the top of the flight). At the known-course default of 1.1 m it is
10 cm, and the 10 cm rise then makes the leg fall at 1 m/s (seeds 0-5, every one; at
2 m/s one of them); the last test keeps that evidence for the blind default.
"""

import pytest

from leg_sim.commands.hop import BLIND_APEX, DEFAULT_APEX, hop

STEP_X = 6.0  # m, where the unseen step is (the first segment's length)


def _single_step(tmp_path, rise: float):
    path = tmp_path / f"step_{rise:+.2f}.toml"
    path.write_text(
        f'name = "single step {rise:+.2f} m"\n'
        f'[[segment]]\nkind = "flat"\nlength = {STEP_X}\n'
        f'[[segment]]\nkind = "stairs"\nrise = {rise}\ntread = 8.0\ncount = 1\n'
    )
    return path


@pytest.mark.parametrize("speed", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("rise", [-0.2, 0.1])
def test_an_unseen_single_step_is_crossed_blind(tmp_path, rise, speed):
    run = hop(_single_step(tmp_path, rise), speed=speed, blind=True, estimator=True, seed=0)
    s = run.summary
    assert s["blind"] and s["estimator"] and s["target_apex"] == BLIND_APEX
    assert s["status"] == "completed", s["message"]  # no fall, no part but the foot touched
    # The course starts at x = 0, so the step's edge is at x = 6 m: the leg hopped on,
    # landing beyond it on the new level, until the course's end at 14 m.
    landed_beyond = [e for e in run.result.of_kind("touchdown") if e.foot_x > STEP_X + 0.05]
    assert len(landed_beyond) >= 3
    if rise > 0:
        assert s["max_step_climbed"] >= rise - 1e-3


def test_the_known_course_apex_does_not_clear_an_unseen_rise_blind(tmp_path):
    """Why the blind default apex is higher: at 1.1 m the unseen 10 cm rise at 1 m/s ends
    in a fall within 3 m past the step (at 2 m/s it did for 5 of seeds 0-5 while the
    filter's height drifted, 1 of 6 since: EstimatorTuning.discrete_plant; at 3 m/s the
    flights are long enough)."""
    s = hop(_single_step(tmp_path, 0.1), speed=1.0, apex=DEFAULT_APEX, blind=True,
            estimator=True, seed=0).summary  # fmt: skip
    assert s["status"] == "fell", s["message"]
    assert STEP_X < s["end_x"] < STEP_X + 3.0
