"""The compiled kernels (mjswarm.kernels) against the NumPy reference they replace.

Each compiled function repeats its reference's operations in the reference's order, so on
the project's machines the results are equal bit for bit; the tests ask for equality to
floating-point tolerance (1e-12 relative), which holds wherever the compiler and NumPy
round alike, with the same NaN and infinity pattern.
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
from mjswarm.planning.apf import APFSettings, surface_gradient
from mjswarm.planning.avoidance import apf_velocity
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


# ----------------------------------------------------------------------------- the field


def _field_case(
    rng: np.random.Generator,
    n: int,
    m: int,
    *,
    field: str,
    tangential: float = 0.0,
    surface: bool = True,
    shared_goal: bool = False,
) -> tuple[tuple[np.ndarray, ...], dict[str, object]]:
    settings = APFSettings(field=field, tangential=tangential)
    # drones and obstacles close together: most pairs within reach, some overlapping
    p = rng.uniform(-1.5, 1.5, (n, 3))
    v = rng.normal(size=(n, 3)) * 2.0
    goal = rng.uniform(-5.0, 5.0, 3) if shared_goal else p + rng.normal(size=(n, 3)) * 4.0
    goal_vel = rng.normal(size=(n, 3))
    o = rng.uniform(-2.5, 2.5, (m, 3))
    ov = rng.normal(size=(m, 3))
    r = rng.uniform(0.2, 1.5, m)
    kw: dict[str, object] = {
        "drone_radius": 0.25,
        "settings": settings,
        "surface_gradient": rng.normal(size=(n, 3)) if surface else None,
    }
    return (p, v, goal, goal_vel, o, ov, r), kw


@needs_numba
@pytest.mark.parametrize("field", ["improved", "classic"])
@pytest.mark.parametrize("n", [1, 2, 6, 20, 45])
@pytest.mark.parametrize("m", [0, 1, 14])
def test_field_equals_the_reference(field: str, n: int, m: int) -> None:
    rng = np.random.default_rng(1000 * n + m)
    for tangential, surface, shared in ((0.0, True, False), (0.6, False, True)):
        args, kw = _field_case(
            rng, n, m, field=field, tangential=tangential, surface=surface, shared_goal=shared
        )
        ref, out = _both(apf_velocity, *args, **kw)
        assert out.shape == (n, 3)
        _close(ref, out)
        # not trivial: without the surface term, the field still moves the result off the
        # attraction alone
        if not surface and (n > 1 or m):
            kernels.use_compiled(False)
            off = apf_velocity(*args, **{**kw, "settings": APFSettings(field="off")})
            assert np.abs(ref - off).max() > 1e-3


@needs_numba
def test_field_at_the_edges() -> None:
    rng = np.random.default_rng(7)
    args, kw = _field_case(rng, 6, 4, field="improved")
    p, v, goal, goal_vel, o, ov, r = args
    # two drones at the same point, a drone at an obstacle's centre, a resting pair
    p[1] = p[0]
    p[2] = o[0]
    v[3] = ov[1]
    p[3] = o[1] + [0.0, 0.0, 1.0]
    ref, out = _both(apf_velocity, p, v, goal, goal_vel, o, ov, r, **kw)
    assert np.isfinite(ref).all()
    _close(ref, out)
    # at the speed limit: every row of the result is capped at max_speed
    far = goal + 100.0
    ref, out = _both(apf_velocity, p, v, far, goal_vel, o, ov, r, **kw)
    assert np.allclose(np.linalg.norm(ref, axis=1), APFSettings().max_speed)
    _close(ref, out)


@needs_numba
def test_field_with_non_finite_input_follows_the_reference() -> None:
    rng = np.random.default_rng(8)
    args, kw = _field_case(rng, 6, 5, field="improved")
    p, v, goal, goal_vel, o, ov, r = args
    with np.errstate(all="ignore"):
        for arr, where in ((p, (2, 1)), (v, (4, 0)), (o, (3, 2)), (ov, (0, 0))):
            bad = arr.copy()
            bad[where] = np.nan
            case = [p, v, goal, goal_vel, o, ov, r]
            case[[id(x) for x in case].index(id(arr))] = bad
            ref, out = _both(apf_velocity, *case, **kw)
            assert np.isnan(ref).any()
            _close(ref, out)
        ref, out = _both(apf_velocity, p, v, goal, goal_vel, o, ov, r * np.inf, **kw)
        _close(ref, out)


@needs_numba
def test_large_swarms_keep_the_tree_path() -> None:
    """Beyond the k-d tree's thresholds the reference path runs, compiled on or off."""
    rng = np.random.default_rng(9)
    args, kw = _field_case(rng, 50, 30, field="improved")
    ref, out = _both(apf_velocity, *args, **kw)
    np.testing.assert_array_equal(out, ref)


