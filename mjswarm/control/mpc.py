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
loop), and their horizons grow by ``3 T``. The position model's vertical axis becomes
:func:`lagged_vertical` (the lag ``T``), its horizontal axes :func:`closed_tilt_loop`: the
attitude loop above, closed around the lagged plant and linearised at hover, so that the
model's realised acceleration is the one this cascade makes, not a stand-in lag; each axis
gets the linear drag ``drag`` (the rotors' drag, :func:`mjswarm.control.settings.linear_drag`,
where the physics has it), and its horizon grows by three times the delay its realised
acceleration has beyond the paper's model (``pos_lag`` horizontally, none vertically;
:func:`mean_delay`). Without the lag in the models the paper's attitude loop is unstable
for rotor lags above about 0.06 s (the Crazyflie's is 0.145 s).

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

The gains are solved here (NumPy/SciPy, once); the tick is compiled
(:mod:`mjswarm.kernels.mpc`): two kernel calls over all drones, with NumPy's ``atan2`` and
``asin`` between them. No MuJoCo import here.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from mjswarm.control.base import TiltLimit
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
from mjswarm.kernels import mpc as _k
from mjswarm.rotations import quat_to_euler
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import PAPER_INERTIA, Airframe

Weight = float | tuple[float, ...]


# -------------------------------------------------------------------- controller
def euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler-angle rates from body angular velocity (:mod:`mjswarm.kernels.mpc`).

    Args:
        euler: ``(N, 3)`` ``[roll, pitch, yaw]`` [rad].
        omega: ``(N, 3)`` body angular velocity [rad/s].

    Returns:
        ``(N, 3)`` ``[roll', pitch', yaw']`` [rad/s] (``cos(pitch)`` kept away from 0).
    """
    return _k.euler_rates(np.asarray(euler, dtype=np.float64), np.asarray(omega, dtype=np.float64))


def _body_z(quat: np.ndarray) -> np.ndarray:
    """``(N, 3)`` world direction of body +z of wxyz quaternions ``(N, 4)``."""
    q = np.asarray(quat, dtype=np.float64)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)], axis=1
    )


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


def lagged_vertical(
    dt: float, lag: float, drag: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold model of the vertical axis with the rotors' lag and a linear drag.

    ``z'' = a - drag z'``, ``a' = (u - a) / lag``: ``u`` the commanded acceleration, ``a``
    the realised one. State ``[z, z', a]``, input ``u``, output ``z``.

    Args:
        dt: sample period [s].
        lag: the rotors' time constant [s], ``> 0``.
        drag: the linear drag rate [1/s], ``>= 0``.

    Returns:
        ``A (3, 3)``, ``B (3, 1)``, ``C (1, 3)``.
    """
    if not lag > 0 or not drag >= 0:
        raise ConfigError(f"lagged_vertical: need lag > 0 and drag >= 0, got {lag}, {drag}")
    cont = np.zeros((4, 4))  # [[A_c, B_c], [0, 0]] of (z, z', a; u)
    cont[0, 1], cont[1, 1], cont[1, 2] = 1.0, -drag, 1.0
    cont[2, 2], cont[2, 3] = -1.0 / lag, 1.0 / lag
    disc = scipy.linalg.expm(cont * dt)
    return disc[:3, :3], disc[:3, 3:], np.array([[1.0, 0.0, 0.0]])


def closed_tilt_loop(
    dt: float,
    steps: int,
    *,
    inertia: float,
    lag: float,
    ref_gain: float,
    dx_gain: np.ndarray,
    drag: float = 0.0,
    gravity: float = 9.81,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One horizontal axis under the lagged attitude loop, closed, linearised at hover.

    The plant: ``y'' = g theta - drag y'``, ``theta'' = alpha``, ``alpha' = (tau / I -
    alpha) / lag`` (held over each control tick ``dt``); the loop: the attitude law of
    :meth:`MPCController.attitude_wrench` on the lagged model,
    ``tau(k) = tau(k-1) + G (theta_ref(k) - theta(k)) - K . (x(k) - x(k-1))``,
    ``x = [theta, theta', alpha]`` (the model's ``alpha`` is the plant's: the same lag, the
    same hold), with ``theta_ref = u / g`` (a small tilt realises ``g theta``). State
    ``[y, y', theta, theta', alpha, tau(k-1), theta(k-1), theta'(k-1), alpha(k-1)]``, input
    ``u`` [m/s^2] held over ``steps`` ticks (one position-loop period), output ``y``.

    Args:
        dt: the control tick [s].
        steps: control ticks per position-loop period.
        inertia: the axis' moment of inertia [kg m^2].
        lag: the rotors' time constant [s], ``> 0``.
        ref_gain: ``G``, the attitude law's gain on the angle error [N m/rad].
        dx_gain: ``(3,)`` ``K``, its gains on the increments of angle, rate and alpha.
        drag: the linear drag rate [1/s].
        gravity: ``g`` [m/s^2].

    Returns:
        ``A (9, 9)``, ``B (9, 1)``, ``C (1, 9)``.
    """
    cont = np.zeros((6, 6))  # (y, y', theta, theta', alpha; tau)
    cont[0, 1], cont[1, 1], cont[1, 2] = 1.0, -drag, gravity
    cont[2, 3], cont[3, 4] = 1.0, 1.0
    cont[4, 4], cont[4, 5] = -1.0 / lag, 1.0 / (lag * inertia)
    disc = scipy.linalg.expm(cont * dt)
    ad, bd = disc[:5, :5], disc[:5, 5]
    k_a, k_r, k_al = (float(v) for v in dx_gain)
    # tau(k) = law . s(k) + G theta_ref(k)
    law = np.array([0.0, 0.0, -ref_gain - k_a, -k_r, -k_al, 1.0, k_a, k_r, k_al])
    a = np.zeros((9, 9))
    a[:5, :5] = ad
    a[:5] += np.outer(bd, law)
    a[5] = law
    a[6, 2] = a[7, 3] = a[8, 4] = 1.0
    b = np.zeros(9)
    b[:5], b[5] = bd * ref_gain, ref_gain
    b /= gravity
    a_p, b_p = np.eye(9), np.zeros(9)  # the input held over the period's ticks
    for _ in range(int(steps)):
        a_p, b_p = a @ a_p, a @ b_p + b
    c = np.zeros((1, 9))
    c[0, 0] = 1.0
    return a_p, b_p[:, None], c


def _unit(n: int, i: int) -> np.ndarray:
    out = np.zeros((1, n))
    out[0, i] = 1.0
    return out


def mean_delay(A: np.ndarray, B: np.ndarray, C: np.ndarray, dt: float) -> float:
    """Mean delay [s] of a stable model's output behind a held step of its input.

    The area between the step and the response, normalised by the gain:
    ``dt C (I - A)^-2 B / C (I - A)^-1 B``, less the half period of the hold, so that a
    first-order lag ``T`` sampled at ``dt`` gives ``T`` (to ``O(dt^2)``).

    Args:
        A: ``(n, n)``, B: ``(n, 1)``, C: ``(1, n)`` the discrete model, ``A`` stable.
        dt: its period [s].
    """
    resolvent = np.linalg.solve(np.eye(A.shape[0]) - A, B)
    gain = float((C @ resolvent)[0, 0])
    area = float((C @ np.linalg.solve(np.eye(A.shape[0]) - A, resolvent))[0, 0])
    return dt * area / gain - 0.5 * dt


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
        motor_lag = 0.0 if s.motor_lag is None else float(s.motor_lag)
        self.motor_lag = motor_lag
        # a lagged thrust and torque act later: every loop looks that much further ahead
        # (3 lags, 95 % of its response), else it over-drives them and rings
        ahead = 3.0 * motor_lag
        att_np, att_nc = _steps(s.att_horizon + ahead, s.att_control_horizon, self.dt)
        yaw_np, yaw_nc = _steps(s.yaw_horizon + ahead, s.yaw_control_horizon, self.dt)
        self.limit = TiltLimit(
            max_tilt=float(np.deg2rad(s.max_tilt_deg)), min_thrust_ratio=s.min_thrust_ratio
        )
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

        if motor_lag > 0:
            pos_np, pos_nc, pos_np_z = self._lagged_position_loop(s, airframe, motor_lag)
            self.horizons = {"pos": (pos_np, pos_nc), "pos_z": (pos_np_z, pos_nc)}
            self._lag_keep = self._lag_gain = np.zeros(3)  # the kernel's, unused here
        else:
            pos_np, pos_nc = _steps(s.pos_horizon, s.pos_control_horizon, self.dt_pos)
            pos_model = lagged_double_integrator(self.dt_pos, np.array([s.pos_lag, s.pos_lag, 0]))
            self._n_pos = pos_model[0].shape[0]
            self.pos_gpc = GPC(*pos_model, Np=pos_np, Nc=pos_nc, wy=s.pos_wy, wu=s.pos_wu)
            # a(k+1) = keep a(k) + gain u(k): the lag rows of the model
            self._lag_keep = np.diag(pos_model[0])[6:9].copy()
            self._lag_gain = pos_model[1][6:9].sum(axis=1)
            # du = [e, vel_ref, acc_ref] @ G_ref.T - dx @ K_dx.T ; see the module docstring.
            self._pos_ref_gain = self.pos_gpc.K_w @ polynomial_basis(pos_np, self.dt_pos, 3, 3)
            self._pos_dx_gain = self.pos_gpc.K_x[:, : self._n_pos].copy()
            self.horizons = {"pos": (pos_np, pos_nc)}
            self._chain_A = self._chain_B = self._chain_acc = np.zeros((3, 3))  # unused
        self.horizons.update(att=(att_np, att_nc), yaw=(yaw_np, yaw_nc))

        self._tan_max_tilt = float(np.tan(self.limit.max_tilt))
        self._max_err = float(s.max_pos_error)
        self._max_speed = float("inf") if s.max_speed is None else float(s.max_speed)
        self._measured = s.tilt_heading == "measured"
        self._n: int | None = None

    # ----------------------------------------------------------------- protocol
    def reset(self, state: DroneState) -> None:
        """Forget the past: zero increments, hover inputs, at ``state``."""
        n = state.n
        euler = quat_to_euler(state.quat)
        self._n = n
        self._tick = 0
        self._acc_model = np.zeros((n, 3))  # the model's realised acceleration
        # with the motor lag: the position model's own states (the closed attitude loops
        # and the vertical lag), driven by the applied commands; without: the lag's own
        self._own = np.zeros((n, self._n_pos - 6)) if self.motor_lag > 0 else self._acc_model
        self._x_prev = np.concatenate([state.pos, state.vel, self._own], axis=1)
        self._euler_prev = euler
        self._rate_prev = euler_rates(euler, state.omega)
        self._acc_cmd = np.zeros((n, 3))
        self._acc_prev = np.zeros((n, 3))  # applied acceleration (gravity excluded)
        self._torque_prev = np.zeros((n, 3))
        self._thrust_dir = _body_z(state.quat)
        self._alpha = np.zeros((n, 3))  # the attitude model's angular acceleration (lag)
        self._alpha_prev = np.zeros((n, 3))
        # the angles' arguments, then the angles: rows roll, yaw (the measured, atan2),
        # pitch, roll (the tilt's, atan2), pitch (the measured, asin)
        self._num, self._den, self._angles = np.empty((5, n)), np.empty((4, n)), np.empty((5, n))
        self._thrust = np.empty(n)
        # the kernels' arguments after the tick's own, in their order; the arrays are
        # updated in place, never rebound
        lagged = self.motor_lag > 0
        self._tick_args = (
            self._num, self._den, self._thrust, self.airframe.gravity,
            self.limit.min_thrust_ratio, self._tan_max_tilt, self.airframe.mass,
        )  # fmt: skip
        self._pos_args = (
            self._acc_prev, self._x_prev, self._own, self._acc_model, self._acc_cmd,
            self._pos_ref_gain, self._pos_dx_gain, self._lag_keep, self._lag_gain,
            self._chain_A, self._chain_B, self._chain_acc, lagged, self._max_err,
            self._max_speed, self.settings.speed_lead, self.settings.speed_rate,
        )  # fmt: skip
        self._att_args = (
            self._euler_prev, self._rate_prev, self._torque_prev, self._alpha,
            self._alpha_prev, self._thrust_dir, self._att_ref_gain, self._att_dx_gain,
            self._alpha_keep, self._alpha_gain, lagged,
        )  # fmt: skip
        self._applied_args = (
            self._thrust_dir, self._torque_prev, self._acc_prev, self.airframe.mass,
            self.airframe.gravity,
        )  # fmt: skip

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """Desired wrench ``(N, 4)`` ``[U1, U2, U3, U4]`` for this tick.

        The state's and the reference's arrays are float64, drones first. One compiled
        call before the angles (:func:`mjswarm.kernels.mpc.tick_arguments`: the position
        loop when due, the angles' arguments), NumPy's ``atan2`` and ``asin`` over all of
        them, one compiled call after (the attitude loop); the safety filter's
        constraints and the measured heading (``tilt_heading``) each add a step between.
        """
        if state.pos.shape[0] != self._n:
            self._ensure(state)
        position = self._tick % self.pos_every == 0
        # the tilt at the drone's own heading ("measured": the thrust points where the
        # command asks even while the yaw lags its reference) or at the reference's
        measured = self._measured
        num, den, angles = self._num, self._den, self._angles
        args = (state.pos, state.vel, ref.pos, ref.vel, ref.acc, self._tick > 0, *self._tick_args,
                *self._pos_args)  # fmt: skip
        if position and ref.constraints is not None:  # the safety filter's constraints
            _k.tick_arguments(state.quat, ref.yaw, True, False, *args)
            self._acc_cmd[:] = apply_constraints(self._acc_cmd, ref.constraints)
            position = False
        _k.tick_arguments(state.quat, ref.yaw, position, not measured, *args)
        rows = 2 if measured else 4
        np.arctan2(num[:rows], den[:rows], out=angles[:rows])
        np.arcsin(num[4], out=angles[4])
        heading = ref.yaw
        if measured:
            heading = angles[1]
            _k.tilt_arguments(self._acc_cmd, heading, self._thrust, num[2:4], den[2:4],
                              *self._tick_args[3:])  # fmt: skip
            np.arctan2(num[2:4], den[2:4], out=angles[2:4])
        wrench = _k.attitude_loop(
            angles[0], angles[4], angles[1], state.omega, self._thrust, angles[3], angles[2],
            ref.yaw, ref.yaw_rate, heading, self._tick > 0, *self._att_args,
        )  # fmt: skip
        self._tick += 1
        return wrench

    def _lagged_position_loop(
        self, s: MPCSettings, airframe: Airframe, lag: float
    ) -> tuple[int, int, int]:
        """The position loop with the rotors' lag; its horizons ``(Np_xy, Nc, Np_z)``.

        The model: x and y under the closed lagged attitude loop (:func:`closed_tilt_loop`,
        x by pitch, y by roll), z under the lag (:func:`lagged_vertical`), each with its
        linear drag (``drag``). State ``[pos (3), vel (3), own (15)]``: ``own`` the seven
        attitude states of x's loop, then y's, then z's realised acceleration, the model's
        own (driven by the applied commands). The paper's horizon is for realised
        accelerations ``pos_lag`` (x, y) and 0 (z) behind the command; these come later
        (by the tilt loops' :func:`mean_delay` and the lag ``T``): each axis looks three
        times its extra delay further ahead (as the attitude loops look ``3 T``). The axes
        are independent (a block-diagonal model, a separable cost), so x and y are one
        GPC and z another, and their gains are blocks of the whole loop's.
        """
        A, B, C, own_of = self._lagged_position_model(s, airframe, lag)
        n = A.shape[0]
        self._n_pos = n
        # the lag rows: own(k+1) = own(k) @ L' + u(k) @ M' (independent of pos, vel)
        self._chain_A = A[6:, 6:].T.copy()
        self._chain_B = B[6:].T.copy()
        extra_xy = max(d - s.pos_lag for d in self.tilt_delay)
        np_xy, nc = _steps(
            s.pos_horizon + 3.0 * max(extra_xy, 0.0), s.pos_control_horizon, self.dt_pos
        )
        np_z, _ = _steps(s.pos_horizon + 3.0 * lag, s.pos_control_horizon, self.dt_pos)
        wy = _weight_vector(s.pos_wy, 3, "pos_wy")
        wu = _weight_vector(s.pos_wu, 3, "pos_wu")
        self._pos_ref_gain = np.zeros((3, 9))  # on [err (3), vel_ref (3), acc_ref (3)]
        self._pos_dx_gain = np.zeros((3, n))
        for axes, horizon in (([0, 1], np_xy), ([2], np_z)):
            own = [j for a in axes for j in own_of[a]]
            idx = [*axes, *(3 + a for a in axes), *own]
            gpc = GPC(
                A[np.ix_(idx, idx)],
                B[np.ix_(idx, axes)],
                C[np.ix_(axes, idx)],
                Np=horizon,
                Nc=nc,
                wy=wy[axes],
                wu=wu[axes],
            )
            q = len(axes)
            ref = gpc.K_w @ polynomial_basis(horizon, self.dt_pos, q, 3)  # (q, 3 q)
            self._pos_ref_gain[
                np.ix_(axes, [*axes, *(3 + a for a in axes), *(6 + a for a in axes)])
            ] = ref
            self._pos_dx_gain[np.ix_(axes, idx)] = gpc.K_x[:, : len(idx)]
        return np_xy, nc, np_z

    def _lagged_position_model(
        self, s: MPCSettings, airframe: Airframe, lag: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[list[int]]]:
        """The whole position model with the rotors' lag (see :meth:`_lagged_position_loop`):
        ``A``, ``B``, ``C`` and the indices of each axis' own states; sets ``_chain_acc``
        ``(15, 3)`` (own states to realised acceleration) and ``tilt_delay``."""
        drag = np.zeros(3) if s.drag is None else np.asarray(s.drag, dtype=np.float64)
        blocks = [
            closed_tilt_loop(
                self.dt,
                self.pos_every,
                inertia=float(airframe.inertia[tilt]),
                lag=lag,
                ref_gain=float(self._att_ref_gain[tilt, tilt]),
                dx_gain=self._att_dx_gain[tilt, [tilt, 3 + tilt, 6 + tilt]],
                drag=float(drag[axis]),
                gravity=float(airframe.gravity),
            )
            for axis, tilt in ((0, 1), (1, 0))
        ]
        #: (2,) mean delays [s] of the realised x and y accelerations behind the command
        self.tilt_delay = tuple(
            mean_delay(a[2:, 2:], b[2:], _unit(7, 0), self.dt_pos) for a, b, _ in blocks
        )
        blocks.append(lagged_vertical(self.dt_pos, lag, float(drag[2])))
        n = 6 + sum(b[0].shape[0] - 2 for b in blocks)
        A, B, C = np.zeros((n, n)), np.zeros((n, 3)), np.zeros((3, n))
        self._chain_acc = np.zeros((n - 6, 3))
        start = 6
        own_of = []
        for axis, (a_i, b_i, _) in enumerate(blocks):
            own = list(range(start, start + a_i.shape[0] - 2))
            own_of.append(own)
            idx = [axis, 3 + axis, *own]
            A[np.ix_(idx, idx)] = a_i
            B[idx, axis] = b_i[:, 0]
            C[axis, axis] = 1.0
            # realised acceleration: g theta (the tilt loops), a (the vertical lag)
            self._chain_acc[own[0] - 6, axis] = airframe.gravity if axis < 2 else 1.0
            start += len(own)
        return A, B, C, own_of

    def applied(self, wrench: np.ndarray) -> None:
        """Take the applied wrench ``(N, 4)`` (float64) as the previous inputs of both loops."""
        if self._n is None:
            raise RuntimeError("applied() called before compute() or reset()")
        _k.applied(wrench, *self._applied_args)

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
        rate = np.zeros(state.n) if yaw_rate is None else np.asarray(yaw_rate, dtype=np.float64)
        num, den, angles = self._num, self._den, self._angles
        _k.euler_arguments(state.quat, num, den, num[4])
        np.arctan2(num[:2], den[:2], out=angles[:2])
        np.arcsin(num[4], out=angles[4])
        wrench = _k.attitude_loop(
            angles[0], angles[4], angles[1], state.omega, np.asarray(thrust, dtype=np.float64),
            euler_ref[:, 0], euler_ref[:, 1], euler_ref[:, 2], rate, euler_ref[:, 2],
            self._tick > 0, *self._att_args,
        )  # fmt: skip
        self._tick += 1
        return wrench

    def _ensure(self, state: DroneState) -> None:
        if self._n is None:
            self.reset(state)
        elif state.n != self._n:
            raise ValueError(f"controller was reset for {self._n} drones, got {state.n}")
