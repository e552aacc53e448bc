"""The guided planner's file along the leader's track, compiled (Numba): where along the
track points lie (:meth:`mjswarm.planning.filing.LeaderTrack.behind_at`) and the goal
velocities that draw followers to goals that stay put
(:func:`mjswarm.planning.guided.drawn_to`).

NumPy's arithmetic in its order, no ``fastmath``: a 3-vector's norm is ``sqrt((x0^2 +
x1^2) + x2^2)`` (``np.linalg.norm`` along a row), a squared planar distance ``d0^2 +
d1^2`` (``einsum``'s), the track's lengths a running sum from its first segment
(``np.cumsum``), the nearest point the first of the least (``np.argmin``, a NaN the
first NaN), ``np.maximum`` and ``np.minimum`` NaN winning.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _jit, _max, _min


@_jit
def behind_at(
    leader: np.ndarray, back: np.ndarray, back_seg: np.ndarray, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """``(A + B,)`` the track's length [m] behind ``leader`` ``(3,)`` [m] at the track
    point nearest (in the plane) each of ``a`` ``(A, 2+)`` then ``b`` ``(B, 2+)`` [m]; the
    track is ``leader`` then the trail ``back`` ``(P, 3)`` [m] newest first, whose
    segments are ``back_seg`` ``(P - 1,)`` [m] long."""
    p = back.shape[0]
    behind = np.empty(p + 1)
    behind[0] = 0.0
    d0, d1, d2 = back[0, 0] - leader[0], back[0, 1] - leader[1], back[0, 2] - leader[2]
    run = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    behind[1] = run
    for k in range(p - 1):
        run = run + back_seg[k]
        behind[k + 2] = run
    na = a.shape[0]
    out = np.empty(na + b.shape[0])
    for w in range(out.shape[0]):
        x = a[w, 0] if w < na else b[w - na, 0]
        y = a[w, 1] if w < na else b[w - na, 1]
        g0, g1 = leader[0] - x, leader[1] - y
        least = g0 * g0 + g1 * g1
        at = 0
        if least == least:
            for k in range(p):
                g0, g1 = back[k, 0] - x, back[k, 1] - y
                d = g0 * g0 + g1 * g1
                if d != d:
                    at = k + 1
                    break
                if d < least:
                    least, at = d, k + 1
        out[w] = behind[at]
    return out


@_jit
def drawn_to(
    ref: np.ndarray, goals: np.ndarray, speed: float, reach: float, tiny: float
) -> np.ndarray:
    """``(W, 3)`` [m/s] the goal velocities drawing references ``ref`` ``(W, 3)`` [m] to
    ``goals`` ``(W, 3)`` [m]: the gap times ``min(speed / reach, speed / max(|gap|,
    tiny))``."""
    out = np.empty((ref.shape[0], 3))
    near = speed / reach
    for w in range(ref.shape[0]):
        g0, g1, g2 = goals[w, 0] - ref[w, 0], goals[w, 1] - ref[w, 1], goals[w, 2] - ref[w, 2]
        dist = _max(math.sqrt((g0 * g0 + g1 * g1) + g2 * g2), tiny)
        f = _min(near, speed / dist)
        out[w, 0], out[w, 1], out[w, 2] = g0 * f, g1 * f, g2 * f
    return out
