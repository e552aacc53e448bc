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
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no output left behind
