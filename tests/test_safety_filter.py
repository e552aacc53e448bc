"""The safety filter: the exact projection, the barrier's guarantee, closed-loop flights."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import minimize

import mjswarm
from mjswarm.control.filter import apply_constraints, project_acceleration
from mjswarm.control.mpc import MPCController
from mjswarm.errors import ConfigError
from mjswarm.planning.safety import SafetyFilter, SafetySettings, barrier_rows
from mjswarm.scene.mission import mission_from_dict
from mjswarm.state import AccelerationConstraints, DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe
from mjswarm.world.geometry import PairDistances, Proximity


# ------------------------------------------------------------------ projection
def _scipy_projection(a0, normals, bounds, radius):
    """The reference answer: SLSQP from a few starts, the best feasible one (or None)."""
    rows = [k for k in range(bounds.shape[0]) if np.isfinite(bounds[k])]
    cons: list[dict] = [
        {"type": "ineq", "fun": lambda x, k=k: normals[k] @ x - bounds[k], "jac": lambda x, k=k: normals[k]}  # noqa: E501
        for k in rows
    ]  # fmt: skip
    cons.append({"type": "ineq", "fun": lambda x: radius**2 - x @ x, "jac": lambda x: -2 * x})
    best = None
    for x0 in (a0, np.zeros(3), -a0):
        res = minimize(
            lambda x: float((x - a0) @ (x - a0)),
            x0,
            jac=lambda x: 2 * (x - a0),
            constraints=cons,
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 500},
        )
        if all(c["fun"](res.x) >= -1e-8 for c in cons) and (best is None or res.fun < best.fun):
            best = res
    return None if best is None else best.x


def test_projection_matches_scipy_on_random_problems() -> None:
    rng = np.random.default_rng(7)
    n, k = 120, 5
    a0 = rng.normal(size=(n, 3)) * 3.0
    normals = rng.normal(size=(n, k, 3)) * rng.uniform(0.5, 2.0, size=(n, k, 1))
    bounds = rng.normal(size=(n, k)) * 1.5
    bounds[rng.random((n, k)) < 0.2] = -np.inf  # unused rows
    normals[~np.isfinite(bounds)] = 0.0
    radius = rng.uniform(2.0, 6.0, n)
    out, feasible = project_acceleration(a0, normals, bounds, radius)
    solved = 0
    for i in range(n):
        ref = _scipy_projection(a0[i], normals[i], bounds[i], radius[i])
        if ref is None:
            continue
        solved += 1
        assert feasible[i], i
        np.testing.assert_allclose(out[i], ref, atol=2e-6, err_msg=f"problem {i}")
    assert solved > n // 3  # the draw has plenty of feasible problems with active rows
    # the active ones: most moved the command, and some with the ball active
    moved = np.linalg.norm(out - a0, axis=1) > 1e-6
    on_ball = np.abs(np.linalg.norm(out, axis=1) - radius) < 1e-9
    assert moved[feasible].mean() > 0.5 and (on_ball & feasible).sum() >= 5


def test_projection_by_hand() -> None:
    # a_y <= 1 (n = (0, -1, 0), b = -1) and a_x >= 2, from a0 = (0, 3, 0): (2, 1, 0)
    normals = np.array([[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]])
    bounds = np.array([[-1.0, 2.0]])
    out, ok = project_acceleration(np.array([[0.0, 3.0, 0.0]]), normals, bounds, np.inf)
    np.testing.assert_allclose(out, [[2.0, 1.0, 0.0]], atol=1e-12)
    assert ok.all()
    # within |a| <= 2: the point of the circle a_x = 2 ... only (2, 0, 0) meets a_x >= 2
    out, ok = project_acceleration(np.array([[0.0, 3.0, 0.0]]), normals, bounds, 2.0)
    np.testing.assert_allclose(out, [[2.0, 0.0, 0.0]], atol=1e-6)
    # a_x >= 3 with |a| <= 2 cannot be: infeasible, the ball is given up
    out, ok = project_acceleration(np.array([[0.0, 0.0, 0.0]]), normals[:, 1:] * 1, [[3.0]], 2.0)
    assert not ok[0]
    np.testing.assert_allclose(out, [[3.0, 0.0, 0.0]], atol=1e-12)


def test_planes_with_no_common_point_get_the_least_squares_compromise() -> None:
    # squeezed: a_x >= 1 and a_x <= -1 (two neighbours closing in from both sides)
    normals = np.array([[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    out, ok = project_acceleration(np.array([[0.5, 2.0, 0.0]]), normals, [[1.0, 1.0, -5.0]], 3.0)
    assert not ok[0]
    np.testing.assert_allclose(out, [[0.0, 2.0, 0.0]], atol=1e-9)  # halfway; y untouched
    # three planes: a_x >= 1, a_y >= 1, a_x + a_y <= 0 (normal (-1, -1)/sqrt 2, bound 0):
    # sum of squared distances (1 - x)^2 + (1 - y)^2 + (x + y)^2 / 2, least where
    # -2 (1 - x) + (x + y) = 0 and likewise for y: x = y = 1/2
    s = 1.0 / np.sqrt(2.0)
    normals = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-s, -s, 0.0]]])
    out, ok = project_acceleration(np.zeros((1, 3)), normals, [[1.0, 1.0, 0.0]], np.inf)
    assert not ok[0]
    np.testing.assert_allclose(out, [[0.5, 0.5, 0.0]], atol=1e-6)


def test_apply_constraints_keeps_commands_that_meet_them() -> None:
    acc = np.array([[9.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    cons = AccelerationConstraints(
        normals=np.array([[[1.0, 0.0, 0.0]], [[0.0, -1.0, 0.0]]]),
        bounds=np.array([[-1.0], [-1.0]]),  # drone 0: a_x >= -1 (met); drone 1: a_y <= 1
        limit=np.array([3.0, 3.0]),
    )
    out = apply_constraints(acc, cons)
    np.testing.assert_array_equal(out[0], acc[0])  # met: unchanged, even beyond the limit
    np.testing.assert_allclose(out[1], [0.0, 1.0, 0.0])
    assert apply_constraints(acc, None) is acc
    # many rows: solved a few at a time, then checked against all of them
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(40, 14, 3))
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    bounds = rng.uniform(-3.0, -0.2, size=(40, 14))
    a0 = rng.normal(size=(40, 3)) * 3.0
    cons = AccelerationConstraints(normals, bounds, np.full(40, 3.0))
    out = apply_constraints(a0, cons, max_rows=4)
    full = apply_constraints(a0, cons, max_rows=14)
    slack = np.einsum("nkj,nj->nk", normals, out) - bounds
    assert slack.min() > -1e-8
    np.testing.assert_allclose(out, full, atol=1e-8)
    radius = np.maximum(3.0, np.linalg.norm(a0, axis=1))
    direct, feasible = project_acceleration(a0, normals, bounds, radius)
    assert feasible.all()  # a = 0 meets every row here
    np.testing.assert_allclose(out, direct, atol=1e-8)
    # one far plane: the single-row shortcut is exact too, and leaves the rest alone
    one = AccelerationConstraints(normals[:, :1], bounds[:, :1] + 2.0, np.full(40, 3.0))
    direct, _ = project_acceleration(a0, normals[:, :1], bounds[:, :1] + 2.0, radius)
    np.testing.assert_allclose(apply_constraints(a0, one), direct, atol=1e-12)


# --------------------------------------------------------------------- barrier
def test_barrier_bound_by_hand() -> None:
    # d = 1.3, D = 0.3, A = 3, d' = -1, tau = 0, gain 2: r = sqrt(6), h = r - 1,
    # beta = (-2 h r + 3) / r
    r = np.sqrt(6.0)
    got = barrier_rows(
        np.array([1.3]), np.array([-1.0]), margin=0.3, braking=3.0, gain=2.0, lead=0.0
    )
    np.testing.assert_allclose(got, [(-2.0 * (r - 1.0) * r + 3.0) / r])
    # on the boundary h = 0 (closing at sqrt(2 A (d - D))): brake at exactly A
    d = 0.3 + 2.0**2 / (2 * 3.0)
    got = barrier_rows(np.array([d]), np.array([-2.0]), margin=0.3, braking=3.0, gain=5.0, lead=0.0)
    np.testing.assert_allclose(got, [3.0])
    # with a look-ahead, at the gap itself: turn the closing speed round within tau
    got = barrier_rows(
        np.array([0.5]), np.array([-1.0]), margin=0.2, braking=4.0, gain=2.0, lead=0.3
    )
    np.testing.assert_allclose(got, [1.0 / 0.3])  # d' + tau beta = 0
    # separating and far: no demand (a negative bound)
    got = barrier_rows(
        np.array([3.0]), np.array([1.0]), margin=0.3, braking=3.0, gain=2.0, lead=0.3
    )
    assert got[0] < -3.0


def _proximity(n: int, m: int, rows: list[tuple[int, int, float, np.ndarray]]) -> Proximity:
    drone = np.array([r[0] for r in rows], dtype=np.intp)
    other = np.array([r[1] for r in rows], dtype=np.intp)
    dist = np.array([r[2] for r in rows], dtype=np.float64)
    direction = np.array([r[3] for r in rows], dtype=np.float64).reshape(-1, 3)
    pts = np.zeros((len(rows), 3))
    return Proximity(0.0, 10.0, n, m, PairDistances(drone, other, dist, pts, pts, direction))


def _world(prox: Proximity, obstacle_vel: np.ndarray) -> WorldState:
    m = obstacle_vel.shape[0]
    return WorldState(
        time=0.0,
        obstacle_pos=np.zeros((m, 3)),
        obstacle_vel=obstacle_vel,
        obstacle_radius=np.ones(m),
        target_pos=np.full(3, np.nan),
        target_vel=np.zeros(3),
        proximity=prox,
    )


def _state(pos: np.ndarray, vel: np.ndarray) -> DroneState:
    n = pos.shape[0]
    return DroneState(
        pos=pos, quat=np.tile([1.0, 0, 0, 0], (n, 1)), vel=vel, omega=np.zeros((n, 3))
    )


def test_rows_are_decentralised_and_pairs_share_the_bound() -> None:
    s = SafetySettings(enabled=True, sensing_range=3.0, lead=0.0)
    f = SafetyFilter(s, 3)
    ex = np.array([1.0, 0.0, 0.0])
    prox = _proximity(
        3,
        1,
        [
            (0, 1, 1.0, ex),  # drones 0 and 1, 1 m apart, closing at 2 m/s
            (0, 3, 2.0, -ex),  # drone 0 and obstacle 0
            (1, 2, 3.5, ex),  # drones 1 and 2: beyond the sensing range
            (2, 4, 1.0, np.array([0.0, 0.0, -1.0])),  # drone 2 and the floor
        ],
    )
    vel = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    cons = f.constraints(_state(np.zeros((3, 3)), vel), _world(prox, np.array([[0.5, 0, 0]])))
    used = np.isfinite(cons.bounds)
    assert used.sum(axis=1).tolist() == [2, 1, 1]
    pair = barrier_rows(
        np.array([1.0]), np.array([-2.0]), margin=0.3, braking=6.0, gain=2.0, lead=0.0
    )
    rows0 = {tuple(nrm): b for nrm, b in zip(cons.normals[0][used[0]], cons.bounds[0][used[0]])}
    np.testing.assert_allclose(rows0[(-1.0, 0.0, 0.0)], 0.5 * pair[0])
    np.testing.assert_allclose(cons.normals[1][used[1]], [ex])  # the other end: +n
    np.testing.assert_allclose(cons.bounds[1][used[1]], 0.5 * pair)
    # the obstacle is behind drone 0 (at -x) and follows it at 0.5 m/s while the drone flies
    # on at 1 m/s: d' = n . (v_o - v) = -(0.5 - 1) = +0.5 (separating)
    obst = barrier_rows(
        np.array([2.0]), np.array([0.5]), margin=0.3, braking=3.0, gain=2.0, lead=0.0
    )
    np.testing.assert_allclose(rows0[(1.0, 0.0, 0.0)], obst[0])
    np.testing.assert_allclose(cons.normals[2][used[2]], [[0.0, 0.0, 1.0]])  # the floor: push up


def test_stacked_drones_are_kept_apart_by_their_collision_radius() -> None:
    # flat rotor disks (radius 0.35 m, 2 cm thick): one hovers, the other comes straight
    # down onto it at 2 m/s. Their exact distance is the vertical gap less 4 cm, so the
    # shapes alone let them stack 0.34 m apart, centre to centre (less than two collision
    # radii: the verdict's "drones too close"); with the radius the centres keep
    # 2 r + margin.
    r, half, dt = 0.35, 0.02, 0.004
    s = SafetySettings(enabled=True, lead=0.3, sensing_range=6.0)
    least = {}
    for radius in (None, r):
        filt = SafetyFilter(s, 2, radius)
        pos = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 8.0]])
        vel = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -2.0]])
        low = np.inf
        for _ in range(int(6.0 / dt)):
            gap = pos[1, 2] - pos[0, 2]
            low = min(low, gap)
            up = np.array([0.0, 0.0, 1.0])
            prox = _proximity(2, 0, [(0, 1, gap - 2 * half, up)])
            acc = 1.5 * (np.array([[0.0, 0, 5.0], [0.0, 0, 5.0]]) - pos) - 2.0 * vel
            acc = apply_constraints(
                acc, filt.constraints(_state(pos, vel), _world(prox, np.zeros((0, 3))))
            )
            pos = pos + vel * dt + 0.5 * acc * dt * dt
            vel = vel + acc * dt
        least[radius] = low
    assert least[None] < 2 * r  # the shapes alone: stacked too close
    assert least[r] >= 2 * r + s.drone_margin - SAMPLING_TOLERANCE, least


# ------------------------------------------------- the guarantee, double integrators
DRONE_R = 0.35


def _fly(
    settings: SafetySettings | None,
    pos: np.ndarray,
    goal: np.ndarray,
    *,
    pairs: np.ndarray,
    spheres: np.ndarray,
    floor: bool,
    t_end: float,
    dt: float = 0.004,
    flip_at: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Point drones (spheres of radius DRONE_R) under ``a = PD(goal)``, filtered or not.

    Many encounters fly at once (the filter is batched over drones): ``pairs``
    ``(P, 2)`` are the drone pairs that see each other; ``spheres`` ``(M, 8)`` rows
    ``[owner, cx, cy, cz, radius, vx, vy, vz]`` the moving spheres, each seen by its
    owner only; with ``floor`` every drone sees the ground ``z = 0``. Exact
    double-integrator steps of ``dt``; the command is held over each. With ``flip_at``
    every sphere reverses its velocity at that time (a reflection off its box).

    Returns:
        the smallest surface distance over the flight of each pair ``(P,)`` and of
        each drone to its spheres and the floor ``(N,)``.
    """
    n, m = pos.shape[0], spheres.shape[0]
    pos, vel = pos.copy(), np.zeros_like(pos)
    owner = spheres[:, 0].astype(np.intp)
    centres, radii, svel = spheres[:, 1:4].copy(), spheres[:, 4], spheres[:, 5:8].copy()
    filt = SafetyFilter(settings, n, DRONE_R) if settings is not None else None
    pair_min, surf_min = np.full(len(pairs), np.inf), np.full(n, np.inf)
    i, j = pairs[:, 0], pairs[:, 1]
    down = np.tile([0.0, 0.0, -1.0], (n, 1))
    for step in range(int(round(t_end / dt))):
        if flip_at is not None and step == int(round(flip_at / dt)):
            svel = -svel
        g = pos[j] - pos[i]
        gap = np.linalg.norm(g, axis=1)
        d_pair = gap - 2 * DRONE_R
        h = centres - pos[owner]
        hn = np.linalg.norm(h, axis=1)
        d_sphere = hn - radii - DRONE_R
        pair_min = np.minimum(pair_min, d_pair)
        np.minimum.at(surf_min, owner, d_sphere)
        if floor:
            surf_min = np.minimum(surf_min, pos[:, 2] - DRONE_R)
        acc = 1.5 * (goal - pos) - 2.0 * vel
        size = np.linalg.norm(acc, axis=1, keepdims=True)
        acc = acc * np.minimum(1.0, 4.0 / np.maximum(size, 1e-12))
        if filt is not None:
            idx = np.arange(n)
            fl = [idx] if floor else []
            prox = Proximity(
                0.0,
                10.0,
                n,
                m,
                PairDistances(
                    drone=np.concatenate([i, owner, *fl]),
                    other=np.concatenate([j, n + np.arange(m), *[np.full(n, n + m)] * floor]),
                    dist=np.concatenate([d_pair, d_sphere, *[pos[:, 2] - DRONE_R] * floor]),
                    point_drone=np.zeros((len(i) + m + n * floor, 3)),
                    point_other=np.zeros((len(i) + m + n * floor, 3)),
                    direction=np.concatenate([g / gap[:, None], h / hn[:, None], *[down] * floor]),
                ),
            )
            acc = apply_constraints(acc, filt.constraints(_state(pos, vel), _world(prox, svel)))
        pos = pos + vel * dt + 0.5 * acc * dt * dt
        vel = vel + acc * dt
        centres = centres + svel * dt
    return pair_min, surf_min


