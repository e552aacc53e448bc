"""The planner role: state and world in, every drone's reference out."""

from __future__ import annotations

from typing import Protocol

from mjswarm.state import DroneState, Reference, WorldState

__all__ = ["Planner"]


class Planner(Protocol):
    """Turns the drones' state and the world into every drone's reference.

    No MuJoCo here: a planner sees arrays (drone axis first, SI units) only.
    """

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Start over from ``state``."""

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References ``(N, ...)`` for this tick."""
        ...
