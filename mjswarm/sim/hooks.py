"""What observers of a run see: the hook protocol, the tick record and a read-only view.

Hooks (recorder, video, progress, a user's logger) are called by
:meth:`mjswarm.sim.Simulation.run` with a :class:`SimView`, never with the
simulation itself: they read, they never write.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mjswarm.state import DroneState, Reference, WorldState, readonly_view

if TYPE_CHECKING:
    import mujoco

    from mjswarm.network.log import NetworkRecord
    from mjswarm.scene.flown import Flown
    from mjswarm.scene.mission import Mission
    from mjswarm.sim.simulation import Simulation
    from mjswarm.vehicle.airframe import Airframe
    from mjswarm.world.geometry import Proximity

__all__ = ["Hook", "HookBase", "SimView", "Tick"]


@dataclass(frozen=True)
class Tick:
    """The data of one control tick.

    Attributes:
        state: drone state at the start of the tick (what the planner and controller saw:
            with ``physics.sensors`` on, the estimate).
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


class SimView:
    """A read-only window on a :class:`~mjswarm.sim.Simulation`, for hooks.

    Arrays are read-only views of the live simulation (copy what must be kept
    past the call). ``model`` and ``data`` are copies (for rendering and MuJoCo
    queries): the model copied once, the data copied from the simulation's at
    most once per instant, when asked for. Nothing a hook does through the view
    can change the run.
    """

    __slots__ = (
        "_data",
        "_data_key",
        "_model",
        "_omega",
        "_pos",
        "_quat",
        "_sim",
        "_vel",
        "world_state",
    )

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim
        #: ``world_state()``: obstacles and target now, and the exact distances (read-only
        #: arrays; the simulation's own method, so that a hook's call is one call)
        self.world_state: Callable[[], WorldState] = sim.world_state
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None
        self._data_key = -1
        qpos, qvel = sim._qpos, sim._qvel
        self._pos = readonly_view(qpos[:, 0:3])
        self._quat = readonly_view(qpos[:, 3:7])
        self._vel = readonly_view(qvel[:, 0:3])
        self._omega = readonly_view(qvel[:, 3:6])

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

    def unrecorded(self) -> dict[str, str]:
        """What flies the run that its mission does not say
        (:meth:`~mjswarm.sim.Simulation.unrecorded`)."""
        return self._sim.unrecorded()

    def as_flown(
        self, xml: str, *, from_xml: bool, made: tuple[mujoco.MjModel, Mission] | None = None
    ) -> Flown:
        """The MJCF that flies the run again (:meth:`~mjswarm.sim.Simulation.as_flown`)."""
        return self._sim.as_flown(xml, from_xml=from_xml, made=made)

    @property
    def mission(self) -> Mission:
        """The mission being flown."""
        return self._sim.mission

    @property
    def model(self) -> mujoco.MjModel:
        """A copy of the compiled scene (made on first use)."""
        if self._model is None:
            self._model = copy.deepcopy(self._sim.model)
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """A copy of MuJoCo's data as it is now (copied at most once per instant)."""
        import mujoco

        key = self._sim.version
        if self._data is None:
            self._data = mujoco.MjData(self.model)
        if self._data_key != key:
            mujoco.mj_copyData(self._data, self._sim.model, self._sim.data)
            self._data_key = key
        return self._data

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
        return readonly_view(self._sim.rotor_speed)

    @property
    def rotor_speed_actual(self) -> np.ndarray | None:
        """``(N, 4)`` the rotors' actual speeds now [rad/s] (read-only; None without
        rotor dynamics, where they are :attr:`rotor_speed`)."""
        actual = self._sim.rotor_speed_actual
        return None if actual is None else readonly_view(actual)

    def drone_state(self) -> DroneState:
        """A copy of the drones' state now."""
        return self._sim.drone_state()

    def estimate(self) -> DroneState | None:
        """A copy of the estimate the controllers fly on now (``physics.sensors``), or None."""
        return self._sim.estimate()

    # ------------------------------------------------------------ the world
    @property
    def obstacle_radius(self) -> np.ndarray:
        """``(M,)`` bounding-sphere radii of the obstacles [m] (read-only)."""
        return readonly_view(self._sim.obstacle_radius)

    @property
    def last(self) -> Tick | None:
        """The last control tick, or None before the first."""
        return self._sim.last

    @property
    def proximity(self) -> Proximity:
        """The exact distances around every drone now (a ``world.geometry.Proximity``)."""
        return self._sim.world_state().proximity

    def network_record(self) -> NetworkRecord | None:
        """What happened on the planner's network so far (a copy), or None where the
        planner runs none (see :mod:`mjswarm.network.log`)."""
        network = getattr(self._sim.planner, "network", None)
        return None if network is None else network.record()

    def slot_assignments(self) -> list[tuple[float, list[int]]] | None:
        """When the followers took each other's formation slots: ``(time [s], whose slot
        each drone flies to from then)`` at every change (a copy; an empty list: each
        flies to its own throughout), or None where the planner does not reassign them."""
        log = getattr(self._sim.planner, "slot_log", None)
        return None if log is None else [(float(t), [int(i) for i in s]) for t, s in log]

    # -------------------------------------------------------------- crashes
    @property
    def crashed(self) -> np.ndarray:
        """``(N,)`` bool: the drone has crashed (latched; see :mod:`mjswarm.vehicle.crash`)."""
        return self._sim.crash.readonly.crashed

    @property
    def crash_time(self) -> np.ndarray:
        """``(N,)`` when each drone first crashed [s] (NaN while it has not)."""
        return self._sim.crash.readonly.crash_time

    @property
    def crash_reason(self) -> np.ndarray:
        """``(N,)`` why: ``obstacle``, ``drone``, ``floor``, ``tilt``, ``spin`` (``""``: none)."""
        return self._sim.crash.readonly.crash_reason

    @property
    def touch_obstacle(self) -> np.ndarray:
        """``(N,)`` bool: the drone touched an obstacle during the last tick (any substep)."""
        return self._sim.crash.readonly.touch_obstacle

    @property
    def touch_drone(self) -> np.ndarray:
        """``(N,)`` bool: the drone touched another drone during the last tick."""
        return self._sim.crash.readonly.touch_drone

    @property
    def touch_floor(self) -> np.ndarray:
        """``(N,)`` bool: the drone touched the floor during the last tick."""
        return self._sim.crash.readonly.touch_floor


class HookBase:
    """A hook that does nothing: subclass it and override only what you need."""

    def start(self, sim: SimView) -> None:
        """Called once after reset, before the first tick (the initial state)."""

    def after_tick(self, sim: SimView) -> None:
        """Called after every control tick."""

    def close(self, sim: SimView, ok: bool) -> None:
        """Called once at the end; ``ok`` is False when the run raised or was stopped."""


class Hook(Protocol):
    """Observer of a run; reads the simulation through a :class:`SimView`, never writes it."""

    def start(self, sim: SimView) -> None:
        """Called once after reset, before the first tick (the initial state)."""

    def after_tick(self, sim: SimView) -> None:
        """Called after every control tick."""

    def close(self, sim: SimView, ok: bool) -> None:
        """Called once at the end; ``ok`` is False when the run raised or was stopped."""
