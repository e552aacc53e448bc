"""The baseline PD cascade, kept as the comparison for the paper's MPC."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjswarm.control.base import TiltLimit, acceleration_to_attitude
from mjswarm.errors import ConfigError
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe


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
