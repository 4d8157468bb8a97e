"""Terrain courses: a TOML spec -> MuJoCo geometry and the exact ground height ``h(x)``.

A course is a list of segments placed end to end along +x, starting at x = 0 and height
z = 0. The world is planar (the leg moves in x-z), so every segment varies in x only.

Course file (TOML)::

    name = "default"            # optional, text
    description = "..."         # optional, text
    run_up = 4.0                # optional, m of flat ground at z = 0 before x = 0 (default 4)
    run_out = 4.0               # optional, m of flat ground after the end (default 4)

    [[segment]]                 # segments are numbered from 0 in file order
    kind = "flat"
    length = 3.0                # m, > 0

    [[segment]]
    kind = "stairs"
    rise = 0.10                 # m per step, in [-2, 2]; negative = down
    tread = 0.5                 # m per step, in (0, 100]
    count = 10                  # steps, integer in [1, 10000]

    [[segment]]
    kind = "rough"
    length = 10.0               # m, > 0
    amplitude = 0.03            # m, in (0, 1]: the largest deviation from the base level
    wavelength = 0.5            # m, in (0, length]: the dominant bump wavelength
    seed = 7                    # integer >= 0: numpy default_rng(seed), same seed = same bits

    [[segment]]
    kind = "slope"
    length = 5.0                # m (horizontal), > 0
    grade = 0.1                 # rise over run, in [-1, 1]

Geometry (``Course.add_to``): every stair step is a box from the floor up to its tread
(the first riser is at the segment's start, so step i's tread covers
[x0 + i tread, x0 + (i+1) tread] at height h0 + (i+1) rise); flat ground above the floor
is a box too; a slope is a 0.1 m thick tilted box on stepped support boxes; a rough
segment is a heightfield (2 rows x one column every min(2 cm, wavelength/16)) whose
profile is a sum of 12 random-phase sinusoids with wavelengths spread log-normally
(20 %) about ``wavelength``, tapered to the base level over one wavelength at each end
(so neighbours join without a step) and scaled so its peak deviation is ``amplitude``.
The floor is an infinite plane at ``min(0, lowest course height)``; outside
[-run_up, length + run_out] the ground is the floor. The shapes are built in
:mod:`leg_sim.terrain_geometry`; :mod:`leg_sim.terrain_mjcf` adds them to a model with
visual-only copies for the camera (narrower in y, treads and risers coloured apart).

Limits (InputError naming the segment and field otherwise): course length <= 1000 m,
<= 10000 steps in all, <= 1e6 heightfield samples, <= 20000 geoms, heights within
+-100 m. ``Course.height(x)`` is exact for the geometry built: a step function on stairs,
linear on slopes (including the tilted box's end faces where they stick out), and on
rough ground the same linear interpolation of the stored float32 samples that MuJoCo's
heightfield uses.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from leg_sim.terrain_geometry import build_geometry, lay_out, slope_supports
from leg_sim.terrain_kernel import heights
from leg_sim.terrain_mjcf import add_geometry, write_hfields

#: Folder of the built-in course files.
from leg_sim.terrain_segments import (  # noqa: F401  (re-exported: the public API)
    COURSES_DIR,
    DEFAULT_RUN_OUT,
    DEFAULT_RUN_UP,
    HALF_WIDTH,
    HFIELD_ROWS,
    MAX_ABS_HEIGHT,
    MAX_COURSE_LENGTH,
    MAX_GEOMS,
    MAX_HFIELD_SAMPLES,
    MAX_STEPS,
    SLOPE_THICKNESS,
    SUPPORT_GAP,
    Flat,
    Rough,
    Segment,
    Slope,
    Stairs,
    parse_segment,
    rough_profile,
    segment_label,
)
from leg_sim.validation import InputError, check_int


class Course:
    """A terrain course: segments end to end from x = 0, ground height and MJCF geometry.

    Build with :meth:`from_toml`, :meth:`from_dict`, :func:`load_course` or directly from
    segment objects (:class:`Flat`, :class:`Stairs`, :class:`Rough`, :class:`Slope`).
    Invalid input raises InputError naming the segment index and field.
    """

    def __init__(
        self,
        segments: Sequence[Segment],
        name: str = "course",
        description: str = "",
        run_up: float = DEFAULT_RUN_UP,
        run_out: float = DEFAULT_RUN_OUT,
    ) -> None:
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Sequence):
            raise InputError(f"course segments must be a list, got {segments!r}.")
        if len(segments) == 0:
            raise InputError("a course needs at least one segment.")
        checked = []
        for i, s in enumerate(segments):
            if not isinstance(s, (Flat, Stairs, Rough, Slope)):
                raise InputError(f"segment {i} must be a Flat, Stairs, Rough or Slope, got {s!r}.")
            checked.append(s.checked(i))
        self.segments: tuple[Segment, ...] = tuple(checked)
        if not isinstance(name, str) or not isinstance(description, str):
            raise InputError("course name and description must be text.")
        self.name = name
        self.description = description
        for field, v in (("run_up", run_up), ("run_out", run_out)):
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not (math.isfinite(v) and 0.0 <= v <= 100.0)
            ):
                raise InputError(f"course {field} must be a number in [0, 100] m, got {v!r}.")
        self.run_up = float(run_up)
        self.run_out = float(run_out)
        self._check_totals()
        self._build()

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, spec: Mapping[str, Any]) -> Course:
        """A course from a mapping shaped like the TOML file (``segment``: list of tables)."""
        if not isinstance(spec, Mapping):
            raise InputError(f"a course spec must be a table, got {spec!r}.")
        allowed = {"name", "description", "run_up", "run_out", "segment"}
        extra = sorted(set(spec) - allowed)
        if extra:
            raise InputError(
                f"course: unknown field {extra[0]!r} (fields: {', '.join(sorted(allowed))})."
            )
        if "segment" not in spec:
            raise InputError("course: the segment list is missing (add [[segment]] tables).")
        segs = spec["segment"]
        if isinstance(segs, (str, bytes, Mapping)) or not isinstance(segs, Sequence):
            raise InputError(f"course: segment must be a list of tables, got {segs!r}.")
        return cls(
            [parse_segment(i, s) for i, s in enumerate(segs)],
            name=spec.get("name", "course"),
            description=spec.get("description", ""),
            run_up=spec.get("run_up", DEFAULT_RUN_UP),
            run_out=spec.get("run_out", DEFAULT_RUN_OUT),
        )

    @classmethod
    def from_toml(cls, path: str | Path) -> Course:
        """A course from a TOML file (see the module docstring for its fields)."""
        p = Path(path)
        try:
            text = p.read_bytes().decode("utf-8")
        except FileNotFoundError:
            raise InputError(f"course file {str(p)!r} does not exist.") from None
        except IsADirectoryError:
            raise InputError(f"course file {str(p)!r} is a directory, not a file.") from None
        except (OSError, UnicodeDecodeError) as exc:
            why = getattr(exc, "strerror", None) or str(exc)
            raise InputError(f"course file {str(p)!r} cannot be read: {why}.") from None
        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"course file {str(p)!r} is not valid TOML: {exc}.") from None
        spec.setdefault("name", p.stem)
        try:
            return cls.from_dict(spec)
        except InputError as exc:
            raise InputError(f"{p}: {exc}") from None

    def reseeded(self, seed: int) -> Course:
        """A copy whose rough segment ``i`` uses seed ``seed + i`` (``seed``: an integer >= 0)."""
        seed = check_int("seed", seed, lo=0, hi=2**63 - 1)
        segs = [
            replace(s, seed=seed + i) if isinstance(s, Rough) else s
            for i, s in enumerate(self.segments)
        ]
        return Course(segs, self.name, self.description, self.run_up, self.run_out)

    def _check_totals(self) -> None:
        length = steps = samples = 0
        geoms = 3
        h = hmin = hmax = 0.0
        for i, s in enumerate(self.segments):
            length += s.run
            if length > MAX_COURSE_LENGTH:
                raise InputError(
                    f"{segment_label(i, s.kind)}: the course reaches {length:g} m here, more than "
                    f"the {MAX_COURSE_LENGTH:g} m allowed."
                )
            if isinstance(s, Stairs):
                steps += s.count
                geoms += s.count
                if steps > MAX_STEPS:
                    raise InputError(
                        f"{segment_label(i, s.kind)}: count brings the course to {steps} "
                        f"steps, more than the {MAX_STEPS} allowed."
                    )
                lo, hi = sorted((h + s.rise, h + s.rise * s.count))
                h += s.rise * s.count
            elif isinstance(s, Rough):
                samples += HFIELD_ROWS * s.ncol
                geoms += 1
                if samples > MAX_HFIELD_SAMPLES:
                    raise InputError(
                        f"{segment_label(i, s.kind)}: wavelength {s.wavelength:g} m over length "
                        f"{s.length:g} m needs {samples} heightfield samples in all, more than "
                        f"the {MAX_HFIELD_SAMPLES} allowed."
                    )
                lo, hi = h - s.amplitude, h + s.amplitude
            elif isinstance(s, Slope):
                geoms += 1 + slope_supports(s)
                lo, hi = sorted((h, h + s.grade * s.length))
                h += s.grade * s.length
            else:
                geoms += 1
                lo = hi = h
            hmin, hmax = min(hmin, lo), max(hmax, hi)
            if max(-hmin, hmax) > MAX_ABS_HEIGHT:
                raise InputError(
                    f"{segment_label(i, s.kind)}: the course reaches a height of "
                    f"{hmax if hmax > -hmin else hmin:g} m here, beyond +-{MAX_ABS_HEIGHT:g} m."
                )
            if geoms > MAX_GEOMS:
                raise InputError(
                    f"{segment_label(i, s.kind)}: the course needs {geoms} geoms by here, "
                    f"more than the {MAX_GEOMS} allowed."
                )

    def _build(self) -> None:
        """Lay the segments out, then build the geometry on the floor under them."""
        layout = lay_out(self.segments, self.run_up, self.run_out)
        self.length = layout.length
        self.end_height = layout.end_height
        z_all = [p[2] for p in layout.pieces] + [p[3] for p in layout.pieces]
        self.floor = min(0.0, *z_all)
        # Rough heights become what the float32 heightfield holds, so height() is exact
        # for the built geometry.
        geo = build_geometry(self.segments, layout, self.run_up, self.run_out, self.floor)
        self._rough_heights = geo.rough_heights
        arr = np.array(geo.pieces, dtype=float)
        # (4, n): the pieces' xa, xb, za, zb, one array for the compiled height
        self._piece_table = arr.T.copy()
        self._xa, self._xb, self._za, self._zb = self._piece_table
        self._extra = np.array(geo.extra, dtype=float).reshape(-1, 4)
        self._boxes = tuple(geo.boxes)
        self._hfields = tuple(geo.hfields)
        self._nosings = np.array(layout.nosings, dtype=float).reshape(-1, 2)
        # The same pieces as Python floats, for scalar queries (the controller's per-hop
        # lookups): a numpy round trip costs ~30 us per call.
        self._pieces = (
            self._xa.tolist(),
            self._xb.tolist(),
            self._za.tolist(),
            self._zb.tolist(),
            self._extra.tolist(),
        )

    # -- queries ------------------------------------------------------------------------
    def height(self, x: float | np.ndarray) -> float | np.ndarray:
        """Ground height (m) at ``x`` (m): the top of the built geometry (vectorised).

        At a riser exactly, the higher tread. Outside [-run_up, length + run_out]: the floor.
        NaN in, NaN out (a position that is not known has no known ground).
        """
        if isinstance(x, float):  # Python and numpy scalars
            return self._height_scalar(float(x))
        xq = np.asarray(x, dtype=float)
        flat = xq.ravel()
        z = np.empty(flat.size)
        heights(self._piece_table, self._extra, self.floor, flat, z)
        if xq.ndim == 0:
            return float(z[0])
        return z.reshape(xq.shape)

    def _height_scalar(self, x: float) -> float:
        """:meth:`height` of one float, the vectorised arithmetic in the same order."""
        if x != x:
            return math.nan
        xa, xb, za, zb, extra = self._pieces
        n = len(xa)
        k = min(max(bisect_right(xa, x) - 1, 0), n - 1)

        def piece(i: int) -> float:
            if not xa[i] <= x <= xb[i]:
                return self.floor
            # 0 / 0 on a zero-length piece is NaN in the vectorised path too
            u = (x - xa[i]) / (xb[i] - xa[i]) if xb[i] != xa[i] else math.nan
            return za[i] + (zb[i] - za[i]) * min(max(u, 0.0), 1.0)

        z = piece(k)
        if k > 0 and x == xa[k]:
            z = max(z, zb[k - 1])
        for ea, eb, ez0, ez1 in extra:
            if min(ea, eb) <= x <= max(ea, eb):
                z = max(z, ez0 + (ez1 - ez0) * (x - ea) / (eb - ea))
        return float(max(z, self.floor))

    @property
    def end_x(self) -> float:
        """x where the last segment ends (m); the run-out follows. Same as ``length``."""
        return self.length

    def nosings(self) -> np.ndarray:
        """(x, z) of every stair edge (m), shape (n, 2), in x order: the riser's x and the
        higher tread's height (the edge a foot can catch or step off)."""
        return self._nosings.copy()

    @property
    def heightfields(self) -> dict[str, np.ndarray]:
        """float32 samples in [0, 1] of each rough segment's heightfield, by asset name."""
        return {hf.name: hf.data.copy() for hf in self._hfields}

    def __repr__(self) -> str:
        kinds = ", ".join(s.kind for s in self.segments)
        return f"Course({self.name!r}, {self.length:g} m: {kinds})"

    # -- MJCF -----------------------------------------------------------------------------
    def add_to(self, root, *, visuals: bool = True) -> None:
        """Add the course's geometry to an ``mjcf.RootElement`` (see
        :mod:`leg_sim.terrain_mjcf`): the collision shapes and, with ``visuals``, the
        visual-only shapes the camera sees.

        Moves a geom named ``floor`` (the scene's plane) to the course floor, or adds one.
        Uses the scene's ``terrain``, ``tread``, ``riser`` and ``rough`` materials when
        it has them.
        """
        add_geometry(root, self.floor, self._boxes, self._hfields, visuals=visuals)

    def write_hfields(self, physics) -> None:
        """Write the heightfield samples into a compiled ``physics.model.hfield_data``.

        The MJCF already carries them (``elevation``); this makes the compiled model
        authoritative even if MuJoCo renormalised the text, and is what to call after
        changing a heightfield in place.
        """
        write_hfields(physics, self._hfields)


# --------------------------------------------------------------------------------------
# Built-in courses
# --------------------------------------------------------------------------------------


def builtin_courses() -> list[str]:
    """Names of the built-in courses (``leg_sim/courses/*.toml``)."""
    return sorted(p.stem for p in COURSES_DIR.glob("*.toml"))


def load_course(spec: Course | Mapping[str, Any] | str | Path) -> Course:
    """A course from a Course, a dict, a built-in name (``"default"``...) or a TOML path."""
    if isinstance(spec, Course):
        return spec
    if isinstance(spec, Mapping):
        return Course.from_dict(spec)
    if isinstance(spec, str) and spec in builtin_courses():
        return Course.from_toml(COURSES_DIR / f"{spec}.toml")
    if isinstance(spec, (str, Path)):
        p = Path(spec)
        if not p.exists() and isinstance(spec, str) and p.suffix == "" and "/" not in spec:
            raise InputError(
                f"course {spec!r} is neither a file nor a built-in course "
                f"({', '.join(builtin_courses())})."
            )
        return Course.from_toml(p)
    raise InputError(f"course must be a Course, a table, a name or a path, got {spec!r}.")
