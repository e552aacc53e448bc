"""Replay a recorded run, or watch one being flown, in a web browser: MuJoCo Studio's web
viewer fed from the recording.

The server (:class:`WebReplay`) runs MuJoCo Studio's web viewer (``mujoco.studio``) with a
replay source in place of its physics: the browser renders the scene (WebAssembly and WebGL 2),
the server sends it the recorded state of one sample at a time and needs no display, GPU or
OpenGL. No physics step is taken and no controller or planner code runs: each shown state is
exactly a recorded sample, written by :func:`~mjswarm.viz.replay.apply_frame`.

- **Timeline**: the recording's samples are the viewer's history (its scrubber, the left and
  right arrow keys while paused), however long the run (Studio's own history keeps about 2,000
  physics frames): :class:`ReplaySource` announces them and answers the scrubber's requests.
- **Playback**: play, pause (space) and speed (the speed control; ``speed`` sets the start) run
  the :class:`~mjswarm.viz.replay.Playback` clock over the recorded times; a single step moves
  one sample forward; a reset goes back to ``start``; at the end playback pauses, or starts over
  with ``loop``. Edits of the state from the page (joint sliders, perturbations) are ignored.
- **Cameras**: the model's cameras (``chase`` and ``top`` follow the swarm, ``overview``) are
  in the page's camera list; the view starts on ``camera`` (default ``chase``).
- **Decorations**: the trails, drone markers and the target's ring of
  :class:`~mjswarm.viz.overlay.Overlay` (:func:`~mjswarm.viz.replay.make_overlay`), drawn for
  the shown sample as the page's extra shapes, within its budget of
  :data:`MAX_SHAPES` shapes a frame (trails are thinned first, as in a video).
- **Network**: the server listens on ``host`` (default 127.0.0.1, this machine only; the page
  has no authentication, so another address opens the replay to whoever reaches it) and
  ``port`` (``None``: the first free one of 8080-8099; 0: any free port). Page, model and state
  go through that one port, so an SSH tunnel (``ssh -L 8080:localhost:8080 host``) suffices.

- **Live**: :class:`LiveView` serves a run as it is flown (``mjswarm sim --web``): a
  simulation hook after the run's :class:`~mjswarm.io.record.Recorder` hands its new rows to
  a :class:`LiveRecording`, the timeline :class:`ReplaySource` reads (the same source as a
  replay's: the timeline grows); the view follows the newest sample (a scrub or a pause stops
  it there; played again, it plays on and follows again once it catches up); the hook holds the
  run to the wall clock at ``speed``. When the run ends the page shows all of it, paused on
  its last sample, as a replay.

Threads: Studio's viewer and web server run on daemon threads; :meth:`WebReplay.serve` runs
the replay on the calling thread until :meth:`WebReplay.close`, a ``stop`` event, or (on the
main thread) Ctrl-C. The command line (``mjswarm replay --web``) is :mod:`mjswarm.cli.replay`.
"""

from __future__ import annotations

import contextlib
import copy
import errno
import logging
import socket
import threading
import time as _time
from collections.abc import Callable, Iterator
from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np

from mjswarm.errors import ConfigError, MjswarmError

try:  # MuJoCo Studio: mujoco-studio, with mujoco-studio-wasm and websockets
    from mujoco.studio import app as studio_app
    from mujoco.studio import (
        launch_web,
        messages,
        plugin,
        sim,
        sim_history,
        viewer_protocol,
        web_viewer,
    )
    from mujoco.studio.web import web_server
except ImportError as _exc:  # pragma: no cover - part of MuJoCo's own install
    raise MjswarmError(f"the web viewer needs MuJoCo Studio (mujoco-studio): {_exc}") from None

from mjswarm.viz.replay import (
    SPEED_LIMITS,
    FrameLayout,
    Playback,
    Replay,
    _initial_camera,
    _OverlayFeed,
    _viewer_eye,
    apply_frame,
    make_overlay,
    sample_at,
)

