"""The environments' step end, compiled (Numba): the observation rows, the reward and the
formation task's goals.

:mod:`mjswarm.envs.observe` and :class:`mjswarm.envs.core.SwarmCore` call these once per
environment step; the maths is described there. The order of the arithmetic is the one
NumPy gave before these kernels, so that seeded episodes keep their bits:

- a product with a rotation matrix (``v @ R``) and the quaternion's matrix (its sixteen
  products times a (16, 9) table, plus the identity) are chains of fused multiply-adds in
  index order from zero (:func:`~mjswarm.kernels.mpc._fma`), as OpenBLAS's ``dgemm``
  sums them on x86-64 (a product of a single row, NumPy's ``gemv`` path, is plain
  products summed in order: the one sensed surface of ``surfaces=1``);
- a 3-vector's norm is ``sqrt((x0^2 + x1^2) + x2^2)`` (``np.linalg.norm``), a squared
  distance ``(x0^2 + x2^2) + x1^2`` (``np.einsum``);
- the nearest neighbours and surfaces are chosen as a stable sort chooses them (ties to
  the lower index, the earlier pair); ``_min`` and ``_max`` propagate NaN as
  ``np.minimum`` and ``np.maximum`` do; no ``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max, _min
from mjswarm.kernels.mpc import _fma

__all__ = ["formation_goals", "observe_rows", "rotations", "step_reward"]


@_inline
def _rotation(q: np.ndarray, table: np.ndarray, out: np.ndarray) -> None:
    """``out`` (3, 3): ``world_R_body`` of the wxyz quaternion ``q`` (4,) by ``table``."""
    for c in range(9):
        s = 0.0
        for a in range(4):
            for b in range(4):
                s = _fma(q[a] * q[b], table[4 * a + b, c], s)
        out[c // 3, c % 3] = s + (1.0 if c % 4 == 0 else 0.0)


@_inline
def _turn(v0: float, v1: float, v2: float, r: np.ndarray, out: np.ndarray, at: int) -> None:
    """``out[at:at + 3] = v @ r``: the world vector ``v`` in the body frame of ``r``."""
    for j in range(3):
        out[at + j] = _fma(v2, r[2, j], _fma(v1, r[1, j], _fma(v0, r[0, j], 0.0)))


@_inline
def _turn_between(a: np.ndarray, b: np.ndarray, r: np.ndarray, out: np.ndarray, at: int) -> None:
    """:func:`_turn` of the world vector ``a - b`` (two 3-vectors)."""
    _turn(a[0] - b[0], a[1] - b[1], a[2] - b[2], r, out, at)


@_inline
def _turn_row(v0: float, v1: float, v2: float, r: np.ndarray, out: np.ndarray, at: int) -> None:
    """:func:`_turn` as NumPy computes a product of one row (``gemv``: no fused terms)."""
    for j in range(3):
        out[at + j] = 0.0 + ((v0 * r[0, j] + v1 * r[1, j]) + v2 * r[2, j])


@_jit
def rotations(quat: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``(P, 3, 3)`` ``world_R_body`` of the wxyz quaternions ``quat`` ``(P, 4)``."""
    out = np.empty((quat.shape[0], 3, 3))
    for r in range(quat.shape[0]):
        _rotation(quat[r], table, out[r])
    return out


@_inline
def _neighbours(
    row: np.ndarray,
    i: int,
    pos: np.ndarray,
    vel: np.ndarray,
    known: np.ndarray,
    own_pos: np.ndarray,
    own_vel: np.ndarray,
    rot: np.ndarray,
    k: int,
    d2: np.ndarray,
    taken: np.ndarray,
) -> None:
    """The neighbours' part of drone ``i``'s ``row``: of the other drones ``j`` with
    ``known[j]`` (positions ``pos``, velocities ``vel`` ``(N, 3)``), the ``k`` nearest to
    ``own_pos`` (fewer where fewer are known), relative to ``own_pos``, ``own_vel`` in the
    frame ``rot``, each followed by 1; ``d2``, ``taken`` ``(N,)`` are scratch."""
    n = pos.shape[0]
    found = 0
    for j in range(n):
        e0, e1, e2 = pos[j, 0] - own_pos[0], pos[j, 1] - own_pos[1], pos[j, 2] - own_pos[2]
        d2[j] = (e0 * e0 + e2 * e2) + e1 * e1
        taken[j] = not known[j] or j == i
        if not taken[j]:
            found += 1
    for m in range(min(k, found)):  # a stable sort's first k: the smallest, ties to the lower index
        best = -1
        for j in range(n):
            if not taken[j] and (best < 0 or d2[j] < d2[best]):
                best = j
        taken[best] = True
        at = 15 + 7 * m
        _turn_between(pos[best], own_pos, rot, row, at)
        _turn_between(vel[best], own_vel, rot, row, at + 3)
        row[at + 6] = 1.0


