"""A physical effect of your own: a steady wind, as a force acting at every physics substep.

A force is any object with ``reset(context)`` and ``__call__(state) -> (force, torque)``
(:class:`mjswarm.Force`): for the drones' state at one substep it returns the world-frame
force ``(N, 3)`` [N] and body-frame torque ``(N, 3)`` [N m] on every drone, batched over
drones. This wind is linear drag on the velocity relative to the air,
``F = c (v_wind - v)``.

Pass it to ``mjswarm.Simulation(scene, forces=[...])``, or register it in
:data:`mjswarm.FORCES` (done below) and name it in a mission::

    physics:
      forces: [{type: steady_wind, velocity: [5, 0, 0], drag: 0.4}]

    python examples/wind_force.py --duration 10

Prints how far the drones drift downwind, without and with the wind.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

import mjswarm


@mjswarm.FORCES.register("steady_wind")
@dataclass(frozen=True, kw_only=True)
class SteadyWind:
    """Linear drag towards the wind's velocity (the mission entry's keys are the fields)."""

    velocity: tuple[float, float, float] = (5.0, 0.0, 0.0)  # wind, world frame [m/s]
    drag: float = 0.4  # linear drag coefficient [N s/m]

    def reset(self, context: mjswarm.ForceContext) -> None:
        """Called when a run (re)starts (``context.n`` drones, ``context.dt_physics`` [s],
        ``context.seed`` for gusts); a steady wind has nothing to forget."""

    def __call__(self, state: mjswarm.SubstepState) -> tuple[np.ndarray, np.ndarray]:
        """World force ``(N, 3)`` [N] from the velocities ``state.vel`` ``(N, 3)`` [m/s]."""
        relative = np.asarray(self.velocity) - state.vel  # the air's velocity seen by each drone
        return self.drag * relative, np.zeros_like(relative)  # no torque


MISSION = {
    "name": "windy_hover",
    "timing": {"duration": 10.0, "dt_physics": 0.002, "control_hz": 100},
    "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
    "drones": {"start": [[0, 0, 5], [0, 3, 5], [0, -3, 5]]},
    "formation": {"offsets": [[0, 0, 0], [0, 3, 0], [0, -3, 0]]},
    "leader": {"path": "hover"},
    "controller": {"type": "baseline"},
}


def drift(duration: float, forces: list[dict[str, object]]) -> float:
    """Mean x displacement of the drones [m] after ``duration`` s with ``physics.forces``."""
    mission = mjswarm.mission_from_dict({**MISSION, "physics": {"forces": forces}})
    scene = mjswarm.build_scene(mission)
    sim = mjswarm.Simulation(scene)
    start = sim.view.pos.copy()
    sim.run(duration)
    return float(np.mean(sim.view.pos[:, 0] - start[:, 0]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of flight")
    parser.add_argument("--wind", type=float, default=5.0, help="wind speed along +x [m/s]")
    args = parser.parse_args()
    wind = {"type": "steady_wind", "velocity": [args.wind, 0.0, 0.0], "drag": 0.4}
    print(f"calm: drift {drift(args.duration, []):+.4f} m")
    print(f"wind: drift {drift(args.duration, [wind]):+.4f} m")


if __name__ == "__main__":
    main()
