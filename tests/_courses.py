"""A course with one of every segment kind, shared by the terrain tests: flat, slopes up
and down, stairs up and down and a seeded rough piece, so each piece's ends meet others."""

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
