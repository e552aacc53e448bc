"""The RL environments with sensors on (``physics.sensors``): observations from the estimate,
rewards and terminations from the truth.

Hand-derived references:

- the observation's body rate is the estimate's, the last gyro sample less the estimated
  bias: with no bias at the start and a walk of 1.9e-5 rad/s^2/sqrt(Hz) (2.5e-5 rad/s over
  5 s), it differs from the true rate by the gyro's white noise alone, of spread
  ``sigma_n / sqrt(dt)`` per axis (the IMU's model, docs/physics.md);
- with noise-free sensors the estimate is the truth to rounding, so the observation is;
- a drone whose rotors hold their hover speed (``rotor`` action 0) at its hover point stays
  there whatever its estimate says: its reward is ``w_alive`` less the truth's
  (vanishing) errors, and it never strays.

With sensors off the observations, rewards and terminations of a few short episodes must equal
``tests/data/envs_sensors_off.npz`` (bit for bit where it was recorded), made by
the project before the estimate reached the observations (commit aa8d03f; ``python
tests/test_envs_sensors.py --record`` rewrites it, for a deliberate change of the
environments' numbers).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import mjswarm  # noqa: E402
import mjswarm.envs as envs  # noqa: E402
from mjswarm.envs.observe import observe  # noqa: E402
from mjswarm.state import DroneState  # noqa: E402
from mjswarm.vehicle.physics import physics_settings  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.xml"
RECORDED = ROOT / "tests" / "data" / "envs_sensors_off.npz"

#: noise-free sensors: the estimate is the truth to rounding
EXACT = {
    "imu": {"accel_noise": 0, "accel_bias_walk": 0, "gyro_noise": 0, "gyro_bias_walk": 0},
    "fix": {"pos_std": 0, "vel_std": 0, "att_std": 0, "latency": 0},
}


def with_sensors(scene: mjswarm.Scene, sensors: Any) -> mjswarm.Scene:
    """``scene`` under ideal physics with ``physics.sensors`` set to ``sensors``."""
    physics = physics_settings("ideal", sensors=sensors)
    return dataclasses.replace(scene, mission=dataclasses.replace(scene.mission, physics=physics))


def still(kind: str = "hover", **changes: Any) -> envs.Task:
    """A preset with the starts left where the mission puts them."""
    return dataclasses.replace(envs.TASKS[kind], start_spread=0.0, **changes)


def truth_observation(core: envs.SwarmCore) -> np.ndarray:
    """The observation a drone with perfect information would have now."""
    sim, i = core.sim, core.policy
    return observe(
        sim.drone_state(),
        i,
        core.planner.goal_pos[i],
        core.planner.goal_vel[i],
        sim.world_state().proximity.surfaces,
        core.controller.action,
        neighbours=core.neighbours,
        nearest_surfaces=core.surfaces,
    )


def slot_goals(core: envs.SwarmCore, state: DroneState) -> tuple[np.ndarray, np.ndarray]:
    """The formation task's goals from ``state``, by hand: the leader's position plus its
    heading's turn of each offset; the leader's own goal, the mission's target."""
    mission = core.mission
    lead = mission.drones.leader
    w, x, y, z = state.quat[lead]
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    c, s = math.cos(yaw), math.sin(yaw)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    goal_pos = state.pos[lead] + np.asarray(mission.formation.offsets) @ turn.T
    goal_vel = np.tile(state.vel[lead], (core.n, 1))
    world = core.sim.world_state()
    goal_pos[lead], goal_vel[lead] = world.target_pos, world.target_vel
    return goal_pos, goal_vel


# --------------------------------------------------------------- observations
def test_observation_is_the_estimates_and_the_surfaces_are_measured_true() -> None:
    scene = with_sensors(mjswarm.load_scene(SQUARE), {})
    core = envs.SwarmCore(scene, task=still("formation"), policy_drones=[1, 2, 3])
    core.reset(np.random.default_rng(0), seed=7)
    lay = core.layout
    surf = lay["surfaces"]
    others = np.ones(core.obs_size, dtype=bool)
    others[surf] = False
    moved = 0.0
    for _ in range(20):
        obs = core.step(np.zeros((3, 4)))[0]
        sim = core.sim
        est = sim.estimate()
        assert est is not None
        goal_pos, goal_vel = slot_goals(core, est)  # the slots of the leader's estimate
        i = core.policy
        known = observe(
            est,
            i,
            goal_pos[i],
            goal_vel[i],
            sim.world_state().proximity.surfaces,
            core.controller.action,
            neighbours=core.neighbours,
            nearest_surfaces=core.surfaces,
        )
        np.testing.assert_array_equal(obs[:, others], known[:, others])
        # the surfaces: the true vectors in the true body frames, as on a perfect drone
        truth = truth_observation(core)
        np.testing.assert_allclose(obs[:, surf], truth[:, surf], rtol=0, atol=1e-12)
        assert obs[:, surf][:, 4::5].sum() >= 3  # surfaces in range: the check is live
        moved = max(moved, float(np.abs(obs[:, others] - truth[:, others]).max()))
    assert moved > 1e-4  # the estimate is not the truth
    # the leader flies the mission: its slots moved, so the goals compared above are live
    assert np.linalg.norm(core.sim.drone_state().pos[0] - core.mission.drones.start[0]) > 0.01


