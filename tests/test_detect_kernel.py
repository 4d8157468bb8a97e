"""The rollout's compiled event checks (:func:`leg_sim.rollout_kernels.detect_period`)
against their own Python (``py_func``), to the bit: every control period of a biped walk
(two feet: touchdowns, liftoffs, double support), of the hopping leg running blind into a
wall (``hit_riser``), of a hop pressed down before high stairs (``fell``) and of a hop whose
state turns NaN (``diverged``) is checked twice,
from copies of the detector's state, and the code and every state array must agree; and
the one-foot normals' check on made-up contacts (several, a NaN normal).
"""

from __future__ import annotations

import numpy as np
import pytest

import leg_sim.rollout_events as events
from leg_sim import rollout_kernels as K
from leg_sim.commands.hop import hop
from leg_sim.commands.walk import walk
from leg_sim.terrain import Course

compiled = K.detect_period


@pytest.fixture
def checked(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Every detect call runs compiled and as Python on copies; returns the codes seen."""
    codes: list[int] = []

    def both(t_before, t, calls, sd, xpos, wnum, feet, st, ids, geom, frame, geoms, ground):
        feet_py, st_py = feet.copy(), st.copy()
        ref = compiled.py_func(t_before, t, calls, sd, xpos, wnum, feet_py, st_py, ids, geom,
                               frame, geoms, ground)  # fmt: skip
        code = compiled(t_before, t, calls, sd, xpos, wnum, feet, st, ids, geom, frame, geoms,
                        ground)  # fmt: skip
        assert code == ref
        assert feet.tobytes() == feet_py.tobytes() and st.tobytes() == st_py.tobytes()
        codes.append(code)
        return code

    monkeypatch.setattr(events, "detect_period", both)
    return codes


def _seen(codes: list[int], bit: int) -> int:
    return sum(1 for c in codes if c & bit)


def test_a_biped_walk_detects_the_same_events_compiled(checked: list[int]) -> None:
    run = walk(None, max_time=1.5)
    kinds = [e.kind for e in run.result.events]
    assert kinds.count("touchdown") >= 3 and kinds.count("liftoff") >= 2
    assert _seen(checked, 1) and _seen(checked, 2)  # both feet's streams
    assert _seen(checked, K.TAIL) == 1  # the timeout


def _course(*segments: dict) -> Course:
    return Course.from_dict({"name": "test", "segment": list(segments)})


def test_a_hop_into_a_wall_hits_the_same_way_compiled(checked: list[int]) -> None:
    wall = _course(
        {"kind": "flat", "length": 1.5},
        {"kind": "stairs", "rise": 0.6, "tread": 3.0, "count": 1},
    )
    run = hop(wall, speed=1.0, max_time=6.0, blind=True)
    assert run.summary["status"] == "hit_riser"
    assert checked[-1] & K.HIT and _seen(checked, K.APEX) >= 1


def test_a_nan_state_diverges_the_same_way_compiled(checked: list[int]) -> None:
    def fault(m, d):
        if d.time > 0.3:
            d.qvel[2] = np.nan

    run = hop(_course({"kind": "flat", "length": 3.0}), speed=1.0, max_time=2.0, fault=fault)
    assert run.summary["status"] == "diverged"
    assert checked[-1] == K.DIVERGED


def test_a_fall_below_high_stairs_is_flagged_once_the_same_way_compiled(
    checked: list[int],
) -> None:
    """Before stairs 80 cm high the hip runs below the fall band's top (the highest ground
    plus the fall height) from the start; the kernel itself compares the hip with the
    sampled ground under it, so only the period in which the hip, pressed down, drops
    below the fall height is flagged for the Python's ending checks."""

    def press(m, d):
        if d.time > 0.3:
            d.xfrc_applied[1, 2] = -3000.0  # N on the hip, downward

    course = _course(
        {"kind": "flat", "length": 1.0}, {"kind": "stairs", "rise": 0.2, "tread": 0.5, "count": 4}
    )
    run = hop(course, speed=1.0, max_time=3.0, fault=press)
    assert run.summary["status"] == "fell", run.summary["message"]
    assert _seen(checked, K.TAIL) == 1 and checked[-1] & K.TAIL


@pytest.mark.parametrize(
    "normals", [[0.1], [0.3, 0.9], [0.95, 0.2, 0.5], [np.nan], [0.2, np.nan, 0.1], [np.nan, 0.9]]
)
def test_one_foots_normals_decide_as_numpys_max(normals: list[float]) -> None:
    """One colliding foot (no pair check): the largest |n_x| decides, NaN if any is."""
    n = len(normals)
    geom = np.zeros((n, 2), dtype=np.int32)
    geom[:, 1] = 1
    frame = np.zeros((n, 9))
    frame[:, 0] = normals
    geoms = np.array([0, K.G_ROBOT | K.G_FOOT], dtype=np.int8)
    sd, wnum = np.array([5.0, 0.0, 0.0]), np.zeros(4, np.int32)  # foot down, no warnings
    xpos = np.array([[0.0, 0.0, 0.9], [0.0, 0.0, 0.0]])  # the body well above the ground
    ids = np.array([0, 1, 2, 0, 0, 0, 1, 2, 3, 0, 1, 0, 1], dtype=np.int64)
    feet = np.zeros((1, K.FOOT_COLUMNS))
    feet[0, K.F_CONTACT] = 1.0
    ground = np.zeros(3)
    for fn in (compiled, compiled.py_func):
        st = np.zeros(K.N_DETECT_STATE)
        st[K.S_RISER], st[K.S_FALL_ABOVE], st[K.S_X_END], st[K.S_T_END] = 0.8, 0.5, 9.0, 9.0
        code = fn(0.0, 0.005, 1, sd, xpos, wnum, feet.copy(), st, ids, geom, frame, geoms, ground)
        worst = float(np.abs(frame[:, 0]).max())
        assert bool(code & K.HIT) == (worst > 0.8)
        if code & K.HIT:
            assert st[K.S_HIT_VALUE] == worst


def test_the_compiled_ground_sample_is_the_lookups() -> None:
    """Over a stairs course's sampled ground, at random points, half-way points between
    samples and beyond both ends, the compiled look-up returns the same sample as
    :meth:`GroundLookup.at`."""
    from leg_sim.ground import ground_lookup

    stairs = _course(
        {"kind": "flat", "length": 1.0},
        {"kind": "stairs", "rise": 0.17, "tread": 0.28, "count": 4},
    )
    g = ground_lookup(stairs.height, -0.5, 3.0)
    rng = np.random.default_rng(0)
    dx = 1.0 / g.inv_dx
    xs = np.concatenate([rng.uniform(-2.0, 5.0, 2000), g.x_lo + dx * (np.arange(700) + 0.5)])
    for fn in (K.ground_sample, K.ground_sample.py_func):
        got = np.array([fn(g.samples, g.x_lo, g.inv_dx, x) for x in xs.tolist()])
        want = np.array([g.at(x) for x in xs.tolist()])
        assert got.tobytes() == want.tobytes()
    assert np.isnan(K.ground_sample(g.samples, g.x_lo, g.inv_dx, np.nan))
