"""Same scene, same seed: bit-identical trajectories, in-process and across processes."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswarm.io.record import Recorder, load_recording
from mjswarm.scene.builder import load_scene
from mjswarm.sim.simulation import Simulation

KEYS = ("time", "pos", "quat", "vel", "omega", "rotor_speed", "wrench", "ref_pos")


def _run(path: Path, controller: str, seed: int, duration: float = 1.0) -> dict[str, np.ndarray]:
    _scene = load_scene(path)
    model, mission, xml = _scene.model, _scene.mission, _scene.xml
    mission = dataclasses.replace(mission, controller=controller)
    sim = Simulation(model, mission, seed=seed)
    rec = Recorder(duration, scene_xml=xml, scene=str(path))
    sim.run(duration, [rec])
    return rec.arrays


def _assert_identical(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    for key in KEYS:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("controller", ["baseline", "mpc"])
def test_in_process_runs_are_bit_identical(tiny_yaml: Path, controller: str) -> None:
    first = _run(tiny_yaml, controller, seed=3)
    second = _run(tiny_yaml, controller, seed=3)
    assert first["time"].shape == (101,)
    # the drones moved, so equality is not that of two resting states
    assert np.abs(first["pos"][-1] - first["pos"][0]).max() > 0.1
    _assert_identical(first, second)


def test_perturbed_starts_follow_the_seed(tmp_path: Path, tiny_yaml: Path, cli_rc) -> None:
    runs = {}
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        out = tmp_path / f"{name}.npz"
        argv = ("sim", tiny_yaml, "--out", out, "--duration", 0.2, "--seed", seed, "-q")
        assert cli_rc(*argv, "--perturb", 0.4) == 0
        runs[name] = load_recording(out).arrays
    _assert_identical(runs["a"], runs["b"])
    assert not np.array_equal(runs["a"]["pos"][0], runs["c"]["pos"][0])


def test_separate_processes_are_bit_identical(tmp_path: Path, tiny_yaml: Path, repo_root: Path):
    paths = os.pathsep.join(p for p in (str(repo_root), os.environ.get("PYTHONPATH", "")) if p)
    env = dict(os.environ, PYTHONPATH=paths)
    outs = [tmp_path / "first.npz", tmp_path / "second.npz"]
    for out in outs:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "mjswarm.cli",
                "sim",
                str(tiny_yaml),
                "--out",
                str(out),
            ]
            + ["--duration", "1", "--seed", "11", "-q"],
            capture_output=True,
            text=True,
            timeout=120,
            env=env,
        )
        assert proc.returncode == 0, proc.stderr
    first, second = (load_recording(p) for p in outs)
    _assert_identical(first.arrays, second.arrays)
    assert first.meta["seed"] == second.meta["seed"] == 11
    # and the command line computes what the library computes in-process
    _assert_identical(first.arrays, _run(tiny_yaml, "baseline", seed=11))
