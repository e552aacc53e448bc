"""The values that flow through one control tick.

Every array has the drone axis first and SI units in the world frame (z up)
unless its name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class DroneState:
    """Rigid-body state of N drones, read once per control tick.

    Attributes:
        pos: ``(N, 3)`` body-origin positions [m], world frame.
        quat: ``(N, 4)`` wxyz orientations ``world_R_body``.
        vel: ``(N, 3)`` linear velocities [m/s], world frame.
        omega: ``(N, 3)`` angular velocities [rad/s], BODY frame.
    """

    pos: np.ndarray
    quat: np.ndarray
    vel: np.ndarray
    omega: np.ndarray

    @property
    def n(self) -> int:
        """Number of drones."""
        return int(self.pos.shape[0])


@dataclass(frozen=True)
class AccelerationConstraints:
    """Linear constraints ``normals[i, k] . a_i >= bounds[i, k]`` on commanded accelerations.

    What the safety filter (:mod:`mjswarm.planning.safety`) asks of each drone's
    commanded world acceleration ``a_i`` [m/s^2] (gravity excluded); a controller meets
    them with :func:`mjswarm.control.filter.apply_constraints`.

    Attributes:
        normals: ``(N, K, 3)`` constraint normals (unit length; zero in unused rows).
        bounds: ``(N, K)`` bounds [m/s^2]; ``-inf`` in unused rows (padding).
        limit: ``(N,)`` the size a filtered command is kept within [m/s^2] (the command
            is never made larger than the larger of this and its nominal size).
    """

    normals: np.ndarray
    bounds: np.ndarray
    limit: np.ndarray


@dataclass(frozen=True)
class Reference:
    """What each drone is asked to track, from the planner.

    The MPC extends it over its horizon as ``pos + vel t + acc t^2 / 2``.

    Attributes:
        pos: ``(N, 3)`` reference positions [m].
        vel: ``(N, 3)`` reference velocities [m/s].
        acc: ``(N, 3)`` feed-forward accelerations [m/s^2].
        yaw: ``(N,)`` reference headings [rad].
        yaw_rate: ``(N,)`` reference heading rates [rad/s].
        constraints: linear constraints on each drone's commanded acceleration from the
            safety filter (:class:`AccelerationConstraints`), which the controller meets
            after its position loop; None: none.
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    constraints: AccelerationConstraints | None = None

    @classmethod
    def hold(cls, pos: np.ndarray, yaw: np.ndarray) -> Reference:
        """A reference that holds ``pos`` ``(N, 3)`` and ``yaw`` ``(N,)`` still."""
        pos = np.array(pos, dtype=np.float64)
        n = pos.shape[0]
        return cls(
            pos=pos,
            vel=np.zeros((n, 3)),
            acc=np.zeros((n, 3)),
            yaw=np.array(yaw, dtype=np.float64).reshape(n),
            yaw_rate=np.zeros(n),
        )


@dataclass(frozen=True)
class WorldState:
    """What the planner may know of the world at one instant.

    Attributes:
        time: simulation time [s].
        obstacle_pos: ``(M, 3)`` obstacle centres [m].
        obstacle_vel: ``(M, 3)`` obstacle velocities [m/s] (from the motion scripts).
        obstacle_radius: ``(M,)`` bounding-sphere radii [m].
        target_pos: ``(3,)`` target position [m] (NaN when the mission has none).
        target_vel: ``(3,)`` target velocity [m/s].
        proximity: the exact surface distances around every drone at this instant
            (a :class:`mjswarm.world.geometry.Proximity`), or None when nothing measured
            them. Bounding radii are for drawing and broad checks; distances come from here.
        obstacle_inset: ``(M,)`` radius of the sphere that fits each obstacle's surface
            from inside where it is most curved [m] (the improved field's ellipsoid is
            taken about it; a sphere's own radius).
        sight: the obstacles' line of sight at this instant (a
            :class:`mjswarm.network.sight.LineOfSight`, its poses this instant's; it is
            the world's one object, updated in place at each instant), or None where the
            mission's network does not ask for it (``network.line_of_sight``).
    """

    time: float
    obstacle_pos: np.ndarray
    obstacle_vel: np.ndarray
    obstacle_radius: np.ndarray
    target_pos: np.ndarray
    target_vel: np.ndarray
    proximity: Any = None
    obstacle_inset: np.ndarray | None = None
    sight: Any = None


def readonly_view(arr: np.ndarray) -> np.ndarray:
    """A view of ``arr`` that cannot be written through (``arr`` itself stays writable)."""
    view = arr.view()
    view.setflags(write=False)
    return view
