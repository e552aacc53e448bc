"""Headless video: offscreen MuJoCo rendering streamed to an mp4 encoder.

The pipeline (:class:`FramePipeline`) has three stages that run at the same time:

1. the caller's thread (the simulation, or the replay loop) fills an ``mjvScene`` from the
   current ``MjData`` (``mjv_updateScene``, the level of detail, the culling of what is out
   of view or under a pixel, :class:`~mjswarm.viz.quality.ViewCull`, and the overlay's
   geoms): a fraction of a millisecond at six drones;
2. a render thread, which owns the OpenGL context, draws that scene (``mjr_render``, which
   releases the GIL) and reads the pixels back into one preallocated buffer;
3. ffmpeg (the binary that ships with ``imageio-ffmpeg``), a separate process, encodes: the
   buffer is written to its pipe as is (bottom-up, as OpenGL reads it; ffmpeg flips it), so no
   frame is copied in Python unless a caption is drawn on it.

Two scenes alternate, so the simulation fills one while the other is drawn: the wall time of
a filmed run is about the larger of simulating and rendering, not their sum. The video is never
held in memory. The OpenGL backend is chosen before MuJoCo is imported
(:func:`select_gl_backend`): ``MUJOCO_GL`` if the user set it, else EGL, else OSMesa. On a
machine with a GPU and its vendor's EGL library, EGL renders on the GPU;
:func:`gl_renderer_name` says which renderer a context got.

Besides the scene's cameras, :data:`FOLLOW_CAMERA` (``follow``) is a close camera that tracks
the leader from behind (a MuJoCo tracking camera, three drone spans away, 30 deg above).
From any other camera a frame may carry an *inset* (``inset="follow"``): the follow camera's
view drawn by the render thread into a bordered corner of the same offscreen buffer
(:func:`inset_rect`) before the pixels are read back, so the swarm's video also shows the
leader as a quadrotor at no cost of an extra frame copy.
"""

from __future__ import annotations

import math
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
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


FOLLOW_CAMERA = "follow"
#: what a video's inset shows: the follow camera, or nothing (``render.inset``, ``--inset``)
INSETS = ("follow", "none")
#: blob shadows are drawn for at most this many drones per frame, the nearest to the camera
MAX_BLOB_SHADOWS = 64


def camera_names(model: Any) -> list[str]:
    """The camera names a video may use: the model's and :data:`FOLLOW_CAMERA`."""
    names = [model.camera(i).name for i in range(model.ncam)]
    return names if FOLLOW_CAMERA in names else [*names, FOLLOW_CAMERA]


def check_camera(model: Any, name: str) -> None:
    """``name`` is a camera a video may use (else a one-line ConfigError listing them)."""
    valid = camera_names(model)
    if name not in valid:
        raise ConfigError(f"unknown camera {name!r}; valid: {', '.join(valid)}")


