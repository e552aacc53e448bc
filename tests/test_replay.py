"""Replay: recorded states restored exactly, video frames sampled as documented, keys."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np
import pytest

from mjswarm.cli.main import main
from mjswarm.viz import replay
from mjswarm.viz.replay import (
    KEY_COMMA,
    KEY_DOWN,
    KEY_HOME,
    KEY_L,
    KEY_LEFT,
    KEY_PERIOD,
    KEY_RIGHT,
    KEY_SPACE,
    KEY_UP,
    Playback,
    apply_frame,
    frame_samples,
    load_replay,
    sample_at,
    video_paths,
)

ROOT = Path(__file__).resolve().parent.parent
TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "tiny.npz"
    assert main(["sim", str(TINY), "--duration", "1", "--out", str(path), "-q"]) == 0
    return path


def _frames(path: Path) -> list[np.ndarray]:
    """Every frame of a video, decoded with imageio's ffmpeg reader."""
    reader: Any = imageio.get_reader(path, "ffmpeg")
    with reader:
        return [np.asarray(f) for f in reader.iter_data()]


def _drone_state(rep: replay.Replay, data) -> tuple[np.ndarray, np.ndarray]:
    q = rep.layout.qpos_adr[:, None]
    return data.qpos[q + np.arange(3)], data.qpos[q + np.arange(3, 7)]


def test_apply_frame_restores_every_recorded_sample(recording: Path) -> None:
    import mujoco

    rep = load_replay(recording)
    a = rep.rec.arrays
    assert a["obstacle_pos"].shape[1] == 2  # one moving, one static obstacle
    assert np.ptp(a["obstacle_pos"][:, 0, 0]) > 0.1  # the moving one moved
    data = mujoco.MjData(rep.model)
    order = np.r_[np.arange(a["time"].shape[0]), [40, 3, 0]]  # also backwards jumps
    for k in order:
        apply_frame(rep.model, data, rep.rec, int(k), layout=rep.layout)
        pos, quat = _drone_state(rep, data)
        np.testing.assert_array_equal(pos, a["pos"][k])
        np.testing.assert_array_equal(quat, a["quat"][k])
        np.testing.assert_array_equal(
            data.mocap_pos[rep.layout.obstacle_mocap], a["obstacle_pos"][k]
        )
        np.testing.assert_array_equal(data.mocap_pos[rep.layout.target_mocap], a["target_pos"][k])
        assert data.time == a["time"][k]
        # the rendered bodies sit where the drones were recorded (mj_forward ran)
        np.testing.assert_allclose(data.xpos[1 : 1 + pos.shape[0]], a["pos"][k], atol=1e-12)


def test_apply_frame_looks_the_layout_up_by_itself(recording: Path) -> None:
    import mujoco

    rep = load_replay(recording)
    data = mujoco.MjData(rep.model)
    apply_frame(rep.model, data, rep.rec, 7)
    pos, quat = _drone_state(rep, data)
    np.testing.assert_array_equal(pos, rep.rec["pos"][7])
    np.testing.assert_array_equal(quat, rep.rec["quat"][7])


