"""The safety filter's rows, compiled (Numba): the barrier's bound and every drone's rows
of one instant (:mod:`mjswarm.planning.safety`, which describes the maths).

The arithmetic is NumPy's, in NumPy's order: a 3-vector's
dot product ``(x0 y0 + x2 y2) + x1 y1`` (``np.einsum``), ``np.sign`` (``+0`` at zero, NaN
kept), ``np.minimum`` / ``np.maximum`` with NaN winning, no ``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max, _min, _norm3
from mjswarm.kernels.mpc import _dot3


@_inline
def _bound(dist: float, rate: float, margin: float, a: float, gain: float, lead: float) -> float:
    """One pair's ``beta`` (:func:`mjswarm.planning.safety.barrier_rows`)."""
    gap = dist + lead * rate - margin
    if gap > 0.0:
        sign = 1.0
    elif gap < 0.0:
        sign = -1.0
    elif gap == 0.0:
        sign = 0.0
    else:
        sign = gap
    r = sign * math.sqrt(2.0 * a * abs(gap))
    h = r + rate
    mag = abs(r)
    den = _max(mag + lead * a, 1e-12)
    return _min((-gain * h * mag - a * rate) / den, a)


@_jit
def barrier_rows(
    dist: np.ndarray,
    rate: np.ndarray,
    margin: np.ndarray,
    braking: np.ndarray,
    gain: float,
    lead: float,
) -> np.ndarray:
    """``(P,)`` each pair's bound ``beta`` [m/s^2] from its distance ``dist``, rate
    ``rate``, margin ``margin`` and braking ``braking`` (each ``(P,)``)."""
    out = np.empty(dist.shape[0])
    for p in range(dist.shape[0]):
        out[p] = _bound(dist[p], rate[p], margin[p], braking[p], gain, lead)
    return out


