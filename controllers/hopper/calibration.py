"""What a stance of the jointed leg delivers to its template, identified from the leg's own
hops (system identification), and the inverse the controller needs: the thrust for an
energy, and the most a thrust can add or remove.

The template (:mod:`controllers.hopper.template_fit`) gets its stance energy at the bottom
of stance; the leg gets a thrust ``F`` (N) on its upper spring from the bottom of stance
to liftoff. The energy the template sees change from the apex before a stance to the
ballistic apex after it (J) is modelled, one set of coefficients for pushing and one for
pulling, as::

    D = a w + b F^2 / k1 + c E_imp + d E_damp + e

``w`` (J) the thrust's work as the controller reckons it (``F c1_b`` pushing,
``-F (c1_b - F / k1)`` pulling, ``c1_b`` the upper spring's compression at the bottom),
``E_imp = m3 v_td^2 / 2`` and ``E_damp`` the dampers' estimate at the touchdown speed
and angle (:func:`controllers.hopper.template_fit.impact_loss`, ``damping_loss``). With no
data the model is the lossless actuator with those losses, ``(1, 0, -1, -1, 0)``
(:meth:`AnchorCalibration.prior`). The identified coefficients of this leg are about
0.93 for the work and -0.27 (push) / -0.66 (pull) for ``F^2 / k1``: less of the work
reaches the template the larger the force, presumably what the knee mass ringing between
the springs and the foot leaving the ground moving keep (not measured apart).

The anchor's next apex also sits above the template's for the energy delivered, by an
amount growing with the speed: ``r0 + r1 v1^2`` (m), ``v1`` the template's next-apex
speed (m/s). And the upper spring's compression at the bottom, which sets what a thrust
can do, is a little less than the template's share of it (the foot's impact takes its
energy first): ``c1_b = q0 + q1 (k / k1) (l0 - l_b)``, ``l_b`` the template's bottom
length. All three are fitted by least squares to the stances of a calibration run
(:mod:`leg_sim.commands.calibrate`) and kept, with the leg they are for, in
``models/leg_calibration.json``. Units: J, N, m, m/s.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

from controllers.hopper import stance_physics
from leg_sim.physics import MODELS_DIR
from leg_sim.validation import InputError

#: The stored calibration of the leg in ``models/leg.xml``.
CALIBRATION_PATH = MODELS_DIR / "leg_calibration.json"
#: Names of the delivered-energy model's terms, in coefficient order.
TERMS = ("work", "force_squared_over_k1", "impact_loss", "damping_loss", "offset")
#: The lossless actuator: all the work reaches the template, less the modelled losses.
PRIOR = (1.0, 0.0, -1.0, -1.0, 0.0)


@dataclass(frozen=True)
class AnchorCalibration:
    """The delivered-energy model of a leg (module doc).

    ``push``/``pull``: the five coefficients of :data:`TERMS` for a pushing (``F > 0``)
    and a pulling thrust; ``apex_offset``: ``(r0 m, r1 s^2/m)`` of the anchor's apex
    above the template's; ``compression``: ``(q0 m, q1)`` of the upper spring's
    compression at the bottom against the template's share of it; ``k1`` (N/m) the
    upper spring and ``thrust_limit`` (N) the thrust's limit of the leg it is for;
    ``leg``: that leg's parameters (None: not checked); ``stances``: how many stances it
    was fitted to (0: the prior); ``residual_sd``: the fit's residual standard
    deviations (J for push/pull, m for the apex offset and the compression).
    """

    push: tuple[float, ...]
    pull: tuple[float, ...]
    apex_offset: tuple[float, float]
    compression: tuple[float, float]
    k1: float
    thrust_limit: float
    leg: Mapping[str, float] | None = None
    stances: int = 0
    residual_sd: Mapping[str, float] | None = None

    def __post_init__(self):
        for name in ("push", "pull"):
            c = getattr(self, name)
            if len(c) != len(TERMS) or not all(math.isfinite(v) for v in c):
                raise InputError(
                    f"calibration field {name!r}: expected {len(TERMS)} finite numbers "
                    f"{TERMS}, got {c!r}"
                )
        for name in ("apex_offset", "compression"):
            c = getattr(self, name)
            if len(c) != 2 or not all(math.isfinite(v) for v in c):
                raise InputError(
                    f"calibration field {name!r}: expected 2 finite numbers, got {c!r}"
                )
        for name in ("k1", "thrust_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise InputError(
                    f"calibration field {name!r}: expected a positive number, got {v!r}"
                )
        if self.push[0] <= 0.0 or self.pull[0] <= 0.0:
            raise InputError(
                "calibration: the work coefficients of 'push' and 'pull' must be positive"
            )

    # ----------------------------------------------------------------- construction
    @classmethod
    def prior(cls, leg) -> AnchorCalibration:
        """The uncalibrated model of ``leg`` (a ``LegParams``): :data:`PRIOR` both ways."""
        return cls(
            PRIOR,
            PRIOR,
            (0.0, 0.0),
            (0.0, 1.0),
            float(leg.k1),
            float(leg.thrust_force_limit),
            leg_fingerprint(leg),
        )

    @classmethod
    def for_leg(cls, leg, path: str | Path | None = None) -> AnchorCalibration:
        """The stored calibration (``path``, default :data:`CALIBRATION_PATH`) when it was
        made for ``leg``, else :meth:`prior` (:mod:`leg_sim.commands.calibrate` makes one)."""
        p = Path(path) if path is not None else CALIBRATION_PATH
        if p.is_file():
            cal = cls.load(p)
            if cal.matches(leg):
                return cal
        return cls.prior(leg)

    @classmethod
    def from_dict(cls, d: Mapping) -> AnchorCalibration:
        """From the JSON form written by :meth:`to_dict`; a bad field is an InputError."""
        if not isinstance(d, Mapping):
            raise InputError("calibration: expected a JSON object")
        missing = [
            k
            for k in ("push", "pull", "apex_offset", "compression", "k1", "thrust_limit")
            if k not in d
        ]
        if missing:
            raise InputError(f"calibration: missing field(s) {missing}")

        def numbers(name):
            v = d[name]
            if not isinstance(v, list) or not all(isinstance(x, (int, float)) for x in v):
                raise InputError(
                    f"calibration field {name!r}: expected a list of numbers, got {v!r}"
                )
            return tuple(float(x) for x in v)

        def number(name):
            v = d[name]
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise InputError(f"calibration field {name!r}: expected a number, got {v!r}")
            return float(v)

        leg = d.get("leg")
        return cls(
            numbers("push"),
            numbers("pull"),
            numbers("apex_offset"),
            numbers("compression"),
            number("k1"),
            number("thrust_limit"),
            dict(leg) if isinstance(leg, Mapping) else None,
            int(d.get("stances", 0)),
            dict(d["residual_sd"]) if isinstance(d.get("residual_sd"), Mapping) else None,
        )

    @classmethod
    def load(cls, path: str | Path) -> AnchorCalibration:
        try:
            d = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"calibration {path}: cannot read it as JSON ({exc})") from exc
        try:
            return cls.from_dict(d)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from exc

    def to_dict(self) -> dict:
        d = asdict(self)
        d["terms"] = list(TERMS)
        for k in ("push", "pull", "apex_offset", "compression"):
            d[k] = list(d[k])
        return d

    def matches(self, leg) -> bool:
        """Was this calibration made for ``leg`` (the same parameters, bit for bit)?"""
        return self.leg is not None and dict(self.leg) == leg_fingerprint(leg)

    # ----------------------------------------------------------------- the model
    def upper_compression(self, template_share: float) -> float:
        """Upper spring's compression (m) at the bottom for the template's share of the
        compression ``template_share`` (m): ``max(0, q0 + q1 share)``."""
        return stance_physics.upper_compression(*self.compression, template_share)

    def zero_thrust(self, impact: float, damping: float) -> tuple[float, float]:
        """(push, pull) model energy (J) of a stance with no thrust: the losses' terms."""
        p, q = self.push, self.pull
        return (
            stance_physics.zero_thrust_energy(impact, damping, *p[2:]),
            stance_physics.zero_thrust_energy(impact, damping, *q[2:]),
        )

    def delivered(self, work: float, force: float, impact: float, damping: float) -> float:
        """Template energy (J) a stance delivers with thrust work ``work`` (J) of a thrust of
        magnitude ``force`` (N), touchdown losses ``impact``, ``damping`` (J). No thrust:
        the mean of the two models' zero-thrust energies."""
        if work == 0.0:
            lp, lq = self.zero_thrust(impact, damping)
            return 0.5 * (lp + lq)
        c = self.push if work > 0.0 else self.pull
        return c[0] * work + c[1] * force * force / self.k1 + c[2] * impact + c[3] * damping + c[4]

    def push_limit(self, bottom_compression: float) -> float:
        """Largest push (N) worth giving at upper-spring compression ``bottom_compression`` (m): the
        thrust limit, or the model's maximum if it comes first."""
        return stance_physics.push_limit(
            bottom_compression, *self.push[:2], self.k1, self.thrust_limit
        )

    def pull_limit(self, bottom_compression: float) -> float:
        """Largest pull (N) worth giving (:func:`stance_physics.pull_limit`)."""
        return stance_physics.pull_limit(
            bottom_compression, *self.pull[:2], self.k1, self.thrust_limit
        )

    def push_capacity(self, bottom_compression: float) -> float:
        """Most energy (J) a push adds over the zero-thrust stance at ``bottom_compression`` (m)."""
        return stance_physics.push_capacity(
            bottom_compression, *self.push[:2], self.k1, self.thrust_limit
        )

    def pull_capacity(self, bottom_compression: float) -> float:
        """Most energy (J, positive) a pull removes from the zero-thrust stance."""
        return stance_physics.pull_capacity(
            bottom_compression, *self.pull[:2], self.k1, self.thrust_limit
        )

    def thrust_for(
        self, energy: float, bottom_compression: float, impact: float, damping: float
    ) -> tuple[float, float, bool]:
        """Thrust (N, signed: negative pulls) from the bottom of stance that delivers the
        template energy ``energy`` (J) at upper-spring compression ``bottom_compression`` (m) and
        touchdown losses ``impact``, ``damping`` (J). Returns (thrust, its work J as in
        the module doc, saturated: the energy is beyond what a thrust can give)."""
        lp, lq = self.zero_thrust(impact, damping)
        k1 = self.k1
        if bottom_compression < 1e-4:
            return 0.0, 0.0, not lq <= energy <= lp
        if energy >= lp:
            a, b = self.push[0], self.push[1]
            need = energy - lp
            f_max = self.push_limit(bottom_compression)
            disc = (a * bottom_compression) ** 2 + 4.0 * (b / k1) * need
            # The root nearest zero of (b/k1) F^2 + a c1_b F = need, in the stable form.
            f = 2.0 * need / (a * bottom_compression + math.sqrt(disc)) if disc >= 0.0 else math.inf
            saturated = f > f_max
            f = min(f, f_max)
            return f, f * bottom_compression, saturated
        if energy <= lq:
            a, b = self.pull[0], self.pull[1]
            need = lq - energy  # to remove, > 0
            f_max = self.pull_limit(bottom_compression)
            disc = (a * bottom_compression) ** 2 - 4.0 * ((a + b) / k1) * need
            f = 2.0 * need / (a * bottom_compression + math.sqrt(disc)) if disc >= 0.0 else math.inf
            saturated = f > f_max
            f = min(f, f_max)
            return -f, -f * (bottom_compression - f / k1), saturated
        return 0.0, 0.0, False  # between the two zero-thrust energies: no thrust

    def apex_height_offset(self, speed: float) -> float:
        """Anchor's next apex above the template's (m) at next-apex speed ``speed`` (m/s)."""
        r0, r1 = self.apex_offset
        return r0 + r1 * speed * speed


