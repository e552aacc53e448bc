"""The scripts in examples/ and the README's Python block run, and print the right numbers.

Each example runs as a user would run it, ``python examples/NAME.py ...`` in a separate
process with a short duration on its command line. What it prints is checked against a
known answer (a steady-state offset from the gains, a path length from the path's formula)
or against the recording it read, recomputed here with NumPy alone.
"""

from __future__ import annotations

import csv
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
NUMBER = r"([-+]?\d+(?:\.\d+)?)"


def _run(args: list[str], cwd: Path) -> str:
    result = subprocess.run(
        [sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, f"{args} failed:\n{result.stdout}\n{result.stderr}"
    assert "Traceback" not in result.stderr
    return result.stdout


def _example(name: str, *args: object, cwd: Path) -> str:
    return _run([str(EXAMPLES / name), *map(str, args)], cwd)


def _numbers(pattern: str, text: str) -> list[float]:
    match = re.search(pattern, text)
    assert match, f"{pattern!r} not in:\n{text}"
    return [float(g) for g in match.groups()]


def _mass_and_kp() -> tuple[float, float]:
    from mjswarm.control.baseline import BaselineGains
    from mjswarm.vehicle.airframe import Airframe

    return Airframe.default().mass, BaselineGains().kp_pos


#: examples not run here, each with the reason
NOT_RUN = {
    # trains a policy for minutes and needs torch and stable-baselines3 (not in the test
    # extra); the environment it trains on is tested in tests/test_envs.py
    "train_hover.py": "trains for minutes; needs torch and stable-baselines3",
}


def test_every_example_is_tested_here() -> None:
    tested = set(re.findall(r'"(\w+\.py)"', Path(__file__).read_text())) - set(NOT_RUN)
    assert {p.name for p in EXAMPLES.glob("*.py")} - set(NOT_RUN) <= tested
    assert set(NOT_RUN) <= {p.name for p in EXAMPLES.glob("*.py")}  # no stale entry


def test_custom_controller_removes_the_offset_a_pd_loop_keeps(tmp_path: Path) -> None:
    out = _example("custom_controller.py", "--duration", 10, cwd=tmp_path)
    (pd,) = _numbers(rf"baseline: hover error {NUMBER} m", out)
    (pid,) = _numbers(rf"pid: hover error {NUMBER} m", out)
    mass, kp = _mass_and_kp()
    # a PD loop under a steady 2 N push settles F / (m kp) off its reference
    assert pd == pytest.approx(2.0 / (mass * kp), rel=0.02)
    assert pid < 0.02  # the integral takes the offset away


def test_wind_force_pushes_the_drones_downwind_by_drag_over_stiffness(tmp_path: Path) -> None:
    out = _example("wind_force.py", "--duration", 10, "--wind", 5.0, cwd=tmp_path)
    (calm,) = _numbers(rf"calm: drift {NUMBER} m", out)
    (windy,) = _numbers(rf"wind: drift {NUMBER} m", out)
    mass, kp = _mass_and_kp()
    assert abs(calm) < 1e-3
    # at rest the wind pushes drag * v_wind = 0.4 * 5 N; the PD baseline settles F / (m kp)
    assert windy == pytest.approx(0.4 * 5.0 / (mass * kp), rel=0.03)


def test_custom_leader_path_is_flown_along_the_figure_eight(tmp_path: Path) -> None:
    size, period, duration = 4.0, 20.0, 20.0
    out = _example(
        "custom_leader_path.py",
        "--duration",
        duration,
        "--size",
        size,
        "--period",
        period,
        cwd=tmp_path,
    )
    rms, worst = _numbers(rf"leader path error: rms {NUMBER} m, max {NUMBER} m", out)
    flown, _ = _numbers(rf"leader flew {NUMBER} m in {NUMBER} s", out)
    # one lap of (A sin wt, A/2 sin 2wt): the integral of |v| over a period
    t = np.linspace(0.0, duration, 200_001)
    w = 2.0 * math.pi / period
    speed = np.hypot(size * w * np.cos(w * t), size * w * np.cos(2.0 * w * t))
    lap = float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t)))
    assert flown == pytest.approx(lap, rel=0.03)
    assert rms < 0.3 and worst < 1.0


