"""Rotor (motor + propeller) speed dynamics: a first-order lag, batched over drones.

Each rotor's actual speed ``w`` follows its commanded speed ``w_c`` as

    dw/dt = (w_c - w) / tau,

with ``tau`` the airframe's ``motor_tau_up`` while the rotor speeds up (``w_c > w``)
and ``motor_tau_down`` while it slows down. The command is held over a physics step
``dt``, so the step is integrated exactly (zero-order hold):

    w(t + dt) = w_c + (w(t) - w_c) exp(-dt / tau),

and a step from rest reaches ``1 - 1/e`` (63.2 %) of the command after one time
constant whatever ``dt`` is. The actual speed is saturated to ``[0, w_max]``.
The step is compiled (:func:`mjswarm.kernels.substeps.motor_step`), the one the
simulator's compiled substeps run (:mod:`mjswarm.kernels.substeps`).
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.kernels.substeps import motor_step
from mjswarm.vehicle.airframe import Airframe

__all__ = ["Motors"]


class Motors:
    """First-order rotor dynamics of ``n`` drones with four rotors each.

    Args:
        airframe: the drones' airframe (time constants and ``max_rotor_speed``).
        n: number of drones.
        dt: the physics step [s] (one :meth:`step`).
        tau_up: override of ``airframe.motor_tau_up`` [s] (None: the airframe's).
        tau_down: override of ``airframe.motor_tau_down`` [s].
    """

    def __init__(
        self,
        airframe: Airframe,
        n: int,
        dt: float,
        *,
        tau_up: float | None = None,
        tau_down: float | None = None,
    ) -> None:
        up = airframe.motor_tau_up if tau_up is None else float(tau_up)
        down = airframe.motor_tau_down if tau_down is None else float(tau_down)
        for name, tau in (("time_constant_up", up), ("time_constant_down", down)):
            if not math.isfinite(tau) or tau <= 0:
                raise ConfigError(f"motors: {name} must be > 0 s, got {tau:g}")
        if not math.isfinite(dt) or dt <= 0:
            raise ConfigError(f"motors: the physics step must be > 0 s, got {dt:g}")
        self.tau_up, self.tau_down, self.dt = up, down, float(dt)
        #: per-step decay factors exp(-dt / tau)
        self.a_up = math.exp(-self.dt / up)
        self.a_down = math.exp(-self.dt / down)
        self.max_speed = float(airframe.max_rotor_speed)
        #: ``(n, 4)`` actual rotor speeds [rad/s]
        self.speed = np.zeros((n, 4))

    def reset(self, speed: np.ndarray | float = 0.0) -> None:
        """Set the actual speeds (default: rotors at rest)."""
        self.speed[:] = np.clip(speed, 0.0, self.max_speed)

    def step(self, command: np.ndarray) -> np.ndarray:
        """Advance one physics step under ``command`` ``(n, 4)`` [rad/s]; the new speeds.

        Returns the internal ``(n, 4)`` array (updated in place; copy to keep it).
        """
        # w <- c + (w - c) a (a_up where the command is above w), saturated to [0, w_max]
        motor_step(self.speed, command, self.a_up, self.a_down, self.max_speed)
        return self.speed
