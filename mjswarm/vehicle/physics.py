"""The physics a mission flies in: the ``ideal`` and ``realistic`` presets and their parts.

``physics.preset`` picks the defaults of the two parts beyond the rigid body:

- ``motors`` (:class:`MotorSettings`): first-order rotor dynamics
  (:mod:`mjswarm.vehicle.motors`);
- ``aero`` (:class:`~mjswarm.vehicle.aero.Aerodynamics`): body drag, rotor drag and
  inflow, translational lift, ground effect and downwash, in the ``wind``
  (:class:`~mjswarm.vehicle.wind.WindSettings`).

``ideal`` (the default, the paper's physics): rotor speeds change at once, no
aerodynamics, no wind. ``realistic``: all of them on, the airframe's coefficients, in
Dryden turbulence (:data:`PRESET_TURBULENCE`: sigma 1 m/s on every axis,
MIL-F-8785C low-altitude scales, each drone's stream drawn from the run's seed). Keys
given under ``physics.motors``, ``physics.aero`` and ``physics.wind`` override the
preset's defaults one by one: a mission's ``physics.wind.turbulence.sigma`` (0: calm air)
wins over the preset's, and its mean wind and gusts are kept.

``physics.sensors`` (:class:`~mjswarm.vehicle.sensors.SensorSettings`) is independent of
the preset and off unless given: an IMU and position fixes with noise, bias and latency,
and the estimator the planner and the controller then fly on
(:mod:`mjswarm.vehicle.estimator`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mjswarm.errors import ConfigError
from mjswarm.settings import check_boolean, check_number, settings_from_mapping
from mjswarm.vehicle.aero import Aerodynamics
from mjswarm.vehicle.sensors import SensorSettings, sensor_settings
from mjswarm.vehicle.wind import WindSettings

__all__ = ["PRESETS", "PRESET_TURBULENCE", "MotorSettings", "PhysicsSettings", "physics_settings"]

#: the presets ``physics.preset`` names
PRESETS = ("ideal", "realistic")

#: each preset's Dryden turbulence intensity [m/s] on every axis, where the mission's
#: ``physics.wind.turbulence.sigma`` does not give one. ``realistic``: 1 m/s, between
#: MIL-F-8785C's low-altitude light and moderate turbulence (``sigma_w = 0.1 W_20``, the
#: wind at 20 ft 15 knots for light, 30 for moderate: 0.77 and 1.54 m/s); ``ideal``: none
PRESET_TURBULENCE = {"ideal": 0.0, "realistic": 1.0}

_AERO_TERMS = ("body_drag", "rotor_drag", "translational_lift", "ground_effect", "downwash")


@dataclass(frozen=True, kw_only=True)
class MotorSettings:
    """Rotor dynamics (``physics.motors``).

    Attributes:
        enabled: actual rotor speeds lag the commanded ones (first order).
        time_constant_up: override of the airframe's spin-up time constant [s].
        time_constant_down: override of the airframe's spin-down time constant [s].
    """

    enabled: bool = False
    time_constant_up: float | None = None
    time_constant_down: float | None = None

    def __post_init__(self) -> None:
        check_boolean(self.enabled, "enabled")
        for name in ("time_constant_up", "time_constant_down"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_number(value, name, positive=True))


@dataclass(frozen=True)
class PhysicsSettings:
    """What the drones fly in beyond the rigid body.

    Attributes:
        preset: ``ideal`` or ``realistic``.
        motors: rotor dynamics.
        aero: the aerodynamics force, or None when none of its terms is on.
        sensors: the sensors and the estimator (``physics.sensors``; off by default).
    """

    preset: str = "ideal"
    motors: MotorSettings = MotorSettings()
    aero: Aerodynamics | None = None
    sensors: SensorSettings = SensorSettings()

    @property
    def ideal(self) -> bool:
        """Nothing beyond the rigid body (the paper's physics)."""
        return not self.motors.enabled and self.aero is None


def physics_settings(
    preset: str = "ideal",
    motors: Any = None,
    aero: Any = None,
    wind: Any = None,
    sensors: Any = None,
    *,
    where: str = "physics",
) -> PhysicsSettings:
    """Physics settings from a preset and the mission's ``motors``, ``aero``, ``wind`` and
    ``sensors`` mappings."""
    if preset not in PRESETS:
        raise ConfigError(f"{where}.preset: unknown preset {preset!r}; valid: {', '.join(PRESETS)}")
    sensing = sensor_settings(sensors, f"{where}.sensors")
    on = preset == "realistic"
    if motors is not None and not isinstance(motors, Mapping):
        raise ConfigError(f"{where}.motors: expected a mapping, got {type(motors).__name__}")
    motor = settings_from_mapping(
        MotorSettings, {"enabled": on, **(motors or {})}, f"{where}.motors"
    )
    if aero is not None and not isinstance(aero, Mapping):
        raise ConfigError(f"{where}.aero: expected a mapping, got {type(aero).__name__}")
    raw_aero = dict(aero or {})
    if "wind" in raw_aero:
        raise ConfigError(f"{where}.aero.wind: the wind is physics.wind, not a key of aero")
    # the mission's own wind (checked as given), and the same with the preset's turbulence
    # where the mission gives no sigma
    own_wind = settings_from_mapping(WindSettings, wind, f"{where}.wind")
    wind_settings = _with_preset_turbulence(own_wind, wind, PRESET_TURBULENCE[preset])
    force = settings_from_mapping(
        Aerodynamics,
        {**dict.fromkeys(_AERO_TERMS, on), **raw_aero},
        f"{where}.aero",
    )
    force = dataclasses.replace(force, wind=wind_settings)
    if not force.any_term:
        # no term feels the air: the preset's turbulence has nothing to act through and is
        # dropped; the mission's own wind is refused below
        force = dataclasses.replace(force, wind=own_wind)
        wind_settings = own_wind
    if not force.any_term and not force.ground_effect:
        if not wind_settings.calm:
            raise ConfigError(
                f"{where}.wind: the wind acts through the aerodynamics, and every term is off: "
                "set physics.preset: realistic or turn on a term of physics.aero"
            )
        return PhysicsSettings(preset=preset, motors=motor, aero=None, sensors=sensing)
    if not force.any_term and not wind_settings.calm:
        raise ConfigError(
            f"{where}.wind: only ground_effect is on and it does not feel the wind: turn on "
            "body_drag, rotor_drag, translational_lift or downwash"
        )
    return PhysicsSettings(preset=preset, motors=motor, aero=force, sensors=sensing)


def _with_preset_turbulence(own: WindSettings, raw: Any, sigma: float) -> WindSettings:
    """``own`` with the preset's turbulence ``sigma`` where the mission's ``raw``
    ``physics.wind`` gives no ``turbulence.sigma`` (its other turbulence keys kept)."""
    turb = raw.get("turbulence") if isinstance(raw, Mapping) else None
    if not sigma or (isinstance(turb, Mapping) and "sigma" in turb):
        return own
    return dataclasses.replace(
        own, turbulence=dataclasses.replace(own.turbulence, sigma=(sigma, sigma, sigma))
    )
