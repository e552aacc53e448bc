"""Generalized predictive control (GPC) on the augmented incremental model.

The maths of the paper's eqs. 6-10, batched; see :mod:`mjswarm.control.mpc` for the
cascade built on it. No MuJoCo import here: pure NumPy/SciPy.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.linalg

from mjswarm.blas import one_thread
from mjswarm.control.settings import _weight_vector
from mjswarm.errors import ConfigError

Weight = float | tuple[float, ...]


# --------------------------------------------------------------------------- GPC
def _check_horizons(np_: object, nc: object, *, names: tuple[str, str] = ("Np", "Nc")) -> None:
    for name, value in zip(names, (np_, nc), strict=True):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
        if value < 1:
            raise ConfigError(f"{name} must be >= 1, got {value}")
    if int(nc) > int(np_):  # type: ignore[call-overload]
        raise ConfigError(f"{names[1]} ({nc}) must be <= {names[0]} ({np_})")


def augmented_model(
    A: np.ndarray, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The incremental model ``(A_a, B_a, C_a)`` of eq. 6.

    Args:
        A: ``(n, n)`` state matrix.
        B: ``(n, m)`` input matrix.
        C: ``(q, n)`` output matrix.

    Returns:
        ``A_a (n+q, n+q)``, ``B_a (n+q, m)``, ``C_a (q, n+q)`` for the state
        ``[dx; y]`` and the input ``du``.
    """
    A, B, C = (np.atleast_2d(np.asarray(M, dtype=np.float64)) for M in (A, B, C))
    n, q = A.shape[0], C.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
        raise ConfigError(
            f"inconsistent model shapes A {A.shape}, B {B.shape}, C {C.shape}: "
            "need A (n, n), B (n, m), C (q, n)"
        )
    A_a = np.zeros((n + q, n + q))
    A_a[:n, :n] = A
    A_a[n:, :n] = C @ A
    A_a[n:, n:] = np.eye(q)
    B_a = np.vstack([B, C @ B])
    C_a = np.hstack([np.zeros((q, n)), np.eye(q)])
    return A_a, B_a, C_a


def prediction_matrices(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, *, Np: int, Nc: int
) -> tuple[np.ndarray, np.ndarray]:
    """Prediction matrices of the augmented incremental model (eq. 8).

    ``Y = F x_a + Phi dU`` with ``Y = [y(k+1); ...; y(k+Np)]`` (each ``(q,)``),
    ``x_a = [x(k) - x(k-1); y(k)]`` and ``dU = [du(k); ...; du(k+Nc-1)]``
    (each ``(m,)``; moves after ``Nc`` are zero).

    Block row ``i`` (1-based) of ``F`` is ``C_a A_a^i``; block ``(i, j)`` of
    ``Phi`` is ``C_a A_a^(i-j) B_a`` for ``i >= j`` (``j = 1..Nc``), zero above
    the diagonal. (The matrix printed in the paper has slips in its powers;
    this is the construction that the step-by-step model gives.)

    Args:
        A: ``(n, n)``; B: ``(n, m)``; C: ``(q, n)`` model matrices.
        Np: prediction horizon [steps], ``>= 1``.
        Nc: control horizon [steps], ``1 <= Nc <= Np``.

    Returns:
        ``F (Np q, n + q)`` and ``Phi (Np q, Nc m)``.
    """
    _check_horizons(Np, Nc)
    A_a, B_a, C_a = augmented_model(A, B, C)
    q, m = C_a.shape[0], B_a.shape[1]
    # markov[i] = C_a A_a^i B_a, i = 0..Np-1 ; F rows C_a A_a^(i+1).
    F = np.empty((Np * q, A_a.shape[0]))
    markov = np.empty((Np, q, m))
    CA = C_a.copy()  # C_a A_a^i
    for i in range(Np):
        markov[i] = CA @ B_a
        CA = CA @ A_a
        F[i * q : (i + 1) * q] = CA
    Phi = np.zeros((Np * q, Nc * m))
    for j in range(Nc):
        Phi[j * q :, j * m : (j + 1) * m] = markov[: Np - j].reshape((Np - j) * q, m)
    return F, Phi


