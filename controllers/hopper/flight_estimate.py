"""The centre of mass's flight from many sensed samples instead of one.

In flight the CoM flies a parabola under gravity whatever the leg does, so every sample
of the CoM (the torso estimate plus the leg's joints, :class:`LegKinematics.com`) since
liftoff says something about the same four numbers: where it was and how fast it moved
at liftoff. With white noise on the estimate, the mean of ``n`` samples has ``sqrt(n)``
times less of it than one sample, which is what the landing was planned from at liftoff.
At the apex the planner uses this estimate to decide whether (and from what state) to
plan the landing again. Units: m, m/s, s.
"""

from __future__ import annotations

import math


class FlightEstimate:
    """Running least-squares fit of the CoM's ballistic flight since ``t0`` (s).

    The horizontal velocity is the mean of the sampled ``vx``; the vertical velocity at
    ``t0`` the mean of ``vz + g tau`` (``tau = t - t0``); the positions at ``t0`` the means
    of ``x - vx tau`` and ``z + g tau^2 / 2 - vz0 tau``. ``g`` (m/s^2) is gravity.
    """

    __slots__ = (
        "g",
        "t0",
        "n",
        "s_t",
        "s_x",
        "s_z",
        "s_vx",
        "s_vz",
        "s_tt",
        "s_xx",
        "s_xt",
        "s_vv",
    )

    def __init__(self, g: float, t0: float) -> None:
        self.g = g
        self.t0 = t0
        self.n = 0
        self.s_t = self.s_x = self.s_z = self.s_vx = self.s_vz = 0.0
        self.s_tt = self.s_xx = self.s_xt = self.s_vv = 0.0  # for the samples' scatter

    def add(self, t: float, com: tuple[float, float, float, float]) -> None:
        """One CoM sample (x, z, vx, vz) at time ``t`` (s)."""
        tau = t - self.t0
        x, z, vx, vz = com
        self.n += 1
        self.s_t += tau
        self.s_x += x
        self.s_z += z + 0.5 * self.g * tau * tau
        self.s_vx += vx
        self.s_vz += vz + self.g * tau
        self.s_tt += tau * tau
        self.s_xx += x * x
        self.s_xt += x * tau
        self.s_vv += vx * vx

    def liftoff_state(self) -> tuple[float, float, float, float]:
        """(x, z, vx, vz) at ``t0`` fitted to the samples (NaN without samples)."""
        n = self.n
        if n == 0:
            return (math.nan,) * 4
        vx = self.s_vx / n
        vz = self.s_vz / n
        mean_t = self.s_t / n
        return self.s_x / n - vx * mean_t, self.s_z / n - vz * mean_t, vx, vz

    def apex(self) -> tuple[float, float, float, float]:
        """(time s, x, z, vx) of the fitted flight's apex (the vertical velocity's zero;
        ``t0`` itself if the flight starts downwards)."""
        x0, z0, vx, vz = self.liftoff_state()
        tau = max(0.0, vz) / self.g
        return self.t0 + tau, x0 + vx * tau, z0 + vz * tau - 0.5 * self.g * tau * tau, vx

    def foothold_sd(self, fall: float) -> float:
        """The sd (m) of a foothold planned from this fit's apex and landing ``fall`` (s)
        after it: from the samples' own scatter (``x - vx tau`` about its mean, ``vx``
        about its mean; white sensor noise), the fitted position's error plus the fitted
        speed's over the time from the samples' mean to the touchdown, each ``sqrt(n)``
        smaller than one sample's. 0 with fewer than 3 samples."""
        n = self.n
        if n < 3:
            return 0.0
        vx = self.s_vx / n
        mean_t = self.s_t / n
        var_v = max(0.0, self.s_vv / n - vx * vx) * n / (n - 1)
        # x - vx tau: its mean square about its mean, from the sums
        mean_r = self.s_x / n - vx * mean_t
        mean_rr = self.s_xx / n - 2.0 * vx * self.s_xt / n + vx * vx * self.s_tt / n
        var_x = max(0.0, mean_rr - mean_r * mean_r) * n / (n - 1)
        t_apex = max(0.0, self.s_vz / n) / self.g
        lever = t_apex - mean_t + max(0.0, fall)
        return math.sqrt((var_x + var_v * lever * lever) / n)
