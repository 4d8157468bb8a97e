"""Bipedal spring-mass walker: conservation, event accuracy, maps and fixed points."""

import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from leg_sim.templates.walker import (
    WalkerParams,
    simulate,
    simulate_batch,
    stride_map,
)
from leg_sim.templates.walker_grid import refine, seed_grid
from leg_sim.templates.walker_numpy import simulate_batch_numpy
from leg_sim.validation import InputError

P = WalkerParams()
STABLE = (807.0, 1.2985, 0.9684)  # a stable fixed point of the grid (complex pair, |l| 0.78)
UNSTABLE = (812.0, 1.2357, 0.955)  # seed Table 1 row 4: real eigenvalues 1.07 and 1.52


def vlo_energy(vlo):
    y, vx, vy = vlo[:, 2], vlo[:, 3], vlo[:, 4]
    return (
        0.5 * P.stiffness * (P.rest_length - y) ** 2
        + P.mass * P.gravity * y
        + 0.5 * P.mass * (vx**2 + vy**2)
    )


def test_energy_drift_over_ten_strides_is_below_1e_6():
    res = simulate(P, 839.0, 1.068, 0.995, 0.0, 10)
    assert res.status == "ok" and res.strides == 10
    drift = np.max(np.abs(vlo_energy(res.vlo) - 839.0)) / 839.0
    assert drift < 1e-6


def test_located_events_match_scipy_dop853_with_events():
    e, a, y0 = STABLE
    res = simulate(P, e, a, y0, 0.0, 1)
    k_m, l0, g = P.stiffness / P.mass, P.rest_length, P.gravity
    v = P.vlo_speed(e, y0)

    def single(toe):
        def rhs(t, s):
            dx = s[0] - toe
            la = math.hypot(dx, s[1])
            f = k_m * (l0 - la) / la
            return [s[2], s[3], f * dx, f * s[1] - g]

        return rhs

    def touchdown(t, s):
        return s[1] - l0 * math.sin(a)

    touchdown.terminal, touchdown.direction = True, -1
    kw = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-13}
    s1 = solve_ivp(single(0.0), (0, 5), [0.0, y0, v, 0.0], events=touchdown, **kw)
    x2 = s1.y_events[0][0][0] + l0 * math.cos(a)

    def double(t, s):
        r1, r2 = single(0.0)(t, s), single(x2)(t, s)
        return [s[2], s[3], r1[2] + r2[2], r1[3] + r2[3] + g]

    def takeoff(t, s):
        return math.hypot(s[0], s[1]) - l0

    takeoff.terminal, takeoff.direction = True, 1
    s2 = solve_ivp(double, (s1.t[-1], 10), s1.y[:, -1], events=takeoff, **kw)

    def vlo(t, s):
        return s[0] - x2

    vlo.terminal, vlo.direction = True, 1
    s3 = solve_ivp(single(x2), (s2.t[-1], 15), s2.y[:, -1], events=vlo, **kw)
    t_vlo, s_vlo = s3.t_events[0][0], s3.y_events[0][0]
    assert res.vlo[1, 0] == pytest.approx(t_vlo, abs=1e-9)
    assert res.vlo[1, 1] == pytest.approx(x2, abs=1e-9)
    np.testing.assert_allclose(res.vlo[1, 2:], s_vlo[1:], atol=1e-9)


def test_event_times_do_not_depend_on_the_step_to_1e_9_s():
    e, a, y0 = UNSTABLE
    r1 = simulate(P, e, a, y0, 0.0, 3, dt=1e-4)
    r2 = simulate(P, e, a, y0, 0.0, 3, dt=3e-5)
    np.testing.assert_allclose(r1.vlo[:, 0], r2.vlo[:, 0], atol=1e-9)