def test_video_renders_exactly_the_recorded_states(
    recording: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
    real = replay.apply_frame

    def spy(model, data, rec, k, *, layout=None):
        real(model, data, rec, k, layout=layout)
        q = layout.qpos_adr[:, None]
        seen.append(
            (
                k,
                data.qpos[q + np.arange(3)].copy(),
                data.qpos[q + np.arange(3, 7)].copy(),
                data.mocap_pos[layout.obstacle_mocap].copy(),
            )
        )

    monkeypatch.setattr(replay, "apply_frame", spy)
    out = tmp_path / "out.mp4"
    argv = ["replay", str(recording), "--video", str(out), "--fps", "8"]
    assert main([*argv, "--width", "96", "--height", "64", "--overlay", "-q"]) == 0

    rep = load_replay(recording)
    a = rep.rec.arrays
    expected = frame_samples(a["time"], fps=8)
    assert [k for k, *_ in seen] == expected.tolist()
    assert len(seen) == 9  # 1 s at 8 frames/s, both ends included
    for k, pos, quat, obstacles in seen:
        np.testing.assert_array_equal(pos, a["pos"][k])
        np.testing.assert_array_equal(quat, a["quat"][k])
        np.testing.assert_array_equal(obstacles, a["obstacle_pos"][k])

    frames = _frames(out)
    assert len(frames) == 9
    assert all(f.shape == (64, 96, 3) for f in frames)
    assert np.asarray(frames).std() > 5.0  # not one colour
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temp file left


def test_several_cameras_write_one_file_each(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.mp4"
    argv = [
        "replay",
        str(recording),
        "--video",
        str(out),
        "--camera",
        "top",
        "--camera",
        "overview",
    ]
    assert main([*argv, "--width", "64", "--height", "48", "--max-frames", "3", "-q"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run_overview.mp4", "run_top.mp4"]
    top = _frames(tmp_path / "run_top.mp4")
    over = _frames(tmp_path / "run_overview.mp4")
    assert len(top) == len(over) == 3
    assert not np.array_equal(top[0], over[0])  # two different views
    assert video_paths("a/b.mp4", ["x"]) == [Path("a/b.mp4")]
    assert video_paths("a/b.mp4", ["x", "y"]) == [Path("a/b_x.mp4"), Path("a/b_y.mp4")]


def test_unknown_camera_is_a_one_line_error(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.mp4"
    assert main(["replay", str(recording), "--video", str(out), "--camera", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown camera 'nope'" in err and "chase" in err and err.count("\n") == 1
    assert not out.exists()


def test_start_past_the_end_is_an_error(recording: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.mp4"
    assert main(["replay", str(recording), "--video", str(out), "--start", "5"]) == 2
    assert "--start 5 s is past the end" in capsys.readouterr().err


def test_frame_samples_take_the_sample_at_or_before_each_frame_time() -> None:
    times = np.cumsum(np.full(300, 0.01)) - 0.01  # rounding as in a real run
    for fps, speed, start in [(30, 1.0, 0.0), (7, 1.0, 0.5), (10, 2.5, 0.0), (100, 1.0, 0.0)]:
        idx = frame_samples(times, fps=fps, start=start, speed=speed)
        t_frame = start + np.arange(idx.size) * speed / fps
        assert t_frame[-1] <= times[-1] + 1e-6 < t_frame[-1] + speed / fps
        assert np.all(times[idx] <= t_frame + 1e-6)
        later = np.minimum(idx + 1, times.size - 1)
        assert np.all((times[later] > t_frame + 1e-6) | (idx == times.size - 1))
    assert frame_samples(times, fps=100).tolist() == list(range(300))
    assert sample_at(times, -1.0) == 0 and sample_at(times, 99.0) == times.size - 1


def test_playback_keys() -> None:
    times = np.arange(0, 2001) * 0.01  # 20 s
    p = Playback(times, start=2.0, speed=1.0)
    assert p.playing and p.index == 200
    p.advance(0.5)
    assert p.index == 250
    p.key(KEY_SPACE)  # pause
    p.advance(1.0)
    assert not p.playing and p.index == 250
    p.key(KEY_RIGHT)
    assert p.index == 251
    p.key(KEY_LEFT)
    p.key(KEY_LEFT)
    assert p.index == 249
    p.key(KEY_PERIOD)
    assert p.index == 749
    p.key(KEY_COMMA)
    assert p.index == 249
    p.key(KEY_COMMA)  # clipped at the recording's start
    assert p.index == 0
    p.key(KEY_UP)
    p.key(KEY_UP)
    assert p.speed == 4.0
    p.key(KEY_DOWN)
    assert p.speed == 2.0
    p.key(KEY_HOME)
    assert p.index == 200
    p.key(KEY_SPACE)  # play at x2
    p.advance(1.0)
    assert p.index == 400
    p.key(KEY_RIGHT)  # ignored while playing
    assert p.index == 400
    p.advance(100.0)  # past the end without looping: pause on the last sample
    assert not p.playing and p.index == 2000
    p.key(KEY_SPACE)  # play again from the start
    assert p.playing and p.index == 200
    p.key(KEY_L)
    p.advance(100.0)  # looping: back to the start
    assert p.loop and p.playing and p.index == 200
    for _ in range(20):
        p.key(KEY_DOWN)
    assert p.speed == 1 / 64
    p.key(999)  # unknown keys are ignored
    assert "x0.015625" in p.status()


def test_a_live_clock_follows_the_newest_sample_until_the_run_ends() -> None:
    times = np.arange(3) * 0.1
    p = Playback(times)
    p.grow(times, live=True)
    p.advance(5.0)  # past the end of a run still flown: on its newest sample, still playing
    assert p.playing and p.t == times[-1]
    times = np.arange(50) * 0.1
    p.grow(times, live=True)
    p.advance(0.01)  # it showed the newest: it shows the newest again, however far ahead
    assert p.playing and p.t == times[-1]
    p.t = 1.0  # scrubbed back: it plays on at its speed from there
    p.grow(np.arange(60) * 0.1, live=True)
    p.advance(0.5)
    assert p.playing and p.t == 1.5
    times = np.arange(61) * 0.1
    p.grow(times, live=False)  # the run has ended
    p.advance(100.0)  # the end, as a recording's: paused on the last sample
    assert not p.playing and p.t == times[-1]


def test_replay_runs_no_controller_code(recording: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.mp4"
    code = (
        "import sys\n"
        "from mjswarm.cli.main import main\n"
        f"rc = main(['replay', {str(recording)!r}, '--video', {str(out)!r}, '--max-frames', '2',"
        " '--width', '32', '--height', '32', '--ellipsoids', '--overlay', '-q'])\n"
        "bad = [m for m in ('mjswarm.control.mpc', 'mjswarm.planning.planner',"
        " 'mjswarm.control.base', 'mjswarm.sim.simulation')"
        " if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(3 if bad else rc)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert out.exists()


@pytest.mark.parametrize("command", ["replay", "plot"])
def test_a_scene_that_does_not_match_the_arrays_is_refused(
    recording: Path, tmp_path: Path, command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with np.load(recording, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["scene_xml"] = np.array((ROOT / "scenes" / "hexagon_dynamic.xml").read_text())
    bad = tmp_path / "swapped.npz"
    np.savez(bad, **arrays)
    out = (
        ["--video", str(tmp_path / "o.mp4")] if command == "replay" else ["-o", str(tmp_path / "f")]
    )
    assert main([command, str(bad), *out]) == 2
    err = capsys.readouterr().err
    assert "scene_xml has 6 drones and 14 obstacles, the recorded arrays 3 and 2" in err
    assert err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["swapped.npz"]


def test_slot_errors_agree_with_the_metrics(recording: Path) -> None:
    from mjswarm.io.metrics import compute_metrics

    rep = load_replay(recording)
    err = replay.slot_errors(rep.rec)
    assert err.shape == rep.rec["pos"].shape[:2]
    m = compute_metrics(rep.rec.arrays, rep.rec.meta, settle_time=0.3)
    after = rep.times >= 0.3
    for row in m["slot_error"]["per_follower"]:
        i = rep.rec.meta["drone_names"].index(row["drone"])
        assert err[after, i].max() == row["max"]