@needs_numba
@pytest.mark.parametrize("field", ["improved", "classic"])
@pytest.mark.parametrize("n", [1, 6, 30])
def test_surface_field_equals_the_reference(field: str, n: int) -> None:
    rng = np.random.default_rng(n)
    settings = APFSettings(field=field)
    k = 5 * n
    pos = rng.uniform(-2.0, 2.0, (n, 3))
    measured = pos + rng.normal(size=(n, 3)) * 0.5
    drone = rng.integers(0, n, k)
    direction = rng.normal(size=(k, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    dist = rng.uniform(-0.2, 4.0, k)
    point = measured[drone] + direction * (dist + 0.25)[:, None]
    inset = np.where(rng.random(k) < 0.3, 0.0, rng.uniform(0.1, 3.0, k))  # planes, spheres
    args = (pos, rng.normal(size=(n, 3)), drone, dist, direction, point)
    rest = (rng.normal(size=(k, 3)), inset)
    kw = {"drone_radius": 0.25, "settings": settings, "measured_at": measured}
    ref, out = _both(surface_gradient, *args, *rest, **kw)
    assert np.abs(ref).max() > 0.1  # pairs within reach
    _close(ref, out)
    # without measured_at (the field where the pairs were measured), and no pairs at all
    ref, out = _both(surface_gradient, *args, *rest, drone_radius=0.25, settings=settings)
    _close(ref, out)
    empty = (np.zeros(0, int), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)))
    ref, out = _both(surface_gradient, pos, pos, *empty, np.zeros((0, 3)), np.zeros(0), **kw)
    np.testing.assert_array_equal(out, np.zeros((n, 3)))
    # planes only, with the surface velocities as a planner without obstacles passes them
    planes = (np.zeros((k, 1)), np.zeros(k))
    ref, out = _both(surface_gradient, *args, *planes, **kw)
    _close(ref, out)
    # a non-finite distance and a non-finite inset spread as in the reference
    dist[0], inset[min(1, k - 1)] = np.nan, np.inf
    with np.errstate(all="ignore"):
        ref, out = _both(surface_gradient, *args, *rest, **kw)
    _close(ref, out)


@needs_numba
def test_surface_field_with_a_bad_index_raises() -> None:
    kernels.use_compiled(True)
    with pytest.raises(IndexError):
        surface_gradient(
            np.zeros((2, 3)), np.zeros((2, 3)), np.array([0, 2]), np.ones(2),
            np.tile([1.0, 0.0, 0.0], (2, 1)), np.ones((2, 3)), np.zeros((2, 3)), np.ones(2),
            drone_radius=0.25, settings=APFSettings(),
        )  # fmt: skip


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
    monkeypatch.delenv(kernels.ENV_VAR, raising=False)
    kernels.use_compiled(None)
    assert not kernels.available() and kernels.active() is None
    kernels.use_compiled(True)
    with pytest.raises(ConfigError, match="numba cannot be imported"):
        kernels.active()


def test_a_command_line_run_without_numba(tmp_path: Path, tiny_yaml: Path, repo_root: Path):
    """``mjswarm sim`` in a fresh process where numba cannot be imported at all: the MPC's
    tick needs it, so the run stops with one line naming it (exit code 2), no traceback."""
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
    env[kernels.ENV_VAR] = "1"
    proc = subprocess.run(
        [*argv, "--duration", "0.3", "-q"], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 2
    assert "numba cannot be imported" in proc.stderr
