"""What a MuJoCo version changes for the leg and the biped: run under each version, compare.

Three measurements, each printed as one JSON object (``--out`` writes it too), so that two
venvs' outputs can be compared line by line (docs/dependencies.md):

* ``rest``: the leg dropped from its ``apex`` key (0.2 m) onto flat ground with actuation
  disabled, after 0.5 s: hip height and joint velocities, under the model's integrator
  (implicitfast) and under variants that isolate a cause: RK4, Euler, implicit, and
  implicitfast with the upper spring's tendon damping moved out (zeroed).
* ``terrain``: passive drops at 1 m/s onto stair risers and nosings and rough ground
  (boxes, height fields), implicitfast with and without the tendon damping.
* ``drop``: the same drop with the drives on and commanding nothing (zero servo gains and
  feedforward: the motors' rotors and current limits only): touchdown and liftoff times,
  peak spring compressions, peak foot force, the rebound apex and the energy the stance
  dissipated, under implicitfast and RK4.
* ``speed``: bare ``mj_step`` rate (steps per CPU second, best of ``--repeats``) of the
  leg's drop and of the biped standing on flat ground (drives on, nothing commanded), and
  the mean solver iterations per step.

Usage: ``python scripts/mujoco_versions.py [--repeats 5] [--out FILE]`` under each
MuJoCo version's interpreter, then ``python scripts/mujoco_versions.py --compare A B``:
per measurement, the largest difference between the two files' numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from leg_sim.biped_physics import biped_scene  # noqa: E402
from leg_sim.physics import build_scene  # noqa: E402

#: Simulated time of the rest and drop measurements, s.
REST_TIME = 0.5
DROP_TIME = 1.2
#: Foot force above which the foot counts as on the ground, N.
CONTACT_FORCE = 1.0

INTEGRATORS = {
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}


def _leg(variant: str = "implicitfast", actuation: bool = True, robot=build_scene):
    physics = robot()
    m = physics.model.ptr
    if not actuation:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    if variant in INTEGRATORS:
        m.opt.integrator = INTEGRATORS[variant]
    elif variant == "no_tendon_damping":
        m.tendon_damping[:] = 0.0
    elif variant != "implicitfast":
        raise ValueError(variant)
    return physics


def rest(variant: str, robot=build_scene) -> dict:
    """The passive robot (actuation disabled) 0.5 s after its start: the leg dropped from
    its apex key, the biped from standing (its feet on the ground)."""
    physics = _leg(variant, actuation=False, robot=robot)
    m, d = physics.model.ptr, physics.data.ptr
    mujoco.mj_step(m, d, int(round(REST_TIME / m.opt.timestep)))
    return {"qpos": [float(v) for v in d.qpos], "qvel": [float(v) for v in d.qvel]}


#: Terrain drops: (course, hip x positions m) over stair risers and nosings and rough
#: ground (boxes and height fields), each from 0.3 m above the ground at 1 m/s.
TERRAIN_DROPS = (("stairs_human", np.arange(2.3, 3.5, 0.1)), ("rough", np.arange(3.0, 9.0, 0.5)))


def terrain(variant: str) -> dict:
    """Per course, the final states (qpos) of passive drops (actuation disabled, 0.6 s)
    on stairs and rough ground, and each drop's most contacts in one step: with the
    tendon damping out, equal bits mean collision detection and the solver are unchanged."""
    res = {}
    for course, xs in TERRAIN_DROPS:
        physics = _leg(variant, actuation=False, robot=lambda c=course: build_scene(c))
        m, d = physics.model.ptr, physics.data.ptr
        qpos, contacts = [], []
        for x in xs:
            physics.set_apex_state(x=float(x), apex_height=1.3, speed=1.0)
            ncon = 0
            for _ in range(int(round(0.6 / m.opt.timestep))):
                mujoco.mj_step(m, d)
                ncon = max(ncon, int(d.ncon))
            qpos.append([float(v) for v in d.qpos])
            contacts.append(ncon)
        res[course] = {"qpos": qpos, "max_contacts": contacts}
    return res


def drop(variant: str) -> dict:
    """Touchdown and stance of the drop with the drives on, commanding nothing."""
    physics = _leg(variant)
    dt = physics.model.opt.timestep
    e0 = physics.mechanical_energy()
    touchdown = liftoff = None
    peak_force, peak_comp = 0.0, np.zeros(2)
    apex = 0.0
    for i in range(int(round(DROP_TIME / dt))):
        physics.step()
        force = physics.foot_force()
        t = (i + 1) * dt
        if force > CONTACT_FORCE and touchdown is None:
            touchdown, e_td = t, physics.mechanical_energy()
        if touchdown is not None and liftoff is None:
            peak_force = max(peak_force, force)
            peak_comp = np.maximum(peak_comp, physics.spring_compression())
            if force <= CONTACT_FORCE and t > touchdown + 0.01:
                liftoff, e_lo = t, physics.mechanical_energy()
        if liftoff is not None:
            apex = max(apex, physics.hip_height())
    return {
        "touchdown_s": touchdown,
        "liftoff_s": liftoff,
        "peak_foot_force_N": peak_force,
        "peak_compression_m": [float(c) for c in peak_comp],
        "rebound_apex_m": apex,
        "stance_energy_loss_J": e_td - e_lo if liftoff is not None else None,
        "flight_energy_drift_J": e_td - e0,
    }


def _rate(physics, seconds: float, repeats: int) -> tuple[float, float]:
    """Best steps per CPU second of ``seconds`` of bare mj_step from the physics' start
    state, and the mean solver iterations per step."""
    m, d = physics.model.ptr, physics.data.ptr
    qpos, qvel, act = d.qpos.copy(), d.qvel.copy(), d.act.copy()
    n = int(round(seconds / m.opt.timestep))
    best, iters = 0.0, 0
    for _ in range(repeats):
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:], d.act[:] = qpos, qvel, act
        mujoco.mj_forward(m, d)
        iters = 0
        t0 = time.process_time()
        for _ in range(n):
            mujoco.mj_step(m, d)
            iters += int(d.solver_niter[0])
        best = max(best, n / (time.process_time() - t0))
    return best, iters / n


def speed(repeats: int) -> dict:
    """Bare mj_step rates of the leg's drop and the biped standing."""
    leg_rate, leg_iters = _rate(_leg(), DROP_TIME, repeats)
    biped_rate, biped_iters = _rate(biped_scene(), 2.0, repeats)
    return {
        "leg_steps_per_s": leg_rate,
        "leg_solver_iterations": leg_iters,
        "biped_steps_per_s": biped_rate,
        "biped_solver_iterations": biped_iters,
    }