__all__ = [
    "DEFAULT_HOST",
    "MAX_SHAPES",
    "LiveRecording",
    "LiveView",
    "ReplayDecor",
    "ReplaySource",
    "WebReplay",
    "is_loopback",
    "web_url",
]

log = logging.getLogger(__name__)

#: where the server listens unless told otherwise: this machine only
DEFAULT_HOST = "127.0.0.1"
#: ports tried in turn when none is given (Studio's own range)
DEFAULT_PORTS = range(8080, 8100)
#: extra shapes the page draws per frame (``state_payload.MAX_EXTRA_GEOMS``)
MAX_SHAPES = 1024
#: the replay's frame period on the server [s] (the page's state stream runs at 60 Hz)
FRAME_PERIOD = 1.0 / 60.0
#: radius of a trail's tube per metre of distance to the camera [m/m]: about 3 px wide in an
#: 800 px high view with a 45 degree field of view (the video's trail_width_px)
TUBE_RADIUS = 0.0016
#: the camera the view starts on when none is named (it follows the swarm)
DEFAULT_CAMERA = "chase"


def is_loopback(host: str) -> bool:
    """Whether ``host`` is an address (or name) of this machine only.

    Raises:
        ConfigError: ``host`` does not resolve.
    """
    if host == "localhost":
        return True
    try:
        infos = socket.getaddrinfo(host, None)
    except OSError as exc:
        raise ConfigError(f"--host {host!r} does not resolve: {exc.strerror or exc}") from None
    import ipaddress

    return all(ipaddress.ip_address(info[4][0]).is_loopback for info in infos)


def web_url(host: str, port: int) -> str:
    """The page's address for a server on ``host``:``port`` (any-address hosts: localhost)."""
    if host in ("", "0.0.0.0", "::"):
        host = "localhost"
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"


def bind_socket(host: str, port: int | None) -> socket.socket:
    """A TCP socket bound and listening on ``host``:``port`` (as Studio's own: a connection
    that comes before the server thread accepts waits in the queue instead of being refused).

    Args:
        host: an address or host name of this machine.
        port: the port; ``None`` tries :data:`DEFAULT_PORTS` in turn; 0 takes any free port.

    Raises:
        ConfigError: the host does not resolve, or no port could be bound (one line).
    """
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)
    except OSError as exc:
        raise ConfigError(f"--host {host!r} does not resolve: {exc.strerror or exc}") from None
    family, _, _, _, address = infos[0]
    candidates = list(DEFAULT_PORTS) if port is None else [int(port)]
    last: OSError | None = None
    for candidate in candidates:
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6 and address[0] == "::":
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        try:
            sock.bind((address[0], candidate, *address[2:]))
            sock.listen()
            return sock
        except OSError as exc:
            sock.close()
            last = exc
    reason = last.strerror if last is not None and last.strerror else str(last)
    if port is None:
        raise ConfigError(
            f"ports {candidates[0]}-{candidates[-1]} on {host} are all taken; "
            "pass --port N (0: any free port)"
        )
    if last is not None and last.errno == errno.EADDRINUSE:
        reason = "in use"
    raise ConfigError(f"cannot listen on {host} port {port}: {reason}")


