"""What a drone measures of itself: an IMU and position fixes, noisy, biased and late.

``physics.sensors`` (:class:`SensorSettings`, off by default): with it on, the planner and
the controller fly on an estimate (:mod:`mjswarm.vehicle.estimator`) made from these
measurements instead of the true state. Everything else (the crash monitor, the exact
distances, the safety filter, the recording's ``pos``/``quat``/``vel``/``omega``, the
metrics) keeps reading the truth.

- **IMU** (:class:`Imu`), sampled at every physics step ``dt``: the accelerometer
  measures the specific force in the body frame, ``f = R^T (a - g)`` (``a`` the world
  acceleration over the step, ``g`` gravity), the gyro the body rate; each axis of each adds
  a bias that walks, ``b_{k+1} = b_k + sigma_w sqrt(dt) xi``, and white noise of density
  ``sigma_n``, ``sigma_n / sqrt(dt) eta`` per sample (``xi``, ``eta`` unit normal).
  Densities in ``[unit] / sqrt(Hz)``, as datasheets and calibration tools (Kalibr) give them.
- **Fixes** (:class:`Fixes`), like a motion-capture system or RTK GNSS: every
  ``1 / rate_hz`` the position (and, if asked, the velocity and the attitude) plus Gaussian
  noise, delivered ``latency`` seconds after the instant it was measured at.

The noise of each drone is its own: one stream per kind (IMU, fixes) drawn from the run's
seed; a run replays from its seed and number of drones.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.settings import check_boolean, check_number, settings_from_mapping

__all__ = [
    "Fix",
    "FixSettings",
    "Fixes",
    "Imu",
    "ImuSettings",
    "SensorSettings",
    "quat_exp",
    "quat_log",
    "quat_mul",
    "sensor_settings",
]

#: the random streams' second seed word, one per kind of sensor
_IMU_STREAM, _FIX_STREAM = 4151, 4152


@dataclass(frozen=True, kw_only=True)
class ImuSettings:
    """Accelerometer and gyro (``physics.sensors.imu``), sampled at every physics step.

    Defaults: the ADIS16448 of the EuRoC MAV data set (Burri et al., IJRR 2016, its
    Kalibr ``imu.yaml``): a good MEMS IMU.

    Attributes:
        accel_noise: accelerometer white-noise density [m/s^2/sqrt(Hz)].
        accel_bias_walk: accelerometer bias random walk [m/s^3/sqrt(Hz)].
        accel_bias: standard deviation of each axis's bias at the start [m/s^2].
        gyro_noise: gyro white-noise density [rad/s/sqrt(Hz)].
        gyro_bias_walk: gyro bias random walk [rad/s^2/sqrt(Hz)].
        gyro_bias: standard deviation of each axis's bias at the start [rad/s].
    """

    accel_noise: float = 2.0e-3
    accel_bias_walk: float = 3.0e-3
    accel_bias: float = 0.0
    gyro_noise: float = 1.6968e-4
    gyro_bias_walk: float = 1.9393e-5
    gyro_bias: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "accel_noise",
            "accel_bias_walk",
            "accel_bias",
            "gyro_noise",
            "gyro_bias_walk",
            "gyro_bias",
        ):
            object.__setattr__(self, name, check_number(getattr(self, name), name, minimum=0.0))


@dataclass(frozen=True, kw_only=True)
class FixSettings:
    """Position fixes (``physics.sensors.fix``), like motion capture or RTK GNSS.

    Defaults: a moderate external positioning system (1 cm, 0.01 rad, 50 Hz, 20 ms late),
    between a motion-capture system (about 1 mm, 100-300 Hz, a few ms) and RTK GNSS
    (about 2 cm, 5-20 Hz, about 0.1 s, no attitude).

    Attributes:
        rate_hz: fixes per second [Hz]; ``1 / rate_hz`` must be a whole number of physics steps.
        pos_std: standard deviation of each axis of a position fix [m].
        vel_std: of each axis of a velocity fix [m/s]; None: fixes carry no velocity.
        att_std: of each axis of an attitude fix, a rotation vector in the body frame
            [rad]; None: fixes carry no attitude (then the heading is not observed).
        latency: from the instant a fix measures to the instant it is delivered [s]; a
            whole number of physics steps.
    """

    rate_hz: float = 50.0
    pos_std: float = 0.01
    vel_std: float | None = None
    att_std: float | None = 0.01
    latency: float = 0.02

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate_hz", check_number(self.rate_hz, "rate_hz", positive=True))
        object.__setattr__(self, "pos_std", check_number(self.pos_std, "pos_std", minimum=0.0))
        for name in ("vel_std", "att_std"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_number(value, name, minimum=0.0))
        object.__setattr__(self, "latency", check_number(self.latency, "latency", minimum=0.0))


@dataclass(frozen=True, kw_only=True)
class SensorSettings:
    """Sensors and the estimator the controllers fly on (``physics.sensors``).

    Attributes:
        enabled: the planner and the controller get the estimate, not the truth.
        imu: the IMU's noise (:class:`ImuSettings`).
        fix: the position fixes (:class:`FixSettings`).
        compensate_latency: the estimator fuses a late fix at the instant it measured
            (and carries the correction forward to now); off: as if it measured at its
            arrival, so the estimate lags by the latency.
    """

    enabled: bool = False
    imu: ImuSettings = ImuSettings()
    fix: FixSettings = FixSettings()
    compensate_latency: bool = True

    def __post_init__(self) -> None:
        check_boolean(self.enabled, "enabled")
        check_boolean(self.compensate_latency, "compensate_latency")


def sensor_settings(raw: Any, where: str = "physics.sensors") -> SensorSettings:
    """:class:`SensorSettings` from a mission's ``physics.sensors`` mapping (or None).

    A mapping that is given turns the sensors on unless it says ``enabled: false``;
    ``true`` and ``false`` stand for the defaults on and off.
    """
    if raw is None:
        return SensorSettings()
    if isinstance(raw, SensorSettings):
        return raw
    if isinstance(raw, bool):
        return SensorSettings(enabled=raw)
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(raw).__name__}")
    data = dict(raw)
    imu = settings_from_mapping(ImuSettings, data.pop("imu", None), f"{where}.imu")
    fix = settings_from_mapping(FixSettings, data.pop("fix", None), f"{where}.fix")
    data.setdefault("enabled", True)
    return settings_from_mapping(SensorSettings, {**data, "imu": imu, "fix": fix}, where)


# ------------------------------------------------------------- quaternions
def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a b`` of wxyz quaternions ``(..., 4)``."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        axis=-1,
    )


def quat_exp(rotvec: np.ndarray) -> np.ndarray:
    """Unit wxyz quaternions ``(..., 4)`` of rotation vectors ``(..., 3)`` [rad]."""
    angle = np.linalg.norm(rotvec, axis=-1)
    half = 0.5 * angle
    # sin(half) / angle, with its limit 1/2 at zero
    scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate((np.cos(half)[..., None], rotvec * scale[..., None]), axis=-1)


def quat_log(quat: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` [rad] of unit wxyz quaternions (the shorter way round)."""
    q = np.where(quat[..., :1] < 0.0, -quat, quat)
    vec = q[..., 1:]
    s = np.linalg.norm(vec, axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0)
    return vec * scale[..., None]