@_jit
def rows(
    n: int,
    vel: np.ndarray,
    pos: np.ndarray,
    radius: np.ndarray,
    s_dist: np.ndarray,
    s_drone: np.ndarray,
    s_other: np.ndarray,
    s_dir: np.ndarray,
    ob_vel: np.ndarray,
    d_dist: np.ndarray,
    d_drone: np.ndarray,
    d_other: np.ndarray,
    d_dir: np.ndarray,
    settings: np.ndarray,
    any_heading: bool,
    spheres: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Every drone's rows ``n . a >= beta`` of one instant, ``(N, K, 3)`` normals and
    ``(N, K)`` bounds (``-inf`` padded), each drone's in this order: its surfaces', then
    the pairs where it comes first, then those where it comes second.

    Args:
        n: the drones; vel, pos: ``(N, 3)`` their velocities [m/s] and positions [m];
            radius: ``(N,)`` their collision radii [m] (with ``spheres``).
        s_dist, s_drone, s_other, s_dir: the surface pairs (distance [m], drone, thing,
            unit direction ``(P, 3)`` from the drone), things below ``len(ob_vel)``
            obstacles of velocities ``ob_vel`` ``(M, 3)`` [m/s], the others still.
        d_dist, d_drone, d_other, d_dir: the drone pairs, likewise.
        settings: ``(margin, drone_margin, max_acc, gain, sensing_range, lead)``.
        any_heading: a moving obstacle's rate is the one it would have heading at the drone.
        spheres: two drones keep out of each other's collision sphere as well.
    """
    margin, drone_margin, max_acc, gain, reach, lead = (
        settings[0], settings[1], settings[2], settings[3], settings[4], settings[5]
    )  # fmt: skip
    m = ob_vel.shape[0]
    turn = False
    if any_heading:
        for p in range(s_dist.shape[0]):
            if s_dist[p] <= reach and s_other[p] < m:
                turn = True
                break
    count = np.zeros(n, np.int64)
    # surfaces: (drone, -direction, beta)
    ps = s_dist.shape[0]
    s_beta = np.empty(ps)
    for p in range(ps):
        if not s_dist[p] <= reach:
            continue
        i = s_drone[p]
        o = s_other[p]
        v0 = v1 = v2 = 0.0
        if o < m:
            v0, v1, v2 = ob_vel[o, 0], ob_vel[o, 1], ob_vel[o, 2]
        n0, n1, n2 = s_dir[p, 0], s_dir[p, 1], s_dir[p, 2]
        rate = _dot3(n0, n1, n2, v0 - vel[i, 0], v1 - vel[i, 1], v2 - vel[i, 2])
        if turn:
            rate = rate - (_norm3(v0, v1, v2) + _dot3(n0, n1, n2, v0, v1, v2))
        s_beta[p] = _bound(s_dist[p], rate, margin, max_acc, gain, lead)
        count[i] += 1
    # drones: the nearer of the shapes and the spheres; both ends, each half the bound
    pd = d_dist.shape[0]
    dist = np.empty(pd)
    unit = np.empty((pd, 3))
    d_beta = np.empty(pd)
    for p in range(pd):
        i, j = d_drone[p], d_other[p]
        dist[p] = d_dist[p]
        unit[p, 0], unit[p, 1], unit[p, 2] = d_dir[p, 0], d_dir[p, 1], d_dir[p, 2]
        if spheres:
            g0, g1, g2 = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
            centre = _norm3(g0, g1, g2)
            sphere = centre - radius[i] - radius[j]
            if sphere < d_dist[p] and centre > 1e-9:
                dist[p] = sphere
                c = _max(centre, 1e-9)
                unit[p, 0], unit[p, 1], unit[p, 2] = g0 / c, g1 / c, g2 / c
        if not dist[p] <= reach:
            continue
        rate = _dot3(unit[p, 0], unit[p, 1], unit[p, 2], vel[j, 0] - vel[i, 0],
                     vel[j, 1] - vel[i, 1], vel[j, 2] - vel[i, 2])  # fmt: skip
        d_beta[p] = 0.5 * _bound(dist[p], rate, drone_margin, 2.0 * max_acc, gain, lead)
        count[i] += 1
    for p in range(pd):
        if dist[p] <= reach:
            count[d_other[p]] += 1
    k = 0
    for i in range(n):
        k = max(k, count[i])
    normals = np.zeros((n, k, 3))
    bounds = np.full((n, k), -np.inf)
    fill = np.zeros(n, np.int64)
    for p in range(ps):
        if s_dist[p] <= reach:
            i = s_drone[p]
            q = fill[i]
            for a in range(3):
                normals[i, q, a] = -s_dir[p, a]
            bounds[i, q] = s_beta[p]
            fill[i] = q + 1
    for side in range(2):
        for p in range(pd):
            if dist[p] <= reach:
                i = d_drone[p] if side == 0 else d_other[p]
                q = fill[i]
                for a in range(3):
                    normals[i, q, a] = -unit[p, a] if side == 0 else unit[p, a]
                bounds[i, q] = d_beta[p]
                fill[i] = q + 1
    return normals, bounds


@_jit
def violations(
    normals: np.ndarray, acc: np.ndarray, bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each row's slack ``n . a - beta`` ``(N, K)`` at the commands ``acc`` ``(N, 3)``
    (rows ``normals`` ``(N, K, 3)``, ``bounds`` ``(N, K)``), and ``(N,)`` whether a drone's
    command violates one by more than ``1e-12 (1 + max |beta|)`` (finite bounds)."""
    n, k = bounds.shape
    top = 0.0
    for i in range(n):
        for q in range(k):
            b = bounds[i, q]
            if abs(b) < np.inf:
                top = max(top, abs(b))
    tol = 1e-12 * (1.0 + top)
    slack = np.empty((n, k))
    bad = np.zeros(n, np.bool_)
    for i in range(n):
        a0, a1, a2 = acc[i, 0], acc[i, 1], acc[i, 2]
        for q in range(k):
            s = _dot3(normals[i, q, 0], normals[i, q, 1], normals[i, q, 2], a0, a1, a2)
            s = s - bounds[i, q]
            slack[i, q] = s
            if s < -tol:
                bad[i] = True
    return slack, bad


@_jit
def first_projection(
    normals: np.ndarray,
    bounds: np.ndarray,
    slack0: np.ndarray,
    acc: np.ndarray,
    limit: np.ndarray,
    bad: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, int, np.ndarray]:
    """The common case of :func:`mjswarm.control.filter.apply_constraints` for the drones
    ``bad`` ``(M,)`` whose commands violate a row: each command moved onto its most
    violated plane, and what the active-set rounds need.

    Args:
        normals, bounds: ``(N, K, 3)``, ``(N, K)`` the rows; slack0: ``(N, K)`` their slack
            at the commands ``acc`` ``(N, 3)`` [m/s^2]; limit: ``(N,)`` [m/s^2].

    Returns:
        ``(out (M, 3), radius (M,), length (M, K), bb (M, K), score (M, K), eps, rows_max,
        todo (M,))``: the moved commands, the balls' radii, the rows' normal lengths,
        their bounds with those the ball implies at ``-inf``, each row's slack per unit
        normal (``inf`` for unused rows), the tolerance, the most rows in use of a drone,
        and which drones' moved commands miss a row or the ball.
    """
    mb = bad.shape[0]
    k = bounds.shape[1]
    out = np.empty((mb, 3))
    radius = np.empty(mb)
    length = np.empty((mb, k))
    bb = np.empty((mb, k))
    score = np.empty((mb, k))
    unit = np.empty((mb, k))  # each row's slack per unit normal
    top_a = -np.inf  # np.abs(a0b).max()
    top_b = -np.inf  # np.abs(where(finite, bb, 0)).max()
    rows_max = 0
    for m in range(mb):
        i = bad[m]
        a0, a1, a2 = acc[i, 0], acc[i, 1], acc[i, 2]
        radius[m] = _max(limit[i], _norm3(a0, a1, a2))
        top_a = _max(_max(_max(top_a, abs(a0)), abs(a1)), abs(a2))
        rows = 0
        for q in range(k):
            n0, n1, n2 = normals[i, q, 0], normals[i, q, 1], normals[i, q, 2]
            length[m, q] = _norm3(n0, n1, n2)
            b = bounds[i, q]
            if b <= -radius[m] * length[m, q]:
                b = -np.inf
            bb[m, q] = b
            finite = abs(b) < np.inf
            unit[m, q] = slack0[i, q] / _max(length[m, q], 1e-300)
            score[m, q] = unit[m, q] if finite else np.inf
            top_b = _max(top_b, abs(b) if finite else 0.0)
            rows += finite
        rows_max = max(rows_max, rows)
    eps = 1e-9 * (1.0 + top_a + top_b)
    todo = np.zeros(mb, np.bool_)
    for m in range(mb):
        i = bad[m]
        # np.argmin: the first least (the first NaN)
        f = 0
        for q in range(k):
            if score[m, q] != score[m, q]:
                f = q
                break
            if score[m, q] < score[m, f]:
                f = q
        scale = unit[m, f] / length[m, f]
        for a in range(3):
            out[m, a] = acc[i, a] - scale * normals[i, f, a]
        o0, o1, o2 = out[m, 0], out[m, 1], out[m, 2]
        grown = radius[m] * (1.0 + 1e-12)
        ok = _dot3(o0, o1, o2, o0, o1, o2) <= grown * grown
        for q in range(k):
            n0, n1, n2 = normals[i, q, 0], normals[i, q, 1], normals[i, q, 2]
            s = _dot3(n0, n1, n2, o0, o1, o2) - bb[m, q]
            if not s >= -eps * length[m, q]:
                ok = False
        todo[m] = not ok
    return out, radius, length, bb, score, eps, rows_max, todo


@_inline
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple:  # type: ignore[type-arg]
    """``np.cross`` of two 3-vectors (each component a product less a product)."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_inline
def _pair(gram: np.ndarray, valid: np.ndarray, i: int, u: int, v: int) -> tuple:  # type: ignore[type-arg]
    """Drone ``i``'s rows ``u`` and ``v``: their normals' dot product, ``1 -`` its square
    (1 where the pair is no candidate) and whether it is one (both rows in use, not
    parallel)."""
    g12 = gram[i, u, v]
    pdet = 1.0 - g12 * g12
    ok = valid[i, u] and valid[i, v] and pdet > 1e-10
    return g12, (pdet if ok else 1.0), ok


@_inline
def _takes(held: int, held_value: float, value: float) -> bool:
    """Whether ``value`` takes the place of the candidate ``held`` (-1: none yet) of
    ``held_value``, as ``np.argmin`` picks: the first least, the first NaN (negate both
    for ``np.argmax``)."""
    return held < 0 or (held_value == held_value and (value != value or value < held_value))


@_jit
def nearest_candidates(
    a0: np.ndarray,
    unit: np.ndarray,
    bu: np.ndarray,
    valid: np.ndarray,
    gram: np.ndarray,
    r: np.ndarray,
    finite_r: np.ndarray,
    scale: np.ndarray,
    pair: np.ndarray,
    tri: np.ndarray,
    tol_rel: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The candidates of :func:`mjswarm.control.filter.project_acceleration` and the pick
    among them, drone by drone, in its order and arithmetic (``np.einsum``'s dot products,
    ``np.cross``, ``np.argmin`` / ``np.argmax``: the first least or greatest, the first
    NaN), from its unit normals ``unit`` ``(N, K, 3)``, bounds ``bu`` ``(N, K)``, the rows
    in use ``valid``, their Gram matrices ``gram`` ``(N, K, K)`` (NumPy's product), the
    balls' radii ``r`` (0 where ``finite_r`` is false) and the problems' scales ``scale``
    ``(N,)``; ``pair`` and ``tri`` the row combinations of two and three.

    Returns:
        ``(out (N, 3), feasible (N,), clash (N,))``: the picked candidate, whether it
        meets every row and the ball, and whether no candidate of the planes alone meets
        every row (the caller refines those by least squares).
    """
    n, k = bu.shape
    out = np.empty((n, 3))
    feasible = np.zeros(n, np.bool_)
    clash = np.zeros(n, np.bool_)
    c2 = pair.shape[0]
    c3 = tri.shape[0]
    n_free = 1 + k + c2 + c3
    total = n_free + 1 + k + c2
    d0 = np.empty(k)
    x = np.empty(3)
    best_x = np.empty(3)
    rel_x = np.empty(3)
    least_x = np.empty(3)
    for i in range(n):
        a_0, a_1, a_2 = a0[i, 0], a0[i, 1], a0[i, 2]
        tol = tol_rel * scale[i]
        ri = r[i]
        fr = finite_r[i]
        for q in range(k):
            d0[q] = _dot3(unit[i, q, 0], unit[i, q, 1], unit[i, q, 2], a_0, a_1, a_2)
        best_v = np.inf
        best_c = -1
        rel_v = np.inf
        rel_c = -1
        least_v = -np.inf
        least_c = -1
        any_ok = False
        any_planes = False
        for c in range(total):
            ok = True
            if c == 0:  # the command itself
                x[0], x[1], x[2] = a_0, a_1, a_2
            elif c < 1 + k:  # onto one plane
                q = c - 1
                ok = valid[i, q]
                s = bu[i, q] - d0[q]
                for j in range(3):
                    x[j] = a0[i, j] + s * unit[i, q, j]
            elif c < 1 + k + c2:  # onto two planes
                p = c - 1 - k
                u, v = pair[p, 0], pair[p, 1]
                g12, pdet, ok = _pair(gram, valid, i, u, v)
                r0, r1 = bu[i, u] - d0[u], bu[i, v] - d0[v]
                lam0 = (r0 - g12 * r1) / pdet
                lam1 = (r1 - g12 * r0) / pdet
                for j in range(3):
                    x[j] = (a0[i, j] + lam0 * unit[i, u, j]) + lam1 * unit[i, v, j]
            elif c < n_free:  # the common point of three planes
                t = c - 1 - k - c2
                u, v, w = tri[t, 0], tri[t, 1], tri[t, 2]
                jl = _cross(unit[i, v, 0], unit[i, v, 1], unit[i, v, 2],
                            unit[i, w, 0], unit[i, w, 1], unit[i, w, 2])  # fmt: skip
                li = _cross(unit[i, w, 0], unit[i, w, 1], unit[i, w, 2],
                            unit[i, u, 0], unit[i, u, 1], unit[i, u, 2])  # fmt: skip
                ij = _cross(unit[i, u, 0], unit[i, u, 1], unit[i, u, 2],
                            unit[i, v, 0], unit[i, v, 1], unit[i, v, 2])  # fmt: skip
                tdet = _dot3(unit[i, u, 0], unit[i, u, 1], unit[i, u, 2], jl[0], jl[1], jl[2])
                ok = valid[i, u] and valid[i, v] and valid[i, w] and abs(tdet) > 1e-9
                if not ok:
                    tdet = 1.0
                bu_u, bu_v, bu_w = bu[i, u], bu[i, v], bu[i, w]
                x[0] = ((bu_u * jl[0] + bu_v * li[0]) + bu_w * ij[0]) / tdet
                x[1] = ((bu_u * jl[1] + bu_v * li[1]) + bu_w * ij[1]) / tdet
                x[2] = ((bu_u * jl[2] + bu_v * li[2]) + bu_w * ij[2]) / tdet
            elif c == n_free:  # the sphere
                length = math.sqrt(_dot3(a_0, a_1, a_2, a_0, a_1, a_2))
                ok = fr and length > 1e-300
                f = ri / _max(length, 1e-300)
                x[0], x[1], x[2] = f * a_0, f * a_1, f * a_2
            elif c < n_free + 1 + k:  # the circle where a plane cuts the sphere
                q = c - n_free - 1
                b = bu[i, q]
                rho2 = ri * ri - b * b
                u0 = a_0 - d0[q] * unit[i, q, 0]
                u1 = a_1 - d0[q] * unit[i, q, 1]
                u2 = a_2 - d0[q] * unit[i, q, 2]
                u_len = math.sqrt(_dot3(u0, u1, u2, u0, u1, u2))
                ok = valid[i, q] and fr and rho2 >= 0.0 and u_len > 1e-300
                den = _max(u_len, 1e-300)
                h = math.sqrt(_max(rho2, 0.0))
                x[0] = b * unit[i, q, 0] + h * (u0 / den)
                x[1] = b * unit[i, q, 1] + h * (u1 / den)
                x[2] = b * unit[i, q, 2] + h * (u2 / den)
            else:  # where two planes' line pierces the sphere
                p = c - n_free - 1 - k
                u, v = pair[p, 0], pair[p, 1]
                g12, pdet, pok = _pair(gram, valid, i, u, v)
                pb0, pb1 = bu[i, u], bu[i, v]
                m0 = (pb0 - g12 * pb1) / pdet
                m1 = (pb1 - g12 * pb0) / pdet
                f0 = m0 * unit[i, u, 0] + m1 * unit[i, v, 0]
                f1 = m0 * unit[i, u, 1] + m1 * unit[i, v, 1]
                f2 = m0 * unit[i, u, 2] + m1 * unit[i, v, 2]
                w0, w1, w2 = _cross(unit[i, u, 0], unit[i, u, 1], unit[i, u, 2],
                                    unit[i, v, 0], unit[i, v, 1], unit[i, v, 2])  # fmt: skip
                wl = math.sqrt(_max(_dot3(w0, w1, w2, w0, w1, w2), 1e-300))
                w0, w1, w2 = w0 / wl, w1 / wl, w2 / wl
                t2 = ri * ri - _dot3(f0, f1, f2, f0, f1, f2)
                side = 1.0 if _dot3(w0, w1, w2, a_0, a_1, a_2) >= 0.0 else -1.0
                ok = pok and fr and t2 >= 0.0
                h = side * math.sqrt(_max(t2, 0.0))
                x[0], x[1], x[2] = f0 + h * w0, f1 + h * w1, f2 + h * w2
            # the candidate's largest violation (negated), size and distance to a0
            worst = np.inf
            for q in range(k):
                s = x[0] * unit[i, q, 0] + x[1] * unit[i, q, 1]
                s += x[2] * unit[i, q, 2]
                s -= bu[i, q] if valid[i, q] else -np.inf
                worst = _min(worst, s)
            planes_ok = ok and worst >= -tol
            size = math.sqrt(_dot3(x[0], x[1], x[2], x[0], x[1], x[2]))
            ball_ok = (not fr) or size <= ri * (1.0 + 1e-9) + tol
            e0, e1, e2 = x[0] - a_0, x[1] - a_1, x[2] - a_2
            dist = _dot3(e0, e1, e2, e0, e1, e2)
            both = planes_ok and ball_ok
            any_ok = any_ok or both
            v_best = dist if both else np.inf
            if _takes(best_c, best_v, v_best):
                best_c, best_v = c, v_best
                best_x[:] = x
            if c < n_free:
                any_planes = any_planes or planes_ok
                v_rel = dist if planes_ok else np.inf
                if _takes(rel_c, rel_v, v_rel):
                    rel_c, rel_v = c, v_rel
                    rel_x[:] = x
                v_least = worst if ok else -np.inf
                if _takes(least_c, -least_v, -v_least):  # np.argmax: the first greatest
                    least_c, least_v = c, v_least
                    least_x[:] = x
        feasible[i] = any_ok
        clash[i] = not any_planes
        if any_ok:
            out[i] = best_x
        elif any_planes:
            out[i] = rel_x
        else:
            out[i] = least_x
    return out, feasible, clash
