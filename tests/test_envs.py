"""The RL environments: the Gymnasium and PettingZoo API checks, what the observations,
actions, rewards and resets mean (against hand-derived numbers), and episodes that replay.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import mjswarm  # noqa: E402
import mjswarm.envs as envs  # noqa: E402
from mjswarm.errors import ConfigError  # noqa: E402
from mjswarm.state import Reference  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.xml"
HEXAGON = ROOT / "scenes" / "hexagon_dynamic.xml"
G = 9.81


def still(kind: str = "hover", **changes: Any) -> envs.Task:
    """A preset with the starts left where the mission puts them."""
    return dataclasses.replace(envs.TASKS[kind], start_spread=0.0, **changes)


def two_drones_and_a_ball() -> mjswarm.Scene:
    """Drone 0 at (0, 0, 2) facing +y, drone 1 at (0, 4, 2), a 1 m ball centred (2.5, 0, 2)."""
    mission = mjswarm.mission_from_dict(
        {
            "name": "probe",
            "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 10]},
            "drones": {"start": [[0, 0, 2], [0, 4, 2]], "start_yaw_deg": [90, 0]},
            "formation": {"offsets": [[0, 0, 0], [0, 4, 0]]},
            "leader": {"path": "hover"},
            "obstacles": [{"radius": 1.0, "pos": [2.5, 0, 2]}],
            "controller": {"type": "mpc"},
            "apf": {"field": "off"},
        }
    )
    return mjswarm.build_scene(mission)


# ------------------------------------------------------------------ API checks
def test_parallel_env_passes_pettingzoo_api_test() -> None:
    from pettingzoo.test import parallel_api_test

    env = envs.parallel_env(SQUARE, task="formation")
    assert env.possible_agents == ["drone0", "drone1", "drone2", "drone3"]
    parallel_api_test(env, num_cycles=25)
    assert env.state().shape == env.state_space.shape


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [("mjswarm/Hover-v0", {}), ("mjswarm/Formation-v0", {"scene": str(SQUARE)})],
)
def test_gymnasium_envs_pass_check_env(env_id: str, kwargs: dict[str, Any]) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # unbounded observations
        check_env(env.unwrapped, skip_render_check=True)
    if env_id == "mjswarm/Formation-v0":  # the three followers are the agent, 4 actions each
        assert env.action_space.shape == (12,)
        assert env.unwrapped.core.policy.tolist() == [1, 2, 3]


def test_vector_env_steps_copies_that_differ_by_seed() -> None:
    vec = envs.vector_env("mjswarm/Hover-v0", 3)
    assert isinstance(vec, envs.SwarmVectorEnv)
    obs, _ = vec.reset(seed=[0, 1, 2])
    assert obs.shape == (3, vec.single_observation_space.shape[0])
    assert not np.array_equal(obs[0], obs[1])  # each copy drew its own start
    for _ in range(5):
        obs, reward, term, trunc, _ = vec.step(np.zeros((3, 4), dtype=np.float32))
    assert reward.shape == (3,) and np.all(np.isfinite(obs))
    vec.close()


@pytest.mark.parametrize(
    ("action", "sensors", "network"),
    [("rotor", False, False), ("velocity", False, False), ("position", True, False),
     ("velocity", False, True)],
)  # fmt: skip
def test_vector_env_worlds_are_the_env_alone_bit_for_bit(
    action: str, sensors: bool, network: bool
) -> None:
    """Each world of the batch gives what the same env seeded alike gives alone, through
    crashes, time limits and next-step autoresets (with sensors: each episode's noise; over
    a lossy, delayed network: each world's own messages)."""
    from mjswarm.network import network_settings
    from mjswarm.vehicle.physics import physics_settings

    k, steps = 3, 240
    task = dataclasses.replace(
        envs.TASKS["formation"], start_spread=0.3, episode_s=0.8, max_goal_distance=4.5
    )
    scene = mjswarm.load_scene(SQUARE)
    if sensors:  # the default (noisy) IMU and fixes
        physics = physics_settings("ideal", sensors={})
        scene = dataclasses.replace(
            scene, mission=dataclasses.replace(scene.mission, physics=physics)
        )
    if network:
        net = network_settings(
            {"delay": {"type": "exponential", "minimum": 0.005, "mean": 0.04},
             "loss": {"type": "bernoulli", "probability": 0.2}}
        )  # fmt: skip
        scene = dataclasses.replace(scene, mission=dataclasses.replace(scene.mission, network=net))
    options = {"scene": scene, "task": task, "action": action}
    vec = envs.vector_env("mjswarm/Formation-v0", k, **options)
    alone = [envs.formation_env(**options) for _ in range(k)]
    assert all((env.core.received is not None) == network for env in alone)
    rng = np.random.default_rng(7)
    actions = rng.uniform(-0.6, 0.6, (steps, *vec.action_space.shape)).astype(np.float32)
    obs, _ = vec.reset(seed=11)
    for i, env in enumerate(alone):
        np.testing.assert_array_equal(obs[i], env.reset(seed=11 + i)[0])
    again = [False] * k
    ended = {"terminated": 0, "truncated": 0}
    for t in range(steps):
        obs, reward, term, trunc, _ = vec.step(actions[t])
        for i, env in enumerate(alone):
            if again[i]:  # next-step autoreset: the action is ignored
                o, r, te, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(actions[t, i])
            np.testing.assert_array_equal(obs[i], o)
            assert (reward[i], term[i], trunc[i]) == (r, te, tr)
            again[i] = te or tr
            ended["terminated"] += te
            ended["truncated"] += tr
    assert ended["terminated"] > 0 and ended["truncated"] > 0  # both kinds of autoreset flown


def test_vector_env_passes_gymnasium_vector_checks() -> None:
    from gymnasium.utils.env_checker import data_equivalence
    from gymnasium.vector.utils import batch_space

    vec = gymnasium.make_vec(
        "mjswarm/Formation-v0", 2, vectorization_mode="vector_entry_point", scene=str(SQUARE)
    )
    assert isinstance(vec, envs.SwarmVectorEnv)
    assert vec.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    assert vec.observation_space == batch_space(vec.single_observation_space, 2)
    assert vec.action_space == batch_space(vec.single_action_space, 2)
    first, _ = vec.reset(seed=3)
    assert vec.observation_space.contains(first)
    vec.action_space.seed(0)
    for _ in range(3):
        obs, reward, term, trunc, info = vec.step(vec.action_space.sample())
        assert vec.observation_space.contains(obs)
        assert reward.dtype == np.float64 and term.dtype == trunc.dtype == np.bool_
        assert info["crashed"].shape == (2, 3) and info["_crashed"].all()
    again, _ = vec.reset(seed=3)
    assert data_equivalence(first, again)  # reset is deterministic under a seed
    vec.close()


def test_vector_env_bad_arguments_say_so() -> None:
    with pytest.raises(ConfigError, match="unknown id 'mjswarm/Nope-v0'; valid: mjswarm/Hover"):
        envs.vector_env("mjswarm/Nope-v0", 2)
    with pytest.raises(ConfigError, match="num_envs must be a whole number >= 1"):
        envs.vector_env("mjswarm/Hover-v0", 0)
    vec = envs.vector_env("mjswarm/Hover-v0", 2)
    with pytest.raises(ConfigError, match="3 seeds for 2 worlds"):
        vec.reset(seed=[0, 1, 2])


def test_formation_env_without_scene_says_so() -> None:
    with pytest.raises(ConfigError, match="needs scene="):
        gymnasium.make("mjswarm/Formation-v0")


# ------------------------------------------------------------------ observations
def test_observation_is_in_the_drone_frame_with_exact_surface_points() -> None:
    core = envs.SwarmCore(two_drones_and_a_ball(), task=still(), neighbours=1, surfaces=2)
    obs = core.reset(np.random.default_rng(0))
    lay = core.layout
    o = obs[0]
    # facing +y: world x is body -y, world y is body +x
    np.testing.assert_allclose(o[lay["up"]], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(o[lay["goal"]], 0.0, atol=1e-12)
    nb = o[lay["neighbours"]]
    np.testing.assert_allclose(nb, [4, 0, 0, 0, 0, 0, 1], atol=1e-9)  # drone1 4 m along +y
    s = o[lay["surfaces"]].reshape(2, 5)
    # the ball: nearest point (1.5, 0, 2), 1.5 m from the centre, 1.15 m from the 0.35 m disc
    np.testing.assert_allclose(s[0, :3], [0, -1.5, 0], atol=1e-6)
    assert s[0, 3] == pytest.approx(1.5 - 0.35, abs=1e-6)
    assert s[0, 4] == 1.0
    # the floor, 2 m below the centre and 2 - 0.04 m below the disc (parallel to it, so
    # any point below the disc is a nearest one)
    assert s[1, 2] == pytest.approx(-2.0, abs=1e-6) and np.hypot(*s[1, :2]) <= 0.35 + 1e-9
    assert s[1, 3] == pytest.approx(2.0 - 0.04, abs=1e-6)
    # drone 1 heads +x: its neighbour is 4 m along -y, the ball 2.5 m off along +x
    nb1 = obs[1][lay["neighbours"]]
    np.testing.assert_allclose(nb1, [0, -4, 0, 0, 0, 0, 1], atol=1e-9)
    assert obs.shape == (2, core.obs_size)


def test_missing_neighbours_and_surfaces_are_zeros_with_a_zero_flag() -> None:
    core = envs.SwarmCore(envs.hover_scene(), task=still(), neighbours=2, surfaces=3)
    o = core.reset(np.random.default_rng(0))[0]
    assert np.all(o[core.layout["neighbours"]] == 0.0)  # alone
    s = o[core.layout["surfaces"]].reshape(3, 5)
    assert s[0, 4] == 1.0 and s[0, 3] == pytest.approx(2.0 - 0.04, abs=1e-6)  # the floor
    assert np.all(s[1:] == 0.0)


# ------------------------------------------------------------------ actions
def _fly(core: envs.SwarmCore, action: np.ndarray, steps: int) -> None:
    core.reset(np.random.default_rng(0))
    for _ in range(steps):
        core.step(action)


def test_rotor_action_zero_hovers_and_one_doubles_the_thrust() -> None:
    core = envs.SwarmCore(envs.hover_scene(), task=still())
    _fly(core, np.zeros((1, 4)), 25)  # 0.5 s at the hover speed: nothing moves
    assert np.allclose(core.sim.drone_state().pos[0], [0, 0, 2], atol=1e-9)
    assert np.allclose(core.sim.rotor_speed, core.sim.airframe.hover_rotor_speed, rtol=1e-12)
    _fly(core, np.ones((1, 4)), 10)  # w_max: twice the weight, so a = g up, for 0.2 s
    dz = core.sim.drone_state().pos[0, 2] - 2.0
    assert dz == pytest.approx(0.5 * G * 0.2**2, rel=0.02)
    assert np.allclose(core.sim.rotor_speed, core.sim.airframe.max_rotor_speed)


def test_rates_action_holds_level_and_turns_at_the_commanded_yaw_rate() -> None:
    core = envs.SwarmCore(envs.hover_scene(), task=still(), action="rates", max_rate=1.0)
    _fly(core, np.zeros((1, 4)), 50)  # hover thrust, no rates: 1 s still
    assert np.linalg.norm(core.sim.drone_state().pos[0] - [0, 0, 2]) < 1e-6
    a = np.array([[0.0, 0.0, 0.0, 0.5]])  # 0.5 rad/s about body z
    _fly(core, a, 50)
    yaw1 = mjswarm.rotations.quat_to_euler(core.sim.drone_state().quat[0])[2]
    for _ in range(50):
        core.step(a)
    yaw2 = mjswarm.rotations.quat_to_euler(core.sim.drone_state().quat[0])[2]
    assert (yaw2 - yaw1) == pytest.approx(0.5, rel=0.05)  # over the second second
    assert abs(core.sim.drone_state().pos[0, 2] - 2.0) < 0.05


def test_velocity_action_settles_at_its_speed_through_the_mpc() -> None:
    core = envs.SwarmCore(
        envs.hover_scene(), task=still(), action="velocity", max_speed=2.0, action_hz=0.25
    )
    _fly(core, np.array([[0.5, 0.0, 0.0]]), 1)  # 1 m/s along x, held 4 s
    vel = core.sim.drone_state().vel[0]
    assert vel[0] == pytest.approx(1.0, abs=0.05)
    assert abs(vel[1]) < 0.02 and abs(vel[2]) < 0.02


def test_position_action_goes_to_its_setpoint_through_the_mpc() -> None:
    core = envs.SwarmCore(
        envs.hover_scene(), task=still(), action="position", max_offset=1.0, action_hz=0.25
    )
    _fly(core, np.array([[0.5, 0.0, -0.25]]), 1)  # 0.5 m along x, 0.25 m down, held 4 s
    pos = core.sim.drone_state().pos[0]
    np.testing.assert_allclose(pos, [0.5, 0.0, 1.75], atol=0.05)


def test_project_flies_the_leader_while_the_policy_flies_the_followers(tmp_path: Path) -> None:
    env = gymnasium.make("mjswarm/Formation-v0", scene=str(SQUARE), record=True).unwrapped
    env.reset(seed=0)
    for _ in range(100):  # 2 s of hover-speed followers
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    run = env.core.recording()
    hover = env.core.sim.airframe.hover_rotor_speed
    speeds = run["rotor_speed"][:-1]
    assert np.allclose(speeds[:, 1:], hover, rtol=1e-12)  # the policy's: action 0
    assert np.ptp(speeds[:, 0]) > 1.0  # the leader's: the MPC at work
    leader = run["pos"][:, 0]
    assert np.linalg.norm(leader[-1] - leader[0]) > 0.5  # off along its mission


# ------------------------------------------------------------------ episodes
def test_crash_terminates_and_the_time_limit_truncates() -> None:
    env = envs.SwarmEnv(envs.hover_scene(), task=still(episode_s=1.0))
    env.reset(seed=0)
    for k in range(1, 51):  # action 0: hover until the time limit
        _, reward, term, trunc, _ = env.step(np.zeros(4, dtype=np.float32))
        assert not term and trunc == (k == 50)
        assert reward == pytest.approx(1.0, abs=1e-6)  # on the goal, still
    env.reset(seed=0)
    for _ in range(50):  # rotors off: a free fall from 2 m onto the floor
        _, reward, term, trunc, _ = env.step(-np.ones(4, dtype=np.float32))
        if term:
            break
    assert term and not trunc
    assert reward < -5.0  # the crash penalty
    assert env.core.sim.crash.crash_reason[0] == "floor"
    # falling 2 m less the disc's half height takes sqrt(2 h / g); contact within a step
    t_fall = math.sqrt(2 * (2.0 - 0.04) / G)
    assert abs(env.core.steps * 0.02 - t_fall) <= 0.02 + 1e-9


def test_a_crash_of_a_later_episode_stops_the_policy_drones_rotors() -> None:
    """The policy's controller reads the crash marks of the episode being flown."""
    env = envs.SwarmEnv(envs.hover_scene(), task=still(episode_s=1.0))
    env.reset(seed=0)
    env.reset(seed=1)  # a second episode: the monitor was reset
    for _ in range(50):  # rotors off: onto the floor
        *_, term, _, _ = env.step(-np.ones(4, dtype=np.float32))
        if term:
            break
    assert term
    sim, ctrl = env.core.sim, env.core.controller
    assert sim.crash.crashed[0]
    state = sim.drone_state()
    hold = Reference.hold(state.pos, np.zeros(1))
    ctrl.set_action(np.ones((1, 4)), state)  # full throttle asked
    assert np.array_equal(ctrl.compute(state, hold)[0], np.zeros(4))  # the rotors stay off
    sim.crash.crashed[0] = False  # (not crashed, the same action flies)
    assert np.any(ctrl.compute(state, hold)[0] != 0.0)


def test_parallel_agents_leave_when_they_crash() -> None:
    env = envs.parallel_env(SQUARE, task=still("formation"))
    env.reset(seed=0)
    act = {a: np.zeros(4, dtype=np.float32) for a in env.agents}
    act["drone2"] = -np.ones(4, dtype=np.float32)  # rotors off: drone2 falls
    for _ in range(200):
        _, _, terms, _, _ = env.step({a: act[a] for a in env.agents})
        if terms.get("drone2"):
            break
    assert terms["drone2"] and "drone2" not in env.agents
    assert not any(v for k, v in terms.items() if k != "drone2")


def test_same_seed_same_episode_bit_for_bit() -> None:
    def episode(env: envs.SwarmEnv, seed: int) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(99)
        rows = [obs]
        for _ in range(30):
            obs, *_ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32))
            rows.append(obs)
        return np.array(rows)

    task = dataclasses.replace(envs.TASKS["formation"], obstacle_spread=1.0)
    a = envs.SwarmEnv(HEXAGON, task=task)
    first = episode(a, 7)
    episode(a, 8)  # another episode between: nothing of it may leak
    again = episode(a, 7)
    np.testing.assert_array_equal(first, again)
    b = envs.SwarmEnv(HEXAGON, task=task)
    np.testing.assert_array_equal(first, episode(b, 7))
    assert not np.array_equal(first, episode(b, 8))


