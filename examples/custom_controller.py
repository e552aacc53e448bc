"""A controller of your own: a PID position loop, registered by name and flown.

The built-in ``baseline`` is a PD cascade: under a steady push it settles off its
reference by ``F / (m kp)``. This PID adds the integral of the position error, so the
offset goes away. It is registered in :data:`mjswarm.CONTROLLERS` under ``pid``; from
then on a mission (``controller: {type: pid, pid: {ki: 1.0}}``) and ``mjswarm.Simulation``
find it, and so does the command line run from the same program
(``mjswarm.cli.main.main(["sim", "scene.xml", "--controller", "pid"])``).

    python examples/custom_controller.py --duration 10

Prints the hover error of both controllers under a 2 N side push.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

import mjswarm
from mjswarm.control.base import TiltLimit, acceleration_to_attitude
from mjswarm.rotations import quat_to_euler, wrap_angle


@dataclass(frozen=True)
class PIDGains:
    """The mission's ``controller.pid`` section (every key optional, unknown keys refused)."""

    kp: float = 2.0  # position gain [1/s^2]
    ki: float = 1.0  # integral gain [1/s^3]
    kd: float = 2.8  # velocity gain [1/s]
    kp_att: float = 60.0  # attitude gain [1/s^2]
    kd_att: float = 14.0  # body-rate gain [1/s]


class PIDController:
    """PID on position, PD on attitude; batched over the N drones (arrays ``(N, ...)``)."""

    def __init__(self, airframe: mjswarm.Airframe, gains: PIDGains, dt: float) -> None:
        self.airframe, self.gains, self.dt = airframe, gains, dt
        self.limit = TiltLimit()
        self.integral = np.zeros((0, 3))  # integral of the position error [m s]

    def reset(self, state: mjswarm.DroneState) -> None:
        """A new run: forget the integral."""
        self.integral = np.zeros((state.n, 3))

    def compute(self, state: mjswarm.DroneState, ref: mjswarm.Reference) -> np.ndarray:
        """The wrench ``(N, 4)``: thrust [N] and body torques [N m]."""
        g = self.gains
        err = ref.pos - state.pos  # (N, 3) [m]
        self.integral += err * self.dt
        self.last_err = err
        acc = ref.acc + g.kp * err + g.ki * self.integral + g.kd * (ref.vel - state.vel)
        # desired acceleration -> thrust and roll/pitch at the reference heading
        thrust, roll, pitch = acceleration_to_attitude(acc, ref.yaw, self.airframe, self.limit)
        att_err = np.stack([roll, pitch, ref.yaw], axis=1) - quat_to_euler(state.quat)
        att_err[:, 2] = wrap_angle(att_err[:, 2])
        torque = self.airframe.inertia * (g.kp_att * att_err - g.kd_att * state.omega)
        self.asked = np.concatenate([thrust[:, None], torque], axis=1)
        return self.asked

    def applied(self, wrench: np.ndarray) -> None:
        """What the rotors gave: where they saturated, undo this tick's integration."""
        saturated = np.any(np.abs(wrench - self.asked) > 1e-6, axis=1)  # (N,) anti-windup
        self.integral[saturated] -= self.last_err[saturated] * self.dt


# One line makes the name known everywhere: settings class and a builder
# (airframe, settings, control period [s]) -> controller.
mjswarm.CONTROLLERS.register(
    "pid", mjswarm.ControllerType(PIDGains, lambda af, s, dt: PIDController(af, s, dt))
)


def hover_error(controller: str, duration: float) -> float:
    """Fly one drone holding (0, 0, 5) under a 2 N push along +x; final error [m]."""
    mission = mjswarm.mission_from_dict(
        {
            "name": "push_test",
            "timing": {"duration": duration, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 10]},
            "drones": {"start": [[0.0, 0.0, 5.0]]},
            "leader": {"path": "hover"},
            "controller": {"type": controller},
            # a steady side push, from the built-in "constant" force (world frame, N)
            "physics": {"forces": [{"type": "constant", "force": [2.0, 0.0, 0.0]}]},
        }
    )
    sim = mjswarm.Simulation(mjswarm.build_scene(mission))
    sim.run(duration)
    return float(np.linalg.norm(sim.view.pos[0] - [0.0, 0.0, 5.0]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of flight")
    args = parser.parse_args()
    for name in ("baseline", "pid"):
        print(f"{name}: hover error {hover_error(name, args.duration):.4f} m")


if __name__ == "__main__":
    main()
