"""The planner role: state and world in, every drone's reference out."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from mjswarm.state import DroneState, Reference, WorldState

__all__ = ["MissionInputs", "Planner"]


class _Drones(Protocol):
    @property
    def leader(self) -> int: ...
    @property
    def start(self) -> np.ndarray: ...
    @property
    def start_yaw(self) -> np.ndarray: ...


class _Leader(Protocol):
    @property
    def path(self) -> str: ...
    @property
    def speed(self) -> float: ...
    @property
    def settings(self) -> Any: ...
    @property
    def yaw(self) -> str: ...


class _Formation(Protocol):
    @property
    def offsets(self) -> np.ndarray: ...
    @property
    def gains(self) -> Any: ...
    @property
    def expected_final(self) -> np.ndarray | None: ...


class _Arena(Protocol):
    @property
    def lower(self) -> np.ndarray: ...
    @property
    def upper(self) -> np.ndarray: ...


class MissionInputs(Protocol):
    """What a planner factory reads of a mission (a :class:`mjswarm.scene.mission.Mission`).

    Structural, so that planning never imports the mission format: the fleet's starts and
    leader, the leader's path and speed, the formation's slots and gains, the field, the
    arena, the obstacles (shape, orientation, motion) and the planners' own settings.
    """

    @property
    def arena(self) -> _Arena: ...

    @property
    def obstacles(self) -> Sequence[Any]: ...

    @property
    def planner_settings(self) -> Mapping[str, Any]: ...

    @property
    def drones(self) -> _Drones: ...

    @property
    def leader(self) -> _Leader: ...

    @property
    def formation(self) -> _Formation: ...

    @property
    def apf_settings(self) -> Any: ...


class Planner(Protocol):
    """Turns the drones' state and the world into every drone's reference.

    No MuJoCo here: a planner sees arrays (drone axis first, SI units) only.
    """

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Start over from ``state``."""

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References ``(N, ...)`` for this tick."""
        ...
