"""The browser replay (``mjswarm replay --web``): the timeline, the page in a real browser, the CLI.

The page is loaded in headless Chromium (Debian's ``chromium-headless-shell`` or ``chromium``,
software WebGL through SwiftShader) driven over the Chrome DevTools protocol; without a browser
those tests are skipped, unless ``MJSWARM_REQUIRE_BROWSER=1`` (CI), where they fail. The other
tests drive the server the way the page's controls do (the messages its scrubber, play button
and step buttons send) and need no browser.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from mjswarm.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"
BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
#: a recording longer than the 2,000 frames Studio's own history keeps
LONG_SECONDS = 25.0


# ------------------------------------------------------------------ fixtures
def _record(path: Path, seconds: float) -> Path:
    assert main(["sim", str(TINY), "--duration", str(seconds), "--out", str(path), "-q"]) == 0
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _record(tmp_path_factory.mktemp("web") / "tiny.npz", 1.0)


@pytest.fixture(scope="module")
def replay(recording: Path) -> Any:
    from mjswarm.viz.replay import load_replay

    return load_replay(recording)


@contextlib.contextmanager
def served(rep: Any, **options: Any) -> Iterator[Any]:
    """A :class:`WebReplay` of ``rep`` on a free port, its loop on a thread."""
    from mjswarm.viz.web import WebReplay

    web = WebReplay(rep, port=0, **options)
    web.start()
    stop = threading.Event()
    loop = threading.Thread(target=web.serve, args=(stop,), daemon=True)
    loop.start()
    try:
        yield web
    finally:
        stop.set()
        loop.join(timeout=30)
        web.close()
    assert not loop.is_alive()


def wait_for(check: Callable[[], bool], timeout: float = 30.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not check():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what or check}")
        time.sleep(0.02)


def recorded_qpos(rep: Any, k: int) -> np.ndarray:
    """The drones' free-joint ``qpos`` ``(N, 7)`` (position, wxyz) of recorded sample ``k``."""
    a = rep.rec.arrays
    return np.concatenate([a["pos"][k], a["quat"][k]], axis=1)


def drones_qpos(rep: Any, qpos: np.ndarray) -> np.ndarray:
    """The drones' free-joint ``qpos`` ``(N, 7)`` out of a model's full ``qpos``."""
    return qpos[rep.layout.qpos_adr[:, None] + np.arange(7)]


def shows_sample(web: Any, rep: Any, k: int) -> bool:
    """The viewer's state (what the page is sent) is recorded sample ``k``, exactly."""
    t, qpos = web.viewer_state()
    if qpos.shape != (web.model.nq,):  # the viewer has not got the model yet
        return False
    return t == float(rep.times[k]) and np.array_equal(
        drones_qpos(rep, qpos), recorded_qpos(rep, k)
    )


def timeline_at(web: Any, index: int) -> bool:
    """The page's timeline (Studio's app, which draws it) is at ``index`` (0: the last sample)."""
    return bool(web.app.ux_state.history_index == index)


def to_server(web: Any, message: Any) -> None:
    """Send ``message`` from the viewer to the replay, as the page's controls do."""
    web.decor.viewer.send_to_sim(message)


# ------------------------------------------------------- the timeline, no browser
def test_scrub_shows_the_recorded_sample(replay: Any) -> None:
    from mujoco.studio.sim_history import SimHistorySnapshot

    size = replay.times.shape[0]
    with served(replay, playing=False, start=0.5) as web:
        start = int(round(0.5 / float(replay.times[1] - replay.times[0])))
        wait_for(lambda: shows_sample(web, replay, start), what="the start sample")
        # the page's timeline is the recording's: one entry per sample, at the start one
        wait_for(lambda: web.app.ux_state.history_size == size, what="the timeline")
        assert web.app.ux_state.history_index == start - (size - 1)
        for k in (7, size - 1, 0, 63):
            to_server(web, SimHistorySnapshot(index=k - (size - 1)))
            wait_for(partial(shows_sample, web, replay, k), what=f"sample {k}")
            assert web.sample == k
            wait_for(partial(timeline_at, web, k - (size - 1)), what="the timeline")