def inset_rect(width: int, height: int) -> tuple[tuple[int, int, int, int], int]:
    """The inset's viewport in a ``width`` x ``height`` frame, and its border [px].

    The inset is a quarter of the frame's width and height (the same aspect ratio), in the
    bottom-right corner, ``width / 80`` pixels (at least 2) from the edges, with a border of
    ``width / 320`` pixels (at least 1) around it. Returns ``((left, bottom, w, h), border)``
    in OpenGL's window coordinates (origin at the bottom-left corner), the border outside
    that rectangle.
    """
    w, h = max(width // 4, 8), max(height // 4, 6)
    margin, border = max(2, width // 80), max(1, width // 320)
    return (width - margin - border - w, margin + border, w, h), border


#: the inset border's colour (RGB, 0..1): light grey, readable on sky and floor
INSET_BORDER = (0.92, 0.92, 0.92)


#: libx264's preset: ``superfast`` takes about 30 % less CPU than ``veryfast`` at the same
#: ``-crf 23`` on this project's frames, for a file about 1.7 times as large (no macroblock
#: tree, so the constant-quality rate keeps more bits: SSIM to the rendered frames 0.97
#: against 0.96)
X264_PRESET = "superfast"


class FrameEncoder:
    """Streams RGB frames into a video file through an ffmpeg process.

    Args:
        path: the file ffmpeg writes (the caller handles atomic renaming).
        width, height: frame size [px].
        fps: frames per second.
        bottom_up: frames come with their first row at the bottom (as OpenGL reads pixels);
            ffmpeg flips them, so the caller copies nothing.
    """

    def __init__(
        self, path: Path, width: int, height: int, fps: int, *, bottom_up: bool = False
    ) -> None:
        import imageio_ffmpeg

        self.frames = 0
        self.shape = (height, width, 3)
        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-vcodec",
            "rawvideo",
            "-s",
            f"{width}x{height}",
            "-pix_fmt",
            "rgb24",
            "-r",
            str(fps),
            "-i",
            "-",
            "-an",
            *(["-vf", "vflip"] if bottom_up else []),
            "-vcodec",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-preset",
            X264_PRESET,
            "-crf",
            "23",
            str(path),
        ]
        self._proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, bufsize=0
        )

    def write(self, frame: np.ndarray) -> None:
        """Encode one ``(H, W, 3)`` uint8 frame (written to the pipe without a copy)."""
        if frame.shape != self.shape or frame.dtype != np.uint8:
            raise ValueError(f"frame of shape {frame.shape} {frame.dtype}, expected {self.shape}")
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(np.ascontiguousarray(frame).data.cast("B"))
        except BrokenPipeError:
            raise OSError(f"ffmpeg stopped: {self._error()}") from None
        self.frames += 1

    def _error(self) -> str:
        self._proc.wait()
        err = self._proc.stderr.read().decode(errors="replace") if self._proc.stderr else ""
        return " ".join(err.split()) or f"exit code {self._proc.returncode}"

    def close(self) -> None:
        """Flush and finish the file."""
        if self._proc.stdin is not None and not self._proc.stdin.closed:
            try:
                self._proc.stdin.close()
            except BrokenPipeError:
                pass
        if self._proc.wait() != 0:
            raise OSError(f"ffmpeg failed: {self._error()}")


class _Follow:
    """The follow camera: a camera behind the leader, looking at it, turning with its heading.

    It is a free camera whose look-at point is set to the leader's centre of mass at every
    frame. (MuJoCo's tracking camera moves its look-at point a fifth of the way to the body
    at every ``mjv_updateCamera`` call, so what it shows would depend on how often it is
    updated: the frame rate, and whether culling updated it once more before the scene.)
    """

    def __init__(self, model: Any, leader_body: int, span: float) -> None:
        import mujoco

        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.distance = 3.0 * max(span, 0.05)
        self.cam.elevation = -30.0
        self.body = leader_body
        self.azimuth: float | None = None
        self.once_per_time = False  # turn at most once per simulated instant (the inset's)
        self._time: float | None = None

    def update(self, data: Any) -> Any:
        if self.once_per_time:
            if self._time == float(data.time):
                return self.cam
            self._time = float(data.time)
        self.cam.lookat[:] = data.subtree_com[self.body]
        v = np.asarray(data.cvel[self.body, 3:5]) if self.body < len(data.cvel) else np.zeros(2)
        q = np.asarray(data.xquat[self.body])
        yaw = math.degrees(
            math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
        )
        heading = math.degrees(math.atan2(v[1], v[0])) if np.hypot(*v) > 0.3 else yaw
        if self.azimuth is None:
            self.azimuth = heading
        else:  # turn smoothly toward the heading (shortest way round)
            delta = (heading - self.azimuth + 180.0) % 360.0 - 180.0
            self.azimuth += 0.15 * delta
        self.cam.azimuth = self.azimuth
        return self.cam


