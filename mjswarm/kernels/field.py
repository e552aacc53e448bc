"""The potential field's arithmetic, compiled (Numba): its one implementation.

:mod:`mjswarm.planning.apf` and :mod:`mjswarm.planning.avoidance` check their inputs,
choose the pairs (all, or a k-d tree's candidates) and call these functions; nothing
else computes the field. The maths is described in :mod:`mjswarm.planning.apf`.

Arrays are float64 and C-contiguous, positions (N, 3) [m], velocities (N, 3) [m/s].
A pair's term is one scalar function (:func:`_khatib`, :func:`_sphere_pair`,
:func:`_improved_pair`, :func:`_plane_pair`); the public kernels sum the terms per drone
in pair order from zero, and the inter-agent field as the sum over the pairs where a
drone comes first minus the sum over those where it comes second. A 3-vector's squared
norm is ``(x0^2 + x2^2) + x1^2``, ``_min``/``_max`` propagate NaN as ``np.minimum`` and
``np.maximum`` do, and there is no ``fastmath``: the compiler neither reassociates nor
fuses a product and a sum, so a rerun gives the same bits.

Compilation is cached on disk (``cache=True``, next to this file or in Numba's per-user
folder; ``NUMBA_CACHE_DIR`` moves it). Numba's cache follows each function's own file:
:mod:`mjswarm.kernels._numba` inlines ``_min`` and ``_max`` from here and keeps its
cached code when they change here (delete its ``__pycache__`` then).
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels._jit import njit  # numba's, or one whose kernels say it is missing

#: compiled once per signature and cached on disk; no bounds checks (the callers check)
_jit = njit(cache=True, nogil=True, boundscheck=False)
#: the same, inlined into its callers by Numba (the pair terms of the loops)
_inline = njit(cache=True, nogil=True, boundscheck=False, inline="always")

#: field modes of :func:`field_velocity`
OFF, CLASSIC, IMPROVED = 0, 1, 2

#: the gains array's layout (:func:`gains`)
(K_REP, X0, INV_X0, EPS, MARGIN, K_V, C_MAX, K_AGENT, X0A, INV_X0A, TANGENTIAL, K_ATT,
 MAX_SPEED, DRONE_RADIUS, TWO_R) = range(15)  # fmt: skip


@_inline
def _min(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@_inline
def _max(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@_inline
def _norm3(x0: float, x1: float, x2: float) -> float:
    """Euclidean norm of one 3-vector."""
    return math.sqrt((x0 * x0 + x2 * x2) + x1 * x1)


@_inline
def _khatib(s: float, gain: float, x0: float, inv_x0: float, eps: float) -> tuple[float, float]:
    """Khatib's potential ``1/2 gain (1/s - 1/x0)^2`` at clearance ``s`` and ``dU/ds``.

    Zero for ``s >= x0`` (and NaN ``s``); below ``eps`` continued by the tangent line at
    ``eps``. ``inv_x0`` is ``1 / x0``.
    """
    sc = _max(s, eps)
    inv = 1.0 / sc - inv_x0
    u = 0.5 * gain * inv * inv
    du = (-gain) * inv / (sc * sc)
    if s < eps:
        u = u + du * (s - eps)
    if s < x0:
        return u, du
    return 0.0, 0.0


@_inline
def _sphere_pair(
    q0: float,
    q1: float,
    q2: float,
    off1: float,
    off2: float,
    gain: float,
    x0: float,
    inv_x0: float,
    eps: float,
) -> tuple[float, float, float, float]:
    """Classic field of a sphere seen along ``q`` (from its centre to the drone).

    Clearance ``(|q| - off1) - off2``; returns the potential and its gradient w.r.t. the
    drone (``dU/ds`` times the unit vector of ``q``, zero where ``q`` is zero).
    """
    dist = _norm3(q0, q1, q2)
    safe = dist if dist > 0.0 else 1.0
    u, du = _khatib(dist - off1 - off2, gain, x0, inv_x0, eps)
    return u, du * (q0 / safe), du * (q1 / safe), du * (q2 / safe)


@_inline
def _focus(r0: float, r1: float, r2: float, k_v: float, c_max: float) -> tuple[float, ...]:
    """Focal offset ``c u`` along the relative velocity ``r``, its length ``c`` and ``u``."""
    speed = _norm3(r0, r1, r2)
    safe = speed if speed > 0.0 else 1.0
    c = _min(k_v * speed, c_max)
    u0, u1, u2 = r0 / safe, r1 / safe, r2 / safe
    return c * u0, c * u1, c * u2, c, u0, u1, u2


@_inline
def _improved_pair(
    p0: float,
    p1: float,
    p2: float,
    r0: float,
    r1: float,
    r2: float,
    o0: float,
    o1: float,
    o2: float,
    b: float,
    k_v: float,
    c_max: float,
    gain: float,
    x0: float,
    inv_x0: float,
    eps: float,
) -> tuple[float, float, float, float]:
    """Improved field at ``p`` of a sphere at ``o``, inflated radius ``b``, rel. velocity ``r``.

    The clearance ``s = (d1 + d2 - 2 a) / 2`` of the ellipsoid with foci ``p +- c u``;
    returns the potential and its gradient w.r.t. ``p`` (the foci move with ``p``).
    """
    f0, f1, f2, c, _, _, _ = _focus(r0, r1, r2, k_v, c_max)
    q0, q1, q2 = (p0 + f0) - o0, (p1 + f1) - o1, (p2 + f2) - o2
    w0, w1, w2 = (p0 + -f0) - o0, (p1 + -f1) - o1, (p2 + -f2) - o2
    d0 = _norm3(q0, q1, q2)
    d1 = _norm3(w0, w1, w2)
    s0 = d0 if d0 > 0.0 else 1.0
    s1 = d1 if d1 > 0.0 else 1.0
    a = math.sqrt(b * b + c * c)
    u, du = _khatib(0.5 * (d0 + d1 - 2.0 * a), gain, x0, inv_x0, eps)
    half = 0.5 * du
    return u, half * (q0 / s0 + w0 / s1), half * (q1 / s0 + w1 / s1), half * (q2 / s0 + w2 / s1)


def gains(
    *,
    k_rep: float,
    influence: float,
    epsilon: float,
    margin: float,
    k_v: float,
    c_max: float,
    k_agent: float,
    agent_influence: float,
    tangential: float,
    k_att: float,
    max_speed: float,
    drone_radius: float,
) -> np.ndarray:
    """The field's settings as the kernels take them: a float64 array, shape (15,).

    Units as in :class:`mjswarm.planning.apf.APFSettings`; ``1 / influence``,
    ``1 / agent_influence`` and ``2 drone_radius`` are computed here, once.
    """
    out = np.empty(15)
    out[K_REP], out[X0], out[INV_X0], out[EPS] = k_rep, influence, 1.0 / influence, epsilon
    out[MARGIN], out[K_V], out[C_MAX], out[K_AGENT] = margin, k_v, c_max, k_agent
    out[X0A], out[INV_X0A] = agent_influence, 1.0 / agent_influence
    out[TANGENTIAL], out[K_ATT], out[MAX_SPEED] = tangential, k_att, max_speed
    out[DRONE_RADIUS], out[TWO_R] = drone_radius, 2.0 * drone_radius
    return out


@_jit
def obstacles_into(
    u: np.ndarray,
    g: np.ndarray,
    want_u: bool,
    p: np.ndarray,
    v: np.ndarray,
    o: np.ndarray,
    ov: np.ndarray,
    b: np.ndarray,
    ii: np.ndarray,
    jj: np.ndarray,
    dense: bool,
    improved: bool,
    k: np.ndarray,
) -> None:
    """Add every drone-obstacle pair's gradient to ``g`` (N, 3), its potential to ``u`` (N,)
    when ``want_u``; ``k`` the :func:`gains`."""
    n = p.shape[0]
    m = o.shape[0]
    k_rep, x0, inv_x0, eps, k_v, c_max = k[K_REP], k[X0], k[INV_X0], k[EPS], k[K_V], k[C_MAX]
    count = n * m if dense else ii.shape[0]
    for q in range(count):
        i = q // m if dense else ii[q]
        j = q % m if dense else jj[q]
        if improved:
            t, t0, t1, t2 = _improved_pair(
                p[i, 0], p[i, 1], p[i, 2],
                v[i, 0] - ov[j, 0], v[i, 1] - ov[j, 1], v[i, 2] - ov[j, 2],
                o[j, 0], o[j, 1], o[j, 2],
                b[j], k_v, c_max, k_rep, x0, inv_x0, eps,
            )  # fmt: skip
        else:
            t, t0, t1, t2 = _sphere_pair(
                p[i, 0] - o[j, 0], p[i, 1] - o[j, 1], p[i, 2] - o[j, 2],
                b[j], 0.0, k_rep, x0, inv_x0, eps,
            )  # fmt: skip
        if want_u:
            u[i] += t
        g[i, 0] += t0
        g[i, 1] += t1
        g[i, 2] += t2


@_inline
def _agent_pair_into(
    u_first: np.ndarray,
    u_second: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    p: np.ndarray,
    i: int,
    j: int,
    two_r: float,
    margin: float,
    k_agent: float,
    x0: float,
    inv_x0: float,
    eps: float,
) -> None:
    """Add pair ``(i, j)``'s term to the first drone's and to the second drone's sums."""
    t, t0, t1, t2 = _sphere_pair(
        p[i, 0] - p[j, 0], p[i, 1] - p[j, 1], p[i, 2] - p[j, 2],
        two_r, margin, k_agent, x0, inv_x0, eps,
    )  # fmt: skip
    if u_first.shape[0]:
        u_first[i] += t
        u_second[j] += t
    first[i, 0] += t0
    first[i, 1] += t1
    first[i, 2] += t2
    second[j, 0] += t0
    second[j, 1] += t1
    second[j, 2] += t2


