"""The field's standard measures of a flight, one pure function each, over recorded arrays.

Inputs are the arrays of a recording (:mod:`mjswarm.io.record`): SI units, time first,
drone axis second (``(T, N, ...)``), samples uniformly spaced. Each function returns
NumPy values with the unit in its docstring; :func:`mjswarm.io.metrics.compute_metrics`
gathers them into the metrics JSON, and docs/metrics.md defines each one.

- smoothness: :func:`jerk_integral`, :func:`snap_integral` (Robust MADER, EGO-Swarm);
- effort: :func:`rotor_energy` (shaft power of the rotors);
- progress: :func:`count_stops` (MADER's number of stops), :func:`path_length`,
  :func:`time_to_goal`, :func:`time_below` (time inside a danger distance);
- formation shape, invariant to translation, rotation and scale:
  :func:`procrustes_disparity`, :func:`laplacian_distance` (Swarm-Formation's
  normalised graph Laplacian); assignment-free: :func:`hausdorff_formation` (OmniDrones);
- swarm (SwarmLab): :func:`order` (mean cosine between headings), :func:`components`
  (union) and :func:`algebraic_connectivity` (lambda_2) of the proximity graph
  (:func:`proximity_graph`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "algebraic_connectivity",
    "bottleneck_range",
    "components",
    "count_stops",
    "hausdorff",
    "hausdorff_formation",
    "jerk_integral",
    "laplacian_distance",
    "order",
    "path_length",
    "procrustes_disparity",
    "proximity_graph",
    "rotor_energy",
    "sample_interval",
    "snap_integral",
    "time_below",
    "time_to_goal",
]

#: graphs are built this many samples at a time at most (bounds memory at B x N x N)
_GRAPH_FLOATS = 2**21


def sample_interval(time: np.ndarray) -> float:
    """The recording's sample interval [s]: the median step of ``time`` ``(T,)`` (0 for T < 2)."""
    return float(np.median(np.diff(time))) if time.shape[0] > 1 else 0.0


def _squared_derivative_integral(time: np.ndarray, vel: np.ndarray, order: int) -> np.ndarray:
    """``(N,)`` the integral over the recording of ``|d^order v / dt^order|^2``."""
    t_count = time.shape[0]
    if t_count <= order:
        return np.full(vel.shape[1], np.nan)
    dt = sample_interval(time)
    d = np.diff(vel, n=order, axis=0) / dt**order  # (T - order, N, 3)
    mean = np.einsum("tni,tni->n", d, d) / d.shape[0]
    return mean * float(time[-1] - time[0])