class FramePipeline:
    """Scene filling, rendering and encoding, overlapped (see the module docstring).

    Args:
        model: the simulated ``MjModel`` (not modified: a render copy is made).
        paths: one output file per encoder (``submit``'s ``out`` indexes them).
        width, height, fps: frame size [px] and rate.
        quality: a render preset or its name (:data:`~mjswarm.viz.quality.QUALITIES`).
        n_drones: number of drones (bodies ``1..N``; level of detail and colours).
        leader: the leader's index (the follow camera, its colour).
        span: a drone's size [m] (level of detail, follow distance).
        colors: ``(N, 4)`` drone colours for the canopies (``None``: the airframe's).
        annotate: optional ``f(frame, caption) -> frame`` run on each rendered (top-down)
            frame with the ``caption`` given to :meth:`submit`.
        inset: ``"follow"``: a frame from any camera but ``follow`` carries the follow
            camera's view in its corner (:func:`inset_rect`; drones and scene, no overlay);
            ``"none"`` (default): none.
    """

    SLOTS = 2

    def __init__(
        self,
        model: Any,
        paths: Sequence[Path],
        *,
        width: int,
        height: int,
        fps: int,
        quality: Any = None,
        n_drones: int = 0,
        leader: int = 0,
        span: float = 0.7,
        colors: np.ndarray | None = None,
        annotate: Callable[[np.ndarray, Any], np.ndarray] | None = None,
        max_geom: int = 10000,
        inset: str = "none",
    ) -> None:
        import mujoco

        from mjswarm.viz.quality import DroneLOD, ViewCull, render_model
        from mjswarm.viz.quality import quality as get_quality

        check_video_size(width, height)
        if inset not in INSETS:
            raise ConfigError(f"unknown inset {inset!r}; valid: {', '.join(INSETS)}")
        self.preset = get_quality(quality)
        self.width, self.height, self.fps = width, height, fps
        self.model = render_model(model, self.preset, colors=colors)
        self.n = int(n_drones)
        self.span = float(span)
        self.lod = DroneLOD(self.model, self.n, span=span, lod_px=self.preset.lod_px)
        self.cull = ViewCull(
            self.model,
            self.n,
            width=width,
            height=height,
            min_px=self.preset.cull_px,
            frustum=not (self.preset.shadows or self.preset.reflection),
        )
        self.culled = 0  # obstacle geoms left out of the last frame
        self.annotate = annotate
        self.scenes = [mujoco.MjvScene(self.model, maxgeom=max_geom) for _ in range(self.SLOTS)]
        self.option = mujoco.MjvOption()
        self.option.sitegroup[:] = 0  # sites (IMU, rotor frames) are not for videos
        self._follow = _Follow(self.model, leader + 1, span) if self.n else None
        # the inset: its own follow camera (turning once per instant, however many cameras
        # a replay films it from) and scenes, one per slot, drawn with the slot's frame
        self.inset = inset == "follow" and self.n > 0
        self.inset_rect, self.inset_border = inset_rect(width, height)
        self._inset_follow: _Follow | None = None
        self.inset_scenes: list[Any] = []
        if self.inset:
            self._inset_follow = _Follow(self.model, leader + 1, span)
            self._inset_follow.once_per_time = True
            self.inset_scenes = [
                mujoco.MjvScene(self.model, maxgeom=max_geom) for _ in range(self.SLOTS)
            ]
        self._inset_slot = False
        self._cams: dict[str, Any] = {}
        self._free: queue.Queue[int] = queue.Queue()
        for k in range(self.SLOTS):
            self._free.put(k)
        self._jobs: queue.Queue[Any] = queue.Queue()
        self._error: BaseException | None = None
        self._ready = threading.Event()
        self.frames = 0
        self.render_s = 0.0  # render thread busy time [s]
        self.renderer_name = ""
        self._t0 = time.perf_counter()
        self._slot = -1
        self.encoders: list[FrameEncoder] = []
        try:
            for p in paths:
                self.encoders.append(
                    FrameEncoder(p, width, height, fps, bottom_up=annotate is None)
                )
        except BaseException:
            self._close_encoders()
            raise
        self._thread = threading.Thread(target=self._run, name="mjswarm-render", daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._error is not None:  # no OpenGL context: the caller names what it renders
            exc, self._error = self._error, None
            self._close_encoders()
            raise exc

    # --------------------------------------------------------- caller's thread
    def camera(self, name: str) -> Any:
        """The ``MjvCamera`` for a camera name (a scene camera or ``follow``)."""
        import mujoco

        if name not in self._cams:
            cid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, name)
            if cid < 0 and not (name == FOLLOW_CAMERA and self._follow is not None):
                raise ConfigError(
                    f"unknown camera {name!r}; valid: {', '.join(camera_names(self.model))}"
                )
            if cid < 0:
                self._cams[name] = None
            else:
                cam = mujoco.MjvCamera()
                cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
                cam.fixedcamid = cid
                self._cams[name] = cam
        return self._cams[name]

    def scene(self, data: Any, camera: str, *, drone_pos: np.ndarray | None = None) -> Any:
        """Wait for a free scene, fill it from ``data`` seen from ``camera`` and return it.

        The caller may append geoms (overlay) before :meth:`submit`. With an inset and a
        camera other than ``follow``, the slot's inset scene is filled too (from the follow
        camera, with its own level of detail and culling, and no overlay).
        """
        self._raise()
        cam = self.camera(camera)
        if cam is None:
            assert self._follow is not None
            cam = self._follow.update(data)
        slot = self._free.get()
        self._raise()
        scn = self.scenes[slot]
        self._inset_slot = self.inset and camera != FOLLOW_CAMERA
        if self._inset_slot:
            assert self._inset_follow is not None
            _, _, w, h = self.inset_rect
            self._fill(
                self.inset_scenes[slot], data, self._inset_follow.update(data), w, h, drone_pos
            )
        self.culled = self._fill(scn, data, cam, self.width, self.height, drone_pos)
        self._slot = slot
        return scn

    def _fill(
        self,
        scn: Any,
        data: Any,
        cam: Any,
        width: int,
        height: int,
        drone_pos: np.ndarray | None,
    ) -> int:
        """Fill ``scn`` from ``cam`` for a view of ``width`` x ``height`` pixels: level of
        detail, culling, ``mjv_updateScene``, the preset's flags and blob shadows. Returns
        the number of obstacle geoms culled.

        Level of detail and culling set the render model's geoms for this view just before
        ``mjv_updateScene`` copies them into the scene, so the main view and the inset each
        get their own (the same :class:`DroneLOD` and :class:`ViewCull`, whose caches then
        follow the model).
        """
        import mujoco

        from mjswarm.viz.quality import add_blob_shadows, apply_flags, outside_view

        culled = 0
        if self.cull.ids.size or (self.n and (self.lod.lod_px > 0 or self.cull.frustum)):
            mujoco.mjv_updateCamera(self.model, data, cam, scn)
            self.cull.width, self.cull.height = width, height
            try:
                culled = self.cull.apply(data, scn.camera[0])
            finally:
                self.cull.width, self.cull.height = self.width, self.height
        if self.n and (self.lod.lod_px > 0 or self.cull.frustum):
            eye = 0.5 * (np.asarray(scn.camera[0].pos) + np.asarray(scn.camera[1].pos))
            fovy = (
                float(self.model.cam_fovy[cam.fixedcamid])
                if cam.type == mujoco.mjtCamera.mjCAMERA_FIXED
                else float(self.model.vis.global_.fovy)
            )
            pos = data.xpos[1 : self.n + 1] if drone_pos is None else drone_pos
            out = None
            if self.cull.frustum:  # drones wholly out of view: left out
                out = outside_view(
                    np.asarray(pos)[: self.lod.n],
                    self.lod.bound,
                    scn.camera[0],
                    width / height,
                )
            self.lod.apply(pos, eye, fovy, height, out)
        mujoco.mjv_updateScene(
            self.model, data, self.option, None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn
        )
        apply_flags(scn, self.preset)
        if self.preset.blob_shadows and self.n:
            pos = np.asarray(data.xpos[1 : self.n + 1] if drone_pos is None else drone_pos)
            if pos.shape[0] > MAX_BLOB_SHADOWS:  # the nearest to the camera only
                eye = 0.5 * (np.asarray(scn.camera[0].pos) + np.asarray(scn.camera[1].pos))
                dist = np.linalg.norm(pos - eye, axis=1)
                pos = pos[np.argpartition(dist, MAX_BLOB_SHADOWS)[:MAX_BLOB_SHADOWS]]
            add_blob_shadows(scn, pos, 0.5 * self.span)
        return culled

    def submit(self, out: int = 0, caption: Any = None) -> None:
        """Hand the scene last returned by :meth:`scene` to the renderer, for encoder ``out``."""
        slot, self._slot = self._slot, -1
        if slot < 0:
            raise RuntimeError("submit() without scene()")
        self._jobs.put((slot, out, caption, self._inset_slot))
        self.frames += 1

    def close(self) -> None:
        """Render what is queued, finish every file and free the OpenGL context."""
        if self._thread.is_alive():
            self._jobs.put(None)
            self._thread.join()
        self._close_encoders()
        self._raise()

    @property
    def fps_wall(self) -> float:
        """Frames per wall second since the pipeline opened."""
        wall = time.perf_counter() - self._t0
        return self.frames / wall if wall > 0 else float("inf")

    def _close_encoders(self) -> None:
        errors = []
        for enc in self.encoders:
            try:
                enc.close()
            except OSError as exc:
                errors.append(exc)
        self.encoders = []
        if errors and self._error is None:
            self._error = errors[0]

    def _raise(self) -> None:
        if self._error is not None:
            exc, self._error = self._error, None
            if isinstance(exc, (MjswarmError, OSError)):
                raise exc
            raise render_error(exc)

    # ------------------------------------------------------------ render thread
    def _run(self) -> None:
        import mujoco

        try:
            gl = mujoco.GLContext(self.width, self.height)
            gl.make_current()
            ctx = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, ctx)
            self.renderer_name = gl_renderer_name()
        except BaseException as exc:  # noqa: BLE001 - reported in the caller's thread
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        rect = mujoco.MjrRect(0, 0, self.width, self.height)
        left, bottom, w, h = self.inset_rect
        b = self.inset_border
        inner = mujoco.MjrRect(left, bottom, w, h)
        outer = mujoco.MjrRect(left - b, bottom - b, w + 2 * b, h + 2 * b)
        buf = np.empty((self.height, self.width, 3), dtype=np.uint8)
        try:
            while True:
                job = self._jobs.get()
                if job is None:
                    break
                slot, out, caption, with_inset = job
                if self._error is not None:
                    self._free.put(slot)
                    continue
                try:
                    t0 = time.perf_counter()
                    mujoco.mjr_render(rect, self.scenes[slot], ctx)
                    if with_inset:  # into a corner of the same buffer, before the read-back
                        mujoco.mjr_rectangle(outer, *INSET_BORDER, 1.0)
                        mujoco.mjr_render(inner, self.inset_scenes[slot], ctx)
                    mujoco.mjr_readPixels(buf, None, rect, ctx)
                    self.render_s += time.perf_counter() - t0
                    self._free.put(slot)
                    if self.annotate is not None:
                        frame = self.annotate(np.flipud(buf), caption)
                    else:
                        frame = buf
                    self.encoders[out].write(frame)
                except BaseException as exc:  # noqa: BLE001 - reported in the caller's thread
                    self._error = exc
                    self._free.put(slot)
        finally:
            ctx.free()
            gl.free()


