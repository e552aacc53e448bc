"""The safety filter: control barrier functions on the exact distances around every drone.

For every pair of a drone and something near it (an obstacle's surface, the floor,
another drone), with ``d`` the exact surface distance from the geometry query
(:class:`mjswarm.world.geometry.Proximity`), ``n`` the unit direction from the
drone towards the other surface and ``d' = n . (v_other - v_drone)`` the rate at
which the gap changes, the barrier is the safety barrier certificate of Wang,
Ames and Egerstedt (IEEE T-RO 33(3), 2017, eq. 12) for double integrators with
bounded acceleration,

    h = sqrt(2 A (d_p - D)) + d',        d_p = d + tau d',

where ``D`` is the margin, ``A`` the relative braking acceleration the pair can
count on (``max_acc`` against an obstacle, twice that between two drones that
both brake) and ``tau`` (``lead``) a look-ahead that stands for the lag between
a commanded and a realised acceleration (``tau = 0`` is the paper's barrier).
``h >= 0`` says that braking at ``A`` from ``tau`` seconds ahead stops the
approach before the gap closes to ``D``. Asking ``h' >= -gain h`` at every
instant keeps ``h >= 0`` (hence ``d >= D``) for all time; with ``dd'' = n .
(a_other - a_drone)`` (the curvature term that the exact second derivative adds
is never negative for convex shapes, so leaving it out is on the safe side) it
is linear in the drone's acceleration:

    n . (a_other - a_drone) (|r| + tau A) >= -gain h |r| - A d',   r = sqrt(2 A (d_p - D)),

(``r`` taken with the sign of ``d_p - D``, so the same row pushes a drone that is
already too close back out). Obstacles' accelerations are taken as zero, and, with
``any_heading`` (the default), a moving obstacle's part of ``d'`` as ``-|v_other|``: the
rate it would have turned straight at the drone at its present speed. That rate is
continuous through a reflection or a turn (the speed is kept, the direction jumps), so
a sphere that bounces off its box towards a drone cannot jump the barrier below zero.
Between two drones the bound is split, each taking half (Wang et al.'s
decentralised form): each drone needs only the distances and velocities of what
is within ``sensing_range`` of it. The rows are the
:class:`mjswarm.state.AccelerationConstraints` the controller meets after its
position loop (:func:`mjswarm.control.filter.apply_constraints`). The
guarantee's assumptions are in ``docs/safety.md``.

The rows are computed by :mod:`mjswarm.kernels.safety` (compiled); no MuJoCo import.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.kernels import safety as kernels
from mjswarm.settings import check_boolean, check_number
from mjswarm.state import AccelerationConstraints, DroneState, Reference, WorldState

__all__ = ["SAFE_BY_DEFAULT", "SafetyFilter", "SafetySettings", "barrier_rows"]

#: planners under which the filter is on unless the mission says otherwise
SAFE_BY_DEFAULT = ("guided",)


@dataclass(frozen=True)
class SafetySettings:
    """The safety filter's settings (a mission's ``safety:`` section).

    Attributes:
        enabled: filter on (true), off (false), or None: on for the planners in
            :data:`SAFE_BY_DEFAULT` (``guided``), off for the others (``paper``, ``none``).
        margin: clearance kept between a drone's collision geometry and every obstacle
            surface and the floor [m] (>= 0).
        drone_margin: clearance kept between two drones' collision geometries [m] (>= 0).
        max_acc: braking acceleration each drone is assumed to have available [m/s^2]
            (> 0); a filtered command is kept within the larger of this and the
            nominal command's size.
        gain: the barrier's rate ``h' >= -gain h`` [1/s] (> 0; larger: the filter acts
            later and harder).
        sensing_range: each drone sees the surfaces and drones within this distance of
            its collision geometry [m] (> 0); it must exceed the stopping distance at
            the largest closing speed (``docs/safety.md``).
        lead: look-ahead ``tau`` [s] (>= 0) for the lag between the commanded and the
            realised acceleration: the barrier is taken at the gap ``tau`` seconds ahead.
        any_heading: a moving obstacle may turn any way at its present speed (true: its
            rows take the closing speed it would have heading straight at the drone, so
            a reflection or a turn cannot break the guarantee); false: it keeps its
            velocity (the barrier of Wang et al. as written).
    """

    enabled: bool | None = None
    margin: float = 0.3
    drone_margin: float = 0.3
    max_acc: float = 3.0
    gain: float = 2.0
    sensing_range: float = 5.0
    lead: float = 0.3
    any_heading: bool = True

    def __post_init__(self) -> None:
        if self.enabled is not None:
            object.__setattr__(self, "enabled", check_boolean(self.enabled, "enabled"))
        object.__setattr__(self, "any_heading", check_boolean(self.any_heading, "any_heading"))
        for name, positive in (
            ("margin", False),
            ("drone_margin", False),
            ("max_acc", True),
            ("gain", True),
            ("sensing_range", True),
            ("lead", False),
        ):
            value = check_number(getattr(self, name), name, minimum=0.0, positive=positive)
            object.__setattr__(self, name, value)
        if self.sensing_range <= max(self.margin, self.drone_margin):
            raise ConfigError(
                f"sensing_range: {self.sensing_range:g} m must exceed the margins "
                f"({self.margin:g} m, {self.drone_margin:g} m)"
            )

    def active(self, planner: str) -> bool:
        """Whether the filter runs under ``planner`` (``enabled``, or the planner's default)."""
        return bool(self.enabled) if self.enabled is not None else planner in SAFE_BY_DEFAULT


def barrier_rows(
    dist: np.ndarray,
    rate: np.ndarray,
    *,
    margin: np.ndarray | float,
    braking: np.ndarray | float,
    gain: float,
    lead: float,
) -> np.ndarray:
    """The bound ``beta`` of each pair's barrier row ``n . (a_other - a_drone) >= beta``.

    Args:
        dist: ``(P,)`` surface distances ``d`` [m].
        rate: ``(P,)`` their rates ``d'`` [m/s] (negative: closing).
        margin: ``D`` [m], scalar or ``(P,)``.
        braking: ``A``, the relative braking acceleration [m/s^2], scalar or ``(P,)``.
        gain: ``gain`` [1/s].
        lead: ``tau`` [s].

    Returns:
        ``(P,)`` ``beta`` [m/s^2], at most ``A`` (more cannot be had: a state that
        asks more is past saving at the assumed braking, and full braking is the best
        it can do).
    """
    dist = np.ascontiguousarray(dist, dtype=np.float64)
    shape = dist.shape
    dist = dist.reshape(-1)
    rate = np.broadcast_to(np.asarray(rate, dtype=np.float64), shape).reshape(-1)
    margin_ = np.broadcast_to(np.asarray(margin, dtype=np.float64), shape).reshape(-1)
    braking_ = np.broadcast_to(np.asarray(braking, dtype=np.float64), shape).reshape(-1)
    out: np.ndarray = kernels.barrier_rows(
        dist, np.ascontiguousarray(rate), np.ascontiguousarray(margin_),
        np.ascontiguousarray(braking_), float(gain), float(lead),
    )  # fmt: skip
    return out.reshape(shape)


class SafetyFilter:
    """Per-drone barrier constraints on the commanded accelerations, each tick.

    Between two drones the gap is the lesser of their collision geometries' exact
    distance and their centres' distance less both ``radius``: the keep-out of each drone
    is the sphere of its collision radius as well as its own shape, so that two drones
    are kept ``2 r + drone_margin`` apart centre to centre, as the mission's verdict
    counts them (a flat rotor disk stacked 0.4 m under another is clear of it, and in
    its downwash).

    Args:
        settings: margins, braking, gain, sensing range.
        n: number of drones.
        radius: each drone's collision radius [m], scalar or ``(N,)``; None: the drones'
            exact distances alone.
    """

    def __init__(
        self, settings: SafetySettings, n: int, radius: np.ndarray | float | None = None
    ) -> None:
        self.settings = settings
        self.n = int(n)
        self._limit = np.full(self.n, settings.max_acc)
        self._limit.setflags(write=False)
        self._radius = (
            None if radius is None else np.broadcast_to(np.asarray(radius, float), (self.n,))
        )
        self._radius_array = np.ascontiguousarray(
            np.zeros(self.n) if self._radius is None else self._radius, dtype=np.float64
        )
        self._settings = np.array(
            [settings.margin, settings.drone_margin, settings.max_acc, settings.gain,
             settings.sensing_range, settings.lead],
            dtype=np.float64,
        )  # fmt: skip

    def constraints(self, state: DroneState, world: WorldState) -> AccelerationConstraints:
        """The constraints of this instant, ``K`` rows per drone (padded with unused rows).

        Raises:
            ConfigError: the world carries no exact distances (``world.proximity``).
        """
        prox: Any = world.proximity
        if prox is None:
            raise ConfigError("the safety filter needs the world's exact distances (proximity)")
        surf, pairs = prox.surfaces, prox.drones
        normals, bounds = kernels.rows(
            self.n, _rows(state.vel), _rows(state.pos), self._radius_array,
            surf.dist, surf.drone, surf.other, _rows(surf.direction),
            _rows(world.obstacle_vel), pairs.dist, pairs.drone, pairs.other,
            _rows(pairs.direction), self._settings, self.settings.any_heading,
            self._radius is not None,
        )  # fmt: skip
        return AccelerationConstraints(normals, bounds, self._limit)

    def apply(self, ref: Reference, state: DroneState, world: WorldState) -> Reference:
        """``ref`` with this instant's constraints added (to any it already has)."""
        cons = self.constraints(state, world)
        if ref.constraints is not None:
            old = ref.constraints
            cons = AccelerationConstraints(
                normals=np.concatenate([old.normals, cons.normals], axis=1),
                bounds=np.concatenate([old.bounds, cons.bounds], axis=1),
                limit=np.minimum(old.limit, cons.limit),
            )
        return dataclasses.replace(ref, constraints=cons)


def _rows(x: Any) -> np.ndarray:
    """``x`` as C-contiguous float64 rows of three ``(K, 3)``."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1, 3))
