"""An environment's recorded episode flies again from the file alone, bit for bit.

The recording of an episode holds the action held through every control tick (whatever
``record_every``), the draws of its reset, its seeds and the environment's options;
``mjswarm sim --rerun`` and :func:`mjswarm.envs.rerun_episode` fly it again and record the
same arrays (``assert_array_equal``). A file that lost or bent what flew it is refused in
one line, exit code 2, and nothing is written.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import mjswarm  # noqa: E402
import mjswarm.envs as envs  # noqa: E402
from mjswarm.errors import RecordingError  # noqa: E402
from mjswarm.experiments.overrides import Overrides  # noqa: E402
from mjswarm.io import schema  # noqa: E402
from mjswarm.io.record import load_recording  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.xml"


def ball_with_sensors() -> mjswarm.Scene:
    """Two drones beside a 1 m ball, flying on the default (noisy) IMU and fixes."""
    mission = mjswarm.mission_from_dict(
        {
            "name": "probe",
            "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 10]},
            "drones": {"start": [[0, 0, 2], [0, 4, 2]]},
            "formation": {"offsets": [[0, 0, 0], [0, 4, 0]]},
            "leader": {"path": "hover"},
            "obstacles": [{"radius": 1.0, "pos": [3.0, 0, 2]}],
            "controller": {"type": "mpc"},
            "apf": {"field": "off"},
            "physics": {"sensors": {}},
        }
    )
    return mjswarm.build_scene(mission)


def fly(env: Any, steps: int, seed: int) -> np.ndarray:
    """``steps`` of a seeded random policy (beyond [-1, 1] at times: the env clips)."""
    rng = np.random.default_rng(seed)
    given = rng.uniform(-1.2, 1.2, (steps, *env.action_space.shape)).astype(np.float32)
    for a in given:
        env.step(a)
    return given


def hover_two_episodes() -> tuple[Any, np.ndarray]:
    """Hover-v0, rotor actions, a row every 3 ticks: the second episode (its reset unseeded,
    the generator going on) is the one recorded."""
    env = envs.hover_env(record=True, record_every=3)
    env.reset(seed=3)
    fly(env, 7, seed=1)
    env.reset()
    return env, fly(env, 25, seed=2)


def ball_position_goal() -> tuple[Any, np.ndarray]:
    """Sensors on (each episode's noise drawn), position setpoints at 25 Hz, a goal task
    whose starts, headings, obstacle and goals are all drawn at the reset."""
    task = dataclasses.replace(
        envs.TASKS["goal"], yaw_spread_deg=30.0, obstacle_spread=0.5, goal_spread=1.0
    )
    env = envs.SwarmEnv(ball_with_sensors(), task=task, action="position", action_hz=25.0,
                        record=True)  # fmt: skip
    env.reset(seed=5)
    fly(env, 3, seed=3)
    env.reset()
    return env, fly(env, 10, seed=4)


def formation_realistic() -> tuple[Any, np.ndarray]:
    """Formation-v0 on the square with the realistic physics (motors, seeded turbulence):
    the leader by the mission's planner and controller, the followers by velocity actions."""
    env = envs.formation_env(scene=SQUARE, overrides=Overrides(physics="realistic"),
                             action="velocity", record=True, record_every=2)  # fmt: skip
    env.reset(seed=8)
    return env, fly(env, 20, seed=5)


class _Agents:
    """A PettingZoo env stepped by :func:`fly`: its agents' actions side by side."""

    def __init__(self, env: Any) -> None:
        self.env, self.core = env, env.core
        self.action_space = type("Space", (), {"shape": (env.core.policy.size, 4)})

    def step(self, a: np.ndarray) -> None:
        names = self.env.possible_agents
        self.env.step({n: a[k] for k, n in enumerate(names) if n in self.env.agents})


def parallel_rates() -> tuple[Any, np.ndarray]:
    """PettingZoo, body-rate actions (the attitude they integrate is the controller's
    memory), two agents beside a ball, with sensors."""
    env = envs.parallel_env(ball_with_sensors(), task="hover", action="rates", record=True)
    env.reset(seed=2)
    agents = _Agents(env)
    return agents, fly(agents, 15, seed=7)


CASES: dict[str, Callable[[], tuple[Any, np.ndarray]]] = {
    "parallel-rates": parallel_rates,
    "hover": hover_two_episodes,
    "sensors-position-goal": ball_position_goal,
    "formation-realistic": formation_realistic,
}


@pytest.fixture(scope="module", params=list(CASES))
def episode(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Any:
    """(the env, the actions given, the saved episode)"""
    env, given = CASES[request.param]()
    path = tmp_path_factory.mktemp("episode") / "episode.npz"
    env.core.save_recording(path)
    return env, given, path


def assert_same(again: mjswarm.Recording, first: mjswarm.Recording) -> None:
    """Every array bit for bit; meta too, but for the command line that asked for it."""
    assert set(again.arrays) == set(first.arrays)
    for key in first.arrays:
        if key != "meta":
            np.testing.assert_array_equal(again[key], first[key], err_msg=key)
    assert {k: v for k, v in again.meta.items() if k != "command"} == {
        k: v for k, v in first.meta.items() if k != "command"
    }


def test_the_episode_holds_every_ticks_action_and_its_draws(episode: Any) -> None:
    env, given, path = episode
    rec = load_recording(path)
    core = env.core
    per, every = core.ticks_per_action, core.record_every
    ticks = len(given) * per
    p, a = core.policy.size, core.action_size
    assert rec["actions"].shape == (ticks, p, a)  # every tick, not only the recorded rows
    assert rec["time"].shape == (ticks // every + 1,)
    held = np.clip(given.astype(np.float64).reshape(len(given), p, a), -1.0, 1.0)
    np.testing.assert_array_equal(rec["actions"], np.repeat(held, per, axis=0))
    np.testing.assert_array_equal(rec["start_pos"], rec["pos"][0])  # drawn, then flown
    env_meta = rec.meta["env"]
    assert rec.meta["commands_from"] == "actions" and rec.meta["schema_version"] == 4
    assert env_meta["ticks_per_action"] == per and env_meta["action"] == core.controller.mode
    assert env_meta["policy_drones"] == core.policy.tolist()
    assert env_meta["task"] == dataclasses.asdict(core.task)
    assert rec.meta["record_every"] == every


def test_the_cli_flies_it_again_bit_for_bit(episode: Any, tmp_path: Path, cli_rc) -> None:
    _, _, path = episode
    again = tmp_path / "again.npz"
    assert cli_rc("sim", "--rerun", path, "--out", again, "-q") == 0
    first, second = load_recording(path), load_recording(again)
    assert_same(second, first)
    assert second.meta["command"][:3] == ["mjswarm", "sim", "--rerun"]
    # and a rerun's file flies again as well
    third = tmp_path / "third.npz"
    assert cli_rc("sim", "--rerun", again, "--out", third, "-q") == 0
    assert_same(load_recording(third), first)


def test_python_flies_it_again_bit_for_bit(episode: Any) -> None:
    _, _, path = episode
    first = load_recording(path)
    assert_same(envs.rerun_episode(first), first)


def test_the_episode_draws_are_what_the_reset_drew() -> None:
    """The obstacle moved and the goals were offset at the reset: the file says by how much."""
    env, _ = ball_position_goal()
    rec = env.core.recording()
    meta = rec.meta["env"]
    assert meta["obstacles_moved"] is True and meta["reset_seed"] is None
    assert isinstance(meta["sensor_seed"], int)  # drawn from the episode's generator
    np.testing.assert_array_equal(rec["obstacle_start"], env.core.sim.obstacles.starts)
    assert not np.array_equal(rec["obstacle_start"], [[3.0, 0.0, 2.0]])
    np.testing.assert_array_equal(rec["goal_offset"], env.core._goal_offset)
    assert 0.0 < np.linalg.norm(rec["goal_offset"], axis=1).max() <= 1.0
    # the goals the recording shows as references: the mission's starts moved by the offsets
    np.testing.assert_array_equal(rec["ref_pos"][0], [[0, 0, 2], [0, 4, 2]] + rec["goal_offset"])


def test_a_vector_world_records_its_episode_the_same_way(tmp_path: Path, cli_rc) -> None:
    """Worlds of a batch record as the env alone does: after an autoreset, world 1's second
    episode (reset from its generator, not a seed) flies again from its file alone."""
    task = dataclasses.replace(envs.TASKS["formation"], episode_s=0.2)
    vec = envs.vector_env("mjswarm/Formation-v0", 2, scene=SQUARE, task=task, record=True,
                          record_every=2)  # fmt: skip
    vec.reset(seed=5)
    rng = np.random.default_rng(6)
    for _ in range(16):  # 10 steps, the autoreset step, 5 steps of the next episode
        vec.step(rng.uniform(-0.3, 0.3, vec.action_space.shape).astype(np.float32))
    path, again = tmp_path / "world1.npz", tmp_path / "again.npz"
    vec.cores[1].save_recording(path)
    first = load_recording(path)
    assert first["actions"].shape == (10, 3, 4)  # 5 steps of 2 ticks, the three followers
    assert first.meta["env"]["reset_seed"] is None
    assert first.meta["env"]["id"] == "mjswarm/Formation-v0"
    assert cli_rc("sim", "--rerun", path, "--out", again, "-q") == 0
    assert_same(load_recording(again), first)
    assert_same(envs.rerun_episode(first), first)


def test_a_one_drone_vector_world_flies_again_alone_bit_for_bit(tmp_path: Path) -> None:
    """A world of one drone among two computes its row as the env alone does (no product
    of one row that NumPy would sum otherwise than of two): its file flies again exactly."""
    task = dataclasses.replace(envs.TASKS["hover"], episode_s=0.1)
    vec = envs.vector_env("mjswarm/Hover-v0", 2, task=task, record=True)
    vec.reset(seed=5)
    rng = np.random.default_rng(6)
    for _ in range(4):
        vec.step(rng.uniform(-0.3, 0.3, vec.action_space.shape).astype(np.float32))
    path = tmp_path / "world1.npz"
    vec.cores[1].save_recording(path)
    first = load_recording(path)
    assert first["actions"].shape == (4 * vec.cores[1].ticks_per_action, 1, 4)
    assert not np.array_equal(first["wrench"][1], first["wrench"][2])  # the actions flew
    assert_same(envs.rerun_episode(first), first)


def test_a_mission_run_writes_no_episode_columns(tmp_path: Path) -> None:
    scene = mjswarm.load_scene(SQUARE)
    rec = mjswarm.Recorder.for_scene(scene, duration=0.05)
    mjswarm.Simulation(scene).run(0.05, [rec])
    got = rec.recording()
    assert not {c.name for c in schema.group("episode")} & set(got.arrays)
    assert got.meta["commands_from"] == "mission" and "env" not in got.meta


# ------------------------------------------------------------ bad files
@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short hover episode (2 ticks per step)."""
    env = envs.hover_env(record=True)
    env.reset(seed=1)
    fly(env, 4, seed=9)
    path = tmp_path_factory.mktemp("bad") / "episode.npz"
    env.core.save_recording(path)
    return path


def tampered(saved: Path, out: Path, change: Callable[[dict, dict], None]) -> Path:
    with np.load(saved, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    change(arrays, meta)
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(out, **arrays)
    return out


def _drop(*keys: str) -> Callable[[dict, dict], None]:
    def change(arrays: dict, meta: dict) -> None:
        for k in keys:
            del arrays[k]

    return change


def _set_actions(make: Callable[[np.ndarray], np.ndarray]) -> Callable[[dict, dict], None]:
    def change(arrays: dict, meta: dict) -> None:
        arrays["actions"] = make(arrays["actions"])

    return change


def _within_step(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a[1, 0, 0] = 0.5 * a[0, 0, 0] + 0.25  # the second tick of the first step differs
    return a


def _nan(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a[2:4] = np.nan
    return a


def _schema_3(arrays: dict, meta: dict) -> None:
    for c in schema.group("episode"):
        del arrays[c.name]
    del meta["env"]
    meta["schema_version"] = 3


def _no_env_key(arrays: dict, meta: dict) -> None:
    del meta["env"]["action"]


BAD = {
    "actions missing": (_drop("actions"), "has 'start_pos' but not 'actions'"),
    "episode columns missing": (
        _drop(*(c.name for c in schema.group("episode"))),
        "an environment's episode without its 'actions'",
    ),
    "actions of another action size": (
        _set_actions(lambda a: np.concatenate([a, a[:, :, :1]], axis=2)),
        "'actions' has shape (8, 1, 5), expected (K, 1, 4)",
    ),
    "actions of two dimensions": (
        _set_actions(lambda a: a[:, 0, :]),
        "key 'actions' has dtype float64 and 2 dims, expected kind 'f' with 3",
    ),
    "actions that change within a step": (
        _set_actions(_within_step),
        "'actions' changes within an environment step of 2 ticks",
    ),
    "NaN actions": (_set_actions(_nan), "'actions' holds values outside [-1, 1] or NaN"),
    "starts of other drones": (
        lambda arrays, meta: arrays.update(start_pos=np.zeros((2, 3))),
        "key 'start_pos' has shape (2, 3), expected (N, 3) with N = 1 drones",
    ),
    "schema 3": (_schema_3, "schema version 3, which does not hold its actions"),
    "schema 2": (
        lambda arrays, meta: meta.update(schema_version=2),
        "schema version 2 does not hold how the run was flown",
    ),
    "schema 1": (
        lambda arrays, meta: meta.update(schema_version=1),
        "schema version 1 does not hold how the run was flown",
    ),
    "meta env without the action mode": (_no_env_key, "meta env lacks 'action'"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_file_that_lost_what_flew_it_is_one_line_exit_2(
    saved: Path, tmp_path: Path, cli, case: str
) -> None:
    change, message = BAD[case]
    bad = tampered(saved, tmp_path / "bad.npz", change)
    out = tmp_path / "again.npz"
    rc, _, err = cli("sim", "--rerun", bad, "--out", out, "-q")
    assert rc == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]  # no temporary left either
    with pytest.raises(RecordingError, match=None):
        envs.rerun_episode(load_recording(bad))


def test_corrupted_actions_bytes_are_one_line_exit_2(saved: Path, tmp_path: Path, cli) -> None:
    """The bytes of the actions member damaged in the file (its zip checksum no longer holds)."""
    data = bytearray(saved.read_bytes())
    start = data.index(b"actions.npy")
    header = data.index(b"\n", data.index(b"descr", start)) + 1  # past the .npy header
    data[header + 8 : header + 40] = bytes(32)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(data))
    out = tmp_path / "again.npz"
    rc, _, err = cli("sim", "--rerun", bad, "--out", out, "-q")
    assert rc == 2 and "not a readable .npz recording" in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_an_episode_writes_the_declared_columns_in_order(saved: Path) -> None:
    with np.load(saved, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    episode = [c.name for c in schema.group("episode")]
    assert set(episode) <= set(arrays)
    assert list(arrays) == [c.name for c in schema.COLUMNS if c.name in arrays]
    sizes = {"T": 9, "N": 1, "M": 0, "K": 8, "P": 1, "A": 4}  # hover: 4 steps of 2 ticks
    for c in schema.group("episode"):
        want = tuple(sizes[d] if d in sizes else int(d) for d in c.shape)
        assert arrays[c.name].shape == want and arrays[c.name].dtype == np.float64, c.name


def test_an_episode_flown_with_two_blas_threads_flies_again_from_the_command_line(
    tmp_path: Path,
) -> None:
    """A training script's NumPy has its default BLAS threads, ``mjswarm`` one: the file
    flies again in a fresh ``python -m mjswarm.cli`` all the same (tests/test_blas.py)."""
    import os
    import subprocess
    import sys

    from mjswarm import blas

    restore = blas.limit_threads(2)
    try:
        env, _ = formation_realistic()
    finally:
        for put, old in restore:
            put(old)
    path, again = tmp_path / "episode.npz", tmp_path / "again.npz"
    env.core.save_recording(path)
    cmd = [sys.executable, "-m", "mjswarm.cli", "sim", "--rerun", str(path), "--out", str(again)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert_same(load_recording(again), load_recording(path))