def test_the_whole_of_a_long_recording_scrubs(tmp_path: Path) -> None:
    from mujoco.studio.sim_history import SimHistorySnapshot

    from mjswarm.viz.replay import load_replay

    rep = load_replay(_record(tmp_path / "long.npz", LONG_SECONDS))
    size = rep.times.shape[0]
    assert size > 2000  # more than Studio's own history holds
    with served(rep, playing=False) as web:
        wait_for(lambda: web.app.ux_state.history_size == size, what="the timeline")
        for k in (3, size - 2, 1500):
            to_server(web, SimHistorySnapshot(index=k - (size - 1)))
            wait_for(partial(shows_sample, web, rep, k), what=f"sample {k}")


def test_play_pause_step_and_reset_move_through_recorded_samples(replay: Any) -> None:
    from mujoco.studio import messages, sim

    times = replay.times
    with served(replay, playing=True, speed=0.25) as web:
        wait_for(lambda: web.sample >= 5, what="playback")
        paused = messages.StepControlSnapshot(pause_state=sim.PauseState.NORMAL_PAUSED)
        to_server(web, paused)
        wait_for(lambda: web.source.clock.playing is False, what="the pause")
        k = web.sample
        time.sleep(0.3)
        assert web.sample == k  # paused: nothing moves
        wait_for(lambda: shows_sample(web, replay, k), what="the paused sample")
        to_server(web, messages.SingleStepEvent())
        wait_for(lambda: shows_sample(web, replay, k + 1), what="one step")
        to_server(web, messages.ResetEvent())
        wait_for(lambda: shows_sample(web, replay, 0), what="the reset")
        # the speed control: x64 plays the rest of the 1 s recording within a wall second
        fast = messages.StepControlSnapshot(pause_state=sim.PauseState.UNPAUSED, speed=6400.0)
        to_server(web, fast)
        wait_for(lambda: web.sample == times.shape[0] - 1, timeout=10.0, what="the end")
        wait_for(lambda: web.source.clock.playing is False, what="pause at the end")
        wait_for(lambda: shows_sample(web, replay, times.shape[0] - 1), what="the last sample")


def test_state_edits_from_the_page_are_ignored(replay: Any) -> None:
    import mujoco
    from mujoco.studio import messages

    with served(replay, playing=False) as web:
        wait_for(lambda: shows_sample(web, replay, 0), what="the first sample")
        model = web.model
        data = mujoco.MjData(model)
        sig = int(mujoco.mjtState.mjSTATE_QPOS)
        edit = messages.StateEvent.from_data(model, data, sig)  # every drone at the origin
        to_server(web, edit)
        to_server(web, messages.SingleStepEvent())  # a later message: the edit came first
        wait_for(lambda: shows_sample(web, replay, 1), what="the step")


def test_decorations_are_the_recorded_samples(tmp_path: Path) -> None:
    import mujoco
    from mujoco.studio import messages

    from mjswarm.viz.replay import apply_frame, load_replay, make_overlay
    from mjswarm.viz.web import MAX_SHAPES, ReplayDecor

    rep = load_replay(_record(tmp_path / "ten.npz", 10.0))
    k = rep.times.shape[0] - 1
    data = mujoco.MjData(rep.model)
    apply_frame(rep.model, data, rep.rec, k, layout=rep.layout)
    overlay = make_overlay(rep)
    colours = overlay.colors[:, :3]  # the drones'; the target's and leader's rings differ
    decor = ReplayDecor(rep, overlay=overlay)
    viewer = SimpleNamespace(data=data, camera=mujoco.MjvCamera(), extra_geoms=[])
    decor.viewer = viewer
    decor._on_update(messages.UpdateEvent())
    geoms = viewer.extra_geoms
    assert 0 < len(geoms) <= MAX_SHAPES
    spheres = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE]
    tubes = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_CAPSULE]  # trails, rings
    pos = rep.rec["pos"][k]
    assert len(spheres) == pos.shape[0]  # one marker a drone, on the recorded position
    np.testing.assert_allclose([g.pos for g in spheres], pos, atol=1e-5)  # float32 geoms
    assert not any(g.type == mujoco.mjtGeom.mjGEOM_LINE for g in geoms)
    # a capsule is centred on its segment: each drone's trail ends half a segment behind it,
    # the trail's points (10 a second) on recorded positions of the last 15 s
    a = rep.rec.arrays
    past = a["pos"][(a["time"] >= a["time"][k] - 15.0 - 1e-9)].reshape(-1, 3)
    trails = [g for g in tubes if np.any(np.all(np.abs(colours - g.rgba[:3]) < 1e-6, axis=1))]
    assert len(trails) >= 3 * 10
    for g in trails:
        axis = np.asarray(g.mat).reshape(3, 3)[:, 2] * g.size[2]  # half-length
        for end in (g.pos - axis, g.pos + axis):
            assert np.min(np.linalg.norm(past - end, axis=1)) < 1e-4


