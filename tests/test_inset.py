"""The picture-in-picture inset of videos: the follow camera's view in a corner.

:func:`mjswarm.viz.video.inset_rect` puts a ``w / 4`` x ``h / 4`` view ``w / 80`` pixels (at
least 2) from the bottom-right corner, inside a border of ``w / 320`` pixels (at least 1). The
render thread draws it into the frame's own buffer after the main view, so every pixel outside
the inset and its border is the main view's, unchanged.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
import yaml

from mjswarm.errors import ConfigError

TINY = Path(__file__).parent / "data" / "tiny.yaml"
#: 320 x 240: an 80 x 60 inset, where the leader's canopy is a few pixels wide (at tiny.yaml's
#: own 160 x 120 it is under a pixel, lost to H.264's half-resolution colour)
SIZE = ("--width", 320, "--height", 240, "--fps", 10, "--duration", 0.5, "-q")


def test_inset_rect_by_hand() -> None:
    from mjswarm.viz.video import inset_rect

    # 640 x 480: 160 x 120, margin 640 // 80 = 8, border 640 // 320 = 2:
    # left = 640 - 8 - 2 - 160 = 470, bottom = 8 + 2 = 10
    assert inset_rect(640, 480) == ((470, 10, 160, 120), 2)
    # 160 x 120: 40 x 30, margin max(2, 2) = 2, border max(1, 0) = 1: left 160 - 2 - 1 - 40
    assert inset_rect(160, 120) == ((117, 3, 40, 30), 1)
    assert inset_rect(320, 240) == ((235, 5, 80, 60), 1)


def test_mission_render_inset_key() -> None:
    from mjswarm.scene.mission import mission_from_dict

    raw = yaml.safe_load(TINY.read_text())
    assert mission_from_dict(raw, origin="t").render.inset == "follow"
    raw["render"] = {"inset": "none"}
    assert mission_from_dict(raw, origin="t").render.inset == "none"
    for bad in ("top", 1, None):
        raw["render"] = {"inset": bad}
        with pytest.raises(ConfigError, match="render.inset"):
            mission_from_dict(raw, origin="t")


def test_pipeline_refuses_an_unknown_inset(tmp_path: Path) -> None:
    from mjswarm.scene.builder import load_scene
    from mjswarm.viz.video import FramePipeline, VideoHook

    with pytest.raises(ConfigError, match="unknown inset 'big'; valid: follow, none"):
        VideoHook(tmp_path / "v.mp4", width=64, height=48, fps=10, camera="chase", inset="big")
    scene = load_scene(TINY)
    with pytest.raises(ConfigError, match="unknown inset 'big'"):
        FramePipeline(scene.model, [], width=64, height=48, fps=10, inset="big")


def _magenta(img: np.ndarray) -> np.ndarray:
    """The leader's canopy (hue 0.85): red and blue both well above green."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > g + 50) & (b > g + 50)


def _rows_cols(width: int, height: int) -> tuple[slice, slice, slice, slice]:
    """The inset's rows and columns in a top-down frame, then the same with its border."""
    from mjswarm.viz.video import inset_rect

    (left, bottom, w, h), b = inset_rect(width, height)
    top = height - bottom - h
    return (
        slice(top, top + h),
        slice(left, left + w),
        slice(top - b, top + h + b),
        slice(left - b, left + w + b),
    )


