"""One controller per airframe of a swarm of several, dispatched by index set.

A swarm whose drones fly different airframes (``drones.airframe`` a list or a mapping)
gets one controller per airframe group, each built for its airframe (mass, inertia,
limits) and batched over the group's drones; :class:`FleetController` hands each its
drones' rows of the state and the reference and puts the wrenches back in drone order.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mjswarm.control.base import Controller
from mjswarm.state import AccelerationConstraints, DroneState, Reference

__all__ = ["FleetController", "take_reference", "take_state"]


def take_state(state: DroneState, ix: np.ndarray) -> DroneState:
    """The rows ``ix`` of a :class:`~mjswarm.state.DroneState` (copies)."""
    return DroneState(
        pos=state.pos[ix], quat=state.quat[ix], vel=state.vel[ix], omega=state.omega[ix]
    )


def take_reference(ref: Reference, ix: np.ndarray) -> Reference:
    """The rows ``ix`` of a :class:`~mjswarm.state.Reference`, its constraints' too."""
    c = ref.constraints
    constraints = (
        None
        if c is None
        else AccelerationConstraints(normals=c.normals[ix], bounds=c.bounds[ix], limit=c.limit[ix])
    )
    return Reference(
        pos=ref.pos[ix],
        vel=ref.vel[ix],
        acc=ref.acc[ix],
        yaw=ref.yaw[ix],
        yaw_rate=ref.yaw_rate[ix],
        constraints=constraints,
    )


class FleetController:
    """Controllers of drone groups as one :class:`~mjswarm.control.base.Controller`.

    Args:
        parts: ``(controller, indices (K,))`` per group; the index sets partition the
            ``n`` drones.
        n: number of drones.
    """

    def __init__(self, parts: Sequence[tuple[Controller, np.ndarray]], n: int) -> None:
        self.parts = tuple((c, np.array(ix, dtype=np.intp)) for c, ix in parts)
        self.n = int(n)

    def reset(self, state: DroneState) -> None:
        for controller, ix in self.parts:
            controller.reset(take_state(state, ix))

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        out = np.empty((self.n, 4))
        for controller, ix in self.parts:
            out[ix] = controller.compute(take_state(state, ix), take_reference(ref, ix))
        return out

    def applied(self, wrench: np.ndarray) -> None:
        for controller, ix in self.parts:
            controller.applied(wrench[ix])
