"""Compiled parts of the tick's end: the geometry query's read-back and its split into
drone and surface pairs, the crash checks' common case and the recorder's sample.

Each kernel does in one call what the tick did in a handful of NumPy calls, with the same
arithmetic in the same order (copies, products and sums as the operators did them, ``np.minimum``
with NaN winning: :func:`~mjswarm.kernels.field._min`), so the exact distances, the
recordings and the crash verdicts are the same bits. The rare cases go on in Python: the
pairs MuJoCo has no closed form for (``mj_geomDistance``, one call per pair:
:meth:`mjswarm.world.geometry.GeometryQuery._exact`), and an overlap, a tilt, a spin near its
limit or a touch (:meth:`mjswarm.vehicle.crash.CrashMonitor.end_tick`).
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _min, _norm3
from mjswarm.kernels.mujoco_c import call_geom_distance

#: :func:`end_flags`' bits
OVERLAP, TILTED, NEAR_SPIN = 1, 2, 4


@_jit
def contact_pairs(
    geom: np.ndarray,
    cdist: np.ndarray,
    frame: np.ndarray,
    cpos: np.ndarray,
    code: np.ndarray,
    types: np.ndarray,
    redo_table: np.ndarray,
    n: int,
    stride: int,
    reach: float,
    out: tuple,  # type: ignore[type-arg]
    kept_geom: np.ndarray,
    flip: np.ndarray,
    redo: np.ndarray,
) -> tuple[int, int]:
    """The drone-thing pairs of a contact list (:meth:`GeometryQuery.query
    <mjswarm.world.geometry.GeometryQuery.query>`), written from row 0 of the outputs.

    A contact is kept where its smaller code is a drone's (``< n``), its larger one coded
    (``< stride``) and its distance below ``reach``; its normal is turned to leave the drone
    (negated where the drone is the second geom) and the nearest points are the midpoint
    ``cpos`` minus and plus ``(0.5 dist) normal``.

    Args:
        geom, cdist, frame, cpos: the contacts' ``(K, 2)`` geoms, distances, frames and
            midpoints (MuJoCo's contact list).
        code: ``(ngeom,)`` each geom's code; types: ``(ngeom,)`` its type; redo_table:
            ``(T, T)`` by type pair, True where the distance must be recomputed.
        out: the outputs ``drone, other, dist, point_drone, point_other, direction`` of
            :class:`~mjswarm.world.geometry.PairDistances` (rows >= K).
        kept_geom, flip: ``(>= K, 2)`` and ``(>= K,)`` each kept row's geoms and whether
            the drone is the second.
        redo: ``(>= K,)`` the kept rows to recompute, in order.

    Returns:
        ``(rows, recompute)``: with no row to recompute the pairs are final
        (:func:`pair_rows` done); else ``rows`` kept rows of which the first ``recompute``
        of ``redo`` are to be recomputed, and then :func:`pair_rows` called.
    """
    drone, other, dist, point_drone, point_other, direction = out
    k = 0
    r = 0
    for c in range(geom.shape[0]):
        g0, g1 = geom[c, 0], geom[c, 1]
        c0, c1 = code[g0], code[g1]
        lo = c0 if c0 < c1 else c1
        hi = c1 if c0 < c1 else c0
        d = cdist[c]
        if not (lo < n and hi < stride and d < reach):
            continue
        turn = c0 != lo
        h = 0.5 * d
        drone[k], other[k], dist[k] = lo, hi, d
        for a in range(3):
            v = -frame[c, a] if turn else frame[c, a]
            direction[k, a] = v
            half = h * v
            point_drone[k, a] = cpos[c, a] - half
            point_other[k, a] = cpos[c, a] + half
        kept_geom[k, 0], kept_geom[k, 1] = g0, g1
        flip[k] = turn
        if redo_table[types[g0], types[g1]]:
            redo[r] = k
            r += 1
        k += 1
    if r == 0:
        k = pair_rows(out, k, stride, reach)
    return k, r


@_inline
def _recomputed(
    row: int,
    got: float,
    ft: np.ndarray,
    reach: float,
    dist: np.ndarray,
    point_drone: np.ndarray,
    point_other: np.ndarray,
    direction: np.ndarray,
) -> None:
    """Row ``row`` of the pair arrays from a recomputed distance ``got`` [m] and its
    nearest points ``ft`` ``(6,)`` (``mj_geomDistance``'s ``fromto``, drone first): the
    distance always; where it is within ``reach``, the points and the direction from the
    drone's point towards the other's (reversed where they overlap, as the points have
    crossed; where they touch, no vector, the contact's normal stays)."""
    dist[row] = got
    if not got < reach:
        return
    for a in range(3):
        point_drone[row, a] = ft[a]
        point_other[row, a] = ft[3 + a]
    v0, v1, v2 = ft[3] - ft[0], ft[4] - ft[1], ft[5] - ft[2]
    length = _norm3(v0, v1, v2)
    if length > 1e-12:
        signed = length if got >= 0 else -length
        direction[row, 0] = v0 / signed
        direction[row, 1] = v1 / signed
        direction[row, 2] = v2 / signed


@_jit
def exact_pairs(
    fn: int,
    model: int,
    data: int,
    rows: np.ndarray,
    kept_geom: np.ndarray,
    flip: np.ndarray,
    reach: float,
    fromto: np.ndarray,
    dist: np.ndarray,
    point_drone: np.ndarray,
    point_other: np.ndarray,
    direction: np.ndarray,
) -> None:
    """The pair rows ``rows`` recomputed by MuJoCo's ``mj_geomDistance`` (its address
    ``fn``, on the structs at ``model`` and ``data``: :mod:`mjswarm.kernels.mujoco_c`), the
    drone's geom first, out to ``reach``; ``fromto`` ``(>= R, 6)`` the calls' scratch."""
    for k in range(rows.shape[0]):
        r = rows[k]
        g_drone = kept_geom[r, 1] if flip[r] else kept_geom[r, 0]
        g_other = kept_geom[r, 0] if flip[r] else kept_geom[r, 1]
        ft = fromto[k]
        ft[:] = 0.0
        got = call_geom_distance(
            fn, model, data, np.int32(g_drone), np.int32(g_other), reach, ft.ctypes.data
        )
        _recomputed(r, got, ft, reach, dist, point_drone, point_other, direction)


@_jit
def recomputed_pairs(
    rows: np.ndarray,
    got: np.ndarray,
    fromto: np.ndarray,
    reach: float,
    dist: np.ndarray,
    point_drone: np.ndarray,
    point_other: np.ndarray,
    direction: np.ndarray,
) -> None:
    """The pair rows ``rows`` from distances ``got`` ``(R,)`` and ``fromto`` ``(R, 6)``
    computed by ``mujoco.mj_geomDistance`` from Python (where :func:`exact_pairs` cannot
    call it)."""
    for k in range(rows.shape[0]):
        _recomputed(rows[k], got[k], fromto[k], reach, dist, point_drone, point_other, direction)


@_jit
def pair_rows(out: tuple, k: int, stride: int, reach: float) -> int:  # type: ignore[type-arg]
    """The first ``k`` rows of the pair arrays ``out`` (as :func:`contact_pairs` takes
    them), compacted in place: rows at or beyond
    ``reach`` dropped (a recomputed distance), and of consecutive rows of one drone-thing
    pair (a multi-point manifold) the first at their smallest distance kept (none where it
    is NaN). Returns the rows left."""
    drone, other, dist, point_drone, point_other, direction = out
    left = 0
    j = 0
    while j < k:
        if not dist[j] < reach:
            j += 1
            continue
        key = drone[j] * stride + other[j]
        end = j + 1  # the run of this pair's rows (those beyond the reach left out)
        best = dist[j]
        while end < k and (not dist[end] < reach or drone[end] * stride + other[end] == key):
            if dist[end] < reach:
                best = _min(best, dist[end])
            end += 1
        for i in range(j, end):
            if dist[i] < reach and dist[i] == best:
                drone[left], other[left], dist[left] = drone[i], other[i], dist[i]
                for a in range(3):
                    point_drone[left, a] = point_drone[i, a]
                    point_other[left, a] = point_other[i, a]
                    direction[left, a] = direction[i, a]
                left += 1
                break
        j = end
    return left


@_jit
def end_flags(
    dist: np.ndarray, z_up: np.ndarray, omega: np.ndarray, cos_tilt: float, near_rate2: float
) -> int:
    """What the tick's end must look at: :data:`OVERLAP` (the smallest of ``dist``, NaN
    winning, is negative), :data:`TILTED` (a ``z_up`` below ``cos_tilt``), :data:`NEAR_SPIN`
    (a squared rate ``(w0 w0 + w1 w1) + w2 w2`` above ``near_rate2``); 0: nothing.

    Args:
        dist: ``(K,)`` the exact distances' pairs [m].
        z_up: ``(N,)`` world z of each body z axis.
        omega: ``(N, 3)`` body rates [rad/s].
    """
    flags = 0
    if dist.shape[0]:
        low = dist[0]
        for j in range(1, dist.shape[0]):
            low = _min(low, dist[j])
        if low < 0.0:
            flags |= OVERLAP
    for i in range(z_up.shape[0]):
        if z_up[i] < cos_tilt:
            flags |= TILTED
        w0, w1, w2 = omega[i, 0], omega[i, 1], omega[i, 2]
        if w0 * w0 + w1 * w1 + w2 * w2 > near_rate2:
            flags |= NEAR_SPIN
    return flags


@_jit
def record_tick(
    chunk: tuple,  # type: ignore[type-arg]
    command_row: int,
    state_row: int,
    rotor_speed: np.ndarray,
    wrench: np.ndarray,
    ref_pos: np.ndarray,
    ref_vel: np.ndarray,
    ref_acc: np.ndarray,
    ref_yaw: np.ndarray,
    live: tuple,  # type: ignore[type-arg]
    time: float,
    obstacle_pos: np.ndarray,
    obstacle_vel: np.ndarray,
    target_pos: np.ndarray,
    touched: np.ndarray,
    pair_drone: np.ndarray,
    pair_other: np.ndarray,
    pair_dist: np.ndarray,
) -> None:
    """One tick of the :class:`~mjswarm.io.record.Recorder`, written into its chunk.

    Args:
        chunk: the current chunk's arrays of the base and crash columns, in
            :data:`mjswarm.io.record.FAST_KEYS`' order.
        command_row: the row the tick started from (its command and references go there),
            or -1.
        state_row: the row of the state the tick reached, or -1 (decimated).
        rotor_speed, wrench, ref_pos, ref_vel, ref_acc, ref_yaw: the tick's command and
            references, ``(N, 4)``, ``(N, 4)``, ``(N, 3)`` x 3 and ``(N,)``.
        live: the live read-only views ``pos, quat, vel, omega`` ``(N, 3|4)``, the tick's
            touches ``obstacle, drone, floor`` and ``crashed`` ``(N,)`` bool.
        time, obstacle_pos, obstacle_vel, target_pos: the instant's world.
        touched: ``(3, N)`` bool, the touches since the last state row (or'ed in, cleared
            where a state row is written).
        pair_drone, pair_other, pair_dist: the instant's exact distances (``other`` coded
            as :class:`~mjswarm.world.geometry.Proximity` codes it).
    """
    (t_, pos_, quat_, vel_, omega_, rs_, wr_, rp_, rv_, ra_, ry_) = chunk[:11]
    (op_, ov_, tp_, co_, cd_, cf_, cr_, cl_, fl_) = chunk[11:]
    pos, quat, vel, omega, t_obs, t_drone, t_floor, crashed = live
    n = pos.shape[0]
    if command_row >= 0:
        r = command_row
        for i in range(n):
            for c in range(4):
                rs_[r, i, c] = rotor_speed[i, c]
                wr_[r, i, c] = wrench[i, c]
            for c in range(3):
                rp_[r, i, c] = ref_pos[i, c]
                rv_[r, i, c] = ref_vel[i, c]
                ra_[r, i, c] = ref_acc[i, c]
            ry_[r, i] = ref_yaw[i]
    for i in range(n):
        touched[0, i] |= t_obs[i]
        touched[1, i] |= t_drone[i]
        touched[2, i] |= t_floor[i]
    if state_row < 0:
        return
    r = state_row
    t_[r] = time
    for i in range(n):
        for c in range(3):
            pos_[r, i, c] = pos[i, c]
            vel_[r, i, c] = vel[i, c]
            omega_[r, i, c] = omega[i, c]
        for c in range(4):
            quat_[r, i, c] = quat[i, c]
    m = obstacle_pos.shape[0]
    for j in range(m):
        for c in range(3):
            op_[r, j, c] = obstacle_pos[j, c]
            ov_[r, j, c] = obstacle_vel[j, c]
    for c in range(3):
        tp_[r, c] = target_pos[c]
    for i in range(n):
        co_[r, i] = touched[0, i]
        cd_[r, i] = touched[1, i]
        cf_[r, i] = touched[2, i]
        touched[0, i] = touched[1, i] = touched[2, i] = False
        cr_[r, i] = crashed[i]
        cl_[r, i] = math.inf
        fl_[r, i] = math.inf
    # the nearest obstacle surface and the floor of each drone (``other``: N + j, N + M)
    for k in range(pair_dist.shape[0]):
        o = pair_other[k] - n
        if o < 0:
            continue
        i = pair_drone[k]
        if o < m:
            cl_[r, i] = _min(cl_[r, i], pair_dist[k])
        else:
            fl_[r, i] = _min(fl_[r, i], pair_dist[k])


@_jit
def select_pairs(
    drone: np.ndarray,
    other: np.ndarray,
    dist: np.ndarray,
    point_drone: np.ndarray,
    point_other: np.ndarray,
    direction: np.ndarray,
    lo: int,
    hi: int,
    offset: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The pairs whose ``other`` is in ``[lo, hi)``, in their order, ``offset`` taken off
    their ``other``: copies of the rows of ``drone``, ``other`` ``(K,)``, ``dist`` ``(K,)``
    and ``point_drone``, ``point_other``, ``direction`` ``(K, 3)`` (a boolean mask's
    selection of each, in one pass)."""
    count = 0
    for k in range(other.shape[0]):
        if other[k] >= lo and other[k] < hi:
            count += 1
    d = np.empty(count, drone.dtype)
    o = np.empty(count, other.dtype)
    s = np.empty(count)
    pd = np.empty((count, 3))
    po = np.empty((count, 3))
    u = np.empty((count, 3))
    j = 0
    for k in range(other.shape[0]):
        if other[k] >= lo and other[k] < hi:
            d[j], o[j], s[j] = drone[k], other[k] - offset, dist[k]
            for c in range(3):
                pd[j, c], po[j, c], u[j, c] = point_drone[k, c], point_other[k, c], direction[k, c]
            j += 1
    return d, o, s, pd, po, u