#: the guarantee is for continuous time; commands held over dt = 4 ms lose about this much
SAMPLING_TOLERANCE = 2e-3


@pytest.mark.parametrize("lead", [0.0, 0.3])
def test_two_drones_head_on_never_come_closer_than_the_margin(lead: float) -> None:
    rng = np.random.default_rng(1 if lead else 2)
    e = 16  # encounters, flown at once, 20 m apart
    base = np.column_stack([20.0 * np.arange(e), np.zeros(e), np.full(e, 5.0)])
    other = base + np.column_stack(
        [rng.uniform(-0.3, 0.3, e), rng.uniform(5.0, 9.0, e), rng.uniform(-0.3, 0.3, e)]
    )
    pos = np.concatenate([base, other])
    goal = np.concatenate([other, base])  # swap places straight through each other
    pairs = np.column_stack([np.arange(e), e + np.arange(e)])
    none = np.zeros((0, 8))
    for _ in range(1):
        s = SafetySettings(
            enabled=True,
            drone_margin=float(rng.uniform(0.1, 0.5)),
            max_acc=float(rng.uniform(2.0, 5.0)),
            gain=float(rng.uniform(0.5, 5.0)),
            lead=lead,
            sensing_range=12.0,
        )
        free, _ = _fly(None, pos, goal, pairs=pairs, spheres=none, floor=False, t_end=6.0)
        assert (free < 0.0).all()  # without the filter every pair collides
        safe, _ = _fly(s, pos, goal, pairs=pairs, spheres=none, floor=False, t_end=6.0)
        assert safe.min() >= s.drone_margin - SAMPLING_TOLERANCE, (safe.min(), s)