def jerk_integral(time: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """``(N,)`` integral of the squared jerk, ``int |d^3 p / dt^3|^2 dt`` [m^2/s^5].

    The jerk is the second finite difference of the recorded velocity (central: exact to
    ``O(dt^2)``); the integral is the mean of its square times the recording's duration.
    NaN with fewer than three samples.

    Args:
        time: ``(T,)`` [s], uniformly sampled.
        vel: ``(T, N, 3)`` velocities [m/s].
    """
    return _squared_derivative_integral(time, vel, 2)


def snap_integral(time: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """``(N,)`` integral of the squared snap, ``int |d^4 p / dt^4|^2 dt`` [m^2/s^7].

    As :func:`jerk_integral`, from the third finite difference of the velocity.
    """
    return _squared_derivative_integral(time, vel, 3)


def rotor_energy(time: np.ndarray, rotor_speed: np.ndarray, drag_coeff: np.ndarray) -> np.ndarray:
    """``(N,)`` energy the rotors deliver to the air, ``int sum_r c_d w_r^3 dt`` [J].

    A rotor's shaft power is its drag torque ``c_d w^2`` times its speed ``w``. Each row's
    power holds until the next row (the command is held for the control period); rows
    without a command (NaN, the final row) deliver nothing.

    Args:
        time: ``(T,)`` [s].
        rotor_speed: ``(T, N, 4)`` rotor speeds [rad/s].
        drag_coeff: ``(N,)`` each drone's ``c_d`` [N m s^2].
    """
    if time.shape[0] < 2:
        return np.zeros(rotor_speed.shape[1])
    power = (np.abs(rotor_speed[:-1]) ** 3).sum(axis=-1) * drag_coeff  # (T - 1, N) [W]
    power = np.where(np.isfinite(power), power, 0.0)
    return np.einsum("tn,t->n", power, np.diff(time))


def count_stops(speed: np.ndarray, *, stop_speed: float, move_speed: float) -> np.ndarray:
    """``(N,)`` how many times each drone stopped on its way.

    A drone is moving once its speed reaches ``move_speed``; moving, it stops when its
    speed falls below ``stop_speed`` (the gap between the two keeps noise about one
    threshold from counting twice), and moves again at ``move_speed``. A stop that lasts
    to the end of the recording (the arrival) is not counted; nor is the rest before the
    first move.

    Args:
        speed: ``(T, N)`` speeds [m/s].
        stop_speed: below this a moving drone has stopped [m/s].
        move_speed: from this a stopped drone moves again [m/s] (>= ``stop_speed``).
    """
    n = speed.shape[1]
    moving = np.zeros(n, dtype=bool)
    stops = np.zeros(n, dtype=np.int64)
    for row in speed:
        halt = moving & (row < stop_speed)
        stops += halt
        moving = (moving & ~halt) | (row >= move_speed)
    return stops - ~moving * (stops > 0)


def time_below(time: np.ndarray, distance: np.ndarray, limit: float) -> np.ndarray:
    """``(N,)`` time each drone spent with ``distance`` ``(T, N)`` below ``limit`` [s].

    Each sample counts for one sample interval (:func:`sample_interval`).
    """
    return (distance < limit).sum(axis=0) * sample_interval(time)


def path_length(pos: np.ndarray) -> np.ndarray:
    """``(N,)`` length of each drone's flown path, the sum of its sample-to-sample steps [m]."""
    if pos.shape[0] < 2:
        return np.zeros(pos.shape[1])
    return np.linalg.norm(np.diff(pos, axis=0), axis=-1).sum(axis=0)


def time_to_goal(
    time: np.ndarray, pos: np.ndarray, goal: np.ndarray, *, tolerance: float
) -> np.ndarray:
    """``(N,)`` when each drone reached its goal to stay [s since ``time[0]``].

    The first sample from which the drone stays within ``tolerance`` of its goal to the
    end of the recording; ``inf`` when it never does (or leaves again), NaN for a drone
    without a goal (a NaN goal).

    Args:
        time: ``(T,)`` [s].
        pos: ``(T, N, 3)`` positions [m].
        goal: ``(T, N, 3)`` or ``(N, 3)`` goal positions [m] (a moving target is ``(T, N, 3)``).
        tolerance: distance that counts as arrived [m].
    """
    goal = np.broadcast_to(goal, pos.shape)
    inside = np.linalg.norm(pos - goal, axis=-1) <= tolerance  # (T, N)
    stays = np.flip(np.logical_and.accumulate(np.flip(inside, axis=0), axis=0), axis=0)
    first = np.argmax(stays, axis=0)
    out = np.where(stays.any(axis=0), time[first] - time[0], np.inf)
    return np.where(np.isfinite(goal[-1]).all(axis=-1), out, np.nan)


def _blocks(t_count: int, n: int) -> list[slice]:
    """Slices of rows whose ``(rows, n, n, 3)`` pair arrays stay within :data:`_GRAPH_FLOATS`."""
    step = max(1, _GRAPH_FLOATS // max(1, 3 * n * n))
    return [slice(k, min(k + step, t_count)) for k in range(0, t_count, step)]


def _by_rows(fn: Callable[..., np.ndarray], first: np.ndarray, *rest: np.ndarray) -> np.ndarray:
    """``fn`` over blocks of the rows of ``(T, N, 3)`` arrays (one sample ``(N, 3)``: at once)."""
    if first.ndim < 3:
        return fn(first, *rest)
    parts = [fn(first[b], *(r[b] for r in rest)) for b in _blocks(first.shape[0], first.shape[1])]
    return np.concatenate(parts) if parts else np.zeros(0)


# ----------------------------------------------------------- formation shape
def _centred(points: np.ndarray) -> np.ndarray:
    return points - points.mean(axis=-2, keepdims=True)


def procrustes_disparity(points: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Procrustes disparity of ``points`` to ``shape``: 0 when similar, at most 1.

    Both point sets are centred and scaled to unit Frobenius norm; the disparity is the
    least squared distance between them over every rotation (proper: no mirror image)
    and scale of one onto the other, ``1 - (s1 + s2 + d s3)^2`` with ``s`` the singular
    values of ``A^T B`` and ``d`` the sign of its rotation's determinant. Point ``i`` of
    one is matched with point ``i`` of the other. NaN where either set is a single point.

    Args:
        points: ``(..., N, 3)`` positions [m].
        shape: ``(N, 3)`` or ``(..., N, 3)`` the desired shape (slot offsets) [m].

    Returns:
        ``(...)`` the disparity [1].
    """
    a, b = _centred(points), _centred(np.broadcast_to(shape, points.shape))
    na = np.sqrt(np.einsum("...ij,...ij->...", a, a))
    nb = np.sqrt(np.einsum("...ij,...ij->...", b, b))
    bad = (na <= 1e-12) | (nb <= 1e-12)
    a = a / np.where(bad, 1.0, na)[..., None, None]
    b = b / np.where(bad, 1.0, nb)[..., None, None]
    u, s, vt = np.linalg.svd(np.swapaxes(a, -1, -2) @ b)
    d = np.sign(np.linalg.det(u @ vt))
    trace = s[..., 0] + s[..., 1] + d * s[..., 2]
    return np.where(bad, np.nan, np.clip(1.0 - trace**2, 0.0, 1.0))


def _normalised_laplacian(points: np.ndarray) -> np.ndarray:
    """``(..., N, N)`` ``I - D^-1/2 W D^-1/2`` of the complete graph, ``w_ij = |p_i - p_j|^2``."""
    diff = points[..., :, None, :] - points[..., None, :, :]
    w = np.einsum("...ijk,...ijk->...ij", diff, diff)
    deg = w.sum(axis=-1)
    inv = 1.0 / np.sqrt(np.where(deg > 0, deg, np.inf))
    n = points.shape[-2]
    return np.eye(n) - inv[..., :, None] * w * inv[..., None, :]


def laplacian_distance(points: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Swarm-Formation's formation distance: ``|L(points) - L(shape)|_F^2`` [1].

    ``L`` is the symmetric normalised Laplacian of the complete graph whose edge weights
    are the squared distances: invariant to translation and rotation (distances are) and
    to scale (the normalisation divides it out); 0 when the shapes are similar. Point
    ``i`` of one is matched with point ``i`` of the other.

    Args:
        points: ``(..., N, 3)`` positions [m].
        shape: ``(N, 3)`` or ``(..., N, 3)`` the desired shape [m].

    Returns:
        ``(...)`` the distance.
    """
    desired = _normalised_laplacian(np.asarray(shape))

    def one(p: np.ndarray) -> np.ndarray:
        diff = _normalised_laplacian(p) - desired
        return np.einsum("...ij,...ij->...", diff, diff)

    return _by_rows(one, points)


def hausdorff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(...)`` symmetric Hausdorff distance of ``a`` ``(..., N, 3)``, ``b`` ``(..., M, 3)`` [m].

    The largest distance from a point of either set to the nearest point of the other:
    no point is matched to another, so the order of the points does not matter.
    """
    d = np.linalg.norm(a[..., :, None, :] - b[..., None, :, :], axis=-1)  # (..., N, M)
    return np.maximum(d.min(axis=-1).max(axis=-1), d.min(axis=-2).max(axis=-1))


def hausdorff_formation(pos: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """``(T,)`` OmniDrones' formation distance: Hausdorff of the drones to their slots [m].

    Both sets are centred on their centroids first (the formation may sit anywhere);
    rotation and scale count (the slots turn with the formation's heading).

    Args:
        pos: ``(T, N, 3)`` positions [m].
        slots: ``(T, N, 3)`` slot positions [m] (:func:`mjswarm.io.metrics.slot_positions`).
    """
    return _by_rows(lambda p, q: hausdorff(_centred(p), _centred(q)), pos, slots)


# ---------------------------------------------------------------- the swarm
def order(vel: np.ndarray, *, min_speed: float) -> np.ndarray:
    """``(T,)`` SwarmLab's order: the mean cosine between the headings of two drones.

    ``1 / (K (K - 1)) sum_{i != j} v_i . v_j / (|v_i| |v_j|)`` over the ``K`` drones
    moving at ``min_speed`` or faster (a hovering drone has no heading): 1 when all fly
    the same way, ``-1 / (K - 1)`` for headings spread evenly round a circle. NaN at a
    sample with fewer than two moving drones.

    Args:
        vel: ``(T, N, 3)`` velocities [m/s].
        min_speed: slower drones are left out [m/s].
    """
    speed = np.linalg.norm(vel, axis=-1)
    moving = speed >= min_speed
    unit = np.where(moving[..., None], vel / np.where(moving, speed, 1.0)[..., None], 0.0)
    k = moving.sum(axis=1).astype(np.float64)
    total = unit.sum(axis=1)
    pairs = np.einsum("ti,ti->t", total, total) - k
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(k >= 2, pairs / (k * (k - 1.0)), np.nan)


def proximity_graph(pos: np.ndarray, link_range: float) -> np.ndarray:
    """``(T, N, N)`` adjacency: drones whose centres are within ``link_range`` [m] (no loops)."""
    d = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
    adj = d <= link_range
    idx = np.arange(pos.shape[1])
    adj[:, idx, idx] = False
    return adj


def components(pos: np.ndarray, link_range: float) -> np.ndarray:
    """``(T,)`` SwarmLab's union: connected components of the proximity graph.

    1 when every drone can reach every other through drones within ``link_range`` [m]
    of each other; N when no two are in range. (SciPy's ``connected_components`` on the
    graphs of a block of samples at once, as one block-diagonal graph.)

    Args:
        pos: ``(T, N, 3)`` positions [m].
        link_range: the reach of a link [m].
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t_count, n, _ = pos.shape
    out = np.empty(t_count, dtype=np.int64)
    for rows in _blocks(t_count, n):
        t, i, j = np.nonzero(proximity_graph(pos[rows], link_range))
        size = (rows.stop - rows.start) * n
        graph = coo_matrix((np.ones(t.size), (t * n + i, t * n + j)), shape=(size, size))
        _, labels = connected_components(graph, directed=False)
        per = np.sort(labels.reshape(-1, n), axis=1)
        out[rows] = 1 + (per[:, 1:] != per[:, :-1]).sum(axis=1)
    return out


def algebraic_connectivity(pos: np.ndarray, link_range: float) -> np.ndarray:
    """``(T,)`` SwarmLab's connectivity: lambda_2 of the proximity graph's Laplacian [1].

    The second-smallest eigenvalue of ``L = D - A`` (``A`` from :func:`proximity_graph`):
    0 when the swarm is split, larger the better connected it is (``N`` for a complete
    graph, ``2 (1 - cos(pi / N))`` for a chain). NaN for one drone.

    Args:
        pos: ``(T, N, 3)`` positions [m].
        link_range: the reach of a link [m].
    """
    t_count, n, _ = pos.shape
    if n < 2:
        return np.full(t_count, np.nan)
    out = np.empty(t_count)
    for rows in _blocks(t_count, n):
        adj = proximity_graph(pos[rows], link_range).astype(np.float64)
        lap = -adj
        idx = np.arange(n)
        lap[:, idx, idx] = adj.sum(axis=-1)
        out[rows] = np.linalg.eigvalsh(lap)[:, 1]
    return np.maximum(out, 0.0)


def bottleneck_range(points: np.ndarray) -> float:
    """The shortest link range at which ``points`` ``(N, 3)`` form one connected graph [m].

    The longest edge of their minimum spanning tree (0 for fewer than two points).
    """
    from scipy.sparse.csgraph import minimum_spanning_tree

    if points.shape[0] < 2:
        return 0.0
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    tree = minimum_spanning_tree(d).toarray()
    return float(tree.max())
