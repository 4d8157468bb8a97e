"""The leg's onboard sensors as a lab would buy them: a named IMU and joint encoders.

With ``RolloutConfig(sensing="imu")`` the rollout's sense stage gives the controller no
body position or velocity at all (NaN): it reads the joint encoders, the joint rates, the
foot's touch force and the torso IMU (accelerometer x/z, gyro pitch rate), each with the
noise, bias and quantisation of :class:`SensorModel` (default :data:`ADIS16448_17BIT`),
drawn from ``numpy.random.default_rng(cfg.seed)``. A state estimator
(``controllers/hopper/estimator.py``) turns them into the body state; see
``docs/sensing.md``.

The accelerometer's reading is its filtered output: the mean specific force over the
control period since the last reading (the IMU site's velocity change over the period
minus gravity's, as a decimating IMU's delta-velocity output gives; the first reading
is the instantaneous one). A point sample at the control rate would alias the drives'
servo forces, which change at the physics rate.

Per reading: ``quantise(true + bias + white)``, where ``bias`` is drawn once per run
(sd = the datasheet's in-run bias stability: a run lasts seconds, shorter than the
bias's correlation time) and ``white`` once per sample with sd = noise density x
sqrt(control rate / 2) (the IMU's output filtered to the controller's Nyquist band).
Units: m/s^2, rad/s, rad, m, N.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from leg_sim.sensing_kernel import pack_layout, sense_call

#: Control calls per block of pre-drawn sensor noise (the rollout's sense stages).
NOISE_BLOCK = 512

#: Standard gravity (m/s^2), to convert the datasheet's mg.
STANDARD_GRAVITY = 9.80665
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class SensorModel:
    """Noise, bias and quantisation of the IMU and the encoders (SI units).

    ``accel_density`` (m/s^2/sqrt(Hz)) and ``gyro_density`` (rad/s/sqrt(Hz)): white-noise
    densities; ``accel_bias`` (m/s^2) and ``gyro_bias`` (rad/s): the in-run bias
    stability, the sd of the run's constant bias per axis; ``accel_lsb``/``gyro_lsb``:
    output resolution; ``angle_lsb`` (rad): the rotary encoders' resolution (hip, knee);
    ``length_lsb`` (m): the linear encoders' on the springs. The encoders' white noise
    stays the rollout's ``noise_angle``/``noise_length`` (jitter and mounting), their rates
    ``noise_rate``. ``name`` says which parts these are.
    """

    name: str
    accel_density: float
    accel_bias: float
    accel_lsb: float
    gyro_density: float
    gyro_bias: float
    gyro_lsb: float
    angle_lsb: float
    length_lsb: float

    def __post_init__(self) -> None:
        for f in (
            "accel_density",
            "accel_bias",
            "accel_lsb",
            "gyro_density",
            "gyro_bias",
            "gyro_lsb",
            "angle_lsb",
            "length_lsb",
        ):
            if not (getattr(self, f) >= 0.0 and math.isfinite(getattr(self, f))):
                raise ValueError(f"SensorModel.{f} must be a finite number >= 0.")

    def accel_sd(self, rate: float) -> float:
        """Per-sample white-noise sd (m/s^2) of the accelerometer read at ``rate`` (Hz)."""
        return self.accel_density * math.sqrt(0.5 * rate)

    def gyro_sd(self, rate: float) -> float:
        """Per-sample white-noise sd (rad/s) of the gyro read at ``rate`` (Hz)."""
        return self.gyro_density * math.sqrt(0.5 * rate)


#: Analog Devices ADIS16448 IMU (datasheet: gyro 0.0135 deg/s/sqrt(Hz), in-run bias
#: stability 14.5 deg/h, 0.04 deg/s per LSB; accelerometer 0.23 mg/sqrt(Hz), 0.25 mg
#: in-run bias stability, 0.833 mg per LSB) with 17-bit absolute rotary encoders on hip
#: and knee (2 pi / 2^17 rad, the class of magnetic ring encoders such as RLS AksIM-2)
#: and 1 um magnetic linear encoders on the two springs.
ADIS16448_17BIT = SensorModel(
    name="ADIS16448 IMU, 17-bit rotary and 1 um linear encoders",
    accel_density=0.23e-3 * STANDARD_GRAVITY,
    accel_bias=0.25e-3 * STANDARD_GRAVITY,
    accel_lsb=0.833e-3 * STANDARD_GRAVITY,
    gyro_density=0.0135 * _DEG,
    gyro_bias=14.5 * _DEG / 3600.0,
    gyro_lsb=0.04 * _DEG,
    angle_lsb=2.0 * math.pi / 2**17,
    length_lsb=1e-6,
)

#: Sensing modes of :class:`~leg_sim.rollout_types.RolloutConfig`: ``truth_noise`` (the
#: body state is the simulator's plus white noise) or ``imu`` (this module's sensors).
SENSING_MODES = ("truth_noise", "imu")


def _runs(indices: np.ndarray) -> list[tuple[int, int]]:
    """The sorted ``indices`` as (start, stop) runs of consecutive integers."""
    out: list[tuple[int, int]] = []
    for i in indices.tolist():
        if out and out[-1][1] == i:
            out[-1] = (out[-1][0], i + 1)
        else:
            out.append((i, i + 1))
    return out


def _span(indices: list[int]) -> slice | None:
    """``indices`` as one slice if they are consecutive (None if empty or not)."""
    if not indices or indices != list(range(indices[0], indices[-1] + 1)):
        return None
    return slice(indices[0], indices[-1] + 1)


def _pitch_index(noise: tuple[str, ...], acc: slice) -> int:
    """Index of the layout's ``pitch`` entry (the true torso pitch that turns the
    accelerometer into the pitching torso's frame; no noise, not shown), -1 without one."""
    found = [i for i, c in enumerate(noise) if c == "pitch"]
    if not found:
        return -1
    if len(found) > 1 or acc.stop - acc.start != 2:
        raise ValueError("a pitched IMU layout needs one pitch entry and accelerometer x, z.")
    return found[0]


