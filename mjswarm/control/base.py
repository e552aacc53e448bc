"""The controller role, the cascade geometry it shares, and the baseline controller.

A controller turns the drones' state and their references into the desired
body wrench ``(N, 4)``: collective thrust U1 [N] and body torques U2, U3, U4
[N m] about body x, y, z. The mixer then says what was actually applied, and
the controller is told (:meth:`Controller.applied`) so that incremental or
integrating controllers do not wind up when the rotors saturate.

No MuJoCo import here: controllers are NumPy and compiled kernels
(:mod:`mjswarm.kernels.mpc`), batched over drones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.kernels import mpc as _k
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe


class Controller(Protocol):
    """What the simulator needs of a controller."""

    def reset(self, state: DroneState) -> None:
        """Forget the past; the drones are now in ``state``."""

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """Desired wrench ``(N, 4)`` ``[U1, U2, U3, U4]`` for this tick."""

    def applied(self, wrench: np.ndarray) -> None:
        """The wrench ``(N, 4)`` the mixer actually applied after rotor limits."""


@dataclass(frozen=True)
class TiltLimit:
    """Limits of the outer (position) loop.

    Attributes:
        max_tilt: largest commanded roll/pitch tilt [rad] (default 30 deg).
        min_thrust_ratio: collective thrust kept above this fraction of the weight
            when the commanded vertical acceleration would make it smaller.
    """

    max_tilt: float = float(np.deg2rad(30.0))
    min_thrust_ratio: float = 0.1

    def __post_init__(self) -> None:
        if not (0.0 < self.max_tilt < np.pi / 2):
            raise ConfigError(f"max_tilt must be in (0, 90) deg, got {np.rad2deg(self.max_tilt)}")
        if not (0.0 <= self.min_thrust_ratio < 1.0):
            raise ConfigError(f"min_thrust_ratio must be in [0, 1), got {self.min_thrust_ratio}")


def acceleration_to_attitude(
    acc: np.ndarray, yaw: np.ndarray, airframe: Airframe, limit: TiltLimit
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Collective thrust and roll/pitch that produce a world acceleration.

    Inverts the Z-Y-X relations ``m (a + g e_z) = U1 R(phi, theta, psi) e_z``
    at the given heading, after limiting the tilt to ``limit.max_tilt`` and
    keeping the thrust positive (vertical demand first: the horizontal part
    is shortened, never the vertical).

    Args:
        acc: ``(N, 3)`` desired world acceleration [m/s^2].
        yaw: ``(N,)`` heading [rad] at which to realise it.

    Returns:
        ``(thrust (N,) [N], roll (N,) [rad], pitch (N,) [rad])``.
    """
    acc = np.asarray(acc, dtype=np.float64)
    n = acc.shape[0]
    heading = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (n,))
    thrust, num, den = np.empty(n), np.empty((2, n)), np.empty((2, n))
    _k.tilt_arguments(
        acc, heading, thrust, num, den, airframe.gravity, limit.min_thrust_ratio,
        float(np.tan(limit.max_tilt)), airframe.mass,
    )  # fmt: skip
    pitch, roll = np.arctan2(num, den)
    return thrust, roll, pitch


def govern_speed(acc: np.ndarray, vel: np.ndarray, max_speed: float, rate: float) -> np.ndarray:
    """The commanded acceleration with its speed-raising part bounded (a speed governor).

    With ``h = max_speed - |v|`` the condition ``dh/dt >= -rate h`` (a control
    barrier function on the speed) reads ``v_hat . a <= rate h``. Where the
    command asks for more, its component along the velocity is reduced to
    that bound (the smallest change that meets it); the rest of the command,
    turning and braking, is kept. Below the limit the drone may still speed up,
    less and less as it nears the limit; above it (after a push) it is made to
    slow down at ``rate`` times the excess. With the command realised at once
    the speed never exceeds ``max_speed``; a lag in realising it (the tilt
    must change first) lets it overshoot by about ``lag * rate * h0``.

    Args:
        acc: ``(N, 3)`` commanded world acceleration [m/s^2] (gravity excluded).
        vel: ``(N, 3)`` world velocity [m/s].
        max_speed: the speed limit [m/s] (``inf``: none, ``acc`` is returned).
        rate: ``rate`` [1/s] of the barrier (larger: closer to the limit, harder braking).

    Returns:
        ``(N, 3)`` the governed acceleration (a new array; ``acc`` is not changed).
    """
    if not np.isfinite(max_speed):
        return acc
    return _k.govern_speed(
        np.asarray(acc, dtype=np.float64), np.asarray(vel, dtype=np.float64), max_speed, rate
    )
