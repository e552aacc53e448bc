"""The mixer, compiled (Numba): its one implementation.

:class:`mjswarm.vehicle.mixer.Mixer` solves the allocation once and calls :func:`mix` per
tick over all drones (a batch's K x N rows in one call). The maths is described in
:mod:`mjswarm.vehicle.mixer`. The order of the arithmetic: sums run in index order from
their first term, the applied wrench ``w^2 @ alloc.T`` is a chain of fused multiply-adds in
index order (as OpenBLAS's ``dgemm`` sums it on x86-64; a single row went through NumPy's
``gemv`` before, which could differ in the last bit), ``_min`` and ``_max`` propagate NaN
as ``np.minimum`` and ``np.maximum`` do, and no ``fastmath``. :func:`wrench_of` is that
product alone (the ``rotor`` action mode's, :mod:`mjswarm.envs.actions`): one row gives
what it gives among many.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max, _min
from mjswarm.kernels.mpc import _fma


@_inline
def _apply(w2: np.ndarray, alloc: np.ndarray, out: np.ndarray) -> None:
    """``out (4,) = w2 (4,) @ alloc.T``, each sum a chain of fused multiply-adds in index
    order from zero."""
    for r in range(4):
        s = 0.0
        for c in range(4):
            s = _fma(w2[c], alloc[r, c], s)
        out[r] = s


@_jit
def wrench_of(w2: np.ndarray, alloc: np.ndarray) -> np.ndarray:
    """The wrench ``(N, 4)`` that squared rotor speeds ``w2`` ``(N, 4)`` [rad^2/s^2] apply
    through ``alloc`` (4, 4), row by row as :func:`mix` sums it."""
    n = w2.shape[0]
    out = np.empty((n, 4))
    for i in range(n):
        _apply(w2[i], alloc, out[i])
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
    alloc: np.ndarray,
) -> np.ndarray:
    """Rotor speeds within ``[0, sqrt(big)]`` for the desired ``wrench`` (N, 4) and the wrench
    they apply: ``(2, N, 4)`` (one array, so that handing it back is one conversion).

    ``inv_t`` (4, 4) maps a wrench to ``w^2`` (``w^2 = wrench @ inv_t``), ``alloc`` (4, 4)
    ``w^2`` to the wrench; ``sign`` (4,) is each rotor's yaw sign, ``p0, p1`` and ``m0, m1``
    the rotors of each spin group, ``big`` the largest ``w^2``, ``share`` the thrust
    column's ``w^2`` per newton, ``k_yaw`` the yaw column's size.
    """
    n = wrench.shape[0]
    out = np.empty((2, n, 4))
    speed, applied = out[0], out[1]
    w2 = np.empty(4)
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
            w2[c] = s
            speed[i, c] = math.sqrt(s)
        _apply(w2, alloc, applied[i])
    return out