@pytest.mark.parametrize("lead", [0.0, 0.3])
def test_drone_and_moving_obstacle_never_come_closer_than_the_margin(lead: float) -> None:
    rng = np.random.default_rng(11 if lead else 12)
    e = 16
    start = np.column_stack([20.0 * np.arange(e), np.zeros(e), np.full(e, 5.0)])
    radius = rng.uniform(0.3, 1.5, e)
    centre = start + np.column_stack(
        [rng.uniform(-0.2, 0.2, e), rng.uniform(5.0, 8.0, e), rng.uniform(-0.2, 0.2, e)]
    )
    speed = np.column_stack([np.zeros(e), -rng.uniform(0.0, 1.5, e), np.zeros(e)])  # at it
    goal = start + np.column_stack([np.zeros(e), 2 * (centre[:, 1] - start[:, 1]), np.zeros(e)])
    spheres = np.column_stack([np.arange(e), centre, radius, speed])
    no_pairs = np.zeros((0, 2), dtype=np.intp)
    for _ in range(1):
        s = SafetySettings(
            enabled=True,
            margin=float(rng.uniform(0.1, 0.5)),
            max_acc=float(rng.uniform(2.0, 5.0)),
            gain=float(rng.uniform(0.5, 5.0)),
            lead=lead,
            sensing_range=12.0,
        )
        _, free = _fly(None, start, goal, pairs=no_pairs, spheres=spheres, floor=False, t_end=6.0)
        assert (free < 0.0).all()
        _, safe = _fly(s, start, goal, pairs=no_pairs, spheres=spheres, floor=False, t_end=6.0)
        assert safe.min() >= s.margin - SAMPLING_TOLERANCE, (safe.min(), s)


