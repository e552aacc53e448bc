"""The fast paths of the control tick against their plain references.

The potential field (one compiled implementation, :mod:`mjswarm.kernels.field`) against
a NumPy reference of the paper's fields written in this file, and its k-d tree path
against all pairs (the same arithmetic on fewer pairs: equal bit for bit); the dense
matrix exponential of the consensus loop; the per-body waypoint interpolation
(``mjswarm.world.motions._along``). The modal consensus differs from the dense
exponential by rounding only.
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


def _slope(s: np.ndarray, gain: float, x0: float, eps: float) -> np.ndarray:
    """Khatib's ``dU/ds`` with the tangent continuation below ``eps``, zero beyond ``x0``."""
    sc = np.maximum(s, eps)
    return np.where(s < x0, -gain * (1.0 / sc - 1.0 / x0) / sc**2, 0.0)


def _unit(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(x, axis=-1)
    return x / np.where(n > 0.0, n, 1.0)[..., None], n


def _sat(x: np.ndarray, cap: float) -> np.ndarray:
    n = np.linalg.norm(x, axis=-1, keepdims=True)
    return x * np.where(n > cap, cap / np.where(n > 0.0, n, 1.0), 1.0)


def _reference_velocity(args: tuple, settings: APFSettings, pairs=None) -> np.ndarray:
    """The desired velocity of the paper's fields, all pairs, written out here in NumPy."""
    pos, vel, goal, goal_vel, o, ov, r = (np.asarray(a, dtype=float) for a in args)
    n, s = len(pos), settings
    v_goal = _sat(np.broadcast_to(goal_vel, (n, 3)) + s.k_att * (goal - pos), s.max_speed)
    if s.field == "off":
        return _sat(v_goal, s.max_speed)
    b = r.reshape(-1) + DRONE_R + s.margin
    o = o.reshape(-1, 3)
    if s.field == "classic":
        away, d = _unit(pos[:, None] - o[None])
        grad = (_slope(d - b, s.k_rep, s.influence, s.epsilon)[..., None] * away).sum(axis=1)
    else:
        axis, speed = _unit(vel[:, None] - ov.reshape(-1, 3)[None])
        c = np.minimum(s.k_v * speed, s.c_max)
        e1, d1 = _unit(pos[:, None] + c[..., None] * axis - o[None])
        e2, d2 = _unit(pos[:, None] - c[..., None] * axis - o[None])
        clearance = 0.5 * (d1 + d2) - np.sqrt(b**2 + c**2)
        du = _slope(clearance, s.k_rep, s.influence, s.epsilon)
        grad = (0.5 * du[..., None] * (e1 + e2)).sum(axis=1)
    i, j = np.triu_indices(n, k=1) if pairs is None else pairs
    away, d = _unit(pos[i] - pos[j])
    term = _slope(d - 2 * DRONE_R - s.margin, s.k_agent, s.agent_influence, s.epsilon)
    agents = np.zeros((n, 3))
    np.add.at(agents, i, term[:, None] * away)
    np.subtract.at(agents, j, term[:, None] * away)
    force = -grad - agents
    force = force + s.tangential * np.stack([-force[:, 1], force[:, 0], np.zeros(n)], axis=1)
    return _sat(v_goal + force, s.max_speed)


def _close(fast: np.ndarray, ref: np.ndarray) -> None:
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(ref))
    np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-9)


def _every_pair(monkeypatch: pytest.MonkeyPatch, fn, *args, **kwargs) -> np.ndarray:
    """``fn`` with every pair evaluated (the k-d tree's thresholds out of reach)."""
    with monkeypatch.context() as mp:
        mp.setattr(avoidance, "_TREE_MIN_AGENT_PAIRS", 10**12)
        mp.setattr(avoidance, "_TREE_MIN_OBSTACLE_PAIRS", 10**12)
        return fn(*args, **kwargs)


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
def test_apf_velocity_equals_the_all_pairs_reference(
    monkeypatch: pytest.MonkeyPatch, field: str, n: int, m: int, side: float
):
    # small swarms take all pairs, large ones the k-d tree's candidates: the pairs left
    # out add exactly zero, so both give the same bits
    for tangential in (0.0, 0.4):
        settings = APFSettings(field=field, tangential=tangential)
        args = _swarm(n + m, n, m, side)
        kw = {"drone_radius": DRONE_R, "settings": settings}
        fast = avoidance.apf_velocity(*args, **kw)
        _close(fast, _reference_velocity(args, settings, None))
        np.testing.assert_array_equal(
            fast, _every_pair(monkeypatch, avoidance.apf_velocity, *args, **kw)
        )
        if field != "off" and n > 1:  # the field is felt: the comparison means something
            off = avoidance.apf_velocity(
                *args, drone_radius=DRONE_R, settings=APFSettings(field="off")
            )
            assert np.abs(fast - off).max() > 1e-3


