"""The compiled mixer and consensus (mjswarm.kernels) against their NumPy references.

Each compiled function repeats its reference's operations in the reference's order, so on
the project's machines the results are equal bit for bit; the tests ask for equality to
floating-point tolerance (1e-12 relative), which holds wherever the compiler and NumPy
round alike, with the same NaN and infinity pattern. The potential field has no NumPy
twin (mjswarm.kernels.field is its one implementation): tests/test_apf.py,
tests/test_surface_field.py and tests/test_fast_paths.py hold it to hand-derived values,
finite differences, brute force and a small reference written in the test.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from mjswarm import kernels
from mjswarm.errors import ConfigError
from mjswarm.planning.consensus import ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.mixer import Mixer

needs_numba = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")

RTOL = 1e-12


@pytest.fixture(autouse=True)
def _restore_switch() -> Iterator[None]:
    yield
    kernels.use_compiled(None)


def _both(fn, *args, **kwargs):  # type: ignore[no-untyped-def]
    """``fn`` on the reference path, then on the compiled path."""
    kernels.use_compiled(False)
    ref = fn(*args, **kwargs)
    kernels.use_compiled(True)
    out = fn(*args, **kwargs)
    return ref, out


def _close(ref: np.ndarray, out: np.ndarray) -> None:
    np.testing.assert_array_equal(np.isnan(out), np.isnan(ref))
    np.testing.assert_allclose(out, ref, rtol=RTOL, atol=1e-300)


# ----------------------------------------------------------------------------- the mixer


@needs_numba
def test_mixer_equals_the_reference() -> None:
    mixer = Mixer(Airframe.default())
    weight = mixer.airframe.weight
    rng = np.random.default_rng(3)
    k = 4000
    # hover to far beyond saturation in thrust, roll/pitch and yaw, and negative thrust
    scale = rng.uniform(0.0, 4.0, (k, 1))
    wrench = np.column_stack(
        [rng.uniform(-0.5, 4.0, k) * weight, rng.normal(size=(k, 3)) * [0.5, 0.5, 0.05] * scale]
    )
    wrench[::97] = np.nan
    wrench[5, 2] = np.inf
    with np.errstate(all="ignore"):
        (speed_ref, applied_ref), (speed, applied) = _both(mixer, wrench)
    assert (speed_ref[np.isfinite(speed_ref)] <= mixer.airframe.max_rotor_speed).all()
    # the sample saturates: some drones get less than they asked for
    ok = np.isfinite(applied_ref).all(axis=1)
    assert (np.abs(applied_ref[ok] - wrench[ok]).max(axis=1) > 1e-3).sum() > k // 10
    _close(speed_ref, speed)
    _close(applied_ref, applied)
    # one drone, hover: the thrust delivered exactly
    hover = np.array([[weight, 0.0, 0.0, 0.0]])
    (s_ref, a_ref), (s, a) = _both(mixer, hover)
    _close(s_ref, s)
    np.testing.assert_allclose(a[0, 0], weight, rtol=1e-12)


# ----------------------------------------------------------------------------- consensus


@needs_numba
@pytest.mark.parametrize(("n", "leader"), [(2, 0), (6, 0), (6, 2), (12, 11)])
def test_consensus_steps_equal_the_reference(n: int, leader: int) -> None:
    rng = np.random.default_rng(n)
    angle = np.arange(n) * 2.0 * np.pi / n
    offsets = np.column_stack([3.0 * np.cos(angle), 3.0 * np.sin(angle), 0.2 * angle])
    offsets -= offsets[leader]
    formation = Formation(offsets, leader, drone_radius=0.2)
    pos = offsets + rng.normal(size=(n, 3)) * 2.0
    planners = []
    for flag in (False, True):
        kernels.use_compiled(flag)
        c = ConsensusPlanner(formation)
        c.reset(pos, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0)
        planners.append(c)
    for step in range(200):
        t = step * 0.01
        lead = (
            np.array([np.cos(t), np.sin(t), 0.1 * t]),
            np.array([-np.sin(t), np.cos(t), 0.1]),
        )
        kw = {
            "leader_acc": np.array([-np.cos(t), -np.sin(t), 0.0]),
            "leader_jerk": np.zeros(3),
            "leader_yaw": 0.3 * t,
            "leader_yaw_rate": 0.3,
            "dt": 0.01,
        }
        outs = []
        for flag, c in zip((False, True), planners):
            kernels.use_compiled(flag)
            outs.append((*c.step(*lead, **kw), c.jerk))
        for ref, out in zip(*outs):
            _close(ref, out)
    # the followers moved towards their slots
    assert np.abs(outs[0][0] - pos).max() > 0.1
    # a malformed leader vector: the same error on both paths, and the state kept
    for flag, c in zip((False, True), planners):
        kernels.use_compiled(flag)
        before = c.errors
        with pytest.raises(ConfigError, match="leader_vel must have shape"):
            c.step(lead[0], np.zeros(2), **kw)
        np.testing.assert_array_equal(c.errors, before)


# ----------------------------------------------------------------------------- a whole run


def _fly(path: Path, compiled: bool, duration: float = 1.0) -> dict[str, np.ndarray]:
    from mjswarm.io.record import Recorder
    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation

    kernels.use_compiled(compiled)
    scene = load_scene(path)
    mission = dataclasses.replace(scene.mission, controller="mpc")
    sim = Simulation(scene.model, mission, seed=4)
    rec = Recorder(duration)
    sim.run(duration, [rec])
    return rec.arrays


@needs_numba
def test_a_flight_equals_the_reference(tiny_yaml: Path) -> None:
    ref = _fly(tiny_yaml, False)
    out = _fly(tiny_yaml, True)
    assert np.abs(ref["pos"][-1] - ref["pos"][0]).max() > 0.1
    for key in ("pos", "quat", "vel", "omega", "rotor_speed", "wrench", "ref_pos"):
        np.testing.assert_allclose(out[key], ref[key], rtol=0.0, atol=1e-9, err_msg=key)


# ----------------------------------------------------------------------------- the switch


def test_the_variable_decides(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(kernels.ENV_VAR, "0")
    kernels.use_compiled(None)
    assert kernels.active() is None and not kernels.enabled()
    monkeypatch.setenv(kernels.ENV_VAR, "yes")
    kernels.use_compiled(None)
    with pytest.raises(ConfigError, match="MJSWARM_COMPILED must be 0 or 1"):
        kernels.active()
    monkeypatch.setenv(kernels.ENV_VAR, "")
    kernels.use_compiled(None)
    assert kernels.enabled() == kernels.available()
    kernels.use_compiled(False)  # the override beats the variable
    monkeypatch.setenv(kernels.ENV_VAR, "1")
    assert kernels.active() is None


def test_without_numba_the_reference_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba fails
    monkeypatch.delitem(sys.modules, "mjswarm.kernels._numba", raising=False)
    monkeypatch.delitem(sys.modules, "mjswarm.kernels.field", raising=False)
    monkeypatch.delenv(kernels.ENV_VAR, raising=False)
    kernels.use_compiled(None)
    assert not kernels.available() and kernels.active() is None
    kernels.use_compiled(True)
    with pytest.raises(ConfigError, match="numba cannot be imported"):
        kernels.active()


def test_a_command_line_run_without_numba(tmp_path: Path, tiny_yaml: Path, repo_root: Path):
    """``mjswarm sim`` in a fresh process where numba cannot be imported at all: the field
    and the MPC's tick need it, so the run stops with one line naming it (exit code 2), no
    traceback."""
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "numba.py").write_text("raise ImportError('numba blocked by the test')\n")
    out = tmp_path / "run.npz"
    paths = os.pathsep.join([str(blocker), str(repo_root), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=paths)
    env.pop(kernels.ENV_VAR, None)
    argv = [sys.executable, "-m", "mjswarm.cli", "sim", str(tiny_yaml), "--out", str(out)]
    proc = subprocess.run(
        [*argv, "--duration", "0.3", "-q"], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 2, proc.stderr
    assert "numba cannot be imported" in proc.stderr and "required" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()
    code = "import mjswarm.kernels as k; print(k.available(), k.enabled())"
    probe = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60
    )
    assert probe.stdout.split() == ["False", "False"], probe.stderr


_NOTICE_CHILD = """
import sys
sys.path.insert(0, sys.argv[1])
from mjswarm.cli import logs
logs.tell_compiling()
logs.tell_compiling()  # asked twice: still one line
import cached_kernel
cached_kernel.double(1.5)
print("loaded", file=sys.stderr, flush=True)
if sys.argv[2] == "off":
    logs.tell_compiling(False)  # as -q, or a command's end
if sys.argv[2] in ("more", "off"):
    from numba import njit

    @njit
    def one(x):
        return x + 1.0

    @njit
    def two(x):
        return x + 2.0

    one(1.0), two(1.0)
"""


@needs_numba
def test_the_compiling_notice_shows_while_numba_compiles(tmp_path: Path, repo_root: Path):
    """The command line's one line (``logs.tell_compiling``) comes when a kernel is compiled
    (an empty cache, or a function the cache lacks), once however often it was asked for,
    never when the kernels load from the cache, and not once it is turned off."""
    from mjswarm.cli import logs

    (tmp_path / "cached_kernel.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef double(x):\n    return 2.0 * x\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(repo_root), env.get("PYTHONPATH", "")])

    def run(mode: str) -> list[str]:
        argv = [sys.executable, "-c", _NOTICE_CHILD, str(tmp_path), mode]
        proc = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=120)
        assert proc.returncode == 0, proc.stderr
        return proc.stderr.splitlines()

    assert run("cached") == [logs.COMPILING, "loaded"]  # the cache empty: compiled
    assert run("cached") == ["loaded"]  # loaded from the cache: nothing said
    assert run("more") == ["loaded", logs.COMPILING]  # two new functions: one line
    assert run("off") == ["loaded"]
