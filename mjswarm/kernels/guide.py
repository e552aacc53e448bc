"""The guide's searches on its grid, compiled (Numba): the cost-to-go, the walk down it,
and the line-of-sight checks (:class:`mjswarm.planning.guide.GuideGrid`).

The grid is ``(nx, ny)`` cells, cell ``(i, j)`` numbered ``i ny + j``; a move is one of
the 8 of ``moves`` ``(8, 2)`` of length ``steps`` ``(8,)`` [cells]. The move from ``u``
to ``v`` exists where both cells and the two cells at the corners it cuts are free; it
weighs ``steps res (1 + corridor_weight clip(1 - c / corridor, 0, 1))`` with ``c`` the
lesser clearance of ``u`` and ``v`` (``np.minimum`` of ``u``'s and ``v``'s, NaN winning;
a NaN weight is no move). The arithmetic is the operators' in their order, with no
``fastmath``.

**The cost-to-go is the same bits whatever the search's order.** A cell's cost is
``min_u fl(cost[u] + w(u, v))`` over its neighbours ``u`` (``fl``: a float64 sum), and
every weight is at least ``res``: the system has one solution (take the cell of least
cost where two solutions differ; the neighbour its cost came from costs less, so both
solutions agree there, and the other solution's cost of the cell is at most the first's).
:func:`cost_to_go` finds it with buckets ``res`` wide (Dial's search; a cell whose cost
falls after it was expanded is expanded again, so any rounding at a bucket's edge costs
time, not exactness), or toward a start with A* (:func:`_search_to`): its heuristic, the
octile distance to the start times a share just below one, keeps every cell of a
least-cost way keyed below the start by more than any rounding, so each is expanded, at
its one solution's cost, before the search stops.

**The predecessors are those of a Dijkstra search from the goal** (SciPy's, which the
guide used): a cell's predecessor is the first cell expanded whose move gives the cell
its final cost, i.e. of the neighbours ``u`` with ``fl(cost[u] + w(u, v)) == cost[v]``,
the one of least cost. Where two such neighbours cost the same, the search's heap
decides; :func:`walk` says so (``ok`` false) when that happens on the walked cells, or
when it reaches a cell of infinite cost, and the caller asks SciPy's search.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max, _min


@_inline
def _weight(
    ci: float, cj: float, step: float, res: float, corridor_weight: float, corridor: float
) -> float:
    """The weight of a move of ``step`` [cells] between cells of clearance ``ci`` (the
    move's origin) and ``cj`` [m]."""
    x = 1.0 - _min(ci, cj) / corridor
    if x == x:  # np.clip: NaN stays NaN
        x = 0.0 if x < 0.0 else x
        x = 1.0 if x > 1.0 else x
    return step * res * (1.0 + corridor_weight * x)


@_inline
def _factor(c: float, corridor_weight: float, corridor: float) -> float:
    """``1 + corridor_weight clip(1 - c / corridor, 0, 1)`` of a cell of clearance ``c``
    [m] (NaN stays NaN): :func:`_weight` is ``step res`` times the larger of its two
    cells' (the lesser clearance's, each step of it monotonic)."""
    x = 1.0 - c / corridor
    if x == x:
        x = 0.0 if x < 0.0 else x
        x = 1.0 if x > 1.0 else x
    return 1.0 + corridor_weight * x


@_inline
def _move(free: np.ndarray, ui: int, uj: int, di: int, dj: int) -> int:
    """The cell ``u + (di, dj)``'s number where the move exists (-1: it does not)."""
    nx, ny = free.shape
    vi, vj = ui + di, uj + dj
    if vi < 0 or vi >= nx or vj < 0 or vj >= ny:
        return -1
    if not (free[ui, uj] and free[vi, vj] and free[ui, vj] and free[vi, uj]):
        return -1
    return vi * ny + vj


#: the heuristic's share of the least way's length: below one by more than any rounding of
#: a sum of costs, so that every cell of a least-cost way keys below the start
_HEURISTIC_SHARE = 1.0 - 1e-6


@_inline
def _heuristic(
    i: int, j: int, si: int, sj: int, straight: float, diagonal: float, least: float
) -> float:
    """A lower bound [m] of the cost of any way between cells ``(i, j)`` and ``(si, sj)``:
    the octile distance in moves of ``straight`` and ``diagonal`` [m], times ``least``
    (the least factor of a weight), times :data:`_HEURISTIC_SHARE`."""
    di = abs(i - si)
    dj = abs(j - sj)
    lo = min(di, dj)
    return _HEURISTIC_SHARE * least * (lo * diagonal + (max(di, dj) - lo) * straight)


@_inline
def _lengths(steps: np.ndarray, res: float) -> np.ndarray:
    """``(8,)`` each move's length [m]: its ``steps`` [cells] times ``res`` [m]."""
    length = np.empty(8)
    for m in range(8):
        length[m] = steps[m] * res
    return length


@_jit
def _search_to(
    free: np.ndarray, clearance: np.ndarray, moves: np.ndarray, length: np.ndarray,
    corridor_weight: float, corridor: float, goal: int, start: int,
) -> np.ndarray:  # fmt: skip
    """:func:`cost_to_go` with a ``start`` (A* from ``goal`` toward it: a binary heap
    keyed by a cell's cost plus :func:`_heuristic` to ``start``), the moves ``length``
    ``(8,)`` [m] long."""
    nx, ny = free.shape
    n = nx * ny
    cost = np.full(n, np.inf)
    done = np.zeros(n, np.bool_)
    straight = np.inf
    diagonal = np.inf
    for m in range(8):
        if moves[m, 0] == 0 or moves[m, 1] == 0:
            straight = min(straight, length[m])
        else:
            diagonal = min(diagonal, length[m])
    diagonal = min(diagonal, 2.0 * straight)
    least = min(1.0, 1.0 + corridor_weight)  # _factor's least (corridor_weight >= 0: 1)
    least = max(least, 0.0)
    si = start // ny
    sj = start - si * ny
    keys = np.empty(1024)
    cells = np.empty(1024, np.int64)
    cost[goal] = 0.0
    gi = goal // ny
    keys[0] = _heuristic(gi, goal - gi * ny, si, sj, straight, diagonal, least)
    cells[0] = goal
    size = 1
    while size > 0:
        # pop the least key
        u = cells[0]
        size -= 1
        if size > 0:
            kx, cx = keys[size], cells[size]
            a = 0
            while True:
                c = 2 * a + 1
                if c >= size:
                    break
                if c + 1 < size and keys[c + 1] < keys[c]:
                    c += 1
                if not keys[c] < kx:
                    break
                keys[a], cells[a] = keys[c], cells[c]
                a = c
            keys[a], cells[a] = kx, cx
        if done[u]:
            continue  # an older entry of a cell expanded since
        done[u] = True
        if u == start:
            break
        ui = u // ny
        uj = u - ui * ny
        cu = cost[u]
        factor_u = _factor(clearance[ui, uj], corridor_weight, corridor)
        for m in range(8):
            v = _move(free, ui, uj, moves[m, 0], moves[m, 1])
            if v < 0:
                continue
            vi = v // ny
            vj = v - vi * ny
            nv = cu + length[m] * _max(
                factor_u, _factor(clearance[vi, vj], corridor_weight, corridor)
            )
            if not nv < cost[v]:
                continue
            cost[v] = nv
            done[v] = False  # expanded again if it had been (a rounding; never, by the margin)
            if size == keys.shape[0]:
                keys = np.concatenate((keys, np.empty(size)))
                cells = np.concatenate((cells, np.empty(size, np.int64)))
            kv = nv + _heuristic(vi, vj, si, sj, straight, diagonal, least)
            a = size
            size += 1
            while a > 0:
                p = (a - 1) // 2
                if not kv < keys[p]:
                    break
                keys[a], cells[a] = keys[p], cells[p]
                a = p
            keys[a], cells[a] = kv, v
    return cost


@_jit
def cost_to_go(
    free: np.ndarray,
    clearance: np.ndarray,
    moves: np.ndarray,
    steps: np.ndarray,
    res: float,
    corridor_weight: float,
    corridor: float,
    goal: int,
    start: int,
) -> np.ndarray:
    """``(nx ny,)`` every cell's cost-to-go [m] to the cell ``goal`` (free) over free
    cells (``inf``: none), on the grid ``free`` ``(nx, ny)`` bool of clearances
    ``clearance`` ``(nx, ny)`` [m].

    Without a ``start`` cell (-1), buckets ``res`` wide over the whole grid (Dial's
    search). With one, an A* search toward it (:func:`_search_to`) that stops once
    ``start`` is expanded: ``start``'s cost and those of every cell on a least-cost way
    from it to ``goal`` are final (what :func:`walk` from ``start`` reads: a cell of such
    a way keys below ``start``, the heuristic's share below one by more than any rounding),
    the others' at least their final ones (``inf`` where the search did not reach).
    """
    length = _lengths(steps, res)
    if start >= 0:
        return _search_to(free, clearance, moves, length, corridor_weight, corridor, goal, start)
    nx, ny = free.shape
    n = nx * ny
    cost = np.full(n, np.inf)
    # a ring of buckets ``res`` wide, each a doubly linked list of cells; no move reaches
    # farther than ``ring - 3`` buckets ahead
    top = 0.0
    for m in range(8):
        top = max(top, steps[m] * (1.0 + corridor_weight))
    ring = int(top) + 4
    per_res = 1.0 / res
    head = np.full(ring, -1, np.int64)
    after = np.full(n, -1, np.int64)
    before = np.full(n, -1, np.int64)
    slot = np.full(n, -1, np.int64)
    # each cell's factor of the weights of the moves it ends (the move's weight is
    # ``steps res`` times the larger of its two cells' factors: :func:`_weight`'s bits,
    # as every operation of it is monotonic in the clearance)
    factor = np.empty(n)
    for c in range(n):
        factor[c] = _factor(clearance[c // ny, c - (c // ny) * ny], corridor_weight, corridor)
    cost[goal] = 0.0
    head[0], slot[goal] = goal, 0
    live = 1
    bucket = 0
    while live > 0:
        s = bucket % ring
        while head[s] >= 0:
            u = head[s]
            head[s] = after[u]
            if after[u] >= 0:
                before[after[u]] = -1
            slot[u] = -1
            live -= 1
            ui = u // ny
            uj = u - ui * ny
            cu = cost[u]
            factor_u = factor[u]
            for m in range(8):
                v = _move(free, ui, uj, moves[m, 0], moves[m, 1])
                if v < 0:
                    continue
                nv = cu + length[m] * _max(factor_u, factor[v])
                if not nv < cost[v]:
                    continue
                cost[v] = nv
                if slot[v] >= 0:  # out of its bucket
                    live -= 1
                    if before[v] >= 0:
                        after[before[v]] = after[v]
                    else:
                        head[slot[v]] = after[v]
                    if after[v] >= 0:
                        before[after[v]] = before[v]
                b = max(int(nv * per_res), bucket) - bucket + s
                b = b - ring if b >= ring else b
                after[v], before[v], slot[v] = head[b], -1, b
                if head[b] >= 0:
                    before[head[b]] = v
                head[b] = v
                live += 1
        bucket += 1
    return cost


@_jit
def move_weights(
    free: np.ndarray,
    clearance: np.ndarray,
    src: np.ndarray,
    dst: np.ndarray,
    corner_a: np.ndarray,
    corner_b: np.ndarray,
    length: np.ndarray,
    res: float,
    corridor_weight: float,
    corridor: float,
) -> np.ndarray:
    """``(E,)`` the weights of the moves ``src[e]`` -> ``dst[e]`` (cell numbers, of
    ``length`` [cells], cutting the corners ``corner_a[e]`` and ``corner_b[e]``; ``inf``
    where a cell of the four is blocked), as a graph of every move holds them."""
    f = free.ravel()
    c = clearance.ravel()
    out = np.empty(src.shape[0])
    for e in range(src.shape[0]):
        if f[src[e]] and f[dst[e]] and f[corner_a[e]] and f[corner_b[e]]:
            out[e] = _weight(c[src[e]], c[dst[e]], length[e], res, corridor_weight, corridor)
        else:
            out[e] = np.inf
    return out


@_jit
def walk(
    free: np.ndarray,
    clearance: np.ndarray,
    cost: np.ndarray,
    moves: np.ndarray,
    steps: np.ndarray,
    res: float,
    corridor_weight: float,
    corridor: float,
    start: int,
    goal: int,
) -> tuple[np.ndarray, bool]:
    """The cells ``(K,)`` from ``start`` to ``goal`` along the predecessors of the
    search of :func:`cost_to_go` (its ``cost``), and whether they are those of every
    Dijkstra search (false: two neighbours tie for a walked cell's predecessor, or a
    walked cell costs ``inf``)."""
    nx, ny = free.shape
    cells = np.empty(nx * ny, np.int64)
    cells[0] = start
    k = 1
    node = start
    while node != goal:
        cv = cost[node]
        if not cv < np.inf:
            return cells[:k], False
        vi = node // ny
        vj = node - vi * ny
        best = -1
        tie = False
        for m in range(8):
            # the move from u = node - moves[m] to node (u its origin)
            ui, uj = vi - moves[m, 0], vj - moves[m, 1]
            if ui < 0 or ui >= nx or uj < 0 or uj >= ny:
                continue
            if _move(free, ui, uj, moves[m, 0], moves[m, 1]) != node:
                continue
            u = ui * ny + uj
            w = _weight(clearance[ui, uj], clearance[vi, vj], steps[m], res,
                        corridor_weight, corridor)  # fmt: skip
            if cost[u] + w != cv:
                continue
            if best < 0 or cost[u] < cost[best]:
                best, tie = u, False
            elif cost[u] == cost[best]:
                tie = True
        if best < 0 or tie:
            return cells[:k], False
        node = best
        cells[k] = node
        k += 1
    return cells[:k], True


@_inline
def _clearance(clearance: np.ndarray, origin: np.ndarray, res: float, x: float, y: float) -> float:
    """The clearance [m] of the cell holding ``(x, y)`` [m] (``-inf`` outside the grid)."""
    nx, ny = clearance.shape
    i = np.rint((x - origin[0]) / res)
    j = np.rint((y - origin[1]) / res)
    if not (i >= 0 and j >= 0 and i < nx and j < ny):
        return -np.inf
    return clearance[int(i), int(j)]


@_jit
def clearance_at(
    clearance: np.ndarray, origin: np.ndarray, res: float, points: np.ndarray
) -> np.ndarray:
    """``(P,)`` the clearance [m] of the cells holding ``points`` ``(P, 2+)`` [m] (``-inf``
    outside the grid ``clearance`` ``(nx, ny)`` [m] of cell ``(0, 0)`` centred at
    ``origin`` ``(2,)`` [m], cells ``res`` [m])."""
    out = np.empty(points.shape[0])
    for p in range(points.shape[0]):
        out[p] = _clearance(clearance, origin, res, points[p, 0], points[p, 1])
    return out


@_jit
def segments_free(
    clearance: np.ndarray,
    origin: np.ndarray,
    res: float,
    a: np.ndarray,
    b: np.ndarray,
    margin: float,
) -> np.ndarray:
    """``(S,)`` whether each segment ``a[s]`` -> ``b[s]`` (``(S, 2+)`` [m]) has every
    sample's clearance (that of the cell it falls in, as :func:`clearance_at`) at least
    ``margin`` [m]; samples every quarter cell, ``t = k / (count - 1)``."""
    out = np.empty(a.shape[0], np.bool_)
    quarter = 0.25 * res
    for s in range(a.shape[0]):
        a0, a1 = a[s, 0], a[s, 1]
        d0, d1 = b[s, 0] - a0, b[s, 1] - a1
        count = int(math.ceil(math.sqrt(d0 * d0 + d1 * d1) / quarter)) + 1
        den = float(max(count - 1, 1))
        ok = True
        for k in range(count):
            t = min(k / den, 1.0)
            if not _clearance(clearance, origin, res, a0 + t * d0, a1 + t * d1) >= margin:
                ok = False
                break
        out[s] = ok
    return out


@_jit
def carrot(
    points: np.ndarray,
    seg: np.ndarray,
    seg_len: np.ndarray,
    cum: np.ndarray,
    pos: np.ndarray,
    lookahead: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The point ``(2,)`` [m] ``lookahead`` [m] along the path of corners ``points``
    ``(K, 2)`` (``K >= 2``; segments ``seg`` ``(K - 1, 2)``, their lengths ``seg_len`` and
    the arc length at each corner ``cum`` ``(K,)`` [m]) beyond its point nearest ``pos``
    ``(2+,)`` [m] (the first nearest), and the unit tangent ``(2,)`` there; past the end,
    the last corner and the last segment's direction."""
    p0, p1 = pos[0], pos[1]
    best, k, u_k = np.inf, 0, 0.0
    for q in range(seg.shape[0]):
        safe = max(seg_len[q], 1e-12)
        u = ((p0 - points[q, 0]) * seg[q, 0] + (p1 - points[q, 1]) * seg[q, 1]) / (safe * safe)
        if u == u:  # np.clip: NaN stays NaN
            u = 0.0 if u < 0.0 else u
            u = 1.0 if u > 1.0 else u
        g0 = (points[q, 0] + u * seg[q, 0]) - p0
        g1 = (points[q, 1] + u * seg[q, 1]) - p1
        d = g0 * g0 + g1 * g1
        if d != d:  # np.argmin: the first NaN
            k, u_k = q, u
            break
        if d < best:
            best, k, u_k = d, q, u
    s = (cum[k] + u_k * seg_len[k]) + lookahead
    point = np.empty(2)
    tangent = np.empty(2)
    last = seg.shape[0] - 1
    if s >= cum[cum.shape[0] - 1]:
        safe = max(seg_len[last], 1e-12)
        point[0], point[1] = points[last + 1, 0], points[last + 1, 1]
        tangent[0], tangent[1] = seg[last, 0] / safe, seg[last, 1] / safe
        return point, tangent
    # np.searchsorted(cum, s, side="right") - 1 (a NaN sorts last)
    i = cum.shape[0] - 1
    if s == s:
        i = 0
        while i + 1 < cum.shape[0] and cum[i + 1] <= s:
            i += 1
        if not cum[0] <= s:  # before the start (-1: the last corner, the last segment)
            safe = max(seg_len[last], 1e-12)
            frac = (s - cum[last + 1]) / safe
            point[0] = points[last + 1, 0] + frac * seg[last, 0]
            point[1] = points[last + 1, 1] + frac * seg[last, 1]
            tangent[0], tangent[1] = seg[last, 0] / safe, seg[last, 1] / safe
            return point, tangent
    safe = max(seg_len[i], 1e-12)
    frac = (s - cum[i]) / safe
    point[0], point[1] = points[i, 0] + frac * seg[i, 0], points[i, 1] + frac * seg[i, 1]
    tangent[0], tangent[1] = seg[i, 0] / safe, seg[i, 1] / safe
    return point, tangent