# ---------------------------------------------------------------- timeline
class LiveRecording:
    """A run's recording as it grows: what the page shows of a run being flown.

    It reads like a :class:`~mjswarm.io.record.Recording` (``rec[key]``, ``arrays``,
    ``meta``) of the samples so far: the state columns (not the command columns, which the
    next tick writes) and the constants. One thread appends (:meth:`extend`, the
    simulation's), others read (the viewer's). The columns live in buffers that only grow
    (a full one is replaced by a copy of twice its size) and whose rows below :attr:`size`
    are never written again; buffers and size are published as one reference, so a reader
    sees whole rows only.

    Args:
        first: the recording of the run's first samples (``Recorder.recording()`` once the
            run has started): its meta, constants and first rows.
    """

    def __init__(self, first: Any) -> None:
        from mjswarm.io.schema import BY_NAME

        arrays = first.arrays
        self.meta: dict[str, Any] = dict(first.meta)
        series = [k for k in arrays if k in BY_NAME and BY_NAME[k].series]
        self._keys = tuple(k for k in series if not BY_NAME[k].command)
        self._constants = {k: v for k, v in arrays.items() if k not in series}
        size = int(arrays["time"].shape[0])
        self._state = (self._buffers({k: arrays[k] for k in self._keys}, size, 64), size)
        #: more samples are coming (until :meth:`finish`)
        self.growing = True

    @staticmethod
    def _buffers(rows: dict[str, np.ndarray], size: int, capacity: int) -> dict[str, np.ndarray]:
        out = {}
        for key, arr in rows.items():
            buf = np.empty((max(capacity, size), *arr.shape[1:]), dtype=arr.dtype)
            buf[:size] = arr[:size]
            out[key] = buf
        return out

    @property
    def size(self) -> int:
        """Samples so far."""
        return self._state[1]

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """Every column of the samples so far (views) and the constants."""
        buffers, size = self._state
        return {**{k: b[:size] for k, b in buffers.items()}, **self._constants}

    def __getitem__(self, key: str) -> np.ndarray:
        buffers, size = self._state
        return buffers[key][:size] if key in buffers else self._constants[key]

    def extend(self, rows: dict[str, np.ndarray]) -> None:
        """Append samples: ``rows[key]`` ``(K, ...)`` for every state column."""
        buffers, size = self._state
        stop = size + int(rows["time"].shape[0])
        if stop > buffers["time"].shape[0]:
            buffers = self._buffers(buffers, size, 2 * stop)
        for key, buf in buffers.items():
            buf[size:stop] = rows[key]
        self._state = (buffers, stop)

    def finish(self) -> None:
        """No more samples: the run has ended."""
        self.growing = False


# ------------------------------------------------------------------ plugins
UNPAUSED, PAUSED = sim.PauseState.UNPAUSED, sim.PauseState.NORMAL_PAUSED
#: above the handle's own (INTERNAL) handlers, which would step, reset or edit the state
FIRST = messages.Priority.LIBRARY
handler = messages.handler