def test_observation_errors_are_the_sensors_noise() -> None:
    scene = with_sensors(envs.hover_scene(), {})
    core = envs.SwarmCore(scene, task=still())
    core.reset(np.random.default_rng(0), seed=3)
    lay = core.layout
    errors: dict[str, list[np.ndarray]] = {name: [] for name in ("omega", "goal", "vel")}
    for _ in range(250):  # 5 s
        obs = core.step(np.zeros((1, 4)))[0]
        truth = truth_observation(core)
        for name, err in errors.items():
            err.append(obs[0, lay[name]] - truth[0, lay[name]])
    dt = core.mission.timing.dt_physics
    white = 1.6968e-4 / math.sqrt(dt)  # the gyro's per-sample spread [rad/s]
    rms = {name: float(np.sqrt(np.mean(np.square(err)))) for name, err in errors.items()}
    assert rms["omega"] == pytest.approx(white, rel=0.12)  # 750 samples: 2.6 % spread
    # the filter averages 1 cm fixes: its position error is below theirs, never zero
    assert 1e-4 < rms["goal"] < 0.01
    assert 1e-4 < rms["vel"] < 0.05
    assert np.all(np.abs(np.array(errors["goal"])) < 0.05)  # 5 fix spreads


def test_observation_from_noise_free_sensors_is_the_truth() -> None:
    core = envs.SwarmCore(with_sensors(envs.hover_scene(), EXACT), task=still(), action="rates")
    core.reset(np.random.default_rng(0), seed=3)
    for _ in range(50):
        obs = core.step(np.array([[0.05, 0.2, -0.1, 0.3]]))[0]
        np.testing.assert_allclose(obs, truth_observation(core), rtol=0, atol=1e-9)


# ------------------------------------------------------- rewards, terminations
def test_rewards_and_terminations_are_the_truths() -> None:
    """Rotor actions do not read the state: the same flight with or without sensors."""
    task = still(max_goal_distance=0.5)
    rng = np.random.default_rng(11)
    actions = np.zeros((120, 1, 4))
    actions[60:] = rng.uniform(-0.02, 0.02, (60, 1, 4))
    plain = envs.SwarmCore(envs.hover_scene(), task=task)
    noisy = envs.SwarmCore(with_sensors(envs.hover_scene(), {"fix": {"pos_std": 1.0}}), task=task)
    plain.reset(np.random.default_rng(0), seed=5)
    noisy.reset(np.random.default_rng(0), seed=5)
    strayed = 0
    for k, a in enumerate(actions):
        obs_p, rew_p, term_p, _ = plain.step(a)
        obs_n, rew_n, term_n, _ = noisy.step(a)
        np.testing.assert_array_equal(rew_n, rew_p)
        np.testing.assert_array_equal(term_n, term_p)
        assert not term_n.any()
        truth = noisy.sim.drone_state()
        goal = noisy.planner.goal_pos
        d = np.linalg.norm(goal - truth.pos, axis=1)
        dv = np.linalg.norm(truth.vel, axis=1)
        w = np.linalg.norm(truth.omega, axis=1)
        expected = np.maximum(0.0, 1.0 - 0.5 * d - 0.05 * dv - 0.02 * w)
        np.testing.assert_allclose(rew_n, expected, rtol=0, atol=1e-12)
        if k < 60:  # hovering: the truth at the goal
            assert rew_n[0] == pytest.approx(1.0, abs=1e-9)
        est = noisy.sim.estimate()
        assert est is not None
        strayed += int(np.linalg.norm(goal - est.pos, axis=1)[0] > task.max_goal_distance)
        assert not np.array_equal(obs_n, obs_p)
    # the estimate strayed past max_goal_distance, the truth did not: no termination
    assert strayed > 0


