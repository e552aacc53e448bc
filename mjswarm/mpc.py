"""The paper's predictive controller: a GPC cascade, batched over drones.

Both loops are generalized predictive controllers (GPC) on the augmented
incremental model of the paper's eqs. 6-10. For a discrete LTI model
``x(k+1) = A x(k) + B u(k)``, ``y = C x``, the controller works with the
state increment and the output,

    x_a = [dx(k); y(k)],   dx(k) = x(k) - x(k-1),   du(k) = u(k) - u(k-1),
    x_a(k+1) = A_a x_a(k) + B_a du(k),   y(k) = C_a x_a(k),
    A_a = [[A, 0], [C A, I]],   B_a = [B; C B],   C_a = [0, I],

and predicts ``Y = F x_a + Phi dU`` over ``Np`` steps with ``Nc`` moves. The
cost ``(Y - w)' Wy (Y - w) + dU' Wu dU`` has the unconstrained minimiser
``dU = (Phi' Wy Phi + Wu)^-1 Phi' Wy (w - F x_a)``; it depends only on the
model and the weights, so it is solved once at construction (never by an
explicit inverse) and only the first move is kept. A control tick is then a
couple of matrix products for all drones at once.

The cascade (:class:`MPCController`):

- **Position loop** (every ``pos_period``, default 10 ms): per world
  axis x, y, z a model from the commanded acceleration ``u`` to the position
  at the position-loop period. The input is the *absolute* commanded world
  acceleration (gravity excluded); the planner's feed-forward enters through
  the reference over the horizon, ``w(t) = pos + vel t + acc t^2 / 2``, which
  the MPC tracks without lag. Horizontally the realised acceleration ``a``
  follows ``u`` through a first-order lag (``pos_lag``) that stands for the
  closed attitude loop (the thrust must tilt first); vertically it follows at
  once. The model state is ``[pos, vel, a]``: position and velocity are
  measured, ``a`` is the model's own (the applied commands passed through the
  lag), so that a mismatch of the lag shows up only in the measured velocity
  increment. Measuring ``a`` instead (thrust along the body axis) made the
  recovery from large tilts ring: the incremental model holds the last
  one-step model error constant over the whole horizon. A far target is approached
  through a carrot at most ``max_pos_error`` away, so that the unconstrained
  plan stays within the tilt limit. The desired acceleration becomes
  collective thrust and roll/pitch through
  :func:`mjswarm.controller.acceleration_to_attitude` (tilt limit, positive thrust).
- **Attitude loop** (every tick): per body axis roll, pitch, yaw a double
  integrator from body torque to the Z-Y-X Euler angle with gain ``1 / I``
  (inertia from the airframe). Roll/pitch and yaw have their own horizons
  (the yaw torque of a quadrotor is small, so its loop must look further
  ahead). The yaw error is wrapped to ``[-pi, pi)``; the yaw reference is
  extended as ``yaw + yaw_rate t`` over the horizon.

Anti-windup by construction: an incremental controller adds its move to the
previous input, and the previous input it uses is what was *applied* (the
mixer's wrench after rotor limits, :meth:`MPCController.applied`): the applied
torques for the attitude loop, and for the position loop the acceleration that
the applied thrust produces along the commanded thrust direction (this also
accounts for the tilt limit). The measured increments ``dx`` then agree with
the input the model is told about, so a saturated demand does not accumulate.

Because the reference over the horizon is a polynomial in time, the product
``K_w w`` collapses to a gain on ``(pos_ref - pos, vel_ref, acc_ref)``, computed
once; the per-tick cost does not grow with the horizon.

No MuJoCo import here: pure NumPy/SciPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from mjswarm.airframe import Airframe
from mjswarm.controller import TiltLimit, acceleration_to_attitude
from mjswarm.errors import ConfigError
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference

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


def _weight_vector(value: object, size: int, name: str) -> np.ndarray:
    try:
        w = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number or {size} numbers, got {value!r}") from None
    if w.ndim == 0:
        w = np.full(size, float(w))
    if w.shape != (size,):
        raise ConfigError(f"{name} must be a number or {size} numbers, got {value!r}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ConfigError(f"{name} must be finite and >= 0, got {value!r}")
    return w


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
        hess = rhs @ self.Phi + np.diag(self.wu)
        try:
            factor = scipy.linalg.cho_factor(hess)
        except np.linalg.LinAlgError:
            raise ConfigError(
                "GPC cost is not positive definite (Phi' Wy Phi + Wu singular): use wu > 0"
            ) from None
        gain = scipy.linalg.cho_solve(factor, rhs)  # (Nc m, Np q)
        self._gain = gain
        self._gain_x = gain @ self.F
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


# ---------------------------------------------------------------------- settings
def _as_weight(value: object) -> object:
    if isinstance(value, list | tuple | np.ndarray):
        return tuple(float(v) if isinstance(v, int | float) else v for v in value)
    return value


@dataclass(frozen=True, kw_only=True)
class MPCSettings:
    """Horizons, weights and limits of the MPC cascade.

    Attributes:
        pos_horizon, pos_control_horizon: position-loop prediction and control
            horizons [s] (Np, Nc are these over the loop's period, rounded).
        pos_wy: position-error weight [1/m^2], a number or ``(3,)`` for x, y, z.
        pos_wu: acceleration-move weight [s^4/m^2], a number or ``(3,)``.
        pos_period: period of the position loop [s], a whole multiple of the
            control period (the attitude loop runs every control tick).
        pos_lag: time constant [s] of the first-order lag from commanded to
            realised horizontal acceleration in the position model: it stands
            for the closed attitude loop that tilts the thrust (0: none). The
            vertical axis has no lag (thrust acts at once).
        att_horizon, att_control_horizon: roll/pitch-loop horizons [s].
        yaw_horizon, yaw_control_horizon: yaw-loop horizons [s] (the yaw torque
            is small, so its loop needs a longer look ahead).
        att_wy: ``(3,)`` roll, pitch, yaw angle-error weights [1/rad^2].
        att_wu: ``(3,)`` roll, pitch, yaw torque-move weights [1/(N m)^2].
        max_pos_error: the position error seen by the position loop is shortened
            to at most this length [m] (``inf``: never). A far target is then
            approached as a carrot that stays within reach, so the unconstrained
            plan does not assume more acceleration than the tilt limit allows
            (a 10 m step overshoots by about 10 % without it).
        max_tilt_deg: largest commanded roll/pitch [deg].
        min_thrust_ratio: collective thrust kept above this fraction of the weight.
    """

    pos_horizon: float = 2.5
    pos_control_horizon: float = 0.6
    pos_wy: Weight = 1.0
    pos_wu: Weight = 20.0
    pos_period: float = 0.01
    pos_lag: float = 0.1
    att_horizon: float = 0.4
    att_control_horizon: float = 0.08
    yaw_horizon: float = 1.0
    yaw_control_horizon: float = 0.16
    att_wy: Weight = (1.0, 1.0, 1.0)
    att_wu: Weight = (0.25, 0.083, 1.1)
    max_pos_error: float = 5.0
    max_tilt_deg: float = 30.0
    min_thrust_ratio: float = 0.1

    def __post_init__(self) -> None:
        for name in ("pos_wy", "pos_wu", "att_wy", "att_wu"):
            object.__setattr__(self, name, _as_weight(getattr(self, name)))
            _weight_vector(getattr(self, name), 3, name)
        for loop in ("pos", "att", "yaw"):
            horizon = getattr(self, f"{loop}_horizon")
            control = getattr(self, f"{loop}_control_horizon")
            for name, value in ((f"{loop}_horizon", horizon), (f"{loop}_control_horizon", control)):
                if not _finite_number(value) or not value > 0:
                    raise ConfigError(f"{name} must be a positive number of seconds, got {value!r}")
            if control > horizon:
                raise ConfigError(
                    f"{loop}_control_horizon ({control} s) exceeds {loop}_horizon ({horizon} s)"
                )
        if not _finite_number(self.pos_period) or not self.pos_period > 0:
            raise ConfigError(
                f"pos_period must be a positive number of seconds, got {self.pos_period!r}"
            )
        if not _number(self.max_pos_error) or not self.max_pos_error > 0:
            raise ConfigError(f"max_pos_error must be > 0 m, got {self.max_pos_error!r}")
        if not _finite_number(self.max_tilt_deg) or not 0.0 < self.max_tilt_deg < 90.0:
            raise ConfigError(f"max_tilt_deg must be in (0, 90), got {self.max_tilt_deg!r}")
        if not _finite_number(self.pos_lag) or self.pos_lag < 0:
            raise ConfigError(f"pos_lag must be a number of seconds >= 0, got {self.pos_lag!r}")
        ratio = self.min_thrust_ratio
        if not _finite_number(ratio) or not 0.0 <= ratio < 1.0:
            raise ConfigError(f"min_thrust_ratio must be in [0, 1), got {ratio!r}")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MPCSettings:
        """Settings from a mapping (a mission file's ``mpc:`` section).

        Missing keys keep their defaults; unknown keys are an error.
        """
        if not isinstance(d, dict):
            raise ConfigError(f"MPC settings must be a mapping, got {type(d).__name__}")
        valid = [f.name for f in fields(cls)]
        unknown = sorted(str(k) for k in d if k not in valid)
        if unknown:
            raise ConfigError(
                f"unknown MPC setting(s) {', '.join(unknown)}; valid keys: {', '.join(valid)}"
            )
        return cls(**d)


def _steps(horizon: float, control: float, dt: float) -> tuple[int, int]:
    """Prediction and control horizons [s] as whole steps of ``dt`` (at least one)."""
    np_ = max(1, int(round(horizon / dt)))
    return np_, min(np_, max(1, int(round(control / dt))))


def _number(value: object) -> bool:
    """A real number (not bool), not NaN; infinity allowed."""
    return (
        isinstance(value, int | float | np.integer | np.floating)
        and not isinstance(value, bool)
        and not math.isnan(value)
    )


def _finite_number(value: object) -> bool:
    return _number(value) and math.isfinite(value)  # type: ignore[arg-type]


# -------------------------------------------------------------------- controller
def euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler-angle rates from body angular velocity.

    Args:
        euler: ``(N, 3)`` ``[roll, pitch, yaw]`` [rad].
        omega: ``(N, 3)`` body angular velocity [rad/s].

    Returns:
        ``(N, 3)`` ``[roll', pitch', yaw']`` [rad/s] (``cos(pitch)`` kept away from 0).
    """
    sin, cos = np.sin(euler[:, :2]), np.cos(euler[:, :2])  # roll and pitch at once
    sr, cr = sin[:, 0], cos[:, 0]
    cp = np.maximum(cos[:, 1], 1e-3)  # where(cp < 1e-3, 1e-3, cp)
    tp = sin[:, 1] / cp
    p, q, r = omega[:, 0], omega[:, 1], omega[:, 2]
    s = q * sr + r * cr
    out = np.empty((euler.shape[0], 3))
    out[:, 0] = p + s * tp
    out[:, 1] = q * cr - r * sr
    out[:, 2] = s / cp
    return out


def _body_z(quat: np.ndarray) -> np.ndarray:
    """``(N, 3)`` world direction of body +z of wxyz quaternions ``(N, 4)``."""
    q = np.asarray(quat, dtype=np.float64)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)], axis=1
    )


