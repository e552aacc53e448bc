"""The interactive replay viewer starts and plays frames on a (virtual) X display.

The viewer needs GLX, so it runs in a subprocess without ``MUJOCO_GL`` (the rest of the suite
renders offscreen with EGL). Without ``DISPLAY`` an ``Xvfb`` server is started for the test;
with neither the test is skipped, unless ``MJSWARM_REQUIRE_VIEWER=1`` (CI), where it fails.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from mjswarm.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"


def _start_xvfb(xvfb: str, number: int) -> subprocess.Popen[bytes] | None:
    """Xvfb on display ``:number``, once its socket exists; ``None`` if it gave up (taken)."""
    proc = subprocess.Popen(
        [xvfb, f":{number}", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    socket = Path(f"/tmp/.X11-unix/X{number}")
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return None
        if socket.exists():
            return proc
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    return None


@pytest.fixture(scope="module")
def display() -> Iterator[str]:
    """A usable ``DISPLAY``: the session's own, or a fresh Xvfb (:99, else the next free one)."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        message = "no DISPLAY and no Xvfb on PATH (Debian: apt-get install xvfb)"
        if os.environ.get("MJSWARM_REQUIRE_VIEWER") == "1":
            pytest.fail(f"MJSWARM_REQUIRE_VIEWER=1 but {message}")
        pytest.skip(message)
    for number in range(99, 120):
        if Path(f"/tmp/.X{number}-lock").exists():
            continue
        proc = _start_xvfb(xvfb, number)
        if proc is not None:
            break
    else:
        pytest.fail("Xvfb did not start on any display from :99 to :119")
    try:
        yield f":{number}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "tiny.npz"
    assert main(["sim", str(TINY), "--duration", "1", "--out", str(path), "-q"]) == 0
    return path


def _viewer_env(display: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env["DISPLAY"] = display
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def test_viewer_plays_frames_and_exits(display: str, recording: Path) -> None:
    argv = ["replay", str(recording), "--max-frames", "30", "--ellipsoids", "--speed", "4"]
    proc = subprocess.run(
        [sys.executable, "-m", "mjswarm.cli", *argv],
        env=_viewer_env(display),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "viewer showed 30 frames" in proc.stderr
    assert "Traceback" not in proc.stderr and "X Error" not in proc.stderr


def test_viewer_on_a_named_camera(display: str, recording: Path) -> None:
    argv = ["replay", str(recording), "--max-frames", "5", "--camera", "top", "--no-trails"]
    proc = subprocess.run(
        [sys.executable, "-m", "mjswarm.cli", *argv],
        env=_viewer_env(display),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "viewer showed 5 frames" in proc.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY is an X11 matter")
def test_viewer_without_a_display_is_a_one_line_error(recording: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.run(
        [sys.executable, "-m", "mjswarm.cli", "replay", str(recording)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "needs a display" in proc.stderr