class ReplaySource(plugin.SimPlugin):  # type: ignore[misc]
    """Sim-side plugin: the recording stands in for physics (see the module docstring)."""

    def __init__(
        self,
        rep: Replay,
        *,
        model: Any,
        start: float = 0.0,
        speed: float = 1.0,
        loop: bool = False,
        playing: bool = True,
    ) -> None:
        self.rep, self.model = rep, model
        self.data = mujoco.MjData(model)
        self.clock = Playback(self.times, start=start, speed=speed, loop=loop)
        self.clock.playing = playing
        self.sample = -1  # the sample in ``data`` (-1: none yet)
        self._wall = _time.perf_counter()
        self._sent: tuple[Any, Any] = (None, None)
        self._show(self.clock.index)

    @property
    def times(self) -> np.ndarray:
        """``(T,)`` the recorded times so far (a :class:`LiveRecording` grows)."""
        return self.rep.times

    @property
    def growing(self) -> bool:
        """Whether more samples are coming (the run is being flown)."""
        rec = self.rep.rec
        return isinstance(rec, LiveRecording) and rec.growing

    # -- what is shown
    def _show(self, k: int) -> None:
        if k != self.sample:
            apply_frame(self.model, self.data, self.rep.rec, k, layout=self.rep.layout)
            self.sample = k

    def _seek(self, k: int) -> None:
        k = int(np.clip(k, 0, self.times.shape[0] - 1))
        self.clock.t = float(self.times[k])
        self._show(k)

    def _report(self, *, force: bool = False) -> None:
        """Tell the page the timeline position and the play state, when they changed."""
        times = self.times
        size = int(times.shape[0])
        timeline = sim_history.SimHistorySnapshot(
            size=size,
            index=self.sample - (size - 1),
            head_time=float(times[-1]),
            tail_time=float(times[0]),
        )
        control = messages.StepControlSnapshot(
            pause_state=UNPAUSED if self.clock.playing else PAUSED,
            speed=100.0 * self.clock.speed,
        )
        last_timeline, last_control = (None, None) if force else self._sent
        if timeline != last_timeline:
            self.handle.send_to_viewer(timeline)
        if control != last_control:
            self.handle.send_to_viewer(control)
        self._sent = (timeline, control)

    # -- the page's requests
    @handler(priority=FIRST)
    def _on_load_model(self, _: messages.LoadModelEvent) -> bool:
        self.handle.set_model(self.model, data=self.data)  # never a dropped file
        self._report(force=True)
        return True

    @handler(priority=FIRST)
    def _on_step_control(self, event: messages.StepControlSnapshot) -> bool:
        playing = event.pause_state == UNPAUSED
        at_end = self.clock.t >= self.clock.end and not self.growing
        if playing and not self.clock.playing and at_end:
            self.clock.t = self.clock.t_start  # play at the end: from the start again
        self.clock.playing = playing
        self.clock.speed = float(np.clip(event.speed / 100.0, *SPEED_LIMITS))
        return True

    @handler(priority=FIRST)
    def _on_pause(self, event: messages.RequestPauseEvent) -> bool:
        self.clock.playing = event.pause_state == UNPAUSED
        return True

    @handler(priority=FIRST)
    def _on_single_step(self, _: messages.SingleStepEvent) -> bool:
        self.clock.playing = False
        self._seek(self.sample + 1)
        return True

    @handler(priority=FIRST)
    def _on_reset(self, _: messages.ResetEvent) -> bool:
        self.clock.t = self.clock.t_start
        self.sample = -1
        self._show(self.clock.index)
        self._sent = (None, None)  # the page forgot the timeline
        return True

    @handler(priority=FIRST)
    def _on_scrub(self, snapshot: sim_history.SimHistorySnapshot) -> bool:
        self.clock.playing = False
        # the index counts back from the newest sample the page was told of
        shown = self._sent[0]
        size = int(shown.size) if shown is not None else int(self.times.shape[0])
        self._seek(size - 1 + int(snapshot.index))
        return True

    @handler(priority=FIRST)
    def _on_state_edit(self, _: messages.StateEvent) -> bool:
        return True  # the recording is not edited

    @handler(priority=FIRST)
    def _on_perturb(self, _: messages.PerturbSnapshot) -> bool:
        return True

    # -- the loop: the clock instead of a physics step
    @handler(priority=FIRST)
    def _on_step(self, _: messages.StepEvent) -> bool:
        now = _time.perf_counter()
        if isinstance(self.rep.rec, LiveRecording):
            live = self.growing  # first: once it is false, every sample is in ``times``
            self.clock.grow(self.times, live=live)
        self.clock.advance(now - self._wall)
        self._wall = now
        self._show(self.clock.index)
        self._report()
        spare = FRAME_PERIOD - (_time.perf_counter() - now)
        if spare > 0:
            _time.sleep(spare)
        return True


def _line_to_tube(g: Any, eye: np.ndarray) -> None:
    """Turn a line geom (a trail's or a ring's segment) into a tube of the same colour.

    The page draws lines thin and without their colour; a capsule of radius
    :data:`TUBE_RADIUS` per metre of distance to ``eye`` [m] looks about as wide as the
    video's 3 px lines. A line from ``mjv_connector`` starts at ``pos`` and runs ``size[2]``
    along its frame's z axis.
    """
    start = np.array(g.pos, dtype=np.float64)
    end = start + np.asarray(g.mat, dtype=np.float64).reshape(3, 3)[:, 2] * float(g.size[2])
    radius = TUBE_RADIUS * float(np.linalg.norm(0.5 * (start + end) - eye))
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, max(radius, 1e-4), start, end)