def test_apf_velocity_far_from_everything_and_with_given_pairs():
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = _swarm(3, 300, 80, 200.0)
    obs_pos = obs_pos + [1000.0, 0.0, 0.0]  # no drone within reach of any obstacle
    args = (pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius)
    for settings in (APFSettings(), APFSettings(field="classic")):
        fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
        _close(fast, _reference_velocity(args, settings, None))
    pairs = apf.all_pairs(300)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=APFSettings(), pairs=pairs)
    _close(fast, _reference_velocity(args, APFSettings(), pairs))


def test_apf_velocity_tree_path_keeps_pairs_at_the_edge_of_reach(monkeypatch: pytest.MonkeyPatch):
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
    kw = {"drone_radius": DRONE_R, "settings": settings}
    fast = avoidance.apf_velocity(*args, **kw)
    _close(fast, _reference_velocity(args, settings, None))
    np.testing.assert_array_equal(
        fast, _every_pair(monkeypatch, avoidance.apf_velocity, *args, **kw)
    )


def test_apf_velocity_non_finite_input_takes_the_dense_path():
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = _swarm(5, 100, 30, 20.0)
    pos[3] = np.nan
    args = (pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=APFSettings())
    with np.errstate(invalid="ignore"):
        ref = _reference_velocity(args, APFSettings(), None)
    assert np.isnan(fast[3]).all()
    _close(fast, ref)  # NaN where the reference has NaN


def test_apf_velocity_shared_goal_and_infinite_focal_cap():
    pos, vel, _, _, obs_pos, obs_vel, obs_radius = _swarm(7, 200, 60, 30.0)
    settings = replace(APFSettings(), c_max=math.inf)
    args = (pos, vel, np.array([5.0, 5.0, 5.0]), np.zeros(3), obs_pos, obs_vel, obs_radius)
    fast = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
    _close(fast, _reference_velocity(args, settings, None))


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


def test_the_field_modes_are_the_kernels():
    from mjswarm.kernels import field

    assert avoidance._MODE == {
        "off": field.OFF,
        "classic": field.CLASSIC,
        "improved": field.IMPROVED,
    }


def test_worlds_stacked_in_one_call_equal_each_world_alone():
    """Drones of several worlds in one call, pairs listed within each world: the same bits
    as each world alone (no pair crosses worlds, each drone's terms add in the same order)."""
    settings = APFSettings(tangential=0.3)
    worlds = [_swarm(seed, n, 0, 6.0) for seed, n in ((1, 6), (2, 9), (3, 6))]
    rng = np.random.default_rng(4)
    alone, offset, pairs, stacked = [], 0, ([], []), []
    for pos, vel, goal, goal_vel, *_ in worlds:
        n = len(pos)
        surf = rng.normal(size=(n, 3))
        args = (pos, vel, goal, goal_vel, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        alone.append(
            avoidance.apf_velocity(
                *args, drone_radius=DRONE_R, settings=settings, surface_gradient=surf
            )
        )
        i, j = apf.all_pairs(n)
        pairs[0].append(i + offset)
        pairs[1].append(j + offset)
        stacked.append((pos, vel, goal, goal_vel, surf))
        offset += n
    pos, vel, goal, goal_vel, surf = (np.concatenate(x) for x in zip(*stacked))
    together = avoidance.apf_velocity(
        pos, vel, goal, goal_vel, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
        drone_radius=DRONE_R, settings=settings, surface_gradient=surf,
        pairs=(np.concatenate(pairs[0]), np.concatenate(pairs[1])),
    )  # fmt: skip
    np.testing.assert_array_equal(together, np.concatenate(alone))
    # and the drones do feel each other: without the pairs, another result
    apart = avoidance.apf_velocity(
        pos, vel, goal, goal_vel, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
        drone_radius=DRONE_R, settings=settings, surface_gradient=surf,
        pairs=(np.zeros(0, dtype=int), np.zeros(0, dtype=int)),
    )  # fmt: skip
    assert np.abs(together - apart).max() > 1e-3