@pytest.mark.usefixtures("renderer_available")
@pytest.mark.parametrize("quality", ["draft", "high"])
def test_pipeline_inset_in_its_corner_only(tmp_path: Path, quality: str) -> None:
    """Raw frames (before H.264): the inset changes its rectangle and border only, shows the
    leader's canopy and a border of the border colour; ``"none"`` is the pipeline's old frame."""
    import mujoco

    from mjswarm.scene.builder import load_scene
    from mjswarm.viz.overlay import drone_colors
    from mjswarm.viz.video import INSET_BORDER, FramePipeline

    scene = load_scene(TINY)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    leader = int(scene.mission.drones.leader)
    w, h = 320, 240
    frames: dict[str, list[np.ndarray]] = {}
    for inset in ("follow", "none", "default"):
        got: list[np.ndarray] = []

        def grab(frame: np.ndarray, _cap: object, got: list[np.ndarray] = got) -> np.ndarray:
            got.append(frame.copy())
            return frame

        kw = {} if inset == "default" else {"inset": inset}
        pipe = FramePipeline(
            scene.model, [tmp_path / f"{inset}.mp4"], width=w, height=h, fps=10,
            quality=quality, n_drones=scene.n, leader=leader, span=0.7,
            colors=drone_colors(scene.n, leader), annotate=grab, **kw,
        )  # fmt: skip
        try:
            for _ in range(2):
                pipe.scene(data, "chase")
                pipe.submit()
            pipe.scene(data, "follow")  # the follow camera's own frame: never an inset
            pipe.submit()
        finally:
            pipe.close()
        frames[inset] = got
    rows, cols, rows_b, cols_b = _rows_cols(w, h)
    with_inset, plain = frames["follow"][1], frames["none"][1]
    outside = np.ones((h, w), dtype=bool)
    outside[rows_b, cols_b] = False
    np.testing.assert_array_equal(with_inset[outside], plain[outside])
    diff = np.abs(with_inset.astype(int) - plain.astype(int))[rows, cols]
    assert diff.mean() > 5.0  # another view in the rectangle
    assert _magenta(with_inset[rows, cols]).sum() >= 4  # the leader's canopy, close up
    assert _magenta(plain[rows, cols]).sum() == 0
    border = np.round(255 * np.asarray(INSET_BORDER)).astype(int)
    top_edge = with_inset[rows_b.start, cols_b].astype(int)
    assert np.abs(top_edge - border).max() <= 2
    np.testing.assert_array_equal(frames["default"][1], plain)  # the old frame
    np.testing.assert_array_equal(frames["follow"][2], frames["none"][2])  # follow: no inset
    np.testing.assert_array_equal(frames["follow"][0], frames["follow"][1])


def _frames(path: Path) -> np.ndarray:
    return iio.imread(path, index=None)


def _same_video(x: np.ndarray, y: np.ndarray) -> None:
    """Two encodes of the same run without an inset agree: in the inset's rectangle and its
    border within half a level on average, and in all but 0.5 % of the pixels exactly.

    (An inset changes its rectangle by over 5 levels on average and 6.5 % of each frame's
    pixels. Two renders of one run are bit-equal in a fresh process; once, late in a long
    test process, one frame of two such videos differed in about 80 pixels of one
    macroblock at the leader while the recorded trajectories were bit-equal: renderer
    noise, not the inset, so these video-level checks allow it. The raw-frame test
    :func:`test_pipeline_inset_in_its_corner_only` stays exact.)
    """
    assert x.shape == y.shape
    _, h, w, _ = x.shape
    _, _, rows_b, cols_b = _rows_cols(w, h)
    diff = np.abs(x.astype(int) - y.astype(int))
    assert diff[:, rows_b, cols_b].mean() < 0.5
    assert (diff.max(axis=-1) > 0).mean() <= 0.005


def _compare_videos(with_inset: np.ndarray, plain: np.ndarray) -> None:
    """Decoded H.264 frames: the inset differs and shows magenta; away from it (by a
    macroblock, 16 px), the frames agree within encoding noise (the raw frames are equal,
    :func:`test_pipeline_inset_in_its_corner_only`; the inset changes the rate control's
    choices elsewhere a little: on tiny.yaml 0.1 to 0.7 levels on average per frame)."""
    assert with_inset.shape == plain.shape
    _, h, w, _ = plain.shape
    rows, cols, rows_b, cols_b = _rows_cols(w, h)
    far = np.ones((h, w), dtype=bool)
    far[max(rows_b.start - 16, 0) :, max(cols_b.start - 16, 0) :] = False
    diff = np.abs(with_inset.astype(int) - plain.astype(int))
    assert diff[:, far].mean() < 1.0
    assert np.median(diff[:, far]) == 0
    assert diff[:, rows, cols].mean() > 5.0
    # the leader's canopy: seen from 30 deg above while it is level (the first 0.1 s), then
    # at times edge-on as it banks toward the target, under a pixel at this size
    for k, frame in enumerate(with_inset[:2]):
        assert _magenta(frame[rows, cols]).sum() >= 2, f"frame {k}: no canopy in the inset"
    assert _magenta(with_inset[:, rows, cols]).sum() >= len(with_inset)
    assert _magenta(plain[:, rows, cols]).sum() == 0


