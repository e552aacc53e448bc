"""The baseline PD cascade, kept as the comparison for the paper's MPC."""

from __future__ import annotations

import numpy as np

from mjswarm.control.base import TiltLimit, acceleration_to_attitude, govern_speed
from mjswarm.control.filter import apply_constraints
from mjswarm.control.settings import BaselineGains
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe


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
        if g.max_speed is not None:
            acc = govern_speed(acc, state.vel, g.max_speed, g.speed_rate)
        acc = apply_constraints(acc, ref.constraints)  # the safety filter's, if any
        thrust, roll, pitch = acceleration_to_attitude(acc, ref.yaw, self.airframe, self.limit)
        euler = quat_to_euler(state.quat)
        err = np.stack([roll, pitch, ref.yaw], axis=1) - euler
        err[:, 2] = wrap_angle(err[:, 2])
        kp, kd = np.asarray(g.kp_att), np.asarray(g.kd_att)
        torque = self.airframe.inertia * (kp * err - kd * state.omega)
        return np.concatenate([thrust[:, None], torque], axis=1)
