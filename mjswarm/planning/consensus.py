"""The paper's consensus laws (eqs. 22-23) for the followers' references, and their gains.

See :mod:`mjswarm.planning.formation` for the slot geometry and the error dynamics.
No MuJoCo import here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.fft
import scipy.linalg

from mjswarm.errors import ConfigError
from mjswarm.network.graphs import chain
from mjswarm.planning.formation import (
    Formation,
    _readonly,
    _rotating_offset,
)

# --------------------------------------------------------------------------------------------
# Consensus gains and the communication graph
# --------------------------------------------------------------------------------------------


def _default_beta() -> np.ndarray:
    return np.array([16.0, 32.0, 24.0, 8.0])


def _default_gamma() -> np.ndarray:
    return np.array([4.0, 3.0])


@dataclass(frozen=True, eq=False)
class ConsensusGains:
    """Gains of the consensus laws (eqs. 22-23).

    Attributes:
        beta: shape (4,), [beta0, beta1, beta2, beta3] of the horizontal law, units
            [1/s^4, 1/s^3, 1/s^2, 1/s] (per unit edge weight).
        gamma: shape (2,), [gamma0, gamma1] of the vertical law, [1/s^2, 1/s].

    Defaults: beta = (16, 32, 24, 8), the coefficients of (s + 2)^4, and gamma = (4, 3).
    With :func:`default_adjacency` the eigenvalues of H lie in [1, 5).  At lambda = 1 (the
    mode in which all followers are off their slot by the same amount) the four horizontal
    poles sit at -2 1/s: no overshoot, 1 % of an initial slot error left after about 5 s and
    0.1 % after about 6.5 s; over the whole of [1, 5) the slowest pole stays left of
    -1.02 1/s with damping ratio >= 0.72 (1 cm from 10 m within about 8 s).  Vertically
    s^2 + 3 lambda s + 4 lambda has damping 0.75 at lambda = 1 and its slowest pole left of
    -1.47 1/s on [1, 5) (1 % after about 3.3 s).  A 1 m initial error asks for at most about
    0.5 m/s^2 horizontally.  They satisfy every condition of :func:`check_gains` with margin
    (lambda_min = 1 > 0.2).

    Only shape and finiteness are checked here; :func:`check_gains` checks stability.
    """

    beta: np.ndarray = field(default_factory=_default_beta)
    gamma: np.ndarray = field(default_factory=_default_gamma)

    def __post_init__(self) -> None:
        for name, size in (("beta", 4), ("gamma", 2)):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape != (size,):
                raise ConfigError(
                    f"consensus gain {name} must have shape ({size},); got {arr.shape}"
                )
            if not np.isfinite(arr).all():
                raise ConfigError(f"consensus gain {name} must be finite; got {arr.tolist()}")
            object.__setattr__(self, name, _readonly(arr))


def default_adjacency(n: int, *, leader: int = 0) -> np.ndarray:
    """The default communication graph, shape (N, N), weights 0 or 1.

    Every follower sees the leader, and each follower sees the followers just before and
    after it in drone-index order (an undirected chain).  H = L_chain + I then has its
    eigenvalues in [1, 5) for any N, so the default gains work for any swarm size.  It is
    the network's graph ``chain`` (:func:`mjswarm.network.graphs.chain`).
    """
    return chain(n, leader=leader)


def _check_adjacency(adjacency: np.ndarray, leader: int) -> np.ndarray:
    adj = np.asarray(adjacency, dtype=np.float64)
    if adj.ndim != 2 or adj.shape[0] != adj.shape[1] or adj.shape[0] < 1:
        raise ConfigError(f"adjacency must be a square (N, N) matrix; got shape {adj.shape}")
    n = adj.shape[0]
    if isinstance(leader, bool) or not isinstance(leader, int | np.integer):
        raise ConfigError(f"leader must be an integer index; got {leader!r}")
    if not 0 <= leader < n:
        raise ConfigError(f"leader index {leader} out of range; valid: 0..{n - 1}")
    if not np.isfinite(adj).all():
        raise ConfigError("adjacency must be finite")
    if (adj < 0).any():
        i, j = (int(x) for x in np.argwhere(adj < 0)[0])
        raise ConfigError(f"adjacency weights must be >= 0; got a[{i}, {j}] = {adj[i, j]}")
    return adj


def leader_matrix(adjacency: np.ndarray, *, leader: int = 0) -> np.ndarray:
    """H = L_followers + diag(a_i,leader), shape (N - 1, N - 1), followers in index order.

    ``adjacency[i, j] > 0`` means drone i uses the state of drone j (weight a_ij); the
    diagonal and the leader's row are ignored (the leader flies its own path).
    """
    adj = _check_adjacency(adjacency, leader)
    n = adj.shape[0]
    fol = np.flatnonzero(np.arange(n) != leader)
    a = adj[np.ix_(fol, fol)].copy()
    np.fill_diagonal(a, 0.0)
    return np.diag(a.sum(axis=1) + adj[fol, leader]) - a


def _unreached(adj: np.ndarray, leader: int) -> list[int]:
    """Followers with no chain of links j -> ... -> i starting at the leader."""
    n = adj.shape[0]
    seen = np.zeros(n, dtype=bool)
    seen[leader] = True
    frontier = [leader]
    while frontier:
        j = frontier.pop()
        for i in np.flatnonzero((adj[:, j] > 0) & ~seen):
            if i == leader:
                continue
            seen[i] = True
            frontier.append(int(i))
    return [int(i) for i in np.flatnonzero(~seen)]


def check_gains(gains: ConsensusGains, adjacency: np.ndarray, *, leader: int = 0) -> None:
    """Raise :class:`ConfigError` unless the consensus laws are asymptotically stable.

    For each eigenvalue lam of H (:func:`leader_matrix`) the horizontal slot error obeys
    s^4 + lam (beta3 s^3 + beta2 s^2 + beta1 s + beta0) = 0.  For real lam > 0 the
    Routh-Hurwitz conditions of this quartic (a3 > 0, ..., a0 > 0, a3 a2 > a1,
    a3 a2 a1 > a1^2 + a3^2 a0 with a_k = lam beta_k) are, all necessary and together
    sufficient:

    1. beta_k > 0 for k = 0..3 (and lam > 0, which holds when every follower is linked to
       the leader, directly or through other followers: checked as a graph condition);
    2. beta1 beta2 > beta0 beta3;
    3. lam > beta1 / (beta2 beta3) (from a3 a2 > a1; implied by 4 when 1 and 2 hold, but
       checked for a clearer message);
    4. lam > beta1^2 / (beta1 beta2 beta3 - beta0 beta3^2).

    Conditions 1, 2 and 4 are the paper's eq. 22; 3 and 4 are checked at
    lambda_min = the smallest real part of the eigenvalues of H.  Vertically
    s^2 + lam (gamma1 s + gamma0) needs gamma0, gamma1 > 0 (eq. 23).  For an undirected
    graph H is symmetric and these are exact; a directed graph can give complex lam, for
    which the closed-form conditions are not sufficient, so every eigenvalue's polynomials
    are also solved and all roots must lie in the open left half-plane.

    Args:
        gains: the gains.
        adjacency: shape (N, N), a_ij >= 0, see :func:`leader_matrix`.
        leader: the leader's index.
    """
    adj = _check_adjacency(adjacency, leader)
    b0, b1, b2, b3 = (float(x) for x in gains.beta)
    g0, g1 = (float(x) for x in gains.gamma)
    for k, b in enumerate((b0, b1, b2, b3)):
        if not b > 0.0:
            raise ConfigError(f"consensus gain beta{k} must be > 0; got {b}")
    for k, g in enumerate((g0, g1)):
        if not g > 0.0:
            raise ConfigError(f"consensus gain gamma{k} must be > 0; got {g}")
    if not b1 * b2 > b0 * b3:
        raise ConfigError(
            f"consensus gains violate beta1*beta2 > beta0*beta3: {b1 * b2:.6g} <= {b0 * b3:.6g}"
        )
    unreached = _unreached(adj, leader)
    if unreached:
        raise ConfigError(
            f"followers {unreached} are not linked to the leader {leader}, directly or through "
            "other followers; every follower needs a chain of adjacency links from the leader"
        )
    if adj.shape[0] == 1:
        return
    h = leader_matrix(adj, leader=leader)
    # a symmetric H (undirected links) has real eigenvalues: the symmetric solver is
    # several times faster, which matters for swarms of hundreds
    lam = np.linalg.eigvalsh(h) if np.array_equal(h, h.T) else np.linalg.eigvals(h)
    lam_min = float(lam.real.min())
    bound3 = b1 / (b2 * b3)
    if not lam_min > bound3:
        raise ConfigError(
            f"consensus gains need lambda_min(H) > beta1/(beta2*beta3) = {bound3:.6g}; "
            f"got lambda_min = {lam_min:.6g}"
        )
    bound4 = b1**2 / (b1 * b2 * b3 - b0 * b3**2)
    if not lam_min > bound4:
        raise ConfigError(
            f"consensus gains need lambda_min(H) > beta1^2/(beta1*beta2*beta3 - beta0*beta3^2)"
            f" = {bound4:.6g}; got lambda_min = {lam_min:.6g}"
        )
    for lam_i in lam[np.abs(np.imag(lam)) > 1e-12]:
        horiz = np.roots([1.0, lam_i * b3, lam_i * b2, lam_i * b1, lam_i * b0])
        vert = np.roots([1.0, lam_i * g1, lam_i * g0])
        if horiz.real.max() >= 0.0 or vert.real.max() >= 0.0:
            raise ConfigError(
                f"the directed graph's eigenvalue lambda = {complex(lam_i):.4g} makes the "
                "consensus unstable with these gains; use symmetric links or lower beta3"
            )


__all__ = [
    "ConsensusGains",
    "ConsensusPlanner",
    "check_gains",
    "default_adjacency",
    "leader_matrix",
    "scalar_loops",
]


# --------------------------------------------------------------------------------------------
# The consensus planner
# --------------------------------------------------------------------------------------------


#: From this many followers on, a symmetric H is propagated mode by mode (see
#: :class:`_Modes`); below it one dense matrix exponential of the whole loop is cheaper.
_MODAL_MIN_FOLLOWERS = 16


class _Modes:
    """Eigenbasis of a symmetric H = V diag(lam) V^T, shape (F, F), with products by V.

    In the eigenbasis the closed loop xi^(4) = -sum_k beta_k H xi^(k) splits into F
    independent scalar chains, mode k with lam_k in place of H: each is propagated exactly
    by its own 4 x 4 (2 x 2 vertically) matrix exponential, O(F) per step instead of the
    O(F^2) of the dense (4F x 4F) transition, and the set-up is F tiny exponentials
    instead of one of size 4F.

    For the default graph (and any H = w L_path + c I: a chain in index order with equal
    weights w and every follower linked to the leader with the same weight c) the
    eigenvectors are the orthonormal DCT-II basis and lam_k = c + 4 w sin^2(pi k / 2F),
    so products by V and V^T are fast cosine transforms, O(F log F); otherwise V comes from
    ``numpy.linalg.eigh`` and a product costs O(F^2) (still one per step).
    """

    def __init__(self, h: np.ndarray) -> None:
        f = h.shape[0]
        self.v: np.ndarray | None = None
        path = _path_weights(h)
        if path is not None:
            w, c = path
            self.lam = c + 4.0 * w * np.sin(np.pi * np.arange(f) / (2.0 * f)) ** 2
        else:
            self.lam, self.v = np.linalg.eigh(h)

    def to_modes(self, x: np.ndarray) -> np.ndarray:
        """V^T x for x of shape (F, k)."""
        if self.v is None:
            return np.asarray(scipy.fft.dct(x, type=2, norm="ortho", axis=0))
        return self.v.T @ x

    def to_nodes(self, z: np.ndarray) -> np.ndarray:
        """V z for z of shape (F, k)."""
        if self.v is None:
            return np.asarray(scipy.fft.idct(z, type=2, norm="ortho", axis=0))
        return self.v @ z


def _expm_batch(a: np.ndarray) -> np.ndarray:
    """Matrix exponentials of a stack of small matrices, shape (K, n, n).

    Scaling and squaring with a degree-18 Taylor polynomial: each matrix is scaled by
    2^-s to a 1-norm <= 1/2 (truncation error below 1e-19 of the norm), the polynomial is
    evaluated by Horner's rule and squared back s times. All in batched products, so a
    thousand 4 x 4 exponentials cost a few hundred microseconds (a loop over
    ``scipy.linalg.expm`` costs a Python call and several BLAS calls per matrix).
    """
    norm = np.abs(a).sum(axis=-2).max(axis=-1)  # 1-norms, (K,)
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5))).astype(int)
    x = a / np.ldexp(1.0, s)[:, None, None]
    eye = np.broadcast_to(np.eye(a.shape[-1]), a.shape)
    out = eye + x / 18.0
    for k in range(17, 0, -1):
        out = eye + np.matmul(x, out) / k
    for level in range(int(s.max(initial=0))):
        squared = np.matmul(out, out)
        more = s > level
        out = np.where(more[:, None, None], squared, out)
    return np.ascontiguousarray(out)


def _path_weights(h: np.ndarray) -> tuple[float, float] | None:
    """``(w, c)`` when H = w L_path + c I (chain in index order), else None."""
    f = h.shape[0]
    if f < 2:
        return None
    w = -float(h[0, 1])
    c = float(h[0, 0]) - w
    if not w > 0.0:
        return None
    ref = np.diag(np.full(f, 2.0 * w + c))
    ref[0, 0] = ref[-1, -1] = w + c
    idx = np.arange(f - 1)
    ref[idx, idx + 1] = ref[idx + 1, idx] = -w
    scale = float(np.abs(h).max())
    return (w, c) if np.allclose(h, ref, rtol=0.0, atol=1e-14 * scale) else None


def scalar_loops(lam: np.ndarray, gains: ConsensusGains) -> tuple[np.ndarray, np.ndarray]:
    """The laws' scalar closed loops for weights ``lam`` (K,): (K, 4, 4) and (K, 2, 2).

    Horizontally [xi, xi', xi'', xi''']' with xi'''' = -lam sum_k beta_k xi^(k), vertically
    [z, z']' with z'' = -lam (gamma0 z + gamma1 z'): one mode of H (lam an eigenvalue), or
    one follower's own part of its law (lam its total weight).
    """
    k = lam.size
    b, g = gains.beta, gains.gamma
    a_h = np.zeros((k, 4, 4))
    a_h[:, 0, 1] = a_h[:, 1, 2] = a_h[:, 2, 3] = 1.0
    a_h[:, 3, :] = -lam[:, None] * b[None, :]
    a_v = np.zeros((k, 2, 2))
    a_v[:, 0, 1] = 1.0
    a_v[:, 1, 0] = -g[0] * lam
    a_v[:, 1, 1] = -g[1] * lam
    return a_h, a_v


def _vec3(name: str, value: np.ndarray | Sequence[float]) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise ConfigError(f"{name} must have shape (3,); got {arr.shape}")
    return arr


class ConsensusPlanner:
    """Reference states of all drones from the consensus laws of eqs. 22-23.

    Each follower keeps a reference: position, velocity, acceleration and jerk horizontally
    (a 4th-order chain driven by the snap M_i), position and velocity vertically (driven by
    the acceleration T_i).  The slot feedforward is added (see the module docstring), so the
    state kept is the slot error xi = reference - slot, propagated exactly over each ``dt``
    by the matrix exponential of the closed loop (cached per ``dt``).  The leader's row of
    every output is the leader's own state.

    Cost: with fewer than 16 followers, or a directed graph, one dense exponential of the
    whole loop (4F x 4F horizontally): O(F^2) per step, O(F^3) to set up.  From 16
    followers on, a symmetric H (undirected links, the default) is diagonalised once and
    each mode propagated by its own exact 4 x 4 / 2 x 2 exponential, the state kept in
    modal coordinates (:class:`_Modes`): O(F) per step plus one product by the eigenvectors,
    a fast cosine transform, O(F log F), for the default chain.  Both are exact; they
    differ by rounding.

    Use: construct once, :meth:`reset` with the drones' actual positions (and velocities)
    and the leader's state at the start, then call :meth:`step` once per control tick with
    the leader's state at the new time and the time elapsed since the previous call.
    Without :meth:`reset` the references start on their slots.

    Args:
        formation: the slots.
        gains: the gains; default :class:`ConsensusGains` ().
        adjacency: shape (N, N), see :func:`leader_matrix`; default
            :func:`default_adjacency`.
        check: run :func:`check_gains` (``False`` only to study unstable gains).
    """

    def __init__(
        self,
        formation: Formation,
        gains: ConsensusGains | None = None,
        *,
        adjacency: np.ndarray | None = None,
        check: bool = True,
    ) -> None:
        self.formation = formation
        self.gains = ConsensusGains() if gains is None else gains
        n = formation.n
        adj = default_adjacency(n, leader=formation.leader) if adjacency is None else adjacency
        adj = _check_adjacency(adj, formation.leader)
        if adj.shape != (n, n):
            raise ConfigError(f"adjacency must have shape ({n}, {n}); got {adj.shape}")
        if check:
            check_gains(self.gains, adj, leader=formation.leader)
        self.adjacency = _readonly(adj)
        self._fol = formation.followers
        f = self._fol.size
        h = leader_matrix(adj, leader=formation.leader)
        self._h = h
        self._phi: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        # the compiled step's memory has a world axis in front (one world here)
        self._jerk_w = np.zeros((1, n, 3))
        self._jerk = self._jerk_w[0]
        self._offset_key: tuple[float, float, float] | None = None
        self._offset: tuple[np.ndarray, ...] = ()
        self._offset_stack: np.ndarray | None = None  # the offsets stacked, (4, N, 3)
        # the followers as a slice where they are contiguous (faster than an index array)
        lead = formation.leader
        self._rows: slice | np.ndarray = (
            slice(1, n) if lead == 0 else slice(0, n - 1) if lead == n - 1 else self._fol
        )
        # symmetric H and many followers: mode by mode (O(F) per step, see _Modes)
        self._modes = _Modes(h) if f >= _MODAL_MIN_FOLLOWERS and np.array_equal(h, h.T) else None
        if self._modes is not None:
            self._zh = np.zeros((f, 4, 2))  # modal [xi, xi', xi'', xi'''], x-y columns
            self._zv = np.zeros((f, 2, 1))  # modal [xi_z, xi_z']
            self._zbuf = np.empty((f, 12))
            self._err = np.zeros((4, n, 3))
            return
        b = self.gains.beta
        g = self.gains.gamma
        eye = np.eye(f)
        a_h = np.zeros((4 * f, 4 * f))
        for k in range(3):
            a_h[k * f : (k + 1) * f, (k + 1) * f : (k + 2) * f] = eye
        for k in range(4):
            a_h[3 * f :, k * f : (k + 1) * f] = -b[k] * h
        a_v = np.zeros((2 * f, 2 * f))
        a_v[:f, f:] = eye
        a_v[f:, :f] = -g[0] * h
        a_v[f:, f:] = -g[1] * h
        self._a_h = a_h
        self._a_v = a_v
        # [xi, xi', xi'', xi'''] stacked, x-y columns, and [xi_z, xi_z']
        self._xh_w, self._xv_w = np.zeros((1, 4 * f, 2)), np.zeros((1, 2 * f))
        self._xh, self._xv = self._xh_w[0], self._xv_w[0]

    # ---- state ------------------------------------------------------------------------

    @property
    def errors(self) -> np.ndarray:
        """Reference minus slot, shape (N, 3) [m]; the leader's row is 0."""
        f = self._fol.size
        out = np.zeros((self.formation.n, 3))
        if self._modes is not None:
            z = np.concatenate([self._zh[:, 0], self._zv[:, 0]], axis=1)  # (F, 3)
            out[self._fol] = self._modes.to_nodes(z)
            return out
        out[self._fol, :2] = self._xh[:f]
        out[self._fol, 2] = self._xv[:f]
        return out

    @property
    def jerk(self) -> np.ndarray:
        """Reference jerk of the last :meth:`step`, shape (N, 3) [m/s^3] (yaw jerk taken 0)."""
        return self._jerk.copy()

    def _transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigError(f"planner time step dt must be a finite value > 0 s; got {dt}")
        cached = self._phi.get(dt)
        if cached is None:
            if len(self._phi) >= 8:
                self._phi.pop(next(iter(self._phi)))
            if self._modes is not None:
                cached = self._modal_transition(dt)
            else:
                cached = (scipy.linalg.expm(self._a_h * dt), scipy.linalg.expm(self._a_v * dt))
            self._phi[dt] = cached
        return cached

    def _modal_transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-mode exact transitions over ``dt``: shapes (F, 4, 4) and (F, 2, 2)."""
        assert self._modes is not None
        a_h, a_v = scalar_loops(self._modes.lam, self.gains)
        return _expm_batch(a_h * dt), _expm_batch(a_v * dt)

    def _offsets(self, yaw: float, yaw_rate: float, yaw_acc: float) -> tuple[np.ndarray, ...]:
        """The slots' offsets from the leader and their first three derivatives, (N, 3)."""
        key = (float(yaw), float(yaw_rate), float(yaw_acc))
        if self._offset_key != key:  # a leader holding its heading: computed once
            self._offset = _rotating_offset(
                self.formation, np.asarray(key[0]), np.asarray(key[1]), np.asarray(key[2])
            )
            self._offset_key = key
            self._offset_stack = None
        return self._offset

    def _slots(
        self,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        leader_acc: np.ndarray,
        leader_jerk: np.ndarray,
        yaw: float,
        yaw_rate: float,
        yaw_acc: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r, dr, ddr, dddr = self._offsets(yaw, yaw_rate, yaw_acc)
        return (
            _vec3("leader_pos", leader_pos) + r,
            _vec3("leader_vel", leader_vel) + dr,
            _vec3("leader_acc", leader_acc) + ddr,
            _vec3("leader_jerk", leader_jerk) + dddr,
        )

    def reset(
        self,
        positions: np.ndarray,
        velocities: np.ndarray | None = None,
        *,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        leader_acc: np.ndarray | None = None,
        leader_jerk: np.ndarray | None = None,
        leader_yaw: float,
        leader_yaw_rate: float = 0.0,
        leader_yaw_acc: float = 0.0,
        accelerations: np.ndarray | None = None,
    ) -> None:
        """Start every follower's reference at its drone's actual state.

        Args:
            positions: shape (N, 3) [m], the drones' positions (the leader's row unused).
            velocities: shape (N, 3) [m/s]; ``None`` means at rest.
            leader_pos, leader_vel, leader_acc, leader_jerk: shape (3,), the leader's state
                now [m, m/s, m/s^2, m/s^3]; acceleration and jerk default to zero.
            leader_yaw, leader_yaw_rate, leader_yaw_acc: [rad, rad/s, rad/s^2].
            accelerations: shape (N, 3) [m/s^2]; ``None`` means zero.  The reference jerk
                starts at zero.

        Horizontally the reference then leaves the drones smoothly (its acceleration and jerk
        start at the given values; only the snap jumps).  Vertically the law is of second
        order (eq. 23), so the reference acceleration jumps at the reset to about
        -lam (gamma0 dz + gamma1 dvz) for an altitude error dz (lam in [1, 5) for the default
        graph, 4 to 20 m/s^2 per metre with the default gains): reset with the drones near
        their slot altitude, for instance once they have taken off.
        """
        n = self.formation.n
        zeros = np.zeros(3)
        pos = np.asarray(positions, dtype=np.float64)
        vel = np.zeros((n, 3)) if velocities is None else np.asarray(velocities, float)
        acc = np.zeros((n, 3)) if accelerations is None else np.asarray(accelerations, float)
        for name, arr in (("positions", pos), ("velocities", vel), ("accelerations", acc)):
            if arr.shape != (n, 3):
                raise ConfigError(f"{name} must have shape ({n}, 3); got {arr.shape}")
            if not np.isfinite(arr).all():
                raise ConfigError(f"{name} must be finite")
        sp, sv, sa, sj = self._slots(
            leader_pos,
            leader_vel,
            zeros if leader_acc is None else leader_acc,
            zeros if leader_jerk is None else leader_jerk,
            leader_yaw,
            leader_yaw_rate,
            leader_yaw_acc,
        )
        fol = self._fol
        f = fol.size
        self._jerk[:] = 0.0
        if self._modes is not None:
            x = np.empty((f, 4, 3))
            x[:, 0] = (pos - sp)[fol]
            x[:, 1] = (vel - sv)[fol]
            x[:, 2, :2] = (acc - sa)[fol, :2]
            x[:, 3, :2] = -sj[fol, :2]
            z = self._modes.to_modes(
                np.concatenate([x[:, :, :2].reshape(f, 8), x[:, :2, 2]], axis=1)
            )
            self._zh = np.ascontiguousarray(z[:, :8].reshape(f, 4, 2))
            self._zv = np.ascontiguousarray(z[:, 8:10].reshape(f, 2, 1))
            return
        self._xh[:f] = (pos - sp)[fol, :2]
        self._xh[f : 2 * f] = (vel - sv)[fol, :2]
        self._xh[2 * f : 3 * f] = (acc - sa)[fol, :2]
        self._xh[3 * f :] = -sj[fol, :2]
        self._xv[:f] = (pos - sp)[fol, 2]
        self._xv[f:] = (vel - sv)[fol, 2]

    def step(
        self,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        *,
        leader_acc: np.ndarray,
        leader_jerk: np.ndarray,
        leader_yaw: float,
        leader_yaw_rate: float,
        leader_yaw_acc: float = 0.0,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance the references by ``dt`` and return them at the new time.

        Args:
            leader_pos, leader_vel, leader_acc, leader_jerk: shape (3,), the leader's state
                at the new time [m, m/s, m/s^2, m/s^3], world frame.
            leader_yaw, leader_yaw_rate, leader_yaw_acc: [rad, rad/s, rad/s^2] at that time.
            dt: [s] time since the previous call (or since :meth:`reset`), > 0.

        Returns:
            (pos, vel, acc), each shape (N, 3), world frame; the leader's row is the
            leader's own state.  The reference jerk is in :attr:`jerk`.
        """
        phi_h, phi_v = self._transition(dt)
        if self._modes is None:
            lead = np.stack(
                [
                    _vec3("leader_pos", leader_pos),
                    _vec3("leader_vel", leader_vel),
                    _vec3("leader_acc", leader_acc),
                    _vec3("leader_jerk", leader_jerk),
                ]
            )  # checked before the state moves
            out = (_planner or _planner_kernels()).consensus_step(
                self._jerk_w, self._xh_w, self._xv_w, phi_h[None], phi_v[None], self._h[None],
                self.gains.gamma[None], self._fol[None],
                self.offset_stack(leader_yaw, leader_yaw_rate, leader_yaw_acc)[None], lead[None],
            )  # fmt: skip
            return out[0, 0], out[1, 0], out[2, 0]
        return self._step_modal(
            phi_h, phi_v, leader_pos, leader_vel, leader_acc, leader_jerk, leader_yaw,
            leader_yaw_rate, leader_yaw_acc,
        )  # fmt: skip

    def dense_state(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The dense step's memory, advanced in place by :mod:`mjswarm.kernels.planner`:
        ``(1, 4F, 2)`` the followers' horizontal slot errors and their first three
        derivatives (x-y columns), ``(1, 2F)`` the vertical error and its rate; None when
        the step runs mode by mode."""
        return None if self._modes is not None else (self._xh_w, self._xv_w)

    def offset_stack(self, yaw: float, yaw_rate: float, yaw_acc: float = 0.0) -> np.ndarray:
        """The slots' offsets from the leader and their first three derivatives, stacked:
        ``(4, N, 3)`` [m, m/s, m/s^2, m/s^3] (computed again only when the heading changes)."""
        offset = self._offsets(yaw, yaw_rate, yaw_acc)
        stack = self._offset_stack
        if stack is None:
            stack = self._offset_stack = np.stack(offset)
        return stack

    def _step_modal(
        self,
        phi_h: np.ndarray,
        phi_v: np.ndarray,
        leader_pos: np.ndarray,
        leader_vel: np.ndarray,
        leader_acc: np.ndarray,
        leader_jerk: np.ndarray,
        yaw: float,
        yaw_rate: float,
        yaw_acc: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`step` mode by mode (many followers, symmetric H; see :class:`_Modes`)."""
        assert self._modes is not None
        sp, sv, sa, sj = self._slots(
            leader_pos, leader_vel, leader_acc, leader_jerk, yaw, yaw_rate, yaw_acc
        )
        f = self._fol.size
        g0, g1 = self.gains.gamma
        err = self._err  # the leader's rows stay zero
        rows = self._rows
        self._zh = np.matmul(phi_h, self._zh)
        self._zv = np.matmul(phi_v, self._zv)
        lam = self._modes.lam
        z = self._zbuf
        z[:, :8] = self._zh.reshape(f, 8)
        ez, dez = self._zv[:, 0, 0], self._zv[:, 1, 0]
        z[:, 8] = ez
        z[:, 9] = dez
        z[:, 10] = -(lam * (g0 * ez + g1 * dez))
        z[:, 11] = -(lam * (g0 * dez + g1 * z[:, 10]))
        x = self._modes.to_nodes(z)
        err[:, rows, :2] = x[:, :8].reshape(f, 4, 2).transpose(1, 0, 2)
        err[:, rows, 2] = x[:, 8:].T
        self._jerk[:] = sj + err[3]
        return sp + err[0], sv + err[1], sa + err[2]


#: :mod:`mjswarm.kernels.planner`, imported at the first step (importing Numba costs a few
#: tenths of a second, which the commands that only check a formation skip)
_planner: Any = None


def _planner_kernels() -> Any:
    """:mod:`mjswarm.kernels.planner` (imported now if not yet)."""
    global _planner
    from mjswarm.kernels import planner

    _planner = planner
    return planner
