"""``mjswarm export``: a recording as MCAP, read back with the ``mcap`` package's reader."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from mjswarm.io.record import Recorder, load_recording
from mjswarm.rotations import quat_to_mat
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.sim.simulation import Simulation

reader = pytest.importorskip("mcap.reader", reason="mcap is in the test extra")

ROOT = Path(__file__).resolve().parent.parent
CliResult = tuple[int, str, str]
DURATION = 0.2  # [s]: 21 samples at 100 Hz
TETRAHEDRON = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def _mission() -> dict[str, Any]:
    """tests/data/tiny.yaml (a moving sphere of radius 1, a still 1 m cube), plus a still
    capsule of radius 0.25 and half height 0.5 turned 90 degrees about x (axis along -y)
    and a still tetrahedron (a mesh of one part, TETRAHEDRON about its position)."""
    data = yaml.safe_load((ROOT / "tests" / "data" / "tiny.yaml").read_text(encoding="utf-8"))
    data["obstacles"].append(
        {
            "shape": "capsule",
            "radius": 0.25,
            "half_height": 0.5,
            "pos": [6.0, -6.0, 5.0],
            "euler_deg": [90, 0, 0],
        }
    )
    data["obstacles"].append(
        {"shape": "mesh", "parts": [TETRAHEDRON.tolist()], "pos": [-6.0, -6.0, 5.0]}
    )
    return data


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    scene = build_scene(mission_from_dict(_mission()))
    rec = Recorder.for_scene(scene, duration=DURATION)
    Simulation(scene).run(DURATION, [rec])
    path = tmp_path_factory.mktemp("export") / "run.npz"
    rec.save(path)
    return path


def _read(path: Path) -> tuple[Any, list[tuple[Any, Any, Any]]]:
    with open(path, "rb") as f:
        r = reader.make_reader(f)
        summary = r.get_summary()
        messages = list(r.iter_messages(log_time_order=False))
        metadata = list(r.iter_metadata())
        attachments = list(r.iter_attachments())
    return (summary, metadata, attachments), messages


def test_the_mcap_holds_every_sample_on_its_topics(
    cli: Callable[..., CliResult], recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run.mcap"
    rc, _, err = cli("export", recording, out)
    assert rc == 0, err
    rec = load_recording(recording)
    t = rec["time"].shape[0]
    assert t == 21
    names = rec.meta["drone_names"]
    assert len(names) == 3
    (summary, metadata, attachments), messages = _read(out)
    topics = Counter(channel.topic for _, channel, _ in messages)
    # the final row holds no command (NaN): references and rotor speeds have one fewer
    assert np.all(np.isnan(rec["ref_pos"][-1])) and np.all(np.isfinite(rec["ref_pos"][:-1]))
    expected = {
        "/tf": t,
        **{f"/{name}/pose": t for name in names},
        "/references": t - 1,
        "/rotor_speeds": t - 1,
        "/contacts": t,
        "/obstacles": 1,
        "/target": t,
    }
    assert dict(topics) == expected
    counts = summary.statistics.channel_message_counts
    by_topic = {summary.channels[cid].topic: n for cid, n in counts.items()}
    assert by_topic == expected
    schemas = {channel.topic: schema.name for schema, channel, _ in messages}
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/drone0/pose"] == "foxglove.PoseInFrame"
    assert schemas["/references"] == "foxglove.PosesInFrame"
    assert schemas["/obstacles"] == "foxglove.SceneUpdate"
    for schema, channel, message in messages:
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
        fields = json.loads(schema.data)["properties"]
        assert set(json.loads(message.data)) <= set(fields), channel.topic
    # the recording's own meta and scene travel with it
    assert [m.name for m in metadata] == ["mjswarm"]
    assert json.loads(metadata[0].metadata["meta"]) == rec.meta
    assert [(a.name, a.data.decode()) for a in attachments] == [
        ("scene.xml", str(rec["scene_xml"]))
    ]


def _messages(path: Path, topic: str) -> list[tuple[int, dict[str, Any]]]:
    _, messages = _read(path)
    return [(m.log_time, json.loads(m.data)) for _, c, m in messages if c.topic == topic]


def test_a_decoded_pose_is_the_recorded_sample(
    cli: Callable[..., CliResult], recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run.mcap"
    assert cli("export", recording, out)[0] == 0
    rec = load_recording(recording)
    k, i = 13, 2
    poses = _messages(out, "/drone2/pose")
    log_time, msg = poses[k]
    ns = round(float(rec["time"][k]) * 1e9)
    assert log_time == ns and msg["timestamp"] == {"sec": ns // 10**9, "nsec": ns % 10**9}
    assert msg["frame_id"] == "world"
    p, q = msg["pose"]["position"], msg["pose"]["orientation"]
    np.testing.assert_array_equal([p["x"], p["y"], p["z"]], rec["pos"][k, i])
    # x, y, z, w in the file; w, x, y, z in the recording
    np.testing.assert_array_equal([q["w"], q["x"], q["y"], q["z"]], rec["quat"][k, i])
    # the same pose in /tf, and the reference with its yaw as a turn about z
    _, tf = _messages(out, "/tf")[k]
    (frame,) = [f for f in tf["transforms"] if f["child_frame_id"] == "drone2"]
    assert frame["parent_frame_id"] == "world" and frame["translation"] == p
    _, refs = _messages(out, "/references")[k]
    r = refs["poses"][i]
    np.testing.assert_array_equal([r["position"][a] for a in "xyz"], rec["ref_pos"][k, i])
    yaw = rec["ref_yaw"][k, i]
    assert r["orientation"] == pytest.approx(
        {"x": 0, "y": 0, "z": np.sin(yaw / 2), "w": np.cos(yaw / 2)}
    )
    _, speeds = _messages(out, "/rotor_speeds")[k]
    np.testing.assert_array_equal(speeds["drones"][i]["commanded"], rec["rotor_speed"][k, i])
    assert speeds["drones"][i]["thrust"] == rec["wrench"][k, i, 0]
    _, contacts = _messages(out, "/contacts")[k]
    assert contacts["drones"][i] == {
        "name": "drone2",
        "obstacle": False,
        "drone": False,
        "floor": False,
        "crashed": False,
    }


def test_obstacles_are_their_exact_shapes_in_frames_that_move_with_them(
    cli: Callable[..., CliResult], recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run.mcap"
    assert cli("export", recording, out)[0] == 0
    rec = load_recording(recording)
    ((_, update),) = _messages(out, "/obstacles")
    sphere, cube, capsule, mesh = update["entities"]
    names = rec.meta["obstacle_names"]
    assert [e["frame_id"] for e in update["entities"]] == names
    assert all(e["frame_locked"] for e in update["entities"])
    # tiny.yaml: the sphere's radius 1 m, the cube's half size 0.5 m (hand values)
    assert [s["size"] for s in sphere["spheres"]] == [{"x": 2.0, "y": 2.0, "z": 2.0}]
    assert sphere["cubes"] == sphere["cylinders"] == []
    assert [c["size"] for c in cube["cubes"]] == [{"x": 1.0, "y": 1.0, "z": 1.0}]
    # the capsule: a 0.5 m wide, 1 m long cylinder and two 0.5 m balls at its ends, +-0.5 m
    # along its axis; turned 90 degrees about x, its frame maps its z to the world's -y
    (cyl,) = capsule["cylinders"]
    assert cyl["size"] == {"x": 0.5, "y": 0.5, "z": 1.0}
    ends = sorted(tuple(s["pose"]["position"][a] for a in "xyz") for s in capsule["spheres"])
    assert ends == [pytest.approx((0, 0, -0.5)), pytest.approx((0, 0, 0.5))]
    # the mesh: its points, placed by the primitive's pose, are the tetrahedron's corners
    # (MuJoCo keeps mesh points in float32), and its four faces index them
    (tri,) = mesh["triangles"]
    pose = tri["pose"]
    wxyz = np.array([pose["orientation"][a] for a in "wxyz"])
    points = np.array([[v[a] for a in "xyz"] for v in tri["points"]])
    placed = points @ quat_to_mat(wxyz).T + [pose["position"][a] for a in "xyz"]
    corners = sorted(tuple(p) for p in np.round(placed, 6) + 0.0)
    assert corners == sorted(tuple(p) for p in TETRAHEDRON)
    assert len(tri["indices"]) == 12 and set(tri["indices"]) == {0, 1, 2, 3}
    transforms = [m["transforms"] for _, m in _messages(out, "/tf")]
    frames = [{f["child_frame_id"]: f for f in tf} for tf in transforms]
    turn = frames[0][names[2]]["rotation"]
    s = np.sqrt(0.5)
    assert turn == pytest.approx({"x": s, "y": 0, "z": 0, "w": s})
    # the moving sphere's frame in every sample, the still ones' in the first only
    assert [names[0] in f for f in frames] == [True] * len(frames)
    still = names[1:]
    assert [any(n in f for n in still) for f in frames[1:]] == [False] * (len(frames) - 1)
    assert all(n in frames[0] for n in still)
    k = 17
    where = frames[k][names[0]]["translation"]
    np.testing.assert_array_equal([where[a] for a in "xyz"], rec["obstacle_pos"][k, 0])
    assert rec["obstacle_pos"][k, 0, 0] > rec["obstacle_pos"][0, 0, 0]  # it moved


def test_bad_names_are_one_line_and_leave_no_file(
    cli: Callable[..., CliResult], recording: Path, tmp_path: Path
) -> None:
    rc, _, err = cli("export", recording, tmp_path / "run.json")
    assert rc == 2 and err.count("\n") == 1 and "must end in .mcap" in err
    rc, _, err = cli("export", tmp_path / "missing.npz", tmp_path / "run.mcap")
    assert (
        rc == 2 and err.strip() == f"mjswarm: error: {tmp_path / 'missing.npz'}: no such recording"
    )
    rc, _, err = cli("export", recording, tmp_path / "no" / "run.mcap")
    assert rc == 2 and "does not exist" in err
    assert list(tmp_path.iterdir()) == []


def test_a_failure_while_writing_leaves_no_file(
    recording: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mjswarm.errors import RecordingError
    from mjswarm.io import mcap_export

    calls = []

    def failing(*args: Any) -> Any:
        calls.append(args[1])
        if len(calls) > 3:
            raise RecordingError("stop")
        return real(*args)

    real = mcap_export._row
    monkeypatch.setattr(mcap_export, "_row", failing)
    with pytest.raises(RecordingError, match="stop"):
        mcap_export.export_mcap(recording, tmp_path / "run.mcap")
    assert calls == [0, 1, 2, 3] and list(tmp_path.iterdir()) == []