def test_a_sphere_that_reflects_towards_a_drone_keeps_the_margin() -> None:
    """The drone follows a sphere that moves away; the sphere reflects and comes back.

    Taking the sphere's velocity as kept, the drone closes up behind it (closing speed
    near zero) and the reflection leaves it inside its stopping distance: the margin is
    broken. With ``any_heading`` (the default) it never is.
    """
    rng = np.random.default_rng(21)
    e = 16
    start = np.column_stack([20.0 * np.arange(e), np.zeros(e), np.full(e, 5.0)])
    radius = rng.uniform(0.5, 1.5, e)
    centre = start + np.column_stack([np.zeros(e), rng.uniform(3.0, 4.0, e), np.zeros(e)])
    speed = np.column_stack([np.zeros(e), rng.uniform(0.8, 1.5, e), np.zeros(e)])  # away
    goal = start + np.column_stack([np.zeros(e), np.full(e, 30.0), np.zeros(e)])
    spheres = np.column_stack([np.arange(e), centre, radius, speed])
    no_pairs = np.zeros((0, 2), dtype=np.intp)
    kw = dict(pairs=no_pairs, spheres=spheres, floor=False, t_end=10.0, flip_at=6.0)
    for lead in (0.0, 0.3):
        s = SafetySettings(enabled=True, lead=lead, sensing_range=12.0)
        _, kept = _fly(dataclasses.replace(s, any_heading=False), start, goal, **kw)
        assert (kept < s.margin - 0.05).any(), kept.min()  # the old barrier is broken
        _, safe = _fly(s, start, goal, **kw)
        assert safe.min() >= s.margin - SAMPLING_TOLERANCE, (safe.min(), lead)


