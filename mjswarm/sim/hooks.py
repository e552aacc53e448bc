"""What observers of a run see: the hook protocol, the tick record and a read-only view.

Hooks (recorder, video, progress, a user's logger) are called by
:meth:`mjswarm.sim.Simulation.run` with a :class:`SimView`, never with the
simulation itself: they read, they never write.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mjswarm.state import DroneState, Reference, WorldState

if TYPE_CHECKING:
    import mujoco

    from mjswarm.scene.mission import Mission
    from mjswarm.sim.simulation import Simulation
    from mjswarm.vehicle.airframe import Airframe

__all__ = ["Hook", "SimView", "Tick"]


@dataclass(frozen=True)
class Tick:
    """The data of one control tick.

    Attributes:
        state: drone state at the start of the tick (what the planner and controller saw).
        world: world state used by the planner.
        reference: planner output.
        wrench: ``(N, 4)`` applied ``[U1, U2, U3, U4]`` after rotor limits.
        rotor_speed: ``(N, 4)`` rotor speeds held over the tick [rad/s].
    """

    state: DroneState
    world: WorldState
    reference: Reference
    wrench: np.ndarray
    rotor_speed: np.ndarray


def _readonly(arr: np.ndarray) -> np.ndarray:
    view = arr.view()
    view.setflags(write=False)
    return view


class SimView:
    """A read-only window on a :class:`~mjswarm.sim.Simulation`, for hooks.

    Arrays are read-only views of the live simulation (copy what must be kept
    past the call). ``model`` and ``data`` are MuJoCo's own objects, given for
    rendering and contact queries; a hook must not write them (it would change
    the run, and runs are deterministic).
    """

    __slots__ = ("_omega", "_pos", "_quat", "_sim", "_vel")

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim
        qpos, qvel = sim._qpos, sim._qvel
        self._pos = _readonly(qpos[:, 0:3])
        self._quat = _readonly(qpos[:, 3:7])
        self._vel = _readonly(qvel[:, 0:3])
        self._omega = _readonly(qvel[:, 3:6])

    # -------------------------------------------------------------- the run
    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self._sim.data.time)

    @property
    def tick_count(self) -> int:
        """Control ticks since the last reset."""
        return self._sim.tick_count

    @property
    def dt_control(self) -> float:
        """Control period [s]."""
        return self._sim.dt_control

    @property
    def dt_physics(self) -> float:
        """Physics step [s]."""
        return float(self._sim.model.opt.timestep)

    @property
    def seed(self) -> int:
        """The run's seed."""
        return self._sim.seed

    @property
    def mission(self) -> Mission:
        """The mission being flown."""
        return self._sim.mission

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled scene (do not modify)."""
        return self._sim.model

    @property
    def data(self) -> mujoco.MjData:
        """MuJoCo's live data (do not modify)."""
        return self._sim.data

    # ------------------------------------------------------------ the fleet
    @property
    def n(self) -> int:
        """Number of drones."""
        return self._sim.n

    @property
    def drone_names(self) -> tuple[str, ...]:
        """MJCF prefixes of the drones, in order."""
        return self._sim.names

    @property
    def leader(self) -> int:
        """Index of the leader."""
        return self._sim.mission.drones.leader

    @property
    def airframe(self) -> Airframe:
        """The drones' airframe."""
        return self._sim.airframe

    @property
    def pos(self) -> np.ndarray:
        """``(N, 3)`` positions [m], world frame (read-only view)."""
        return self._pos

    @property
    def quat(self) -> np.ndarray:
        """``(N, 4)`` orientations, wxyz (read-only view)."""
        return self._quat

    @property
    def vel(self) -> np.ndarray:
        """``(N, 3)`` linear velocities [m/s], world frame (read-only view)."""
        return self._vel

    @property
    def omega(self) -> np.ndarray:
        """``(N, 3)`` angular velocities [rad/s], body frame (read-only view)."""
        return self._omega

    @property
    def rotor_speed(self) -> np.ndarray:
        """``(N, 4)`` rotor speeds held over the last tick [rad/s] (read-only)."""
        return _readonly(self._sim.rotor_speed)

    def drone_state(self) -> DroneState:
        """A copy of the drones' state now."""
        return self._sim.drone_state()

    # ------------------------------------------------------------ the world
    @property
    def obstacle_radius(self) -> np.ndarray:
        """``(M,)`` bounding-sphere radii of the obstacles [m] (read-only)."""
        return _readonly(self._sim.obstacle_radius)

    def world_state(self) -> WorldState:
        """Obstacles and target now (read-only arrays)."""
        return self._sim.world_state()

    @property
    def last(self) -> Tick | None:
        """The last control tick, or None before the first."""
        return self._sim.last


class Hook(Protocol):
    """Observer of a run; reads the simulation through a :class:`SimView`, never writes it."""

    def start(self, sim: SimView) -> None:
        """Called once after reset, before the first tick (the initial state)."""

    def after_tick(self, sim: SimView) -> None:
        """Called after every control tick."""

    def close(self, sim: SimView, ok: bool) -> None:
        """Called once at the end; ``ok`` is False when the run raised or was stopped."""