class GPC:
    """Unconstrained generalized predictive controller of a discrete LTI model.

    The gain is solved once; :meth:`move` is the per-tick law
    ``du = w_flat @ K_w.T - x_a @ K_x.T`` for any batch of independent problems.

    Args:
        A: ``(n, n)``; B: ``(n, m)``; C: ``(q, n)`` model matrices.
        Np: prediction horizon [steps].
        Nc: control horizon [steps], ``<= Np``.
        wy: output weight, a number or ``(q,)`` per output (diagonal ``Wy``).
        wu: move weight, a number or ``(m,)`` per input (diagonal ``Wu``).

    Attributes:
        F: ``(Np q, n_a)`` and Phi: ``(Np q, Nc m)`` prediction matrices.
        K_w: ``(m, Np q)`` first-move gain on the stacked reference.
        K_x: ``(m, n_a)`` first-move gain on the augmented state.
    """

    def __init__(
        self,
        A: np.ndarray,
        B: np.ndarray,
        C: np.ndarray,
        *,
        Np: int,
        Nc: int,
        wy: npt.ArrayLike = 1.0,
        wu: npt.ArrayLike = 1.0,
    ) -> None:
        self.F, self.Phi = prediction_matrices(A, B, C, Np=Np, Nc=Nc)
        self.Np, self.Nc = int(Np), int(Nc)
        self.q = int(np.atleast_2d(C).shape[0])
        self.m = int(np.atleast_2d(B).shape[1])
        self.n_a = int(self.F.shape[1])
        self.wy = np.tile(_weight_vector(wy, self.q, "wy"), self.Np)  # diag of Wy
        self.wu = np.tile(_weight_vector(wu, self.m, "wu"), self.Nc)  # diag of Wu
        rhs = self.Phi.T * self.wy  # Phi' Wy, (Nc m, Np q)
        # one BLAS thread: the gains, and every flight on them, whatever this process's
        # thread count (mjswarm.blas)
        with one_thread():
            hess = rhs @ self.Phi + np.diag(self.wu)
            try:
                factor = scipy.linalg.cho_factor(hess)
            except np.linalg.LinAlgError:
                raise ConfigError(
                    "GPC cost is not positive definite (Phi' Wy Phi + Wu singular): use wu > 0"
                ) from None
            gain = scipy.linalg.cho_solve(factor, rhs)  # (Nc m, Np q)
            gain_x = gain @ self.F
        self._gain = gain
        self._gain_x = gain_x
        self.K_w = gain[: self.m].copy()
        self.K_x = self._gain_x[: self.m].copy()

    def _flat(self, w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=np.float64)
        if w.shape[-1] != self.Np * self.q and w.shape[-2:] == (self.Np, self.q):
            w = w.reshape(*w.shape[:-2], self.Np * self.q)
        if w.shape[-1] != self.Np * self.q:
            raise ValueError(
                f"reference must end in (Np*q,) = ({self.Np * self.q},), got {w.shape}"
            )
        return w

    def move(self, w: np.ndarray, x_a: np.ndarray) -> np.ndarray:
        """First optimal move of each problem of a batch.

        Args:
            w: ``(B, Np q)`` (or ``(B, Np, q)``) stacked references ``y(k+1..k+Np)``.
            x_a: ``(B, n_a)`` augmented states ``[dx; y]``.

        Returns:
            ``(B, m)`` moves ``du(k)``.
        """
        return self._flat(w) @ self.K_w.T - np.asarray(x_a, dtype=np.float64) @ self.K_x.T

    def sequence(self, w: np.ndarray, x_a: np.ndarray) -> np.ndarray:
        """The whole optimal move sequence of one problem.

        Args:
            w: ``(Np q,)`` (or ``(Np, q)``) stacked reference.
            x_a: ``(n_a,)`` augmented state.

        Returns:
            ``(Nc, m)`` moves ``du(k), ..., du(k+Nc-1)``.
        """
        du = self._gain @ self._flat(w) - self._gain_x @ np.asarray(x_a, dtype=np.float64)
        return du.reshape(self.Nc, self.m)

    def cost(self, w: np.ndarray, x_a: np.ndarray, dU: np.ndarray) -> float:
        """The quadratic cost ``(Y - w)' Wy (Y - w) + dU' Wu dU`` of one problem."""
        dU = np.asarray(dU, dtype=np.float64).reshape(-1)
        err = self.F @ np.asarray(x_a, dtype=np.float64) + self.Phi @ dU - self._flat(w)
        return float(err @ (self.wy * err) + dU @ (self.wu * dU))


