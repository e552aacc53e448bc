"""The safety filter's projection: the smallest change of a command that meets its constraints.

Each drone ``i`` has ``K`` linear constraints on its commanded world acceleration
``a`` (gravity excluded), ``n_ik . a >= b_ik``, and a bound ``|a| <= R_i`` on its
size. :func:`project_acceleration` solves, for every drone at once,

    minimise |a - a0|^2   subject to   n_k . a >= b_k (k = 1..K),   |a| <= R,

exactly: the problem is a strictly convex quadratic programme in three unknowns,
so its solution is the closest point to ``a0`` on the face of the feasible set
that its active constraints define, and at most three constraints are active
(two when the ball is). Every candidate active set of up to three planes (two
with the sphere) gives one point in closed form; the answer is the feasible
candidate nearest ``a0``. The number of candidates grows as ``K^3``, so the
glue :func:`apply_constraints` first drops the planes the ball already implies
and keeps the ``max_rows`` most critical ones, then checks the result against
all of them (and repeats with the ones it missed).

Rows with a bound of ``-inf`` are padding and never active. Where the
constraints and the ball have no common point (two neighbours closing in from
both sides faster than the assumed braking), the ball is given up first; if the
planes alone have no common point either, the command that minimises the sum of
the squared violations is taken (the least-violating candidate refined by
Cimmino's averaged projections). Either way the drone is reported as infeasible.

NumPy, batched over drones, with compiled parts: the rows' slack at the commands, which
settles the common case of no violated row (:func:`mjswarm.kernels.safety.violations`),
and every candidate with the pick among them, drone by drone in NumPy's arithmetic
(:func:`mjswarm.kernels.safety.nearest_candidates`, the same bits); see
``docs/safety.md`` for where the constraints come from (:mod:`mjswarm.planning.safety`).
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

from mjswarm.kernels.safety import first_projection, nearest_candidates, violations
from mjswarm.state import AccelerationConstraints

__all__ = ["apply_constraints", "project_acceleration"]

#: feasibility tolerance of a candidate, relative to the problem's scale
_TOL = 1e-9
#: most rows solved for at once in the last resort of :func:`apply_constraints`
_MAX_ALL = 12


@lru_cache(maxsize=32)
def _combinations(k: int, r: int) -> np.ndarray:
    """``(C(k, r), r)`` index combinations (cached per size)."""
    out = np.array(list(itertools.combinations(range(k), r)), dtype=np.intp)
    return out.reshape(-1, r)


def project_acceleration(
    acc: np.ndarray, normals: np.ndarray, bounds: np.ndarray, limit: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """The nearest acceleration to ``acc`` meeting ``normals . a >= bounds`` and ``|a| <= limit``.

    Args:
        acc: ``(N, 3)`` nominal commands ``a0`` [m/s^2].
        normals: ``(N, K, 3)`` constraint normals (any length; zero rows must have a
            ``-inf`` bound).
        bounds: ``(N, K)`` constraint bounds [m/s^2 times the normal's length]; ``-inf``
            marks an unused row.
        limit: ``(N,)`` or scalar, the largest size of the result [m/s^2] (``inf``: none).

    Returns:
        ``(a (N, 3), feasible (N,) bool)``: the exact projection where the set is not
        empty; otherwise the fallback of the module docstring with ``feasible`` False.
    """
    a0 = np.asarray(acc, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    b = np.asarray(bounds, dtype=np.float64)
    n, k = b.shape
    radius = np.broadcast_to(np.asarray(limit, dtype=np.float64), (n,))
    if n == 0:
        return a0.copy(), np.ones(0, dtype=bool)
    valid = np.isfinite(b)
    bv = np.where(valid, b, 0.0)
    nv = np.where(valid[..., None], nrm, 0.0)
    length = np.sqrt(np.einsum("nkj,nkj->nk", nv, nv))
    valid &= length > 1e-12
    safe_len = np.where(valid, length, 1.0)
    unit = nv / safe_len[..., None]  # unit normals, zero where unused
    bu = np.where(valid, bv / safe_len, 0.0)  # bounds for unit normals
    scale = 1.0 + np.abs(a0).max(axis=1) + np.where(valid, np.abs(bu), 0.0).max(axis=1, initial=0)
    finite_r = np.isfinite(radius)
    r = np.where(finite_r, radius, 0.0)

    gram = unit @ unit.transpose(0, 2, 1)  # (N, K, K)
    # every candidate and the pick among them, drone by drone (compiled, the same
    # arithmetic as the candidates' NumPy expressions of the module docstring)
    out, feasible, no_plane_point = nearest_candidates(
        a0, unit, bu, valid, gram, r, finite_r, scale, _combinations(k, 2),
        _combinations(k, 3), _TOL,
    )  # fmt: skip
    clash = np.flatnonzero(no_plane_point)
    if clash.size:
        out[clash] = _least_squares(out[clash], unit[clash], bu[clash], valid[clash])
    return out, feasible


def _least_squares(
    a: np.ndarray, unit: np.ndarray, bu: np.ndarray, valid: np.ndarray, iterations: int = 60
) -> np.ndarray:
    """The command that least violates planes with no common point (Cimmino's method).

    Each step moves ``a`` by the mean of its projections onto the violated half-spaces;
    for an inconsistent system the iteration converges to a minimiser of the sum of the
    squared violations (Censor and Elfving, 1982). ``a`` ``(M, 3)``, ``unit`` ``(M, K, 3)``
    unit normals, ``bu`` ``(M, K)`` bounds, ``valid`` ``(M, K)`` the rows in use.
    """
    count = np.maximum(valid.sum(axis=1), 1)[:, None]
    for _ in range(iterations):
        short = np.maximum(0.0, bu - np.einsum("mkj,mj->mk", unit, a))
        a = a + np.einsum("mk,mkj->mj", np.where(valid, short, 0.0), unit) / count
    return a


def apply_constraints(
    acc: np.ndarray, constraints: AccelerationConstraints | None, *, max_rows: int = 6
) -> np.ndarray:
    """The commanded accelerations ``(N, 3)`` after the safety filter's constraints.

    Drones whose command already meets every constraint keep it unchanged (even
    when it is larger than the limit). The others get :func:`project_acceleration`
    of their command, within ``max(limit, |a0|)``: the filter never asks for more
    than the larger of the limit and the nominal command. Where moving the command onto
    its most violated plane meets every other row and the ball, that is the answer (the
    optimum of a relaxation that is feasible). Otherwise rows the ball implies
    (``b <= -R``) are dropped; of the rest, the ``max_rows`` with the least slack at
    the command are solved for, and the answer is checked against all of them: a
    drone whose answer violates one is solved again with the rows active at its
    answer and the most violated ones (an active-set step), and, should that not
    settle within a few rounds, with all of its rows (at most the 12 most critical).
    A drone whose chosen rows already have no common point stops there (more rows
    cannot have one either) with the fallback of :func:`project_acceleration`.

    Args:
        acc: ``(N, 3)`` commanded world accelerations [m/s^2] (gravity excluded).
        constraints: the reference's constraints, or None (``acc`` is returned).
        max_rows: most constraints solved for at once per drone.

    Returns:
        ``(N, 3)`` the filtered command (``acc`` itself when nothing changes).
    """
    if constraints is None:
        return acc
    nrm, b = constraints.normals, constraints.bounds
    if b.shape[1] == 0:
        return acc
    a0 = np.asarray(acc, dtype=np.float64)
    slack0, violated = violations(nrm, a0, b)
    bad = np.flatnonzero(violated)
    if bad.size == 0:
        return acc
    a0b, nb = a0[bad], nrm[bad]
    limit = np.ascontiguousarray(
        np.broadcast_to(np.asarray(constraints.limit, float), (a0.shape[0],))
    )
    # the common case first: the command moved onto its most violated plane meets every
    # other row and the ball; the optimum of that relaxation is then the answer
    out, radius, length, bb, score, eps, rows_max, missed_first = first_projection(
        nrm, b, slack0, a0, limit, bad
    )
    k = max(1, min(max_rows, rows_max))
    todo = np.flatnonzero(missed_first)
    for attempt in range(8 if todo.size else 0):
        # the rows active at the last answer first, then the most violated, then the nearest
        width = k if attempt < 7 else max(k, min(rows_max, _MAX_ALL))
        rows = np.argsort(score[todo], axis=1, kind="stable")[:, :width]
        sel_n = np.take_along_axis(nb[todo], rows[..., None], axis=1)
        sel_b = np.take_along_axis(bb[todo], rows, axis=1)
        got, feasible = project_acceleration(a0b[todo], sel_n, sel_b, radius[todo])
        out[todo] = got
        if width >= rows_max:
            break
        slack, _ = violations(nb[todo], np.ascontiguousarray(got), bb[todo])
        unit_slack = np.where(
            np.isfinite(bb[todo]), slack / np.maximum(length[todo], 1e-300), np.inf
        )
        chosen = np.zeros(unit_slack.shape, dtype=bool)
        np.put_along_axis(chosen, rows, True, axis=1)
        # a subset of the rows with no common point: neither have all of them (done)
        missed = (unit_slack < -eps).any(axis=1) & feasible
        if not missed.any():
            break
        active = chosen & (unit_slack <= eps)
        score[todo] = np.where(active, -np.inf, unit_slack)
        todo = todo[missed]
    result = a0.copy()
    result[bad] = out
    return result