# ------------------------------------------------------------------ models
class Imu:
    """The accelerometers and gyros of ``n`` drones, sampled every ``dt`` seconds.

    Args:
        settings: the noise (:class:`ImuSettings`).
        n: number of drones.
        dt: sample period [s] (the physics step).
        seed: the run's seed.
    """

    def __init__(self, settings: ImuSettings, n: int, dt: float, seed: int) -> None:
        self.settings, self.n, self.dt, self.seed = settings, int(n), float(dt), int(seed)
        s = settings
        root_dt = math.sqrt(self.dt)
        # per-sample standard deviations: white noise sigma / sqrt(dt), walk sigma sqrt(dt)
        self._scale = np.array(
            [
                s.accel_noise / root_dt,
                s.gyro_noise / root_dt,
                s.accel_bias_walk * root_dt,
                s.gyro_bias_walk * root_dt,
            ]
        )[:, None, None]
        self.accel_bias = np.zeros((self.n, 3))
        self.gyro_bias = np.zeros((self.n, 3))
        self._rng = np.random.default_rng()
        self.reset()

    def reset(self) -> None:
        """Back to the start: the streams reseeded, the biases drawn from their spread."""
        self._rng = np.random.default_rng(np.random.SeedSequence([self.seed, _IMU_STREAM]))
        start = self._rng.standard_normal((2, self.n, 3))
        self.accel_bias = self.settings.accel_bias * start[0]
        self.gyro_bias = self.settings.gyro_bias * start[1]

    def sample(
        self, specific_force: np.ndarray, omega: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Consecutive samples ``(accel, gyro)``, ``(S, N, 3)`` each, from the true body-frame
        specific forces [m/s^2] and body rates [rad/s] ``(S, N, 3)`` of ``S`` steps; the
        biases walk one step after each sample. ``(N, 3)`` inputs: one sample."""
        one = specific_force.ndim == 2
        f = specific_force[None] if one else specific_force
        w = omega[None] if one else omega
        steps = f.shape[0]
        draw = self._rng.standard_normal((steps, 4, self.n, 3)) * self._scale
        # the bias of sample j: the start's plus the walk of the j steps before it
        walk = np.cumsum(draw[:, 2:], axis=0)
        ba = np.concatenate((self.accel_bias[None], self.accel_bias + walk[:-1, 0]))
        bg = np.concatenate((self.gyro_bias[None], self.gyro_bias + walk[:-1, 1]))
        accel = f + ba + draw[:, 0]
        gyro = w + bg + draw[:, 1]
        self.accel_bias = self.accel_bias + walk[-1, 0]
        self.gyro_bias = self.gyro_bias + walk[-1, 1]
        return (accel[0], gyro[0]) if one else (accel, gyro)


@dataclass(frozen=True)
class Fix:
    """One fix of every drone, measured at step ``step`` (``step * dt`` seconds from the start).

    Attributes:
        step: the physics step it measured at (counted from the reset).
        pos: ``(N, 3)`` measured positions [m].
        vel: ``(N, 3)`` measured velocities [m/s], or None.
        quat: ``(N, 4)`` measured attitudes, wxyz ``world_R_body``, or None.
    """

    step: int
    pos: np.ndarray
    vel: np.ndarray | None
    quat: np.ndarray | None


class Fixes:
    """The position fixes of ``n`` drones: measured every ``period`` steps, delivered late.

    Args:
        settings: rate, noise and latency (:class:`FixSettings`).
        n: number of drones.
        dt: the physics step [s]; the rate and the latency must be whole numbers of it.
        seed: the run's seed.
        where: the settings' place in the mission, for errors.
    """

    def __init__(
        self, settings: FixSettings, n: int, dt: float, seed: int, *, where: str = "physics.sensors"
    ) -> None:
        self.settings, self.n, self.dt, self.seed = settings, int(n), float(dt), int(seed)
        if settings.rate_hz * dt > 1.0 + 1e-9:
            raise ConfigError(
                f"{where}.fix.rate_hz: {settings.rate_hz:g} Hz is faster than the physics "
                f"({1.0 / dt:g} Hz)"
            )
        self.period = _whole_steps(
            1.0 / settings.rate_hz, dt, f"{where}.fix.rate_hz", "1 / rate_hz"
        )
        self.delay = _whole_steps(settings.latency, dt, f"{where}.fix.latency", "latency")
        self._queue: deque[Fix] = deque()
        self._rng = np.random.default_rng()
        self.reset()

    def reset(self) -> None:
        """Back to the start: nothing in flight, the stream reseeded."""
        self._queue.clear()
        self._rng = np.random.default_rng(np.random.SeedSequence([self.seed, _FIX_STREAM]))

    def due(self, step: int) -> bool:
        """Whether a fix measures at physics step ``step`` (a multiple of the period, the
        first at step ``period``)."""
        return step > 0 and step % self.period == 0

    def measure(self, step: int, pos: np.ndarray, vel: np.ndarray, quat: np.ndarray) -> None:
        """The fix of step ``step`` from the true state then, queued for its delivery
        ``delay`` steps later (fixes are measured in the order of their steps)."""
        s = self.settings
        noise = self._rng.standard_normal((3, self.n, 3))
        quat_fix = None
        if s.att_std is not None:
            quat_fix = quat_mul(quat, quat_exp(s.att_std * noise[2]))
        self._queue.append(
            Fix(
                step=step,
                pos=pos + s.pos_std * noise[0],
                vel=None if s.vel_std is None else vel + s.vel_std * noise[1],
                quat=quat_fix,
            )
        )

    def delivered(self, step: int) -> Fix | None:
        """The next queued fix if it has arrived by physics step ``step``, else None."""
        if self._queue and self._queue[0].step + self.delay <= step:
            return self._queue.popleft()
        return None


def _whole_steps(duration: float, dt: float, where: str, what: str) -> int:
    steps = round(duration / dt)
    if abs(steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ConfigError(
            f"{where}: {what} = {duration:g} s is not a whole number of physics steps "
            f"(dt_physics {dt:g} s)"
        )
    return int(steps)
