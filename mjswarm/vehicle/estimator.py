"""The estimate the controllers fly on: an error-state Kalman filter per drone, batched.

:class:`Estimator` is a 15-state error-state (multiplicative) Kalman filter, the usual
IMU-driven design (Sola, "Quaternion kinematics for the error-state Kalman filter",
arXiv:1711.02508, 2017, sections 5 and 7), every drone at once (drone axis first, no
loop over drones):

- **Nominal state** per drone: position ``p`` and velocity ``v`` (world), attitude ``q``
  (wxyz ``world_R_body``), accelerometer bias ``b_a`` and gyro bias ``b_g`` (body).
  It is propagated with every IMU sample ``(f, w)`` exactly as MuJoCo's Euler step moves
  the true body (semi-implicit: ``v += dt (R (f - b_a) + g)``, then ``p += dt v``, then
  ``q <- q exp((w - b_g) dt)``), so that with noise-free sensors the estimate is the
  truth to rounding.
- **Error state** ``dx = [dp, dv, dtheta, db_a, db_g]`` (``dtheta`` a rotation vector in
  the body frame, ``q_true = q exp(dtheta)``), linear dynamics ``d(dx)/dt = F dx + noise``:
  ``dp' = dv``, ``dv' = -R [f]x dtheta - R db_a``, ``dtheta' = -[w]x dtheta - db_g``,
  ``db' = walk``; white noise of the IMU's densities on ``dv`` and ``dtheta``, the bias walks
  on ``db``.
- **Covariance** ``P`` ``(N, 15, 15)``, propagated when a fix is fused and at least every
  ``COV_SPAN`` (20 ms) in between, each interval under the ``F`` of its end, held over it:
  ``Phi = I + F T + (F T)^2 / 2 + (F T)^3 / 6`` and the third-order series of Van Loan's
  integral ``Q = int Phi Q_c Phi^T`` (exact for the position/velocity chain when ``F`` is
  constant, as in hover or straight flight).
- **Fix update**: position (and velocity, and the attitude as ``log(q^-1 q_fix)``) with the
  fix's variances; the gain from a linear solve, the covariance as ``P - K H P``, symmetrised; the
  correction is injected into the nominal state (the covariance's reset Jacobian for
  ``dtheta`` is taken as the identity, a second-order effect).
- **Latency**: the nominal states of the last ``delay`` physics steps are kept. A fix that
  measured ``delay`` steps ago is fused against the estimate of that instant, with the
  covariance of that instant (it lives at the time of the last fused fix), and its
  correction is carried to every later kept state as ``Phi(t - t_fix) dx``, which is what
  propagating the corrected state through the same IMU samples again gives to first
  order (exactly for the position/velocity chain). Without compensation the fix is fused
  at its arrival, as though it had measured then.

Assumptions, written out: the noises are white and Gaussian and their densities are known
to the filter (the sensors' own, :class:`~mjswarm.vehicle.sensors.ImuSettings`); ``F`` does
not change much over one fix period (a few milliseconds to tens of them); the filter starts
at the true state, at rest, with the covariance of one fix and of the biases' spread; the
fixes arrive in order with a constant latency. Without attitude fixes, the tilt is observed
through the position fixes and the accelerometer, the heading is not (no magnetometer): its
variance grows with the gyro's noise and bias.

:class:`Onboard` wires the truth of the simulation to the sensors and the estimator; the
simulator calls it after every physics step and flushes it at the end of every tick (the
IMU's samples of a tick are made and integrated together, in order).
"""

from __future__ import annotations

import numpy as np

from mjswarm.state import DroneState
from mjswarm.vehicle.sensors import (
    Fix,
    Fixes,
    FixSettings,
    Imu,
    ImuSettings,
    SensorSettings,
    quat_log,
    quat_mul,
)

__all__ = ["STATE_SIZE", "Estimator", "Onboard"]

