"""Bad input to the CLI: exit code 2, one line on stderr naming the problem, no output.

Each case writes its input into a fresh folder, runs ``mjswarm.cli.main``
in-process from that folder with an output file (``--out``, ``--video`` or
``-o``) in it, and checks that neither the output nor a temporary ``.*.part*``
file nor anything else is left there. One case runs as a real subprocess to prove that no traceback
reaches the terminal.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml

import mjswarm
from mjswarm.cli.main import main

ERROR_LINE = re.compile(r"^mjswarm( sim| build)?: error: \S")


@dataclass(frozen=True)
class Case:
    """One malformed input.

    Attributes:
        argv: the command line; ``{in}`` is the input file, ``{dir}`` the case's folder.
        keyword: a word the message must contain (case-insensitive).
        content: the input file's text, or a function editing the tiny mission mapping.
        suffix: the input file's suffix.
        output: the file the command would write, relative to the case's folder.
    """

    argv: tuple[str, ...]
    keyword: str
    content: str | Callable[[dict[str, Any]], None] | None = None
    suffix: str = ".yaml"
    output: str = "out.npz"


def _set(section: str, **values: Any) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        m.setdefault(section, {}).update(values)

    return edit


def _edits(*edits: Callable[[dict[str, Any]], None]) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        for one in edits:
            one(m)

    return edit


#: a drone leaving the swarm (the paper and none planners fly it; the others refuse)
_LEAVE = _set("network", events=[{"time": 1.0, "drone": 1, "kind": "leave"}])


def _nan_start(m: dict[str, Any]) -> None:
    m["drones"]["start"][1][2] = math.nan  # written as .nan by the YAML dumper


def _negative_radius(m: dict[str, Any]) -> None:
    m["obstacles"][0]["radius"] = -1.0


def _same_obstacle_names(m: dict[str, Any]) -> None:
    for ob in m["obstacles"]:
        ob["name"] = "rock"


def _bad_leader_offset(m: dict[str, Any]) -> None:
    m["formation"]["offsets"][0] = [1.0, 0.0, 0.0]


SIM = ("sim", "{in}", "--out", "{dir}/out.npz", "-q")
TINY = ("sim", "{tiny}", "--out", "{dir}/out.npz", "-q")

CASES: dict[str, Case] = {
    "broken_xml": Case(SIM, "not a valid MJCF", "<mujoco><worldbody>\n", ".xml"),
    "xml_without_mission": Case(
        SIM,
        "not an mjswarm scene",
        '<mujoco><worldbody><geom size="1"/></worldbody></mujoco>\n',
        ".xml",
    ),
    "broken_yaml": Case(SIM, "invalid YAML", "name: tiny\ndrones: {start: [[0, 0, 5]\n"),
    "yaml_not_a_mapping": Case(SIM, "expected a mapping", "- just\n- a list\n"),
    "unknown_key": Case(SIM, "drones.colour", _set("drones", colour="red")),
    "wrong_type": Case(SIM, "timing.duration", _set("timing", duration="long")),
    "nan_position": Case(SIM, "finite", _nan_start),
    "negative_radius": Case(SIM, "obstacles[0].radius", _negative_radius),
    "zero_drones": Case(SIM, "drones.start", _set("drones", start=[])),
    "duplicate_drone_names": Case(SIM, "duplicate name 'a'", _set("drones", names=["a", "a", "b"])),
    "duplicate_obstacle_names": Case(SIM, "duplicate name 'rock'", _same_obstacle_names),
    "missing_file": Case(("sim", "{dir}/nothing.yaml", "--out", "{dir}/out.npz"), "no such"),
    "not_a_scene_suffix": Case(SIM, "expected a scene .xml", "name: x\n", ".txt"),
    "out_folder_missing": Case(
        ("sim", "{tiny}", "--out", "{dir}/no/such/folder/out.npz"),
        "does not exist",
        output="no/such/folder/out.npz",
    ),
    "out_is_a_folder": Case(("sim", "{tiny}", "--out", "{dir}"), "is a folder", output="."),
    "control_period": Case(SIM, "whole multiple", _set("timing", dt_physics=0.003)),
    "leader_out_of_range": Case(SIM, "out of range", _set("drones", leader=3)),
    "leader_offset_not_zero": Case(SIM, "leader's row", _bad_leader_offset),
    "drones_too_close": Case(
        SIM, "closer than twice", _set("drones", start=[[0, 0, 5], [0.5, 0, 5], [0, -3, 5]])
    ),
    "unknown_controller": Case(SIM, "controller.type", _set("controller", type="pid")),
    "network_unknown_key": Case(SIM, "network.dealy", _set("network", dealy=0.1)),
    "network_unknown_loss": Case(SIM, "network.loss.type", _set("network", loss={"type": "x"})),
    "loss_above_one": Case((*TINY, "--loss", "1.5"), "--loss"),
    "negative_delay": Case((*TINY, "--delay", "-5"), "--delay"),
    "network_events_on_orca": Case(
        SIM, "network.events: the orca planner", _edits(_set("planner", type="orca"), _LEAVE)
    ),
    "negative_duration": Case((*TINY, "--duration", "-1"), "--duration"),
    "nan_duration": Case((*TINY, "--duration", "nan"), "--duration"),
    "odd_width": Case(
        ("sim", "{tiny}", "--video", "{dir}/out.mp4", "--width", "161", "--height", "120"),
        "even",
        output="out.mp4",
    ),
    "unknown_camera": Case(
        ("sim", "{tiny}", "--video", "{dir}/out.mp4", "--camera", "nose", "--duration", "0.1"),
        "overview",
        output="out.mp4",
    ),
    "same_camera_twice": Case(
        ("sim", "{tiny}", "--video", "{dir}/out.mp4", "--camera", "top", "--camera", "top"),
        "must differ",
        output="out.mp4",
    ),
    "build_bad_mission": Case(
        ("build", "{in}", "-o", "{dir}/scene.xml"),
        "drones.colour",
        _set("drones", colour="red"),
        output="scene.xml",
    ),
    "build_wrong_suffix": Case(
        ("build", "{tiny}", "-o", "{dir}/scene.txt"), ".xml", output="scene.txt"
    ),
}


def _prepare(case: Case, folder: Path, tiny_yaml: Path) -> list[str]:
    source = folder / f"input{case.suffix}"
    if callable(case.content):
        mission = copy.deepcopy(yaml.safe_load(tiny_yaml.read_text(encoding="utf-8")))
        case.content(mission)
        source.write_text(yaml.safe_dump(mission), encoding="utf-8")
    elif case.content is not None:
        source.write_text(case.content, encoding="utf-8")
    fill = {"{in}": str(source), "{dir}": str(folder), "{tiny}": str(tiny_yaml)}
    argv = []
    for arg in case.argv:
        for key, value in fill.items():
            arg = arg.replace(key, value)
        argv.append(arg)
    return argv


def _leftovers(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".*") if ".part" in p.name]


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_and_exit_2(
    name: str, tmp_path: Path, tiny_yaml: Path, cli, monkeypatch: pytest.MonkeyPatch
):
    case = CASES[name]
    argv = _prepare(case, tmp_path, tiny_yaml)
    monkeypatch.chdir(tmp_path)  # whatever the command leaves in the current folder is seen
    before = set(tmp_path.iterdir())
    rc, out, err = cli(*argv)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert ERROR_LINE.match(lines[0]), lines[0]
    assert case.keyword.lower() in lines[0].lower()
    assert "Traceback" not in err and "Traceback" not in out
    target = tmp_path / case.output
    if case.output != ".":
        assert not target.exists()
    assert not _leftovers(tmp_path)
    assert set(tmp_path.iterdir()) == before  # nothing else written either


def test_there_are_at_least_twelve_distinct_cases() -> None:
    assert len(CASES) >= 12
    assert len({c.keyword for c in CASES.values()}) >= 12


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0,
    reason="root writes into read-only folders; out_is_a_folder covers the case",
)
def test_read_only_output_folder(tmp_path: Path, tiny_yaml: Path, cli) -> None:
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        rc, _, err = cli("sim", tiny_yaml, "--out", folder / "out.npz", "-q")
        assert rc == 2
        assert len(err.strip().splitlines()) == 1
        assert "not writable" in err
        assert not list(folder.iterdir())
    finally:
        folder.chmod(0o755)


def test_existing_output_survives_a_failed_run(tmp_path: Path, cli) -> None:
    out = tmp_path / "keep.npz"
    out.write_bytes(b"previous result")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [\n", encoding="utf-8")
    rc, _, _ = cli("sim", bad, "--out", out, "-q")
    assert rc == 2
    assert out.read_bytes() == b"previous result"
    assert not _leftovers(tmp_path)


def test_version(cli) -> None:
    rc, out, _ = cli("--version")
    assert rc == 0
    assert out.strip() == f"mjswarm {mjswarm.__version__}"


def test_subprocess_prints_one_line_without_traceback(tmp_path: Path, repo_root: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: tiny\ntiming: {duration: .nan}\n", encoding="utf-8")
    out = tmp_path / "out.npz"
    paths = os.pathsep.join(p for p in (str(repo_root), os.environ.get("PYTHONPATH", "")) if p)
    env = dict(os.environ, PYTHONPATH=paths)
    proc = subprocess.run(
        [sys.executable, "-m", "mjswarm.cli", "sim", str(bad), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mjswarm: error: ")
    assert "timing.duration" in lines[0]
    assert proc.stdout == ""
    assert not out.exists()
    assert not _leftovers(tmp_path)


def _message(name: str, tmp_path: Path, tiny_yaml: Path) -> str:
    argv = _prepare(CASES[name], tmp_path, tiny_yaml)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert main(argv) == 2
    return err.getvalue().strip()


@pytest.mark.parametrize(
    ("name", "check"),
    [
        pytest.param(
            "zero_drones",
            lambda msg, source: "at least one drone" in msg,
            id="zero_drones_says_why",
        ),
        pytest.param(
            "yaml_not_a_mapping",
            lambda msg, source: ": :" not in msg,
            id="root_not_a_mapping_has_no_empty_location",
        ),
        pytest.param(
            "drones_too_close",
            lambda msg, source: source in msg,
            id="too_close_names_the_file",
        ),
        pytest.param("leader_out_of_range", lambda msg, source: source in msg, id="names_file"),
    ],
)
def test_message_wording(name: str, check: Any, tmp_path: Path, tiny_yaml: Path) -> None:
    msg = _message(name, tmp_path, tiny_yaml)
    source = str(tmp_path / f"input{CASES[name].suffix}")
    assert check(msg, source), msg