@_jit
def observe_rows(
    pos: np.ndarray,
    quat: np.ndarray,
    vel: np.ndarray,
    omega: np.ndarray,
    drones: np.ndarray,
    goal_pos: np.ndarray,
    goal_vel: np.ndarray,
    pair_drone: np.ndarray,
    pair_dist: np.ndarray,
    pair_point: np.ndarray,
    action: np.ndarray,
    neighbours: int,
    surfaces: int,
    truth_pos: np.ndarray,
    truth_quat: np.ndarray,
    sensed: bool,
    table: np.ndarray,
    heard_pos: np.ndarray,
    heard_vel: np.ndarray,
    heard: np.ndarray,
    networked: bool,
) -> np.ndarray:
    """Observation rows ``(P, 15 + 7 k + 5 s + A)`` (layout: :mod:`mjswarm.envs.observe`).

    Args:
        pos, quat, vel, omega: ``(N, ...)`` every drone's state as the observers know it.
        drones: ``(P,)`` the observed drones; goal_pos, goal_vel: ``(P, 3)`` their goals.
        pair_drone, pair_dist, pair_point: the query's drone-surface pairs (drone index,
            distance [m], the surface's nearest point ``(K, 3)`` [m]).
        action: ``(P, A)`` the actions held.
        neighbours, surfaces: ``k`` and ``s`` per row.
        truth_pos, truth_quat: the true positions and attitudes, read where ``sensed``:
            the surfaces are then measured from the true pose.
        table: the (16, 9) table of :func:`mjswarm.envs.observe.rotation`.
        heard_pos, heard_vel: ``(P, N, 3)`` where ``networked``: what each observer holds
            of the others [m, m/s] (from the messages it received), ``heard`` ``(P, N)``
            bool the drones it holds anything of; the neighbours are then chosen among
            those and made from them (else from ``pos``, ``vel`` of every other drone).
    """
    p = drones.shape[0]
    n = pos.shape[0]
    k = min(neighbours, n - 1)
    s = surfaces
    width = 15 + 7 * neighbours + 5 * s + action.shape[1]
    out = np.zeros((p, width))
    rot = np.empty((3, 3))
    true_rot = np.empty((3, 3))
    d2 = np.empty(n)
    taken = np.empty(n, dtype=np.bool_)
    pick = np.empty(max(s, 1), dtype=np.intp)
    everyone = np.ones(n, dtype=np.bool_)
    found = 0
    at_s = 15 + 7 * neighbours
    for r in range(p):
        i = drones[r]
        row = out[r]
        _rotation(quat[i], table, rot)
        row[0], row[1], row[2] = rot[2, 0], rot[2, 1], rot[2, 2]
        v0, v1, v2 = vel[i, 0], vel[i, 1], vel[i, 2]
        _turn(v0, v1, v2, rot, row, 3)
        row[6], row[7], row[8] = omega[i, 0], omega[i, 1], omega[i, 2]
        _turn_between(goal_pos[r], pos[i], rot, row, 9)
        _turn_between(goal_vel[r], vel[i], rot, row, 12)
        if k > 0:
            if networked:
                _neighbours(row, i, heard_pos[r], heard_vel[r], heard[r], pos[i], vel[i], rot,
                            k, d2, taken)  # fmt: skip
            else:
                _neighbours(row, i, pos, vel, everyone, pos[i], vel[i], rot, k, d2, taken)
        if s > 0:
            # this drone's pairs, the s nearest, ties to the earlier pair
            found = 0
            for q in range(pair_drone.shape[0]):
                if pair_drone[q] != i:
                    continue
                d = pair_dist[q]
                at = found if found < s else s
                while at > 0 and d < pair_dist[pick[at - 1]]:
                    if at < s:
                        pick[at] = pick[at - 1]
                    at -= 1
                if at < s:
                    pick[at] = q
                    if found < s:
                        found += 1
            # with sensors, from the true pose (and one surface's product as NumPy's of one row)
            true_frame = sensed and pair_drone.shape[0] > 0
            if true_frame:
                _rotation(truth_quat[i], table, true_rot)
                o0, o1, o2 = truth_pos[i, 0], truth_pos[i, 1], truth_pos[i, 2]
                frame = true_rot
            else:
                o0, o1, o2 = pos[i, 0], pos[i, 1], pos[i, 2]
                frame = rot
            one = true_frame and s == 1
            for m in range(s):
                at = at_s + 5 * m
                w0 = w1 = w2 = 0.0
                if m < found:
                    q = pick[m]
                    w0, w1, w2 = pair_point[q, 0] - o0, pair_point[q, 1] - o1, pair_point[q, 2] - o2
                    row[at + 3] = pair_dist[q]
                    row[at + 4] = 1.0
                if one:
                    _turn_row(w0, w1, w2, frame, row, at)
                else:
                    _turn(w0, w1, w2, frame, row, at)
        at = at_s + 5 * s
        for c in range(action.shape[1]):
            row[at + c] = action[r, c]
    return out