def test_reset_moves_starts_and_obstacles_without_rebuilding_the_model() -> None:
    task = dataclasses.replace(
        envs.TASKS["formation"], start_spread=0.5, yaw_spread_deg=20.0, obstacle_spread=1.0
    )
    core = envs.SwarmCore(HEXAGON, task=task)
    model, data = core.sim.model, core.sim.data
    mission = core.mission
    start = np.asarray(mission.drones.start)
    ob0 = np.array([o.pos for o in mission.obstacles])
    seen = []
    for seed in range(3):
        core.reset(np.random.default_rng(seed))
        assert core.sim.model is model and core.sim.data is data
        s = core.sim.drone_state()
        moved = np.linalg.norm(s.pos - start, axis=1)
        assert np.all(moved <= 0.5 + 1e-12) and np.all(moved > 0)
        yaw = mjswarm.rotations.quat_to_euler(s.quat)[:, 2]
        assert np.all(np.abs(yaw) <= math.radians(20.0) + 1e-12)
        w = core.sim.world_state()
        at0 = w.obstacle_pos - core.sim.obstacles.at(0.0)[0]
        assert np.all(at0 == 0.0)  # the world is at t = 0
        starts = core.sim.obstacles.starts  # the scripts' starts
        d = np.linalg.norm((starts - ob0)[:, :2], axis=1)
        assert np.all(d <= 1.0 + 1e-12) and np.all(starts[:, 2] == ob0[:, 2])
        seen.append(starts.copy())
    assert not np.array_equal(seen[0], seen[1])
    # a plain reset goes back to the scene's own starts
    core.sim.reset()
    np.testing.assert_array_equal(core.sim.obstacles.starts, ob0)
    np.testing.assert_array_equal(core.sim.drone_state().pos, start)


