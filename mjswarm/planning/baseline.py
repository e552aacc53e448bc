"""What the baseline planners (ORCA, flocking) share: goals, surfaces, tied references.

A baseline computes every drone's velocity (or acceleration) from its own rule; this
module gives it the leader's goal (the target, or the current point of the leader's
path), the formation's slots about the leader's reference point, the surfaces seen by
the exact geometry query (moved to the reference points), and turns the result into
references: each reference point moves at the commanded velocity, at most
``apf.max_speed`` (the leader at its ``leader.speed``), at most ``apf.max_lead`` ahead of
its drone (a drone held back has its reference wait for it, moving at the drone's
velocity) and never below ``apf.min_altitude``.

Over a network that is not ideal (``PaperSettings.networked``) each drone knows the other
reference points from what it received (:meth:`BaselinePlanner.hear`): its slot from the
leader's, its neighbour terms from its neighbours'; the surfaces stay sensed onboard.
A failed drone hovers where its reference was (or falls), and the followers that lose the
leader do what ``network.leader_loss`` says (:meth:`BaselinePlanner.lose`; ``hold``,
``land`` and ``elect``, :mod:`mjswarm.planning.received`): an elected drone leads from the
next tick on, and every drone holds the leader it replaced where its last message put it,
at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.planning.apf import limit_speed
from mjswarm.planning.networked import LeaderLoss
from mjswarm.planning.paths import StepSchedule
from mjswarm.planning.planner import PaperSettings, leader_goal
from mjswarm.planning.received import (
    LostLeader,
    Received,
    check_planner_network,
    leader_loss,
    predict,
)
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["BaselinePlanner", "Surfaces"]

#: where a drone holds nothing of another (it does not listen to it): that drone is taken
#: this far away [m], at rest (out of every neighbour term's range)
UNHEARD = 1e9


@dataclass(frozen=True)
class Surfaces:
    """Obstacle and floor surfaces near the reference points (one row per drone-surface pair).

    Attributes:
        drone: ``(K,)`` the drone of each row.
        gap: ``(K,)`` distance [m] from the drone's collision geometry, moved to its
            reference point, to the surface (along ``direction``).
        direction: ``(K, 3)`` unit vector from the drone towards the surface.
        velocity: ``(K, 3)`` the surface's velocity [m/s] (zero for the floor).
    """

    drone: np.ndarray
    gap: np.ndarray
    direction: np.ndarray
    velocity: np.ndarray


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class BaselinePlanner:
    """The shared part of the baseline planners (see the module docstring).

    Args:
        settings: the paper planner's settings (formation slots, leader, its path and
            speed, the speed limits of ``apf``); its field and gains are not used.
        airframe: gives the collision radius.
        dt: control period [s].
        name: the planner's name, for messages.
    """

    def __init__(
        self, settings: PaperSettings, *, airframe: Airframe, dt: float, name: str
    ) -> None:
        if isinstance(settings.path, StepSchedule):
            raise ConfigError(
                f"planner {name}: flies a target or a leader path, not a step schedule"
            )
        limits = settings.apf
        if settings.leader_speed > limits.max_speed:
            raise ConfigError(
                f"leader.speed {settings.leader_speed:g} m/s exceeds apf.max_speed "
                f"{limits.max_speed:g} m/s: raise apf.max_speed or slow the leader"
            )
        self.config = settings
        self.limits = limits
        self.dt = float(dt)
        self.n = settings.n
        self.leader = settings.leader
        self.drone_radius = float(airframe.collision_radius)
        self._mission_offsets = np.asarray(settings.offsets, dtype=np.float64)
        self.offsets = self._mission_offsets - self._mission_offsets[self.leader]
        self.path = settings.path
        self.yaw0 = float(settings.start_yaw[self.leader])
        self.speed_cap = np.full(self.n, limits.max_speed)
        self.speed_cap[self.leader] = settings.leader_speed
        self.ref_pos = np.zeros((self.n, 3))
        self.ref_vel = np.zeros((self.n, 3))
        self._t0 = 0.0
        #: the other reference points as received (None: the ideal network, all known)
        self.received: Received | None = None
        #: failed drones and the followers' leader-loss policy (over the network)
        self.loss: LeaderLoss | None = None
        self._held = np.full((self.n, self.n, 6), np.nan)
        self._age = np.zeros((self.n, self.n))
        self._time = 0.0
        #: under ``hold``, the followers' references stop where the goals put them (outside
        #: the planner's own rule) rather than fly there through it
        self.hold_in_place = False
        self._pinned = np.zeros(self.n, dtype=bool)
        self._pins = np.zeros((self.n, 3))
        #: ``elect``: the leaders replaced (held where last heard)
        self._deposed = np.zeros(self.n, dtype=bool)
        if settings.networked:
            check_planner_network(settings.network, name)
            self.received = Received(
                settings.network, self.n, dim=6, leader=self.leader, seed=settings.seed
            )
            self.loss = leader_loss(settings.network, self.n)

    @property
    def motors_off(self) -> np.ndarray | None:
        """(N,) bool: the drones whose rotors must stop (a ``fail`` event that ``falls``),
        or None where none."""
        loss = self.loss
        return None if loss is None or not loss.fallen.any() else loss.fallen

    @property
    def network(self) -> object:
        """The network the drones' states go through (None: the ideal network)."""
        return None if self.received is None else self.received.network

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Reference points start at the drones, at rest (over the network: known to the
        drones that listen to them until their first message; a network that starts over)."""
        self.ref_pos = np.array(state.pos, dtype=np.float64)
        self.ref_vel = np.zeros((self.n, 3))
        self._t0 = world.time
        if self.leader != self.config.leader:  # one was elected: the mission's again
            self._lead(self.config.leader)
        self._deposed[:] = False
        if self.received is not None:
            initial = np.concatenate([self.ref_pos, self.ref_vel], axis=1)
            self.received.reset(initial, world.time, leader=self.leader, sight=world.sight)
        if self.loss is not None:
            self.loss.reset()
            self._pinned[:] = False

    def hear(self, state: DroneState, world: WorldState) -> tuple[np.ndarray, np.ndarray] | None:
        """Every drone sends its reference point; what each holds of the others.

        Returns:
            ``(N, N, 3)`` positions [m] (predicted by their age,
            :func:`~mjswarm.planning.received.predict`) and velocities [m/s]: row i what
            drone i holds (its own on the diagonal; :data:`UNHEARD` away at rest where it
            holds nothing); None with the ideal network.
        """
        if self.received is None:
            return None
        msg = np.concatenate([self.ref_pos, self.ref_vel], axis=1)
        held, age = self.received.exchange(world.time, msg, state.pos)
        self._held, self._age, self._time = held, age, world.time
        known = ~np.isnan(held[..., :1])
        pos = np.where(known, predict(held[..., :3], held[..., 3:], age), UNHEARD)
        vel = np.where(known, held[..., 3:], 0.0)
        old = self._deposed
        if old.any():  # a leader replaced: where its last message put it, at rest
            pos[:, old] = np.where(known[:, old], held[:, old, :3], UNHEARD)
            vel[:, old] = 0.0
        return pos, vel

    def leader_goal(self, world: WorldState) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The leader's goal position and velocity ``(3,)``, its heading and heading rate."""
        return leader_goal(
            self.path, world, t0=self._t0, heading=self.config.yaw == "heading", yaw0=self.yaw0
        )

    def slot_goals(
        self, world: WorldState, heard: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Every drone's goal and its velocity ``(N, 3)``: the leader's goal for the leader,
        each follower's slot (its offset in the leader's yaw frame) about the leader's
        reference point (as each heard it, ``heard`` from :meth:`hear`), moving with it;
        the heading and its rate."""
        goal, goal_vel, yaw, rate = self.leader_goal(world)
        rot = _yaw_matrix(yaw)
        lead = self.leader
        lead_pos, lead_vel = (
            (self.ref_pos[lead], self.ref_vel[lead])
            if heard is None
            else (heard[0][:, lead], heard[1][:, lead])
        )
        turned = self.offsets @ rot.T
        goals = lead_pos + turned
        spin = np.cross(np.array([0.0, 0.0, rate]), turned)
        vels = lead_vel + spin
        goals[lead], vels[lead] = goal, goal_vel
        if heard is not None:  # a slot about the leader's newest message, not carried on
            self.lose(world, goals, vels, self._held[:, lead, :3] + turned)
        return goals, vels, yaw, rate

    def lose(
        self, world: WorldState, goals: np.ndarray, vels: np.ndarray, slots: np.ndarray
    ) -> None:
        """Over the network, the failed drones' and the followers' that lost the leader
        goals and their velocities ``(N, 3)``, in place (``network.leader_loss``): those
        holding at ``slots`` ``(N, 3)`` [m] as they were when each noticed.

        A failed drone's reference stays where it was at the failure (its own fail-safe,
        whatever the others do), and so does a holding follower's where
        :attr:`hold_in_place`.  Under ``elect`` the drone elected leads from the next
        tick on, its reference of now known to all (:meth:`Received.elect
        <mjswarm.planning.received.Received.elect>`).
        """
        loss = self.loss
        if loss is None:
            return
        lost = LostLeader.of(self._held, self._age, self.leader, slots)
        new = lost.goals(loss, world.time, goals, vels, self.ref_pos)
        pinned = loss.failed.copy()
        if self.hold_in_place and loss.settings.policy == "hold":
            pinned |= loss.lost
        self._pins[pinned] = goals[pinned]
        self._pinned = pinned
        if new is not None and self.received is not None:
            # a failed leader replaced: held where it was last heard (its fail-safe hovers
            # it there); one replaced while alive (silent: out of range, out of sight)
            # flies on as a follower and is heard as one
            self._deposed[self.leader] = loss.failed[self.leader]
            self._lead(new)
            state = np.concatenate([self.ref_pos[new], self.ref_vel[new]])
            self.received.elect(new, time=world.time, state=state)

    def _lead(self, leader: int) -> None:
        """``leader`` leads (an election, or the mission's leader again at a reset): the
        slots are the formation's offsets less its own, and it flies at the leader's speed
        limit (where the planner has one)."""
        cap = self.speed_cap
        cap[self.leader], cap[leader] = cap[leader], cap[self.leader]
        self.leader = int(leader)
        self._deposed[leader] = False
        self.offsets = self._mission_offsets - self._mission_offsets[leader]

    def surfaces(
        self, state: DroneState, world: WorldState, *, limit: int | None = None
    ) -> Surfaces:
        """The surfaces the geometry query saw (at most ``limit``, the nearest, per drone).

        Raises:
            ConfigError: the world has obstacles and nothing measured their distances.
        """
        prox = world.proximity
        if prox is None:
            if world.obstacle_pos.shape[0]:
                raise ConfigError(
                    "the planner needs the exact distances of the world (WorldState.proximity)"
                )
            empty = np.zeros((0, 3))
            return Surfaces(np.zeros(0, dtype=np.intp), np.zeros(0), empty, empty)
        surf = prox.surfaces
        m = world.obstacle_pos.shape[0]
        solid = surf.other < m
        j = np.where(solid, surf.other, 0)
        vel = np.where(solid[:, None], world.obstacle_vel[j] if m else 0.0, 0.0)
        # measured at the drone, felt at its reference point
        shift = np.einsum(
            "kj,kj->k", self.ref_pos[surf.drone] - state.pos[surf.drone], surf.direction
        )
        gap = surf.dist - shift
        if limit is None:
            return Surfaces(np.asarray(surf.drone, dtype=np.intp), gap, surf.direction, vel)
        # the nearest ``limit`` rows of each drone
        order = np.lexsort((gap, surf.drone))
        drone = surf.drone[order]
        first = np.searchsorted(drone, drone, side="left")
        keep = order[np.arange(order.size) - first < limit]
        return Surfaces(
            np.asarray(surf.drone[keep], dtype=np.intp),
            gap[keep],
            np.asarray(surf.direction[keep], dtype=np.float64),
            np.asarray(vel[keep], dtype=np.float64),
        )

    def advance(
        self, state: DroneState, vel: np.ndarray, acc: np.ndarray, yaw: float, yaw_rate: float
    ) -> Reference:
        """Move the reference points at ``vel`` ``(N, 3)`` [m/s] (speed-limited) for one tick,
        tied to the drones; ``acc`` ``(N, 3)`` [m/s^2] is fed forward."""
        vel = limit_speed(vel, self.speed_cap)
        acc = np.array(acc, dtype=np.float64)
        pos = self.ref_pos + vel * self.dt
        ahead = pos - state.pos
        far = np.sqrt(np.einsum("ij,ij->i", ahead, ahead)) > self.limits.max_lead
        if far.any():
            size = np.linalg.norm(ahead[far], axis=1, keepdims=True)
            pos[far] = state.pos[far] + ahead[far] * (self.limits.max_lead / size)
            vel[far] = limit_speed(state.vel[far], self.speed_cap[far])
            acc[far] = 0.0
        low = pos[:, 2] < self.limits.min_altitude
        pos[low, 2] = self.limits.min_altitude
        vel[low, 2] = np.maximum(vel[low, 2], 0.0)
        acc[low, 2] = np.maximum(acc[low, 2], 0.0)
        if self.loss is not None:  # the failed drones stay, the followers that lost the
            self.loss.land(self._time, pos, vel, acc)  # leader land (or hold), in place
            pin = self._pinned
            pos[pin], vel[pin], acc[pin] = self._pins[pin], 0.0, 0.0
        self.ref_pos, self.ref_vel = pos, vel
        return Reference(
            pos=pos.copy(),
            vel=vel.copy(),
            acc=acc,
            yaw=np.full(self.n, yaw),
            yaw_rate=np.full(self.n, yaw_rate),
        )