def test_the_floor_is_an_obstacle_too() -> None:
    rng = np.random.default_rng(5)
    e = 8
    start = np.column_stack([20.0 * np.arange(e), np.zeros(e), rng.uniform(2.0, 5.0, e)])
    goal = start + np.column_stack([rng.uniform(-3, 3, e), np.full(e, 2.0), -start[:, 2] - 2.0])
    s = SafetySettings(enabled=True, margin=0.25, max_acc=2.5, gain=3.0, lead=0.3)
    none, no_pairs = np.zeros((0, 8)), np.zeros((0, 2), dtype=np.intp)
    _, free = _fly(None, start, goal, pairs=no_pairs, spheres=none, floor=True, t_end=4.0)
    assert (free < 0.0).all()  # a dive into the ground
    _, safe = _fly(s, start, goal, pairs=no_pairs, spheres=none, floor=True, t_end=4.0)
    assert safe.min() >= s.margin - SAMPLING_TOLERANCE


# ------------------------------------------------------------- settings, mission
def test_settings_are_checked() -> None:
    for bad in (
        {"margin": -0.1},
        {"max_acc": 0.0},
        {"gain": float("nan")},
        {"lead": -1.0},
        {"sensing_range": 0.2},
        {"enabled": "yes"},
    ):
        with pytest.raises(ConfigError):
            SafetySettings(**bad)  # type: ignore[arg-type]
    assert SafetySettings().active("guided") and not SafetySettings().active("paper")
    assert SafetySettings(enabled=True).active("paper")
    assert not SafetySettings(enabled=False).active("guided")


