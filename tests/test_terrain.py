"""Terrain courses: the height the controller is told is the height MuJoCo built, rough
ground is reproducible from its seed, and bad course files fail with a sentence naming
the segment and field."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from _courses import EVERY_KIND

from leg_sim.physics import build_scene
from leg_sim.terrain import (
    COURSES_DIR,
    MAX_HFIELD_SAMPLES,
    Course,
    Flat,
    Rough,
    Stairs,
    builtin_courses,
    load_course,
    rough_profile,
)
from leg_sim.terrain_mjcf import COLLISION_GROUP
from leg_sim.validation import InputError

MIXED = {
    "name": "mixed",
    "segment": [
        {"kind": "flat", "length": 1.0},
        {"kind": "slope", "length": 3.0, "grade": 0.3},
        {"kind": "stairs", "rise": -0.15, "tread": 0.4, "count": 3},  # down off a slope top
        {"kind": "slope", "length": 2.0, "grade": -0.5},
        {"kind": "rough", "length": 2.0, "amplitude": 0.05, "wavelength": 0.4, "seed": 3},
        {"kind": "slope", "length": 2.0, "grade": 1.0},
        {"kind": "slope", "length": 1.0, "grade": -1.0},
        {"kind": "stairs", "rise": 0.2, "tread": 0.3, "count": 2},
        {"kind": "flat", "length": 1.0},
    ],
}


def _ray_heights(physics, xs: np.ndarray, *, visual: bool = False) -> np.ndarray:
    """Height of the first terrain surface straight below (x, y, 50): the collision
    shapes (and the floor plane) at y = 0, or with ``visual`` the shapes drawn for the
    camera (group 0) at y = 0.3 m."""
    m, d = physics.model.ptr, physics.data.ptr
    groups = np.zeros(6, dtype=np.uint8)  # terrain only, not the robot (group 3)
    groups[0] = 1  # the floor plane and the visual shapes
    if not visual:
        groups[COLLISION_GROUP] = 1
    y = 0.3 if visual else 0.0
    gid = np.zeros(1, dtype=np.int32)
    down = np.array([0.0, 0.0, -1.0])
    out = np.empty(len(xs))
    for i, x in enumerate(xs):
        dist = mujoco.mj_ray(m, d, np.array([x, y, 50.0]), down, groups, 1, -1, gid)
        assert dist >= 0, f"no ground below x = {x}"
        out[i] = 50.0 - dist
    return out


@pytest.mark.parametrize(
    "spec",
    ["default", "stairs_human", "rough", MIXED],
    ids=["default", "stairs_human", "rough", "slopes_mixed"],
)
def test_height_is_what_a_ray_cast_down_onto_the_built_geometry_hits(spec):
    course = load_course(spec)
    physics = build_scene(course)
    rng = np.random.default_rng(0)
    lo, hi = -course.run_up - 1.0, course.length + course.run_out + 1.0
    xs = rng.uniform(lo, hi, 1500)
    # and right at every nosing, on both sides
    edges = course.nosings()[:, 0]
    xs = np.concatenate([xs, edges - 1e-4, edges + 1e-4])
    err = np.abs(_ray_heights(physics, xs) - course.height(xs))
    assert err.max() < 1e-3, xs[np.argmax(err)]


@pytest.mark.parametrize("spec", ["stairs_human", "rough", MIXED], ids=["stairs", "rough", "mixed"])
def test_the_drawn_ground_is_the_collision_ground_and_never_collides(spec):
    """What the camera sees (visual-only shapes) has the profile the foot lands on, and
    none of it can touch the robot."""
    course = load_course(spec)
    physics = build_scene(course)
    m = physics.model.ptr
    lo, hi = -course.run_up + 0.01, course.length + course.run_out - 0.01
    xs = np.random.default_rng(1).uniform(lo, hi, 800)
    xs = xs[np.min(np.abs(xs[:, None] - course.nosings()[:, 0][None, :]), axis=1, initial=9) > 0.01]
    err = np.abs(_ray_heights(physics, xs, visual=True) - course.height(xs))
    assert err.max() < 1e-3, xs[np.argmax(err)]
    drawn = m.geom_group == 0
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    drawn[floor] = False
    assert drawn.sum() > 0
    assert np.all(m.geom_contype[drawn] == 0) and np.all(m.geom_conaffinity[drawn] == 0)


def test_height_is_vectorised_and_follows_the_segments():
    c = load_course("default")
    assert c.length == pytest.approx(20.0)
    assert isinstance(c.height(1.0), float)
    xs = np.array([[-2.0, 3.25], [8.5, 19.0]])
    np.testing.assert_allclose(c.height(xs), [[0.0, 0.1], [1.0, 0.0]], atol=1e-12)
    # ten risers up and ten down, 10 cm each, 0.5 m apart
    nos = c.nosings()
    assert nos.shape == (20, 2)
    np.testing.assert_allclose(nos[:10, 0], 3.0 + 0.5 * np.arange(10))
    np.testing.assert_allclose(nos[:10, 1], 0.1 * np.arange(1, 11))
    np.testing.assert_allclose(nos[10:, 0], 10.0 + 0.5 * np.arange(10))
    np.testing.assert_allclose(nos[10:, 1], 1.0 - 0.1 * np.arange(10))
    for x, z in nos:
        assert max(c.height(x - 1e-6), c.height(x + 1e-6)) == pytest.approx(z)
        assert abs(c.height(x - 1e-6) - c.height(x + 1e-6)) == pytest.approx(0.1)
    slope = Course.from_dict({"segment": [{"kind": "slope", "length": 4.0, "grade": 0.25}]})
    np.testing.assert_allclose(slope.height(np.array([0.0, 1.0, 4.0])), [0.0, 0.25, 1.0])


def test_builtin_courses_are_the_documented_ones():
    assert set(builtin_courses()) >= {"default", "stairs_human", "rough", "flat"}
    human = load_course("stairs_human")
    np.testing.assert_allclose(np.diff(human.nosings()[:8, 1]), 0.17)
    np.testing.assert_allclose(np.diff(human.nosings()[:8, 0]), 0.28)
    assert human.end_height == pytest.approx(0.0)
    rough = load_course("rough")
    (seg,) = [s for s in rough.segments if isinstance(s, Rough)]
    assert (seg.length, seg.amplitude, seg.wavelength, seg.seed) == (10.0, 0.03, 0.5, 7)
    assert load_course("flat").length >= 50.0
    assert load_course(COURSES_DIR / "default.toml").length == load_course("default").length


# --------------------------------------------------------------------------------------
# Rough ground
# --------------------------------------------------------------------------------------


def _hfield_bits(physics) -> bytes:
    return np.asarray(physics.model.hfield_data).tobytes()


def test_same_seed_gives_identical_heightfield_bits_and_another_seed_does_not():
    a, b = build_scene("rough"), build_scene("rough")
    assert _hfield_bits(a) == _hfield_bits(b)
    assert a.model.hfield_data.size > 0
    c = build_scene("rough", seed=8)
    assert _hfield_bits(c) != _hfield_bits(a)
    # and what MuJoCo holds is exactly the course's float32 samples
    course = load_course("rough")
    (data,) = course.heightfields.values()
    np.testing.assert_array_equal(a.model.hfield_data.reshape(-1, data.size)[0], data)


def test_rough_profile_has_the_requested_amplitude_wavelength_and_flat_ends():
    seg = Rough(length=20.0, amplitude=0.03, wavelength=0.5, seed=7).checked(0)
    z = rough_profile(seg)
    assert np.max(np.abs(z)) == pytest.approx(0.03)
    assert z[0] == 0.0 and z[-1] == 0.0
    dx = seg.length / (len(z) - 1)
    spectrum = np.abs(np.fft.rfft(z)) ** 2
    freq = np.fft.rfftfreq(len(z), dx)
    dominant = 1.0 / freq[1 + np.argmax(spectrum[1:])]
    assert 0.35 < dominant < 0.7
    np.testing.assert_array_equal(z, rough_profile(seg))
    assert not np.array_equal(z, rough_profile(Rough(20.0, 0.03, 0.5, 8).checked(0)))


# --------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------

STAIRS = {"kind": "stairs", "rise": 0.1, "tread": 0.5, "count": 3}


def _course(*segments):
    return {"segment": [{"kind": "flat", "length": 1.0}, *segments]}


@pytest.mark.parametrize(
    "spec, words",
    [
        (_course({"kind": "ramp", "length": 1.0}), ["segment 1", "kind", "'ramp'"]),
        (
            _course({"kind": "stairs", "rise": 0.1, "count": 3}),
            ["segment 1 (stairs)", "tread", "missing"],
        ),
        (_course({**STAIRS, "colour": "red"}), ["segment 1 (stairs)", "'colour'"]),
        (_course({**STAIRS, "tread": "0.5"}), ["segment 1 (stairs)", "tread", "number"]),
        (_course({**STAIRS, "count": 3.0}), ["segment 1 (stairs)", "count", "integer"]),
        (_course({**STAIRS, "rise": math.nan}), ["segment 1 (stairs)", "rise", "finite"]),
        (_course({**STAIRS, "tread": -0.5}), ["segment 1 (stairs)", "tread", "> 0 m", "-0.5"]),
        (_course({"kind": "flat", "length": math.inf}), ["segment 1 (flat)", "length"]),
        (
            _course(
                {"kind": "rough", "length": 5.0, "amplitude": 0.02, "wavelength": 0.5, "seed": True}
            ),
            ["segment 1 (rough)", "seed", "integer"],
        ),
        (_course({"kind": "slope", "length": 5.0, "grade": 3.0}), ["segment 1 (slope)", "grade"]),
        (
            _course({"kind": "flat", "length": 600.0}, {"kind": "flat", "length": 600.0}),
            ["segment 2 (flat)", "1201 m", "1000 m"],
        ),
        (
            _course(*[{**STAIRS, "rise": 0.0, "tread": 0.01, "count": 6000}] * 2),
            ["segment 2 (stairs)", "count", "10000"],
        ),
        (
            _course(
                {"kind": "rough", "length": 900.0, "amplitude": 0.01, "wavelength": 0.01, "seed": 1}
            ),
            ["segment 1 (rough)", "heightfield samples", str(MAX_HFIELD_SAMPLES)],
        ),
        (_course({**STAIRS, "rise": 2.0, "count": 60}), ["segment 1 (stairs)", "height"]),
        ({"segment": []}, ["at least one segment"]),
        ({"segments": [STAIRS]}, ["'segments'"]),
        ({"name": "x"}, ["segment list is missing"]),
        ({"segment": [STAIRS, 3]}, ["segment 1", "table"]),
    ],
    ids=[
        "unknown kind",
        "missing field",
        "extra field",
        "wrong type",
        "float count",
        "NaN",
        "negative tread",
        "infinite length",
        "bool seed",
        "steep grade",
        "too long course",
        "too many steps",
        "too many hfield samples",
        "too high",
        "no segments",
        "unknown top-level field",
        "no segment list",
        "segment not a table",
    ],
)
def test_bad_course_specs_name_the_segment_and_field(spec, words):
    with pytest.raises(InputError) as err:
        Course.from_dict(spec)
    msg = str(err.value)
    for w in words:
        assert w in msg, msg
    assert msg.endswith(".")


def test_bad_course_files_name_the_path_and_the_segment(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(InputError, match="nope.toml"):
        Course.from_toml(missing)
    with pytest.raises(InputError, match="neither a file nor a built-in"):
        load_course("defualt")
    broken = tmp_path / "broken.toml"
    broken.write_text("[[segment]\nkind = 'flat'\n")
    with pytest.raises(InputError, match="broken.toml.*not valid TOML"):
        Course.from_toml(broken)
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[[segment]]\nkind = "flat"\nlength = 2.0\n\n'
        '[[segment]]\nkind = "stairs"\nrise = 0.1\ntread = -0.5\ncount = 4\n'
    )
    with pytest.raises(InputError) as err:
        Course.from_toml(bad)
    assert "bad.toml" in str(err.value)
    assert "segment 1 (stairs): tread must be > 0 m, got -0.5." in str(err.value)
    with pytest.raises(InputError, match="directory"):
        Course.from_toml(tmp_path)


def test_course_objects_are_validated_too():
    with pytest.raises(InputError, match="segment 1 \\(stairs\\): tread"):
        Course([Flat(1.0), Stairs(rise=0.1, tread=0.0, count=2)])
    with pytest.raises(InputError, match="run_up"):
        Course([Flat(1.0)], run_up=-1.0)


def test_height_of_an_unknown_position_is_unknown_and_seeds_must_be_integers():
    course = load_course("default")
    assert np.isnan(course.height(float("nan")))
    z = course.height(np.array([0.0, np.nan, 3.2]))
    assert z[0] == 0.0 and np.isnan(z[1]) and z[2] == pytest.approx(0.1)
    with pytest.raises(InputError, match="seed"):
        course.reseeded(2.5)


def test_scalar_height_queries_equal_the_vectorised_ones_bit_for_bit():
    """The controller asks h(x) one float at a time (a fast path); it must give exactly
    what the vectorised query gives, at segment ends, slope overhangs, NaN and inf too."""
    import math

    import numpy as np

    from leg_sim.terrain import Course, load_course

    rng = np.random.default_rng(0)
    mixed = Course.from_dict(EVERY_KIND)
    for course in (mixed, load_course("stairs_human")):
        ends = np.concatenate([course._xa, course._xb, course._extra.ravel()])
        xs = np.concatenate(
            [
                rng.uniform(-25.0, course.length + 25.0, 3000),
                ends,
                np.nextafter(ends, -np.inf),
                np.nextafter(ends, np.inf),
                [np.nan, -np.inf, np.inf, -0.0],
            ]
        )
        vectorised = course.height(xs).tolist()
        for x, want in zip(xs.tolist(), vectorised, strict=True):
            got = course.height(x)
            assert type(got) is float
            if math.isnan(want):
                assert math.isnan(got), x
            else:
                assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), x
            assert course.height(np.float64(x)) == got or math.isnan(got)
