"""Per-drone observations in the drone's body frame, batched over drones (pure NumPy).

One row per observed drone ``i`` (``R_i`` its ``world_R_body``; every vector below is
turned into the body frame by ``R_i^T``):

==============  =====  ==========================================================
slice           size   meaning
==============  =====  ==========================================================
``up``          3      world +z in the body frame (the attitude, less the heading)
``vel``         3      velocity [m/s]
``omega``       3      body angular velocity [rad/s]
``goal``        3      goal (slot) position minus the drone's [m]
``goal_vel``    3      goal velocity minus the drone's [m/s]
``neighbours``  7 k    the ``k`` nearest other drones by centre distance, nearest
                       first: position and velocity relative to the drone (3 + 3),
                       then 1 (0 and zeros where there are fewer than ``k``)
``surfaces``    5 s    the ``s`` nearest obstacle surfaces and the floor, nearest
                       first, from the exact geometry query
                       (:class:`mjswarm.world.geometry.GeometryQuery`): the nearest
                       point of the surface relative to the drone's centre [m] (3),
                       the signed distance from the drone's collision geometry [m]
                       (1), then 1 (0 and zeros for none within the query range)
``action``      A      the action being held (the last one given)
==============  =====  ==========================================================

With sensors on (``physics.sensors``) the state is what the drones know: each drone's own
estimate, and the other drones' estimates as they would communicate them; only the
surfaces stay true, as a body-mounted range sensor measures them (``truth``).
"""

from __future__ import annotations

import numpy as np

from mjswarm.state import DroneState
from mjswarm.world.geometry import PairDistances

__all__ = ["obs_layout", "observe"]


def obs_layout(neighbours: int, surfaces: int, action: int) -> dict[str, slice]:
    """The slices of an observation row, by name (see the module docstring)."""
    sizes = [
        ("up", 3),
        ("vel", 3),
        ("omega", 3),
        ("goal", 3),
        ("goal_vel", 3),
        ("neighbours", 7 * neighbours),
        ("surfaces", 5 * surfaces),
        ("action", action),
    ]
    out, at = {}, 0
    for name, size in sizes:
        out[name] = slice(at, at + size)
        at += size
    return out


def _quat_products_to_mat() -> tuple[np.ndarray, np.ndarray]:
    """``(M (16, 9), c (9,))`` with ``world_R_body.ravel() = (q q^T).ravel() @ M + c``."""
    m = np.zeros((4, 4, 3, 3))
    w, x, y, z = range(4)
    for (a, b), sign, (i, j) in (
        ((y, y), -2, (0, 0)), ((z, z), -2, (0, 0)),
        ((x, y), 2, (0, 1)), ((w, z), -2, (0, 1)),
        ((x, z), 2, (0, 2)), ((w, y), 2, (0, 2)),
        ((x, y), 2, (1, 0)), ((w, z), 2, (1, 0)),
        ((x, x), -2, (1, 1)), ((z, z), -2, (1, 1)),
        ((y, z), 2, (1, 2)), ((w, x), -2, (1, 2)),
        ((x, z), 2, (2, 0)), ((w, y), -2, (2, 0)),
        ((y, z), 2, (2, 1)), ((w, x), 2, (2, 1)),
        ((x, x), -2, (2, 2)), ((y, y), -2, (2, 2)),
    ):  # fmt: skip
        m[a, b, i, j] += sign
    return m.reshape(16, 9), np.eye(3).ravel()


_Q2R, _EYE = _quat_products_to_mat()


def rotation(quat: np.ndarray) -> np.ndarray:
    """``(P, 3, 3)`` ``world_R_body`` of unit wxyz quaternions ``(P, 4)`` (one product)."""
    qq = (quat[:, :, None] * quat[:, None, :]).reshape(-1, 16)
    return (qq @ _Q2R + _EYE).reshape(-1, 3, 3)  # type: ignore[no-any-return]


