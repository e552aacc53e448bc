"""Crashes as events: touches, tip-overs and spin-outs, caught when they happen.

A drone is marked crashed at the first instant it

- touches an obstacle, another drone or the floor (a MuJoCo contact, checked at
  every physics substep, so a touch shorter than a control tick is not missed);
- tilts past ``max_tilt_deg`` (its body z axis more than that from world up);
- spins faster than ``max_rate`` (the norm of its body angular velocity).

The mark is latched with its time and reason. What happens next is the
mission's choice (``crash.on_crash``): ``continue`` flies on (the drone keeps
its controller), ``drop`` stops its rotors for the rest of the run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.settings import check_number
from mjswarm.state import readonly_view

__all__ = ["REASONS", "CrashMonitor", "CrashSettings", "CrashViews"]

#: Crash reasons, in the order they are checked within one tick.
REASONS = ("obstacle", "drone", "floor", "tilt", "spin")

ON_CRASH = ("continue", "drop")


@dataclass(frozen=True, kw_only=True)
class CrashSettings:
    """When a drone counts as crashed, and what happens then (a mission's ``crash:``).

    Attributes:
        max_tilt_deg: tilt of the body z axis from world up beyond which the drone
            has tipped over [deg], in (0, 180].
        max_rate: body angular speed beyond which it is spinning out [rad/s] (> 0).
        on_crash: ``continue`` (fly on) or ``drop`` (rotors off for the rest of the run).
    """

    max_tilt_deg: float = 90.0
    max_rate: float = 10.0
    on_crash: str = "continue"

    def __post_init__(self) -> None:
        tilt = check_number(self.max_tilt_deg, "max_tilt_deg", positive=True, maximum=180.0)
        rate = check_number(self.max_rate, "max_rate", positive=True)
        object.__setattr__(self, "max_tilt_deg", tilt)
        object.__setattr__(self, "max_rate", rate)
        if self.on_crash not in ON_CRASH:
            raise ConfigError(
                f"on_crash: unknown value {self.on_crash!r}; valid: {', '.join(ON_CRASH)}"
            )


class CrashMonitor:
    """Watches the contacts at every substep and the attitude at every tick.

    Args:
        ngeom: number of geoms of the model.
        drone_geoms: ``(N,)`` the collision geom of each drone.
        obstacle_geoms: every obstacle's geoms.
        floor_geom: the floor's geom, or -1.
        settings: thresholds and the reaction.

    Attributes (after each tick, ``(N,)``):
        touch_obstacle, touch_drone, touch_floor: the drone touched one during the tick.
        crashed: latched crash mark.
        crash_time: when it was first marked [s] (NaN while not crashed).
        crash_reason: why, one of :data:`REASONS` (``""`` while not crashed).
        touched: whether any drone touched something during the tick (a bool).
    """

    def __init__(
        self,
        ngeom: int,
        *,
        drone_geoms: Sequence[int],
        obstacle_geoms: Sequence[Sequence[int]],
        floor_geom: int,
        settings: CrashSettings,
    ) -> None:
        self.settings = settings
        self.n = n = len(drone_geoms)
        self._drone_of = np.full(ngeom, -1, dtype=np.intp)
        self._drone_of[np.asarray(drone_geoms, dtype=np.intp)] = np.arange(n)
        # 0: something else, 1: obstacle, 2: floor (drones are found through _drone_of)
        self._kind = np.zeros(ngeom, dtype=np.int8)
        for geoms in obstacle_geoms:
            self._kind[np.asarray(geoms, dtype=np.intp)] = 1
        if floor_geom >= 0:
            self._kind[floor_geom] = 2
        #: below this world z of its body z axis a drone has tipped over
        self.cos_tilt = float(np.cos(np.deg2rad(settings.max_tilt_deg)))
        limit = settings.max_rate**2
        #: a squared body rate above this one is near the spin-out limit: decided exactly
        self.near_rate2 = limit * (1.0 - 1e-9)
        self.reset()

    def reset(self) -> None:
        """No crash, no touch.

        The arrays are cleared in place: whoever holds them (the hooks' read-only views in
        :attr:`readonly`, an environment's controller) sees the new run's marks.
        """
        n = self.n
        if not hasattr(self, "crashed"):
            self.touch_obstacle = np.zeros(n, dtype=bool)
            self.touch_drone = np.zeros(n, dtype=bool)
            self.touch_floor = np.zeros(n, dtype=bool)
            self.crashed = np.zeros(n, dtype=bool)
            self.crash_time = np.full(n, np.nan)
            self.crash_reason = np.full(n, "", dtype="<U8")
            #: read-only views of the marks (what :class:`~mjswarm.sim.hooks.SimView` hands out)
            self.readonly = CrashViews(
                touch_obstacle=readonly_view(self.touch_obstacle),
                touch_drone=readonly_view(self.touch_drone),
                touch_floor=readonly_view(self.touch_floor),
                crashed=readonly_view(self.crashed),
                crash_time=readonly_view(self.crash_time),
                crash_reason=readonly_view(self.crash_reason),
            )
        self.touch_obstacle[:] = False
        self.touch_drone[:] = False
        self.touch_floor[:] = False
        self.crashed[:] = False
        self.crash_time[:] = np.nan
        self.crash_reason[:] = ""
        self.touched = False

    def start_tick(self) -> None:
        """Forget the last tick's touches."""
        if self.touched:
            self.touch_obstacle[:] = False
            self.touch_drone[:] = False
            self.touch_floor[:] = False
            self.touched = False

    def contacts(self, geom: np.ndarray) -> None:
        """Record the contacts of one substep: ``geom`` the ``(K, 2)`` geom pairs."""
        a, b = self._drone_of[geom[:, 0]], self._drone_of[geom[:, 1]]
        ka, kb = self._kind[geom[:, 0]], self._kind[geom[:, 1]]
        both = (a >= 0) & (b >= 0)
        self.touch_drone[a[both]] = True
        self.touch_drone[b[both]] = True
        for drone, other in ((a, kb), (b, ka)):
            mine = drone >= 0
            self.touch_obstacle[drone[mine & (other == 1)]] = True
            self.touch_floor[drone[mine & (other == 2)]] = True
        self.touched = True

    def overlaps(self, *, obstacle: np.ndarray, floor: np.ndarray, drone: np.ndarray) -> None:
        """Record drones whose geometry overlaps something at the tick's end.

        Args:
            obstacle, floor: indices of drones overlapping an obstacle, the floor.
            drone: indices of drones overlapping another drone (both of each pair).
        """
        if obstacle.size or floor.size or drone.size:
            self.touch_obstacle[obstacle] = True
            self.touch_floor[floor] = True
            self.touch_drone[drone] = True
            self.touched = True

    def end_tick(self, time: float, z_up: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Mark new crashes at ``time``; returns the indices of the drones that crashed now.

        Args:
            time: simulation time at the end of the tick [s].
            z_up: ``(N,)`` world z component of each drone's body z axis.
            omega: ``(N, 3)`` body angular velocities [rad/s].
        """
        tilted = z_up < self.cos_tilt
        limit = self.settings.max_rate**2
        # the squared rates summed in the operators' order (no call), which may differ from
        # einsum's in the last bits: einsum decides wherever one comes near the limit
        near = (
            omega[:, 0] * omega[:, 0] + omega[:, 1] * omega[:, 1] + omega[:, 2] * omega[:, 2]
        ) > self.near_rate2
        if _any(near):
            spinning = np.einsum("ij,ij->i", omega, omega) > limit
        elif not self.touched and not _any(tilted):
            return _NONE  # the common tick: no touch, no tilt, no spin-out, so no new crash
        else:
            spinning = near
        causes = (self.touch_obstacle, self.touch_drone, self.touch_floor, tilted, spinning)
        new = np.zeros(self.n, dtype=bool)
        for reason, cause in zip(REASONS, causes, strict=True):
            hit = cause & ~self.crashed & ~new
            if hit.any():
                self.crash_reason[hit] = reason
                new |= hit
        if new.any():
            self.crashed |= new
            self.crash_time[new] = time
        return np.flatnonzero(new)


_any = np.logical_or.reduce
_NONE = np.zeros(0, dtype=np.intp)
_NONE.setflags(write=False)


@dataclass(frozen=True)
class CrashViews:
    """Read-only views of a :class:`CrashMonitor`'s ``(N,)`` marks (its attributes' names)."""

    touch_obstacle: np.ndarray
    touch_drone: np.ndarray
    touch_floor: np.ndarray
    crashed: np.ndarray
    crash_time: np.ndarray
    crash_reason: np.ndarray
