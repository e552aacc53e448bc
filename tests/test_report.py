"""Report: the table and JSON carry compute_metrics' numbers; bad recordings for every command."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from mjswarm.cli.main import main
from mjswarm.io.metrics import compute_metrics
from mjswarm.io.record import load_recording
from mjswarm.io.report import json_ready

TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "tiny.npz"
    assert main(["sim", str(TINY), "--duration", "1", "--out", str(path), "-q"]) == 0
    return path


def test_table_shows_the_metrics_and_verdict(recording: Path, capsys) -> None:
    assert main(["report", str(recording), "--settle-time", "0.5"]) == 0
    out = capsys.readouterr().out
    rec = load_recording(recording)
    m = compute_metrics(rec.arrays, rec.meta, settle_time=0.5)
    rows, columns = {}, set()
    for line in out.splitlines():
        match = re.match(r"^\s*(\S.*?)\s{2,}(\S.*)$", line)
        if match:
            rows[match.group(1)] = match.group(2)
            columns.add(match.start(2))
    assert len(columns) == 1  # every value starts in the same column
    for p in m["slot_error"]["per_follower"]:
        assert f"{p['rms']:.3f} m / {p['max']:.3f} m" in rows[p["drone"]]
    assert f"{m['min_clearance']:.3f} m" in rows["min obstacle clearance"]
    assert f"{m['min_inter_agent_distance']:.3f} m" in rows["min inter-agent distance"]
    assert rows["collisions total"].split()[-1] == str(m["collisions"]["total"])
    assert f"{m['leader_to_target_final']:.3f} m" in rows["leader to target (final)"]
    verdict = rows["verdict"].split()[0]
    assert verdict == ("SUCCESS" if m["success"] else "FAILURE")
    for reason in m["failure_reasons"]:
        assert reason in rows["verdict"]


def test_json_parses_and_equals_the_metrics(recording: Path, capsys) -> None:
    assert main(["report", str(recording), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rec = load_recording(recording)
    expected = json_ready(compute_metrics(rec.arrays, rec.meta))
    assert data == json.loads(json.dumps(expected))
    # 1 s is shorter than the default settling time: no slot statistics, as null (strict JSON)
    assert data["slot_error"]["per_follower"][0]["rms"] is None
    assert "success" in data


def _bad(kind: str, good: Path, folder: Path) -> Path:
    path = folder / f"{kind}.npz"
    if kind == "missing_file":
        return path
    if kind == "truncated":
        raw = good.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])
        return path
    if kind == "foreign":
        np.savez(path, weights=np.arange(4.0), labels=np.array(["a", "b"]))
        return path
    if kind == "not_npz":  # a pickle under an .npz name: refused by its first bytes
        import pickle

        path.write_bytes(pickle.dumps({"pos": [0.0, 0.0, 5.0]}))
        return path
    if kind == "objects":  # an archive holding a Python object: never unpickled
        np.savez(path, meta=np.array([{"schema_version": 2}], dtype=object))
        return path
    with np.load(good, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    if kind == "future":
        meta = json.loads(str(arrays["meta"]))
        meta["schema_version"] = 99
        arrays["meta"] = np.array(json.dumps(meta))
    elif kind == "missing_key":
        del arrays["pos"]
    np.savez(path, **arrays)
    return path


BAD = {
    "missing_file": "no such recording",
    "truncated": "not a readable .npz recording",
    "foreign": "not an mjswarm recording (no 'meta')",
    "future": "schema version 99 is newer",
    "missing_key": "missing key 'pos'",
    "not_npz": "not an .npz archive",
    "objects": "not an mjswarm recording (it holds pickled Python objects)",
}


@pytest.mark.parametrize("kind", sorted(BAD))
@pytest.mark.parametrize("command", ["replay", "plot", "report"])
def test_bad_recordings_are_one_line_errors(
    recording: Path, tmp_path: Path, kind: str, command: str, capsys
) -> None:
    bad = _bad(kind, recording, tmp_path)
    extra = {
        "replay": ["--video", str(tmp_path / "out.mp4")],
        "plot": ["-o", str(tmp_path / "figs")],
        "report": [],
    }[command]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([command, str(bad), *extra]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("mjswarm: error: ") and err.count("\n") == 1, err
    assert BAD[kind] in err and bad.name in err
    assert "Traceback" not in err + captured.out
    assert "allow_pickle" not in err  # no advice to unpickle a stranger's file
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no output left behind


def _hand_made(path: Path, *, truncated: bool) -> None:
    # one drone along y = 0 from x = -10 to 10 m in 20 s (rows 0.1 s apart) past a sphere of
    # radius 1 m at (0, 3, 5); drone radius 0.25 m. Least clearance at x = 0: 3 - 1 - 0.25 =
    # 1.75 m; within 5 m of clearance while sqrt(x^2 + 9) < 6.25: last at x = 5.4 m, t = 15.4 s
    t = np.arange(201) / 10.0
    pos = np.stack([t - 10.0, np.zeros_like(t), np.full_like(t, 5.0)], axis=-1)[:, None]
    nan = np.full((201, 1, 4), np.nan)
    arrays = {
        "time": t,
        "pos": pos,
        "quat": np.tile([1.0, 0, 0, 0], (201, 1, 1)),
        "vel": np.tile([1.0, 0, 0], (201, 1, 1)),
        "omega": np.zeros((201, 1, 3)),
        "rotor_speed": nan.copy(),
        "wrench": nan.copy(),
        "ref_pos": pos.copy(),
        "ref_vel": np.zeros((201, 1, 3)),
        "ref_acc": np.zeros((201, 1, 3)),
        "ref_yaw": np.zeros((201, 1)),
        "obstacle_pos": np.tile([0.0, 3.0, 5.0], (201, 1, 1)),
        "obstacle_vel": np.zeros((201, 1, 3)),
        "obstacle_radius": np.array([1.0]),
        "target_pos": np.full((201, 3), np.nan),
        "contact_obstacle": np.zeros((201, 1), bool),
        "contact_drone": np.zeros((201, 1), bool),
        "drone_radius": np.array(0.25),
        "scene_xml": np.array(""),
    }
    for key in ("ref_pos", "ref_vel", "ref_acc", "ref_yaw"):
        arrays[key][-1] = np.nan  # the final state: nothing commanded after it
    meta = {
        "schema_version": 2,
        "mission": "by hand",
        "drone_names": ["solo"],
        "leader_index": 0,
        "formation_offsets": [[0, 0, 0]],
        "truncated": truncated,
    }
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)


def test_report_of_a_hand_made_recording_shows_the_known_numbers(tmp_path: Path, capsys) -> None:
    path = tmp_path / "by_hand.npz"
    _hand_made(path, truncated=False)
    assert main(["report", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["min_clearance"] == pytest.approx(1.75, abs=1e-12)
    assert data["last_obstacle_time"] == pytest.approx(15.4, abs=1e-12)
    assert data["collisions"]["total"] == 0 and data["min_inter_agent_distance"] is None
    assert data["path_length_ratio"]["max"] == pytest.approx(1.0, abs=1e-12)
    assert data["success"] is True
    assert main(["report", str(path)]) == 0
    table = capsys.readouterr().out
    assert re.search(r"min obstacle clearance\s+1\.750 m", table)
    assert re.search(r"last obstacle encounter\s+15\.40 s", table)
    assert re.search(r"verdict\s+SUCCESS", table)
    assert "truncated" not in table


def test_report_says_when_a_recording_is_truncated(tmp_path: Path, capsys) -> None:
    path = tmp_path / "cut.npz"
    _hand_made(path, truncated=True)
    assert main(["report", str(path)]) == 0
    assert re.search(r"^truncated\s+yes", capsys.readouterr().out, flags=re.MULTILINE)


def test_report_shows_floor_clearance_crashes_and_the_formation_bound(tmp_path: Path, capsys):
    # the hand-made run above, with the columns of a current recording: the exact
    # clearance to the sphere (least 1.75 m) is recorded as measured within 8.3 m; the
    # drone sinks onto the floor at t = 12 s (floor clearance -0.01 m from then) and is
    # marked crashed there
    path = tmp_path / "by_hand.npz"
    _hand_made(path, truncated=False)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    t = arrays["time"]
    x = t - 10.0
    clear = np.sqrt(x**2 + 9.0) - 1.25
    floor = np.where(t < 12.0, 4.96, -0.01)[:, None]
    down = (t >= 12.0)[:, None]
    arrays.update(
        clearance=np.where(clear < 8.3, clear, np.inf)[:, None],
        floor_clearance=floor,
        contact_floor=down.copy(),
        crashed=down.copy(),
    )
    meta = json.loads(str(arrays["meta"]))
    meta.update(clearance_range=8.3, crash_time=[12.0], crash_reason=["floor"], leader_path="hover")
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    assert main(["report", str(path)]) == 0
    table = capsys.readouterr().out
    assert re.search(r"min obstacle clearance\s+1\.750 m$", table, flags=re.MULTILINE)
    assert re.search(r"min floor clearance\s+-0\.010 m$", table, flags=re.MULTILINE)
    assert re.search(r"collisions drone-floor\s+1 by distance, 1 by contact", table)
    assert re.search(r"crashes\s+1$", table, flags=re.MULTILINE)
    assert re.search(r"solo crashed\s+t = 12\.000 s \(floor\)", table)
    assert re.search(r"verdict\s+FAILURE \(collision, crash\)", table)
    assert "formation bound" not in table  # a hover mission of one drone: no bound
    assert main(["report", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["crashes"] == [{"drone": "solo", "time": 12.0, "reason": "floor"}]
    assert data["clearance"] == {"source": "recorded", "range": 8.3}


def test_crash_lines_name_each_crashed_drone_in_the_order_they_crashed() -> None:
    from mjswarm.io.report import crash_lines

    lines = crash_lines(
        ["drone0", "drone1", "drone2", "drone3"],
        np.array([2.5, np.nan, 0.75, 1.0]),
        np.array(["spin", "", "obstacle", "tilt"]),
    )
    assert lines == [
        "drone2 crashed at t = 0.750 s (touched an obstacle)",
        "drone3 crashed at t = 1.000 s (tipped over)",
        "drone0 crashed at t = 2.500 s (spun out)",
    ]
    assert crash_lines(["a"], [None], [""]) == []