def _nearest_rows(
    owner: np.ndarray, key: np.ndarray, rows: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For pairs owned by ``owner`` (indices into ``rows``), the ``k`` of smallest ``key``.

    Returns ``(row, rank, pick)``: pair ``pick[j]`` goes to row ``row[j]``, place ``rank[j]``.
    """
    size = max(int(owner.max(initial=-1)), int(rows.max(initial=-1))) + 1
    mine = np.full(size, -1, dtype=np.intp)
    mine[rows] = np.arange(rows.size)
    row = mine[owner]
    order = np.lexsort((key, row))
    order = order[row[order] >= 0]
    r = row[order]
    first = np.ones(r.size, dtype=bool)
    first[1:] = r[1:] != r[:-1]
    start = np.maximum.accumulate(np.where(first, np.arange(r.size), 0))
    rank = np.arange(r.size) - start
    keep = rank < k
    return r[keep], rank[keep], order[keep]


def observe(
    state: DroneState,
    drones: np.ndarray,
    goal_pos: np.ndarray,
    goal_vel: np.ndarray,
    surfaces: PairDistances,
    action: np.ndarray,
    *,
    neighbours: int,
    nearest_surfaces: int,
    truth: DroneState | None = None,
) -> np.ndarray:
    """Observation rows ``(P, D)`` of the drones ``drones`` ``(P,)``.

    Args:
        state: every drone's state as the observing drones know it: the truth, or with
            sensors on the estimates (each drone's own, and the others' as communicated).
        drones: indices of the observed drones.
        goal_pos, goal_vel: ``(P, 3)`` their goals [m], [m/s].
        surfaces: the query's drone-surface pairs
            (:attr:`mjswarm.world.geometry.Proximity.surfaces`).
        action: ``(P, A)`` the actions being held.
        neighbours: ``k`` neighbours per row.
        nearest_surfaces: ``s`` surfaces per row.
        truth: the true state where ``state`` is an estimate (None: ``state`` is the
            truth). The surfaces are then what a body-mounted range sensor measures: the
            true vector from the drone to the surface in the true body frame.
    """
    p = drones.size
    n = state.pos.shape[0]
    k = min(neighbours, n - 1)
    s = nearest_surfaces
    # every vector to turn into the body frame, stacked: vel, goal, goal_vel, then the
    # neighbours' relative positions and velocities, then the surfaces' points
    world = np.zeros((p, 3 + 2 * k + s, 3))
    pos, vel = state.pos[drones], state.vel[drones]
    world[:, 0] = vel
    world[:, 1] = goal_pos - pos
    world[:, 2] = goal_vel - vel
    rows = np.arange(p)
    if k > 0:
        rel = state.pos[None, :, :] - pos[:, None, :]  # (P, N, 3)
        d2 = np.einsum("pnj,pnj->pn", rel, rel)
        d2[rows, drones] = np.inf
        near = np.argsort(d2, axis=1, kind="stable")[:, :k]  # (P, k)
        world[:, 3 : 3 + k] = rel[rows[:, None], near]
        world[:, 3 + k : 3 + 2 * k] = state.vel[near] - vel[:, None, :]
    extra = np.zeros((p, s, 2))  # each surface's distance and presence flag
    if s > 0 and len(surfaces):
        row, rank, pick = _nearest_rows(surfaces.drone, surfaces.dist, drones, s)
        world[row, 3 + 2 * k + rank] = surfaces.point_other[pick] - pos[row]
        extra[row, rank, 0] = surfaces.dist[pick]
        extra[row, rank, 1] = 1.0
    rot = rotation(state.quat[drones])  # (P, 3, 3) world_R_body
    body = world @ rot  # row vectors: v^T R = (R^T v)^T
    if truth is not None and s > 0 and len(surfaces):
        # a range sensor measures from where the drone is, along its true axes
        sensed = np.zeros((p, s, 3))
        sensed[row, rank] = surfaces.point_other[pick] - truth.pos[drones][row]
        body[:, 3 + 2 * k :] = sensed @ rotation(truth.quat[drones])
    out = np.empty((p, 15 + 7 * neighbours + 5 * s + action.shape[1]))
    out[:, 0:3] = rot[:, 2, :]
    out[:, 3:6] = body[:, 0]
    out[:, 6:9] = state.omega[drones]
    out[:, 9:15] = body[:, 1:3].reshape(p, 6)
    at = 15
    block = np.zeros((p, neighbours, 7))
    if k > 0:
        block[:, :k, 0:3] = body[:, 3 : 3 + k]
        block[:, :k, 3:6] = body[:, 3 + k : 3 + 2 * k]
        block[:, :k, 6] = 1.0
    out[:, at : at + 7 * neighbours] = block.reshape(p, -1)
    at += 7 * neighbours
    if s > 0:
        surf = np.concatenate([body[:, 3 + 2 * k :], extra], axis=2)  # (P, s, 5)
        out[:, at : at + 5 * s] = surf.reshape(p, -1)
        at += 5 * s
    out[:, at:] = action
    return out