class ReplayDecor(plugin.ViewerPlugin):  # type: ignore[misc]
    """Viewer-side plugin: the start camera and the overlay as the page's extra shapes."""

    def __init__(self, rep: Replay, *, overlay: Any = None, camera: str | None = None) -> None:
        self.rep, self.overlay, self.camera = rep, overlay, camera
        self.feed = _OverlayFeed(rep, overlay) if overlay is not None else None
        self.scene = mujoco.MjvScene(rep.model, maxgeom=MAX_SHAPES)
        self.shown = -1

    @handler(priority=messages.Priority.INTERNAL - 1)  # after the app has aligned its camera
    def _on_post_model(self, event: messages.PostModelEvent) -> None:
        if self.camera is not None:
            cid = mujoco.mj_name2id(event.model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera)
            if cid < 0:  # ``follow``: track the leader
                _initial_camera(
                    self.viewer.camera,
                    event.model,
                    event.data,
                    self.camera,
                    leader=int(self.rep.mission.drones.leader),
                    leader_span=2.0 * float(self.rep.rec["drone_radius"]),
                )
        self.shown = -1

    @handler
    def _on_update(self, _: messages.UpdateEvent) -> None:
        if self.feed is None:
            return
        viewer = self.viewer
        k = int(sample_at(self.times, float(viewer.data.time)))
        self.feed(k)
        self.scene.ngeom = 0
        eye = _viewer_eye(SimpleNamespace(cam=viewer.camera), viewer.data)
        n = self.overlay.draw(self.scene, camera_pos=eye)
        geoms = [copy.copy(self.scene.geoms[i]) for i in range(n)]
        for g in geoms:
            if g.type == mujoco.mjtGeom.mjGEOM_LINE:
                _line_to_tube(g, eye)
        viewer.extra_geoms[:] = geoms
        self.shown = k

    @property
    def times(self) -> np.ndarray:
        return self.rep.times


