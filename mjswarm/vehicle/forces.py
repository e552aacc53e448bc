"""Forces and torques on the drones, evaluated at every physics substep.

This is the room for physical effects beyond the rigid body and its rotors
(drag, ground effect, downwash, wind) and for a user's own code that must act
between physics substeps. A force is any object with

- ``reset(context)``: called when the simulation (re)starts, with the fleet's
  size, airframe, physics step and seed (:class:`ForceContext`);
- ``__call__(state) -> (force, torque)``: for the drones' state at this substep
  (:class:`SubstepState`), the world-frame force ``(N, 3)`` [N] at each drone's
  centre of mass and the body-frame torque ``(N, 3)`` [N m].

The simulator adds every force's output to the rotors' own wrench before each
``mj_step2``, so an effect sees the pose and velocity of the substep it acts
in. Forces are batched over drones: no Python loop over drones.

Named forces are registered in :data:`FORCES` (a mission's ``physics.forces``
list names them); any object with the protocol can also be passed to
:class:`mjswarm.Simulation` directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.state import readonly_view
from mjswarm.vehicle.airframe import Airframe

__all__ = [
    "FORCES",
    "ConstantForce",
    "Force",
    "ForceContext",
    "SubstepState",
]


@dataclass(frozen=True)
class ForceContext:
    """What a force learns when the simulation starts.

    Attributes:
        n: number of drones.
        airframe: their airframe.
        dt_physics: the physics step [s] (the force's own update interval).
        seed: the run's seed, for forces with randomness (wind turbulence).
    """

    n: int
    airframe: Airframe
    dt_physics: float
    seed: int


class SubstepState:
    """The drones at one physics substep.

    The arrays are read-only views into the simulation, valid during the call
    only (copy what must be kept). After the substep's kinematics:

    Attributes:
        time: simulation time [s].
        pos: ``(N, 3)`` positions [m], world frame.
        quat: ``(N, 4)`` orientations, wxyz.
        rot: ``(N, 3, 3)`` ``world_R_body`` rotation matrices.
        vel: ``(N, 3)`` linear velocities [m/s], world frame.
        omega: ``(N, 3)`` angular velocities [rad/s], body frame.
        rotor_speed: ``(N, 4)`` rotor speeds [rad/s] acting now.
    """

    __slots__ = ("omega", "pos", "quat", "rot", "rotor_speed", "time", "vel")

    def __init__(
        self,
        *,
        pos: np.ndarray,
        quat: np.ndarray,
        rot: np.ndarray,
        vel: np.ndarray,
        omega: np.ndarray,
        rotor_speed: np.ndarray,
        time: float = 0.0,
    ) -> None:
        self.time = time
        self.pos = readonly_view(pos)
        self.quat = readonly_view(quat)
        self.rot = readonly_view(rot)
        self.vel = readonly_view(vel)
        self.omega = readonly_view(omega)
        self.rotor_speed = readonly_view(rotor_speed)


class Force(Protocol):
    """A physical effect: world force and body torque on every drone, each substep."""

    def reset(self, context: ForceContext) -> None:
        """Start over (clear filters, reseed noise) for a fleet described by ``context``."""

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        """World-frame force ``(N, 3)`` [N] and body-frame torque ``(N, 3)`` [N m]."""
        ...


#: Forces a mission can name under ``physics.forces``: name -> a frozen dataclass
#: whose fields are the entry's settings and whose instances are :class:`Force`.
FORCES: Registry[type] = Registry("force")


@FORCES.register("constant")
@dataclass(frozen=True, kw_only=True)
class ConstantForce:
    """The same world force and body torque on every drone (a steady push, a test load).

    Attributes:
        force: ``(3,)`` world-frame force on each drone [N].
        torque: ``(3,)`` body-frame torque on each drone [N m].
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    _out: list[np.ndarray] = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("force", "torque"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ConfigError(f"constant force: {name} must be 3 finite numbers, got {value}")
            object.__setattr__(self, name, tuple(float(v) for v in value))

    def reset(self, context: ForceContext) -> None:
        force = np.tile(np.asarray(self.force), (context.n, 1))
        torque = np.tile(np.asarray(self.torque), (context.n, 1))
        force.setflags(write=False)
        torque.setflags(write=False)
        self._out[:] = [force, torque]

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        if not self._out:
            raise ConfigError("constant force: reset() must be called before the first substep")
        return self._out[0], self._out[1]
