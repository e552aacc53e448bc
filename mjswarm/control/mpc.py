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
  plan stays within the tilt limit. A speed governor
  (:func:`mjswarm.control.base.govern_speed`, ``max_speed``) then bounds the part
  of the command that speeds the drone up, on the velocity it will have once
  the model's realised acceleration has acted (``speed_lead``), so that a drone
  catching up its reference does not fly faster than the limit; the governed
  command is the one applied, so the incremental loop does not wind up
  against it. The safety filter's constraints (``Reference.constraints``,
  :func:`mjswarm.control.filter.apply_constraints`) come last, and likewise
  the filtered command is what the loop is told it applied. The desired acceleration becomes
  collective thrust and roll/pitch through
  :func:`mjswarm.control.base.acceleration_to_attitude` (tilt limit, positive thrust).
- **Attitude loop** (every tick): per body axis roll, pitch, yaw a double
  integrator from body torque to the Z-Y-X Euler angle with gain ``1 / I``
  (inertia from the airframe). The torque-move weights ``att_wu`` are set for the
  paper's airframe and scaled by ``(I_paper / I)^2`` per axis, so that every
  airframe gets the same closed loop in angular acceleration (the torques scale
  with its inertia): a Crazyflie with the paper's weights in N m drifted in yaw
  and diverged, its torques being four orders of magnitude smaller. Roll/pitch
  and yaw have their own horizons (the yaw torque of a quadrotor is small, so its
  loop must look further ahead). The yaw error is wrapped to ``[-pi, pi)``; the yaw reference is
  extended as ``yaw + yaw_rate t`` over the horizon.