def upper_spring_share(leg, bottom_length: float) -> float:
    """The upper spring's share (m) of the series leg's compression at ``bottom_length``
    (m): ``(k / k1) max(0, l0 - l_b)``, ``k`` the series stiffness."""
    return stance_physics.upper_spring_share(
        float(leg.series_stiffness), float(leg.k1), float(leg.l0), float(bottom_length)
    )


def leg_fingerprint(leg) -> dict:
    """The parameters of a ``LegParams`` a calibration is valid for, by name (floats, and
    lists of floats for ranges), as they read back from JSON."""
    out = {}
    for k, v in sorted(vars(leg).items()):
        if isinstance(v, (int, float)):
            out[k] = float(v)
        elif isinstance(v, tuple):
            out[k] = [float(x) for x in v]
    return out


@dataclass(frozen=True)
class StanceSample:
    """One stance for the fit: the model's inputs and what the template saw (J, N, m/s)."""

    work: float
    force: float
    impact: float
    damping: float
    delivered: float  #: template energy change, apex before to ballistic apex after
    apex_residual: float  #: anchor apex minus the template's for ``delivered`` (m)
    next_speed: float  #: the template's next-apex speed for ``delivered`` (m/s)
    bottom_compression: float  #: the upper spring's sensed compression at the bottom (m)
    template_share: float  #: the template's share of its compression there (m)


