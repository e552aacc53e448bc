"""The compiled mixer and consensus (Numba). Imported only through :func:`mjswarm.kernels.active`.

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

import numba  # noqa: F401  (mjswarm.kernels.field imports without it, to say it is missing)
import numpy as np

from mjswarm.kernels.field import _jit, _max, _min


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