#: size of the error state: dp, dv, dtheta, db_a, db_g
STATE_SIZE = 15
_P, _V, _TH, _BA, _BG = (slice(3 * i, 3 * i + 3) for i in range(5))
#: the covariance is propagated at least this often [s] (and at every fix), each interval
#: under the ``F`` of its end: between sparse fixes the attitude turns too much for one ``F``
COV_SPAN = 0.02
#: the smallest variance a fix is given [m^2, (m/s)^2, rad^2]: a noise-free fix is fused
#: as one of 1e-6 std, so that the gain stays finite when the covariance is zero
VARIANCE_FLOOR = 1e-12


def _skew(v: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` cross-product matrices ``[v]x`` of ``(..., 3)`` vectors."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _homogeneous_rot(q: np.ndarray) -> np.ndarray:
    """``world_R_body`` of a wxyz quaternion as a quadratic form (equal to it for unit ``q``)."""
    w, x, y, z = q
    return np.array(
        [
            [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ]
    )


def _bilinear_tables() -> tuple[np.ndarray, np.ndarray]:
    """``(16, 9)`` and ``(16, 4)``: the rotation matrix and the Hamilton product as
    matrices applied to the outer products ``q_a r_b`` (two NumPy calls each, batched)."""
    eye = np.eye(4)
    rot = np.zeros((4, 4, 9))
    prod = np.zeros((4, 4, 4))
    for a in range(4):
        rot[a, a] = _homogeneous_rot(eye[a]).ravel()
        for b in range(4):
            prod[a, b] = quat_mul(eye[a], eye[b])
            if b != a:
                both = _homogeneous_rot(eye[a] + eye[b]) - _homogeneous_rot(eye[a])
                rot[a, b] = 0.5 * (both - _homogeneous_rot(eye[b])).ravel()
    return rot.reshape(16, 9), prod.reshape(16, 4)


_ROT_TABLE, _MUL_TABLE = _bilinear_tables()


def _rot(quat: np.ndarray) -> np.ndarray:
    """``(M, 3, 3)`` ``world_R_body`` of ``(M, 4)`` wxyz unit quaternions."""
    m = quat.shape[0]
    return ((quat[:, :, None] * quat[:, None, :]).reshape(m, 16) @ _ROT_TABLE).reshape(m, 3, 3)


def _exp(rotvec: np.ndarray) -> np.ndarray:
    """``(M, 4)`` unit wxyz quaternions ``exp(rotvec)`` of rotation vectors ``(M, 3)`` [rad]."""
    angle = np.sqrt((rotvec * rotvec).sum(axis=1))
    half = 0.5 * angle
    out = np.empty((rotvec.shape[0], 4))
    out[:, 0] = np.cos(half)
    # sin(angle / 2) / angle, with its limit 1/2 at zero
    scale = np.divide(np.sin(half), angle, out=np.full_like(angle, 0.5), where=angle > 1e-12)
    out[:, 1:] = scale[:, None] * rotvec
    return out


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(M, 4)`` normalised Hamilton products ``a b`` of wxyz quaternions ``(M, 4)``."""
    m = a.shape[0]
    out = (a[:, :, None] * b[:, None, :]).reshape(m, 16) @ _MUL_TABLE
    out /= np.sqrt((out * out).sum(axis=1))[:, None]
    return out


def _turn(quat: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """``quat exp(rotvec)``, normalised: ``(M, 4)`` wxyz turned by body rotation vectors."""
    return _product(quat, _exp(rotvec))


class Estimator:
    """Error-state Kalman filters of ``n`` drones (see the module's description).

    Args:
        imu: the IMU's noise, which the filter's process noise is made of.
        fix: the fixes' noise (which parts a fix has, and their variances).
        n: number of drones.
        dt: IMU sample period [s] (the physics step).
        gravity: ``(3,)`` gravity [m/s^2], world frame.
        horizon: physics steps of past states kept for late fixes (the fixes' delay in
            steps when compensating it, else 0).
        period: physics steps between two fixes' instants (a late fix's correction is
            carried to the kept states that later fixes will be fused against, and to now).
    """

    def __init__(
        self,
        imu: ImuSettings,
        fix: FixSettings,
        n: int,
        dt: float,
        *,
        gravity: np.ndarray,
        horizon: int = 0,
        period: int = 1,
    ) -> None:
        self.n, self.dt, self.horizon, self.period = int(n), float(dt), int(horizon), int(period)
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.imu_settings, self.fix_settings = imu, fix
        qc = np.zeros(STATE_SIZE)
        qc[_V], qc[_TH] = imu.accel_noise**2, imu.gyro_noise**2
        qc[_BA], qc[_BG] = imu.accel_bias_walk**2, imu.gyro_bias_walk**2
        self._qc = np.diag(qc)
        self._qc_diag = qc
        self._eye = np.eye(STATE_SIZE)
        parts = [(_P, fix.pos_std)]
        if fix.vel_std is not None:
            parts.append((_V, fix.vel_std))
        if fix.att_std is not None:
            parts.append((_TH, fix.att_std))
        self._rows = np.concatenate([np.arange(STATE_SIZE)[sl] for sl, _ in parts])
        self._fix_var = np.concatenate(
            [np.full(3, max(std * std, VARIANCE_FLOOR)) for _, std in parts]
        )
        self._fix_cov = np.diag(self._fix_var)
        p0 = np.zeros(STATE_SIZE)
        p0[_P] = max(fix.pos_std**2, VARIANCE_FLOOR)
        p0[_TH] = 0.0 if fix.att_std is None else fix.att_std**2
        p0[_BA], p0[_BG] = imu.accel_bias**2, imu.gyro_bias**2
        self._p0 = np.diag(p0)
        slots = self.horizon + 1
        shape = (slots, self.n)
        self._pos = np.zeros((*shape, 3))
        self._vel = np.zeros((*shape, 3))
        self._quat = np.zeros((*shape, 4))
        self._ba = np.zeros((*shape, 3))
        self._bg = np.zeros((*shape, 3))
        self._acc = np.zeros((*shape, 3))  # the sample that led into each kept state
        self._gyro = np.zeros((*shape, 3))
        self.cov = np.zeros((self.n, STATE_SIZE, STATE_SIZE))
        self.cov_step = 0
        self.step = 0

    # ---------------------------------------------------------------- state
    def reset(self, truth: DroneState) -> None:
        """Start at ``truth`` (every kept state), zero bias estimates, the initial covariance."""
        for arr in (self._pos, self._vel, self._quat, self._ba, self._bg, self._acc, self._gyro):
            arr[:] = 0.0
        self._pos[:] = truth.pos
        self._vel[:] = truth.vel
        self._quat[:] = truth.quat
        self._gyro[:] = truth.omega
        self._acc[:] = np.swapaxes(_rot(truth.quat), 1, 2) @ -self.gravity
        self.cov = np.repeat(self._p0[None], self.n, axis=0)
        self.cov_step = 0
        self.step = 0

    def _slot(self, step: int) -> int:
        return step % (self.horizon + 1)

    def state(self) -> DroneState:
        """The estimate now, as the controllers read it (copies)."""
        c = self._slot(self.step)
        return DroneState(
            pos=self._pos[c].copy(),
            quat=self._quat[c].copy(),
            vel=self._vel[c].copy(),
            omega=self._gyro[c] - self._bg[c],
        )

    @property
    def accel_bias(self) -> np.ndarray:
        """``(N, 3)`` accelerometer bias estimates now [m/s^2]."""
        return self._ba[self._slot(self.step)].copy()

    @property
    def gyro_bias(self) -> np.ndarray:
        """``(N, 3)`` gyro bias estimates now [rad/s]."""
        return self._bg[self._slot(self.step)].copy()

    # ----------------------------------------------------------- propagation
    def propagate(self, accel: np.ndarray, gyro: np.ndarray) -> None:
        """IMU samples ``(S, N, 3)`` each (specific force [m/s^2], rate [rad/s], body
        frame), one per step ``dt``, in order (``(N, 3)``: one sample). The nominal state
        moves as MuJoCo's Euler step moves the body: ``v += dt (R f + g)``, ``p += dt v``,
        ``q <- q exp(w dt)``, ``R`` the attitude at each step's start."""
        if accel.ndim == 2:
            accel, gyro = accel[None], gyro[None]
        steps = accel.shape[0]
        if steps == 0:
            return
        h = self.horizon + 1
        c = self.step % h
        dt, n = self.dt, self.n
        ba, bg = self._ba[c].copy(), self._bg[c].copy()
        turns = _exp(dt * (gyro - bg).reshape(-1, 3)).reshape(steps, n, 4)
        quats = np.empty((steps + 1, n, 4))
        quats[0] = self._quat[c]
        for j in range(steps):  # the attitude is sequential; the rest is batched over steps
            quats[j + 1] = (quats[j][:, :, None] * turns[j][:, None, :]).reshape(n, 16) @ _MUL_TABLE
        # products of unit quaternions stay unit to rounding: normalised once per batch
        quats[1:] /= np.sqrt((quats[1:] * quats[1:]).sum(axis=2))[..., None]
        rot = _rot(quats[:steps].reshape(-1, 4)).reshape(steps, n, 3, 3)
        world = (rot @ (accel - ba)[..., None])[..., 0] + self.gravity
        vel = self._vel[c] + np.cumsum(dt * world, axis=0)
        pos = self._pos[c] + np.cumsum(dt * vel, axis=0)
        kept = min(steps, h)  # the last ``kept`` states go to their slots
        slots = (self.step + 1 + np.arange(steps - kept, steps)) % h
        self._pos[slots] = pos[steps - kept :]
        self._vel[slots] = vel[steps - kept :]
        self._quat[slots] = quats[steps + 1 - kept :]
        self._ba[slots] = ba
        self._bg[slots] = bg
        self._acc[slots] = accel[steps - kept :]
        self._gyro[slots] = gyro[steps - kept :]
        self.step += steps

    def _dynamics(self, slot: int) -> np.ndarray:
        """``(N, 15, 15)`` the error state's ``F`` at the kept state ``slot``."""
        q = self._quat[slot]
        rot = _rot(q)
        f = self._acc[slot] - self._ba[slot]
        w = self._gyro[slot] - self._bg[slot]
        out = np.zeros((self.n, STATE_SIZE, STATE_SIZE))
        eye = np.eye(3)
        out[:, _P, _V] = eye
        out[:, _V, _TH] = -rot @ _skew(f)
        out[:, _V, _BA] = -rot
        out[:, _TH, _TH] = -_skew(w)
        out[:, _TH, _BG] = -eye
        return out

    def _propagate_cov(self, f: np.ndarray, span: float) -> None:
        """The covariance over ``span`` seconds under ``F`` ``f`` (held constant)."""
        if span <= 0.0:
            return
        ft = f * span
        ft2 = ft @ ft
        phi = ft2 @ (ft / 6.0) + ft2 / 2.0 + ft
        phi += self._eye
        qc = self._qc
        fq = f * self._qc_diag  # F Q_c, Q_c diagonal
        # Q = Qc T + (F Qc + Qc F^T) T^2/2 + (F^2 Qc + 2 F Qc F^T + Qc F^2T) T^3/6
        half = fq * (span**2 / 2.0) + f @ fq * (span**3 / 6.0)
        q = half + np.swapaxes(half, 1, 2) + fq @ np.swapaxes(f, 1, 2) * (span**3 / 3.0)
        q += qc * span
        cov = phi @ self.cov @ np.swapaxes(phi, 1, 2) + q
        self.cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))

    def advance_cov(self) -> None:
        """Propagate the covariance to the oldest kept step, if that is ``COV_SPAN`` or more
        past it (no fix still to come measured before that step, so none needs it earlier)."""
        target = self.step - self.horizon
        if (target - self.cov_step) * self.dt >= COV_SPAN - 1e-12:
            self._propagate_cov(
                self._dynamics(self._slot(target)), (target - self.cov_step) * self.dt
            )
            self.cov_step = target

    # -------------------------------------------------------------- update
    def fuse(self, fix: Fix, *, at: int | None = None) -> None:
        """Fuse one fix as measured at physics step ``at`` (default: the fix's own step).

        ``at`` must be one of the kept steps (``step - horizon`` to ``step``).
        """
        s = fix.step if at is None else int(at)
        if not self.step - self.horizon <= s <= self.step:
            raise ValueError(f"fix of step {s} is outside the kept steps up to {self.step}")
        c = self._slot(s)
        f = self._dynamics(c)
        self._propagate_cov(f, (s - self.cov_step) * self.dt)
        self.cov_step = s
        parts = [fix.pos - self._pos[c]]
        if self.fix_settings.vel_std is not None:
            assert fix.vel is not None
            parts.append(fix.vel - self._vel[c])
        if self.fix_settings.att_std is not None:
            assert fix.quat is not None
            parts.append(quat_log(_product(_conj(self._quat[c]), fix.quat)))
        innovation = np.concatenate(parts, axis=1)  # (N, m)
        rows = self._rows
        cov = self.cov
        pht = cov[:, :, rows]  # (N, 15, m)
        s_mat = pht[:, rows, :] + self._fix_cov
        gain = np.swapaxes(np.linalg.solve(s_mat, np.swapaxes(pht, 1, 2)), 1, 2)  # (N, 15, m)
        dx = np.einsum("nim,nm->ni", gain, innovation)
        cov = cov - gain @ np.swapaxes(pht, 1, 2)  # P - K H P
        self.cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
        self._inject(f, dx, s)

    def _inject(self, f: np.ndarray, dx: np.ndarray, s: int) -> None:
        """Correct the kept states from step ``s`` to now by ``Phi(t - t_s) dx``: those
        that later fixes will be fused against (every ``period`` steps after ``s``) and now's
        (the others are never read again)."""
        later = list(range(s + self.period, self.step, self.period))
        steps = np.array([*later, self.step]) if s < self.step else np.array([s])
        ages = (steps - s) * self.dt  # (J,)
        a = ages[:, None, None]
        corr = dx + np.zeros((len(steps), 1, 1))  # (J, N, 15)
        if s < self.step:
            f1 = (f @ dx[..., None])[..., 0]
            f2 = (f @ f1[..., None])[..., 0]
            f3 = (f @ f2[..., None])[..., 0]
            corr += a * f1 + (a * a / 2.0) * f2 + (a**3 / 6.0) * f3
        if len(steps) == 1:  # one kept state: views, no gather and scatter
            c = int(steps[0]) % (self.horizon + 1)
            d = corr[0]
            self._pos[c] += d[:, _P]
            self._vel[c] += d[:, _V]
            self._quat[c] = _turn(self._quat[c], d[:, _TH])
            self._ba[c] += d[:, _BA]
            self._bg[c] += d[:, _BG]
            return
        slots = steps % (self.horizon + 1)
        self._pos[slots] += corr[..., _P]
        self._vel[slots] += corr[..., _V]
        turned = _turn(self._quat[slots].reshape(-1, 4), corr[..., _TH].reshape(-1, 3))
        self._quat[slots] = turned.reshape(len(slots), self.n, 4)
        self._ba[slots] += corr[..., _BA]
        self._bg[slots] += corr[..., _BG]


def _conj(quat: np.ndarray) -> np.ndarray:
    out = np.array(quat, dtype=np.float64, copy=True)
    out[..., 1:] *= -1.0
    return out


class Onboard:
    """The sensors and the estimator of ``n`` drones, fed with the truth after every step.

    Args:
        settings: ``physics.sensors``.
        n: number of drones.
        dt: the physics step [s] (the IMU's period).
        seed: the run's seed (the IMU's and the fixes' streams).
        gravity: ``(3,)`` gravity [m/s^2] (the model's).
    """

    def __init__(
        self, settings: SensorSettings, n: int, dt: float, seed: int, *, gravity: np.ndarray
    ) -> None:
        self.settings = settings
        self.n, self.dt = int(n), float(dt)
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.imu = Imu(settings.imu, n, dt, seed)
        self.fixes = Fixes(settings.fix, n, dt, seed)
        horizon = self.fixes.delay if settings.compensate_latency else 0
        self.estimator = Estimator(
            settings.imu,
            settings.fix,
            n,
            dt,
            gravity=self.gravity,
            horizon=horizon,
            period=self.fixes.period,
        )
        self.steps = 0
        self._rot: list[np.ndarray] = []
        self._dv: list[np.ndarray] = []
        self._omega: list[np.ndarray] = []

    def reset(self, truth: DroneState) -> None:
        """Back to the start, the estimate at ``truth``."""
        self.imu.reset()
        self.fixes.reset()
        self.estimator.reset(truth)
        self.steps = 0
        self._rot.clear()
        self._dv.clear()
        self._omega.clear()

    def after_step(
        self,
        rot: np.ndarray,
        vel_before: np.ndarray,
        pos: np.ndarray,
        quat: np.ndarray,
        vel: np.ndarray,
        omega: np.ndarray,
    ) -> None:
        """One physics step has run: keep what its IMU sample and any fix due now need.

        The samples are made and the estimator runs over them at :meth:`flush` (at the end of
        every control tick, and whenever the estimate is asked for): the same arithmetic as
        step by step, in fewer NumPy calls.

        Args:
            rot: ``(N, 3, 3)`` ``world_R_body`` at the step's start (the thrust's frame).
            vel_before: ``(N, 3)`` world velocity at the step's start [m/s].
            pos, quat, vel: the true position [m], attitude (wxyz) and world velocity
                [m/s] after the step, ``(N, 3)``, ``(N, 4)``, ``(N, 3)``.
            omega: ``(N, 3)`` the body rate after the step [rad/s] (what the step turned by).
        """
        self._rot.append(rot.copy())
        self._dv.append(vel - vel_before)
        self._omega.append(omega.copy())
        self.steps += 1
        if self.fixes.due(self.steps):
            self.fixes.measure(self.steps, pos, vel, quat)

    def flush(self) -> None:
        """Sample the IMU over the steps kept since the last flush, run the estimator over
        them and fuse every fix delivered in between, at its step."""
        count = len(self._rot)
        if not count:
            return
        rot, dv, omega = np.stack(self._rot), np.stack(self._dv), np.stack(self._omega)
        self._rot.clear()
        self._dv.clear()
        self._omega.clear()
        world = dv / self.dt - self.gravity
        specific = (np.swapaxes(rot, 2, 3) @ world[..., None])[..., 0]  # R^T (a - g)
        accel, gyro = self.imu.sample(specific, omega)
        est = self.estimator
        first = est.step  # the estimator's step at the first kept sample
        while True:
            fix = self.fixes.delivered(self.steps)
            if fix is None:
                break
            arrival = max(fix.step + self.fixes.delay, est.step)
            est.propagate(
                accel[est.step - first : arrival - first], gyro[est.step - first : arrival - first]
            )
            at = fix.step if self.settings.compensate_latency else arrival
            est.fuse(fix, at=at)
        est.propagate(accel[est.step - first :], gyro[est.step - first :])
        est.advance_cov()

    def estimate(self) -> DroneState:
        """The estimate now (what the planner and the controller fly on)."""
        self.flush()
        return self.estimator.state()
