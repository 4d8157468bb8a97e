"""Property tests of course files: random and malformed segment lists, TOML text and raw
bytes either give a valid Course or InputError naming the segment/field - never another
exception. Course files are data (tomllib only: no eval, no pickle).

Only validation and layout run here (no MuJoCo compile, no simulation), so the examples
are cheap.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from leg_sim import terrain
from leg_sim.terrain import Course, load_course

try:
    from leg_sim.terrain import KINDS
except ImportError:
    from leg_sim.terrain_segments import KINDS
from _hypothesis import cfg

from leg_sim.validation import InputError

ODD = st.one_of(
    st.just(float("nan")),
    st.just(float("inf")),
    st.just(-float("inf")),
    st.just(0),
    st.just(-1.0),
    st.just(1e9),
    st.just(10**6),
    st.just(2**63 - 1),
    st.just(-(2**63)),
    st.just(10**400),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.floats(allow_nan=True, allow_infinity=True),
)


def maybe(good, bad: float = 0.2):
    """``good`` most of the time, an odd value with probability about ``bad``."""
    return st.integers(0, 99).flatmap(lambda i: ODD if i < 100 * bad else good)


FLAT = st.fixed_dictionaries({"kind": st.just("flat"), "length": maybe(st.floats(0.1, 20.0))})
STAIRS = st.fixed_dictionaries(
    {
        "kind": st.just("stairs"),
        "rise": maybe(st.floats(-0.3, 0.3)),
        "tread": maybe(st.floats(0.05, 1.0)),
        "count": maybe(st.integers(1, 30)),
    }
)
ROUGH = st.fixed_dictionaries(
    {
        "kind": st.just("rough"),
        "length": maybe(st.floats(0.5, 10.0)),
        "amplitude": maybe(st.floats(0.001, 0.1)),
        "wavelength": maybe(st.floats(0.05, 1.0)),
        "seed": maybe(st.integers(0, 2**32)),
    }
)
SLOPE = st.fixed_dictionaries(
    {
        "kind": st.just("slope"),
        "length": maybe(st.floats(0.1, 10.0)),
        "grade": maybe(st.floats(-1, 1)),
    }
)
GOOD_SEGMENT = st.one_of(FLAT, STAIRS, ROUGH, SLOPE)


@st.composite
def mangled(draw, seg):
    """A segment with one structural defect: a field dropped, added, renamed or retyped."""
    seg = dict(draw(seg))
    how = draw(st.sampled_from(["drop", "extra", "kind", "kind_type", "not_table", "ok"]))
    keys = sorted(seg)
    if how == "drop":
        seg.pop(draw(st.sampled_from(keys)))
    elif how == "extra":
        seg[draw(st.sampled_from(["height", "Length", "count", "x", ""]))] = draw(ODD)
    elif how == "kind":
        seg["kind"] = draw(st.sampled_from(["Flat", "stair", "ramp", "", "hfield", "flat "]))
    elif how == "kind_type":
        seg["kind"] = draw(ODD)
    elif how == "not_table":
        return draw(st.one_of(ODD, st.just([seg])))
    return seg


SEGMENT = st.one_of(GOOD_SEGMENT, mangled(GOOD_SEGMENT))
HUGE = st.sampled_from(
    [
        {"kind": "flat", "length": 1e4},  # a 10 km course
        {"kind": "stairs", "rise": 0.1, "tread": 0.3, "count": 10**6},  # a million steps
        {"kind": "stairs", "rise": 2.0, "tread": 0.1, "count": 9000},  # 18 km up
        {"kind": "rough", "length": 999.0, "amplitude": 0.05, "wavelength": 1e-4, "seed": 1},
        {"kind": "slope", "length": 999.0, "grade": 1.0},
        {"kind": "stairs", "rise": 0.1, "tread": -0.3, "count": 3},  # negative tread
        {"kind": "stairs", "rise": 0.1, "tread": 0.3, "count": 2.5},  # non-integer count
    ]
)


def check(spec):
    """Course.from_dict(spec): a Course (that answers height queries) or one-line InputError."""
    try:
        c = Course.from_dict(spec)
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg
        return None
    h = c.height(np.linspace(-c.run_up - 1, c.end_x + c.run_out + 1, 50))
    assert np.all(np.isfinite(h)) and np.all(np.abs(h) <= terrain.MAX_ABS_HEIGHT + 1)
    return c


@cfg(150)
@given(
    segments=st.lists(SEGMENT, min_size=0, max_size=6),
    huge=st.lists(HUGE, max_size=1),
    top=st.dictionaries(
        st.sampled_from(["name", "description", "run_up", "run_out", "author", "segments"]),
        ODD,
        max_size=2,
    ),
)
def test_random_segment_lists_give_a_course_or_a_named_error(segments, huge, top):
    spec = {"segment": segments + huge, **top}
    c = check(spec)
    if c is not None:
        assert len(c.segments) == len(segments) + len(huge)


@cfg(40)
@given(spec=st.one_of(ODD, st.lists(GOOD_SEGMENT, max_size=2)))
def test_specs_that_are_not_tables_are_refused(spec):
    with pytest.raises(InputError):
        Course.from_dict(spec)


@cfg(30)
@given(segments=st.lists(GOOD_SEGMENT, min_size=1, max_size=4))
def test_errors_name_the_segment_index(segments):
    bad = {"kind": "stairs", "rise": 0.1, "tread": 0.0, "count": 3}
    i = len(segments)
    good = check({"segment": segments})
    if good is None:
        return
    with pytest.raises(InputError, match=rf"segment {i} \(stairs\): tread"):
        Course.from_dict({"segment": segments + [bad]})


# --------------------------------------------------------------------------- TOML files


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return '"?"'


def _to_toml(segments) -> str:
    lines = ['name = "prop"']
    for seg in segments:
        lines.append("[[segment]]")
        for k, v in seg.items():
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


PLAIN = st.fixed_dictionaries(
    {
        "kind": st.sampled_from(["flat", "stairs", "rough", "slope", "ramp"]),
        "length": st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 50)),
        "rise": st.floats(-3, 3),
        "tread": st.floats(-1, 2),
        "count": st.integers(-3, 40),
        "amplitude": st.floats(-1, 2),
        "wavelength": st.floats(-1, 2),
        "seed": st.integers(-5, 2**63 - 1),
        "grade": st.floats(-2, 2),
    }
).map(lambda d: {k: v for k, v in d.items() if k in _fields(d["kind"])})


def _fields(kind):
    cls = KINDS.get(kind, terrain.Flat)
    return {"kind", *cls.__dataclass_fields__}


@cfg(100)
@given(
    segments=st.lists(PLAIN, min_size=1, max_size=4),
    damage=st.sampled_from(["none", "truncate", "garbage", "bytes", "bom", "dup"]),
    where=st.floats(0.0, 1.0),
    junk=st.binary(min_size=1, max_size=8),
)
def test_random_course_files_load_or_fail_with_the_path(
    tmp_path_factory, segments, damage, where, junk
):
    text = _to_toml(segments).encode()
    cut = int(where * len(text))
    if damage == "truncate":
        text = text[:cut]
    elif damage == "garbage":
        text = text[:cut] + b"= ]][[ \x01" + text[cut:]
    elif damage == "bytes":  # maybe non-UTF-8
        text = text[:cut] + junk + text[cut:]
    elif damage == "bom":
        text = b"\xff\xfe" + text
    elif damage == "dup":
        text = text + b'name = "again"\n'
    path = tmp_path_factory.mktemp("c") / "course.toml"
    path.write_bytes(text)
    try:
        c = Course.from_toml(path)
    except InputError as exc:
        msg = str(exc)
        assert "\n" not in msg and str(path) in msg, msg
        return
    assert c.segments


@pytest.mark.parametrize(
    "payload",
    [
        "__import__('os').system('touch PWNED')",
        "!!python/object/apply:os.system ['touch PWNED']",
        "cos\nsystem\n(S'touch PWNED'\ntR.",  # a pickle
        "[[segment]]\nkind = __import__('os')",
    ],
)
def test_course_files_are_data_not_code(tmp_path, payload, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "evil.toml"
    p.write_text(payload)
    with pytest.raises(InputError, match="not valid TOML"):
        load_course(p)
    assert not (tmp_path / "PWNED").exists()


SOURCES = sorted(
    p
    for d in ("leg_sim", "controllers", "scripts")
    for p in (Path(__file__).resolve().parents[1] / d).rglob("*.py")
)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_no_code_runs_from_user_files(path):
    """No eval/exec, no pickle/marshal/yaml loaders, no pickled numpy anywhere in the code."""
    src = path.read_text()
    tree = ast.parse(src)
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    imported = {
        a.name.split(".")[0]
        for n in ast.walk(tree)
        if isinstance(n, (ast.Import, ast.ImportFrom))
        for a in n.names
    } | {
        n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
    }
    assert not ({"eval", "exec", "__import__"} & names)
    assert not ({"pickle", "marshal", "yaml", "shelve", "dill", "cloudpickle"} & imported)
    assert "allow_pickle=True" not in src


def test_courses_are_parsed_by_tomllib():
    src = Path(terrain.__file__).read_text()
    assert "tomllib.loads(" in src or "tomllib.load(" in src


def test_missing_directory_and_unreadable_course_files_name_the_path(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        Course.from_toml(tmp_path / "nope.toml")
    with pytest.raises(InputError, match="is a directory"):
        Course.from_toml(tmp_path)
    with pytest.raises(InputError, match="neither a file nor a built-in"):
        load_course("no_such_course")
