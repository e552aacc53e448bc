"""The compiled kernels (Numba). Imported only through :func:`mjswarm.kernels.active`.

Each function repeats the arithmetic of its NumPy reference operation by operation, in
the reference's order: sums run in index order from their first term (as NumPy reduces
along an axis), a vector's squared norm is ``(x0^2 + x2^2) + x1^2`` (the order NumPy's
``einsum("...k,...k->...")`` adds three terms in, on x86-64), ``np.minimum`` and
``np.maximum`` propagate NaN (:func:`_min`, :func:`_max`), and no ``fastmath``: the
compiler neither reassociates nor fuses a product and a sum. Matrix products, whose
order is the BLAS library's, stay in NumPy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: compiled once per signature and cached on disk; no bounds checks (the callers check)
_jit = njit(cache=True, nogil=True, boundscheck=False)


@_jit
def _min(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@_jit
def _max(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@_jit
def _norm3(x0: float, x1: float, x2: float) -> float:
    """``np.sqrt(np.einsum("...k,...k->...", x, x))`` of one 3-vector."""
    return math.sqrt((x0 * x0 + x2 * x2) + x1 * x1)


@_jit
def _slope(s: float, gain: float, x0: float, inv_x0: float, eps: float) -> float:
    """``_khatib_slope`` of :mod:`mjswarm.planning.avoidance` at one clearance."""
    sc = _max(s, eps)
    inv = 1.0 / sc - inv_x0
    du = (-gain) * inv / (sc * sc)
    return du if s < x0 else 0.0


@_jit
def _limit_rows(x: np.ndarray, max_speed: float) -> None:
    """``limit_speed(x, max_speed)`` in place, x of shape (N, 3)."""
    for i in range(x.shape[0]):
        n = _norm3(x[i, 0], x[i, 1], x[i, 2])
        scale = 1.0
        if n > max_speed:
            scale = max_speed / (n if n > 0.0 else 1.0)
        for k in range(3):
            x[i, k] = x[i, k] * scale


@_jit
def apf_dense(
    p: np.ndarray,
    v: np.ndarray,
    goal: np.ndarray,
    goal_vel: np.ndarray,
    o: np.ndarray,
    ov: np.ndarray,
    obs_radius: np.ndarray,
    surf: np.ndarray,
    improved: bool,
    has_surf: bool,
    drone_radius: float,
    two_r: float,
    k_att: float,
    max_speed: float,
    k_rep: float,
    x0: float,
    inv_x0: float,
    eps: float,
    margin: float,
    k_v: float,
    c_max: float,
    k_agent: float,
    x0a: float,
    inv_x0a: float,
    tangential: float,
) -> np.ndarray:
    """``apf_velocity`` on all pairs (drone-obstacle and drone-drone), shape (N, 3).

    The arithmetic of the reference's all-pairs path: ``_obstacle_gradient`` without
    candidates (improved when ``improved``, else classic; ``v``/``ov`` unused then),
    ``_agent_gradient_dense``, the surface gradient ``surf`` subtracted when ``has_surf``,
    the vortex when ``tangential > 0``, both speed limits. ``inv_x0`` and ``inv_x0a`` are
    ``1.0 / x0`` and ``1.0 / x0a`` (as Python computes them for the reference).
    """
    n = p.shape[0]
    m = o.shape[0]
    v_goal = np.empty((n, 3))
    for i in range(n):
        for k in range(3):
            v_goal[i, k] = goal_vel[i, k] + k_att * (goal[i, k] - p[i, k])
    _limit_rows(v_goal, max_speed)
    b = np.empty(m)
    for j in range(m):
        b[j] = (obs_radius[j] + drone_radius) + margin
    grad = np.zeros((n, 3))
    term = np.empty(3)
    for i in range(n):
        for j in range(m):
            if improved:
                r0 = v[i, 0] - ov[j, 0]
                r1 = v[i, 1] - ov[j, 1]
                r2 = v[i, 2] - ov[j, 2]
                speed = _norm3(r0, r1, r2)
                safe = speed if speed > 0.0 else 1.0
                c = _min(k_v * speed, c_max)
                f0 = c * (r0 / safe)
                f1 = c * (r1 / safe)
                f2 = c * (r2 / safe)
                q0 = (p[i, 0] + f0) - o[j, 0]
                q1 = (p[i, 1] + f1) - o[j, 1]
                q2 = (p[i, 2] + f2) - o[j, 2]
                w0 = (p[i, 0] + -f0) - o[j, 0]
                w1 = (p[i, 1] + -f1) - o[j, 1]
                w2 = (p[i, 2] + -f2) - o[j, 2]
                d0 = _norm3(q0, q1, q2)
                d1 = _norm3(w0, w1, w2)
                s0 = d0 if d0 > 0.0 else 1.0
                s1 = d1 if d1 > 0.0 else 1.0
                a = math.sqrt(b[j] * b[j] + c * c)
                du = _slope(0.5 * (d0 + d1 - 2.0 * a), k_rep, x0, inv_x0, eps)
                half = 0.5 * du
                term[0] = half * (q0 / s0 + w0 / s1)
                term[1] = half * (q1 / s0 + w1 / s1)
                term[2] = half * (q2 / s0 + w2 / s1)
            else:
                q0 = p[i, 0] - o[j, 0]
                q1 = p[i, 1] - o[j, 1]
                q2 = p[i, 2] - o[j, 2]
                dist = _norm3(q0, q1, q2)
                safe = dist if dist > 0.0 else 1.0
                du = _slope(dist - b[j], k_rep, x0, inv_x0, eps)
                term[0] = du * (q0 / safe)
                term[1] = du * (q1 / safe)
                term[2] = du * (q2 / safe)
            for k in range(3):
                grad[i, k] = term[k] if j == 0 else grad[i, k] + term[k]
    # inter-agent: the (N, N) upper-triangle form, row sums minus column sums
    rows = np.zeros((n, 3))
    cols = np.zeros((n, 3))
    for i in range(n):
        for j in range(n):
            q0 = p[i, 0] - p[j, 0]
            q1 = p[i, 1] - p[j, 1]
            q2 = p[i, 2] - p[j, 2]
            dist = _norm3(q0, q1, q2)
            safe = dist if dist > 0.0 else 1.0
            du = _slope(dist - two_r - margin, k_agent, x0a, inv_x0a, eps)
            du = du * (1.0 if j > i else 0.0)
            term[0] = du * (q0 / safe)
            term[1] = du * (q1 / safe)
            term[2] = du * (q2 / safe)
            for k in range(3):
                rows[i, k] = term[k] if j == 0 else rows[i, k] + term[k]
                cols[j, k] = term[k] if i == 0 else cols[j, k] + term[k]
    out = np.empty((n, 3))
    for i in range(n):
        f0 = -grad[i, 0] - (rows[i, 0] - cols[i, 0])
        f1 = -grad[i, 1] - (rows[i, 1] - cols[i, 1])
        f2 = -grad[i, 2] - (rows[i, 2] - cols[i, 2])
        if has_surf:
            f0 = f0 - surf[i, 0]
            f1 = f1 - surf[i, 1]
            f2 = f2 - surf[i, 2]
        if tangential > 0.0:
            f0, f1, f2 = f0 + tangential * -f1, f1 + tangential * f0, f2 + tangential * 0.0
        out[i, 0] = v_goal[i, 0] + f0
        out[i, 1] = v_goal[i, 1] + f1
        out[i, 2] = v_goal[i, 2] + f2
    _limit_rows(out, max_speed)
    return out


@_jit
def mix(
    wrench: np.ndarray,
    inv_t: np.ndarray,
    sign: np.ndarray,
    p0: int,
    p1: int,
    m0: int,
    m1: int,
    big: float,
    share: float,
    k_yaw: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``Mixer.__call__`` without its last product: ``(rotor speed, w^2)``, each (N, 4)."""
    n = wrench.shape[0]
    speed = np.empty((n, 4))
    w2 = np.empty((n, 4))
    rp = np.empty(4)
    for i in range(n):
        for c in range(4):
            rp[c] = wrench[i, 1] * inv_t[1, c] + wrench[i, 2] * inv_t[2, c]
        p_lo, p_hi = _min(rp[p0], rp[p1]), _max(rp[p0], rp[p1])
        m_lo, m_hi = _min(rp[m0], rp[m1]), _max(rp[m0], rp[m1])
        spread = _max(p_hi - p_lo, m_hi - m_lo)
        if spread > big:  # roll/pitch beyond the rotors' range: scaled down
            scale = big / (spread if spread > 0.0 else 1.0)
            for c in range(4):
                rp[c] = rp[c] * scale
            p_lo, p_hi, m_lo, m_hi = p_lo * scale, p_hi * scale, m_lo * scale, m_hi * scale
        t_lo = -(p_lo + m_lo) / 2.0
        t_hi = big - (p_hi + m_hi) / 2.0
        t = _min(_max(wrench[i, 0] * share, t_lo), _max(t_lo, t_hi))
        v_lo = _max(-t - p_lo, t + m_hi - big)
        v_hi = _min(big - t - p_hi, t + m_lo)
        v = _min(_max(wrench[i, 3] * k_yaw, v_lo), _max(v_lo, v_hi))
        for c in range(4):
            s = _min(_max(t + rp[c] + sign[c] * v, 0.0), big)
            w2[i, c] = s
            speed[i, c] = math.sqrt(s)
    return speed, w2


