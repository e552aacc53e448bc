"""The followers' consensus over the network, compiled (Numba): its one implementation.

:class:`mjswarm.planning.networked.NetworkedConsensus` makes three calls per step,
whatever the number of drones: :func:`outbox` (every drone's message), then, after the
exchange, :func:`follower_step` (the leader's newest message each follower holds, every
(follower, neighbour) pair's predicted error and weighted terms, each follower's own law
over the step, the leader's state dead-reckoned to now) and :func:`references` (the
references from the slots).  The maths is described in that module.

The order of the arithmetic is the one the law had in NumPy:

- a prediction by an age ``a`` is the Taylor polynomial summed from the lowest order up,
  ``p + v a + acc (a a / 2) + j (a a a / 6) + s (a a a a / 24)``;
- a weighted sum over the four horizontal orders is ``((b0 x0 + b1 x1) + b2 x2) + b3 x3``;
  a follower's terms are summed over its pairs in the graph's order (row-major);
- the horizontal transition's product ``Phi x`` is a chain of fused multiply-adds in index
  order from zero (:func:`mjswarm.kernels.mpc._fma`, as OpenBLAS's ``dgemm`` sums it on
  x86-64 with FMA);
- no ``fastmath``: nothing else is fused or reassociated.

Compilation is cached on disk (``cache=True``), as :mod:`mjswarm.kernels.planner`'s (after
an edit of :mod:`mjswarm.kernels.field` or :mod:`mjswarm.kernels.mpc`, whose functions
these inline, delete this package's ``__pycache__``).
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _min
from mjswarm.kernels.mpc import _fma


@_inline
def _taylor_into(out: np.ndarray, m: np.ndarray, a: float) -> None:
    """``out`` (5, 3): the position, velocity, acceleration, jerk and snap of message
    ``m`` (19,) carried forward by ``a`` [s] (snap held)."""
    a2 = a * a / 2.0
    a3 = a * a * a / 6.0
    a4 = a * a * a * a / 24.0
    for c in range(3):
        p, v, acc, j, s = m[1 + c], m[4 + c], m[7 + c], m[10 + c], m[13 + c]
        out[0, c] = p + v * a + acc * a2 + j * a3 + s * a4
        out[1, c] = v + acc * a + j * a2 + s * a3
        out[2, c] = acc + j * a + s * a2
        out[3, c] = j + s * a
        out[4, c] = s


@_inline
def _weighted4(b: np.ndarray, x: np.ndarray, c: int) -> float:
    """``sum_k b[k] x[k, c]`` over k = 0..3, from the lowest order up."""
    return ((b[0] * x[0, c] + b[1] * x[1, c]) + b[2] * x[2, c]) + b[3] * x[3, c]


# fmt: off
@_jit
def outbox(sent: np.ndarray, err: np.ndarray, fol: np.ndarray, lead: int, time: float,
           dt: float, leader_state: np.ndarray, yaw: float, yaw_rate: float,
           yaw_acc: float) -> None:
    # fmt: on
    """Every drone's message ``sent`` (N, 19), written: the followers' errors ``err``
    (F, 5, 3) as of their last step (``time - dt``), the leader's reference state
    ``leader_state`` (4, 3) (position ... jerk, snap zero) and heading at ``time`` [s]."""
    sent[:, :] = 0.0
    sent[:, 0] = time - dt
    for f in range(fol.size):
        i = fol[f]
        for k in range(5):
            for c in range(3):
                sent[i, 1 + 3 * k + c] = err[f, k, c]
    sent[lead, 0] = time
    for k in range(4):
        for c in range(3):
            sent[lead, 1 + 3 * k + c] = leader_state[k, c]
    sent[lead, 16] = yaw
    sent[lead, 17] = yaw_rate
    sent[lead, 18] = yaw_acc


# fmt: off
@_jit
def follower_step(err: np.ndarray, lead_msg: np.ndarray, lm: np.ndarray, start: np.ndarray,
                  stamp: np.ndarray, state: np.ndarray, fol: np.ndarray, lead: int,
                  epoch: float, pair_f: np.ndarray, pair_j: np.ndarray, pair_w: np.ndarray,
                  d: np.ndarray, beta: np.ndarray, gamma: np.ndarray, phi_h: np.ndarray,
                  gam_h: np.ndarray, phi_v: np.ndarray, gam_v: np.ndarray, time: float,
                  dt: float, horizon: float) -> bool:
    # fmt: on
    """One step of every follower's law from its inbox; whether all predict one heading.

    Args:
        err: (F, 5, 3) each follower's error and its derivatives, stepped in place.
        lead_msg: (F, 19) the leader's newest message each holds, updated in place.
        lm: (F, 19) written: ``lead_msg`` dead-reckoned to ``time`` (by its derivatives up
            to ``horizon`` [s] of age, at its velocity and yaw rate beyond).
        start: (N, 19) every drone's message at the reset (held before a first message).
        stamp, state: the inbox, (N, N) [s] and (N, N, 19) (receiver, sender).
        fol: (F,) the followers; lead: the leader; epoch: [s] messages stamped at or
            before it are ignored.
        pair_f, pair_j, pair_w: (P,) the graph's (follower row, neighbour, weight) pairs,
            leader and self left out, in row-major order.
        d: (F,) each follower's total weight (the leader's included).
        beta: (4,), gamma: (2,) the gains.
        phi_h: (F, 4, 4), gam_h: (F, 4), phi_v: (F, 2, 2), gam_v: (F, 2): each follower's
            transition over ``dt`` with a held input.
        time, dt: [s] now and the step.
    """
    nf = fol.size
    for f in range(nf):
        i = fol[f]
        if stamp[i, lead] > epoch:
            lead_msg[f, :] = state[i, lead, :]
    # per follower, weighted: [held snap input (2), held vertical input, snap input at the
    # end (2), vertical u, u', u'' at the end]
    sums = np.zeros((nf, 8))
    mid = np.empty((5, 3))
    end = np.empty((5, 3))
    g0, g1 = gamma[0], gamma[1]
    for p in range(pair_f.size):
        f, j, w = pair_f[p], pair_j[p], pair_w[p]
        i = fol[f]
        held = state[i, j] if stamp[i, j] > epoch else start[j]
        age = time - held[0]
        _taylor_into(mid, held, _min(age - 0.5 * dt, dt))
        _taylor_into(end, held, _min(age, dt))
        sums[f, 0] += _weighted4(beta, mid, 0) * w
        sums[f, 1] += _weighted4(beta, mid, 1) * w
        sums[f, 2] += (mid[0, 2] * g0 + mid[1, 2] * g1) * w
        sums[f, 3] += _weighted4(beta, end, 0) * w
        sums[f, 4] += _weighted4(beta, end, 1) * w
        sums[f, 5] += (end[0, 2] * g0 + end[1, 2] * g1) * w
        sums[f, 6] += (end[1, 2] * g0 + end[2, 2] * g1) * w
        sums[f, 7] += (end[2, 2] * g0 + end[3, 2] * g1) * w
    xh = np.empty((4, 2))
    for f in range(nf):
        e = err[f]
        for r in range(4):
            for c in range(2):
                s = 0.0
                for q in range(4):
                    s = _fma(phi_h[f, r, q], e[q, c], s)
                xh[r, c] = s + gam_h[f, r] * sums[f, c]
        z0 = (phi_v[f, 0, 0] * e[0, 2] + phi_v[f, 0, 1] * e[1, 2]) + gam_v[f, 0] * sums[f, 2]
        z1 = (phi_v[f, 1, 0] * e[0, 2] + phi_v[f, 1, 1] * e[1, 2]) + gam_v[f, 1] * sums[f, 2]
        for r in range(4):
            for c in range(2):
                e[r, c] = xh[r, c]
        e[0, 2] = z0
        e[1, 2] = z1
        nd = -d[f]
        for c in range(2):  # the horizontal snap at the step's end
            e[4, c] = nd * _weighted4(beta, e, c) + sums[f, 3 + c]
        for k in range(2, 5):  # xi_z^(k) = -d (g0 xi_z^(k-2) + g1 xi_z^(k-1)) + u^(k-2)
            e[k, 2] = nd * (g0 * e[k - 2, 2] + g1 * e[k - 1, 2]) + sums[f, 3 + k]
    one = True
    for f in range(nf):
        m = lead_msg[f]
        age = time - m[0]
        a = _min(age, horizon)
        out = lm[f]
        out[0] = m[0] + a
        _taylor_into(end, m, a)
        for k in range(5):
            for c in range(3):
                out[1 + 3 * k + c] = end[k, c]
        out[16] = m[16] + m[17] * a + m[18] * (a * a / 2.0)
        out[17] = m[17] + m[18] * a
        out[18] = m[18]
        extra = age - horizon
        if extra > 0.0:  # beyond the horizon: at the velocity and yaw rate then
            out[0] += extra
            for c in range(3):
                out[1 + c] += out[4 + c] * extra
            out[7:16] = 0.0
            out[16] += out[17] * extra
            out[18] = 0.0
        for k in range(16, 19):
            if out[k] != lm[0, k]:
                one = False
    return one


# fmt: off
@_jit
def references(out: np.ndarray, lm: np.ndarray, offsets: np.ndarray, err: np.ndarray,
               fol: np.ndarray, lead: int, sent: np.ndarray) -> None:
    # fmt: on
    """The references ``out`` (4, N, 3) (position ... jerk), written: the leader's row its
    message ``sent[lead]``, each follower's the leader's predicted state ``lm`` (F, 19)
    plus its slot's offset ``offsets`` (4, F, 3) plus its error ``err`` (F, 5, 3)."""
    for k in range(4):
        for c in range(3):
            out[k, lead, c] = sent[lead, 1 + 3 * k + c]
            for f in range(fol.size):
                out[k, fol[f], c] = lm[f, 1 + 3 * k + c] + offsets[k, f, c] + err[f, k, c]
