"""The controller role, the cascade geometry it shares, and the baseline controller.

A controller turns the drones' state and their references into the desired
body wrench ``(N, 4)``: collective thrust U1 [N] and body torques U2, U3, U4
[N m] about body x, y, z. The mixer then says what was actually applied, and
the controller is told (:meth:`Controller.applied`) so that incremental or
integrating controllers do not wind up when the rotors saturate.

No MuJoCo import here: controllers are pure NumPy, batched over drones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mjswarm.airframe import Airframe
from mjswarm.errors import ConfigError
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference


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
    g = airframe.gravity
    fz = np.maximum(acc[:, 2] + g, limit.min_thrust_ratio * g)
    fxy = acc[:, :2]
    norm_xy = np.hypot(fxy[:, 0], fxy[:, 1])
    cap = np.tan(limit.max_tilt) * fz
    scale = np.where(norm_xy > cap, cap / np.maximum(norm_xy, 1e-12), 1.0)
    fx, fy = fxy[:, 0] * scale, fxy[:, 1] * scale
    c, s = np.cos(yaw), np.sin(yaw)
    fb_x = c * fx + s * fy
    fb_y = -s * fx + c * fy
    norm = np.sqrt(fb_x**2 + fb_y**2 + fz**2)
    pitch = np.arctan2(fb_x, fz)
    roll = np.arctan2(-fb_y, np.hypot(fb_x, fz))
    return airframe.mass * norm, roll, pitch


@dataclass(frozen=True)
class BaselineGains:
    """Gains of the baseline PD cascade.

    Attributes:
        kp_pos, kd_pos: position loop [1/s^2], [1/s].
        kp_att, kd_att: ``(3,)`` attitude loop for roll, pitch, yaw [1/s^2], [1/s].
    """

    kp_pos: float = 2.0
    kd_pos: float = 2.8
    kp_att: tuple[float, float, float] = (60.0, 60.0, 20.0)
    kd_att: tuple[float, float, float] = (14.0, 14.0, 8.0)

    def __post_init__(self) -> None:
        values = [self.kp_pos, self.kd_pos, *self.kp_att, *self.kd_att]
        if not all(np.isfinite(v) and v >= 0 for v in values):
            raise ConfigError(f"baseline gains must be finite and >= 0, got {values}")


class BaselineController:
    """A plain PD cascade, kept as the comparison for the paper's MPC.

    Outer loop: ``a = a_ref + kp (p_ref - p) + kd (v_ref - v)`` turned into
    thrust and roll/pitch by :func:`acceleration_to_attitude`. Inner loop:
    ``tau = I (kp (angle_ref - angle) - kd omega)`` per body axis. Memoryless,
    so it ignores what the mixer applied.

    Args:
        airframe: the drones' airframe.
        gains: PD gains.
        limit: tilt and thrust limits.
    """

    def __init__(
        self,
        airframe: Airframe,
        gains: BaselineGains | None = None,
        *,
        limit: TiltLimit | None = None,
    ) -> None:
        self.airframe = airframe
        self.gains = gains or BaselineGains()
        self.limit = limit or TiltLimit()

    def reset(self, state: DroneState) -> None:  # noqa: D102 - memoryless
        del state

    def applied(self, wrench: np.ndarray) -> None:  # noqa: D102 - memoryless
        del wrench

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """Desired wrench ``(N, 4)``; see the class docstring."""
        g = self.gains
        acc = ref.acc + g.kp_pos * (ref.pos - state.pos) + g.kd_pos * (ref.vel - state.vel)
        thrust, roll, pitch = acceleration_to_attitude(acc, ref.yaw, self.airframe, self.limit)
        euler = quat_to_euler(state.quat)
        err = np.stack([roll, pitch, ref.yaw], axis=1) - euler
        err[:, 2] = wrap_angle(err[:, 2])
        kp, kd = np.asarray(g.kp_att), np.asarray(g.kd_att)
        torque = self.airframe.inertia * (kp * err - kd * state.omega)
        return np.concatenate([thrust[:, None], torque], axis=1)