@_jit
def consensus_outputs(
    err: np.ndarray,
    rows: np.ndarray,
    xh: np.ndarray,
    xv: np.ndarray,
    ddez: np.ndarray,
    dddez: np.ndarray,
    leader_pos: np.ndarray,
    leader_vel: np.ndarray,
    leader_acc: np.ndarray,
    leader_jerk: np.ndarray,
    offset: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The dense consensus step after its products: ``(pos, vel, acc, jerk)``, each (N, 3).

    ``err`` (4, N, 3) is written in place as ``ConsensusPlanner.step`` writes it (the
    followers' rows ``rows`` from ``xh`` (4F, 2), ``xv`` (2F,), ``ddez``, ``dddez``);
    ``offset`` (4, N, 3) holds the slots' offsets and their derivatives. Output ``d`` is
    ``(leader_d + offset[d]) + err[d]``, ``leader_d`` the leader's position, velocity,
    acceleration or jerk (3,).
    """
    f = rows.shape[0]
    n = err.shape[1]
    for q in range(f):
        r = rows[q]
        for d in range(4):
            err[d, r, 0] = xh[d * f + q, 0]
            err[d, r, 1] = xh[d * f + q, 1]
        err[0, r, 2] = xv[q]
        err[1, r, 2] = xv[f + q]
        err[2, r, 2] = ddez[q]
        err[3, r, 2] = dddez[q]
    out = np.empty((4, n, 3))
    for d in range(4):
        lead = (
            leader_pos
            if d == 0
            else leader_vel
            if d == 1
            else leader_acc
            if d == 2
            else leader_jerk
        )
        for i in range(n):
            for k in range(3):
                out[d, i, k] = (lead[k] + offset[d, i, k]) + err[d, i, k]
    return out[0], out[1], out[2], out[3]


@_jit
def surface_gradient(
    p: np.ndarray,
    vel: np.ndarray,
    at: np.ndarray,
    drone: np.ndarray,
    dist: np.ndarray,
    direction: np.ndarray,
    point: np.ndarray,
    surface_vel: np.ndarray,
    inset: np.ndarray,
    improved: bool,
    drone_radius: float,
    k_rep: float,
    x0: float,
    inv_x0: float,
    eps: float,
    margin: float,
    k_v: float,
    c_max: float,
) -> np.ndarray:
    """``mjswarm.planning.apf.surface_gradient``, shape (N, 3).

    Pair ``q`` acts on drone ``drone[q]``; ``inset[q] <= 0`` is a plane moved with the
    point (classic field), otherwise the touching sphere (improved when ``improved``,
    else classic). Sums per drone in pair order, from zero (as ``np.bincount``). A drone
    index out of range raises ``IndexError``.
    """
    n = p.shape[0]
    out = np.zeros((n, 3))
    g = np.empty(3)
    for q in range(drone.shape[0]):
        i = drone[q]
        if i < 0 or i >= n:
            raise IndexError("surface pair's drone index out of range")
        e0, e1, e2 = direction[q, 0], direction[q, 1], direction[q, 2]
        ell = inset[q]
        if ell <= 0.0:
            y0 = p[i, 0] - at[i, 0]
            y1 = p[i, 1] - at[i, 1]
            y2 = p[i, 2] - at[i, 2]
            moved = (e0 * y0 + e2 * y2) + e1 * y1
            du = _slope(dist[q] - moved - margin, k_rep, x0, inv_x0, eps)
            g[0] = -du * e0
            g[1] = -du * e1
            g[2] = -du * e2
        else:
            c0 = point[q, 0] + ell * e0
            c1 = point[q, 1] + ell * e1
            c2 = point[q, 2] + ell * e2
            b = (ell + drone_radius) + margin
            if improved:
                r0 = vel[i, 0] - surface_vel[q, 0]
                r1 = vel[i, 1] - surface_vel[q, 1]
                r2 = vel[i, 2] - surface_vel[q, 2]
                speed = _norm3(r0, r1, r2)
                safe = speed if speed > 0.0 else 1.0
                c = _min(k_v * speed, c_max)
                a = math.sqrt(b * b + c * c)
                f0 = c * (r0 / safe)
                f1 = c * (r1 / safe)
                f2 = c * (r2 / safe)
                u0 = (p[i, 0] + f0) - c0
                u1 = (p[i, 1] + f1) - c1
                u2 = (p[i, 2] + f2) - c2
                w0 = (p[i, 0] - f0) - c0
                w1 = (p[i, 1] - f1) - c1
                w2 = (p[i, 2] - f2) - c2
                d1 = _norm3(u0, u1, u2)
                d2 = _norm3(w0, w1, w2)
                s1 = d1 if d1 > 0.0 else 1.0
                s2 = d2 if d2 > 0.0 else 1.0
                du = _slope(0.5 * (d1 + d2 - 2.0 * a), k_rep, x0, inv_x0, eps)
                half = 0.5 * du
                g[0] = half * (u0 / s1 + w0 / s2)
                g[1] = half * (u1 / s1 + w1 / s2)
                g[2] = half * (u2 / s1 + w2 / s2)
            else:
                y0 = p[i, 0] - c0
                y1 = p[i, 1] - c1
                y2 = p[i, 2] - c2
                r = _norm3(y0, y1, y2)
                safe = r if r > 0.0 else 1.0
                du = _slope(r - b, k_rep, x0, inv_x0, eps)
                g[0] = du * (y0 / safe)
                g[1] = du * (y1 / safe)
                g[2] = du * (y2 / safe)
        for k in range(3):
            out[i, k] += g[k]
    return out
