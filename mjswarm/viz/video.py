"""Headless video: offscreen MuJoCo rendering streamed to an mp4 encoder.

Frames go straight from :class:`mujoco.Renderer` to ffmpeg (the binary that
ships with ``imageio-ffmpeg``), one at a time: the video is never held in
memory. The OpenGL backend is chosen before MuJoCo is imported
(:func:`select_gl_backend`): ``MUJOCO_GL`` if the user set it, else EGL, else
OSMesa.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError, MjswarmError

_PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string(\n"
    "    '<mujoco><worldbody><geom size=\"1\"/></worldbody></mujoco>')\n"
    "r = mujoco.Renderer(m, 16, 16)\n"
    "r.update_scene(mujoco.MjData(m))\n"
    "r.render()\n"
    "r.close()\n"
)


class RenderError(MjswarmError):
    """No offscreen OpenGL backend works on this machine."""


def render_error(exc: BaseException, what: str = "") -> RenderError:
    """A one-line :class:`RenderError` for a renderer's failure ``exc``.

    MuJoCo reports a missing display or OpenGL library as ``mujoco.FatalError`` or
    ``RuntimeError`` when a renderer is made; the message names the backend and, for GLFW
    without a display, the headless ones.
    """
    backend = os.environ.get("MUJOCO_GL", "")
    detail = " ".join(str(exc).split()) or type(exc).__name__
    hint = ""
    if backend.lower() in ("glfw", "glx") and not os.environ.get("DISPLAY"):
        hint = f" (MUJOCO_GL={backend} needs a display; MUJOCO_GL=egl or osmesa render headless)"
    target = f" {what}" if what else ""
    return RenderError(
        f"cannot render{target} with MUJOCO_GL={backend or '(unset)'}: {detail}{hint}"
    )


def select_gl_backend() -> str:
    """Choose and export ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) for offscreen rendering.

    Must run before ``mujoco`` is imported for the choice to take effect.
    Honours a ``MUJOCO_GL`` already set by the user; otherwise tries EGL,
    then OSMesa, each in a short subprocess.

    Raises:
        RenderError: naming what to install when neither works.
    """
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        os.environ.setdefault("PYOPENGL_PLATFORM", chosen if chosen in ("egl", "osmesa") else "")
        return chosen
    for backend in ("egl", "osmesa"):
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _PROBE], env=env, capture_output=True, timeout=60
            )
        except (OSError, subprocess.TimeoutExpired):
            continue
        if proc.returncode == 0:
            os.environ["MUJOCO_GL"] = backend
            os.environ["PYOPENGL_PLATFORM"] = backend
            return backend
    raise RenderError(
        "no offscreen OpenGL backend: install EGL (Debian: libegl1 libgl1-mesa-dri) "
        "or OSMesa (Debian: libosmesa6), or set MUJOCO_GL"
    )


def check_video_size(width: int, height: int) -> None:
    """Video frames must be even-sized (H.264 with 4:2:0 chroma) and at most 1920x1080."""
    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ConfigError(f"video size {width}x{height}: width and height must be even and > 0")
    if width > 1920 or height > 1080:
        raise ConfigError(f"video size {width}x{height}: at most 1920x1080")


class FrameEncoder:
    """Streams RGB frames into an mp4 file through ffmpeg.

    Args:
        path: the file ffmpeg writes (the caller handles atomic renaming).
        width, height: frame size [px].
        fps: frames per second.
    """

    def __init__(self, path: Path, width: int, height: int, fps: int) -> None:
        import imageio_ffmpeg

        self.frames = 0
        self._gen = imageio_ffmpeg.write_frames(
            str(path),
            (width, height),
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            macro_block_size=1,
            output_params=["-preset", "veryfast", "-crf", "23"],
            ffmpeg_log_level="error",
        )
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        """Encode one ``(H, W, 3)`` uint8 frame."""
        self._gen.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        """Flush and finish the file."""
        self._gen.close()


class VideoHook:
    """Hook that renders the run from one camera at ``fps`` into ``path``.

    Args:
        path: the temporary mp4 path being written.
        width, height: frame size [px].
        fps: frames per second of simulated time.
        camera: a camera name of the scene (``chase``, ``top``, ``overview``...).
        decorate: optional ``f(renderer_scene, sim)`` adding geoms (trails, markers).
        annotate: optional ``f(frame, sim) -> frame`` drawing on the rendered image (text).
    """

    def __init__(
        self,
        path: Path,
        *,
        width: int,
        height: int,
        fps: int,
        camera: str,
        decorate: Callable[[Any, Any], None] | None = None,
        annotate: Callable[[np.ndarray, Any], np.ndarray] | None = None,
    ) -> None:
        check_video_size(width, height)
        self.path = path
        self.width, self.height, self.fps = width, height, fps
        self.camera = camera
        self.decorate = decorate
        self.annotate = annotate
        self.renderer: Any = None
        self.encoder: FrameEncoder | None = None
        self._next = 0.0

    def start(self, sim: Any) -> None:
        """Open renderer and encoder; render the initial frame."""
        import mujoco

        if mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera) < 0:
            names = [sim.model.camera(i).name for i in range(sim.model.ncam)]
            raise ConfigError(f"unknown camera {self.camera!r}; valid: {', '.join(names)}")
        self.renderer = mujoco.Renderer(sim.model, self.height, self.width)
        self.encoder = FrameEncoder(self.path, self.width, self.height, self.fps)
        self._next = 0.0
        self._frame(sim)

    def after_tick(self, sim: Any) -> None:
        """Render when simulated time reaches the next frame's instant."""
        if sim.data.time >= self._next - 1e-9:
            self._frame(sim)

    def _frame(self, sim: Any) -> None:
        assert self.renderer is not None and self.encoder is not None
        self.renderer.update_scene(sim.data, camera=self.camera)
        if self.decorate is not None:
            self.decorate(self.renderer.scene, sim)
        frame = self.renderer.render()
        if self.annotate is not None:
            frame = self.annotate(frame, sim)
        self.encoder.write(frame)
        self._next += 1.0 / self.fps

    def close(self, sim: Any, ok: bool) -> None:
        """Finish the file and free the OpenGL context."""
        del sim, ok
        if self.encoder is not None:
            self.encoder.close()
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None

    @property
    def frames(self) -> int:
        """Frames written so far."""
        return self.encoder.frames if self.encoder is not None else 0
