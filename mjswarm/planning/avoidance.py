"""The potential fields as a planner uses them: the repulsive and the desired velocity.

:func:`apf_velocity` is the fast path of :func:`repulsion_velocity` composed with the
attraction (same arithmetic, same results), with k-d tree neighbours for large swarms.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mjswarm import kernels
from mjswarm.planning.apf import (
    APFSettings,
    FloatArray,
    IntArray,
    _like,
    _norm,
    _pairs,
    _points,
    _radii,
    _unit,
    agent_gradient,
    all_pairs,
    classic_gradient,
    improved_gradient,
    inflated_radius,
    limit_speed,
)

# --------------------------------------------------------------------------- planner


def repulsion_velocity(
    pos: ArrayLike,
    vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None = None,
) -> FloatArray:
    """Repulsive velocity ``-grad U_obs - grad U_agent`` (+ vortex) [m/s], shape (N, 3).

    ``U_obs`` is the field chosen by ``settings.field`` (zero for ``"off"``, which also turns
    the inter-agent term off). With ``tangential > 0`` the repulsion ``F`` gains
    ``tangential * (z x F)``, its horizontal part rotated +90 degrees about world z. Arguments
    as in :func:`apf_velocity`; not speed-limited.
    """
    p = _points(pos, "pos")
    n = p.shape[0]
    if settings.field == "off":
        return np.zeros((n, 3))
    if settings.field == "classic":
        grad = classic_gradient(
            p, obs_pos, obs_radius, drone_radius=drone_radius, settings=settings
        )
    else:
        grad = improved_gradient(
            p, vel, obs_pos, obs_vel, obs_radius, drone_radius=drone_radius, settings=settings
        )
    force = -grad - agent_gradient(p, drone_radius=drone_radius, settings=settings, pairs=pairs)
    if settings.tangential > 0.0:
        swirl = np.stack([-force[:, 1], force[:, 0], np.zeros(n)], axis=1)
        force = force + settings.tangential * swirl
    return force


def apf_velocity(
    pos: ArrayLike,
    vel: ArrayLike,
    goal: ArrayLike,
    goal_vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None = None,
    surface_gradient: ArrayLike | None = None,
) -> FloatArray:
    """Desired velocity of every drone from the potential fields [m/s], shape (N, 3).

    ``v = sat(sat(goal_vel + k_att (goal - pos)) + repulsion_velocity(...))`` where ``sat``
    scales a vector down to ``max_speed`` keeping its direction. With ``field="off"`` this
    is ``sat(goal_vel + k_att (goal - pos))``.

    Args:
        pos: drone positions [m], shape (N, 3).
        vel: drone velocities [m/s], shape (N, 3) (used by the improved field).
        goal: goal positions [m], shape (N, 3) (or (3,), shared).
        goal_vel: goal velocities [m/s] fed forward, shape (N, 3) (or (3,)).
        obs_pos: obstacle centres [m], shape (M, 3); M may be 0.
        obs_vel: obstacle velocities [m/s], shape (M, 3).
        obs_radius: obstacle radii [m], shape (M,).
        drone_radius: collision radius of a drone [m].
        settings: gains and limits.
        pairs: optional inter-agent candidate pairs, see :func:`agent_potential`.
        surface_gradient: ``(N, 3)`` gradient of the obstacle field on exact surface
            distances (:func:`~mjswarm.planning.apf.surface_gradient`), added to that of
            the sphere obstacles given (if any) before the vortex and the speed limit.

    Cost: the result equals the composition of :func:`attraction`, :func:`limit_speed` and
    :func:`repulsion_velocity` exactly, but only gradients are evaluated, and from about
    1,000 candidate pairs on (drone-drone or drone-obstacle) only the pairs within reach
    of a field come from a k-d tree (``scipy.spatial.cKDTree``): the rest are exactly
    zero. A tick then costs O((N + M) log N + pairs in reach) instead of O(N^2 + N M).
    """
    # The fast path of repulsion_velocity (same arithmetic, same results): inputs checked
    # once, only the gradients (no potentials), and for large swarms only the pairs that
    # can be within reach (see _obstacle_candidates, _agent_candidates).
    p = _points(pos, "pos")
    n = p.shape[0]
    compiled = kernels.active()
    if compiled is not None and pairs is None and settings.field != "off":
        out = _apf_compiled(
            compiled, p, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius,
            drone_radius, settings, surface_gradient,
        )  # fmt: skip
        if out is not None:
            return out
    v_goal = limit_speed(
        _like(goal_vel, n, "goal_vel") + settings.k_att * (_like(goal, n, "goal") - p),
        settings.max_speed,
    )
    if settings.field == "off":
        return limit_speed(v_goal + 0.0, settings.max_speed)
    tree = _DroneTree(p)
    if settings.field == "classic":
        o = _points(obs_pos, "obs_pos")
        m = o.shape[0]
        b = inflated_radius(_radii(obs_radius, m), drone_radius=drone_radius, settings=settings)
        grad = _obstacle_gradient(p, None, o, None, b, settings, tree)
    else:
        v = _like(vel, n, "vel")
        o = _points(obs_pos, "obs_pos")
        m = o.shape[0]
        ov = _like(obs_vel, m, "obs_vel") if m else np.zeros((0, 3))
        b = inflated_radius(_radii(obs_radius, m), drone_radius=drone_radius, settings=settings)
        grad = _obstacle_gradient(p, v, o, ov, b, settings, tree)
    if pairs is not None:
        i, j = _pairs(pairs, n)
        agents = _agent_gradient_of_pairs(p, i, j, drone_radius, settings)
    elif n * (n - 1) // 2 < _TREE_MIN_AGENT_PAIRS or not np.isfinite(p).all():
        agents = _agent_gradient_dense(p, drone_radius, settings)
    else:
        i, j = _agent_candidates(p, drone_radius, settings, tree)
        agents = _agent_gradient_of_pairs(p, i, j, drone_radius, settings)
    force = -grad - agents
    if surface_gradient is not None:
        force = force - np.asarray(surface_gradient, dtype=np.float64)
    if settings.tangential > 0.0:
        swirl = np.stack([-force[:, 1], force[:, 0], np.zeros(n)], axis=1)
        force = force + settings.tangential * swirl
    return limit_speed(v_goal + force, settings.max_speed)


# --------------------------------------------------------------------------- fast path


def _apf_compiled(
    compiled: Any,
    p: FloatArray,
    vel: ArrayLike,
    goal: ArrayLike,
    goal_vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    drone_radius: float,
    settings: APFSettings,
    surface_gradient: ArrayLike | None,
) -> FloatArray | None:
    """The all-pairs path in one compiled call (:mod:`mjswarm.kernels`); None: not here.

    Used where the reference takes all pairs (fewer than the k-d tree's thresholds of
    pairs); inputs are checked as the reference checks them.
    """
    n = p.shape[0]
    o = _points(obs_pos, "obs_pos")
    m = o.shape[0]
    if n * (n - 1) // 2 >= _TREE_MIN_AGENT_PAIRS or n * m >= _TREE_MIN_OBSTACLE_PAIRS:
        return None
    improved = settings.field != "classic"
    if surface_gradient is None:
        surf = _NO_SURFACE
    else:
        surf = np.asarray(surface_gradient, dtype=np.float64)
        if surf.shape != (n, 3):
            return None
    g = _rows(goal, n, "goal")
    gv = _rows(goal_vel, n, "goal_vel")
    v = _rows(vel, n, "vel") if improved else p
    ov = (_rows(obs_vel, m, "obs_vel") if m else _NO_SURFACE) if improved else o
    r = _radii(obs_radius, m)
    s = settings
    out: FloatArray = compiled.apf_dense(
        p, v, g, gv, o, ov, r, surf, improved, surface_gradient is not None,
        float(drone_radius), 2.0 * drone_radius, s.k_att, s.max_speed, s.k_rep, s.influence,
        1.0 / s.influence, s.epsilon, s.margin, s.k_v, s.c_max, s.k_agent, s.agent_influence,
        1.0 / s.agent_influence, s.tangential,
    )  # fmt: skip
    return out


def _rows(x: ArrayLike, n: int, name: str) -> FloatArray:
    """:func:`_like` without a broadcast view when ``x`` already has shape (n, 3)."""
    arr = np.asarray(x, dtype=np.float64)
    return arr if arr.shape == (n, 3) else _like(arr, n, name)


_NO_SURFACE = np.zeros((0, 3))
_NO_SURFACE.setflags(write=False)

#: From this many drone pairs (drone-obstacle pairs) on, candidate pairs come from a
#: k-d tree instead of all N (N - 1) / 2 (N M) pairs.
_TREE_MIN_AGENT_PAIRS = 1024
_TREE_MIN_OBSTACLE_PAIRS = 1024
#: Relative and absolute slack on the reach of a candidate search: a pair whose field is
#: not exactly zero is never left out by rounding in the tree's distances.
_REACH_SLACK = (1e-9, 1e-6)


class _DroneTree:
    """A k-d tree over the drones, built on first use and shared by both searches."""

    def __init__(self, p: FloatArray) -> None:
        self.p = p
        self._tree: Any = None

    def get(self) -> Any:
        if self._tree is None:
            from scipy.spatial import cKDTree

            # unbalanced, uncompacted: quicker to build, the same (exact) query results
            self._tree = cKDTree(self.p, balanced_tree=False, compact_nodes=False)
        return self._tree


def _khatib_slope(s: FloatArray, gain: float, x0: float, eps: float) -> FloatArray:
    """``dU/ds`` of :func:`_khatib` alone (the same arithmetic)."""
    sc = np.maximum(s, eps)
    inv = 1.0 / sc - 1.0 / x0
    du = -gain * inv / (sc * sc)
    out: FloatArray = np.where(s < x0, du, 0.0)
    return out


def _obstacle_candidates(
    p: FloatArray,
    v: FloatArray | None,
    o: FloatArray,
    ov: FloatArray | None,
    b: FloatArray,
    settings: APFSettings,
    tree: _DroneTree,
) -> tuple[IntArray, IntArray] | None:
    """Drone-obstacle pairs ``(i, j)`` that can feel the field, sorted by ``(i, j)``.

    ``None`` means "use all pairs" (small problems, or non-finite input). A pair can only
    have a non-zero field when the drone is within ``X0 + b_j + c`` of the obstacle's
    centre: the clearance ``s = (d1 + d2) / 2 - a`` is at least ``|p - o| - a`` (the drone
    is the midpoint of the foci) and ``a = sqrt(b^2 + c^2) <= b + c``, with
    ``c <= min(k_v (max |v_i| + max |v_j|), c_max)`` (zero for the classic field).
    """
    n, m = p.shape[0], o.shape[0]
    if n * m < _TREE_MIN_OBSTACLE_PAIRS or not (
        np.isfinite(p).all() and np.isfinite(o).all() and np.isfinite(b).all()
    ):
        return None
    c = 0.0
    if v is not None and ov is not None:
        vmax = float(_norm(v).max()) + float(_norm(ov).max())
        c = min(settings.k_v * vmax, settings.c_max)
        if not math.isfinite(c):
            return None
    from scipy.spatial import cKDTree

    rel, absolute = _REACH_SLACK
    reach = (settings.influence + b + c) * (1.0 + rel) + absolute  # (M,)
    obstacles = cKDTree(o, balanced_tree=False, compact_nodes=False)
    near = obstacles.sparse_distance_matrix(tree.get(), float(reach.max()), output_type="ndarray")
    jj = near["i"].astype(np.intp)
    ii = near["j"].astype(np.intp)
    keep = near["v"] <= reach[jj]
    ii, jj = ii[keep], jj[keep]
    order = np.argsort(ii * m + jj, kind="stable")
    return ii[order], jj[order]


def _obstacle_gradient(
    p: FloatArray,
    v: FloatArray | None,
    o: FloatArray,
    ov: FloatArray | None,
    b: FloatArray,
    settings: APFSettings,
    tree: _DroneTree,
) -> FloatArray:
    """Sum over obstacles of the improved (``v`` given) or classic gradient, (N, 3).

    The arithmetic of :func:`_improved_terms` / :func:`_classic_terms`, per pair; pairs
    outside every drone's reach contribute exactly zero there and are skipped here.
    """
    n = p.shape[0]
    cand = _obstacle_candidates(p, v, o, ov, b, settings, tree)
    k_rep, x0, eps = settings.k_rep, settings.influence, settings.epsilon
    if cand is None:  # all pairs, (N, M) arrays
        if v is None:
            away, dist = _unit(p[:, None, :] - o[None, :, :])
            du = _khatib_slope(dist - b[None, :], k_rep, x0, eps)
            full: FloatArray = (du[..., None] * away).sum(axis=1)
            return full
        assert ov is not None
        axis, speed = _unit(v[:, None, :] - ov[None, :, :])
        c = np.minimum(settings.k_v * speed, settings.c_max)
        offset = c[..., None] * axis
        # both foci in one batch: p + offset and p - offset (= p + (-offset) exactly)
        e, d = _unit((p[:, None, :] + np.stack([offset, -offset])) - o[None, :, :])
        a = np.sqrt(b * b + c * c)
        du = _khatib_slope(0.5 * (d[0] + d[1] - 2.0 * a), k_rep, x0, eps)
        full = ((0.5 * du)[..., None] * (e[0] + e[1])).sum(axis=1)
        return full
    ii, jj = cand
    if ii.size == 0:  # nobody within reach of any obstacle
        return np.zeros((n, 3))
    oj = o[jj]
    if v is None:
        away, dist = _unit(p[ii] - oj)
        g = _khatib_slope(dist - b[jj], k_rep, x0, eps)[:, None] * away
    else:
        assert ov is not None
        axis, speed = _unit(v[ii] - ov[jj])
        c = np.minimum(settings.k_v * speed, settings.c_max)
        offset = c[:, None] * axis
        e, d = _unit((p[ii] + np.stack([offset, -offset])) - oj)
        bj = b[jj]
        a = np.sqrt(bj * bj + c * c)
        du = _khatib_slope(0.5 * (d[0] + d[1] - 2.0 * a), k_rep, x0, eps)
        g = (0.5 * du)[:, None] * (e[0] + e[1])
    out = np.empty((n, 3))
    for k in range(3):  # three coordinates, not a loop over drones
        out[:, k] = np.bincount(ii, weights=g[:, k], minlength=n)
    return out


_ALL_PAIRS: dict[int, tuple[IntArray, IntArray]] = {}


def _agent_candidates(
    p: FloatArray, drone_radius: float, settings: APFSettings, tree: _DroneTree
) -> tuple[IntArray, IntArray]:
    """Drone pairs ``(i < j)`` that can repel, in the order of :func:`all_pairs`.

    Small swarms: all pairs (cached per N). Large ones: the pairs of a k-d tree within
    ``2 drone_radius + margin + agent_influence`` (the field is zero farther apart).
    """
    n = p.shape[0]
    if n * (n - 1) // 2 < _TREE_MIN_AGENT_PAIRS or not np.isfinite(p).all():
        cached = _ALL_PAIRS.get(n)
        if cached is None:
            i, j = all_pairs(n)
            i.setflags(write=False)
            j.setflags(write=False)
            cached = _ALL_PAIRS.setdefault(n, (i, j))
        return cached
    rel, absolute = _REACH_SLACK
    reach = (2.0 * drone_radius + settings.margin + settings.agent_influence) * (1.0 + rel)
    found = tree.get().query_pairs(reach + absolute, output_type="ndarray")
    i = found[:, 0].astype(np.intp)
    j = found[:, 1].astype(np.intp)
    order = np.argsort(i * n + j, kind="stable")
    return i[order], j[order]


_UPPER: dict[int, FloatArray] = {}


def _agent_gradient_dense(p: FloatArray, drone_radius: float, settings: APFSettings) -> FloatArray:
    """:func:`agent_gradient` over all pairs as (N, N) arrays (small swarms).

    Pair ``(i, j)``, ``i < j``, sits at ``[i, j]`` of the upper triangle (the rest is
    masked to zero); row sums give what the first drone of each pair feels and column
    sums what the second feels, in the order :func:`all_pairs` accumulates them.
    """
    n = p.shape[0]
    upper = _UPPER.get(n)
    if upper is None:
        upper = _UPPER.setdefault(n, np.triu(np.ones((n, n)), k=1))
    away, dist = _unit(p[:, None, :] - p[None, :, :])
    clearance = dist - 2.0 * drone_radius - settings.margin
    du = _khatib_slope(clearance, settings.k_agent, settings.agent_influence, settings.epsilon)
    g = (du * upper)[..., None] * away
    out: FloatArray = g.sum(axis=1) - g.sum(axis=0)
    return out


def _agent_gradient_of_pairs(
    p: FloatArray, i: IntArray, j: IntArray, drone_radius: float, settings: APFSettings
) -> FloatArray:
    """:func:`agent_gradient` over given pairs (the arithmetic of :func:`_agent_terms`)."""
    n = p.shape[0]
    if i.size == 0:
        return np.zeros((n, 3))
    away, dist = _unit(p[i] - p[j])
    clearance = dist - 2.0 * drone_radius - settings.margin
    du = _khatib_slope(clearance, settings.k_agent, settings.agent_influence, settings.epsilon)
    g = du[:, None] * away
    out = np.empty((n, 3))
    for k in range(3):  # three coordinates, not a loop over drones
        out[:, k] = np.bincount(i, weights=g[:, k], minlength=n) - np.bincount(
            j, weights=g[:, k], minlength=n
        )
    return out