def test_fixed_step_procedure_converges_to_the_accurate_map_as_dt_shrinks():
    e, a, y0 = UNSTABLE
    ref = simulate(P, e, a, y0, 0.0, 1).y[1]
    dts = np.array([1e-3, 1e-4, 1e-5])
    errs = np.array([abs(simulate(P, e, a, y0, 0.0, 1, dt=dt, locate=False).y[1] - ref)
                     for dt in dts])  # fmt: skip
    # Events switch at step ends: first-order convergence, error below 0.02 m/s * dt.
    assert np.all(errs < 0.02 * dts)
    assert errs[2] < errs[0] / 50


def test_refined_fixed_point_maps_to_itself_to_1e_9():
    r = refine(P, *STABLE)
    assert r.converged
    psi = r.fixed_point.x
    np.testing.assert_allclose(stride_map(P, STABLE[0], STABLE[1], psi), psi, atol=1e-9)


@pytest.mark.parametrize("point, stable", [(STABLE, True), (UNSTABLE, False)])
def test_jacobian_eigenvalues_agree_with_iterated_perturbation(point, stable):
    r = refine(P, *point)
    assert r.stable is stable
    assert r.iterated_converges is stable
    assert r.growth == pytest.approx(r.fixed_point.max_abs_eigenvalue, rel=0.03)


def grid_subset():
    g = seed_grid(P)
    sel = np.arange(0, g.size, 7)
    return g.energy[sel], g.alpha[sel], g.y0[sel]


def test_numba_batch_equals_plain_numpy_reference_bit_for_bit():
    e, a, y = grid_subset()
    b = simulate_batch(P, e, a, y, 0.0, 2)
    for compact in (True, False):
        q = simulate_batch_numpy(P, e, a, y, 2, compact=compact)
        np.testing.assert_array_equal(b.strides, q.strides)
        np.testing.assert_array_equal(b.status, q.status)
        np.testing.assert_array_equal(b.vlo, q.vlo)


def test_batch_results_do_not_depend_on_thread_count():
    e, a, y = grid_subset()
    n = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = simulate_batch(P, e, a, y, 0.0, 2)
    finally:
        numba.set_num_threads(n)
    many = simulate_batch(P, e, a, y, 0.0, 2)
    np.testing.assert_array_equal(one.vlo, many.vlo)


def test_batch_with_located_events_matches_the_single_accurate_run():
    e, a, y0 = STABLE
    b = simulate_batch(P, [e], [a], [y0], 0.0, 3, dt=1e-4, locate=True)
    s = simulate(P, e, a, y0, 0.0, 3)
    np.testing.assert_array_equal(b.vlo[0], s.vlo)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"energy": 700.0}, "energy"),  # below the potential energy at y0
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": math.pi / 2}, "alpha"),
        ({"y0": 1.0}, "y0"),
        ({"y0": float("nan")}, "y0"),
        ({"beta0": 2.0}, "beta0"),
    ],
)
def test_bad_start_states_raise_a_clear_error(kwargs, field):
    args = {"energy": 820.0, "alpha": 1.2, "y0": 0.97, "beta0": 0.0} | kwargs
    with pytest.raises(InputError, match=field):
        simulate(P, args["energy"], args["alpha"], args["y0"], args["beta0"])


@pytest.mark.parametrize("field", ["mass", "stiffness", "rest_length", "gravity"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_parameters_raise_a_clear_error(field, value):
    with pytest.raises(InputError, match=field):
        WalkerParams(**{field: value})


def test_seed_grid_is_30000_configurations_containing_table_1():
    g = seed_grid(P)
    assert g.size == 30000
    assert np.unique(g.energy).size == 40 and np.unique(g.alpha).size == 30
    # Table 1's (alpha, y0) are grid points rounded to 3 decimals.
    for e, a, y0 in ((839, 1.068, 0.995), (812, 1.236, 0.953), (800, 1.215, 0.950)):
        d = np.abs(g.energy - e) + np.abs(g.alpha - a) + np.abs(g.y0 - y0)
        assert d.min() < 1e-3