@_jit
def agents_into(
    u: np.ndarray,
    g: np.ndarray,
    want_u: bool,
    p: np.ndarray,
    ii: np.ndarray,
    jj: np.ndarray,
    dense: bool,
    k: np.ndarray,
) -> None:
    """Add the inter-agent gradient to ``g`` (N, 3), the potential to ``u`` (N,) if ``want_u``.

    Pairs ``(i, j)``: all ``i < j`` in row order when ``dense``, else ``ii``/``jj``. Both
    drones of a pair feel the potential; the gradient w.r.t. each drone's own position is
    the sum over the pairs where it is first minus the sum where it is second.
    """
    n = p.shape[0]
    two_r, margin, k_agent, x0, inv_x0 = k[TWO_R], k[MARGIN], k[K_AGENT], k[X0A], k[INV_X0A]
    eps = k[EPS]
    first = np.zeros((n, 3))
    second = np.zeros((n, 3))
    u_first = np.zeros(n if want_u else 0)
    u_second = np.zeros(n if want_u else 0)
    count = n * (n - 1) // 2 if dense else ii.shape[0]
    i, j = 0, 0
    for q in range(count):
        if dense:  # the next pair of the upper triangle, row by row
            j += 1
            if q == 0 or j >= n:
                i, j = (0, 1) if q == 0 else (i + 1, i + 2)
        else:
            i, j = ii[q], jj[q]
        _agent_pair_into(
            u_first, u_second, first, second, p, i, j, two_r, margin, k_agent, x0, inv_x0, eps
        )
    for i in range(n):
        if want_u:
            u[i] += u_first[i] + u_second[i]
        for c in range(3):
            g[i, c] += first[i, c] - second[i, c]


