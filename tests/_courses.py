"""Small course objects for the rollout tests (anything with ``height``/``add_to``/``end_x``).

They stand in for ``leg_sim.terrain.Course`` so the anchor tests pin the controller's
behaviour on exactly the geometry the brief names.
"""

from __future__ import annotations

import math

import numpy as np


class Stairs:
    """Flat run-in, ``n_up`` steps up (``rise``/``tread``, m), a landing, ``n_down`` down."""

    def __init__(self, rise, tread, n_up, n_down, run_in=2.0, landing=1.5, run_out=2.5):
        self.name = f"stairs {rise * 100:g}/{tread * 100:g} cm"
        self.rise = rise
        self.edges_up = run_in + tread * np.arange(n_up)
        down0 = self.edges_up[-1] + landing
        self.edges_down = down0 + tread * np.arange(n_down)
        self.end_x = float(self.edges_down[-1] + run_out)

    def height(self, x):
        x = np.asarray(x, dtype=float)
        up = np.searchsorted(self.edges_up, x, side="right")
        dn = np.searchsorted(self.edges_down, x, side="right")
        return self.rise * (up - dn)

    def nosings(self):
        return np.concatenate([self.edges_up, self.edges_down])

    def add_to(self, root):
        xs = np.concatenate([[-5.0], self.edges_up, self.edges_down, [self.end_x + 10.0]])
        for a, b in zip(xs[:-1], xs[1:], strict=True):
            top = float(self.height(0.5 * (a + b)))
            root.worldbody.add(
                "geom",
                type="box",
                pos=[0.5 * (a + b), 0, top - 0.5],
                size=[0.5 * (b - a), 1, 0.5],
                rgba=[0.6, 0.6, 0.6, 1],
            )


class Rough:
    """Sinusoidal ground ``amplitude sin(2 pi x / wavelength)`` after a 1 m run-in."""

    def __init__(self, length=10.0, amplitude=0.03, wavelength=0.5, run_in=1.0, seg=0.05):
        self.name = f"rough {amplitude * 100:g} cm / {wavelength:g} m"
        self.a, self.w, self.x0, self.seg = amplitude, wavelength, run_in, seg
        self.end_x = run_in + length

    def height(self, x):
        x = np.asarray(x, dtype=float)
        u = np.clip(x - self.x0, 0.0, self.end_x + 5 - self.x0)
        ramp = np.clip(u / self.w, 0.0, 1.0)  # fade in over one wavelength
        return self.a * ramp * np.sin(2 * math.pi * u / self.w)

    def nosings(self):
        return np.zeros(0)

    def add_to(self, root):
        root.worldbody.add(
            "geom",
            type="box",
            pos=[self.x0 - 3.0, 0, -0.5],
            size=[3.0, 1, 0.5],
            rgba=[0.6, 0.6, 0.6, 1],
        )
        xs = np.arange(self.x0, self.end_x + 5.0, self.seg)
        for a, b in zip(xs[:-1], xs[1:], strict=True):
            ha, hb = float(self.height(a)), float(self.height(b))
            ang = math.atan2(hb - ha, b - a)
            half = 0.5 * math.hypot(b - a, hb - ha) + 0.002
            th = 0.05
            cx = 0.5 * (a + b) + th * math.sin(ang)
            cz = 0.5 * (ha + hb) - th * math.cos(ang)
            root.worldbody.add(
                "geom",
                type="box",
                pos=[cx, 0, cz],
                size=[half, 1, th],
                euler=[0, -ang, 0],
                rgba=[0.55, 0.5, 0.45, 1],
            )


class Wall:
    """Flat ground with an unmapped 0.6 m high wall at ``x`` (not in ``height``)."""

    def __init__(self, x=1.5):
        self.name = "wall"
        self.x = x
        self.end_x = x + 3.0

    def height(self, x):
        return 0.0 * np.asarray(x, dtype=float)

    def nosings(self):
        return np.zeros(0)

    def add_to(self, root):
        root.worldbody.add("geom", type="box", pos=[self.x + 0.1, 0, 0.3], size=[0.1, 1, 0.3])