def test_recorded_episode_loads_and_plots(tmp_path: Path) -> None:
    env = envs.SwarmEnv(envs.hover_scene(), task="hover", record=True)
    env.reset(seed=3)
    start = env.core.sim.drone_state().pos.copy()
    for _ in range(20):
        env.step(np.zeros(4, dtype=np.float32))
    path = tmp_path / "policy.npz"
    env.core.save_recording(path)
    run = mjswarm.load_recording(path)
    assert run["pos"].shape == (41, 1, 3)  # 20 steps of two 10 ms ticks, plus the start
    np.testing.assert_array_equal(run["pos"][0], start)
    np.testing.assert_allclose(run["ref_pos"][0], [[0, 0, 2]])  # the goal, as reference
    env.reset(seed=4)  # the finished episode stays available
    assert env.core.recording()["pos"].shape[0] == 1
    from mjswarm.cli import main

    assert main(["plot", str(path), "-o", str(tmp_path / "figs")]) == 0  # as `mjswarm plot`
    assert (tmp_path / "figs" / "position.png").is_file()
    # the policy's actions flew it: the file says so, and holds them to fly it again
    # (tests/test_env_rerun.py)
    assert run.meta["commands_from"] == "actions"
    assert run["actions"].shape == (40, 1, 4)
    np.testing.assert_array_equal(run["actions"], 0.0)
    again = tmp_path / "again.npz"
    assert main(["sim", "--rerun", str(path), "--out", str(again), "-q"]) == 0
    np.testing.assert_array_equal(mjswarm.load_recording(again)["pos"], run["pos"])


