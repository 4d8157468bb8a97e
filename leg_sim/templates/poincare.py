"""Poincare-map tools: fixed points by Newton, finite-difference Jacobians, eigenvalues,
and direct iteration of a perturbation (the second method that confirms a verdict).

A *map* here is any callable ``f(x) -> x_next`` on a 1-D float array that returns an
array of the same shape, or an array containing NaN when the model fails during the
step (fall, backwards motion, ...). All functions are model-agnostic.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from leg_sim.validation import InputError

MapFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class FixedPoint:
    """Result of :func:`find_fixed_point`.

    Attributes:
        x: the fixed point (NaN-filled if Newton failed).
        residual: ``max|f(x) - x|`` at the returned point.
        iterations: Newton iterations used.
        converged: True when ``residual <= tol``.
        jacobian: ``df/dx`` at ``x`` by central differences (NaN if not converged).
        eigenvalues: eigenvalues of ``jacobian``.
        message: why Newton stopped.
    """

    x: np.ndarray
    residual: float
    iterations: int
    converged: bool
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    message: str

    @property
    def max_abs_eigenvalue(self) -> float:
        """Spectral radius of the Jacobian (NaN if unknown)."""
        return float(np.max(np.abs(self.eigenvalues))) if self.eigenvalues.size else float("nan")

    @property
    def stable(self) -> bool:
        """Converged and every eigenvalue strictly inside the unit circle."""
        return bool(self.converged and self.max_abs_eigenvalue < 1.0)


def jacobian_fd(f: MapFn, x: np.ndarray, step: float | np.ndarray = 1e-6) -> np.ndarray:
    """Central finite-difference Jacobian ``J[i, j] = d f_i / d x_j`` at ``x``.

    ``step`` is the absolute perturbation per coordinate (scalar or per-coordinate).
    Returns NaN entries where the map fails on a perturbed point.
    """
    x = np.asarray(x, dtype=float)
    h = np.broadcast_to(np.asarray(step, dtype=float), x.shape)
    n = x.size
    jac = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h[j]
        jac[:, j] = (np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2.0 * h[j])
    return jac


@dataclass(frozen=True)
class RootResult:
    """Result of :func:`newton_root`: ``x`` (best iterate), ``residual`` (max-norm of
    ``F(x)``), ``iterations``, ``converged`` and the reason Newton stopped."""

    x: np.ndarray
    residual: float
    iterations: int
    converged: bool
    message: str


def newton_root(
    F: MapFn,
    x0: np.ndarray,
    *,
    tol: float = 1e-11,
    max_iter: int = 30,
    fd_step: float | np.ndarray = 1e-6,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> RootResult:
    """Solve ``F(x) = 0`` (square system) by damped Newton iteration from ``x0``.

    The Jacobian is by central differences. A step that makes ``F`` fail (NaN) or does
    not reduce the residual is halved up to 20 times. ``bounds`` (lo, hi) clips iterates
    into the model's valid domain.
    """
    x = np.array(x0, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise InputError(f"x0 must be a non-empty 1-D array, got shape {x.shape}.")

    def clip(z):
        return z if bounds is None else np.clip(z, bounds[0], bounds[1])

    x = clip(x)
    r = np.asarray(F(x), dtype=float)
    if not np.all(np.isfinite(r)):
        return RootResult(x, np.inf, 0, False, "map fails at x0")
    res = float(np.max(np.abs(r)))
    it = 0
    message = "converged"
    while res > tol and it < max_iter:
        it += 1
        jac = jacobian_fd(F, x, fd_step)
        if not np.all(np.isfinite(jac)):
            message = "map fails next to the iterate (Jacobian undefined)"
            break
        try:
            dx = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            message = "singular Newton matrix"
            break
        lam = 1.0
        for _ in range(20):
            xn = clip(x + lam * dx)
            rn = np.asarray(F(xn), dtype=float)
            if np.all(np.isfinite(rn)):
                resn = float(np.max(np.abs(rn)))
                if resn < res or resn <= tol:
                    break
            lam *= 0.5
        else:
            message = "line search failed"
            break
        x, r, res = xn, rn, resn
    converged = res <= tol
    if not converged and message == "converged":
        message = f"no convergence in {max_iter} iterations (residual {res:.3g})"
    return RootResult(x, res, it, converged, message)


def find_fixed_point(
    f: MapFn,
    x0: np.ndarray,
    *,
    tol: float = 1e-11,
    max_iter: int = 30,
    fd_step: float | np.ndarray = 1e-6,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> FixedPoint:
    """Solve ``f(x) = x`` by damped Newton (:func:`newton_root` on ``f(x) - x``) from ``x0``;
    at convergence, the Jacobian of ``f`` by central differences and its eigenvalues."""

    def residual(z):
        fz = np.asarray(f(z), dtype=float)
        if fz.shape != z.shape:
            raise InputError(f"the map must return an array of shape {z.shape}, got {fz.shape}.")
        return fz - z

    root = newton_root(
        residual, x0,
        tol=tol, max_iter=max_iter, fd_step=fd_step, bounds=bounds,
    )  # fmt: skip
    n = root.x.size
    if root.converged:
        jac = jacobian_fd(f, root.x, fd_step)
        eig = np.linalg.eigvals(jac) if np.all(np.isfinite(jac)) else np.full(n, np.nan)
        return FixedPoint(root.x, root.residual, root.iterations, True, jac, eig, "converged")
    x = root.x if np.isfinite(root.residual) else np.full(n, np.nan)
    return FixedPoint(
        x, root.residual, root.iterations, False, np.full((n, n), np.nan), np.full(n, np.nan),
        root.message,
    )  # fmt: skip


@dataclass(frozen=True)
class PerturbationTrace:
    """Direct iteration of ``x* + delta`` under the map.

    Attributes:
        deviations: ``|x_k - x*|`` (max-norm) for k = 0..n, NaN after a failure.
        failed_at: iteration index at which the model failed, or -1.
    """

    deviations: np.ndarray
    failed_at: int

    @property
    def growth_per_iteration(self) -> float:
        """Growth factor of the deviation per iteration, from direct iteration alone.

        ``exp`` of the least-squares slope of ``log(deviation)`` over the linear regime:
        iterations while the deviation stays below 100x its initial size (an unstable
        orbit leaves it, and may then saturate on an invariant circle) and above 1e-8 of
        it (below, the map's round-off dominates), skipping the
        first third of that window, where a non-normal Jacobian's transient amplification
        dominates. Comparable to the spectral radius of the Jacobian; a complex pair's
        rotation only adds scatter to the fit.
        """
        d = self.deviations
        finite = np.isfinite(d) & (d > 0)
        if not finite[0]:
            return float("nan")
        inside = finite & (d < 100.0 * d[0]) & (d > 1e-8 * d[0])
        end = int(np.argmin(inside)) if not inside.all() else d.size
        start = end // 3
        if end - start < 3:
            start = max(0, end - 3)
        if end - start < 2:
            return float("nan")
        k = np.arange(start, end)
        slope = np.polyfit(k, np.log(d[start:end]), 1)[0]
        return float(np.exp(slope))

    @property
    def converges(self) -> bool:
        """True when the iteration never failed and the deviation decays (growth < 1)."""
        return bool(self.failed_at < 0 and self.growth_per_iteration < 1.0)


def iterate_perturbation(
    f: MapFn, x_star: np.ndarray, delta: np.ndarray, n_iter: int = 50
) -> PerturbationTrace:
    """Iterate ``f`` ``n_iter`` times from ``x_star + delta``; record the deviations."""
    x_star = np.asarray(x_star, dtype=float)
    x = x_star + np.asarray(delta, dtype=float)
    dev = np.full(n_iter + 1, np.nan)
    dev[0] = float(np.max(np.abs(x - x_star)))
    for k in range(1, n_iter + 1):
        x = np.asarray(f(x), dtype=float)
        if not np.all(np.isfinite(x)):
            return PerturbationTrace(dev, k)
        dev[k] = float(np.max(np.abs(x - x_star)))
    return PerturbationTrace(dev, -1)
