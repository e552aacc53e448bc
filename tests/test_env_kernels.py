"""The environments' compiled step end against small NumPy references written here.

The references are the observation and the reward as NumPy computed them before the
kernels (:mod:`mjswarm.kernels.env`): the kernels must give the same bits (sign of zero
included) on random states, drone counts, neighbour and surface counts, ties, and with the
surfaces sensed from a true pose.
"""

from __future__ import annotations

import numpy as np
import pytest

from mjswarm.envs.observe import _Q2R, observe, rotation
from mjswarm.kernels.env import formation_goals, step_reward
from mjswarm.state import DroneState
from mjswarm.world.geometry import PairDistances


def ref_rotation(quat: np.ndarray) -> np.ndarray:
    qq = (quat[:, :, None] * quat[:, None, :]).reshape(-1, 16)
    return (qq @ _Q2R + np.eye(3).ravel()).reshape(-1, 3, 3)  # type: ignore[no-any-return]


def ref_observe(
    state: DroneState,
    drones: np.ndarray,
    goals: tuple[np.ndarray, np.ndarray],
    pairs_action: tuple[PairDistances, np.ndarray],
    counts: tuple[int, int],
    truth: DroneState | None,
) -> np.ndarray:
    """The observation rows by NumPy: stacked world vectors turned by one product."""
    (goal_pos, goal_vel), (surfaces, action), (neighbours, s) = goals, pairs_action, counts
    p, n = drones.size, state.pos.shape[0]
    k = min(neighbours, n - 1)
    world = np.zeros((p, 3 + 2 * k + s, 3))
    pos, vel = state.pos[drones], state.vel[drones]
    world[:, 0], world[:, 1], world[:, 2] = vel, goal_pos - pos, goal_vel - vel
    rows = np.arange(p)
    if k > 0:
        rel = state.pos[None, :, :] - pos[:, None, :]
        d2 = np.einsum("pnj,pnj->pn", rel, rel)
        d2[rows, drones] = np.inf
        near = np.argsort(d2, axis=1, kind="stable")[:, :k]
        world[:, 3 : 3 + k] = rel[rows[:, None], near]
        world[:, 3 + k : 3 + 2 * k] = state.vel[near] - vel[:, None, :]
    extra = np.zeros((p, s, 2))
    found: list[tuple[int, int, int]] = []
    if s > 0:
        for r, i in enumerate(drones):
            mine = np.flatnonzero(surfaces.drone == i)
            order = mine[np.argsort(surfaces.dist[mine], kind="stable")][:s]
            found += [(r, rank, int(q)) for rank, q in enumerate(order)]
    for r, rank, q in found:
        world[r, 3 + 2 * k + rank] = surfaces.point_other[q] - pos[r]
        extra[r, rank] = surfaces.dist[q], 1.0
    rot = ref_rotation(state.quat[drones])
    body = world @ rot
    if truth is not None and s > 0 and len(surfaces):
        sensed = np.zeros((p, s, 3))
        for r, rank, q in found:
            sensed[r, rank] = surfaces.point_other[q] - truth.pos[drones][r]
        body[:, 3 + 2 * k :] = sensed @ ref_rotation(truth.quat[drones])
    block = np.zeros((p, neighbours, 7))
    if k > 0:
        block[:, :k, 0:3] = body[:, 3 : 3 + k]
        block[:, :k, 3:6] = body[:, 3 + k : 3 + 2 * k]
        block[:, :k, 6] = 1.0
    surf = np.concatenate([body[:, 3 + 2 * k :], extra], axis=2)
    return np.concatenate(
        [
            rot[:, 2, :],
            body[:, 0],
            state.omega[drones],
            body[:, 1:3].reshape(p, 6),
            block.reshape(p, -1),
            surf.reshape(p, -1),
            action,
        ],
        axis=1,
    )


def random_state(rng: np.random.Generator, n: int) -> DroneState:
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return DroneState(
        pos=3.0 * rng.normal(size=(n, 3)),
        quat=q,
        vel=rng.normal(size=(n, 3)),
        omega=rng.normal(size=(n, 3)),
    )


def random_pairs(rng: np.random.Generator, n: int, count: int) -> PairDistances:
    dist = rng.uniform(0.0, 2.0, count)
    if count > 2:
        dist[2] = dist[0]  # a tie: the earlier pair first
    return PairDistances(
        drone=rng.integers(0, n, count).astype(np.intp),
        other=np.zeros(count, dtype=np.intp),
        dist=dist,
        point_drone=rng.normal(size=(count, 3)),
        point_other=rng.normal(size=(count, 3)),
        direction=rng.normal(size=(count, 3)),
    )


