"""Off-screen rendering of recorded states to an H.264 MP4 (yuv420p, browser-playable).

Frames are drawn with :class:`mujoco.Renderer` into one preallocated buffer and
streamed straight into an ffmpeg pipe (``imageio_ffmpeg.write_frames``): no frame
list is kept in memory and no per-frame copy is made, so encoding (in the ffmpeg
process) overlaps drawing (in this one). The video is written to a temporary
sibling file and renamed over the target only when complete.

Headless machines: when there is no ``DISPLAY`` and ``MUJOCO_GL`` is unset, this
module selects EGL *before* importing MuJoCo (MuJoCo picks its GL backend at
import). :func:`check_gl_available` probes for a context in a child process, so a
broken GL driver produces :class:`RenderUnavailable` (an ``InputError``), not a
crash; :func:`check_video_output` checks ffmpeg and the output path. Call both
before simulating so that a long rollout never ends in an unwritable video.
"""

from __future__ import annotations

import os
import sys

if not os.environ.get("DISPLAY") and not os.environ.get("MUJOCO_GL"):
    os.environ["MUJOCO_GL"] = "egl"  # must precede the first `import mujoco`

import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from functools import lru_cache  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from leg_sim.validation import InputError, check_int, check_positive, check_real  # noqa: E402

#: Default video parameters (pixels, frames per second).
DEFAULT_WIDTH = 640
DEFAULT_HEIGHT = 480
DEFAULT_FPS = 30.0


class RenderUnavailable(InputError):
    """No OpenGL context (or no ffmpeg) on this machine: videos cannot be made."""


_PROBE = (
    "import mujoco, sys\n"
    "c = mujoco.GLContext(16, 16)\n"
    "c.make_current()\n"
    "c.free()\n"
    "sys.stdout.write('ok')\n"
)


@lru_cache(maxsize=1)
def _probe_gl() -> str | None:
    """Return None when a GL context can be made, else the reason (one line)."""
    env = dict(os.environ)
    try:
        res = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"the GL probe could not run ({exc})"
    if res.returncode == 0 and res.stdout.strip() == "ok":
        return None
    lines = [s for s in (res.stderr or "").strip().splitlines() if s.strip()]
    why = lines[-1] if lines else f"probe exited with status {res.returncode}"
    return why


def check_gl_available() -> None:
    """Raise :class:`RenderUnavailable` unless an off-screen GL context can be created.

    The probe runs once per process in a child interpreter with the same
    environment (``MUJOCO_GL`` included), so a driver crash cannot take this
    process down. Headless Linux uses EGL unless ``MUJOCO_GL`` says otherwise.
    """
    why = _probe_gl()
    if why is not None:
        backend = os.environ.get("MUJOCO_GL", "glfw") or "glfw"
        raise RenderUnavailable(
            f"no OpenGL context can be created (MUJOCO_GL={backend}): {why}; "
            "install EGL/OSMesa drivers or run without --video."
        )


def gl_available() -> bool:
    """True when :func:`check_gl_available` would pass."""
    return _probe_gl() is None


def _ffmpeg_exe() -> str:
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as exc:  # RuntimeError when no binary is found
        raise RenderUnavailable(f"ffmpeg is not available ({exc}).") from None
    if not exe or not os.path.exists(exe):
        raise RenderUnavailable(f"ffmpeg is not available (looked for {exe!r}).")
    return exe


def check_video_output(path: str | os.PathLike) -> Path:
    """Check ffmpeg is available and ``path`` (``.mp4``) can be written; return it.

    Creates the parent folder if needed and writes/removes a probe file in it.
    Raises :class:`RenderUnavailable` or :class:`InputError` with one sentence.
    """
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise InputError(f"video path must end in .mp4, got {str(path)!r}.")
    if path.exists() and path.is_dir():
        raise InputError(f"video path {str(path)!r} is a directory.")
    _ffmpeg_exe()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=path.parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError(
            f"video path {str(path)!r} is not writable ({exc.strerror or exc})."
        ) from None
    return path


@dataclass(frozen=True)
class CameraSpec:
    """A side-on camera that follows a body along +x.

    ``distance`` (m) from the look-at point, ``elevation``/``azimuth`` (degrees, as
    MuJoCo's free camera uses them), ``height`` (m) added to the tracked body's
    smoothed z, ``smoothing`` in (0, 1]: the weight of the new position per frame
    (1 = rigidly attached).
    """

    track_body: str = "torso"
    distance: float = 3.5
    elevation: float = -10.0
    azimuth: float = 90.0
    height: float = -0.3
    smoothing: float = 0.15

    def __post_init__(self):
        check_positive("camera.distance", self.distance)
        check_real("camera.elevation", self.elevation, lo=-90.0, hi=90.0)
        check_real("camera.azimuth", self.azimuth, lo=-360.0, hi=360.0)
        check_real("camera.height", self.height, lo=-10.0, hi=10.0)
        check_real("camera.smoothing", self.smoothing, lo=0.0, hi=1.0, lo_open=True)


