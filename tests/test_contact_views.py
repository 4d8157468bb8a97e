"""The hit check's contact arrays, made once per contact count, stay MuJoCo's contacts."""

from __future__ import annotations

import mujoco
import numpy as np

from leg_sim.rollout_events import contact_views, contacts_hit, riser_hit

BALLS = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <geom name="ramp" type="box" size="0.3 0.3 0.05" pos="1 0 0.02" euler="0 25 0"/>
    <body pos="0 0 0.3"><freejoint/><geom type="sphere" size="0.05"/></body>
    <body pos="0.95 0 0.6"><freejoint/><geom type="sphere" size="0.05"/></body>
    <body pos="0.3 0 0.9"><freejoint/><geom type="sphere" size="0.05"/></body>
  </worldbody>
</mujoco>
"""


def test_the_cached_contact_arrays_are_the_contacts_of_every_step():
    """Spheres falling onto a floor and a tilted box: over the steps the contact count
    changes, and the arrays made once for each count read what ``d.contact`` reads, in
    the same memory; the hit check on them says what :func:`riser_hit` says."""
    m = mujoco.MjModel.from_xml_string(BALLS)
    d = mujoco.MjData(m)
    views = contact_views(d)
    robot = [False, False, True, True, True]
    foot = [False, False, True, True, False]
    counts = set()
    for _ in range(600):
        mujoco.mj_step(m, d)
        n = d.ncon
        counts.add(n)
        if n == 0:
            continue
        v, con = views(n), d.contact
        for name in ("geom", "frame", "pos"):
            got, want = getattr(v, name), getattr(con, name)
            assert got.tobytes() == want.tobytes()
            assert got.ctypes.data == want.ctypes.data
        for riser in (0.1, 0.7):
            want_hit = riser_hit(d, robot, foot, riser, True)
            assert contacts_hit(v, robot, foot, riser, True) == want_hit
    assert {1, 2, 3} <= counts  # the counts the spheres were meant to reach
    assert np.isfinite(d.qpos).all()
