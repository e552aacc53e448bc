"""Drones of several airframes in one swarm: each group's mixer and motors, by index set.

A mission whose ``drones.airframe`` is a list or a mapping flies drones of different
airframes. The drones are grouped by airframe (:class:`Fleet`); each group gets its own
:class:`~mjswarm.vehicle.mixer.Mixer` and :class:`~mjswarm.vehicle.motors.Motors`, vectorised
over the group's drones, and the composites here dispatch the swarm's ``(N, ...)`` arrays
to them by index set. A swarm of one airframe does not use this module: its path is the
single airframe's, unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.mixer import Mixer
from mjswarm.vehicle.motors import Motors

__all__ = ["Fleet", "FleetMixer", "FleetMotors"]


class Fleet:
    """The drones of a swarm grouped by airframe.

    Args:
        groups: ``(airframe, indices (K,))`` per group; the index sets partition
            ``0 .. n - 1``.
        n: number of drones.

    Attributes:
        groups: the groups, as given (indices as read-only ``intp`` arrays).
        airframes: ``(N,)`` each drone's airframe.
    """

    def __init__(self, groups: Sequence[tuple[Airframe, np.ndarray]], n: int) -> None:
        out = []
        seen = np.zeros(n, dtype=int)
        for af, idx in groups:
            ix = np.array(idx, dtype=np.intp)
            ix.setflags(write=False)
            seen[ix] += 1
            out.append((af, ix))
        if not np.all(seen == 1):
            raise ValueError("the groups' index sets must partition the drones")
        self.n = int(n)
        self.groups: tuple[tuple[Airframe, np.ndarray], ...] = tuple(out)
        per: list[Airframe | None] = [None] * n
        for af, ix in out:
            for i in ix:
                per[int(i)] = af
        self.airframes: tuple[Airframe, ...] = tuple(a for a in per if a is not None)
        self._alloc_t = [np.ascontiguousarray(af.allocation.T) for af, _ in out]

    def __len__(self) -> int:
        return len(self.groups)

    @property
    def largest(self) -> Airframe:
        """The airframe of the largest collision radius (the first such group's)."""
        return max((af for af, _ in self.groups), key=lambda af: af.collision_radius)

    def per_drone(self, values: Sequence[float]) -> np.ndarray:
        """``(N,)`` one value per group spread to its drones."""
        out = np.empty(self.n)
        for (_, ix), v in zip(self.groups, values):
            out[ix] = v
        return out

    def rotor_wrench(self, rotor_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rotors' wrench and angular momentum of every drone, each by its airframe.

        Args:
            rotor_speed: ``(N, 4)`` rotor speeds [rad/s].

        Returns:
            ``(u (N, 4), jt (N,))``: ``u = [U1, U2, U3, U4]`` (thrust [N], body torques
            [N m], :attr:`Airframe.allocation` of ``w^2``) and ``J_tp sum_i spin_i w_i``
            [kg m^2/s], whose product with the body rates is the gyroscopic torque.
        """
        u = np.empty((self.n, 4))
        jt = np.empty(self.n)
        for (af, ix), alloc_t in zip(self.groups, self._alloc_t):
            w = rotor_speed[ix]
            u[ix] = (w * w) @ alloc_t
            jt[ix] = af.rotor_inertia * (w @ af.rotor_spin)
        return u, jt


class FleetMixer:
    """Each group's :class:`~mjswarm.vehicle.mixer.Mixer` on its drones' rows.

    Called like a :class:`~mjswarm.vehicle.mixer.Mixer`: ``(N, 4)`` wrench in, ``(rotor
    speeds (N, 4), applied wrench (N, 4))`` out, every drone within its own ``w_max``.
    """

    def __init__(self, fleet: Fleet) -> None:
        self.fleet = fleet
        self._parts = [(Mixer(af), ix) for af, ix in fleet.groups]

    def __call__(self, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = wrench.shape[0]
        speed = np.empty((n, 4))
        applied = np.empty((n, 4))
        for mixer, ix in self._parts:
            s, a = mixer(wrench[ix])
            speed[ix] = s
            applied[ix] = a
        return speed, applied


class FleetMotors:
    """Each group's :class:`~mjswarm.vehicle.motors.Motors` (its own time constants).

    Args:
        fleet: the groups.
        dt: the physics step [s].
        tau_up, tau_down: overrides of every airframe's time constants [s] (None: each
            airframe's own).

    Attributes:
        speed: ``(N, 4)`` actual rotor speeds [rad/s] (updated in place by :meth:`step`).
    """

    def __init__(
        self,
        fleet: Fleet,
        dt: float,
        *,
        tau_up: float | None = None,
        tau_down: float | None = None,
    ) -> None:
        self.fleet = fleet
        self._parts = [
            (Motors(af, len(ix), dt, tau_up=tau_up, tau_down=tau_down), ix)
            for af, ix in fleet.groups
        ]
        self.dt = float(dt)
        #: ``(N,)`` each drone's rotor speed limit [rad/s]
        self.max_speed = fleet.per_drone([m.max_speed for m, _ in self._parts])
        self.speed = np.zeros((fleet.n, 4))

    def reset(self, speed: np.ndarray | float = 0.0) -> None:
        """Set the actual speeds (default: rotors at rest); ``(N, 4)`` or one number."""
        full = np.broadcast_to(np.asarray(speed, dtype=np.float64), self.speed.shape)
        for motors, ix in self._parts:
            motors.reset(full[ix])
            self.speed[ix] = motors.speed

    def step(self, command: np.ndarray) -> np.ndarray:
        """Advance one physics step under ``command`` ``(N, 4)`` [rad/s]; the new speeds."""
        for motors, ix in self._parts:
            self.speed[ix] = motors.step(command[ix])
        return self.speed