# ------------------------------------------------------------------- actions
@pytest.mark.parametrize("mode", ["velocity", "position"])
def test_controller_actions_fly_on_the_estimate(mode: str) -> None:
    scene = with_sensors(envs.hover_scene(), {"fix": {"pos_std": 0.05}})
    core = envs.SwarmCore(scene, task=still(), action=mode)
    core.reset(np.random.default_rng(0), seed=2)
    mpc = core.controller.mpc
    assert mpc is not None
    seen: list[tuple[DroneState, DroneState, Any]] = []
    compute = mpc.compute

    def spy(state: DroneState, ref: Any) -> np.ndarray:
        est = core.sim.estimate()
        assert est is not None
        seen.append((state, est, ref))
        return compute(state, ref)

    mpc.compute = spy  # type: ignore[method-assign]
    action = np.array([[0.3, -0.2, 0.1]])
    for _ in range(10):
        known = core.sim.estimate()
        assert known is not None
        seen.clear()
        core.step(action)
        assert len(seen) == core.ticks_per_action
        for state, est, ref in seen:
            np.testing.assert_array_equal(state.pos, est.pos)
            np.testing.assert_array_equal(state.vel, est.vel)
            if mode == "position":  # the setpoint: from where the drone knew it was
                np.testing.assert_allclose(ref.pos, known.pos + core.controller.max_offset * action)
        assert not np.array_equal(known.pos, core.sim.drone_state().pos)


# --------------------------------------------------------------------- resets
def test_each_episode_draws_its_own_sensor_noise_and_a_seed_replays_it() -> None:
    core = envs.SwarmCore(with_sensors(envs.hover_scene(), {}), task=still())

    def episode(seed: int | None, rng: np.random.Generator) -> np.ndarray:
        obs = [core.reset(rng, seed=seed)]
        obs += [core.step(np.zeros((1, 4)))[0] for _ in range(10)]
        return np.array(obs)

    rng = np.random.default_rng(0)
    first = episode(4, np.random.default_rng(4))
    again = episode(4, np.random.default_rng(4))
    other = episode(5, np.random.default_rng(5))
    unseeded = episode(None, rng)
    np.testing.assert_array_equal(again, first)
    assert not np.array_equal(other, first)  # the starts are the same: the noise differs
    assert not np.array_equal(unseeded, first)
    assert not np.array_equal(episode(None, rng), unseeded)


# -------------------------------------------------------------- sensors off
def sensors_off_episodes() -> dict[str, np.ndarray]:
    """Observations, rewards and terminations of short episodes without sensors."""
    cases = {
        "square_formation_rotor": (
            lambda: envs.SwarmCore(SQUARE, task="formation"),
            3,
        ),
        "square_followers_velocity": (
            lambda: envs.SwarmCore(
                SQUARE, task="formation", action="velocity", policy_drones=[1, 2, 3]
            ),
            4,
        ),
        "hover_position": (
            lambda: envs.SwarmCore(envs.hover_scene(), task="hover", action="position"),
            5,
        ),
    }
    out: dict[str, np.ndarray] = {}
    for name, (make, seed) in cases.items():
        core = make()
        actions = np.random.default_rng(seed + 100).uniform(
            -0.3, 0.3, (12, core.policy.size, core.action_size)
        )
        obs = [core.reset(np.random.default_rng(seed), seed=seed)]
        rewards, terminated = [], []
        for a in actions:
            o, r, t, _ = core.step(a)
            obs.append(o)
            rewards.append(r)
            terminated.append(t)
        out[f"{name}/obs"] = np.array(obs)
        out[f"{name}/reward"] = np.array(rewards)
        out[f"{name}/terminated"] = np.array(terminated)
    return out


def test_without_sensors_the_episodes_are_as_recorded() -> None:
    """Bit for bit on the machine that recorded them; to 1e-9 elsewhere, where another
    BLAS or CPU may add the MPC's products in another order."""
    recorded = np.load(RECORDED)
    now = sensors_off_episodes()
    assert sorted(recorded.files) == sorted(now)
    for key, value in now.items():
        assert value.dtype == recorded[key].dtype, key
        if value.dtype.kind == "f":
            np.testing.assert_allclose(value, recorded[key], rtol=1e-9, atol=1e-9, err_msg=key)
        else:
            np.testing.assert_array_equal(value, recorded[key], err_msg=key)


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        raise SystemExit("usage: python tests/test_envs_sensors.py --record")
    np.savez_compressed(RECORDED, **sensors_off_episodes())  # type: ignore[arg-type]
    print(f"wrote {RECORDED}")