def test_many_runs_differ_by_seed_and_repeat_without_perturbation(
    tmp_path: Path, repo_root: Path
) -> None:
    scene = repo_root / "scenes" / "hexagon_dynamic.xml"
    out = _example(
        "many_runs.py", scene, "--seeds", 3, "--duration", 3, "-o", "a.csv", cwd=tmp_path
    )
    rows = list(csv.DictReader((tmp_path / "a.csv").open()))
    assert [r["seed"] for r in rows] == ["0", "1", "2"]
    assert len(re.findall(r"^seed \d: min clearance", out, re.M)) == 3
    clearance = [float(r["min_clearance_m"]) for r in rows]
    assert all(math.isfinite(c) for c in clearance)
    assert len(set(clearance)) == 3  # each seed moved the starts differently
    printed = [float(x) for x in re.findall(rf"min clearance {NUMBER} m", out)]
    assert printed == pytest.approx(clearance, abs=5e-4)
    _example(
        "many_runs.py",
        scene,
        "--seeds",
        2,
        "--duration",
        3,
        "--perturb",
        0,
        "-o",
        "b.csv",
        cwd=tmp_path,
    )
    same = list(csv.DictReader((tmp_path / "b.csv").open()))
    # no perturbation: the seed changes nothing, runs are deterministic
    assert {k: v for k, v in same[0].items() if k != "seed"} == {
        k: v for k, v in same[1].items() if k != "seed"
    }


def test_read_recording_prints_what_the_arrays_say(tmp_path: Path, repo_root: Path) -> None:
    scene = repo_root / "scenes" / "square_static.xml"
    run = tmp_path / "run.npz"
    _run(["-m", "mjswarm", "sim", str(scene), "--duration", "3", "--out", str(run)], tmp_path)
    out = _example("read_recording.py", run, cwd=tmp_path)
    with np.load(run, allow_pickle=False) as z:
        pos, vel, quat = z["pos"], z["vel"], z["quat"]
    n = pos.shape[1]
    lines = re.findall(
        rf"^(\w+): flew {NUMBER} m, top speed {NUMBER} m/s, max tilt {NUMBER} deg$", out, re.M
    )
    assert len(lines) == n
    flown = np.sqrt((np.diff(pos, axis=0) ** 2).sum(axis=2)).sum(axis=0)
    top = np.sqrt((vel**2).sum(axis=2)).max(axis=0)
    # the body z axis' world z component is 1 - 2 (qx^2 + qy^2)
    cos_tilt = 1.0 - 2.0 * (quat[..., 1] ** 2 + quat[..., 2] ** 2)
    tilt = np.degrees(np.arccos(np.clip(cos_tilt, -1.0, 1.0))).max(axis=0)
    for i, (_, f, s, a) in enumerate(lines):
        assert float(f) == pytest.approx(flown[i], abs=6e-4)
        assert float(s) == pytest.approx(top[i], abs=6e-4)
        assert float(a) == pytest.approx(tilt[i], abs=6e-3)
    (closest,) = _numbers(rf"closest pair: \w+ and \w+, {NUMBER} m", out)
    gaps = [
        np.sqrt(((pos[:, i] - pos[:, j]) ** 2).sum(axis=1)).min()
        for i in range(n)
        for j in range(i + 1, n)
    ]
    assert closest == pytest.approx(min(gaps), abs=6e-4)


def _readme_python_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1, "the README's Python section shows one python block"
    return blocks[0]


def test_the_readme_python_block_runs_and_prints_what_it_says(tmp_path: Path) -> None:
    code = _readme_python_block()
    assert len(code.strip().splitlines()) <= 12
    script = tmp_path / "readme_example.py"
    script.write_text(code, encoding="utf-8")
    out = _run([str(script)], ROOT)  # "from the repository's root", as the README says
    shape = re.search(r"^\((\d+), (\d+), 3\)$", out, re.M)
    assert shape, out
    assert (int(shape[1]), int(shape[2])) == (501, 4)  # 5 s at 100 Hz plus the start; 4 drones
    (clearance,) = _numbers(rf"closest to an obstacle: {NUMBER} m", out)
    assert 0.0 < clearance < 10.0


def test_the_code_of_docs_api_runs_in_order_and_prints_what_it_says(tmp_path: Path) -> None:
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 5
    script = tmp_path / "api_blocks.py"
    script.write_text("\n".join(blocks), encoding="utf-8")
    out = _run([str(script)], ROOT)
    lines = out.splitlines()
    assert lines[0] == "4 (4, 3)"  # square_static: four drones
    assert lines[1] == "(2, 4) 0.01"  # one tick of the two-drone mission
    assert re.fullmatch(r"lowest altitude \d+\.\d+ m after 100 ticks, ok=True", lines[2])
    assert lines[3] == "(301, 2, 3) 0.01"  # 3 s at 100 Hz plus the start
    assert "True" in lines  # the web replay served on 127.0.0.1
    full, half = (float(x) for x in re.findall(rf"fell {NUMBER} m", out))
    assert full == pytest.approx(0.5 * 9.81 * 0.5**2, rel=0.01)  # free fall for 0.5 s
    assert half == pytest.approx(full / 2, rel=0.01)  # half the weight carried