@_inline
def _plane_pair(
    dist: float,
    moved: float,
    e0: float,
    e1: float,
    e2: float,
    margin: float,
    gain: float,
    x0: float,
    inv_x0: float,
    eps: float,
) -> tuple[float, float, float, float]:
    """Classic field of a plane at ``dist`` along ``e``, the drone moved ``moved`` towards it."""
    u, du = _khatib(dist - moved - margin, gain, x0, inv_x0, eps)
    return u, -du * e0, -du * e1, -du * e2


@_inline
def _surface_term(
    p: np.ndarray,
    vel: np.ndarray,
    at: np.ndarray,
    i: int,
    dist: float,
    e0: float,
    e1: float,
    e2: float,
    pt0: float,
    pt1: float,
    pt2: float,
    sv0: float,
    sv1: float,
    sv2: float,
    ell: float,
    improved: bool,
    k: np.ndarray,
) -> tuple[float, float, float, float]:
    """One drone-surface pair's potential and gradient at drone ``i`` of ``p``.

    ``ell <= 0``: a plane at ``dist`` along ``e`` moved with the drone from ``at[i]`` to
    ``p[i]`` (classic field); otherwise the sphere of radius ``ell`` touching the surface at
    ``pt`` (improved at the relative velocity ``vel[i] - sv`` when ``improved``, else
    classic); ``k`` the :func:`gains`.
    """
    k_rep, x0, inv_x0, eps, k_v, c_max = k[K_REP], k[X0], k[INV_X0], k[EPS], k[K_V], k[C_MAX]
    margin, drone_radius = k[MARGIN], k[DRONE_RADIUS]
    if ell <= 0.0:
        y0 = p[i, 0] - at[i, 0]
        y1 = p[i, 1] - at[i, 1]
        y2 = p[i, 2] - at[i, 2]
        moved = (e0 * y0 + e2 * y2) + e1 * y1
        return _plane_pair(dist, moved, e0, e1, e2, margin, k_rep, x0, inv_x0, eps)
    c0 = pt0 + ell * e0
    c1 = pt1 + ell * e1
    c2 = pt2 + ell * e2
    b = (ell + drone_radius) + margin
    if improved:
        return _improved_pair(
            p[i, 0], p[i, 1], p[i, 2], vel[i, 0] - sv0, vel[i, 1] - sv1, vel[i, 2] - sv2,
            c0, c1, c2, b, k_v, c_max, k_rep, x0, inv_x0, eps,
        )  # fmt: skip
    return _sphere_pair(p[i, 0] - c0, p[i, 1] - c1, p[i, 2] - c2, b, 0.0, k_rep, x0, inv_x0, eps)