def test_listens_on_loopback_and_serves_the_page(replay: Any) -> None:
    with served(replay, playing=False) as web:
        host, port = web.address
        assert host == "127.0.0.1"
        assert web.url == f"http://127.0.0.1:{port}/"
        with urllib.request.urlopen(web.url, timeout=30) as page:
            assert page.status == 200
            assert b"<html" in page.read().lower()


def test_a_taken_port_is_a_config_error(replay: Any) -> None:
    from mjswarm.errors import ConfigError
    from mjswarm.viz.web import WebReplay

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        with pytest.raises(ConfigError, match=f"port {port}: in use"):
            WebReplay(replay, port=port).start()


# ------------------------------------------------------------------- the CLI
def _cli(*argv: str, **kwargs: Any) -> subprocess.Popen[str]:
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    )
    return subprocess.Popen(
        [sys.executable, "-m", "mjswarm.cli", *argv],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def test_cli_prints_the_url_and_stops_on_ctrl_c(recording: Path) -> None:
    proc = _cli("replay", str(recording), "--web", "--port", "0")
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert match, line
        with urllib.request.urlopen(match.group(0), timeout=30) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--video", "x.mp4"], "--web and --video"),
        (["--camera", "nowhere"], "unknown camera 'nowhere'"),
        (["--start", "99"], "past the end"),
    ],
)
def test_cli_bad_input_is_one_line(recording: Path, extra: list[str], message: str) -> None:
    proc = _cli("replay", str(recording), "--web", "--port", "0", *extra)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, out + err
    assert err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize("command", ["replay", "sim"])
def test_cli_other_hosts_warn(command: str, request: pytest.FixtureRequest) -> None:
    what = str(request.getfixturevalue("recording")) if command == "replay" else str(TINY)
    with socket.socket() as taken:  # the port is taken: the warning, then the error, exit 2
        taken.bind(("0.0.0.0", 0))
        port = taken.getsockname()[1]
        proc = _cli(command, what, "--web", "--host", "0.0.0.0", "--port", str(port))
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, out + err
    lines = err.splitlines()
    assert len(lines) == 2 and "warning" in lines[0] and "no authentication" in lines[0], err
    assert f"can watch the {'replay' if command == 'replay' else 'run'}" in lines[0]
    assert f"port {port}: in use" in lines[1] and out == ""


# --------------------------------------------------------------- the browser
def _browser() -> str:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    message = (
        f"no headless browser on PATH ({', '.join(BROWSERS)}; Debian: chromium-headless-shell)"
    )
    if os.environ.get("MJSWARM_REQUIRE_BROWSER") == "1":
        pytest.fail(f"MJSWARM_REQUIRE_BROWSER=1 but {message}")
    pytest.skip(message)


class DevTools:
    """A page of a headless Chromium, driven over the DevTools protocol (its websocket)."""

    def __init__(self, browser: str, profile: Path, width: int = 560, height: int = 360) -> None:
        self.proc = subprocess.Popen(
            [
                browser,
                "--headless",
                "--no-sandbox",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--remote-debugging-port=0",
                f"--user-data-dir={profile}",
                f"--window-size={width},{height}",
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            # a group of its own: Debian's chromium-headless-shell is a shell script that runs
            # the browser as its child, which outlives a signal to the script alone
            start_new_session=True,
        )
        assert self.proc.stderr is not None
        port = None
        for line in self.proc.stderr:  # "DevTools listening on ws://127.0.0.1:PORT/..."
            match = re.search(r"ws://[^:/]+:(\d+)/", line)
            if match:
                port = match.group(1)
                break
        assert port, "the browser printed no DevTools address"
        threading.Thread(target=self.proc.stderr.read, daemon=True).start()  # drain
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=30) as r:
            page = next(t for t in json.load(r) if t["type"] == "page")
        from websockets.sync.client import connect

        self._stack = contextlib.ExitStack()
        self.ws = self._stack.enter_context(
            connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=30)
        )
        self._id = 0

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv(timeout=600))
            if reply.get("id") == self._id:
                assert "error" not in reply, reply
                return dict(reply["result"])

    def screenshot(self) -> np.ndarray:
        """The page as an ``(H, W, 3)`` uint8 RGB array."""
        from PIL import Image

        png = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def key(self, name: str, code: int) -> None:
        """Press and release a key (DOM ``key``/``code`` ``name``, Windows key code ``code``)."""
        for kind in ("rawKeyDown", "keyUp"):
            self.call(
                "Input.dispatchKeyEvent",
                type=kind,
                key=name,
                code=name,
                windowsVirtualKeyCode=code,
                nativeVirtualKeyCode=code,
            )

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._stack.close()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGTERM)  # the script, the browser and its helpers
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)