def _wall_mission(enabled: bool | None, **extra: object) -> dict:
    m: dict = {
        "name": "wall",
        "timing": {"duration": 6.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 30, 20]},
        "planner": {"type": "none"},
        "apf": {"max_speed": 3.0},
        "drones": {"start": [[0.0, 0.0, 3.0]]},
        "leader": {"path": "target", "speed": 2.5},
        "target": {"pos": [0.0, 20.0, 3.0]},
        "obstacles": [{"shape": "box", "half_size": [5.0, 0.3, 5.0], "pos": [0.0, 8.0, 3.0]}],
    }
    if enabled is not None:
        m["safety"] = {"enabled": enabled}
    m.update(extra)
    return m


def test_mission_section_is_checked_and_defaults_to_the_planner() -> None:
    m = mission_from_dict(_wall_mission(None))
    assert m.safety == SafetySettings() and not m.safety.active(m.planner)
    for bad, word in (
        ({"margn": 0.2}, "margn"),
        ({"margin": float("nan")}, "margin"),
        ({"max_acc": -1}, "max_acc"),
    ):
        with pytest.raises(ConfigError, match=rf"safety\.{word}"):
            mission_from_dict(_wall_mission(None, safety=bad))


def test_the_query_reaches_the_filter_s_range_and_both_drones_spheres() -> None:
    # the filter bounds a drone pair whose collision spheres are within its sensing range,
    # and those may be up to both radii nearer than the shapes the query measures; the
    # guided planner's field leaves the obstacles by default and asks for no range of
    # its own (the paper field's reach where it acts on them)
    def flight(planner: dict, safety: dict | None = None) -> mjswarm.Simulation:
        m = _wall_mission(None, planner=planner, safety=safety or {})
        m["drones"] = {"start": [[0.0, 0.0, 3.0], [3.0, 0.0, 3.0]]}
        m["formation"] = {"offsets": [[0, 0, 0], [3.0, 0, 0]]}
        sim = mjswarm.Simulation(mjswarm.build_scene(mission_from_dict(m)))
        assert sim.safety is not None
        return sim

    sim = flight({"type": "guided"})
    spheres = 2.0 * sim.airframes[0].collision_radius
    assert spheres > 0.0 and sim.planner.sensing_range == 0.0
    assert sim.geometry.range == pytest.approx(SafetySettings().sensing_range + spheres)
    sim = flight({"type": "guided"}, {"sensing_range": 7.0})
    assert sim.geometry.range == pytest.approx(7.0 + spheres)
    sim = flight({"type": "guided", "guided": {"obstacle_field": True}})
    reach = sim.planner.sensing_range
    assert reach > SafetySettings().sensing_range + spheres and sim.geometry.range == reach