@_jit
def surface_field(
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
    k: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The obstacle field on exact surface distances: potential (N,), gradient (N, 3).

    Pair ``q`` acts on drone ``drone[q]``; ``inset[q] <= 0`` is a plane moved with the
    drone from ``at`` to ``p`` (classic field), otherwise the sphere of radius
    ``inset[q]`` touching the surface at ``point[q]`` (improved when ``improved``, else
    classic); ``k`` the :func:`gains`. A drone index out of range raises ``IndexError``.
    """
    n = p.shape[0]
    u = np.zeros(n)
    g = np.zeros((n, 3))
    for q in range(drone.shape[0]):
        i = drone[q]
        if i < 0 or i >= n:
            raise IndexError("surface pair's drone index out of range")
        t, t0, t1, t2 = _surface_term(
            p, vel, at, i, dist[q], direction[q, 0], direction[q, 1], direction[q, 2],
            point[q, 0], point[q, 1], point[q, 2],
            surface_vel[q, 0], surface_vel[q, 1], surface_vel[q, 2], inset[q], improved, k,
        )  # fmt: skip
        u[i] += t
        g[i, 0] += t0
        g[i, 1] += t1
        g[i, 2] += t2
    return u, g


@_inline
def _limit_row(x0: float, x1: float, x2: float, cap: float) -> tuple[float, float, float]:
    """One vector scaled down to norm ``cap`` if longer (direction kept)."""
    n = _norm3(x0, x1, x2)
    scale = 1.0
    if n > cap:
        scale = cap / (n if n > 0.0 else 1.0)
    return x0 * scale, x1 * scale, x2 * scale


@_jit
def limit_rows(x: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Each row of ``x`` (K, 3) limited to norm ``cap[k]`` (``cap`` (K,), or (1,) for all)."""
    out = np.empty_like(x)
    one = cap.shape[0] == 1
    for k in range(x.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = _limit_row(
            x[k, 0], x[k, 1], x[k, 2], cap[0] if one else cap[k]
        )
    return out


@_jit
def ellipse(
    p: np.ndarray, vel_rel: np.ndarray, b: np.ndarray, k_v: float, c_max: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Safety ellipsoids of K drone-obstacle rows: ``f1, f2`` (K, 3), ``a, c`` (K,), axis (K, 3).

    Row ``k``: the drone at ``p[k]``, its velocity relative to the obstacle ``vel_rel[k]``,
    lateral semi-axis ``b[k]``; the same focal arithmetic as :func:`_improved_pair`.
    """
    count = p.shape[0]
    f1 = np.empty((count, 3))
    f2 = np.empty((count, 3))
    axis = np.empty((count, 3))
    a = np.empty(count)
    c = np.empty(count)
    for k in range(count):
        o0, o1, o2, ck, a0, a1, a2 = _focus(vel_rel[k, 0], vel_rel[k, 1], vel_rel[k, 2], k_v, c_max)
        f1[k, 0], f1[k, 1], f1[k, 2] = p[k, 0] + o0, p[k, 1] + o1, p[k, 2] + o2
        f2[k, 0], f2[k, 1], f2[k, 2] = p[k, 0] + -o0, p[k, 1] + -o1, p[k, 2] + -o2
        axis[k, 0], axis[k, 1], axis[k, 2] = a0, a1, a2
        c[k] = ck
        a[k] = math.sqrt(b[k] * b[k] + ck * ck)
    return f1, f2, a, c, axis


@_jit
def field_velocity(
    p: np.ndarray,
    v: np.ndarray,
    goal: np.ndarray,
    goal_vel: np.ndarray,
    o: np.ndarray,
    ov: np.ndarray,
    b: np.ndarray,
    oi: np.ndarray,
    oj: np.ndarray,
    o_dense: bool,
    ai: np.ndarray,
    aj: np.ndarray,
    a_dense: bool,
    surf: np.ndarray,
    has_surf: bool,
    mode: int,
    attract: bool,
    k: np.ndarray,
) -> np.ndarray:
    """The desired velocity ``sat(sat(goal_vel + k_att (goal - p)) + F)`` (N, 3) [m/s], or
    the repulsion ``F`` alone when not ``attract`` (``goal``, ``goal_vel`` unread).

    ``F = -grad U_obs - grad U_agent - surf`` plus, with ``tangential > 0``, ``tangential``
    times ``F`` rotated +90 degrees about world z; zero for ``mode == OFF``. ``sat``
    limits a row's norm to ``max_speed``. Sphere obstacles ``o`` (M, 3), ``ov`` (M, 3),
    ``b`` (M,) over the pairs ``oi``/``oj`` (all when ``o_dense``), drone pairs
    ``ai``/``aj`` (all ``i < j`` when ``a_dense``), ``surf`` (N, 3) when ``has_surf``;
    ``k`` the :func:`gains`.
    """
    n = p.shape[0]
    out = np.zeros((n, 3))
    if mode != OFF:
        none = np.empty(0)
        obstacles_into(none, out, False, p, v, o, ov, b, oi, oj, o_dense, mode == IMPROVED, k)
        agents = np.zeros((n, 3))
        agents_into(none, agents, False, p, ai, aj, a_dense, k)
        tangential = k[TANGENTIAL]
        for i in range(n):
            f0 = -out[i, 0] - agents[i, 0]
            f1 = -out[i, 1] - agents[i, 1]
            f2 = -out[i, 2] - agents[i, 2]
            if has_surf:
                f0 = f0 - surf[i, 0]
                f1 = f1 - surf[i, 1]
                f2 = f2 - surf[i, 2]
            if tangential > 0.0:
                f0, f1, f2 = f0 + tangential * -f1, f1 + tangential * f0, f2 + tangential * 0.0
            out[i, 0], out[i, 1], out[i, 2] = f0, f1, f2
    if not attract:
        return out
    k_att, cap = k[K_ATT], k[MAX_SPEED]
    for i in range(n):
        g0, g1, g2 = _limit_row(
            goal_vel[i, 0] + k_att * (goal[i, 0] - p[i, 0]),
            goal_vel[i, 1] + k_att * (goal[i, 1] - p[i, 1]),
            goal_vel[i, 2] + k_att * (goal[i, 2] - p[i, 2]),
            cap,
        )
        out[i, 0], out[i, 1], out[i, 2] = _limit_row(
            g0 + out[i, 0], g1 + out[i, 1], g2 + out[i, 2], cap
        )
    return out