@pytest.mark.usefixtures("renderer_available")
def test_sim_video_inset_default_and_none(tmp_path: Path, cli) -> None:
    paths = {k: tmp_path / f"{k}.mp4" for k in ("default", "none", "key")}
    rc, _, err = cli("sim", TINY, "--video", paths["default"], *SIZE)
    assert rc == 0, err
    rc, _, err = cli("sim", TINY, "--video", paths["none"], "--inset", "none", *SIZE)
    assert rc == 0, err
    raw = yaml.safe_load(TINY.read_text())
    raw["render"]["inset"] = "none"
    mission = tmp_path / "tiny_none.yaml"
    mission.write_text(yaml.safe_dump(raw))
    rc, _, err = cli("sim", mission, "--video", paths["key"], *SIZE)
    assert rc == 0, err
    default, plain = _frames(paths["default"]), _frames(paths["none"])
    assert default.shape == (6, 240, 320, 3)
    _compare_videos(default, plain)
    # render.inset: none in the mission turns the inset off as --inset none does: no canopy
    # in its corner, and that corner as far from the default video's as the plain one's is.
    # (Compared pixel by pixel with the plain encode, the two agreed exactly here in every
    # try but differed once under CI's load by 0.54 levels on average about the leader,
    # renderer noise this check does not measure.)
    key = _frames(paths["key"])
    rows, cols, _, _ = _rows_cols(320, 240)
    assert _magenta(key[:, rows, cols]).sum() == 0
    assert np.abs(key.astype(int) - default.astype(int))[:, rows, cols].mean() > 5.0


@pytest.mark.usefixtures("renderer_available")
def test_sim_follow_camera_has_no_inset(tmp_path: Path, cli) -> None:
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    assert cli("sim", TINY, "--video", a, "--camera", "follow", *SIZE)[0] == 0
    rc, _, err = cli("sim", TINY, "--video", b, "--camera", "follow", "--inset", "none", *SIZE)
    assert rc == 0, err
    _same_video(_frames(a), _frames(b))


@pytest.mark.usefixtures("renderer_available")
def test_replay_inset(tmp_path: Path, cli) -> None:
    rec = tmp_path / "tiny.npz"
    assert cli("sim", TINY, "--duration", 0.5, "--out", rec, "-q")[0] == 0
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    size = SIZE[:6]
    rc, _, err = cli("replay", rec, "--video", a, *size, "-q")
    assert rc == 0, err
    rc, _, err = cli("replay", rec, "--video", b, *size, "--inset", "none", "-q")
    assert rc == 0, err
    _compare_videos(_frames(a), _frames(b))
    # two cameras from one pipeline: each gets the inset, the follow camera's turns once a frame
    two = tmp_path / "two.mp4"
    rc, _, err = cli("replay", rec, "--video", two, *size, "--camera", "chase",
                     "--camera", "top", "-q")  # fmt: skip
    assert rc == 0, err
    # (turning twice would show: the inset's view of frame k would be another one's)
    chase = _frames(tmp_path / "two_chase.mp4").astype(int)
    rows, cols, _, _ = _rows_cols(320, 240)
    assert np.abs(chase - _frames(a).astype(int))[:, rows, cols].mean() < 1.0


@pytest.mark.parametrize("command", ["sim", "replay"])
def test_bad_inset_is_exit_2(tmp_path: Path, cli, command: str) -> None:
    target = TINY if command == "sim" else tmp_path / "missing.npz"
    out = tmp_path / "v.mp4"
    rc, _, err = cli(command, target, "--video", out, "--inset", "corner")
    assert rc == 2
    lines = err.strip().splitlines()
    assert "invalid choice: 'corner'" in lines[-1] and "--inset" in lines[-1]
    assert not out.exists()


def test_bad_mission_inset_is_exit_2(tmp_path: Path, cli) -> None:
    raw = yaml.safe_load(TINY.read_text())
    raw["render"]["inset"] = "corner"
    mission = tmp_path / "bad.yaml"
    mission.write_text(yaml.safe_dump(raw))
    rc, _, err = cli("sim", mission, "--duration", 0.1, "-q")
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "render.inset" in lines[0] and "'corner'" in lines[0]