# ------------------------------------------------------------------ rewards
def test_reward_follows_its_formula() -> None:
    task = dataclasses.replace(
        envs.TASKS["goal"], start_spread=0.0, goal_spread=1.5, w_vel=0.3, w_rate=0.0
    )
    core = envs.SwarmCore(envs.hover_scene(), task=task)
    core.reset(np.random.default_rng(5))
    offset = core._goal_offset[0]
    d = float(np.linalg.norm(offset))
    assert 0.0 < d <= 1.5
    _, reward, _, _ = core.step(np.zeros((1, 4)))  # at the hover speed nothing moves
    np.testing.assert_allclose(core.sim.drone_state().pos[0], [0.0, 0.0, 2.0], atol=1e-12)
    # at rest on the start: d from the goal, no velocity error, no rate, no surface near
    assert reward[0] == pytest.approx(max(0.0, 1.0 - 0.5 * d), abs=1e-12)
    _, reward, _, _ = core.step(np.full((1, 4), 0.5))  # climbing: the velocity term counts
    s = core.sim.drone_state()
    expect = 1.0 - 0.5 * np.linalg.norm(core.planner.goal_pos[0] - s.pos[0])
    expect -= 0.3 * np.linalg.norm(s.vel[0])
    assert reward[0] == pytest.approx(max(0.0, expect), abs=1e-12)