@_jit
def step_reward(
    goal_pos: np.ndarray,
    goal_vel: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    omega: np.ndarray,
    pair_drone: np.ndarray,
    pair_dist: np.ndarray,
    last_dist: np.ndarray,
    crashed: np.ndarray,
    done: np.ndarray,
    weights: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Every drone's reward of one step and whether it failed in it: ``(reward (N,), new
    (N,))``; ``last_dist`` (N,) becomes the goal distances now and ``done`` (N,) takes the
    new failures (see :mod:`mjswarm.envs.tasks` for the formula).

    ``weights``: ``w_alive, w_pos, w_vel, w_rate, w_clear, margin, w_progress, w_crash,
    max_goal_distance``; ``pair_drone``, ``pair_dist``: the query's drone-surface pairs
    (drone, distance [m]): a drone's clearance is its nearest (inf: none).
    """
    n = pos.shape[0]
    w_alive, w_pos, w_vel, w_rate = weights[0], weights[1], weights[2], weights[3]
    w_clear, margin, w_progress, w_crash, far = (
        weights[4],
        weights[5],
        weights[6],
        weights[7],
        weights[8],
    )
    reward = np.empty(n)
    clear = np.full(n, np.inf)
    for q in range(pair_drone.shape[0]):
        clear[pair_drone[q]] = _min(clear[pair_drone[q]], pair_dist[q])
    new = np.empty(n, dtype=np.bool_)
    for i in range(n):
        e0, e1, e2 = (
            goal_pos[i, 0] - pos[i, 0],
            goal_pos[i, 1] - pos[i, 1],
            goal_pos[i, 2] - pos[i, 2],
        )
        dist = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
        f0, f1, f2 = (
            goal_vel[i, 0] - vel[i, 0],
            goal_vel[i, 1] - vel[i, 1],
            goal_vel[i, 2] - vel[i, 2],
        )
        dvel = math.sqrt((f0 * f0 + f1 * f1) + f2 * f2)
        w0, w1, w2 = omega[i, 0], omega[i, 1], omega[i, 2]
        rate = math.sqrt((w0 * w0 + w1 * w1) + w2 * w2)
        short = _max(0.0, margin - clear[i])
        shaped = w_alive - w_pos * dist - w_vel * dvel - w_rate * rate
        shaped = _max(0.0, shaped - w_clear * short)
        value = shaped + w_progress * (last_dist[i] - dist)
        last_dist[i] = dist
        failed = crashed[i] or dist > far
        fresh = failed and not done[i]
        value = value - w_crash * (1.0 if fresh else 0.0)
        reward[i] = 0.0 if done[i] else value
        new[i] = fresh
        done[i] = done[i] or failed
    return reward, new


@_jit
def formation_goals(
    pos: np.ndarray,
    vel: np.ndarray,
    lead: int,
    yaw: float,
    offsets: np.ndarray,
    lead_goal: np.ndarray,
    lead_goal_vel: np.ndarray,
    goal_pos: np.ndarray,
    goal_vel: np.ndarray,
) -> None:
    """The ``formation`` task's goals, written into ``goal_pos``, ``goal_vel`` ``(N, 3)``:
    each drone's slot ``pos[lead] + R_z(yaw) offsets[i]`` moving at ``vel[lead]``, the
    leader's own goal ``lead_goal`` at ``lead_goal_vel`` (see :mod:`mjswarm.envs.tasks`).

    ``yaw`` [rad] is the leader's heading (NumPy's ``arctan2``: see
    :mod:`mjswarm.kernels.mpc` on why angles stay there).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.empty((3, 3))  # R_z(yaw)^T, as the product reads it
    rot[0, 0], rot[0, 1], rot[0, 2] = c, s, 0.0
    rot[1, 0], rot[1, 1], rot[1, 2] = -s, c, 0.0
    rot[2, 0], rot[2, 1], rot[2, 2] = 0.0, 0.0, 1.0
    n = pos.shape[0]
    turned = np.empty(3)
    for i in range(n):
        if n == 1:
            _turn_row(offsets[i, 0], offsets[i, 1], offsets[i, 2], rot, turned, 0)
        else:
            _turn(offsets[i, 0], offsets[i, 1], offsets[i, 2], rot, turned, 0)
        for j in range(3):
            goal_pos[i, j] = pos[lead, j] + turned[j]
            goal_vel[i, j] = vel[lead, j]
    for j in range(3):
        goal_pos[lead, j] = lead_goal[j]
        goal_vel[lead, j] = lead_goal_vel[j]