def floor_pixels(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the floor's colour: its checker texture's order of channels, green > red >
    blue (0.36 > 0.32 > 0.30 and 0.44 > 0.40 > 0.37), a greyish green, neither dark nor white."""
    r, g, b = (rgb[..., c].astype(int) for c in range(3))
    return (g > r) & (r > b) & (g - b < 40) & (g > 60) & (g < 250)


def magenta_pixels(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the leader's colour (``LEADER_RGB``, magenta): red and blue well above green."""
    r, g, b = (rgb[..., c].astype(int) for c in range(3))
    return (r - g > 80) & (b - g > 60)


def assert_shows_the_scene(page: DevTools, path: Path) -> tuple[int, int]:
    """Wait until the page has drawn the scene, its user interface and the decorations, then
    check its 3-D view: the floor and the leader's magenta marker. Returns its ``(H, W)``;
    the last screenshot is saved to ``path`` (for a look when this fails)."""
    deadline = time.monotonic() + 300
    while True:
        time.sleep(3.0)
        shot = page.screenshot()
        h, w, _ = shot.shape
        view = shot[h // 10 : 8 * h // 10, w // 4 :]  # the 3-D view, right of the panel
        drawn = floor_pixels(view).mean() > 0.2 and magenta_pixels(view).sum() > 50
        if drawn or time.monotonic() > deadline:
            break
    from PIL import Image

    Image.fromarray(shot).save(path)
    assert view.std() > 10.0, "the page is uniform"
    assert floor_pixels(view).mean() > 0.2, "no floor in the view"
    assert magenta_pixels(view).sum() > 50, "no leader (magenta marker) in the view"
    return h, w


@pytest.mark.slow
def test_the_page_shows_the_scene_and_scrubs_in_a_browser(replay: Any, tmp_path: Path) -> None:
    from mjswarm.viz.replay import make_overlay

    browser = _browser()
    start = 50  # paused on sample 50 (0.5 s)
    dt = float(replay.times[1] - replay.times[0])
    overlay = make_overlay(replay)  # trails, markers (the leader's magenta), the target ring
    with served(replay, playing=False, start=start * dt, overlay=overlay) as web:
        page = DevTools(browser, tmp_path / "profile")
        try:
            page.call("Page.enable")
            page.call("Page.navigate", url=web.url)
            # the WebAssembly client loads, connects and drives the viewer's frames (the
            # decorations are drawn for its first one): only then are screenshots worth taking
            wait_for(lambda: web.decor.shown == start, timeout=600, what="the page's frames")
            h, w = assert_shows_the_scene(page, tmp_path / "page.png")
            assert shows_sample(web, replay, start)
            # scrub as the page's keys do: left arrow, paused, one recorded sample back each
            page.call("Input.dispatchMouseEvent", type="mouseMoved", x=w * 0.6, y=h * 0.5)
            for _ in range(3):
                page.key("ArrowLeft", 37)
            wait_for(lambda: web.sample == start - 3, timeout=120, what="the scrub")
            wait_for(lambda: shows_sample(web, replay, start - 3), timeout=60, what="its state")
            assert web.app.ux_state.history_index == start - 3 - (replay.times.shape[0] - 1)
        finally:
            page.close()


# ------------------------------------------------------------ a run watched live
def test_a_live_recording_grows_without_moving_what_was_read() -> None:
    from mjswarm.viz.web import LiveRecording

    n = 2
    pos = np.arange(200 * n * 3, dtype=np.float64).reshape(200, n, 3)
    first = SimpleNamespace(
        arrays={
            "time": np.array([0.0]),
            "pos": pos[:1],
            "ref_pos": np.full((1, n, 3), np.nan),  # a command column: the next tick writes it
            "drone_radius": np.array(0.1),
        },
        meta={"drone_names": ["a", "b"]},
    )
    live = LiveRecording(first)
    assert live.growing and live.size == 1 and "ref_pos" not in live.arrays
    early = live["pos"]
    for start in range(1, 200, 7):  # past the first buffer's 64 rows, twice
        stop = min(start + 7, 200)
        live.extend({"time": np.arange(start, stop) * 0.01, "pos": pos[start:stop]})
    assert live.size == 200
    np.testing.assert_array_equal(live["pos"], pos)
    np.testing.assert_array_equal(live.arrays["time"], np.arange(200) * 0.01)
    np.testing.assert_array_equal(early, pos[:1])  # a reader's view of before is unchanged
    assert float(live["drone_radius"]) == 0.1 and live.meta["drone_names"] == ["a", "b"]
    live.finish()
    assert not live.growing


def shows_row(web: Any, run: Any, layout: Any, k: int) -> bool:
    """The viewer's state is sample ``k`` of the recording ``run``, exactly."""
    return shows_sample(web, SimpleNamespace(rec=run, times=run["time"], layout=layout), k)


def test_a_live_run_grows_the_timeline_then_scrubs_as_a_recording() -> None:
    from mujoco.studio.sim_history import SimHistorySnapshot

    import mjswarm
    from mjswarm.io.record import Recorder
    from mjswarm.sim.hooks import HookBase
    from mjswarm.viz.replay import FrameLayout
    from mjswarm.viz.web import LiveView

    scene = mjswarm.load_scene(TINY)
    rec = Recorder.for_scene(scene, duration=1.0)
    urls: list[str] = []
    during: list[int] = []

    class Watch(HookBase):  # mid-run, the simulation held: what does the page show?
        def after_tick(self, sim: Any) -> None:
            if sim.tick_count != 40:
                return
            web = live.web
            k = rec.samples - 1
            assert k == 40
            # the timeline holds every sample so far and the view follows the newest
            wait_for(lambda: web.app.ux_state.history_size == k + 1, what="the timeline")
            so_far = rec.recording()
            layout = FrameLayout.from_model(scene.model, so_far)
            wait_for(lambda: shows_row(web, so_far, layout, k), what="the newest sample")
            with urllib.request.urlopen(live.url, timeout=30) as page:
                during.append(page.status)

    with LiveView(rec, port=0, speed=None, on_start=urls.append) as live:
        mjswarm.Simulation(scene).run(1.0, [rec, live, Watch()])
        assert during == [200] and urls == [live.url]
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/", live.url)
        run = rec.recording()
        size = run["time"].shape[0]
        layout = FrameLayout.from_model(scene.model, run)
        web = live.web
        assert web is not None
        # the run has ended: its whole timeline, paused on its last sample
        wait_for(lambda: web.app.ux_state.history_size == size, what="the whole timeline")
        wait_for(lambda: not web.source.clock.playing, what="the pause at the end")
        wait_for(lambda: shows_row(web, run, layout, size - 1), what="the last sample")
        for k in (3, 57, 0):
            to_server(web, SimHistorySnapshot(index=k - (size - 1)))
            wait_for(partial(shows_row, web, run, layout, k), what=f"sample {k}")
            assert web.sample == k
    assert not live.serving()


def _live_cli(tmp_path: Path, *extra: str) -> subprocess.Popen[str]:
    return _cli(
        "sim", str(TINY), "--web", "--port", "0", "--out", str(tmp_path / "run.npz"), *extra
    )


def _stop(proc: subprocess.Popen[str]) -> tuple[str, str]:
    """Ctrl-C, then what it printed after (killed if it does not end)."""
    try:
        proc.send_signal(signal.SIGINT)
        return proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_cli_serves_the_run_then_the_finished_run_until_ctrl_c(tmp_path: Path) -> None:
    from mjswarm.io.record import load_recording

    proc = _live_cli(tmp_path, "--duration", "0.5", "--speed", "max")
    assert proc.stdout is not None
    first = proc.stdout.readline()
    match = re.fullmatch(r"run of tiny at (http://127\.0\.0\.1:\d+/) \(Ctrl-C stops\)\n", first)
    assert match, first
    ended = proc.stdout.readline()  # the run is over; the page is still served
    assert ended.startswith("run of tiny ended at t = 0.50 s;") and match.group(1) in ended
    with urllib.request.urlopen(match.group(1), timeout=30) as page:
        assert page.status == 200
    rec = load_recording(tmp_path / "run.npz")  # written when the run ended
    assert not rec.truncated and rec["time"].shape == (51,)
    out, err = _stop(proc)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "simulated 0.50 s of tiny" in err


def test_cli_ctrl_c_during_the_run_keeps_a_truncated_recording(tmp_path: Path) -> None:
    from mjswarm.io.record import load_recording

    proc = _live_cli(tmp_path, "--duration", "60")  # real time: a minute
    assert proc.stdout is not None
    match = re.search(r"http://127\.0\.0\.1:\d+/", proc.stdout.readline())
    assert match
    with urllib.request.urlopen(match.group(0), timeout=30) as page:  # while it flies
        assert page.status == 200
    out, err = _stop(proc)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "ended" not in out
    assert re.search(
        r"interrupted by SIGINT at t = [\d.]+ s of 60 s; kept .*run\.npz \(truncated\)", err
    )
    rec = load_recording(tmp_path / "run.npz")
    assert rec.truncated and 1 < rec["time"].shape[0] < 6001


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--web", "--video", "x.mp4"], "--web and --video are exclusive"),
        (["--web", "--camera", "nowhere"], "unknown camera 'nowhere'"),
        (["--web", "--camera", "top", "--camera", "chase"], "one --camera"),
        (["--port", "0"], "--port applies only to --web"),
        (["--speed", "max", "--host", "::1"], "--host and --speed apply only to --web"),
        (["--web", "--speed", "0"], "expected a positive finite number"),
    ],
)
def test_cli_sim_web_bad_input_is_one_line(tmp_path: Path, extra: list[str], message: str) -> None:
    proc = _cli("sim", str(TINY), "--duration", "0.1", *extra, cwd=tmp_path)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, out + err
    assert err.count("\n") == 1 and message in err, err
    assert out == "" and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_a_live_run_shows_in_a_browser_and_scrubs_when_done(tmp_path: Path) -> None:
    import mjswarm
    from mjswarm.io.record import Recorder
    from mjswarm.sim.hooks import HookBase
    from mjswarm.viz.replay import FrameLayout
    from mjswarm.viz.web import LiveView

    browser = _browser()
    scene = mjswarm.load_scene(TINY)
    rec = Recorder.for_scene(scene, duration=1.0)
    hold = 50  # the run waits at this tick until the page has shown it
    page = DevTools(browser, tmp_path / "profile")

    class Watch(HookBase):
        def after_tick(self, sim: Any) -> None:
            if sim.tick_count != hold:
                return
            web = live.web
            page.call("Page.enable")
            page.call("Page.navigate", url=live.url)
            wait_for(lambda: web.decor.shown == hold, timeout=600, what="the newest sample")
            assert_shows_the_scene(page, tmp_path / "live.png")

    try:
        with LiveView(rec, port=0, speed=None) as live:
            mjswarm.Simulation(scene).run(1.0, [rec, live, Watch()])
            run = rec.recording()
            last = run["time"].shape[0] - 1
            layout = FrameLayout.from_model(scene.model, run)
            web = live.web
            wait_for(lambda: web.sample == last and not web.source.clock.playing, what="the end")
            h, w = page.screenshot().shape[:2]
            page.call("Input.dispatchMouseEvent", type="mouseMoved", x=w * 0.6, y=h * 0.5)
            for _ in range(3):  # the page's left arrow, paused: one recorded sample back each
                page.key("ArrowLeft", 37)
            wait_for(lambda: web.sample == last - 3, timeout=120, what="the scrub")
            wait_for(lambda: shows_row(web, run, layout, last - 3), timeout=60, what="its state")
    finally:
        page.close()
