"""Settings of the shipped controllers: frozen dataclasses, checked on construction.

They live apart from the controllers so that reading a mission (which fills them)
never imports controller code: a replay loads missions and runs no controller.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.settings import check_array, check_number

if TYPE_CHECKING:
    from mjswarm.vehicle.airframe import Airframe
    from mjswarm.vehicle.physics import PhysicsSettings

__all__ = ["BaselineGains", "MPCSettings", "Weight", "linear_drag"]

Weight = float | tuple[float, ...]


def linear_drag(airframe: Airframe, air_density: float = 1.225) -> tuple[float, float, float]:
    """The rotors' drag on a hovering drone, linear in its velocity: rates [1/s] (x, y, z).

    Horizontally the rotor drag (H-force) ``-w k_d v`` of each of the four rotors at the
    hover speed ``w_h``: ``4 w_h k_d / m``. Vertically the axial inflow's thrust loss,
    whose slope at hover is ``k_z w_h / (2 (1 + k_z / (4 rho A kappa)))`` per rotor
    (``kappa = sqrt(c_T / (2 rho A))``, ``A = pi R^2``;
    :func:`mjswarm.vehicle.aero.axial_thrust_change`): four of them over ``m``. The body
    drag is quadratic in the speed and has no linear part at hover.

    Args:
        airframe: its mass, thrust coefficient, ``rotor_drag`` ``[k_d, k_z]`` and
            propeller radius.
        air_density: ``rho`` [kg/m^3].
    """
    w = airframe.hover_rotor_speed
    k_d, k_z = (float(v) for v in airframe.rotor_drag)
    area = math.pi * airframe.prop_radius**2
    kappa = math.sqrt(airframe.thrust_coeff / (2.0 * air_density * area))
    slope = k_z * w / (2.0 * (1.0 + k_z / (4.0 * air_density * area * kappa)))
    horizontal = 4.0 * w * k_d / airframe.mass
    return (horizontal, horizontal, 4.0 * slope / airframe.mass)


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
        att_wu: ``(3,)`` roll, pitch, yaw torque-move weights [1/(N m)^2] for the
            paper's airframe; the controller scales them by ``(I_paper / I)^2`` per axis
            for an airframe of inertia ``I`` (the same loop in angular acceleration).
        max_pos_error: the position error seen by the position loop is shortened
            to at most this length [m] (``inf``: never). A far target is then
            approached as a carrot that stays within reach, so the unconstrained
            plan does not assume more acceleration than the tilt limit allows
            (a 10 m step overshoots by about 10 % without it).
        max_tilt_deg: largest commanded roll/pitch [deg].
        min_thrust_ratio: collective thrust kept above this fraction of the weight.
        max_speed: the drones' speed limit [m/s], kept by a speed governor on the
            commanded acceleration (:func:`mjswarm.control.base.govern_speed`).
            ``None`` (the default): the mission's ``apf.max_speed``, the limit on
            every reference, so that a drone catching up its reference does not fly
            faster than the reference may; ``inf``: no limit.
        speed_rate: the governor's rate [1/s]: the commanded speed-up along the
            velocity is at most ``speed_rate * (max_speed - speed)``.
        speed_lead: the governor's look-ahead [s]: it bounds the velocity the drone
            will have once the model's realised (lagged) acceleration has acted this
            long, ``vel + speed_lead * a``, so that the attitude lag does not carry
            the drone past the limit (0: the measured velocity alone). The default
            is what kept swerving avoidance manoeuvres within 10 % of the limit
            (0.4 s did not: the realised acceleration lags a swinging command by
            about 0.3 s more than the model's lag).
        motor_lag: time constant [s] of the first-order lag from commanded to
            realised thrust and torques (the rotors' speed dynamics), put into both
            loops' models: the attitude model becomes ``angle'' = alpha``,
            ``alpha' = (torque / I - alpha) / motor_lag``, the vertical axis of the
            position model gets this lag and the horizontal ones the closed lagged
            attitude loop itself (linearised at hover), the attitude and yaw horizons grow
            by ``3 motor_lag`` and the position horizons by three times the delay the lag
            adds to each axis' realised acceleration beyond the paper's model
            (:mod:`mjswarm.control.mpc`).
            ``None`` (the default): the physics' own, the mean of the rotors'
            ``time_constant_up`` and ``time_constant_down`` when ``physics.motors`` is
            on, else 0; 0: no lag modelled (the paper's cascade).
        drag: ``(3,)`` linear drag rates [1/s] along world x, y, z (or one number for all
            three) in the position model with the rotors' lag, ``vel' = a - drag vel``
            (unused where ``motor_lag`` is 0). ``None`` (the default): the physics' own,
            :func:`linear_drag` of the airframe where ``physics.aero.rotor_drag`` is on,
            else 0.
        tilt_heading: the heading at which the commanded world acceleration becomes roll
            and pitch: ``"reference"`` (the reference's yaw, the paper's cascade) or
            ``"measured"`` (the drone's own yaw, so that the thrust points where the
            command asks even while the yaw lags its reference). ``None`` (the default):
            ``"measured"`` where the safety filter runs (its guarantee is about the
            world-frame acceleration), else ``"reference"``.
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
    max_speed: float | None = None
    speed_rate: float = 2.0
    speed_lead: float = 0.6
    motor_lag: float | None = None
    drag: Any = None
    tilt_heading: str | None = None

    def __post_init__(self) -> None:
        if self.tilt_heading not in (None, "reference", "measured"):
            raise ConfigError(
                f"tilt_heading must be reference, measured or null, got {self.tilt_heading!r}"
            )
        if self.drag is not None:
            values = self.drag if np.ndim(self.drag) else [self.drag] * 3
            if any(isinstance(v, bool) for v in np.asarray(values, dtype=object).ravel()):
                raise ConfigError(f"drag must be numbers of 1/s, got {self.drag!r}")
            drag = check_array(values, "drag", (3,))
            if (drag < 0).any():
                raise ConfigError(f"drag must be >= 0 1/s on every axis, got {self.drag!r}")
            object.__setattr__(self, "drag", tuple(float(v) for v in drag))
        if self.motor_lag is not None and (
            not _finite_number(self.motor_lag) or self.motor_lag < 0
        ):
            raise ConfigError(
                f"motor_lag must be a number of seconds >= 0 or null, got {self.motor_lag!r}"
            )
        if self.max_speed is not None and (not _number(self.max_speed) or self.max_speed <= 0):
            raise ConfigError(f"max_speed must be > 0 m/s, got {self.max_speed!r}")
        if not _finite_number(self.speed_rate) or not self.speed_rate > 0:
            raise ConfigError(f"speed_rate must be > 0 1/s, got {self.speed_rate!r}")
        if not _finite_number(self.speed_lead) or self.speed_lead < 0:
            raise ConfigError(
                f"speed_lead must be a number of seconds >= 0, got {self.speed_lead!r}"
            )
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

    def for_physics(self, physics: PhysicsSettings, airframe: Airframe) -> MPCSettings:
        """These settings with a ``motor_lag`` and a ``drag`` left at ``None`` taken from the
        physics.

        ``motor_lag``: the rotors' mean time constant where ``physics.motors`` is on, else 0;
        ``drag``: :func:`linear_drag` where ``physics.aero.rotor_drag`` is on, else 0. An
        explicit value is kept. In the paper's (ideal) physics both resolve to 0, so its
        cascade is unchanged.

        Args:
            physics: the mission's physics.
            airframe: the drones' airframe, whose rotor time constants apply where
                ``physics.motors`` does not override them.
        """
        lag = self.motor_lag
        if lag is None:
            motors = physics.motors
            if motors.enabled:
                up, down = motors.time_constant_up, motors.time_constant_down
                up = airframe.motor_tau_up if up is None else up
                down = airframe.motor_tau_down if down is None else down
                lag = 0.5 * (float(up) + float(down))
            else:
                lag = 0.0
        drag = self.drag
        if drag is None:
            aero = physics.aero
            drag = (0.0, 0.0, 0.0)
            if aero is not None and aero.rotor_drag:
                drag = linear_drag(airframe, aero.air_density)
        return dataclasses.replace(self, motor_lag=lag, drag=drag)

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


@dataclass(frozen=True)
class BaselineGains:
    """Gains of the baseline PD cascade.

    Attributes:
        kp_pos, kd_pos: position loop [1/s^2], [1/s].
        kp_att, kd_att: ``(3,)`` attitude loop for roll, pitch, yaw [1/s^2], [1/s].
        max_speed, speed_rate: the speed governor, as in :class:`MPCSettings`.
    """

    kp_pos: float = 2.0
    kd_pos: float = 2.8
    kp_att: tuple[float, float, float] = (60.0, 60.0, 20.0)
    kd_att: tuple[float, float, float] = (14.0, 14.0, 8.0)
    max_speed: float | None = None
    speed_rate: float = 2.0

    def __post_init__(self) -> None:
        if self.max_speed is not None and (not _number(self.max_speed) or self.max_speed <= 0):
            raise ConfigError(f"max_speed must be > 0 m/s, got {self.max_speed!r}")
        check_number(self.speed_rate, "speed_rate", positive=True)
        for name in ("kp_pos", "kd_pos"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, minimum=0.0))
        for name in ("kp_att", "kd_att"):
            gains = check_array(getattr(self, name), name, (3,))
            if np.any(gains < 0):
                raise ConfigError(f"{name}: must be >= 0, got {gains.tolist()}")
            object.__setattr__(self, name, tuple(float(g) for g in gains))
