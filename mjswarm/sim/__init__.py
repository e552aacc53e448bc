"""The loop: a scene stepped under the control pipeline, observed by hooks."""

from mjswarm.sim.hooks import Hook, SimView, Tick
from mjswarm.sim.simulation import DivergedError, Simulation, Stopwatch

__all__ = ["DivergedError", "Hook", "SimView", "Simulation", "Stopwatch", "Tick"]