def fit_calibration(
    samples: Iterable[StanceSample], leg, *, min_work: float = 5.0
) -> AnchorCalibration:
    """Least-squares :class:`AnchorCalibration` of ``leg`` from calibration stances.

    Stances with ``|work| < min_work`` (J: hardly a thrust) fit only the apex offset.
    Raises InputError when there are too few pushes or pulls to fit five coefficients.
    """
    import numpy as np

    rows = list(samples)
    k1 = float(leg.k1)
    coef, sd = {}, {}
    for name, sign in (("push", 1.0), ("pull", -1.0)):
        sel = [s for s in rows if sign * s.work >= min_work]
        if len(sel) < 3 * len(TERMS):
            raise InputError(
                f"calibration: {len(sel)} {name} stances with |work| >= {min_work} J; "
                f"at least {3 * len(TERMS)} are needed"
            )
        x = np.array([[s.work, s.force * s.force / k1, s.impact, s.damping, 1.0] for s in sel])
        y = np.array([s.delivered for s in sel])
        c, *_ = np.linalg.lstsq(x, y, rcond=None)
        coef[name] = tuple(float(v) for v in c)
        sd[name] = float(np.std(y - x @ c))
    x = np.array([[1.0, s.next_speed**2] for s in rows])
    y = np.array([s.apex_residual for s in rows])
    c, *_ = np.linalg.lstsq(x, y, rcond=None)
    sd["apex_offset"] = float(np.std(y - x @ c))
    comp = [s for s in rows if s.bottom_compression > 1e-3 and math.isfinite(s.template_share)]
    xq = np.array([[1.0, s.template_share] for s in comp])
    yq = np.array([s.bottom_compression for s in comp])
    q, *_ = np.linalg.lstsq(xq, yq, rcond=None)
    sd["compression"] = float(np.std(yq - xq @ q))
    return AnchorCalibration(
        coef["push"],
        coef["pull"],
        (float(c[0]), float(c[1])),
        (float(q[0]), float(q[1])),
        k1,
        float(leg.thrust_force_limit),
        leg_fingerprint(leg),
        len(rows),
        sd,
    )
