"""The command line's contract, case by case: exit codes, one-line errors, no stray files.

A battery of malformed inputs and of runs that fail (:data:`BATTERY`) runs ``mjswarm.cli.main``
in-process, each case in a fresh folder that is also the current one: the documented exit code
(2, or 1 for a run that diverges), exactly one line on stderr naming the problem, no
``Traceback``, nothing on stdout and no new file in the folder (listed before and after; a
``MUJOCO_LOG.TXT`` would be one). Then
the promises kept by runs that work: ``--assert-success`` without output files, ``--record-hz``
recording exactly the rate asked, one video per ``--camera``, ``--no-markers`` and
``--no-trails`` each removing only their own decorations, the exit-2 line of a renderer that
cannot start, and SIGINT / SIGTERM sent to a real ``python -m mjswarm sim`` subprocess, which
must leave a valid recording marked truncated, a playable shorter video and nothing else.
"""

from __future__ import annotations

import ast
import copy
import json
import math
import os
import re
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from mjswarm.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "tests" / "data" / "tiny.yaml"
ERROR_LINE = re.compile(r"^mjswarm( [a-z]+)?: (error|internal error): \S")

Setup = Callable[[Path, Path], None]  # (case folder, a good recording) -> None


@dataclass(frozen=True)
class Case:
    """One malformed input or option.

    Attributes:
        argv: the command line; ``{dir}`` is the case's folder, ``{tiny}`` the tiny mission,
            ``{in}`` the case's input file (``input`` + ``suffix``), ``{rec}`` a good recording
            outside the folder.
        keyword: a regular expression the error line must match (case-insensitive).
        content: the input file's text, or a function editing the tiny mission mapping.
        suffix: the input file's suffix.
        setup: makes other inputs in the folder.
        code: the exit code.
        env: environment variables set for the case.
    """

    argv: tuple[str, ...]
    keyword: str
    content: str | bytes | Callable[[dict[str, Any]], None] | None = None
    suffix: str = ".yaml"
    setup: Setup | None = None
    code: int = 2
    env: dict[str, str] = field(default_factory=dict)


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """Set ``a.b[0].c`` in the mission mapping."""
    keys = [int(k) if k.isdigit() else k for k in re.findall(r"[^.\[\]]+", path)]

    def edit(m: dict[str, Any]) -> None:
        node: Any = m
        for k in keys[:-1]:
            if isinstance(k, str) and k not in node:
                node[k] = {}
            node = node[k]
        node[keys[-1]] = value

    return edit


