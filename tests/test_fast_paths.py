"""The fast paths of the control tick against their plain references.

Each optimisation keeps a reference beside it: the potential field's public per-term
functions (:func:`~mjswarm.planning.avoidance.repulsion_velocity`, all pairs), the dense matrix
exponential of the consensus loop, the per-body waypoint interpolation
(``mjswarm.world.motions._along``). Where the fast path does the same arithmetic on fewer
elements the results are compared for exact equality; the modal consensus differs
from the dense exponential by rounding only.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from mjswarm.planning import apf, avoidance, consensus
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.consensus import ConsensusPlanner, default_adjacency
from mjswarm.planning.formation import Formation
from mjswarm.world.motions import MotionSet, WaypointMotion, _along, _cumulative_times

DRONE_R = 0.35


# --------------------------------------------------------------------------- potential field


def _reference_velocity(args: tuple, settings: APFSettings, pairs=None) -> np.ndarray:
    """apf_velocity composed from the public per-term functions (all pairs)."""
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = args
    n = np.asarray(pos).shape[0]
    attraction = np.broadcast_to(goal_vel, (n, 3)) + apf.attraction(pos, goal, settings=settings)
    v_goal = apf.limit_speed(attraction, settings.max_speed)
    rep = avoidance.repulsion_velocity(
        pos,
        vel,
        obs_pos,
        obs_vel,
        obs_radius,
        drone_radius=DRONE_R,
        settings=settings,
        pairs=pairs,
    )
    return apf.limit_speed(v_goal + rep, settings.max_speed)


def _swarm(seed: int, n: int, m: int, side: float):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, side, (n, 3))
    vel = rng.normal(0.0, 2.0, (n, 3))
    obs_pos = rng.uniform(0.0, side, (m, 3))
    obs_vel = rng.normal(0.0, 1.0, (m, 3))
    obs_radius = rng.uniform(0.5, 2.0, m)
    goal = pos + rng.normal(0.0, 5.0, (n, 3))
    goal_vel = rng.normal(0.0, 1.0, (n, 3))
    return pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius


@pytest.mark.parametrize("field", ["improved", "classic", "off"])
@pytest.mark.parametrize(
    ("n", "m", "side"),
    [(1, 4, 5.0), (6, 14, 10.0), (40, 10, 12.0), (150, 40, 25.0), (400, 100, 40.0), (200, 0, 10.0)],
)
def test_apf_velocity_equals_the_all_pairs_reference(field: str, n: int, m: int, side: float):
    # small swarms take the dense batch, large ones the k-d tree candidates: both exact
    for tangential in (0.0, 0.4):
        settings = APFSettings(field=field, tangential=tangential)
        args = _swarm(n + m, n, m, side)
        fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
        ref = _reference_velocity(args, settings, None)
        np.testing.assert_array_equal(fast, ref)


def test_apf_velocity_far_from_everything_and_with_given_pairs():
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = _swarm(3, 300, 80, 200.0)
    obs_pos = obs_pos + [1000.0, 0.0, 0.0]  # no drone within reach of any obstacle
    args = (pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius)
    for settings in (APFSettings(), APFSettings(field="classic")):
        fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
        np.testing.assert_array_equal(fast, _reference_velocity(args, settings, None))
    pairs = apf.all_pairs(300)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=APFSettings(), pairs=pairs)
    np.testing.assert_array_equal(fast, _reference_velocity(args, APFSettings(), pairs))


def test_apf_velocity_tree_path_keeps_pairs_at_the_edge_of_reach():
    # drones and obstacles at exactly the distances where the fields end, and closer
    settings = APFSettings()
    n = 120
    k = np.arange(n)
    edge = 2.0 * DRONE_R + settings.margin + settings.agent_influence
    pos = np.stack([k * edge * np.where(k % 2, 1.0, 0.999), np.zeros(n), np.full(n, 5.0)], axis=1)
    obs_pos = pos[::10] + [0.0, 1.5 + DRONE_R + settings.margin + settings.influence, 0.0]
    m = obs_pos.shape[0]
    args = (
        pos,
        np.zeros((n, 3)),
        pos,
        np.zeros((n, 3)),
        obs_pos,
        np.zeros((m, 3)),
        np.full(m, 1.5),
    )
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
    np.testing.assert_array_equal(fast, _reference_velocity(args, settings, None))


def test_apf_velocity_non_finite_input_takes_the_dense_path():
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = _swarm(5, 100, 30, 20.0)
    pos[3] = np.nan
    args = (pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=APFSettings())
    ref = _reference_velocity(args, APFSettings(), None)
    np.testing.assert_array_equal(fast, ref)  # NaN where the reference has NaN


def test_apf_velocity_shared_goal_and_infinite_focal_cap():
    pos, vel, _, _, obs_pos, obs_vel, obs_radius = _swarm(7, 200, 60, 30.0)
    settings = replace(APFSettings(), c_max=math.inf)
    args = (pos, vel, np.array([5.0, 5.0, 5.0]), np.zeros(3), obs_pos, obs_vel, obs_radius)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
    np.testing.assert_array_equal(fast, _reference_velocity(args, settings, None))


# --------------------------------------------------------------------------- consensus


def _line_formation(n: int) -> Formation:
    k = np.arange(n)
    off = np.stack([-3.0 * k, 2.0 * np.sin(k), np.zeros(n)], axis=1)
    return Formation(off, 0, drone_radius=DRONE_R)


def _run_planner(planner: ConsensusPlanner, steps: int, seed: int = 0) -> list[np.ndarray]:
    form = planner.formation
    rng = np.random.default_rng(seed)
    start = form.offsets + rng.uniform(-2.0, 2.0, form.offsets.shape)
    vel = rng.uniform(-1.0, 1.0, form.offsets.shape)
    start[form.leader] = 0.0
    planner.reset(start, vel, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.2)
    out = [planner.errors]
    for k in range(steps):
        t = (k + 1) * 0.01
        out.extend(
            planner.step(
                np.array([t, 0.5 * t, 0.0]),
                np.array([1.0, 0.5, 0.0]),
                leader_acc=np.zeros(3),
                leader_jerk=np.zeros(3),
                leader_yaw=0.2 + 0.1 * t,
                leader_yaw_rate=0.1,
                dt=0.01,
            )
        )
        out.append(planner.jerk)
    out.append(planner.errors)
    return out


def _dense(monkeypatch: pytest.MonkeyPatch, *args, **kwargs) -> ConsensusPlanner:
    with monkeypatch.context() as mp:
        mp.setattr(consensus, "_MODAL_MIN_FOLLOWERS", 10**9)
        planner = ConsensusPlanner(*args, **kwargs)
    assert planner._modes is None
    return planner


def _symmetric_adjacency(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    extra = rng.uniform(size=(n, n)) < 0.1
    adj = default_adjacency(n) + 0.5 * (extra | extra.T)
    np.fill_diagonal(adj, 0.0)
    return adj


@pytest.mark.parametrize("graph", ["default", "symmetric"])
def test_modal_consensus_equals_the_dense_exponential(monkeypatch, graph):
    n = 40
    form = _line_formation(n)
    adj = None if graph == "default" else _symmetric_adjacency(n, 1)
    modal = ConsensusPlanner(form, adjacency=adj)
    assert modal._modes is not None
    # the default chain uses the cosine transform, any other symmetric graph eigh
    assert (modal._modes.v is None) == (graph == "default")
    dense = _dense(monkeypatch, form, adjacency=adj)
    for a, b in zip(_run_planner(modal, 300), _run_planner(dense, 300), strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-10)


def test_directed_graphs_keep_the_dense_exponential():
    n = 30
    adj = default_adjacency(n)
    adj[5, 6] = 0.0  # one link one way only
    planner = ConsensusPlanner(_line_formation(n), adjacency=adj)
    assert planner._modes is None


def test_modal_consensus_converges_for_a_large_swarm():
    n = 400
    planner = ConsensusPlanner(_line_formation(n))
    out = _run_planner(planner, 1000)
    first, last = out[0], out[-1]
    assert np.abs(first).max() > 1.0
    assert np.abs(last).max() < 0.05  # 10 s later
    assert np.all(np.isfinite(np.array(out[1:-1])))


def test_batched_exponential_matches_scipy():
    rng = np.random.default_rng(0)
    for scale in (1e-3, 0.3, 3.0):
        a = rng.normal(size=(20, 4, 4)) * scale
        ref = np.array([scipy.linalg.expm(x) for x in a])
        np.testing.assert_allclose(consensus._expm_batch(a), ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(
        consensus._expm_batch(np.zeros((3, 2, 2))), np.tile(np.eye(2), (3, 1, 1))
    )


# --------------------------------------------------------------------------- world scripts


def test_waypoint_batch_equals_the_per_body_interpolation():
    rng = np.random.default_rng(0)
    motions, starts = [], []
    for j in range(30):
        k = int(rng.integers(2, 6))
        pts = rng.uniform(-10.0, 10.0, (k, 3))
        if j % 7 == 0:
            pts[min(2, k - 1)] = pts[1]  # a zero-length segment
        motions.append(
            WaypointMotion(points=pts, speed=float(rng.uniform(0.3, 2.0)), loop=j % 2 == 1)
        )
        starts.append(pts[0])
    motions.append(WaypointMotion(points=np.zeros((2, 3)), speed=1.0, loop=True))
    starts.append(np.zeros(3))
    world = MotionSet(np.array(starts), motions)
    for t in np.concatenate([[0.0, 1e-12], rng.uniform(0.0, 200.0, 300)]):
        pos, vel = world.at(float(t))
        for j, mo in enumerate(motions):
            p, v = _along(mo.points, _cumulative_times(mo.points, mo.speed), float(t), mo.loop)
            np.testing.assert_array_equal(pos[j], p)
            np.testing.assert_array_equal(vel[j], v)


def test_world_state_is_evaluated_once_per_instant(tiny_yaml):
    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation

    _scene = load_scene(tiny_yaml)

    model, mission, _ = _scene.model, _scene.mission, _scene.xml
    sim = Simulation(model, mission)
    first = sim.world_state()
    assert sim.world_state() is first
    assert not first.obstacle_pos.flags.writeable
    sim.step()
    second = sim.world_state()
    assert second is not first and second.time > first.time
    sim.reset()
    again = sim.world_state()
    assert again is not first and again.time == first.time
    np.testing.assert_array_equal(again.obstacle_pos, first.obstacle_pos)


# --------------------------------------------------------------------------- benchmark scene


def test_benchmark_scene_builds_and_flies(repo_root: Path):
    sys.path.insert(0, str(repo_root / "scripts"))
    try:
        import bench
    finally:
        sys.path.remove(str(repo_root / "scripts"))
    from mjswarm.sim.simulation import Simulation

    model, mission, _ = bench.build(30)
    assert mission.drones.n == 30 and len(mission.obstacles) == 7
    offsets = np.asarray(mission.formation.offsets)
    assert np.all(offsets[1:, 0] <= 0.0)  # the leader at the front
    sim = Simulation(model, mission)
    sim.run(0.2)
    assert sim.tick_count == 20 and np.all(np.isfinite(sim.data.qpos))
