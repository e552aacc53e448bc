"""The potential fields as a planner uses them: the repulsive and the desired velocity.

:func:`apf_velocity` and :func:`repulsion_velocity` choose the pairs (all of them, or
for large swarms a k-d tree's candidates: the pairs that can be within reach of a field)
and evaluate the field in one call of :mod:`mjswarm.kernels.field`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mjswarm.planning import apf as _apf
from mjswarm.planning.apf import (
    _NO_RADII,
    _NO_ROWS,
    _NONE,
    APFSettings,
    FloatArray,
    IntArray,
    _like,
    _pairs,
    _points,
    _radii,
    inflated_radius,
)

#: the kernels' field modes (mjswarm.kernels.field.OFF, CLASSIC, IMPROVED)
_OFF, _CLASSIC, _IMPROVED = 0, 1, 2
_MODE = {"off": _OFF, "classic": _CLASSIC, "improved": _IMPROVED}


def _inputs(
    pos: ArrayLike,
    vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None,
    surface_gradient: ArrayLike | None,
) -> tuple[Any, ...]:
    """The kernels' arguments past the goal: checked arrays, pairs, surface term, gains."""
    p = _points(pos, "pos")
    n = p.shape[0]
    mode = _MODE[settings.field]
    improved = mode == _IMPROVED
    o = _points(obs_pos, "obs_pos")
    m = o.shape[0]
    v = _like(vel, n, "vel") if improved else p
    if m:
        ov = _like(obs_vel, m, "obs_vel") if improved else o
        b = inflated_radius(_radii(obs_radius, m), drone_radius=drone_radius, settings=settings)
    else:
        _radii(obs_radius, 0)  # checked all the same
        ov, b = _NO_ROWS, _NO_RADII
    surf = _NO_ROWS if surface_gradient is None else _like(surface_gradient, n, "surface_gradient")
    cand: tuple[IntArray, IntArray] | None = None
    agents: tuple[IntArray, IntArray] | None = None
    if mode != _OFF:
        big = n * m >= _TREE_MIN_OBSTACLE_PAIRS or n * (n - 1) // 2 >= _TREE_MIN_AGENT_PAIRS
        tree = _DroneTree(p) if big else None
        if tree is not None and n * m >= _TREE_MIN_OBSTACLE_PAIRS:
            cand = _obstacle_candidates(p, v if improved else None, o, ov, b, settings, tree)
        if pairs is not None:
            agents = _pairs(pairs, n)
        elif tree is not None:
            agents = _agent_candidates(p, drone_radius, settings, tree)
    oi, oj = (_NONE, _NONE) if cand is None else cand
    ai, aj = (_NONE, _NONE) if agents is None else agents
    head = (
        o, ov, b, oi, oj, cand is None, ai, aj, agents is None, surf, surface_gradient is not None,
        mode,
    )  # fmt: skip
    return head, _apf._gains(settings, drone_radius), p, v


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
    surface_gradient: ArrayLike | None = None,
) -> FloatArray:
    """Repulsive velocity ``-grad U_obs - grad U_agent`` (+ vortex) [m/s], shape (N, 3).

    ``U_obs`` is the field chosen by ``settings.field`` (zero for ``"off"``, which also turns
    the inter-agent term off). With ``tangential > 0`` the repulsion ``F`` gains
    ``tangential * (z x F)``, its horizontal part rotated +90 degrees about world z. Arguments
    as in :func:`apf_velocity`; not speed-limited.
    """
    head, gains, p, v = _inputs(
        pos, vel, obs_pos, obs_vel, obs_radius, drone_radius, settings, pairs, surface_gradient
    )
    out: FloatArray = (_apf._field or _apf._kernels()).field_velocity(
        p, v, p, p, *head, False, gains
    )
    return out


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
        pairs: optional inter-agent candidate pairs, see
            :func:`~mjswarm.planning.apf.agent_potential`.
        surface_gradient: ``(N, 3)`` gradient of the obstacle field on exact surface
            distances (:func:`~mjswarm.planning.apf.surface_gradient`), added to that of
            the sphere obstacles given (if any) before the vortex and the speed limit.

    Cost: one compiled call. From 2,500 drone pairs or 1,024 drone-obstacle pairs on, only
    the pairs within reach of a field come from a k-d tree
    (``scipy.spatial.cKDTree``): the others' terms are exactly zero. A tick then costs
    O((N + M) log N + pairs in reach) instead of O(N^2 + N M).
    """
    head, gains, p, v = _inputs(
        pos, vel, obs_pos, obs_vel, obs_radius, drone_radius, settings, pairs, surface_gradient
    )
    n = p.shape[0]
    g = _like(goal, n, "goal")
    gv = _like(goal_vel, n, "goal_vel")
    out: FloatArray = (_apf._field or _apf._kernels()).field_velocity(
        p, v, g, gv, *head, True, gains
    )
    return out


# --------------------------------------------------------------------------- candidate pairs


#: From this many drone pairs (drone-obstacle pairs) on, candidate pairs come from a
#: k-d tree instead of all N (N - 1) / 2 (N M) pairs. Both give the same bits; the drone
#: pairs' threshold is where the tree became the quicker (about 75 drones, measured on
#: the planner's call: 50 drones 16 us all pairs / 25 us tree, 100 drones 48 / 36 us).
_TREE_MIN_AGENT_PAIRS = 2500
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
        vmax = float(np.linalg.norm(v, axis=1).max()) + float(np.linalg.norm(ov, axis=1).max())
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


def _agent_candidates(
    p: FloatArray, drone_radius: float, settings: APFSettings, tree: _DroneTree
) -> tuple[IntArray, IntArray] | None:
    """Drone pairs ``(i < j)`` that can repel, sorted by ``(i, j)``; None: all pairs.

    Small swarms (or non-finite positions): all pairs. Large ones: the pairs of a k-d tree
    within ``2 drone_radius + margin + agent_influence`` (the field is zero farther apart).
    """
    n = p.shape[0]
    if n * (n - 1) // 2 < _TREE_MIN_AGENT_PAIRS or not np.isfinite(p).all():
        return None
    rel, absolute = _REACH_SLACK
    reach = (2.0 * drone_radius + settings.margin + settings.agent_influence) * (1.0 + rel)
    found = tree.get().query_pairs(reach + absolute, output_type="ndarray")
    i = found[:, 0].astype(np.intp)
    j = found[:, 1].astype(np.intp)
    order = np.argsort(i * n + j, kind="stable")
    return i[order], j[order]
