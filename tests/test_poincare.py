"""Generic Poincare tools on maps with known answers."""

import numpy as np
import pytest

from leg_sim.templates.poincare import find_fixed_point, iterate_perturbation, jacobian_fd

A = np.array([[0.5, 0.2], [0.1, 0.3]])  # real eigenvalues 0.573, 0.227
C = np.array([1.0, -2.0])
X_STAR = np.linalg.solve(np.eye(2) - A, C)


def affine(x):
    return A @ x + C


def test_newton_finds_the_fixed_point_of_an_affine_map_and_its_eigenvalues():
    fp = find_fixed_point(affine, np.zeros(2))
    assert fp.converged
    np.testing.assert_allclose(fp.x, X_STAR, atol=1e-10)
    expected = np.sort_complex(np.linalg.eigvals(A))
    np.testing.assert_allclose(np.sort_complex(fp.eigenvalues), expected, atol=1e-7)
    assert fp.stable


def test_jacobian_of_a_nonlinear_map_matches_the_analytic_one():
    def f(x):
        return np.array([np.sin(x[0]) * x[1], x[0] ** 2 + np.exp(x[1])])

    x = np.array([0.3, -0.7])
    exact = np.array([[np.cos(x[0]) * x[1], np.sin(x[0])], [2 * x[0], np.exp(x[1])]])
    np.testing.assert_allclose(jacobian_fd(f, x), exact, atol=1e-8)


def test_iterated_growth_matches_spectral_radius_for_stable_and_unstable_maps():
    for scale, stable in ((1.0, True), (3.0, False)):
        a = A * scale
        c = C

        def f(x, a=a, c=c):
            return a @ x + c

        x_star = np.linalg.solve(np.eye(2) - a, c)
        rho = np.max(np.abs(np.linalg.eigvals(a)))
        tr = iterate_perturbation(f, x_star, np.array([1e-4, 1e-4]), 50)
        assert tr.growth_per_iteration == pytest.approx(rho, rel=0.01)
        assert tr.converges is stable


def test_newton_reports_failure_when_the_map_fails_everywhere():
    fp = find_fixed_point(lambda x: np.full(2, np.nan), np.zeros(2))
    assert not fp.converged and not fp.stable
    assert "fails" in fp.message