def _recording_variant(kind: str) -> Setup:
    """A broken copy of the good recording as ``{dir}/bad.npz``."""

    def make(folder: Path, good: Path) -> None:
        bad = folder / "bad.npz"
        if kind == "truncated":
            raw = good.read_bytes()
            bad.write_bytes(raw[: len(raw) // 3])
        elif kind == "garbage":
            bad.write_bytes(b"PK\x03\x04 this is not a zip archive at all" * 20)
        elif kind == "empty":
            bad.write_bytes(b"")
        elif kind == "folder":
            bad.mkdir()
        else:
            with np.load(good, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            if kind == "bad_meta":
                arrays["meta"] = np.array("{not json")
            elif kind == "wrong_dtype":
                arrays["pos"] = arrays["pos"].astype(np.float32)
            elif kind == "no_samples":
                for key in ("time", "pos", "quat", "vel", "omega"):
                    arrays[key] = arrays[key][:0]
            np.savez(bad, **arrays)

    return make


def _diverging(m: dict[str, Any]) -> None:
    """A force of 1e300 N on every drone: MuJoCo's acceleration overflows at the first step."""
    m.setdefault("physics", {})["forces"] = [{"type": "constant", "force": [0, 0, 1e300]}]


def _folder_named(name: str) -> Setup:
    def make(folder: Path, good: Path) -> None:
        (folder / name).mkdir()

    return make


OUT = ("--out", "{dir}/out.npz", "-q")
SIM = ("sim", "{in}", *OUT)
TINY_SIM = ("sim", "{tiny}", *OUT)
VIDEO = ("sim", "{tiny}", "--video", "{dir}/v.mp4", "-q")
SWEEP = ("sweep", "{tiny}", "--duration", "0.2", "-o", "{dir}/rows.csv")

BATTERY: dict[str, Case] = {
    # ---------------------------------------------- unknown keys, one per mission section
    "unknown_top_level_key": Case(SIM, r"colour", _set("colour", "red")),
    "unknown_timing_key": Case(SIM, r"timing\.tick", _set("timing.tick", 1)),
    "unknown_arena_key": Case(SIM, r"arena\.floor", _set("arena.floor", 0)),
    "unknown_drones_key": Case(SIM, r"drones\.size", _set("drones.size", 1)),
    "unknown_formation_key": Case(SIM, r"formation\.gap", _set("formation.gap", 1)),
    "unknown_leader_key": Case(SIM, r"leader\.sped", _set("leader.sped", 2.0)),
    "unknown_target_key": Case(SIM, r"target\.colour", _set("target.colour", "red")),
    "unknown_obstacle_key": Case(SIM, r"obstacles\[0\]\.colour", _set("obstacles[0].colour", 1)),
    "unknown_motion_key": Case(
        SIM, r"obstacles\[0\]\.motion\.wobble", _set("obstacles[0].motion.wobble", 1)
    ),
    "unknown_render_key": Case(SIM, r"render\.zoom", _set("render.zoom", 2)),
    "unknown_physics_key": Case(SIM, r"physics\.drag", _set("physics.drag", 0.1)),
    "unknown_planner_key": Case(SIM, r"planner\.horizon", _set("planner.horizon", 3)),
    "unknown_baseline_gain": Case(
        SIM, r"controller\.baseline\.kp_poss", _set("controller.baseline", {"kp_poss": 1.0})
    ),
    "unknown_mpc_setting": Case(
        SIM,
        r"controller\.mpc\.horizonn",
        lambda m: m.update(controller={"type": "mpc", "mpc": {"horizonn": 3}}),
    ),
    "unknown_apf_key": Case(SIM, r"apf\.bogus", _set("apf.bogus", 1)),
    # ------------------------------------------------------------ wrong types and values
    "control_hz_not_a_number": Case(SIM, r"timing\.control_hz", _set("timing.control_hz", "x")),
    "start_not_a_list": Case(SIM, r"drones\.start", _set("drones.start", "here")),
    "radius_a_list": Case(SIM, r"obstacles\[0\]\.radius", _set("obstacles[0].radius", [1])),
    "width_not_whole": Case(SIM, r"render\.width", _set("render.width", 12.5)),
    "infinite_target": Case(SIM, r"target\.pos.*finite", _set("target.pos", [1, math.inf, 5])),
    "nan_arena": Case(SIM, r"arena\.upper.*finite", _set("arena.upper", [20, math.nan, 20])),
    "negative_box_size": Case(
        SIM, r"obstacles\[1\]\.half_size", _set("obstacles[1].half_size", [0.5, -0.5, 0.5])
    ),
    "negative_mission_duration": Case(SIM, r"timing\.duration", _set("timing.duration", -1)),
    # ----------------------------------------------------------------------- input files
    "build_missing_mission": Case(("build", "{dir}/none.yaml", "-o", "{dir}/s.xml"), r"no such"),
    "scene_is_a_folder": Case(
        ("sim", "{dir}/d.yaml", *OUT), r"folder", setup=_folder_named("d.yaml")
    ),
    "yaml_not_utf8": Case(SIM, r"cannot read|utf-8", b"\xff\xfe\x00name: tiny\n"),
    "yaml_tabs_and_brackets": Case(SIM, r"invalid YAML", "name: [tiny\n\tdrones: {\n"),
    "empty_mission_file": Case(SIM, r"name|empty", ""),
    "xml_not_mjcf": Case(SIM, r"not a valid MJCF", "just some text, no markup\n", ".xml"),
    # ------------------------------------------------------------------ output suffixes
    "out_not_npz": Case(("sim", "{tiny}", "--out", "{dir}/traj.csv"), r"--out .*\.npz"),
    "out_without_suffix": Case(("sim", "{tiny}", "--out", "{dir}/traj"), r"no suffix"),
    "video_avi": Case(("sim", "{tiny}", "--video", "{dir}/v.avi"), r"--video .*\.mp4"),
    "metrics_not_json": Case(("sim", "{tiny}", "--metrics", "{dir}/m.txt"), r"--metrics .*\.json"),
    "build_output_yaml": Case(("build", "{tiny}", "-o", "{dir}/scene.yaml"), r"-o .*\.xml"),
    "replay_video_gif": Case(("replay", "{rec}", "--video", "{dir}/r.gif"), r"--video .*\.mp4"),
    "plot_output_png": Case(("plot", "{rec}", "-o", "{dir}/figs.png"), r"folder"),
    "sweep_rows_txt": Case(("sweep", "{tiny}", "--seeds", "0:2", "-o", "{dir}/r.txt"), r"\.csv"),
    "sweep_summary_csv": Case(
        ("sweep", "{tiny}", "--seeds", "0:2", "--summary", "{dir}/s.csv"), r"\.json"
    ),
    # ---------------------------------------------------------------------- --record-hz
    "record_hz_not_a_divisor": Case(
        (*TINY_SIM, "--record-hz", "30"), r"valid rates near it: 50, 33\.33333, 25, 20 Hz"
    ),
    "record_hz_above_control": Case((*TINY_SIM, "--record-hz", "1000"), r"above the control"),
    "record_hz_zero": Case((*TINY_SIM, "--record-hz", "0"), r"--record-hz.*positive"),
    "record_hz_text": Case((*TINY_SIM, "--record-hz", "fast"), r"--record-hz.*number"),
    # ------------------------------------------------------------------ cameras and video
    "replay_unknown_camera": Case(
        ("replay", "{rec}", "--video", "{dir}/r.mp4", "--camera", "nose"), r"unknown camera"
    ),
    "sim_camera_twice": Case((*VIDEO, "--camera", "top", "--camera", "top"), r"must differ"),
    "fps_zero": Case((*VIDEO, "--fps", "0"), r"--fps.*positive"),
    "fps_above_control_rate": Case((*VIDEO, "--fps", "500"), r"--fps 500: above the control"),
    "width_zero": Case((*VIDEO, "--width", "0"), r"--width.*positive"),
    "height_text": Case((*VIDEO, "--height", "tall"), r"--height.*whole"),
    "video_too_large": Case((*VIDEO, "--width", "4000", "--height", "100"), r"1920x1080"),
    # ------------------------------------------------------------------------ --duration
    "duration_zero": Case((*TINY_SIM, "--duration", "0"), r"--duration.*positive"),
    "duration_infinite": Case((*TINY_SIM, "--duration", "inf"), r"--duration"),
    "duration_nan": Case((*TINY_SIM, "--duration", "nan"), r"--duration"),
    "duration_too_long_to_record": Case((*TINY_SIM, "--duration", "1e9"), r"GiB|GB|bytes|memory"),
    # ---------------------------------------------------------------------------- seeds
    "seed_negative": Case((*TINY_SIM, "--seed", "-1"), r"seed must be >= 0"),
    "seed_fraction": Case((*TINY_SIM, "--seed", "1.5"), r"--seed.*whole"),
    "sweep_empty_range": Case((*SWEEP, "--seeds", "5:2"), r"empty range"),
    "sweep_repeated_seed": Case((*SWEEP, "--seeds", "1,2,1"), r"given twice"),
    "sweep_negative_seed": Case((*SWEEP, "--seeds=-3,2"), r"negative seed"),
    "sweep_seed_words": Case((*SWEEP, "--seeds", "all"), r"'all' is not a seed"),
    "sweep_zero_workers": Case((*SWEEP, "--seeds", "0:2", "--workers", "0"), r"--workers"),
    "sweep_too_long_to_record": Case(
        (*SWEEP, "--seeds", "0:2", "--perturb", "0.1", "--duration", "1e9"),
        r"recording 1e\+09 s .*TiB",
    ),
    # ------------------------------------------------------------------ bad recordings
    "report_missing_recording": Case(("report", "{dir}/none.npz"), r"no such recording"),
    "report_empty_recording": Case(
        ("report", "{dir}/bad.npz"),
        r"not a readable|not an \.npz archive",
        setup=_recording_variant("empty"),
    ),
    "plot_garbage_recording": Case(
        ("plot", "{dir}/bad.npz", "-o", "{dir}/figs"),
        r"not a readable",
        setup=_recording_variant("garbage"),
    ),
    "replay_truncated_recording": Case(
        ("replay", "{dir}/bad.npz", "--video", "{dir}/r.mp4"),
        r"not a readable",
        setup=_recording_variant("truncated"),
    ),
    "plot_truncated_recording": Case(
        ("plot", "{dir}/bad.npz", "-o", "{dir}/figs"),
        r"not a readable",
        setup=_recording_variant("truncated"),
    ),
    "report_recording_is_a_folder": Case(
        ("report", "{dir}/bad.npz"), r"bad\.npz", setup=_recording_variant("folder")
    ),
    "report_meta_not_json": Case(
        ("report", "{dir}/bad.npz"),
        r"'meta' is not valid JSON",
        setup=_recording_variant("bad_meta"),
    ),
    "replay_wrong_dtype": Case(
        ("replay", "{dir}/bad.npz", "--video", "{dir}/r.mp4"),
        r"'pos' has dtype float32",
        setup=_recording_variant("wrong_dtype"),
    ),
    "report_no_samples": Case(
        ("report", "{dir}/bad.npz"), r"no samples|samples", setup=_recording_variant("no_samples")
    ),
    # ---------------------------------------------------------------------- other options
    "report_settle_time_nan": Case(("report", "{rec}", "--settle-time", "nan"), r"--settle-time"),
    "plot_size_too_small": Case(("plot", "{rec}", "-o", "{dir}/f", "--size", "10x10"), r"100 to"),
    "plot_dpi_too_low": Case(("plot", "{rec}", "-o", "{dir}/f", "--dpi", "5"), r"dpi"),
    "replay_start_past_end": Case(
        ("replay", "{rec}", "--video", "{dir}/r.mp4", "--start", "99"), r"past the end"
    ),
    "unknown_controller": Case(
        (*TINY_SIM, "--controller", "pid"), r"--controller.*invalid choice: 'pid'.*'mpc'"
    ),
    "unknown_planner": Case(
        (*TINY_SIM, "--planner", "astar"), r"--planner.*invalid choice: 'astar'.*'paper', 'none'"
    ),
    "sweep_unknown_planner": Case((*SWEEP, "--seeds", "0:2", "--planner", "rrt"), r"'rrt'"),
    "unknown_field": Case((*TINY_SIM, "--apf", "wobbly"), r"--apf.*invalid choice"),
    "negative_perturb": Case((*TINY_SIM, "--perturb", "-1"), r"--perturb"),
    "unknown_subcommand": Case(("fly", "{tiny}"), r"invalid choice: 'fly'"),
    "build_output_missing_folder": Case(
        ("build", "{tiny}", "-o", "{dir}/no/such/scene.xml"), r"does not exist"
    ),
    # ---------------------------------------------------- runs that fail: exit code 1
    "sim_diverges": Case(
        SIM, r"simulation diverged in the tick starting at t = 0\.000 s", _diverging, code=1
    ),
    "sweep_every_run_diverges": Case(
        ("sweep", "{in}", "--seeds", "0:2", "--perturb", "0.1", "--workers", "1"),
        r"every run failed \(2 runs\); seed 0: DivergedError: simulation diverged",
        _diverging,
        code=1,
    ),
}


@pytest.fixture(scope="module")
def good_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("good") / "tiny.npz"
    assert main(["sim", str(TINY), "--duration", "1", "--out", str(path), "-q"]) == 0
    return path


def _prepare(case: Case, folder: Path, good: Path) -> list[str]:
    source = folder / f"input{case.suffix}"
    if callable(case.content):
        mission = copy.deepcopy(yaml.safe_load(TINY.read_text(encoding="utf-8")))
        case.content(mission)
        source.write_text(yaml.safe_dump(mission), encoding="utf-8")
    elif isinstance(case.content, bytes):
        source.write_bytes(case.content)
    elif case.content is not None:
        source.write_text(case.content, encoding="utf-8")
    if case.setup is not None:
        case.setup(folder, good)
    fill = {"{in}": str(source), "{dir}": str(folder), "{tiny}": str(TINY), "{rec}": str(good)}
    argv = []
    for arg in case.argv:
        for key, value in fill.items():
            arg = arg.replace(key, value)
        argv.append(arg)
    return argv


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_the_battery_has_at_least_forty_distinct_cases() -> None:
    assert len(BATTERY) >= 40
    assert len({c.keyword for c in BATTERY.values()}) >= 40


@pytest.mark.parametrize("name", list(BATTERY))
def test_battery(
    name: str,
    tmp_path: Path,
    good_recording: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    case = BATTERY[name]
    for key, value in case.env.items():
        monkeypatch.setenv(key, value)
    argv = _prepare(case, tmp_path, good_recording)
    monkeypatch.chdir(tmp_path)  # a stray file in the current folder (MUJOCO_LOG.TXT) is seen
    before = _listing(tmp_path)
    capsys.readouterr()
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse
        rc = int(exc.code) if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    assert rc == case.code, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert ERROR_LINE.match(lines[0]), lines[0]
    assert re.search(case.keyword, lines[0], re.IGNORECASE), lines[0]
    assert "Traceback" not in err + out
    assert out == ""
    assert _listing(tmp_path) == before  # nothing written, no hidden temporary file either


# ------------------------------------------------------------------ runs that work
def _run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_assert_success_without_output_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    metrics = tmp_path / "m.json"
    rc_file, _, _ = _run(capsys, "sim", TINY, "--metrics", metrics, "-q", "--assert-success")
    success = json.loads(metrics.read_text())["success"]
    metrics.unlink()
    rc, out, err = _run(capsys, "sim", TINY, "-q", "--assert-success")
    assert rc == rc_file == (0 if success else 1)
    assert ("mission verdict: failure" in err) == (not success)
    assert "Traceback" not in err and out == ""
    assert list(tmp_path.iterdir()) == []  # measured in memory


@pytest.mark.parametrize(("hz", "every"), [(100, 1), (50, 2), (25, 4), (20, 5), (10, 10)])
def test_record_hz_records_exactly_the_rate_asked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], hz: int, every: int
) -> None:
    from mjswarm.io.record import load_recording

    out = tmp_path / "r.npz"
    rc, _, err = _run(capsys, "sim", TINY, "--duration", "1", "--record-hz", hz, "--out", out, "-q")
    assert rc == 0, err
    rec = load_recording(out)
    assert rec.meta["record_dt"] == pytest.approx(1.0 / hz, rel=1e-12)
    np.testing.assert_allclose(np.diff(rec["time"]), 1.0 / hz, rtol=0, atol=1e-9)
    assert rec["time"].shape[0] == 100 // every + 1  # 1 s, both ends


def test_every_rate_a_refusal_lists_is_accepted_as_printed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mjswarm.cli.sim import record_interval
    from mjswarm.errors import ConfigError

    listed = []
    for control_hz, asked in ((100.0, 30.0), (100.0, 7.0), (60.0, 8.0), (240.0, 71.0)):
        with pytest.raises(ConfigError) as info:
            record_interval(asked, 1.0 / control_hz)
        text = re.search(r"valid rates near it: ([0-9., ]+) Hz", str(info.value))
        assert text, info.value
        rates = [r.strip() for r in text.group(1).split(",")]
        assert len(rates) == 4
        every = [record_interval(float(r), 1.0 / control_hz) for r in rates]
        assert every == list(range(every[0], every[0] + 4))  # control rate / k, k in a row
        listed += rates
    assert "33.33333" in listed and "8.571429" in listed
    out = tmp_path / "r.npz"
    rc, _, err = _run(capsys, "sim", TINY, "--duration", "0.3", "--record-hz", "33.33333",
                      "--out", out, "-q")  # fmt: skip
    assert rc == 0, err
    from mjswarm.io.record import load_recording

    rec = load_recording(out)
    assert rec.meta["record_dt"] == pytest.approx(0.03, rel=1e-12)  # exactly every third tick
    np.testing.assert_allclose(rec["time"], [0.0, 0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24,
                                             0.27, 0.3], atol=1e-9)  # fmt: skip


def test_planner_none_flies_the_references_without_any_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--planner none`` is the paper planner with the field off: ``--apf off``'s run exactly."""
    metrics = {}
    for name, flags in (("paper", ()), ("none", ("--planner", "none")), ("off", ("--apf", "off"))):
        path = tmp_path / f"{name}.json"
        rc, _, err = _run(capsys, "sim", TINY, "--metrics", path, "-q", *flags)
        assert rc == 0, err
        metrics[name] = json.loads(path.read_text())
    assert metrics["none"] == metrics["off"]
    assert metrics["none"]["min_clearance"] != metrics["paper"]["min_clearance"]
    rows, summary = tmp_path / "rows.csv", tmp_path / "s.json"
    sweep = ("sweep", TINY, "--seeds", "3", "--duration", "1", "--workers", "1")
    rc, _, err = _run(capsys, *sweep, "--planner", "none", "-o", rows, "--summary", summary)
    assert rc == 0, err
    assert json.loads(summary.read_text())["planner"] == "none"
    rc, _, err = _run(capsys, *sweep, "--apf", "off", "-o", tmp_path / "off.csv")
    assert rc == 0, err
    from mjswarm.experiments.runs import prepare

    def cells(path: Path) -> list[dict[str, str]]:
        text = path.read_text(encoding="utf-8").splitlines()
        return [dict(zip(text[0].split(","), line.split(","))) for line in text[1:]]

    drop = {"wall_time"}
    ours = [{k: v for k, v in r.items() if k not in drop} for r in cells(rows)]
    theirs = [{k: v for k, v in r.items() if k not in drop} for r in cells(tmp_path / "off.csv")]
    assert ours == theirs and ours[0]["ok"] == "True"
    assert prepare(TINY, planner="none").mission.planner == "none"
    with pytest.raises(Exception, match=r"unknown planner 'astar'; valid: paper, none"):
        prepare(TINY, planner="astar")


def test_a_diverging_run_prints_one_line_and_leaves_no_mujoco_log(tmp_path: Path) -> None:
    """Real processes (sim, and a sweep's pool workers): MuJoCo's own warning would be a second
    line on the terminal and a MUJOCO_LOG.TXT in the current folder."""
    mission = yaml.safe_load(TINY.read_text(encoding="utf-8"))
    _diverging(mission)
    source = tmp_path / "diverges.yaml"
    source.write_text(yaml.safe_dump(mission), encoding="utf-8")
    commands = {
        "sim": ["sim", source.name, "--duration", "1"],
        "sweep": ["sweep", source.name, "--seeds", "0:2", "--perturb", "0.1", "--workers", "2"],
    }
    for name, argv in commands.items():
        proc = subprocess.run(
            [sys.executable, "-m", "mjswarm", *argv],
            cwd=tmp_path,
            env=_env(),
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert proc.returncode == 1, (name, proc.stderr)
        lines = _without_compile_notice(proc.stderr)
        assert len(lines) == 1, (name, proc.stderr)
        assert lines[0].startswith("mjswarm: error: ") and "diverged" in lines[0], lines
        assert proc.stdout == "", (name, proc.stdout)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["diverges.yaml"], name


def test_mujoco_warnings_are_one_line_log_records_while_a_command_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import logging

    import mujoco

    from mjswarm.cli import logs

    monkeypatch.chdir(tmp_path)
    balls = "".join(f'<body pos="0 0 {0.1 * i}"><freejoint/><geom size="0.2"/></body>'
                    for i in range(30))  # fmt: skip
    model = mujoco.MjModel.from_xml_string(
        f'<mujoco><size memory="30K"/><worldbody><geom type="plane" size="5 5 .1"/>{balls}'
        "</worldbody></mujoco>"
    )
    records: list[logging.LogRecord] = []
    spy = logging.Handler(logging.DEBUG)
    spy.emit = records.append  # type: ignore[method-assign]
    mujoco_logger = logging.getLogger("mujoco")
    before = mujoco.get_mju_user_warning()
    logs.setup()
    mujoco_logger.addHandler(spy)
    old_level = mujoco_logger.level
    try:
        logs.route_mujoco_warnings()
        logs.route_mujoco_warnings()  # twice: still one handler to restore
        capsys.readouterr()
        mujoco.mj_step(model, mujoco.MjData(model))  # the arena is too small: two warnings
        unstable = "Nan, Inf or huge value in QACC at DOF 2. The simulation is unstable."
        logs.mujoco_warning(unstable)  # below the command's level: the DivergedError says it
        err = capsys.readouterr().err.splitlines()
        mujoco_logger.setLevel(logging.DEBUG)
        logs.mujoco_warning(unstable)
    finally:
        logs.restore_mujoco_warnings()
        mujoco_logger.removeHandler(spy)
        mujoco_logger.setLevel(old_level)
    assert len(err) == 2, err
    assert err[0].startswith("mjswarm: warning: Too many contacts.")
    assert err[1].startswith("mjswarm: warning: Insufficient arena memory")
    assert [r.levelno for r in records] == [logging.WARNING, logging.WARNING, logging.DEBUG]
    assert records[-1].getMessage() == unstable
    assert mujoco.get_mju_user_warning() is before  # MuJoCo's own handler is back
    assert list(tmp_path.iterdir()) == []
    rc, _, _ = _run(capsys, "sim", TINY, "--duration", "0.1", "-q")
    assert rc == 0 and mujoco.get_mju_user_warning() is before  # and after every command


def test_shared_options_are_defined_once_and_follow_the_registries(
    capsys: pytest.CaptureFixture[str],
) -> None:
    import argparse

    from mjswarm.cli.main import build_parser
    from mjswarm.control import CONTROLLERS
    from mjswarm.planning import PLANNERS
    from mjswarm.planning.apf import FIELDS

    def actions(parser: argparse.ArgumentParser) -> dict[str, dict[str, argparse.Action]]:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return {name: {a.dest: a for a in p._actions} for name, p in sub.choices.items()}

    def same(a: argparse.Action, b: argparse.Action) -> bool:
        keys = ("option_strings", "default", "help", "type", "choices", "metavar", "nargs")
        return all(getattr(a, k) == getattr(b, k) for k in keys)

    cmds = actions(build_parser())
    for dest in ("camera", "width", "height", "trails", "markers", "overlay", "ellipsoids"):
        assert same(cmds["sim"][dest], cmds["replay"][dest]), dest
    for dest, names in (
        ("controller", CONTROLLERS.names()),
        ("planner", PLANNERS.names()),
        ("apf", FIELDS),
    ):
        assert same(cmds["sim"][dest], cmds["sweep"][dest]), dest
        assert tuple(cmds["sim"][dest].choices) == tuple(names)
        assert all(n in str(cmds["sim"][dest].help) for n in names), dest
    # a controller registered before the command runs is one of its choices, named in the help
    CONTROLLERS.register("gentle", CONTROLLERS.get("baseline"))
    try:
        assert "gentle" in str(actions(build_parser())["sim"]["controller"].help)
        rc, _, err = _run(capsys, "sim", TINY, "--controller", "gentle", "--duration", "0.1", "-q")
        assert rc == 0, err
    finally:
        CONTROLLERS.unregister("gentle")
    with pytest.raises(SystemExit) as refused:
        main(["sim", str(TINY), "--controller", "gentle", "--duration", "0.1", "-q"])
    assert refused.value.code == 2 and "invalid choice: 'gentle'" in capsys.readouterr().err


def test_sigterm_handler_is_only_installed_while_a_command_runs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    rc, _, _ = _run(capsys, "sim", TINY, "--duration", "0.1", "--out", tmp_path / "o.npz", "-q")
    assert rc == 0
    rc, _, _ = _run(capsys, "report", tmp_path / "missing.npz")
    assert rc == 2
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_an_internal_error_is_one_line_and_exit_1(
    tmp_path: Path,
    good_recording: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import mjswarm.io.report

    def broken(*args: Any, **kwargs: Any) -> Any:
        return 1 / 0

    monkeypatch.setattr(mjswarm.io.report, "recording_metrics", broken)
    rc, out, err = _run(capsys, "report", good_recording)
    assert rc == 1
    assert err.splitlines() == [
        "mjswarm: internal error: ZeroDivisionError: division by zero "
        "(a bug; MJSWARM_TRACEBACK=1 shows the traceback)"
    ]
    assert out == ""
    monkeypatch.setenv("MJSWARM_TRACEBACK", "1")
    with pytest.raises(ZeroDivisionError):
        main(["report", str(good_recording)])


def test_library_modules_hold_no_command_line_code() -> None:
    """No print, argparse, terminal stream or ``mjswarm.cli`` import outside ``mjswarm/cli``."""
    package = ROOT / "mjswarm"
    offences = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package)
        if rel.parts[0] == "cli" or rel.name == "__main__.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            bad = None
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                bad = "print()"
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
                if "argparse" in names or any(n.startswith("mjswarm.cli") for n in names):
                    bad = f"import {', '.join(names)}"
            elif isinstance(node, ast.ImportFrom) and node.module:
                if node.module == "argparse" or node.module.startswith("mjswarm.cli"):
                    bad = f"from {node.module} import"
            elif (
                isinstance(node, ast.Attribute)
                and node.attr in ("stdout", "stderr")
                and getattr(node.value, "id", None) == "sys"
            ):
                bad = f"sys.{node.attr}"
            if bad:
                offences.append(f"{rel}:{node.lineno}: {bad}")
    assert offences == []


@pytest.mark.skipif(not hasattr(signal, "pthread_kill"), reason="needs signals sent to this thread")
@pytest.mark.parametrize(
    ("sig", "raised"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, None)]
)
def test_graceful_stop_asks_once_then_raises(sig: int, raised: Any) -> None:
    import threading

    from mjswarm.cli.signals import GracefulStop, Terminated

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers live in the main thread")
    expected = raised or Terminated
    before = signal.getsignal(sig)
    with GracefulStop() as stop:
        assert not stop()
        signal.pthread_kill(threading.get_ident(), sig)
        time.sleep(0.01)  # the handler runs between bytecodes
        assert stop() and stop.signum == sig  # the first one only asks
        with pytest.raises(expected):
            signal.pthread_kill(threading.get_ident(), sig)
            time.sleep(0.5)
    assert signal.getsignal(sig) == before


# ---------------------------------------------------------------------- rendering
def _frames(path: Path) -> np.ndarray:
    import imageio.v3 as iio

    return np.asarray(iio.imread(path, index=None))


@pytest.mark.usefixtures("renderer_available")
def test_several_cameras_give_several_videos_in_sim(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.mp4"
    size = ("--width", 64, "--height", 48, "--fps", 10, "--duration", 0.5)
    rc, _, err = _run(capsys, "sim", TINY, "--video", out, "--camera", "top", "--camera",
                      "overview", *size, "-q")  # fmt: skip
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run_overview.mp4", "run_top.mp4"]
    top, over = _frames(tmp_path / "run_top.mp4"), _frames(tmp_path / "run_overview.mp4")
    assert top.shape == over.shape == (6, 48, 64, 3)  # 0.5 s at 10 frames/s, both ends
    assert np.abs(top.astype(float) - over.astype(float)).mean() > 5.0  # two viewpoints


@pytest.mark.usefixtures("renderer_available")
def test_mkv_is_matroska_not_mp4_under_another_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.mkv"
    size = ("--width", 32, "--height", 32, "--fps", 10, "--duration", 0.2)
    rc, _, err = _run(capsys, "sim", TINY, "--video", out, *size, "-q")
    assert rc == 0, err
    assert out.read_bytes()[:4] == b"\x1a\x45\xdf\xa3"  # the EBML magic of Matroska


def _geom_census(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, int]]:
    """Spy on Overlay.draw: per call, how many decorative spheres, lines and arrows it added."""
    import mujoco

    from mjswarm.viz.overlay import Overlay

    calls: list[dict[str, int]] = []
    real = Overlay.draw
    kinds = {
        "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
        "line": mujoco.mjtGeom.mjGEOM_LINE,
        "arrow": mujoco.mjtGeom.mjGEOM_ARROW,
    }

    def spy(self: Overlay, scene: Any, **kw: Any) -> int:
        start = int(scene.ngeom)
        added = real(self, scene, **kw)
        types = [int(scene.geoms[i].type) for i in range(start, int(scene.ngeom))]
        calls.append({k: types.count(int(v)) for k, v in kinds.items()})
        return added

    monkeypatch.setattr(Overlay, "draw", spy)
    return calls


@pytest.mark.usefixtures("renderer_available")
@pytest.mark.parametrize(
    ("flags", "spheres", "arrows", "trail_lines"),
    [
        (("--no-trails",), 3, 1, False),  # markers and target only
        (("--no-markers",), 0, 0, True),  # trails only
        ((), 3, 1, True),  # both
    ],
)
def test_trails_and_markers_are_separate_switches(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    flags: tuple[str, ...],
    spheres: int,
    arrows: int,
    trail_lines: bool,
) -> None:
    from mjswarm.viz.overlay import _LEADER_RING, _RING

    calls = _geom_census(monkeypatch)
    size = ("--width", 32, "--height", 32, "--fps", 10, "--duration", 1.0)
    rc, _, err = _run(capsys, "sim", TINY, "--video", tmp_path / "v.mp4", *size, *flags, "-q")
    assert rc == 0, err
    assert len(calls) == 11
    assert all(c["sphere"] == spheres and c["arrow"] == arrows for c in calls)
    target_ring = _RING + _LEADER_RING if arrows else 0  # the target's and the leader's
    extra = max(c["line"] for c in calls) - target_ring
    assert (extra > 0) == trail_lines
    assert min(c["line"] for c in calls) >= target_ring


@pytest.mark.usefixtures("renderer_available")
def test_no_decoration_at_all_draws_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _geom_census(monkeypatch)
    size = ("--width", 32, "--height", 32, "--fps", 10, "--duration", 0.2)
    flags = ("--no-trails", "--no-markers")
    rc, _, err = _run(capsys, "sim", TINY, "--video", tmp_path / "v.mp4", *size, *flags, "-q")
    assert rc == 0, err
    assert calls == []


@pytest.mark.parametrize(("required", "outcome"), [("0", "1 skipped"), ("1", "1 error")])
def test_rendering_tests_fail_instead_of_skipping_when_a_renderer_is_required(
    tmp_path: Path, required: str, outcome: str
) -> None:
    """``MJSWARM_REQUIRE_RENDERER=1`` (set by .ci/run): no renderer is an error, not a skip."""
    (tmp_path / "test_probe.py").write_text(
        "import pytest\n\n\n"
        "@pytest.mark.usefixtures('renderer_available')\n"
        "def test_renders():\n"
        "    pass\n",
        encoding="utf-8",
    )
    env = _env(MUJOCO_GL="bogus", MJSWARM_REQUIRE_RENDERER=required, PYTEST_ADDOPTS="")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "tests"), env["PYTHONPATH"]])
    cmd = [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "conftest", "-p", "no:cacheprovider",
           "-p", "no:xdist", "test_probe.py"]  # fmt: skip
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert outcome in proc.stdout, proc.stdout + proc.stderr
    assert "no offscreen rendering on this machine" in proc.stdout
    assert (proc.returncode == 0) == (required == "0")
    assert ("MJSWARM_REQUIRE_RENDERER=1 requires it" in proc.stdout) == (required == "1")


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "scripts").glob("*.py")))
def test_every_script_answers_help(script: str, tmp_path: Path) -> None:
    """``python scripts/X.py --help`` prints its usage: no run, no traceback, no file."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), "--help"],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: "), proc.stdout
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def _without_compile_notice(stderr: str) -> list[str]:
    """The lines of a flight's stderr but the compile notice, which comes first wherever
    the kernels' cache is cold (a fresh checkout's first flight)."""
    from mjswarm.cli.logs import COMPILING

    lines = stderr.splitlines()
    return lines[1:] if lines[:1] == [COMPILING] else lines


def _env(**extra: str) -> dict[str, str]:
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    return env


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY is an X11 matter")
@pytest.mark.parametrize(
    ("backend", "message"),
    [
        ("glfw", "mjswarm: error: cannot render the 'chase' video with MUJOCO_GL=glfw: "),
        ("bogus", "mjswarm: error: invalid value for environment variable MUJOCO_GL: bogus"),
    ],
)
def test_an_unusable_gl_backend_is_one_line_and_exit_2(
    tmp_path: Path, backend: str, message: str
) -> None:
    env = _env(MUJOCO_GL=backend)
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM"):
        env.pop(name, None)
    cmd = [sys.executable, "-m", "mjswarm", "sim", str(TINY), "--video", str(tmp_path / "v.mp4"),
           "--out", str(tmp_path / "o.npz")]  # fmt: skip
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = _without_compile_notice(proc.stderr)
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(message), lines[0]
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ interruptions
def _visible_lines(raw: bytes) -> list[str]:
    """What a terminal shows at the end: each line after its last carriage return."""
    text = raw.decode("utf-8", "replace").replace("\r\n", "\n")
    return [seg for line in text.split("\n") if (seg := line.split("\r")[-1].strip())]


def _interrupt(sig: int, folder: Path, *extra: str) -> tuple[int, list[str], str]:
    """Start ``sim`` with stderr on a terminal, wait for its progress bar, send ``sig``."""
    import pty

    master, slave = pty.openpty()
    cmd = [sys.executable, "-m", "mjswarm", "sim", str(TINY), "--duration", "600",
           "--out", str(folder / "run.npz"), *extra]  # fmt: skip
    proc = subprocess.Popen(
        cmd, cwd=folder, env=_env(), stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave
    )
    os.close(slave)
    raw = b""
    try:
        deadline = time.monotonic() + 60.0
        sent = None
        while True:
            ready, _, _ = select.select([master], [], [], 0.05)
            if ready:
                try:
                    chunk = os.read(master, 4096)
                except OSError:  # the terminal's other end closed: the process exited
                    chunk = b""
                if not chunk:
                    break
                raw += chunk
            now = time.monotonic()
            if sent is None and b"[" in raw:  # the progress bar: the run is under way
                sent = now + 0.4
            if sent is not None and now >= sent and proc.poll() is None:
                proc.send_signal(sig)
                sent = math.inf
            assert now < deadline, raw.decode(errors="replace")
        out = proc.communicate(timeout=60)[0].decode()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    return proc.returncode, _visible_lines(raw), out


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
@pytest.mark.usefixtures("renderer_available")
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_keeps_a_truncated_recording_and_a_shorter_video(
    tmp_path: Path, sig: int, code: int
) -> None:
    from mjswarm.io.record import load_recording

    video = ("--video", str(tmp_path / "run.mp4"), "--width", "64", "--height", "48")
    extra = (*video, "--fps", "10", "--metrics", str(tmp_path / "m.json"))
    rc, lines, out = _interrupt(sig, tmp_path, *extra)
    assert rc == code, lines
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"mjswarm: interrupted by {signal.Signals(sig).name} at t = ")
    assert "truncated" in lines[0] and "Traceback" not in lines[0]
    assert out == ""
    # metrics describe whole runs: none; no hidden temporary file either
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mp4", "run.npz"]
    rec = load_recording(tmp_path / "run.npz")
    assert rec.meta["truncated"] is True
    t = rec["time"]
    assert 2 <= t.shape[0] and t[-1] < 600.0
    assert np.all(np.diff(t) > 0)  # every row a real sample, none left zero
    assert np.all(np.isfinite(rec["pos"])) and np.all(rec["pos"][-1, :, 2] > 1.0)
    frames = _frames(tmp_path / "run.mp4")
    assert frames.shape[1:] == (48, 64, 3)
    assert 1 <= frames.shape[0] <= math.floor(t[-1] * 10 + 1e-6) + 1


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_sigint_without_video_keeps_the_truncated_recording(tmp_path: Path) -> None:
    from mjswarm.io.record import load_recording

    rc, lines, _ = _interrupt(signal.SIGINT, tmp_path, "--record-hz", "50")
    assert rc == 130 and len(lines) == 1, lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]
    rec = load_recording(tmp_path / "run.npz")
    assert rec.meta["truncated"] is True and rec.meta["record_dt"] == pytest.approx(0.02)
    np.testing.assert_allclose(np.diff(rec["time"]), 0.02, atol=1e-9)


# ---------------------------------------------------------------------- the README
def _section(text: str, title: str) -> str:
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def test_readme_options_table_is_one_table_listing_every_sim_option() -> None:
    from mjswarm.cli.main import build_parser

    section = _section((ROOT / "README.md").read_text(encoding="utf-8"), "Using it")
    lines = section.splitlines()
    head = lines.index("| option | meaning |")
    table = []
    for line in lines[head:]:
        if not line.startswith("|"):
            break
        table.append(line)
    rest = "\n".join(lines[head + len(table) :])
    assert "| `-" not in rest  # no option row after a break: the table renders as one
    assert all(line.count("|") - line.count("\\|") >= 3 for line in table)
    listed = "\n".join(table)
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, type(parser._subparsers._actions[-1])))
    sim = sub.choices["sim"]  # type: ignore[attr-defined]
    for action in sim._actions:
        for opt in action.option_strings:
            if opt in ("-h", "--help"):
                continue
            if opt.startswith("--no-"):
                assert f"--{opt[5:]}/{opt}" in listed, opt
            else:
                assert f"`{opt}" in listed or f"{opt}/" in listed or f", `{opt}" in listed, opt
    codes = _section((ROOT / "README.md").read_text(encoding="utf-8"), "Using it")
    for code in (0, 1, 2, 130, 143):
        assert re.search(rf"^\| {code} \| \S", codes, re.MULTILINE), code
