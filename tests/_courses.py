"""Courses shared by the tests: one with every segment kind (the terrain tests: flat,
slopes up and down, stairs up and down and a seeded rough piece, so each piece's ends
meet others), and the built-in human stairs' geometry as its course file gives it (the
stairs planner's tests)."""

from leg_sim.terrain import load_course

_HUMAN = load_course("stairs_human")
_HUMAN_UP = next(s for s in _HUMAN.segments if s.kind == "stairs" and s.rise > 0)
#: The built-in stairs_human course: riser and tread (m) of its flight up, and the x (m)
#: of its top nosing (the last riser up).
HUMAN_RISE, HUMAN_TREAD = _HUMAN_UP.rise, _HUMAN_UP.tread
HUMAN_TOP_NOSING = float(_HUMAN.nosings()[_HUMAN_UP.count - 1, 0])

EVERY_KIND = {
    "name": "mixed",
    "segment": [
        {"kind": "flat", "length": 1.0},
        {"kind": "slope", "length": 2.0, "grade": 0.2},
        {"kind": "stairs", "rise": 0.1, "tread": 0.3, "count": 3},
        {"kind": "slope", "length": 2.0, "grade": -0.3},
        {"kind": "rough", "length": 3.0, "amplitude": 0.03, "wavelength": 0.5, "seed": 3},
        {"kind": "stairs", "rise": -0.17, "tread": 0.28, "count": 2},
    ],
}
