"""The phase I-III state machine of the jointed leg and its touchdown-angle tracking."""

from __future__ import annotations

import math

import pytest

from leg_sim.commands.hop import hop


@pytest.fixture(scope="module")
def flat_run():
    from leg_sim.terrain import Course, Flat

    return hop(Course([Flat(length=8.0)], name="flat"), speed=1.5, max_time=5.0)


def test_every_hop_goes_through_I_IIa_IIb_III_in_order(flat_run):
    phases = [p for _, p in flat_run.controller.phase_log]
    cycle = ["I", "IIa", "IIb", "III"]
    start = phases.index("I")
    seq = phases[start:]
    assert len(seq) >= 4 * 6
    for i, p in enumerate(seq):
        assert p == cycle[i % 4], seq


def test_touchdown_angle_tracked_within_1_degree(flat_run):
    errs = flat_run.controller.touchdown_errors
    assert len(errs) >= 6
    assert max(abs(e) for e in errs) < math.radians(1.0)


def test_template_prediction_after_fitting_is_close(flat_run):
    ta = flat_run.summary["template_anchor"]
    assert ta["fitted_height"]["max_abs"] < 0.01
    assert ta["fitted_speed"]["max_abs"] < 0.05


@pytest.mark.parametrize(
    "lift, dz, dv, replanned",
    [
        (0.1, 0.001, 0.002, False),
        (0.1, 0.02, 0.0, True),
        (0.1, 0.0, 0.05, True),
    ],
)
def test_a_flight_that_left_its_liftoff_plan_is_planned_again_at_the_apex(lift, dz, dv, replanned):
    """The landing is planned at liftoff from the ballistic apex; when the apex reached is
    centimetres off (the foot touched the tread again as it left) it is planned again
    from the apex, replacing the liftoff plan (one record per flight). ``lift`` (m) raises
    the planned apex of the recorded state."""
    import types

    import numpy as np

    from leg_sim.terrain import Course, Flat

    run = hop(Course([Flat(length=8.0)], name="flat"), speed=1.0, max_time=1.2)
    c = run.controller
    c._planned, c._pending = True, None
    c._flight = None  # no flight samples: the apex's own sample is the apex state
    rec = c._current
    rec.apex_height += lift
    n = len(c.hops)
    z = rec.apex_height + c._ground - c._hip_offset + dz  # CoM height of the apex reached
    o = types.SimpleNamespace(time=rec.apex_time, body_pos=np.array([rec.apex_x, z]))
    c._on_apex(o, (rec.apex_x, z, rec.speed + dv, 0.0))
    assert len(c.hops) == n
    assert c.hops[-1].replanned is replanned
    if replanned:
        assert c.hops[-1] is c._current and c._current is not rec
        assert c._current.apex_height == pytest.approx(rec.apex_height + dz, abs=1e-12)
        assert c._current.speed == pytest.approx(rec.speed + dv, abs=1e-12)
        assert c._alpha == c._current.alpha
    else:
        assert c.hops[-1] is rec


def test_flight_estimate_recovers_a_ballistic_flight():
    """Exact samples of a parabola give its liftoff state and apex to round-off; with white
    noise the fitted apex is ~sqrt(n) times closer than one sample (seeded)."""
    import numpy as np

    from controllers.hopper.flight_estimate import FlightEstimate

    g, t0 = 9.81, 2.0
    x0, z0, vx, vz = 1.0, 0.9, 0.8, 2.2
    ts = t0 + np.arange(0, 45) * 0.005  # every 5 ms up to just past the apex (0.224 s)

    def flight(t):
        tau = t - t0
        return x0 + vx * tau, z0 + vz * tau - 0.5 * g * tau * tau, vx, vz - g * tau

    est = FlightEstimate(g, t0)
    for t in ts:
        est.add(float(t), flight(t))
    assert np.allclose(est.liftoff_state(), (x0, z0, vx, vz), atol=1e-12)
    t_ap, x_ap, z_ap, v_ap = est.apex()
    assert t_ap == pytest.approx(t0 + vz / g, abs=1e-12)
    assert z_ap == pytest.approx(z0 + vz * vz / (2 * g), abs=1e-12)
    assert x_ap == pytest.approx(x0 + vx * vz / g, abs=1e-12)

    rng = np.random.default_rng(5)
    sx, sv = 0.02, 0.1
    fit_err, one_err = [], []
    for _ in range(200):
        est = FlightEstimate(g, t0)
        for t in ts:
            x, z, u, w = flight(t)
            n = rng.standard_normal(4)
            est.add(float(t), (x + sx * n[0], z + sx * n[1], u + sv * n[2], w + sv * n[3]))
        fit_err.append(est.apex()[2] - (z0 + vz * vz / (2 * g)))
        one_err.append(sx * rng.standard_normal())  # one sample's height error
    assert np.std(fit_err) < 0.35 * np.std(one_err)


def test_the_apex_state_is_the_flights_fit_not_one_noisy_sample():
    """The controller's apex state (and the replan decision) comes from every CoM sample
    since liftoff: a last sample 3 cm and 0.1 m/s off changes nothing."""
    import types

    import numpy as np

    from controllers.hopper.flight_estimate import FlightEstimate
    from leg_sim.terrain import Course, Flat

    run = hop(Course([Flat(length=8.0)], name="flat"), speed=1.0, max_time=1.2)
    c = run.controller
    c._planned, c._pending = True, None
    rec = c._current
    g = c.leg.gravity
    # The planned apex's flight, sampled from 0.2 s before it.
    zc = rec.apex_height + c._ground - c._hip_offset  # CoM height at the planned apex
    t_ap = rec.apex_time
    est = FlightEstimate(g, t_ap - 0.2)
    for k in range(21):
        tau = t_ap - (t_ap - 0.2 + 0.01 * k)
        est.add(
            t_ap - tau, (rec.apex_x - rec.speed * tau, zc - 0.5 * g * tau * tau, rec.speed, g * tau)
        )
    c._flight = est
    n = len(c.hops)
    o = types.SimpleNamespace(time=t_ap, body_pos=np.array([rec.apex_x, zc + 0.03]))
    c._on_apex(o, (rec.apex_x, zc + 0.03, rec.speed + 0.1, 0.0))
    assert len(c.hops) == n and c.hops[-1] is rec and not rec.replanned


def test_a_brush_on_a_nosing_is_not_a_stance():
    """Default stairs through the estimator, seed 5: 50 ms before its landing at the
    stairs' top the falling foot clips a nosing (one control call over 3 kN, 20 ms of
    contact). Taken as a stance and a liftoff, that planned the landing again 20 ms
    before it, too late for the swing (landed 2.73 deg off). As a brush, shorter than
    any stance (0.19 s or more), the landing keeps its plan: every touchdown within
    1 deg, and the brush is on record."""
    run = hop("default", seed=5, estimator=True)
    s = run.summary
    assert s["status"] == "completed", s["message"]
    assert s["touchdown_angle_error_max_deg"] < 1.0
    assert any(15.3 < t < 15.34 for t in run.controller.brushes), run.controller.brushes
    # Every recorded touchdown is a stance's: none is shorter than the brush time.
    log = run.controller.phase_log
    stances = [t1 - t0 for (t0, p0), (t1, _) in zip(log[:-1], log[1:], strict=True) if p0 == "I"]
    brushes = [d for d in stances if d < run.controller.gains.brush_time]
    assert len(brushes) == len(run.controller.brushes)
    assert min(d for d in stances if d >= run.controller.gains.brush_time) > 0.15