# ------------------------------------------------------------------- server
class WebReplay:
    """A replay served to web browsers (see the module docstring).

    Args:
        rep: the loaded replay (:func:`~mjswarm.viz.replay.load_replay`).
        host: the address to listen on (default :data:`DEFAULT_HOST`).
        port: the port (``None``: the first free one of :data:`DEFAULT_PORTS`; 0: any).
        camera: the camera the view starts on (a model camera or ``follow``; default
            ``chase`` where the model has it).
        overlay: decorations (:func:`~mjswarm.viz.replay.make_overlay`), or ``None``.
        start: playback starts (and resets to) this many seconds into the recording.
        speed: recorded seconds per wall second.
        loop: start over at the end instead of pausing.
        playing: start playing (else paused on ``start``).
        title: the page's title.

    Use as a context manager: entering starts the server (and raises ConfigError when it
    cannot listen), leaving stops it.
    """

    def __init__(
        self,
        rep: Replay,
        *,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        camera: str | None = None,
        overlay: Any = None,
        start: float = 0.0,
        speed: float = 1.0,
        loop: bool = False,
        playing: bool = True,
        title: str = "",
    ) -> None:
        self.rep = rep
        self.host, self.port = host, port
        model = copy.deepcopy(rep.model)
        if camera is None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "chase") >= 0:
            camera = DEFAULT_CAMERA
        cid = -1 if camera is None else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        model.vis.global_.cameraid = cid  # the page's home camera
        self.model = model
        self.camera = camera
        self.title = title or f"mjswarm replay: {rep.mission.name}"
        self._options: dict[str, Any] = dict(start=start, speed=speed, loop=loop, playing=playing)
        self._overlay = overlay
        self._handle: Any = None
        self._socket: socket.socket | None = None
        self.source: Any = None  # the plugins, from start(): the replay, its decorations,
        self.decor: Any = None  # Studio's app (its UI state mirrors the page's controls)
        self.app: Any = None

    # -- lifecycle
    def __enter__(self) -> WebReplay:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` the server listens on (after :meth:`start`)."""
        if self._socket is None:
            raise RuntimeError("the server has not started")
        name = self._socket.getsockname()
        return str(name[0]), int(name[1])

    @property
    def url(self) -> str:
        """The page's address."""
        return web_url(self.host, self.address[1])

    def start(self, *, timeout: float = 30.0) -> None:
        """Bind, start Studio's viewer and web server, publish the model; returns at once.

        Raises:
            ConfigError: the host or port cannot be bound.
            MjswarmError: Studio is missing or its viewer failed to start.
        """
        self.source = ReplaySource(self.rep, model=self.model, **self._options)
        self.decor = ReplayDecor(self.rep, overlay=self._overlay, camera=self.camera)
        self._socket = bind_socket(self.host, self.port)  # here: errors on this thread
        config = viewer_protocol.ViewerConfig(gfx="web", title=self.title, open_browser=False)
        self.app = studio_app.App(studio_app.Config(show_inspector=False))
        with _studio_patched(self._socket):
            handle = launch_web.launch(config, plugins=[self.app, self.source, self.decor])
            deadline = _time.monotonic() + timeout
            try:
                while self.decor._viewer is None:  # the viewer is up once it has its plugins
                    if not handle.is_running() or _time.monotonic() > deadline:
                        raise MjswarmError("the web viewer did not start")
                    _time.sleep(0.01)
            except BaseException:
                with contextlib.suppress(Exception):
                    handle.close()
                raise
        self._handle = handle
        handle.dispatch(messages.LoadModelEvent())
        log.info("web replay of %s at %s", self.rep.mission.name, self.url)

    def serve(self, stop: threading.Event | Callable[[], bool] | None = None) -> None:
        """Run the replay on this thread until the viewer closes or ``stop`` is set.

        ``stop`` is an event or a callable asked after every frame (a
        :class:`~mjswarm.cli.signals.GracefulStop`, say).
        """
        if self._handle is None:
            raise RuntimeError("start() the server first")
        handle = self._handle
        stopped = stop.is_set if isinstance(stop, threading.Event) else stop
        while handle.is_running() and not (stopped is not None and stopped()):
            handle.sync()

    def close(self) -> None:
        """Stop the server and its threads (idempotent)."""
        handle, self._handle = self._handle, None
        if handle is not None:
            handle.close()
            # Studio's viewer holds an ImGui context; collect it here, not (by chance) while a
            # later viewer of this process sets up its own, which crashes
            import gc

            del handle
            for owner in (self.app, self.decor):
                owner.viewer = None
            gc.collect()
        if self._socket is not None:
            self._socket.close()

    # -- what is shown (for tests and callers that watch)
    @property
    def sample(self) -> int:
        """The recorded sample the server shows now."""
        return int(self.source.sample)

    def viewer_state(self) -> tuple[float, np.ndarray]:
        """``(time, qpos)`` of the viewer's state, what the page is sent (copies)."""
        viewer = self.decor.viewer
        return float(viewer.data.time), np.array(viewer.data.qpos)


class LiveView:
    """Simulation hook: the run served to web browsers as it is flown (see the module docstring).

    Put it after the run's :class:`~mjswarm.io.record.Recorder` in the same hook list. When
    the run starts it starts a :class:`WebReplay` of a :class:`LiveRecording` (served on a
    thread of its own) and calls ``on_start`` with the page's address; after every tick it
    hands the recorder's new samples to that recording and, with ``speed``, waits until the
    wall clock has caught up with the simulation. When the run ends the page shows the whole
    run: serve it on with :meth:`wait`; leaving the context (or :meth:`shutdown`) stops the
    server.

    Args:
        recorder: the run's recorder (started before this hook).
        host, port, camera: as :class:`WebReplay`'s.
        overlay: :func:`~mjswarm.viz.replay.make_overlay`'s options (``trails``,
            ``markers``, ``ellipsoids``); the page draws no caption.
        speed: simulated seconds per wall second the run is held to (1: real time), also
            the page's playback speed; ``None``: as fast as it can, the page following the
            newest sample.
        on_start: called with the page's address once it is served.
    """

    def __init__(
        self,
        recorder: Any,
        *,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        camera: str | None = None,
        overlay: dict[str, bool] | None = None,
        speed: float | None = 1.0,
        on_start: Callable[[str], None] | None = None,
    ) -> None:
        self.recorder = recorder
        self.speed = speed
        self.on_start = on_start
        self._options: dict[str, Any] = dict(host=host, port=port, camera=camera)
        self._overlay = dict(overlay or {})
        self.rec: LiveRecording | None = None
        self.web: WebReplay | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._clock = (0.0, 0.0)  # (wall, simulated) times the pace counts from [s]

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    # -- the hook
    def start(self, sim: Any) -> None:
        """Serve the page of the run's first sample (the recorder has written it)."""
        self.rec = LiveRecording(self.recorder.recording())
        layout = FrameLayout.from_model(sim.model, self.rec)
        rep = Replay(rec=self.rec, model=sim.model, mission=sim.mission, layout=layout)
        web = WebReplay(
            rep,
            overlay=make_overlay(rep, **self._overlay, text=False),
            speed=1.0 if self.speed is None else self.speed,
            title=f"mjswarm sim: {sim.mission.name}",
            **self._options,
        )
        web.start()
        self.web = web
        self._thread = threading.Thread(
            target=web.serve, args=(self._stop,), name="mjswarm-web", daemon=True
        )
        self._thread.start()
        if self.on_start is not None:
            self.on_start(web.url)
        self._clock = (_time.perf_counter(), float(sim.time))

    def after_tick(self, sim: Any) -> None:
        """The new samples to the page; then, with ``speed``, keep to the wall clock."""
        self._feed()
        if self.speed is not None:
            wall, t0 = self._clock
            ahead = (float(sim.time) - t0) / self.speed - (_time.perf_counter() - wall)
            if ahead > 0:
                _time.sleep(ahead)

    def close(self, sim: Any, ok: bool) -> None:
        """The run has ended: the page shows all of it (and is still served)."""
        if self.rec is not None:
            self._feed()
            self.rec.finish()

    def _feed(self) -> None:
        """Hand the recorder's samples not yet shown to the page."""
        assert self.rec is not None, "start() first"
        k = self.recorder.samples
        if k > self.rec.size:
            self.rec.extend(self.recorder.rows(self.rec.size, k))

    # -- after the run
    @property
    def url(self) -> str:
        """The page's address (once started)."""
        if self.web is None:
            raise RuntimeError("the run has not started")
        return self.web.url

    def serving(self) -> bool:
        """Whether the page is still served."""
        return self._thread is not None and self._thread.is_alive()

    def wait(self, stop: threading.Event | Callable[[], bool]) -> None:
        """Serve the page until ``stop`` (an event or a callable, a
        :class:`~mjswarm.cli.signals.GracefulStop` say) is set or the viewer closes."""
        stopped = stop.is_set if isinstance(stop, threading.Event) else stop
        while self.serving() and not stopped():
            _time.sleep(0.05)

    def shutdown(self) -> None:
        """Stop the server and its threads (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self.web is not None:
            self.web.close()


@contextlib.contextmanager
def _studio_patched(sock: socket.socket) -> Iterator[None]:
    """Studio's viewer takes ``sock``: it would bind every interface itself.

    ``WebViewer`` calls ``web_server.bind_public_socket('::', port)``; while this is active,
    the call returns ``sock`` (bound by :func:`bind_socket`).
    """
    bind = web_server.bind_public_socket

    def take(host: str, port: int = 0) -> socket.socket:
        return sock

    web_server.bind_public_socket = take
    try:
        yield
    finally:
        web_server.bind_public_socket = bind


def _studio_print(*args: object, **_: object) -> None:
    """Studio's viewer prints (its banner, "Model changed"): to this module's log instead."""
    log.debug(" ".join(str(a) for a in args))


# the command line owns the terminal: the viewer module's own prints go to the log
setattr(web_viewer, "print", _studio_print)  # noqa: B010