@pytest.mark.parametrize("sensed", [False, True])
def test_observation_rows_are_numpys_bits(sensed: bool) -> None:
    rng = np.random.default_rng(5 if sensed else 4)
    for _ in range(400):
        n = int(rng.integers(1, 9))
        state = random_state(rng, n)
        truth = random_state(rng, n) if sensed else None
        p = int(rng.integers(1, n + 1))
        drones = np.sort(rng.choice(n, p, replace=False)).astype(np.intp)
        pairs = random_pairs(rng, n, int(rng.integers(0, 12)))
        if rng.uniform() < 0.2:  # two drones at the same distance: the lower index first
            state.pos[-1] = 2.0 * state.pos[0] - state.pos[min(1, n - 1)]
        action = rng.uniform(-1.0, 1.0, (p, 4))
        gp, gv = rng.normal(size=(p, 3)), rng.normal(size=(p, 3))
        k, s = int(rng.integers(0, 5)), int(rng.integers(0, 4))
        got = observe(
            state, drones, gp, gv, pairs, action, neighbours=k, nearest_surfaces=s, truth=truth
        )
        want = ref_observe(state, drones, (gp, gv), (pairs, action), (k, s), truth)
        assert got.shape == want.shape == (p, 15 + 7 * k + 5 * s + 4)
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


def test_rotation_is_numpys_bits_for_one_row_and_many() -> None:
    q = np.random.default_rng(1).normal(size=(64, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for m in (1, 2, 5, 64):
        np.testing.assert_array_equal(rotation(q[:m]), ref_rotation(q[:m]))


def test_reward_is_numpys_bits() -> None:
    rng = np.random.default_rng(2)
    weights = np.array([1.0, 0.25, 0.05, 0.02, 1.0, 0.5, 0.3, 10.0, 2.0])
    w_alive, w_pos, w_vel, w_rate, w_clear, margin, w_progress, w_crash, far = weights
    for _ in range(200):
        n = int(rng.integers(1, 8))
        state = random_state(rng, n)
        gp, gv = state.pos + rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
        pairs = random_pairs(rng, n, int(rng.integers(0, 10)))
        crashed = rng.uniform(size=n) < 0.2
        done = rng.uniform(size=n) < 0.2
        last = rng.uniform(0.0, 3.0, n)
        # the reference: as the environment computed it with NumPy
        dist = np.linalg.norm(gp - state.pos, axis=1)
        dvel = np.linalg.norm(gv - state.vel, axis=1)
        rate = np.linalg.norm(state.omega, axis=1)
        clear = np.full(n, np.inf)
        np.minimum.at(clear, pairs.drone, pairs.dist)
        short = np.maximum(0.0, margin - clear)
        shaped = w_alive - w_pos * dist - w_vel * dvel - w_rate * rate
        shaped = np.maximum(0.0, shaped - w_clear * short)
        want = shaped + w_progress * (last - dist)
        failed = crashed | (dist > far)
        want_new = failed & ~done
        want = want - w_crash * want_new
        want[done] = 0.0
        want_done = done | failed
        got, new = step_reward(
            gp,
            gv,
            state.pos,
            state.vel,
            state.omega,
            pairs.drone,
            pairs.dist,
            last,
            crashed,
            done,
            weights,
        )
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
        np.testing.assert_array_equal(new, want_new)
        np.testing.assert_array_equal(done, want_done)  # updated in place
        np.testing.assert_array_equal(last, dist)  # the distances now, in place


def test_formation_goals_are_numpys_bits() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 8))
        state = random_state(rng, n)
        lead = int(rng.integers(0, n))
        offsets = rng.normal(size=(n, 3))
        yaw = float(rng.uniform(-4.0, 4.0))
        target, target_vel = rng.normal(size=3), rng.normal(size=3)
        c, s = np.cos(yaw), np.sin(yaw)
        rot_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        want = state.pos[lead] + offsets @ rot_z.T
        want_vel = np.repeat(state.vel[lead][None], n, axis=0)
        want[lead], want_vel[lead] = target, target_vel
        gp, gv = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
        formation_goals(state.pos, state.vel, lead, yaw, offsets, target, target_vel, gp, gv)
        np.testing.assert_array_equal(gp.view(np.int64), want.view(np.int64))
        np.testing.assert_array_equal(gv, want_vel)


def test_formation_slot_is_the_offset_turned_by_the_leaders_heading() -> None:
    """Hand-made: heading 90 deg turns the slot (1, 0, 0) into (0, 1, 0) about the leader."""
    pos = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    vel = np.array([[0.5, 0.0, 0.0], [9.0, 9.0, 9.0]])
    offsets = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5]])
    gp, gv = np.zeros((2, 3)), np.zeros((2, 3))
    formation_goals(pos, vel, 0, np.pi / 2, offsets, np.array([4.0, 5.0, 6.0]), np.zeros(3), gp, gv)
    np.testing.assert_allclose(gp[1], [1.0, 3.0, 3.5], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(gv[1], [0.5, 0.0, 0.0])
    np.testing.assert_array_equal(gp[0], [4.0, 5.0, 6.0])  # the leader's own goal