def test_straying_past_max_goal_distance_terminates() -> None:
    core = envs.SwarmCore(envs.hover_scene(), task=still(max_goal_distance=0.3))
    core.reset(np.random.default_rng(0))
    for _ in range(50):
        _, reward, term, _ = core.step(np.ones((1, 4)))  # up at g
        if term[0]:
            break
    assert term[0] and reward[0] < -5.0
    # 0.3 m at a = g takes sqrt(0.6 / g) = 0.247 s: the 13th step of 20 ms
    assert abs(core.steps * 0.02 - math.sqrt(0.6 / G)) <= 0.02


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"task": "fly"}, "task: unknown name 'fly'"),
        ({"task": {"kind": "hover", "w_pos": -1}}, "w_pos: must be >= 0"),
        ({"task": {"kind": "hover", "speed": 1}}, "task.speed: unknown key"),
        ({"action": "thrust"}, "action: unknown mode 'thrust'"),
        ({"action_hz": 30}, "action_hz 30 must divide the control rate 100 Hz"),
        ({"policy_drones": [7]}, "policy_drones: 7 is not a drone index"),
        ({"policy_drones": ["drone9"]}, "policy_drones: no drone 'drone9'"),
        ({"neighbours": -1}, "neighbours must be a whole number"),
    ],
)
def test_bad_options_are_one_line_config_errors(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        envs.SwarmCore(SQUARE, **kwargs)


def test_bad_actions_are_refused() -> None:
    core = envs.SwarmCore(envs.hover_scene(), task=still())
    core.reset(np.random.default_rng(0))
    with pytest.raises(ConfigError, match="action must have shape"):
        core.step(np.zeros((1, 3)))
    with pytest.raises(ConfigError, match="NaN or inf"):
        core.step(np.full((1, 4), np.nan))


def test_observation_rotation_is_the_projects_quaternion_matrix() -> None:
    from mjswarm.envs.observe import rotation
    from mjswarm.rotations import quat_to_mat

    q = np.random.default_rng(0).normal(size=(64, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(rotation(q), quat_to_mat(q), rtol=0, atol=1e-15)


def test_simulation_reset_refuses_starts_of_the_wrong_shape() -> None:
    sim = mjswarm.Simulation(mjswarm.load_scene(SQUARE))
    with pytest.raises(ConfigError, match=r"reset: starts must be finite, of shape \(4, 3\)"):
        sim.reset(starts=np.zeros((3, 3)))
    with pytest.raises(ConfigError, match="obstacle_starts"):
        sim.reset(obstacle_starts=np.full((len(sim.mission.obstacles), 3), np.nan))


def test_a_mission_that_mixes_airframes_is_refused_with_its_airframes_named() -> None:
    # the action maps and the observation's scales read one airframe
    mission = mjswarm.mission_from_dict(
        {
            "name": "mixed",
            "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 10]},
            "drones": {"start": [[0, 0, 2], [0, 4, 2]], "airframe": ["paper", "cf2"]},
            "formation": {"offsets": [[0, 0, 0], [0, 4, 0]]},
            "leader": {"path": "hover"},
            "apf": {"field": "off"},
        }
    )
    with pytest.raises(ConfigError, match="one airframe.*cf2, paper"):
        gymnasium.make("mjswarm/Formation-v0", scene=mjswarm.build_scene(mission))


def test_velocity_action_on_a_crazyflie_with_rotor_lag_models_the_lag_and_settles() -> None:
    # the cf2's rotors lag 0.145 s: the paper's cascade without that in its model diverges
    # (tests/test_mpc_realistic.py); the actions' MPC must take it from the physics
    mission = mjswarm.mission_from_dict(
        {
            "name": "cf2",
            "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-5, -5, 0], "upper": [5, 5, 6]},
            "drones": {"start": [[0, 0, 2]], "airframe": "cf2"},
            "formation": {"offsets": [[0, 0, 0]]},
            "leader": {"path": "hover"},
            "physics": {"preset": "ideal", "motors": {"enabled": True}},
            "apf": {"field": "off"},
        }
    )
    core = envs.SwarmCore(
        mjswarm.build_scene(mission), task=still(), action="velocity", max_speed=1.0,
        action_hz=0.25,
    )  # fmt: skip
    af = core.sim.airframe
    assert core.controller.mpc.settings.motor_lag == pytest.approx(
        0.5 * (af.motor_tau_up + af.motor_tau_down)
    )
    _fly(core, np.array([[0.3, 0.0, 0.0]]), 1)  # 0.3 m/s along x, held 4 s
    vel = core.sim.drone_state().vel[0]
    assert vel[0] == pytest.approx(0.3, abs=0.05)
    assert abs(vel[1]) < 0.03 and abs(vel[2]) < 0.03
