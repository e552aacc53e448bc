"""The paper planner's tick, compiled (Numba): its one implementation.

:class:`mjswarm.planning.planner.MissionPlanner` keeps its memory (the reference points,
the consensus state) in arrays shaped (worlds, drones, ...) and makes one call of
:func:`paper_tick` per control tick: the dense consensus step of the followers (eqs.
22-23), the leader's goal in its row, the obstacle field on the exact surface distances
of the world's geometry query, the potential field (:func:`mjswarm.kernels.field.
field_velocity`) and the reference update (speed caps, acceleration limit, the tie to the
drones, the lowest altitude), for every world of the leading axis. The planners that
choose their own goals or field (guided) call :func:`advance` for the reference update;
:class:`~mjswarm.planning.consensus.ConsensusPlanner` calls :func:`consensus_step`. The
maths is described in those modules.

The order of the arithmetic:

- a product with a transition or H, ``A @ x``, is a chain of fused multiply-adds in index
  order from zero (:func:`mjswarm.kernels.mpc._fma`), as OpenBLAS's ``dgemm`` sums it on
  x86-64 with FMA; the horizontal transition's product is NumPy's bit for bit, the
  vertical ones (NumPy's ``gemv`` before, which sums in another order) differ from it in
  the last bits;
- a 3-vector's squared norm is ``(x0^2 + x2^2) + x1^2`` (NumPy's ``einsum`` order), and
  ``_min`` / ``_max`` propagate NaN as ``np.minimum`` / ``np.maximum`` do;
- no ``fastmath``: nothing else is fused or reassociated, so a rerun gives the same bits,
  and a world's rows do not depend on the other worlds of the call.

Compilation is cached on disk (``cache=True``; ``NUMBA_CACHE_DIR`` moves it). Numba's
cache follows each function's own file: after an edit of :mod:`mjswarm.kernels.field` or
:mod:`mjswarm.kernels.mpc`, delete this package's ``__pycache__``.
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels.field import (
    IMPROVED,
    OFF,
    _inline,
    _jit,
    _limit_row,
    _max,
    _norm3,
    _surface_term,
    field_velocity,
)
from mjswarm.kernels.mpc import _fma

#: the columns of :func:`paper_tick`'s and :func:`advance`'s ``scalars`` (W, :data:`SCALARS`)
(YAW, YAW_RATE, GOAL_X, GOAL_Y, GOAL_Z, GOAL_VX, GOAL_VY, GOAL_VZ, MAX_DV, DT, MAX_LEAD,
 MIN_ALTITUDE) = range(12)  # fmt: skip
SCALARS = 12
#: the columns of :func:`paper_tick`'s ``flags`` (W, 4)
LEADER, MODE, FLOOR_APART, PAIRS_START = range(4)
FLAGS = 4


@_jit
def _product_into(out: np.ndarray, a: np.ndarray, x: np.ndarray) -> None:
    """``out = a @ x`` for ``a`` (R, C), ``x`` (C, K): fused multiply-adds in index order."""
    for r in range(a.shape[0]):
        for c in range(x.shape[1]):
            s = 0.0
            for q in range(a.shape[1]):
                s = _fma(a[r, q], x[q, c], s)
            out[r, c] = s


@_jit
def _vector_into(out: np.ndarray, a: np.ndarray, x: np.ndarray, sign: float) -> None:
    """``out = sign * (a @ x)`` for ``a`` (R, C), ``x`` (C,), ``sign`` +-1 (exact)."""
    for r in range(a.shape[0]):
        s = 0.0
        for q in range(a.shape[1]):
            s = _fma(a[r, q], x[q], s)
        out[r] = s if sign > 0.0 else -s


@_jit
def _consensus_world(
    out: np.ndarray,
    jerk: np.ndarray,
    xh: np.ndarray,
    xv: np.ndarray,
    phi_h: np.ndarray,
    phi_v: np.ndarray,
    h: np.ndarray,
    gamma: np.ndarray,
    rows: np.ndarray,
    offset: np.ndarray,
    lead: np.ndarray,
) -> None:
    """One world's dense consensus step (:meth:`ConsensusPlanner.step`).

    The state ``xh`` (4F, 2) (the followers' horizontal slot errors and their first three
    derivatives, x-y columns) and ``xv`` (2F,) (the vertical error and its rate) advance in
    place by the transitions ``phi_h`` (4F, 4F) and ``phi_v`` (2F, 2F); the vertical
    acceleration and jerk follow from the law through ``h`` (F, F) and ``gamma`` (2,).
    ``out`` (3, N, 3) receives position, velocity and acceleration, ``jerk`` (N, 3) the
    jerk: ``(lead[d] + offset[d]) + error[d]``, ``lead`` (4, 3) the leader's position,
    velocity, acceleration and jerk, ``offset`` (4, N, 3) the slots' offsets and their
    derivatives; the followers are rows ``rows`` (F,), the others' errors zero.
    """
    f = rows.shape[0]
    n = offset.shape[1]
    new_h = np.empty((xh.shape[0], 2))
    _product_into(new_h, phi_h, xh)
    new_v = np.empty(xv.shape[0])
    _vector_into(new_v, phi_v, xv, 1.0)
    for q in range(xh.shape[0]):
        xh[q, 0], xh[q, 1] = new_h[q, 0], new_h[q, 1]
    for q in range(xv.shape[0]):
        xv[q] = new_v[q]
    g0, g1 = gamma[0], gamma[1]
    tmp = np.empty(f)
    ddez = np.empty(f)
    dddez = np.empty(f)
    for q in range(f):
        tmp[q] = g0 * xv[q] + g1 * xv[f + q]
    _vector_into(ddez, h, tmp, -1.0)
    for q in range(f):
        tmp[q] = g0 * xv[f + q] + g1 * ddez[q]
    _vector_into(dddez, h, tmp, -1.0)
    err = np.zeros((4, n, 3))
    for q in range(f):
        r = rows[q]
        for d in range(4):
            err[d, r, 0] = xh[d * f + q, 0]
            err[d, r, 1] = xh[d * f + q, 1]
        err[0, r, 2] = xv[q]
        err[1, r, 2] = xv[f + q]
        err[2, r, 2] = ddez[q]
        err[3, r, 2] = dddez[q]
    for d in range(4):
        for i in range(n):
            for k in range(3):
                value = (lead[d, k] + offset[d, i, k]) + err[d, i, k]
                if d < 3:
                    out[d, i, k] = value
                else:
                    jerk[i, k] = value


# fmt: off
@_jit
def consensus_step(jerk: np.ndarray, xh: np.ndarray, xv: np.ndarray, phi_h: np.ndarray,
                   phi_v: np.ndarray, h: np.ndarray, gamma: np.ndarray, rows: np.ndarray,
                   offset: np.ndarray, lead: np.ndarray) -> np.ndarray:
    # fmt: on
    """The dense consensus step of W worlds: ``(3, W, N, 3)`` position, velocity, acceleration.

    Every argument has the worlds first: ``jerk`` (W, N, 3) written, ``xh`` (W, 4F, 2) and
    ``xv`` (W, 2F) advanced in place, ``phi_h`` (W, 4F, 4F), ``phi_v`` (W, 2F, 2F), ``h``
    (W, F, F), ``gamma`` (W, 2), ``rows`` (W, F), ``offset`` (W, 4, N, 3), ``lead`` (W, 4,
    3); see :func:`_consensus_world`.
    """
    w_count, n = jerk.shape[0], jerk.shape[1]
    out = np.empty((3, w_count, n, 3))
    for w in range(w_count):
        _consensus_world(
            out[:, w], jerk[w], xh[w], xv[w], phi_h[w], phi_v[w], h[w], gamma[w], rows[w],
            offset[w], lead[w],
        )  # fmt: skip
    return out


@_jit
def _advance_world(
    out: np.ndarray,
    ref_pos: np.ndarray,
    ref_vel: np.ndarray,
    ref_acc: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    v_des: np.ndarray,
    cap: np.ndarray,
    scalars: np.ndarray,
) -> None:
    """One world's reference update from the field's desired velocity ``v_des`` (N, 3).

    The desired velocity is capped per drone (``cap`` (N,) [m/s]); the reference velocity
    moves towards it by at most ``MAX_DV`` (``max_acc dt``) [m/s] and the reference point
    by the new velocity over ``DT``; a reference more than ``MAX_LEAD`` from its drone
    (``pos``) is put back at that distance, moving with the drone (``vel``, capped), and
    one below ``MIN_ALTITUDE`` is raised to it, not descending. ``ref_pos``, ``ref_vel``,
    ``ref_acc`` (N, 3) are updated in place; ``out`` (3, N, 3) receives copies.
    """
    max_dv, dt = scalars[MAX_DV], scalars[DT]
    max_lead, low = scalars[MAX_LEAD], scalars[MIN_ALTITUDE]
    for i in range(ref_pos.shape[0]):
        d0, d1, d2 = _limit_row(v_des[i, 0], v_des[i, 1], v_des[i, 2], cap[i])
        a0, a1, a2 = _limit_row(d0 - ref_vel[i, 0], d1 - ref_vel[i, 1], d2 - ref_vel[i, 2], max_dv)
        v0, v1, v2 = ref_vel[i, 0] + a0, ref_vel[i, 1] + a1, ref_vel[i, 2] + a2
        a0, a1, a2 = a0 / dt, a1 / dt, a2 / dt
        p0, p1, p2 = ref_pos[i, 0] + v0 * dt, ref_pos[i, 1] + v1 * dt, ref_pos[i, 2] + v2 * dt
        l0, l1, l2 = p0 - pos[i, 0], p1 - pos[i, 1], p2 - pos[i, 2]
        dist = _norm3(l0, l1, l2)
        if dist > max_lead:  # tied to the drone: at most max_lead ahead, moving with it
            scale = max_lead / dist
            p0, p1, p2 = pos[i, 0] + l0 * scale, pos[i, 1] + l1 * scale, pos[i, 2] + l2 * scale
            v0, v1, v2 = _limit_row(vel[i, 0], vel[i, 1], vel[i, 2], cap[i])
            a0, a1, a2 = 0.0, 0.0, 0.0
        if p2 < low:
            p2 = low
            v2 = _max(v2, 0.0)
            a2 = _max(a2, 0.0)
        ref_pos[i, 0], ref_pos[i, 1], ref_pos[i, 2] = p0, p1, p2
        ref_vel[i, 0], ref_vel[i, 1], ref_vel[i, 2] = v0, v1, v2
        ref_acc[i, 0], ref_acc[i, 1], ref_acc[i, 2] = a0, a1, a2
        for k in range(3):
            out[0, i, k] = ref_pos[i, k]
            out[1, i, k] = ref_vel[i, k]
            out[2, i, k] = ref_acc[i, k]


@_inline
def _headings(yaws: np.ndarray, scalars: np.ndarray) -> None:
    """``yaws`` (2, N): every drone's reference heading and its rate, the leader's."""
    for i in range(yaws.shape[1]):
        yaws[0, i] = scalars[YAW]
        yaws[1, i] = scalars[YAW_RATE]


# fmt: off
@_jit
def advance(ref_pos: np.ndarray, ref_vel: np.ndarray, ref_acc: np.ndarray, pos: np.ndarray,
            vel: np.ndarray, v_des: np.ndarray, cap: np.ndarray,
            scalars: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # fmt: on
    """The reference update of W worlds (:func:`_advance_world`) and the headings.

    ``ref_pos``, ``ref_vel``, ``ref_acc``, ``pos``, ``vel``, ``v_des`` (W, N, 3), ``cap``
    (W, N), ``scalars`` (W, :data:`SCALARS`). Returns ``(3, W, N, 3)`` the new reference
    position, velocity, acceleration (copies) and ``(2, W, N)`` heading and rate.
    """
    w_count, n = ref_pos.shape[0], ref_pos.shape[1]
    out = np.empty((3, w_count, n, 3))
    yaws = np.empty((2, w_count, n))
    for w in range(w_count):
        _advance_world(
            out[:, w], ref_pos[w], ref_vel[w], ref_acc[w], pos[w], vel[w], v_des[w], cap[w],
            scalars[w],
        )  # fmt: skip
        _headings(yaws[:, w], scalars[w])
    return out, yaws


@_jit
def _surfaces_world(
    grad: np.ndarray,
    p: np.ndarray,
    vel: np.ndarray,
    at: np.ndarray,
    lo: int,
    hi: int,
    drone: np.ndarray,
    other: np.ndarray,
    dist: np.ndarray,
    direction: np.ndarray,
    point: np.ndarray,
    obstacle_vel: np.ndarray,
    inset: np.ndarray,
    improved: bool,
    floor_apart: bool,
    k: np.ndarray,
    k_floor: np.ndarray,
) -> None:
    """The surface field of one world's pairs ``lo:hi`` into ``grad`` (N, 3).

    The pairs are the geometry query's (``other`` coded as in
    :class:`mjswarm.world.geometry.Proximity`: ``N + j`` obstacle ``j``, ``N + M`` the
    floor; the drone pairs are skipped); an obstacle's surface moves with the obstacle
    (``obstacle_vel`` (M, 3)) and is seen through its ``inset`` (M,), the floor is a plane.
    With ``floor_apart`` the floor's pairs take the gains ``k_floor`` and their sum is
    added to the obstacles' at the end, else every pair adds in pair order with ``k``.
    """
    n, m = p.shape[0], obstacle_vel.shape[0]
    floor = np.zeros((n, 3))
    for q in range(lo, hi):
        j = other[q] - n
        if j < 0 or j > m:
            continue
        i = drone[q]
        if i < 0 or i >= n:
            raise IndexError("surface pair's drone index out of range")
        solid = j < m
        sv0, sv1, sv2, ell = 0.0, 0.0, 0.0, 0.0
        if solid:
            sv0, sv1, sv2 = obstacle_vel[j, 0], obstacle_vel[j, 1], obstacle_vel[j, 2]
            ell = inset[j]
        apart = floor_apart and not solid
        _, t0, t1, t2 = _surface_term(
            p, vel, at, i, dist[q], direction[q, 0], direction[q, 1], direction[q, 2],
            point[q, 0], point[q, 1], point[q, 2], sv0, sv1, sv2, ell, improved,
            k_floor if apart else k,
        )  # fmt: skip
        sums = floor if apart else grad
        sums[i, 0] += t0
        sums[i, 1] += t1
        sums[i, 2] += t2
    if floor_apart:
        for i in range(n):
            for c in range(3):
                grad[i, c] = grad[i, c] + floor[i, c]


# fmt: off
@_jit
def surface_pairs(p: np.ndarray, vel: np.ndarray, at: np.ndarray, drone: np.ndarray,
                  other: np.ndarray, dist: np.ndarray, direction: np.ndarray, point: np.ndarray,
                  obstacle_vel: np.ndarray, inset: np.ndarray, improved: bool, floor_apart: bool,
                  k: np.ndarray, k_floor: np.ndarray) -> np.ndarray:
    # fmt: on
    """The surface field ``(N, 3)`` of one world's geometry-query pairs (:func:`_surfaces_world`)
    at the points ``p`` (N, 3) moving at ``vel``, the drones at ``at``."""
    grad = np.zeros((p.shape[0], 3))
    _surfaces_world(
        grad, p, vel, at, 0, drone.shape[0], drone, other, dist, direction, point, obstacle_vel,
        inset, improved, floor_apart, k, k_floor,
    )  # fmt: skip
    return grad


# fmt: off
@_jit
def paper_tick(ref_pos: np.ndarray, ref_vel: np.ndarray, ref_acc: np.ndarray, jerk: np.ndarray,
               xh: np.ndarray, xv: np.ndarray, phi_h: np.ndarray, phi_v: np.ndarray,
               h: np.ndarray, gamma: np.ndarray, rows: np.ndarray, offset: np.ndarray,
               pos: np.ndarray, vel: np.ndarray, drone: np.ndarray, other: np.ndarray,
               dist: np.ndarray, direction: np.ndarray, point: np.ndarray,
               obstacle_vel: np.ndarray, inset: np.ndarray, cap: np.ndarray, gains: np.ndarray,
               floor_gains: np.ndarray, scalars: np.ndarray,
               flags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # fmt: on
    """The paper planner's whole tick for W worlds of N drones.

    Per world ``w`` (every array has the worlds first):

    1. the followers' consensus references from the leader's reference point of the last
       tick (``ref_pos``, ``ref_vel``, ``ref_acc`` at row ``flags[w, LEADER]``, jerk zero):
       :func:`_consensus_world` with ``jerk`` (W, N, 3), ``xh`` (W, 4F, 2), ``xv`` (W, 2F),
       ``phi_h``, ``phi_v``, ``h``, ``gamma``, ``rows`` (W, F), ``offset`` (W, 4, N, 3);
       the leader's goal is ``scalars[w, GOAL_X:GOAL_VZ + 1]``;
    2. the surface field at the reference points (:func:`_surfaces_world`) from the pairs
       ``drone``, ``other``, ``dist`` (K,), ``direction``, ``point`` (K, 3) measured with
       the drones at ``pos`` (W, N, 3), world ``w``'s pairs from ``flags[w, PAIRS_START]``
       to the next world's start (the last world's to K), ``obstacle_vel`` (W, M, 3),
       ``inset`` (W, M);
    3. the desired velocity of :func:`~mjswarm.kernels.field.field_velocity` (field mode
       ``flags[w, MODE]``, all drone pairs, gains ``gains`` (W, 15), the floor's
       ``floor_gains`` where ``flags[w, FLOOR_APART]``);
    4. the reference update (:func:`_advance_world`, caps ``cap`` (W, N), drones' ``vel``).

    Returns ``(3, W, N, 3)`` the new reference position, velocity and acceleration
    (copies) and ``(2, W, N)`` the heading and its rate.
    """
    w_count, n = ref_pos.shape[0], ref_pos.shape[1]
    out = np.empty((3, w_count, n, 3))
    yaws = np.empty((2, w_count, n))
    none_i = np.zeros(0, dtype=np.intp)
    none_p = np.zeros((0, 3))
    none_r = np.zeros(0)
    lead = np.zeros((4, 3))
    goals = np.empty((3, n, 3))
    for w in range(w_count):
        sc, fl = scalars[w], flags[w]
        leader, mode = fl[LEADER], fl[MODE]
        for k in range(3):
            lead[0, k] = ref_pos[w, leader, k]
            lead[1, k] = ref_vel[w, leader, k]
            lead[2, k] = ref_acc[w, leader, k]
        _consensus_world(
            goals, jerk[w], xh[w], xv[w], phi_h[w], phi_v[w], h[w], gamma[w], rows[w],
            offset[w], lead,
        )  # fmt: skip
        for k in range(3):
            goals[0, leader, k] = sc[GOAL_X + k]
            goals[1, leader, k] = sc[GOAL_VX + k]
        surf = np.zeros((n, 3))
        if mode != OFF:
            lo = fl[PAIRS_START]
            hi = flags[w + 1, PAIRS_START] if w + 1 < w_count else drone.shape[0]
            _surfaces_world(
                surf, ref_pos[w], ref_vel[w], pos[w], lo, hi, drone, other, dist, direction,
                point, obstacle_vel[w], inset[w], mode == IMPROVED, fl[FLOOR_APART] != 0,
                gains[w], floor_gains[w],
            )  # fmt: skip
        v_des = field_velocity(
            ref_pos[w], ref_vel[w], goals[0], goals[1], none_p, none_p, none_r, none_i, none_i,
            True, none_i, none_i, True, surf, mode != OFF, mode, True, gains[w],
        )  # fmt: skip
        _advance_world(
            out[:, w], ref_pos[w], ref_vel[w], ref_acc[w], pos[w], vel[w], v_des, cap[w], sc
        )
        _headings(yaws[:, w], sc)
    return out, yaws


__all__ = ["FLAGS", "SCALARS", "advance", "consensus_step", "paper_tick", "surface_pairs"]