The rotors' lag (``motor_lag`` ``T``, :class:`MPCSettings`; 0 in the paper's physics, where
this cascade is the paper's): the roll/pitch and yaw models become
:func:`lagged_rotation`, ``angle'' = alpha``, ``alpha' = (torque / I - alpha) / T``, with
``alpha`` the model's own state driven by the applied torques (as ``a`` is in the position
loop), and their horizons grow by ``3 T``; the position model becomes
:func:`lagged_chain`: the lag ``T`` on the vertical axis, and horizontally two lags in
series of ``pos_lag / 2 + 0.6 T`` each for the closed attitude loop. Without it the paper's
attitude loop is unstable for rotor lags above about 0.06 s (the Crazyflie's is 0.145 s).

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

import numpy as np
import scipy.linalg

from mjswarm.control.base import TiltLimit, acceleration_to_attitude, govern_speed
from mjswarm.control.filter import apply_constraints
from mjswarm.control.gpc import (
    GPC,
    _weight_vector,
    double_integrator,
    lagged_double_integrator,
    polynomial_basis,
)
from mjswarm.control.settings import MPCSettings, _finite_number, _steps
from mjswarm.errors import ConfigError
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import PAPER_INERTIA, Airframe

Weight = float | tuple[float, ...]

#: with a motor lag ``T``, each of the two lags of the tilt is ``pos_lag / 2 + share T``
TILT_LAG_SHARE = 0.6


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


def lagged_rotation(
    dt: float, gain: np.ndarray, lag: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold model of ``k`` rotation axes whose torque acts through a lag.

    ``angle'' = alpha``, ``alpha' = (gain u - alpha) / lag``: ``u`` the commanded torque
    [N m], ``gain = 1 / I`` [1/(kg m^2)], ``alpha`` the realised angular acceleration
    [rad/s^2] (the rotors' first-order speed dynamics, linearised: a thrust ``c_T w^2``
    follows its command with the rotor's own time constant). State ``[angle (k);
    rate (k); alpha (k)]``, input ``u (k)``, output ``angle (k)``.

    Args:
        dt: sample period [s].
        gain: ``(k,)`` input gain of each axis.
        lag: the time constant [s], ``> 0``.

    Returns:
        ``A (3k, 3k)``, ``B (3k, k)``, ``C (k, 3k)``.
    """
    gain = np.atleast_1d(np.asarray(gain, dtype=np.float64))
    A, B, C = lagged_double_integrator(dt, np.full(gain.shape[0], float(lag)))
    return A, B * gain[None, :], C


def lagged_chain(
    dt: float, first: np.ndarray, second: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold model of ``k`` axes whose input acts through two lags in series.

    ``y'' = a``, ``a' = (b - a) / second``, ``b' = (u - b) / first``: the commanded
    acceleration ``u`` becomes ``b`` after the first lag and the realised acceleration
    ``a`` after the second (``second = 0``: ``a = b`` at once). State ``[y (k); y' (k);
    a (k); b (k)]``, input ``u (k)``, output ``y (k)``.

    Args:
        dt: sample period [s].
        first: ``(k,)`` time constants of the first lag [s], ``> 0``.
        second: ``(k,)`` time constants of the second lag [s], ``>= 0``.

    Returns:
        ``A (4k, 4k)``, ``B (4k, k)``, ``C (k, 4k)``.
    """
    first = np.atleast_1d(np.asarray(first, dtype=np.float64))
    second = np.atleast_1d(np.asarray(second, dtype=np.float64))
    k = first.shape[0]
    A, B, C = np.zeros((4 * k, 4 * k)), np.zeros((4 * k, k)), np.zeros((k, 4 * k))
    for i, (t1, t2) in enumerate(zip(first, second, strict=True)):
        if not t1 > 0 or t2 < 0:
            raise ConfigError(f"lagged_chain: need first > 0 and second >= 0, got {t1}, {t2}")
        if t2 > 0:
            cont = np.zeros((5, 5))  # [[A_c, B_c], [0, 0]] of (y, y', a, b; u)
            cont[0, 1] = cont[1, 2] = 1.0
            cont[2, 2], cont[2, 3] = -1.0 / t2, 1.0 / t2
            cont[3, 3], cont[3, 4] = -1.0 / t1, 1.0 / t1
            disc = scipy.linalg.expm(cont * dt)
            a_i, b_i = disc[:4, :4], disc[:4, 4]
        else:  # a = b: the one-lag model, its lag state twice
            a3, b3, _ = lagged_double_integrator(dt, np.array([t1]))
            a_i, b_i = np.zeros((4, 4)), np.zeros(4)
            a_i[:3, :3], b_i[:3] = a3, b3[:, 0]
            a_i[3, :3], b_i[3] = a3[2], b3[2, 0]
            a_i[:, 2], a_i[:, 3] = 0.0, a_i[:, 2] + a_i[:, 3]  # the state a is the state b
        idx = [i, k + i, 2 * k + i, 3 * k + i]
        A[np.ix_(idx, idx)] = a_i
        B[idx, i] = b_i
        C[i, i] = 1.0
    return A, B, C


class MPCController:
    """The paper's MPC cascade for N drones (see the module docstring).

    Implements :class:`mjswarm.control.base.Controller`.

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
        motor_lag = 0.0 if s.motor_lag is None else float(s.motor_lag)
        self.motor_lag = motor_lag
        # a lagged torque acts later: the attitude loops look that much further ahead (3 lags,
        # 95 % of its response), else they over-drive it and ring
        ahead = 3.0 * motor_lag
        att_np, att_nc = _steps(s.att_horizon + ahead, s.att_control_horizon, self.dt)
        yaw_np, yaw_nc = _steps(s.yaw_horizon + ahead, s.yaw_control_horizon, self.dt)
        self.horizons = {"pos": (pos_np, pos_nc), "att": (att_np, att_nc), "yaw": (yaw_np, yaw_nc)}
        self.limit = TiltLimit(
            max_tilt=float(np.deg2rad(s.max_tilt_deg)), min_thrust_ratio=s.min_thrust_ratio
        )
        if motor_lag > 0:
            # the rotors' lag on the thrust; the tilt follows through the attitude loop,
            # two lags in series (its response to a turning command is about that)
            tilt_lag = 0.5 * s.pos_lag + TILT_LAG_SHARE * motor_lag
            first = np.array([tilt_lag, tilt_lag, motor_lag])
            pos_model = lagged_chain(self.dt_pos, first, np.array([tilt_lag, tilt_lag, 0.0]))
            # [a, b](k+1) = [a, b](k) @ L' + u(k) @ M': the lag rows of the model
            self._chain_A = pos_model[0][6:12, 6:12].T.copy()
            self._chain_B = pos_model[1][6:12].T.copy()
        else:
            pos_model = lagged_double_integrator(self.dt_pos, np.array([s.pos_lag, s.pos_lag, 0]))
        self._n_pos = pos_model[0].shape[0]
        self.pos_gpc = GPC(*pos_model, Np=pos_np, Nc=pos_nc, wy=s.pos_wy, wu=s.pos_wu)
        # a(k+1) = keep a(k) + gain u(k): the lag rows of the model
        self._lag_keep = np.diag(pos_model[0])[6:9].copy()
        self._lag_gain = pos_model[1][6:9].sum(axis=1)
        inv_inertia = 1.0 / np.asarray(airframe.inertia, dtype=np.float64)
        att_wy = _weight_vector(s.att_wy, 3, "att_wy")
        # the torque-move weights are the paper airframe's; scaled by (I_paper / I)^2 they
        # price the same angular-acceleration moves on any airframe (x1.0 on the paper's)
        inertia_ratio = PAPER_INERTIA / np.asarray(airframe.inertia, dtype=np.float64)
        att_wu = _weight_vector(s.att_wu, 3, "att_wu") * (inertia_ratio * inertia_ratio)
        if motor_lag > 0:
            tilt_model = lagged_rotation(self.dt, inv_inertia[:2], motor_lag)
            yaw_model = lagged_rotation(self.dt, inv_inertia[2:], motor_lag)
        else:
            tilt_model = double_integrator(self.dt, inv_inertia[:2])
            yaw_model = double_integrator(self.dt, inv_inertia[2:])
        self.tilt_gpc = GPC(*tilt_model, Np=att_np, Nc=att_nc, wy=att_wy[:2], wu=att_wu[:2])
        self.yaw_gpc = GPC(*yaw_model, Np=yaw_np, Nc=yaw_nc, wy=att_wy[2:], wu=att_wu[2:])
        # the model's angular acceleration alpha(k+1) = keep alpha(k) + gain torque(k)
        # (with the lag; per axis roll, pitch, yaw)
        self._alpha_keep = np.array(
            [tilt_model[0][4, 4], tilt_model[0][5, 5], yaw_model[0][2, 2]]
            if motor_lag > 0
            else [0.0, 0.0, 0.0]
        )
        self._alpha_gain = np.array(
            [tilt_model[1][4, 0], tilt_model[1][5, 1], yaw_model[1][2, 0]]
            if motor_lag > 0
            else [0.0, 0.0, 0.0]
        )
        # du = [e, vel_ref, acc_ref] @ G_ref.T - dx @ K_dx.T ; see the module docstring.
        self._pos_ref_gain = self.pos_gpc.K_w @ polynomial_basis(pos_np, self.dt_pos, 3, 3)
        self._pos_dx_gain = self.pos_gpc.K_x[:, : self._n_pos].copy()
        # attitude: z = [err (3), rate_ref (3)], dx = [d_angle (3), d_rate (3)] (and d_alpha
        # (3) with the lag); roll/pitch and yaw are independent, so their gains are two
        # blocks of one (3, 6) (or (3, 9)) matrix.
        tilt_ref = self.tilt_gpc.K_w @ polynomial_basis(att_np, self.dt, 2, 2)  # (2, 4)
        yaw_ref = self.yaw_gpc.K_w @ polynomial_basis(yaw_np, self.dt, 1, 2)  # (1, 2)
        self._att_ref_gain = np.zeros((3, 6))
        self._att_ref_gain[:2, [0, 1, 3, 4]] = tilt_ref
        self._att_ref_gain[2, [2, 5]] = yaw_ref[0]
        if motor_lag > 0:  # dx = [d_angle (3), d_rate (3), d_alpha (3)]
            self._att_dx_gain = np.zeros((3, 9))
            self._att_dx_gain[:2, [0, 1, 3, 4, 6, 7]] = self.tilt_gpc.K_x[:, :6]
            self._att_dx_gain[2, [2, 5, 8]] = self.yaw_gpc.K_x[0, :3]
        else:
            self._att_dx_gain = np.zeros((3, 6))
            self._att_dx_gain[:2, [0, 1, 3, 4]] = self.tilt_gpc.K_x[:, :4]
            self._att_dx_gain[2, [2, 5]] = self.yaw_gpc.K_x[0, :2]

        self._gz = np.array([0.0, 0.0, airframe.gravity])
        self._max_err = float(s.max_pos_error)
        self._max_speed = float("inf") if s.max_speed is None else float(s.max_speed)
        self._n: int | None = None

    # ----------------------------------------------------------------- protocol
    def reset(self, state: DroneState) -> None:
        """Forget the past: zero increments, hover inputs, at ``state``."""
        n = state.n
        euler = quat_to_euler(state.quat)
        self._n = n
        self._tick = 0
        self._acc_model = np.zeros((n, 3))  # the model's realised acceleration
        self._chain = np.zeros((n, 6))  # with the motor lag: [a, b] of the lag chain
        self._x_prev = self._pos_state(state)
        self._euler_prev = euler
        self._rate_prev = euler_rates(euler, np.asarray(state.omega, dtype=np.float64))
        self._acc_cmd = np.zeros((n, 3))
        self._acc_prev = np.zeros((n, 3))  # applied acceleration (gravity excluded)
        self._torque_prev = np.zeros((n, 3))
        self._thrust_dir = _body_z(state.quat)
        self._alpha = np.zeros((n, 3))  # the attitude model's angular acceleration (lag)
        self._alpha_prev = np.zeros((n, 3))

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """Desired wrench ``(N, 4)`` ``[U1, U2, U3, U4]`` for this tick."""
        self._ensure(state)
        if self._tick % self.pos_every == 0:
            if self._tick > 0:
                # the lag state follows the applied command, as in the model
                if self.motor_lag > 0:
                    self._chain = self._chain @ self._chain_A + self._acc_prev @ self._chain_B
                    self._acc_model = self._chain[:, :3]
                else:
                    self._acc_model = (
                        self._lag_keep * self._acc_model + self._lag_gain * self._acc_prev
                    )
            x = self._pos_state(state)
            err = ref.pos - state.pos
            length = np.sqrt(np.einsum("ij,ij->i", err, err))[:, None]
            err = err * np.minimum(1.0, self._max_err / np.maximum(length, 1e-12))
            z = np.concatenate([err, ref.vel, ref.acc], axis=1)
            du = z @ self._pos_ref_gain.T - (x - self._x_prev) @ self._pos_dx_gain.T
            acc = self._acc_prev + du
            if self._max_speed < np.inf:
                # on the speed the drone will have once its realised acceleration has acted
                ahead = state.vel + self.settings.speed_lead * self._acc_model
                acc = govern_speed(acc, ahead, self._max_speed, self.settings.speed_rate)
            # the safety filter's constraints, if any
            self._acc_cmd = apply_constraints(acc, ref.constraints)
            self._x_prev = x
        thrust, roll, pitch = acceleration_to_attitude(
            self._acc_cmd, ref.yaw, self.airframe, self.limit
        )
        euler_ref = np.stack([roll, pitch, np.asarray(ref.yaw, dtype=np.float64)], axis=1)
        return self.attitude_wrench(state, thrust, euler_ref, yaw_rate=ref.yaw_rate)

    def _pos_state(self, state: DroneState) -> np.ndarray:
        """``(N, 9)`` (``(N, 12)`` with the motor lag) state of the position model."""
        if self.motor_lag > 0:
            return np.concatenate([state.pos, state.vel, self._chain], axis=1)
        return np.concatenate([state.pos, state.vel, self._acc_model], axis=1)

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
        d_angle, d_rate = wrap_angle(euler - self._euler_prev), rate - self._rate_prev
        if self.motor_lag > 0:  # the model's lagged angular acceleration, one tick on
            if self._tick > 0:
                self._alpha = self._alpha_keep * self._alpha + self._alpha_gain * self._torque_prev
            dx = np.concatenate([d_angle, d_rate, self._alpha - self._alpha_prev], axis=1)
            self._alpha_prev = self._alpha
        else:
            dx = np.concatenate([d_angle, d_rate], axis=1)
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