def double_integrator(dt: float, gain: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold model of ``k`` decoupled double integrators ``y'' = gain u``.

    State ``[y (k); y' (k)]``, input ``u (k)``, output ``y (k)``.

    Args:
        dt: sample period [s].
        gain: ``(k,)`` input gain of each axis.

    Returns:
        ``A (2k, 2k)``, ``B (2k, k)``, ``C (k, 2k)``.
    """
    g = np.diag(np.asarray(gain, dtype=np.float64))
    k = g.shape[0]
    eye, zero = np.eye(k), np.zeros((k, k))
    A = np.block([[eye, dt * eye], [zero, eye]])
    B = np.vstack([0.5 * dt * dt * g, dt * g])
    C = np.hstack([eye, zero])
    return A, B, C


def lagged_double_integrator(
    dt: float, lag: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold model of ``k`` decoupled axes ``y'' = a``, ``a' = (u - a) / lag``.

    ``a`` is the realised acceleration and ``u`` the commanded one; ``lag = 0``
    means ``a = u`` at once (then ``a(k+1) = u(k)`` and ``y`` is a plain double
    integrator of ``u``). State ``[y (k); y' (k); a (k)]``, input ``u (k)``,
    output ``y (k)``.

    Args:
        dt: sample period [s].
        lag: ``(k,)`` time constant of each axis [s], ``>= 0``.

    Returns:
        ``A (3k, 3k)``, ``B (3k, k)``, ``C (k, 3k)``.
    """
    lag = np.atleast_1d(np.asarray(lag, dtype=np.float64))
    k = lag.shape[0]
    A, B, C = np.zeros((3 * k, 3 * k)), np.zeros((3 * k, k)), np.zeros((k, 3 * k))
    for i, tau in enumerate(lag):
        if tau > 0:
            cont = np.zeros((4, 4))  # [[A_c, B_c], [0, 0]] of (y, y', a; u)
            cont[0, 1] = cont[1, 2] = 1.0
            cont[2, 2], cont[2, 3] = -1.0 / tau, 1.0 / tau
            disc = scipy.linalg.expm(cont * dt)
            a_i, b_i = disc[:3, :3], disc[:3, 3]
        else:
            a_i = np.array([[1.0, dt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
            b_i = np.array([0.5 * dt * dt, dt, 1.0])
        idx = [i, k + i, 2 * k + i]
        A[np.ix_(idx, idx)] = a_i
        B[idx, i] = b_i
        C[i, i] = 1.0
    return A, B, C


def polynomial_basis(Np: int, dt: float, q: int, order: int) -> np.ndarray:
    """Basis of references polynomial in time over the horizon.

    Column block ``k`` (``k = 0..order-1``) holds ``t_i^k / k!`` at the sample
    times ``t_i = i dt`` (``i = 1..Np``) for each of the ``q`` outputs, in the
    stacked layout of :func:`prediction_matrices`: ``w = basis @ c`` with
    ``c = [c_0 (q); c_1 (q); ...]``.

    Returns:
        ``(Np q, order q)``.
    """
    t = dt * np.arange(1, Np + 1)
    T = np.stack([t**k / math.factorial(k) for k in range(order)], axis=1)
    return np.kron(T, np.eye(q))