def _numbers(value) -> np.ndarray:
    if isinstance(value, dict):
        return np.concatenate([_numbers(v) for v in value.values()] or [np.zeros(0)])
    if isinstance(value, list):
        return np.concatenate([_numbers(v) for v in value] or [np.zeros(0)])
    return np.array([np.nan if value is None else float(value)])


def compare(a_path: Path, b_path: Path) -> dict:
    """Largest |b - a| of each rest/drop/terrain variant's numbers (and the terrain drops'
    contact counts, a's and b's), and b / a of each speed."""
    a, b = (json.loads(p.read_text()) for p in (a_path, b_path))
    res: dict = {"versions": [a["mujoco"], b["mujoco"]]}
    for part in ("rest", "biped_rest", "drop"):
        for variant in a.get(part, {}):
            diff = _numbers(b[part][variant]) - _numbers(a[part][variant])
            res[f"{part}.{variant}.max_abs_diff"] = float(np.nanmax(np.abs(diff)))
    for variant, courses in a.get("terrain", {}).items():
        for course, drops in courses.items():
            other = b["terrain"][variant][course]
            diff = np.abs(_numbers(other["qpos"]) - _numbers(drops["qpos"]))
            res[f"terrain.{variant}.{course}.qpos_max_abs_diff"] = float(diff.max())
            res[f"terrain.{variant}.{course}.max_contacts"] = [
                drops["max_contacts"],
                other["max_contacts"],
            ]
    for key, value in a.get("speed", {}).items():
        res[f"speed.{key}.ratio"] = b["speed"][key] / value
    return res


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", choices=("rest", "drop", "speed"), action="append")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--compare", type=Path, nargs=2, metavar=("A", "B"))
    args = ap.parse_args(argv)
    if args.compare:
        res = compare(*args.compare)
        print(json.dumps(res, indent=1))
        return res
    only = set(args.only or ("rest", "drop", "speed"))
    res: dict = {"mujoco": mujoco.__version__}
    if "rest" in only:
        variants = ("implicitfast", "rk4", "euler", "implicit", "no_tendon_damping")
        res["rest"] = {v: rest(v) for v in variants}
        both = ("implicitfast", "no_tendon_damping")
        res["biped_rest"] = {v: rest(v, biped_scene) for v in both}
        res["terrain"] = {v: terrain(v) for v in both}
    if "drop" in only:
        res["drop"] = {v: drop(v) for v in ("implicitfast", "rk4")}
    if "speed" in only:
        res["speed"] = speed(args.repeats)
    text = json.dumps(res, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return res


if __name__ == "__main__":
    main()