def gl_renderer_name() -> str:
    """The current OpenGL context's renderer string (e.g. ``llvmpipe`` or a GPU's name)."""
    try:
        from OpenGL import GL

        raw = GL.glGetString(GL.GL_RENDERER)
        return raw.decode() if isinstance(raw, bytes) else str(raw or "")
    except Exception:  # noqa: BLE001 - informational only
        return ""


class VideoHook:
    """Hook that renders the run from one camera at ``fps`` into ``path``.

    Args:
        path: the temporary mp4 path being written.
        width, height: frame size [px].
        fps: frames per second of simulated time.
        camera: a camera name of the scene (``chase``, ``top``, ``overview``...) or ``follow``.
        decorate: optional ``f(renderer_scene, sim)`` adding geoms (trails, markers).
        annotate: optional ``f(frame, caption) -> frame`` drawing on the rendered image (text);
            it runs in the render thread, so it reads only ``caption``.
        caption: optional ``f(sim) -> caption``, run at the frame's instant in the
            simulation's thread, whose value ``annotate`` receives (default: ``None``).
        quality: the render preset (name or :class:`~mjswarm.viz.quality.RenderQuality`).
        colors: ``(N, 4)`` drone colours for the canopies (``None``: the airframe's).
        inset: ``"follow"``: the follow camera's view in a corner of each frame (unless
            ``camera`` is ``follow``); ``"none"`` (default): no inset.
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
        caption: Callable[[Any], Any] | None = None,
        quality: Any = None,
        colors: np.ndarray | None = None,
        inset: str = "none",
    ) -> None:
        check_video_size(width, height)
        from mjswarm.viz.quality import quality as get_quality

        if inset not in INSETS:
            raise ConfigError(f"unknown inset {inset!r}; valid: {', '.join(INSETS)}")

        self.path = path
        self.width, self.height, self.fps = width, height, fps
        self.camera = camera
        self.decorate = decorate
        self.annotate = annotate
        self.caption = caption
        self.quality = get_quality(quality)
        self.colors = colors
        self.inset = inset
        self.pipeline: FramePipeline | None = None
        self._next = 0.0
        self._frames = 0
        self.fps_wall = 0.0  # frames per wall second, once closed
        self.renderer_name = ""

    def start(self, sim: Any) -> None:
        """Open renderer and encoder; render the initial frame."""
        check_camera(sim.model, self.camera)
        self.pipeline = FramePipeline(
            sim.model,
            [self.path],
            width=self.width,
            height=self.height,
            fps=self.fps,
            quality=self.quality,
            n_drones=sim.n,
            leader=int(sim.mission.drones.leader),
            span=2.0 * float(sim.airframe.collision_radius),
            colors=self.colors,
            annotate=self.annotate,
            inset=self.inset,
        )
        self._next = 0.0
        self._frame(sim)

    def after_tick(self, sim: Any) -> None:
        """Render when simulated time reaches the next frame's instant."""
        if sim.data.time >= self._next - 1e-9:
            self._frame(sim)

    def _frame(self, sim: Any) -> None:
        assert self.pipeline is not None
        pos = getattr(sim, "pos", None)  # a hook's view has it; a bare Simulation does not
        scn = self.pipeline.scene(
            sim.data, self.camera, drone_pos=None if pos is None else np.asarray(pos)
        )
        if self.decorate is not None:
            self.decorate(scn, sim)
        caption = self.caption(sim) if self.caption is not None else None
        self.pipeline.submit(0, caption)
        self._next += 1.0 / self.fps

    def close(self, sim: Any, ok: bool) -> None:
        """Finish the file and free the OpenGL context."""
        del sim, ok
        if self.pipeline is not None:
            pipeline, self.pipeline = self.pipeline, None
            self._frames = pipeline.frames
            self.fps_wall = pipeline.fps_wall
            self.renderer_name = pipeline.renderer_name
            pipeline.close()

    @property
    def frames(self) -> int:
        """Frames rendered so far."""
        if self.pipeline is not None:
            return self.pipeline.frames
        return self._frames