@dataclass(frozen=True)
class RenderStats:
    """What :func:`render_states` did: ``frames`` written, wall ``seconds``, ``fps`` (frames/s)."""

    path: Path
    frames: int
    seconds: float
    width: int
    height: int

    @property
    def frames_per_second(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


def frame_indices(times: np.ndarray, fps: float, *, speed: float = 1.0) -> np.ndarray:
    """Indices into a log's ``times`` (s, increasing) nearest each video frame time.

    ``fps`` is the video frame rate (1/s); ``speed`` > 1 plays faster than real time.
    """
    check_positive("fps", fps)
    check_positive("speed", speed)
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InputError("times must be a non-empty 1-D array of seconds.")
    n = int(np.floor((t[-1] - t[0]) * fps / speed)) + 1
    ft = t[0] + np.arange(n) * (speed / fps)
    idx = np.searchsorted(t, ft, side="left")
    idx = np.clip(idx, 0, t.size - 1)
    prev = np.clip(idx - 1, 0, t.size - 1)
    use_prev = np.abs(t[prev] - ft) <= np.abs(t[idx] - ft)
    return np.where(use_prev, prev, idx)


def _validate_video(width: int, height: int, fps: float) -> tuple[int, int, float]:
    w = check_int("width", width, lo=16, hi=4096)
    h = check_int("height", height, lo=16, hi=4096)
    if w % 16 or h % 16:
        raise InputError(f"width and height must be multiples of 16 (H.264 blocks), got {w}x{h}.")
    f = check_real("fps", fps, lo=1.0, hi=240.0)
    return w, h, f


class VideoWriter:
    """Stream RGB frames (height x width x 3, uint8, C-contiguous) into an H.264 MP4.

    Use as a context manager; the file appears at ``path`` only after a clean
    close. ``crf`` is x264's constant rate factor (0 best .. 51 worst),
    ``preset`` x264's speed preset (ultrafast by default: the encoder then leaves the CPU to
    the renderer, which on a machine without a GPU renders in software).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        width: int,
        height: int,
        fps: float = DEFAULT_FPS,
        *,
        crf: int = 23,
        preset: str = "ultrafast",
    ):
        import imageio_ffmpeg

        self.width, self.height, self.fps = _validate_video(width, height, fps)
        check_int("crf", crf, lo=0, hi=51)
        if preset not in (
            "ultrafast",
            "superfast",
            "veryfast",
            "faster",
            "fast",
            "medium",
            "slow",
        ):
            raise InputError(f"preset must be an x264 preset such as 'veryfast', got {preset!r}.")
        self.path = check_video_output(path)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{self.path.name}.", suffix=".mp4", dir=self.path.parent
        )
        os.close(fd)
        self._tmp = tmp
        self.frames = 0
        self._gen = imageio_ffmpeg.write_frames(
            tmp,
            (self.width, self.height),
            fps=self.fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=16,
            ffmpeg_log_level="error",
            output_params=["-crf", str(crf), "-preset", preset, "-movflags", "+faststart"],
        )
        self._gen.send(None)  # start ffmpeg

    def write(self, frame: np.ndarray) -> None:
        """Append one frame (no copy: the array's buffer goes to the pipe)."""
        if frame.shape != (self.height, self.width, 3) or frame.dtype != np.uint8:
            raise InputError(
                f"frame must be a {self.height}x{self.width}x3 uint8 array, "
                f"got {frame.shape} {frame.dtype}."
            )
        self._gen.send(frame.data if frame.flags.c_contiguous else np.ascontiguousarray(frame))
        self.frames += 1

    def close(self, *, keep: bool = True) -> Path | None:
        """Finish the file; rename it over ``path`` when ``keep`` and frames were written."""
        gen, self._gen = self._gen, None
        if gen is not None:
            gen.close()
        if keep and self.frames > 0 and os.path.exists(self._tmp):
            from leg_sim.fileio import _umask_mode

            os.chmod(self._tmp, _umask_mode())  # mkstemp made it owner-only
            os.replace(self._tmp, self.path)
            return self.path
        if os.path.exists(self._tmp):
            os.unlink(self._tmp)
        return None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(keep=exc_type is None)


def _body_id(model: mujoco.MjModel, name: str) -> int:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if bid < 0:
        raise InputError(f"camera.track_body {name!r} is not a body of the model.")
    return bid


def _ensure_headless_backend() -> None:
    """Switch MuJoCo's renderer to EGL when it was imported with GLFW but there is no display.

    MuJoCo binds its GL backend when first imported; a program that imported
    ``mujoco`` before this module (with ``MUJOCO_GL`` unset) would otherwise get
    GLFW, which cannot open a window on a headless machine.
    """
    if os.environ.get("DISPLAY"):
        return
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:
        return
    current = getattr(gl_context, "_MUJOCO_GL", "egl")
    if current not in ("", "glfw", "enable", "enabled", "on", "true", "1"):
        return
    try:
        from mujoco.egl import GLContext as EglContext
    except Exception as exc:
        raise RenderUnavailable(
            f"MuJoCo was imported with the GLFW backend, there is no DISPLAY, and EGL "
            f"cannot be loaded ({exc}); set MUJOCO_GL=egl before starting Python."
        ) from None
    gl_context.GLContext = EglContext
    gl_context._MUJOCO_GL = "egl"
    mujoco.GLContext = EglContext


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A :class:`mujoco.Renderer`, after checking GL works and the model's framebuffer fits."""
    check_gl_available()
    _ensure_headless_backend()
    if model.vis.global_.offwidth < width or model.vis.global_.offheight < height:
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        raise RenderUnavailable(f"the MuJoCo renderer could not start ({exc}).") from None


def render_states(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    path: str | os.PathLike,
    *,
    width: int = DEFAULT_WIDTH,
    height: int = DEFAULT_HEIGHT,
    fps: float = DEFAULT_FPS,
    camera: CameraSpec | None = None,
    crf: int = 23,
    preset: str = "ultrafast",
    progress: Callable[[int], None] | None = None,
    renderer: mujoco.Renderer | None = None,
) -> RenderStats:
    """Render one frame per row of ``qpos`` (frames x model.nq, m and rad) to an MP4.

    Pick the rows for a frame rate with :func:`frame_indices`. The camera tracks
    ``camera.track_body`` in x (and, smoothed, in z). ``progress(n)`` is called
    after every frame with the count so far. Returns :class:`RenderStats`.
    """
    width, height, fps = _validate_video(width, height, fps)
    q = np.asarray(qpos, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != model.nq or q.shape[0] == 0:
        raise InputError(f"qpos must be a (frames, {model.nq}) array, got shape {q.shape}.")
    if not np.all(np.isfinite(q)):
        raise InputError("qpos contains NaN or Inf; only finite states can be rendered.")
    cam_spec = camera or CameraSpec()
    bid = _body_id(model, cam_spec.track_body)
    check_video_output(path)
    own = renderer is None
    r = renderer if renderer is not None else make_renderer(model, width, height)
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = cam_spec.distance
    cam.elevation = cam_spec.elevation
    cam.azimuth = cam_spec.azimuth
    buf = np.empty((height, width, 3), dtype=np.uint8)
    t0 = time.perf_counter()
    z_smooth = None
    try:
        with VideoWriter(path, width, height, fps, crf=crf, preset=preset) as vw:
            for i in range(q.shape[0]):
                data.qpos[:] = q[i]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)
                mujoco.mj_camlight(model, data)
                x, _, z = data.xpos[bid]
                z_smooth = z if z_smooth is None else z_smooth + cam_spec.smoothing * (z - z_smooth)
                cam.lookat[:] = (x, 0.0, z_smooth + cam_spec.height)
                r.update_scene(data, camera=cam)
                r.render(out=buf)
                vw.write(buf)
                if progress is not None:
                    progress(i + 1)
            frames = vw.frames
    finally:
        if own:
            r.close()
    return RenderStats(Path(path), frames, time.perf_counter() - t0, width, height)


def bare_renderer_fps(
    model: mujoco.MjModel, qpos: Sequence[float], *, width: int, height: int, frames: int = 100
) -> float:
    """Frames/s of bare ``update_scene`` + ``render`` at one state (the benchmark baseline)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    r = make_renderer(model, width, height)
    try:
        r.update_scene(data)
        r.render()
        t0 = time.perf_counter()
        for _ in range(frames):
            r.update_scene(data)
            r.render()
        dt = time.perf_counter() - t0
    finally:
        r.close()
    return frames / dt