def make_imu_sense(
    layout: Any,
    sensordata: np.ndarray,
    cfg: Any,
    gravity: np.ndarray,
    control_rate: float,
    terrain: Callable[[Any], Any] | None,
) -> Callable[[float], Any]:
    """``sense(t)`` over ``layout`` (an ObservationSpec with ``accel``, ``gyro`` and
    ``velocity`` classes: the accelerometer axes and the IMU site's velocity along the
    same axes, in order): gather, turn the accelerometer into its period mean, add the
    run's bias and per-sample white noise, quantise, clamp the forces at 0 and return the
    observation (refreshed in place). ``gravity`` (m/s^2): the model's gravity vector's
    components along the accelerometer axes; ``control_rate`` (Hz) sets the per-sample
    sd; ``cfg`` is the RolloutConfig (seed, white noise of the rest)."""
    model: SensorModel = cfg.sensor_model
    adr = np.array(layout.addresses, dtype=np.intp)
    gather = np.zeros(adr.size)
    obs = layout.build(gather, terrain)
    white = {
        **cfg.white_noise(),
        "accel": model.accel_sd(control_rate),
        "gyro": model.gyro_sd(control_rate),
        "velocity": 0.0,
        "pitch": 0.0,
    }
    bias_of = {"accel": model.accel_bias, "gyro": model.gyro_bias}
    lsb_of = {
        "angle": model.angle_lsb,
        "length": model.length_lsb,
        "accel": model.accel_lsb,
        "gyro": model.gyro_lsb,
    }
    sd = np.array([white[c] for c in layout.noise])
    lsb = np.array([lsb_of.get(c, 0.0) for c in layout.noise])
    quantised = _runs(np.nonzero(lsb > 0.0)[0])  # contiguous (start, stop) runs
    rng = np.random.default_rng(cfg.seed)
    bias = rng.standard_normal(adr.size) * np.array([bias_of.get(c, 0.0) for c in layout.noise])
    scalars = layout.scalars
    block, row = np.zeros((0, adr.size)), NOISE_BLOCK  # the first call draws a block
    acc = _span([i for i, c in enumerate(layout.noise) if c == "accel"])
    vel = _span([i for i, c in enumerate(layout.noise) if c == "velocity"])
    if acc is None or vel is None or acc.stop - acc.start != vel.stop - vel.start:
        raise ValueError("the IMU layout needs one velocity entry per accelerometer axis.")
    if len(gravity) != acc.stop - acc.start:
        raise ValueError("gravity needs one component per accelerometer axis.")
    g_axes = np.asarray(gravity, dtype=float)
    run_table = np.array(quantised, dtype=np.intp).reshape(-1, 2)
    pitch = _pitch_index(layout.noise, acc)

    # A one-foot robot's force comes back from the kernel, clamped; several are set here.
    single = scalars[0][0] if len(scalars) == 1 else None
    force_i = scalars[0][1] if single is not None else -1
    # The layout, the last call's time and velocities, in the kernel's two arrays.
    ints, reals = pack_layout(
        adr, (acc.start, acc.stop), (vel.start, vel.stop), run_table, lsb, g_axes, pitch, force_i
    )

    def sense_imu(t: float) -> Any:
        nonlocal block, row
        obs.time = t
        if row >= NOISE_BLOCK:
            block = rng.standard_normal((NOISE_BLOCK, adr.size)) * sd + bias
            row = 0
        f = sense_call(sensordata, gather, block, row, t, ints, reals)
        row += 1
        if single is not None:
            setattr(obs, single, f)
            return obs
        for name, i in scalars:
            f = float(gather[i])
            setattr(obs, name, f if f > 0.0 else 0.0)
        return obs

    return sense_imu
