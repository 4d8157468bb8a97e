"""The compiled vectorised ground height (leg_sim.terrain_kernel) against the NumPy
expression it replaced and against its own py_func, bit for bit (signed zeros and NaN
included), on every built-in course and a mixed one, at random points, at every piece
and face end and one ulp either side, and at NaN, +-inf and -0.0."""

from __future__ import annotations

import numpy as np
import pytest
from _courses import EVERY_KIND

from leg_sim.terrain import Course, builtin_courses, load_course
from leg_sim.terrain_kernel import heights


def numpy_heights(course: Course, flat: np.ndarray) -> np.ndarray:
    """The NumPy height of ``Course.height`` before the kernel (the reference)."""
    xa_all, xb_all, za_all, zb_all = course._xa, course._xb, course._za, course._zb
    n = len(xa_all)
    k = np.clip(np.searchsorted(xa_all, flat, side="right") - 1, 0, n - 1)
    xa, xb, za, zb = xa_all[k], xb_all[k], za_all[k], zb_all[k]
    inside = (flat >= xa) & (flat <= xb)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = za + (zb - za) * np.clip((flat - xa) / (xb - xa), 0.0, 1.0)
    z = np.where(inside, z, course.floor)
    km = np.clip(k - 1, 0, n - 1)
    at_start = (flat == xa_all[k]) & (k > 0)
    if at_start.any():
        z[at_start] = np.maximum(z[at_start], zb_all[km[at_start]])
    for exa, exb, eza, ezb in course._extra:
        lo, hi = min(exa, exb), max(exa, exb)
        m = (flat >= lo) & (flat <= hi)
        if m.any():
            z[m] = np.maximum(z[m], eza + (ezb - eza) * (flat[m] - exa) / (exb - exa))
    z = np.maximum(z, course.floor)
    z[np.isnan(flat)] = np.nan
    return z


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def probe_points(course: Course, rng: np.random.Generator) -> np.ndarray:
    ends = np.concatenate([course._xa, course._xb, course._extra.ravel()])
    return np.concatenate(
        [
            rng.uniform(-25.0, course.length + 25.0, 4000),
            ends,
            np.nextafter(ends, -np.inf),
            np.nextafter(ends, np.inf),
            [np.nan, -np.inf, np.inf, -0.0, 0.0],
        ]
    )


@pytest.mark.parametrize("name", [*builtin_courses(), "mixed"])
def test_compiled_heights_are_the_numpy_heights_bit_for_bit(name):
    course = Course.from_dict(EVERY_KIND) if name == "mixed" else load_course(name)
    xs = probe_points(course, np.random.default_rng(1))
    want = numpy_heights(course, xs)
    assert same_bits(course.height(xs), want)
    out = np.full(xs.size, 7.0)
    heights.py_func(course._piece_table, course._extra, course.floor, xs, out)
    assert same_bits(out, want)
    # shapes kept, strided input, a 0-d array and an empty one
    grid = xs[:4000].reshape(40, 100)
    assert same_bits(course.height(grid), want[:4000].reshape(40, 100))
    assert same_bits(course.height(xs[::3]), want[::3])
    assert type(course.height(np.array(xs[7]))) is float
    assert course.height(np.array(xs[7])) == want[7]
    assert course.height(np.empty(0)).shape == (0,)


@pytest.mark.parametrize("floor", [-0.0, -5.0])
def test_signed_zeros_and_zero_length_pieces_follow_numpy(floor):
    """A -0.0 query at a piece starting at +0.0, and a zero-length piece's 0/0: what
    NumPy's clip, maximum and division gave."""
    table = np.array([[-1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 2.0, 3.0],
                      [-0.0, -0.0, -0.0, 0.0], [-0.0, -1.0, 1.0, 0.0]])  # fmt: skip
    extra = np.array([[1.0, 1.0, -0.0, 0.0], [2.5, 1.5, 0.0, -0.0]])
    xs = np.array([-0.0, 0.0, -1.0, 1.0, 1.5, 2.0, 2.5, np.nextafter(0.0, 1.0), -2.0, 9.0])

    class Stub:
        _xa, _xb, _za, _zb = table
        _extra = extra

    Stub.floor = floor
    with np.errstate(invalid="ignore", divide="ignore"):
        want = numpy_heights(Stub, xs)  # type: ignore[arg-type]
        for kernel in (heights, heights.py_func):
            out = np.full(xs.size, 7.0)
            kernel(table, extra, floor, xs, out)
            assert same_bits(out, want)