# ------------------------------------------------------------- closed loop
def _closed_loop(mission: dict) -> tuple[float, bool]:
    scene = mjswarm.build_scene(mission_from_dict(mission))
    sim = mjswarm.Simulation(scene)
    m = len(scene.mission.obstacles)
    smallest, touched = np.inf, False
    for _ in range(int(round(scene.mission.timing.duration / sim.dt_control))):
        sim.step()
        prox = sim.world_state().proximity
        surf = prox.surfaces
        d = np.concatenate([surf.dist[surf.other < m], prox.drones.dist, [np.inf]])
        smallest = min(smallest, float(d.min()))
        touched |= bool(sim.crash.touch_obstacle.any() or sim.crash.touch_drone.any())
    return smallest, touched


def _head_on(safety: bool) -> dict:
    m = _wall_mission(safety)
    del m["obstacles"]
    m["drones"] = {"start": [[0.0, 0.0, 3.0], [0.1, 16.0, 3.0]]}
    m["formation"] = {"offsets": [[0, 0, 0], [0.1, -8.0, 0]]}  # its slot is behind the leader
    m["target"] = {"pos": [0.0, 16.0, 3.0]}
    return m


def _moving_sphere(safety: bool) -> dict:
    m = _wall_mission(safety)
    m["leader"] = {"path": "target", "speed": 1.0}
    sphere = {
        "radius": 1.0,
        "pos": [0.0, 10.0, 3.0],
        "motion": {"type": "linear", "velocity": [0, -1.5, 0]},
    }
    m["obstacles"] = [sphere]
    return m


