"""Replay a recorded run from its .npz alone: in MuJoCo's interactive viewer, or as a video.

The model is rebuilt from the recording's ``scene_xml`` (never from a scene file), and each shown
frame is exactly a recorded sample: :func:`apply_frame` writes the drones' recorded position,
orientation and velocity into ``qpos``/``qvel``, the obstacles', target's and swarm centroid's
recorded positions into ``mocap_pos``, then runs ``mj_forward``. No controller or planner code
runs, and no physics step is taken.

:func:`view` runs MuJoCo's interactive viewer (``mujoco.viewer.launch_passive``; the playback
loop is ours and needs a display). :func:`render_video` re-renders the run headless (EGL, else
OSMesa): frame ``f`` shows the recorded sample at or before ``start + f * speed / fps`` (the
nearest earlier one, :func:`frame_samples`), up to the end of the recording. One camera writes
the file itself; several write one file per camera, the camera's name joined to the file's stem
with an underscore (:func:`video_paths`: ``out.mp4`` with cameras ``top`` and ``chase`` gives
``out_top.mp4`` and ``out_chase.mp4``). Files are written atomically (a temporary sibling renamed
on success). The command line (``mjswarm replay``) is :mod:`mjswarm.cli.replay`.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError, MjswarmError, RecordingError

#: GLFW key codes handled by the viewer (``key_callback`` receives these).
KEY_SPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP, KEY_HOME = 32, 262, 263, 264, 265, 268
KEY_L, KEY_COMMA, KEY_PERIOD = 76, 44, 46

SCRUB_SECONDS = 5.0
TIME_TOLERANCE = 1e-6  # [s] recorded times within this of a frame's time count as at it
SPEED_LIMITS = (1.0 / 64.0, 64.0)


# ------------------------------------------------------------ pure helpers
@dataclass(frozen=True)
class FrameLayout:
    """Where a recording's arrays go in a model's ``MjData``.

    Attributes:
        qpos_adr: ``(N,)`` ``qpos`` address of each drone's free joint.
        qvel_adr: ``(N,)`` ``qvel`` address of each drone's free joint.
        obstacle_mocap: ``(M,)`` mocap index of each obstacle, in recording order.
        target_mocap: mocap index of ``target`` (-1: none).
        swarm_mocap: mocap index of ``swarm`` (the chase/top cameras' body; -1: none).
    """

    qpos_adr: np.ndarray
    qvel_adr: np.ndarray
    obstacle_mocap: np.ndarray
    target_mocap: int
    swarm_mocap: int

    @classmethod
    def from_model(cls, model: Any, rec: Any) -> FrameLayout:
        """Look the recording's drones and obstacles up by name in ``model``.

        Raises:
            RecordingError: the recording and its scene do not match.
        """
        import mujoco

        meta = rec.meta
        names = list(meta.get("drone_names") or [])
        n = rec["pos"].shape[1]
        if len(names) != n or rec["quat"].shape[1:] != (n, 4):
            raise RecordingError(
                f"recording has {n} drones in 'pos' but meta names {len(names)} "
                f"and 'quat' has shape {rec['quat'].shape}"
            )
        qpos, qvel = [], []
        for name in names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}/root")
            if jid < 0 or model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_FREE:
                raise RecordingError(f"scene_xml has no free joint {name}/root for drone {name!r}")
            qpos.append(model.jnt_qposadr[jid])
            qvel.append(model.jnt_dofadr[jid])
        obstacles = list(meta.get("obstacle_names") or [])
        m = rec["obstacle_pos"].shape[1]
        if len(obstacles) != m:
            raise RecordingError(
                f"recording has {m} obstacles in 'obstacle_pos' but meta names {len(obstacles)}"
            )
        mocap = [_mocap(model, name) for name in obstacles]
        for name, mid in zip(obstacles, mocap):
            if mid < 0:
                raise RecordingError(f"scene_xml has no mocap body {name!r} for obstacle {name!r}")
        return cls(
            qpos_adr=np.asarray(qpos, dtype=int),
            qvel_adr=np.asarray(qvel, dtype=int),
            obstacle_mocap=np.asarray(mocap, dtype=int),
            target_mocap=_mocap(model, "target"),
            swarm_mocap=_mocap(model, "swarm"),
        )


def _mocap(model: Any, name: str) -> int:
    import mujoco

    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    return int(model.body_mocapid[bid]) if bid >= 0 else -1


def apply_frame(
    model: Any, data: Any, rec: Any, k: int, *, layout: FrameLayout | None = None
) -> None:
    """Set ``data`` to recorded sample ``k`` and run ``mj_forward`` (nothing is simulated).

    Writes each drone's ``pos`` ``(3,)`` and ``quat`` ``(4,)`` into its free joint's ``qpos``,
    ``vel`` and ``omega`` into its ``qvel`` (world linear, body angular: the free joint's own
    convention, as recorded), ``obstacle_pos`` into the obstacles' ``mocap_pos``, ``target_pos``
    into the target's (when finite), the drones' centroid into ``swarm`` and ``time``.

    Args:
        model: the ``MjModel`` rebuilt from the recording's ``scene_xml``.
        data: its ``MjData`` (written).
        rec: a :class:`~mjswarm.io.record.Recording`.
        k: sample index, ``0 <= k < T``.
        layout: precomputed :class:`FrameLayout` (looked up when ``None``).
    """
    import mujoco

    lay = layout if layout is not None else FrameLayout.from_model(model, rec)
    a = rec.arrays
    pos = a["pos"][k]
    q = lay.qpos_adr[:, None]
    v = lay.qvel_adr[:, None]
    data.qpos[q + np.arange(3)] = pos
    data.qpos[q + np.arange(3, 7)] = a["quat"][k]
    data.qvel[v + np.arange(3)] = a["vel"][k]
    data.qvel[v + np.arange(3, 6)] = a["omega"][k]
    if lay.obstacle_mocap.size:
        data.mocap_pos[lay.obstacle_mocap] = a["obstacle_pos"][k]
    target = a["target_pos"][k]
    if lay.target_mocap >= 0 and np.all(np.isfinite(target)):
        data.mocap_pos[lay.target_mocap] = target
    if lay.swarm_mocap >= 0:
        data.mocap_pos[lay.swarm_mocap] = pos.mean(axis=0)
    data.time = float(a["time"][k])
    mujoco.mj_forward(model, data)


def sample_at(times: np.ndarray, t: float | np.ndarray) -> np.ndarray:
    """Index of the recorded sample at or before ``t``, clipped to ``[0, T)``.

    A sample up to :data:`TIME_TOLERANCE` after ``t`` counts as at ``t`` (recorded times are
    sums of time steps and carry rounding error).
    """
    idx = np.searchsorted(times, np.asarray(t) + TIME_TOLERANCE, side="right") - 1
    return np.clip(idx, 0, times.shape[0] - 1)


def frame_samples(
    times: np.ndarray, *, fps: float, start: float = 0.0, speed: float = 1.0
) -> np.ndarray:
    """Recorded sample shown by each video frame, shape ``(F,)``.

    Frame ``f`` is at recording time ``t0 + start + f * speed / fps`` (``t0 = times[0]``) and
    shows the sample at or before it; frames run up to the last recorded time.
    """
    t0, t1 = float(times[0]) + start, float(times[-1])
    step = speed / fps
    count = int(math.floor((t1 - t0 + TIME_TOLERANCE) / step)) + 1 if t1 >= t0 else 0
    return sample_at(times, t0 + step * np.arange(count))


def video_paths(path: str | Path, cameras: Sequence[str]) -> list[Path]:
    """Output file of each camera: ``path`` itself for one, ``STEM_CAMERA.SUFFIX`` for several."""
    p = Path(path)
    if len(cameras) == 1:
        return [p]
    return [p.with_name(f"{p.stem}_{cam}{p.suffix}") for cam in cameras]


class Playback:
    """The viewer's playback clock over recorded ``times`` (pure Python, no GUI).

    Args:
        times: ``(T,)`` recorded sample times [s].
        start: where playback starts and restarts [s after ``times[0]``].
        speed: recorded seconds per wall second.
        loop: start over at the end instead of pausing.
    """

    def __init__(
        self, times: np.ndarray, *, start: float = 0.0, speed: float = 1.0, loop: bool = False
    ) -> None:
        self.times = np.asarray(times, dtype=np.float64)
        self.t_start = float(self.times[0]) + start
        self.t = self.t_start
        self.speed = float(np.clip(speed, *SPEED_LIMITS))
        self.loop = loop
        self.playing = True
        #: samples are still coming (a run watched as it is flown): the end moves on, and a
        #: clock that reached it follows the newest sample instead of pausing
        self.live = False
        self._end_seen = self.end  # the end at the last advance

    def grow(self, times: np.ndarray, *, live: bool) -> None:
        """The recorded times now (``times`` extends the previous ones) and whether more come."""
        self.times = np.asarray(times, dtype=np.float64)
        self.live = live

    @property
    def end(self) -> float:
        """Last recorded time [s]."""
        return float(self.times[-1])

    @property
    def index(self) -> int:
        """The sample shown now."""
        return int(sample_at(self.times, self.t))

    def advance(self, wall_dt: float) -> None:
        """Move the clock by ``wall_dt`` wall seconds (when playing).

        :attr:`live`: a clock that showed the newest sample at the last advance shows the
        newest one again (however fast the samples come); one behind it plays on at
        :attr:`speed` and stops at the end, still playing.
        """
        at_head = self.t >= self._end_seen
        self._end_seen = self.end
        if not self.playing:
            return
        if self.live and at_head:
            self.t = self.end
            return
        self.t += wall_dt * self.speed
        if self.t > self.end:
            if self.live:
                self.t = self.end
            elif self.loop:
                self.t = self.t_start
            else:
                self.t = self.end
                self.playing = False

    def key(self, code: int) -> None:
        """Apply one key press (GLFW key code; unknown keys are ignored)."""
        if code == KEY_SPACE:
            if not self.playing and self.t >= self.end:
                self.t = self.t_start
            self.playing = not self.playing
        elif code in (KEY_RIGHT, KEY_LEFT) and not self.playing:
            k = self.index + (1 if code == KEY_RIGHT else -1)
            self.t = float(self.times[int(np.clip(k, 0, self.times.shape[0] - 1))])
        elif code == KEY_UP:
            self.speed = min(self.speed * 2.0, SPEED_LIMITS[1])
        elif code == KEY_DOWN:
            self.speed = max(self.speed / 2.0, SPEED_LIMITS[0])
        elif code == KEY_HOME:
            self.t = self.t_start
        elif code == KEY_L:
            self.loop = not self.loop
        elif code in (KEY_COMMA, KEY_PERIOD):
            step = SCRUB_SECONDS if code == KEY_PERIOD else -SCRUB_SECONDS
            self.t = float(np.clip(self.t + step, self.times[0], self.end))

    def status(self) -> str:
        """One line: time, speed and state."""
        state = "playing" if self.playing else "paused"
        loop = ", loop" if self.loop else ""
        now, length = self.t - self.times[0], self.end - self.times[0]
        return f"t = {now:.2f} / {length:.2f} s  x{self.speed:g}  {state}{loop}"


# --------------------------------------------------------------- loading
@dataclass(frozen=True)
class Replay:
    """A recording with its model rebuilt from ``scene_xml``."""

    rec: Any
    model: Any
    mission: Any
    layout: FrameLayout

    @property
    def times(self) -> np.ndarray:
        """``(T,)`` recorded times [s]."""
        return np.asarray(self.rec["time"])


def rebuild_scene(rec: Any, path: str | Path) -> tuple[Any, Any]:
    """``(model, mission)`` compiled from a recording's ``scene_xml``, checked against its arrays.

    Raises:
        RecordingError: no samples, no scene, or a scene with other drones or obstacles.
        SceneError: ``scene_xml`` is not a valid mjswarm scene.
    """
    from mjswarm.scene.builder import model_from_xml

    if rec["time"].shape[0] == 0:
        raise RecordingError(f"{path}: the recording has no samples")
    xml = str(rec["scene_xml"])
    if not xml.strip():
        raise RecordingError(f"{path}: 'scene_xml' is empty, the run cannot be replayed")
    model, mission = model_from_xml(xml, origin=f"{path} (scene_xml)")
    n, m = rec["pos"].shape[1], rec["obstacle_pos"].shape[1]
    if mission.drones.n != n or len(mission.obstacles) != m:
        raise RecordingError(
            f"{path}: scene_xml has {mission.drones.n} drones and {len(mission.obstacles)} "
            f"obstacles, the recorded arrays {n} and {m}"
        )
    return model, mission


def load_replay(path: str | Path) -> Replay:
    """Load and check a recording and rebuild its model (MuJoCo is imported here)."""
    from mjswarm.io.record import load_recording

    rec = load_recording(path)
    model, mission = rebuild_scene(rec, path)
    return Replay(rec=rec, model=model, mission=mission, layout=FrameLayout.from_model(model, rec))


def make_overlay(
    rep: Replay,
    *,
    trails: bool = True,
    markers: bool = True,
    ellipsoids: bool = False,
    text: bool = False,
) -> Any:
    """The :class:`~mjswarm.viz.overlay.Overlay` drawing what is asked, or ``None`` for nothing.

    Args:
        rep: the loaded replay.
        trails: each drone's fading trail.
        markers: a marker on each drone and the target's ring.
        ellipsoids: each drone's repulsion ellipsoid.
        text: the caption (time, slot error, clearance).
    """
    if not (trails or markers or ellipsoids or text):
        return None
    from mjswarm.viz.overlay import Overlay, apf_settings_from

    meta = rep.rec.meta
    return Overlay(
        rep.rec["pos"].shape[1],
        leader=int(meta.get("leader_index", 0)),
        drone_radius=float(rep.rec["drone_radius"]),
        trails=trails,
        markers=markers,
        target=markers,
        ellipsoids=ellipsoids,
        text=text,
        apf=apf_settings_from(rep.mission.apf_settings, _recorded_field(meta)),
        title=str(meta.get("mission", "")),
    )


def slot_errors(rec: Any) -> np.ndarray:
    """``(T, N)`` distance of each drone to its formation slot [m], as the metrics define it.

    The slot is the leader's position plus the drone's offset turned by the leader's recorded
    yaw reference (its attitude's yaw when the recording has no references).
    """
    from mjswarm.io.metrics import formation_yaw, slot_positions

    a, meta = rec.arrays, rec.meta
    leader = int(meta.get("leader_index", 0))
    offsets = np.asarray(meta["formation_offsets"], dtype=np.float64)
    yaw = formation_yaw(a, leader)  # the final row has no reference: the previous row's
    pos = np.asarray(a["pos"], dtype=np.float64)
    return np.linalg.norm(pos - slot_positions(pos, yaw, offsets, leader), axis=-1)


class _OverlayFeed:
    """Feeds an overlay the recorded state of sample ``k`` (trails from the recording)."""

    def __init__(self, rep: Replay, overlay: Any) -> None:
        self.rep, self.overlay = rep, overlay
        # the caption's (its only reader); a recording that still grows has no caption
        caption = bool(overlay.text) and "formation_offsets" in rep.rec.meta
        self.slot_error = slot_errors(rep.rec) if caption else None

    def __call__(self, k: int) -> None:
        a, ov = self.rep.rec.arrays, self.overlay
        times = a["time"]
        first = int(sample_at(times, times[k] - ov.trail_seconds))
        ov.set_history(times[first : k + 1], a["pos"][first : k + 1])
        ov.update(
            float(times[k]),
            a["pos"][k],
            vel=a["vel"][k],
            target_pos=a["target_pos"][k],
            obstacle_pos=a["obstacle_pos"][k],
            obstacle_vel=a["obstacle_vel"][k],
            obstacle_radius=a["obstacle_radius"],
            slot_error=None if self.slot_error is None else self.slot_error[k],
            clearance=a["clearance"][k] if "clearance" in a else None,
        )


def check_cameras(model: Any, names: Sequence[str]) -> None:
    """Every name is a camera of ``model`` or ``follow``, no name twice (else ConfigError)."""
    from mjswarm.viz.video import check_camera

    for name in names:
        check_camera(model, name)
    if len(set(names)) < len(names):
        raise ConfigError(f"--camera names must differ, got {', '.join(names)}")


def check_start(rep: Replay, start: float) -> None:
    """``start`` [s] is within the recording (else ConfigError)."""
    length = float(rep.times[-1] - rep.times[0])
    if start > length + 1e-9:
        raise ConfigError(f"--start {start:g} s is past the end of the recording ({length:.2f} s)")


# ------------------------------------------------------------------ video
def render_video(
    rep: Replay,
    paths: Sequence[Path],
    cameras: Sequence[str],
    samples: np.ndarray,
    *,
    width: int,
    height: int,
    fps: int,
    overlay: Any = None,
    quality: Any = None,
    stats: dict[str, Any] | None = None,
    inset: str = "none",
) -> int:
    """Render recorded ``samples`` from each camera into its file; returns frames rendered.

    Each file is written to a temporary sibling and renamed when every file is complete.
    Applying a sample and filling its scene overlap with drawing the previous frame and
    encoding (:class:`~mjswarm.viz.video.FramePipeline`). ``quality`` is the render preset
    (name; default ``normal``); ``inset`` ``"follow"`` draws the follow camera's view in a
    corner of every other camera's frames (``"none"``: no inset); ``stats``, when given,
    receives the renderer's name and the render thread's busy seconds.
    """
    import contextlib

    import mujoco

    from mjswarm.io.atomic import atomic_path
    from mjswarm.viz.video import FOLLOW_CAMERA, FramePipeline, render_error

    model = rep.model
    data = mujoco.MjData(model)
    feed = _OverlayFeed(rep, overlay) if overlay is not None else None
    n = int(rep.rec["pos"].shape[1])
    leader = int(rep.mission.drones.leader)
    radius = float(rep.rec["drone_radius"])
    colors = overlay.colors if overlay is not None else None
    if colors is None:
        from mjswarm.viz.overlay import drone_colors

        colors = drone_colors(n, leader)
    annotate = overlay.annotate if overlay is not None and overlay.text else None
    rendered = 0
    with contextlib.ExitStack() as stack:
        tmps = [stack.enter_context(atomic_path(p)) for p in paths]
        try:
            pipe = FramePipeline(
                model,
                tmps,
                width=width,
                height=height,
                fps=fps,
                quality=quality,
                n_drones=n,
                leader=leader,
                span=2.0 * radius,
                colors=colors,
                annotate=annotate,
                inset=inset,
            )
        except MjswarmError:
            raise
        except Exception as exc:  # no display, no OpenGL library, a refused context...
            raise render_error(exc) from None
        try:
            for k in samples:
                apply_frame(model, data, rep.rec, int(k), layout=rep.layout)
                if feed is not None:
                    feed(int(k))
                for out, cam in enumerate(cameras):
                    scn = pipe.scene(data, cam, drone_pos=rep.rec["pos"][int(k)])
                    if overlay is not None:  # the follow camera's drone without its marker
                        hide = (leader,) if cam == FOLLOW_CAMERA else ()
                        overlay.draw(scn, frame_height=height, hide_markers=hide)
                    pipe.submit(out, overlay.caption() if annotate is not None else None)
                    rendered += 1
        finally:
            pipe.close()  # before the renames (the ExitStack's, on the way out)
        if stats is not None:
            stats.update(renderer=pipe.renderer_name, render_s=pipe.render_s)
    return rendered


# ----------------------------------------------------------------- viewer
def viewer_module() -> Any:
    """``mujoco.viewer``, once it is known that it can open a window.

    Raises:
        ConfigError: on Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY``.
        MjswarmError: the viewer cannot be imported.
    """
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise ConfigError(
            "the interactive viewer needs a display (DISPLAY is not set); "
            "use --video F to render headless"
        )
    try:
        import mujoco.viewer
    except (ImportError, RuntimeError) as exc:
        raise MjswarmError(f"the interactive viewer is not available: {exc}") from None
    return mujoco.viewer


@dataclass(frozen=True)
class Viewed:
    """What :func:`view` showed: ``frames`` synced to the window, up to recording time ``t``."""

    frames: int
    t: float


def view(
    rep: Replay,
    *,
    viewer: Any,
    overlay: Any = None,
    camera: str | None = None,
    start: float = 0.0,
    speed: float = 1.0,
    loop: bool = False,
    max_frames: int | None = None,
) -> Viewed:
    """The viewer loop: keys, clock, recorded frame, sync, at most ~60 frames/s.

    Args:
        rep: the loaded replay.
        viewer: ``mujoco.viewer`` (:func:`viewer_module`) or a stand-in with ``launch_passive``.
        overlay: decorations (:func:`make_overlay`), or ``None``.
        camera: start on this camera (``None``: a free camera following the swarm).
        start: playback starts (and restarts) this many seconds into the recording.
        speed: recorded seconds per wall second.
        loop: start over at the end instead of pausing.
        max_frames: close after this many frames (``None``: when the window closes).
    """
    import queue

    import mujoco

    model, data = rep.model, mujoco.MjData(rep.model)
    clock = Playback(rep.times, start=start, speed=speed, loop=loop)
    keys: queue.SimpleQueue[int] = queue.SimpleQueue()
    feed = _OverlayFeed(rep, overlay) if overlay is not None else None
    apply_frame(model, data, rep.rec, clock.index, layout=rep.layout)
    before = set(threading.enumerate())
    try:
        handle = viewer.launch_passive(
            model, data, key_callback=keys.put, show_left_ui=False, show_right_ui=False
        )
    except Exception as exc:  # noqa: BLE001 - GLFW/GL failures surface as assorted types
        raise MjswarmError(
            f"cannot open the interactive viewer: {' '.join(str(exc).split())}"
        ) from None
    # The viewer renders on its own thread, which close() only asks to stop. Exiting before it
    # has stopped lets GLFW's atexit terminate() pull the window from under it (X errors,
    # segfaults): wait for it.
    gui_threads = [t for t in threading.enumerate() if t not in before]
    try:
        frames = _play(handle, rep, data, clock, keys, feed, overlay, camera, max_frames)
    finally:
        handle.close()
        for thread in gui_threads:
            thread.join(timeout=10.0)
    return Viewed(frames=frames, t=clock.t)


def _play(
    handle: Any,
    rep: Replay,
    data: Any,
    clock: Playback,
    keys: Any,
    feed: _OverlayFeed | None,
    overlay: Any,
    camera: str | None,
    max_frames: int | None,
) -> int:
    """The loop of :func:`view` until the window closes or ``--max-frames``; frames shown."""
    import mujoco

    model = rep.model
    frames = 0
    with handle as v:
        with v.lock():
            _initial_camera(
                v.cam,
                model,
                data,
                camera,
                leader=int(rep.mission.drones.leader),
                leader_span=2.0 * float(rep.rec["drone_radius"]),
            )
        followed = _centroid(data, model)
        last = _time.perf_counter()
        while v.is_running():
            while not keys.empty():
                clock.key(keys.get())
            now = _time.perf_counter()
            clock.advance(now - last)
            last = now
            k = clock.index
            with v.lock():
                apply_frame(model, data, rep.rec, k, layout=rep.layout)
                centre = _centroid(data, model)
                if v.cam.type == mujoco.mjtCamera.mjCAMERA_FREE:
                    v.cam.lookat[:] = np.asarray(v.cam.lookat) + (centre - followed)
                followed = centre
                if feed is not None:
                    feed(k)
                    v.user_scn.ngeom = 0
                    overlay.draw(v.user_scn, camera_pos=_viewer_eye(v, data))
            texts = [(None, None, clock.status(), None)]
            if overlay is not None and overlay.text:
                corner = mujoco.mjtGridPos.mjGRID_BOTTOMLEFT
                texts.append((None, corner, "\n".join(overlay.caption()), None))
            v.set_texts(texts)
            v.sync()
            frames += 1
            if max_frames and frames >= max_frames:
                break
            spare = 1.0 / 60.0 - (_time.perf_counter() - now)
            if spare > 0:
                _time.sleep(spare)
    return frames


def _initial_camera(
    cam: Any, model: Any, data: Any, name: str | None, leader: int = 0, leader_span: float = 0.0
) -> None:
    """Start on the named camera, else follow the swarm from the ``chase`` camera's angle.

    The free camera starts on the swarm's centroid; the loop then moves its ``lookat`` with the
    centroid (:func:`view`), which leaves rotating, zooming and panning to the mouse.
    """
    import mujoco

    cid = -1 if name is None else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cid >= 0:
        cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        cam.fixedcamid = cid
        return
    if name is not None:  # ``follow``: track the leader (drone i is body i + 1), close by
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = leader + 1
        cam.distance = 3.0 * leader_span if leader_span > 0 else 2.0
        cam.elevation = -30.0
        return
    chase = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "chase")
    offset = np.array(model.cam_pos[chase]) if chase >= 0 else np.array([-1.0, -0.3, 0.7])
    dist = float(np.linalg.norm(offset))
    fwd = -offset / dist if dist > 0 else np.array([1.0, 0.0, -0.5])
    cam.azimuth = float(np.rad2deg(np.arctan2(fwd[1], fwd[0])))
    cam.elevation = float(np.rad2deg(np.arcsin(np.clip(fwd[2], -1.0, 1.0))))
    cam.distance = dist if chase >= 0 else 0.5 * float(model.stat.extent)
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = _centroid(data, model)


def _centroid(data: Any, model: Any) -> np.ndarray:
    """Where the ``swarm`` body is (the drones' centroid), else the mean body position."""
    import mujoco

    swarm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "swarm")
    return np.array(data.xpos[swarm] if swarm >= 0 else data.xpos[1:].mean(axis=0))


def _viewer_eye(v: Any, data: Any) -> np.ndarray:
    """Position [m] of the viewer's camera (free/tracking: from lookat, distance, angles)."""
    import mujoco

    cam = v.cam
    if cam.type == mujoco.mjtCamera.mjCAMERA_FIXED and cam.fixedcamid >= 0:
        return np.array(data.cam_xpos[cam.fixedcamid])
    az, el = np.deg2rad(cam.azimuth), np.deg2rad(cam.elevation)
    fwd = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return np.asarray(cam.lookat, dtype=np.float64) - cam.distance * fwd


def _recorded_field(meta: dict[str, Any]) -> str | None:
    """The potential field the run flew with, from its ``meta`` (None: the mission's)."""
    apf = meta.get("apf")
    if isinstance(apf, dict):
        field = apf.get("field")
        return field if isinstance(field, str) else None
    return apf if isinstance(apf, str) else None