def _thrust_direction(euler: np.ndarray) -> np.ndarray:
    """``(N, 3)`` world direction of body +z at Z-Y-X Euler angles ``(N, 3)``."""
    sin, cos = np.sin(euler), np.cos(euler)
    sr, sp, sy = sin[:, 0], sin[:, 1], sin[:, 2]
    cr, cp, cy = cos[:, 0], cos[:, 1], cos[:, 2]
    crsp = cr * sp
    out = np.empty((euler.shape[0], 3))
    out[:, 0] = crsp * cy + sr * sy
    out[:, 1] = crsp * sy - sr * cy
    out[:, 2] = cr * cp
    return out


class MPCController:
    """The paper's MPC cascade for N drones (see the module docstring).

    Implements :class:`mjswarm.controller.Controller`.

    Args:
        airframe: the drones' airframe (mass, inertia, gravity).
        settings: horizons and weights (defaults: :class:`MPCSettings`).
        dt: control period [s]; horizons [s] become steps of the loops' periods.
    """

    def __init__(
        self, airframe: Airframe, settings: MPCSettings | None = None, *, dt: float
    ) -> None:
        if not _finite_number(dt) or dt <= 0:
            raise ConfigError(f"dt must be a positive number of seconds, got {dt!r}")
        s = settings or MPCSettings()
        self.airframe = airframe
        self.settings = s
        self.dt = float(dt)
        ratio = s.pos_period / self.dt
        if abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
            raise ConfigError(
                f"pos_period {s.pos_period} s is not a whole multiple of the control period "
                f"{self.dt} s"
            )
        self.pos_every = max(1, int(round(ratio)))
        self.dt_pos = self.dt * self.pos_every
        pos_np, pos_nc = _steps(s.pos_horizon, s.pos_control_horizon, self.dt_pos)
        att_np, att_nc = _steps(s.att_horizon, s.att_control_horizon, self.dt)
        yaw_np, yaw_nc = _steps(s.yaw_horizon, s.yaw_control_horizon, self.dt)
        self.horizons = {"pos": (pos_np, pos_nc), "att": (att_np, att_nc), "yaw": (yaw_np, yaw_nc)}
        self.limit = TiltLimit(
            max_tilt=float(np.deg2rad(s.max_tilt_deg)), min_thrust_ratio=s.min_thrust_ratio
        )
        lag = np.array([s.pos_lag, s.pos_lag, 0.0])
        pos_model = lagged_double_integrator(self.dt_pos, lag)
        self.pos_gpc = GPC(*pos_model, Np=pos_np, Nc=pos_nc, wy=s.pos_wy, wu=s.pos_wu)
        # a(k+1) = keep a(k) + gain u(k): the lag rows of the model
        self._lag_keep = np.diag(pos_model[0])[6:].copy()
        self._lag_gain = pos_model[1][6:].sum(axis=1)
        inv_inertia = 1.0 / np.asarray(airframe.inertia, dtype=np.float64)
        att_wy = _weight_vector(s.att_wy, 3, "att_wy")
        att_wu = _weight_vector(s.att_wu, 3, "att_wu")
        self.tilt_gpc = GPC(
            *double_integrator(self.dt, inv_inertia[:2]),
            Np=att_np,
            Nc=att_nc,
            wy=att_wy[:2],
            wu=att_wu[:2],
        )
        self.yaw_gpc = GPC(
            *double_integrator(self.dt, inv_inertia[2:]),
            Np=yaw_np,
            Nc=yaw_nc,
            wy=att_wy[2:],
            wu=att_wu[2:],
        )
        # du = [e, vel_ref, acc_ref] @ G_ref.T - dx @ K_dx.T ; see the module docstring.
        self._pos_ref_gain = self.pos_gpc.K_w @ polynomial_basis(pos_np, self.dt_pos, 3, 3)
        self._pos_dx_gain = self.pos_gpc.K_x[:, :9].copy()
        # attitude: z = [err (3), rate_ref (3)], dx = [d_angle (3), d_rate (3)]; roll/pitch
        # and yaw are independent, so their gains are two blocks of one (3, 6) matrix.
        tilt_ref = self.tilt_gpc.K_w @ polynomial_basis(att_np, self.dt, 2, 2)  # (2, 4)
        yaw_ref = self.yaw_gpc.K_w @ polynomial_basis(yaw_np, self.dt, 1, 2)  # (1, 2)
        tilt_dx, yaw_dx = self.tilt_gpc.K_x[:, :4], self.yaw_gpc.K_x[:, :2]
        self._att_ref_gain = np.zeros((3, 6))
        self._att_dx_gain = np.zeros((3, 6))
        for gain, tilt, yaw in (
            (self._att_ref_gain, tilt_ref, yaw_ref),
            (self._att_dx_gain, tilt_dx, yaw_dx),
        ):
            gain[:2, [0, 1, 3, 4]] = tilt
            gain[2, [2, 5]] = yaw[0]
        self._gz = np.array([0.0, 0.0, airframe.gravity])
        self._max_err = float(s.max_pos_error)
        self._n: int | None = None

    # ----------------------------------------------------------------- protocol
    def reset(self, state: DroneState) -> None:
        """Forget the past: zero increments, hover inputs, at ``state``."""
        n = state.n
        euler = quat_to_euler(state.quat)
        self._n = n
        self._tick = 0
        self._acc_model = np.zeros((n, 3))  # the model's realised acceleration
        self._x_prev = np.concatenate([state.pos, state.vel, self._acc_model], axis=1)
        self._euler_prev = euler
        self._rate_prev = euler_rates(euler, np.asarray(state.omega, dtype=np.float64))
        self._acc_cmd = np.zeros((n, 3))
        self._acc_prev = np.zeros((n, 3))  # applied acceleration (gravity excluded)
        self._torque_prev = np.zeros((n, 3))
        self._thrust_dir = _body_z(state.quat)

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """Desired wrench ``(N, 4)`` ``[U1, U2, U3, U4]`` for this tick."""
        self._ensure(state)
        if self._tick % self.pos_every == 0:
            if self._tick > 0:  # the lag state follows the applied command, as in the model
                self._acc_model = self._lag_keep * self._acc_model + self._lag_gain * self._acc_prev
            x = np.concatenate([state.pos, state.vel, self._acc_model], axis=1)
            err = ref.pos - state.pos
            length = np.sqrt(np.einsum("ij,ij->i", err, err))[:, None]
            err = err * np.minimum(1.0, self._max_err / np.maximum(length, 1e-12))
            z = np.concatenate([err, ref.vel, ref.acc], axis=1)
            du = z @ self._pos_ref_gain.T - (x - self._x_prev) @ self._pos_dx_gain.T
            self._acc_cmd = self._acc_prev + du
            self._x_prev = x
        thrust, roll, pitch = acceleration_to_attitude(
            self._acc_cmd, ref.yaw, self.airframe, self.limit
        )
        euler_ref = np.stack([roll, pitch, np.asarray(ref.yaw, dtype=np.float64)], axis=1)
        return self.attitude_wrench(state, thrust, euler_ref, yaw_rate=ref.yaw_rate)

    def applied(self, wrench: np.ndarray) -> None:
        """Take the applied wrench ``(N, 4)`` as the previous inputs of both loops."""
        if self._n is None:
            raise RuntimeError("applied() called before compute() or reset()")
        wrench = np.asarray(wrench, dtype=np.float64)
        self._torque_prev = wrench[:, 1:4].copy()
        self._acc_prev = (wrench[:, 0:1] / self.airframe.mass) * self._thrust_dir - self._gz

    # -------------------------------------------------------------- inner loop
    def attitude_wrench(
        self,
        state: DroneState,
        thrust: np.ndarray,
        euler_ref: np.ndarray,
        *,
        yaw_rate: np.ndarray | None = None,
    ) -> np.ndarray:
        """One tick of the attitude loop alone (the inner loop of :meth:`compute`).

        Args:
            state: the drones' state.
            thrust: ``(N,)`` collective thrust to pass through [N].
            euler_ref: ``(N, 3)`` ``[roll, pitch, yaw]`` references [rad].
            yaw_rate: ``(N,)`` heading-rate reference [rad/s] (default 0).

        Returns:
            ``(N, 4)`` wrench ``[thrust, torque_x, torque_y, torque_z]``.
        """
        self._ensure(state)
        euler_ref = np.asarray(euler_ref, dtype=np.float64)
        euler = quat_to_euler(state.quat)
        rate = euler_rates(euler, np.asarray(state.omega, dtype=np.float64))
        err = euler_ref - euler
        err[:, 2] = wrap_angle(err[:, 2])
        rate_ref = np.zeros_like(err)
        if yaw_rate is not None:
            rate_ref[:, 2] = yaw_rate
        z = np.concatenate([err, rate_ref], axis=1)
        dx = np.concatenate([wrap_angle(euler - self._euler_prev), rate - self._rate_prev], axis=1)
        torque = self._torque_prev + z @ self._att_ref_gain.T - dx @ self._att_dx_gain.T
        self._euler_prev, self._rate_prev = euler, rate
        self._thrust_dir = _thrust_direction(euler_ref)
        self._tick += 1
        return np.concatenate([np.asarray(thrust, dtype=np.float64)[:, None], torque], axis=1)

    def _ensure(self, state: DroneState) -> None:
        if self._n is None:
            self.reset(state)
        elif state.n != self._n:
            raise ValueError(f"controller was reset for {self._n} drones, got {state.n}")