def _reflecting_sphere(safety: bool, any_heading: bool = True) -> dict:
    """A sphere ahead of the drone moves away from it, reflects off its box at y = 9 m and
    comes back at the drone (which flies at 1.5 m/s to a target behind the sphere)."""
    m = _wall_mission(safety)
    m["timing"]["duration"] = 10.0
    m["leader"] = {"path": "target", "speed": 1.5}
    box = {"lower": [-5, -5, 0], "upper": [5, 9, 10]}
    m["obstacles"] = [
        {"radius": 1.0, "pos": [0.0, 4.0, 3.0],
         "motion": {"type": "linear", "velocity": [0, 1.0, 0], **box}}
    ]  # fmt: skip
    if safety:
        m["safety"] = {"enabled": True, "any_heading": any_heading}
    return m


#: measured smallest distances with the filter (margin 0.3 m): wall 0.302, head-on 0.632,
#: sphere 0.302, reflecting sphere 0.374 (at the ticks' ends; between them a drone may come
#: a few mm closer)
CLOSED_LOOP_TOLERANCE = 0.01


@pytest.mark.parametrize("build", [_wall_mission, _head_on, _moving_sphere, _reflecting_sphere])
def test_closed_loop_the_filter_prevents_the_contact(build) -> None:
    without, touched = _closed_loop(build(False))
    assert touched and without < 0.01  # planner none flies straight into it
    with_filter, touched = _closed_loop(build(True))
    assert not touched
    assert with_filter >= SafetySettings().margin - CLOSED_LOOP_TOLERANCE, with_filter


def test_a_reflecting_sphere_breaks_the_barrier_that_takes_its_velocity_as_kept() -> None:
    """The case for ``any_heading``: the barrier as written lets the sphere touch."""
    _, touched = _closed_loop(_reflecting_sphere(True, any_heading=False))
    assert touched


def test_mpc_is_told_the_filtered_command_and_does_not_wind_up() -> None:
    airframe = Airframe.default()
    state = _state(np.array([[0.0, 0.0, 3.0]]), np.zeros((1, 3)))
    ref = Reference.hold(np.array([[0.0, 5.0, 3.0]]), np.zeros(1))  # 5 m ahead in y
    stop = AccelerationConstraints(
        np.array([[[0.0, -1.0, 0.0]]]), np.array([[0.0]]), np.array([3.0])
    )
    held = dataclasses.replace(ref, constraints=stop)  # a_y <= 0: held back
    ctrl, fresh = MPCController(airframe, dt=0.01), MPCController(airframe, dt=0.01)
    for _ in range(100):
        ctrl.applied(ctrl.compute(state, held))
        assert ctrl._acc_cmd[0, 1] <= 1e-12
    first = fresh.compute(state, ref)
    released = ctrl.compute(state, ref)
    # held back for 1 s, it starts as a fresh controller would: nothing accumulated
    np.testing.assert_allclose(ctrl._acc_cmd[0, 1], fresh._acc_cmd[0, 1], rtol=1e-6)
    np.testing.assert_allclose(released[:, 0], first[:, 0], rtol=1e-6)


def test_the_override_turns_the_filter_on_and_off(tmp_path) -> None:
    import yaml

    from mjswarm.experiments.runs import prepare

    path = tmp_path / "wall.yaml"
    path.write_text(yaml.safe_dump(_wall_mission(None)), encoding="utf-8")
    assert mjswarm.Simulation(prepare(path)).safety is None  # planner none: off by default
    on = prepare(path, safety=True)
    sim = mjswarm.Simulation(on)
    assert sim.safety is not None and sim.geometry.range >= on.mission.safety.sensing_range
    sim.step()
    assert sim.last is not None and sim.last.reference.constraints is not None
    assert mjswarm.Simulation(prepare(path, safety=False)).safety is None
