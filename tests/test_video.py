"""``mjswarm sim --video``: a real mp4, read back frame by frame.

Frame rule of :class:`mjswarm.viz.video.VideoHook`: one frame of the initial state,
then one whenever simulated time reaches the next multiple of 1 / fps. With
control ticks of 0.01 s and fps 10 over 1 s that is frames at 0, 0.1, ..., 1.0:
duration * fps + 1 = 11 frames.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as iio2
import imageio.v3 as iio
import numpy as np
import pytest

pytestmark = pytest.mark.usefixtures("renderer_available")

SIZE = ("--width", 160, "--height", 120, "--fps", 10, "--duration", 1)


def read_frames(path: Path) -> np.ndarray:
    frames = iio.imread(path, index=None)
    assert frames.ndim == 4
    return frames


@pytest.fixture(scope="module")
def chase_video(tmp_path_factory: pytest.TempPathFactory, tiny_yaml: Path, cli_rc) -> Path:
    out = tmp_path_factory.mktemp("video") / "out.mp4"
    assert cli_rc("sim", tiny_yaml, "--video", out, *SIZE, "-q") == 0
    return out


def test_writes_a_valid_mp4(chase_video: Path) -> None:
    head = chase_video.read_bytes()[:12]
    assert head[4:8] == b"ftyp"  # ISO base media file
    assert not list(chase_video.parent.glob(".*.part*"))


def test_frames_read_back(chase_video: Path) -> None:
    frames = read_frames(chase_video)
    assert frames.shape == (1 * 10 + 1, 120, 160, 3)
    assert frames.dtype == np.uint8
    for k, frame in enumerate(frames):
        assert frame.std() > 5.0, f"frame {k} is nearly one colour"
    # the legacy reader agrees on the count and the size
    with iio2.get_reader(chase_video) as reader:
        assert reader.get_meta_data()["fps"] == pytest.approx(10.0)
        legacy = [f for f in reader]
    assert len(legacy) == 11
    assert legacy[0].shape == (120, 160, 3)


def test_top_camera(tmp_path: Path, tiny_yaml: Path, cli, chase_video: Path) -> None:
    out = tmp_path / "top.mp4"
    rc, _, err = cli("sim", tiny_yaml, "--video", out, *SIZE, "--camera", "top", "-q")
    assert rc == 0, err
    top = read_frames(out)
    assert top.shape == (11, 120, 160, 3)
    assert top[0].std() > 5.0
    chase = read_frames(chase_video)
    # a different viewpoint: the pictures differ well beyond encoding noise
    diff = np.abs(top[0].astype(float) - chase[0].astype(float)).mean()
    assert diff > 10.0


def test_frame_count_follows_fps(tmp_path: Path, tiny_yaml: Path, cli) -> None:
    out = tmp_path / "fast.mp4"
    size = ("--width", 64, "--height", 48, "--fps", 25, "--duration", 0.4)
    rc, _, err = cli("sim", tiny_yaml, "--video", out, *size, "-q")
    assert rc == 0, err
    # frames at 0, 0.04, ..., 0.40 s: 0.4 * 25 + 1 = 11
    assert read_frames(out).shape == (11, 48, 64, 3)


def test_unknown_camera(tmp_path: Path, tiny_yaml: Path, cli) -> None:
    out = tmp_path / "nose.mp4"
    rc, _, err = cli("sim", tiny_yaml, "--video", out, *SIZE, "--camera", "nose", "-q")
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("mjswarm: error:")
    assert "'nose'" in lines[0]
    for name in ("chase", "top", "overview"):
        assert name in lines[0]
    assert not out.exists()
    assert not list(tmp_path.glob(".*.part*"))


def test_follow_camera_decorates_without_the_leaders_marker() -> None:
    from types import SimpleNamespace

    from mjswarm.cli.sim import _follow_decorate

    seen: list[dict] = []

    def decorate(scene: object, sim: object, **kw: object) -> None:
        seen.append(kw)

    sim = SimpleNamespace(mission=SimpleNamespace(drones=SimpleNamespace(leader=2)))
    follow = _follow_decorate(decorate, sim)
    follow("scene", sim)
    assert seen == [{"hide_markers": (2,)}]
    assert _follow_decorate(None, sim) is None
