"""The mission planner: leader path, formation slots, potential field, reference.

Per control tick, for all drones at once (pure NumPy, no MuJoCo):

1. the leader's goal: the target (static or moving: its velocity is fed
   forward), or the current point of a scripted path (S, spiral, waypoints);
2. followers' goals: the consensus law of the paper (eqs. 22-23,
   :class:`~mjswarm.planning.consensus.ConsensusPlanner`) driven by the leader's
   reference, converging onto the slots in the leader's yaw frame; over a network that is
   not ideal, each follower's own copy of the law from what it received
   (:class:`~mjswarm.planning.networked.NetworkedConsensus`);
3. the potential field (:func:`~mjswarm.planning.avoidance.apf_velocity`): attraction to each
   goal with its velocity fed forward, repulsion from the other drones and from
   every obstacle surface and the floor (improved ellipsoidal or classic,
   :func:`~mjswarm.planning.apf.surface_gradient`), at the reference points, on
   the exact distances that the world's geometry query measured at the drones;
   speed-limited;
4. each drone's reference point integrates that desired velocity with an
   acceleration limit: reference position, velocity and acceleration go to
   the controller.

References are tied to the drones: a reference never runs more than
``apf.max_lead`` ahead of its drone (a drone held back has its reference wait
for it, moving at the drone's velocity, within the speed limit), and never
below ``apf.min_altitude``. No commanded speed exceeds ``apf.max_speed``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network import Membership, Network, NetworkSettings
from mjswarm.planning.apf import APFSettings, limit_speed, surface_gradient
from mjswarm.planning.avoidance import apf_velocity
from mjswarm.planning.consensus import ConsensusGains, ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.planning.networked import MESSAGE_DIM, LeaderLoss, NetworkedConsensus
from mjswarm.planning.paths import Path, StepSchedule
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["CONSENSUS_MODES", "MissionPlanner", "PaperSettings", "StepSchedule"]

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
_NO_POINTS = np.zeros((0, 3))
_NO_POINTS.setflags(write=False)
_NO_RADII = np.zeros(0)
_NO_RADII.setflags(write=False)

YAW_MODES = ("fixed", "heading")

#: How the followers' consensus runs: ``central`` (one exact law for all, the ideal
#: network's), ``networked`` (each follower's own law from its inbox), ``auto`` (central
#: when the network is ideal and its graph fixed, networked otherwise).
CONSENSUS_MODES = ("auto", "central", "networked")


@dataclass(frozen=True, eq=False)
class PaperSettings:
    """Everything the paper's planner needs (built from a mission by the ``paper`` factory).

    Attributes:
        offsets: ``(N, 3)`` formation slots in the leader's yaw frame [m], the leader's zero.
        leader: index of the leader.
        start_yaw: ``(N,)`` the drones' start headings [rad].
        gains: consensus gains.
        apf: potential-field settings (``field: off`` for no avoidance).
        path: the leader's path (a :class:`~mjswarm.planning.paths.Path`), a
            :class:`~mjswarm.planning.paths.StepSchedule`, or None to fly to the target.
        leader_speed: the leader's cruise speed [m/s] (capped by ``apf.max_speed``).
        yaw: ``"fixed"`` (the leader's start heading) or ``"heading"`` (along the path).
        network: the network between the drones (``network``; default: the ideal one).
        seed: seeds the network's draws.
        consensus: one of :data:`CONSENSUS_MODES`.
    """

    offsets: np.ndarray
    leader: int
    start_yaw: np.ndarray
    gains: ConsensusGains
    apf: APFSettings
    path: Path | StepSchedule | None
    leader_speed: float
    yaw: str = "fixed"
    network: NetworkSettings = NetworkSettings()
    seed: int = 0
    consensus: str = "auto"

    def __post_init__(self) -> None:
        if self.yaw not in YAW_MODES:
            raise ConfigError(f"leader.yaw: unknown value {self.yaw!r}; valid: fixed, heading")
        if self.consensus not in CONSENSUS_MODES:
            raise ConfigError(
                f"consensus: unknown value {self.consensus!r}; valid: {', '.join(CONSENSUS_MODES)}"
            )

    @property
    def networked(self) -> bool:
        """Whether the followers run their own laws on the network (see ``consensus``)."""
        if self.consensus != "auto":
            return self.consensus == "networked"
        net = self.network
        fixed = net.switching.type == "none" and net.graph.type != "range"
        return not (net.ideal and fixed)

    @property
    def n(self) -> int:
        """Number of drones."""
        return int(np.asarray(self.offsets).shape[0])


class MissionPlanner:
    """Reference for every drone from the leader path, formation and field.

    Args:
        settings: the planner's settings (formation, gains, field, leader path).
        airframe: gives the collision radius.
        dt: control period [s].
    """

    def __init__(self, settings: PaperSettings, *, airframe: Airframe, dt: float) -> None:
        self.config = settings
        self.dt = dt
        self.n = settings.n
        self.leader = settings.leader
        self.drone_radius = airframe.collision_radius
        #: the potential field's settings
        self.settings = settings.apf
        floor = self.settings.floor_influence
        self._floor_settings = (
            None
            if floor is None or floor == self.settings.influence
            else dataclasses.replace(self.settings, influence=floor, floor_influence=None)
        )
        self.formation = Formation.from_offsets(
            settings.offsets, leader=self.leader, drone_radius=self.drone_radius
        )
        #: the network the followers' consensus runs on (None: the central law)
        self.network: Network | None = None
        self.consensus: ConsensusPlanner | NetworkedConsensus
        #: failed drones and the followers' leader-loss policy (over the network)
        self.loss: LeaderLoss | None = None
        if settings.networked:
            if settings.network.line_of_sight:
                raise ConfigError(
                    "network.line_of_sight: not available in flight yet (the obstacles' rays "
                    "are not wired into the tick); set it to false"
                )
            self.network = self._new_network()
            self.consensus = NetworkedConsensus(
                self.formation, settings.gains, network=self.network
            )
            net = settings.network
            self.loss = LeaderLoss(net.leader_loss, Membership(self.n, net.events))
        else:
            adjacency = settings.network.graph.build(self.n, leader=self.leader)
            self.consensus = ConsensusPlanner(self.formation, settings.gains, adjacency=adjacency)
        if settings.leader_speed > self.settings.max_speed:
            raise ConfigError(
                f"leader.speed {settings.leader_speed:g} m/s exceeds apf.max_speed "
                f"{self.settings.max_speed:g} m/s: raise apf.max_speed or slow the leader"
            )
        self.leader_speed = settings.leader_speed
        self.path = settings.path
        self.yaw_mode = settings.yaw
        self._speed_cap = np.full(self.n, self.settings.max_speed)
        self._speed_cap[self.leader] = self.leader_speed
        self.ref_pos = np.zeros((self.n, 3))
        self.ref_vel = np.zeros((self.n, 3))
        self.ref_acc = np.zeros((self.n, 3))
        self.yaw0 = float(settings.start_yaw[self.leader])
        self._t0 = 0.0

    @property
    def motors_off(self) -> np.ndarray | None:
        """(N,) bool: the drones whose rotors must stop (a ``fail`` event that ``falls``),
        or None where none."""
        loss = self.loss
        return None if loss is None or not loss.fallen.any() else loss.fallen

    def _new_network(self) -> Network:
        """The network as it starts (nothing sent yet), seeded by the mission's seed."""
        settings = self.config
        return Network(
            settings.network, self.n, dim=MESSAGE_DIM, leader=self.leader, seed=settings.seed
        )

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Reference points start at the drones, at rest; the consensus at their offsets
        (over the network: a network that starts over, the same messages again)."""
        self.ref_start = state.pos.copy()
        self.yaw_start = np.array(self.config.start_yaw, dtype=np.float64)
        self.ref_pos = state.pos.copy()
        self.ref_vel = np.zeros((self.n, 3))
        self.ref_acc = np.zeros((self.n, 3))
        self._t0 = world.time
        if self.loss is not None:
            self.loss.reset()
            if self.leader != self.config.leader:  # one was elected: the mission's again
                self._new_leader(self.config.leader)
                self.consensus = NetworkedConsensus(
                    self.formation, self.config.gains, network=self._new_network()
                )
        lp = state.pos[self.leader]
        if isinstance(self.consensus, NetworkedConsensus):
            self.network = self.consensus.network = self._new_network()
            self.consensus.reset(
                state.pos, leader_pos=lp, leader_vel=np.zeros(3), leader_yaw=self.yaw0,
                time=world.time, dt=self.dt,
            )  # fmt: skip
            return
        self.consensus.reset(state.pos, leader_pos=lp, leader_vel=np.zeros(3), leader_yaw=self.yaw0)

    def _leader_goal(self, world: WorldState) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Leader's goal position, velocity, and heading/heading rate."""
        return leader_goal(
            self.path, world, t0=self._t0, heading=self.yaw_mode == "heading", yaw0=self.yaw0
        )

    @property
    def sensing_range(self) -> float:
        """How far from a drone the obstacle field can be felt [m] (what the query must see)."""
        s = self.settings
        if s.field == "off":
            return 0.0
        # the field reaches influence + margin beyond a surface, farther ahead by the focal
        # half-distance (improved), and is felt at a reference up to max_lead ahead
        reach = max(s.influence, s.floor_reach) + s.margin + min(s.max_lead, 3.0)
        return reach + (min(s.c_max, 5.0) if s.field == "improved" else 0.0)

    def _surface_gradient(self, state: DroneState, world: WorldState) -> np.ndarray | None:
        """The obstacle and floor field at the drones, from the exact distances."""
        if self.settings.field == "off":
            return None
        prox = world.proximity
        if prox is None:
            if world.obstacle_pos.shape[0]:
                raise ConfigError(
                    "the planner needs the exact distances of the world (WorldState.proximity)"
                )
            return None
        surf = prox.surfaces
        m = world.obstacle_pos.shape[0]
        solid = surf.other < m
        j = np.where(solid, surf.other, 0)
        inset = world.obstacle_inset if world.obstacle_inset is not None else np.zeros(m)
        rows = (
            surf.drone,
            surf.dist,
            surf.direction,
            surf.point_other,
            np.where(solid[:, None], world.obstacle_vel[j] if m else 0.0, 0.0),
            np.where(solid, inset[j] if m else 0.0, 0.0),
        )
        if self._floor_settings is None:  # the floor repels like any other surface
            return self._field(state, rows, self.settings)
        # the floor with its own influence distance (apf.floor_influence)
        return self._field(state, tuple(r[solid] for r in rows), self.settings) + self._field(
            state, tuple(r[~solid] for r in rows), self._floor_settings
        )

    def _field(self, state: DroneState, rows: tuple, settings: APFSettings) -> np.ndarray:
        """:func:`surface_gradient` at the reference points of the pairs ``rows``."""
        return surface_gradient(
            self.ref_pos, self.ref_vel, *rows, drone_radius=self.drone_radius,
            settings=settings, measured_at=state.pos,
        )  # fmt: skip

    def _goals(
        self, state: DroneState, world: WorldState
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Every drone's goal and goal velocity ``(N, 3)``, the heading and its rate.

        The leader's goal is its path or target; the followers' are the consensus
        references driven by the leader's reference point. Other planners change this.
        """
        lead = self.leader
        goal_pos, goal_vel, yaw, yaw_rate = self._leader_goal(world)
        if isinstance(self.consensus, NetworkedConsensus):
            goals, goal_vels, _ = self.consensus.step(
                self.ref_pos[lead], self.ref_vel[lead], leader_acc=self.ref_acc[lead],
                leader_jerk=_ZERO3, leader_yaw=yaw, leader_yaw_rate=yaw_rate, dt=self.dt,
                time=world.time, positions=state.pos,
            )  # fmt: skip
        else:
            goals, goal_vels, _ = self.consensus.step(
                self.ref_pos[lead],
                self.ref_vel[lead],
                leader_acc=self.ref_acc[lead],
                leader_jerk=_ZERO3,
                leader_yaw=yaw,
                leader_yaw_rate=yaw_rate,
                dt=self.dt,
            )
        goals[lead], goal_vels[lead] = goal_pos, goal_vel  # fresh arrays, ours to write
        if self.loss is not None and isinstance(self.consensus, NetworkedConsensus):
            new = self.loss.goals(world.time, self.consensus, goals, goal_vels, self.ref_pos)
            if new is not None:  # the followers' consensus re-forms around the new leader
                self.consensus.elect(new, time=world.time, positions=goals,
                                     velocities=goal_vels, yaw=yaw, dt=self.dt)  # fmt: skip
                self._new_leader(new)
                goals[new], goal_vels[new] = goal_pos, goal_vel
        return goals, goal_vels, yaw, yaw_rate

    def _new_leader(self, leader: int) -> None:
        """``leader`` leads (an election, or the mission's leader again at a reset)."""
        self._speed_cap[self.leader] = self.settings.max_speed
        self._speed_cap[leader] = self.leader_speed
        self.leader = leader

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References for this tick (see the module docstring)."""
        if isinstance(self.path, StepSchedule):
            return self.path.reference(world.time - self._t0, self.ref_start, self.yaw_start)
        dt = self.dt
        goals, goal_vels, yaw, yaw_rate = self._goals(state, world)
        v_des = apf_velocity(
            self.ref_pos,
            self.ref_vel,
            goals,
            goal_vels,
            _NO_POINTS,
            _NO_POINTS,
            _NO_RADII,
            drone_radius=self.drone_radius,
            settings=self.settings,
            surface_gradient=self._surface_gradient(state, world),
        )
        v_des = limit_speed(v_des, self._speed_cap)  # per-drone caps broadcast
        dv = limit_speed(v_des - self.ref_vel, self.settings.max_acc * dt)
        acc = dv / dt
        ref_vel = self.ref_vel + dv
        ref_pos = self.ref_pos + ref_vel * dt
        # tied to the drones: at most max_lead ahead, moving with a drone held back
        lead = ref_pos - state.pos
        dist = np.sqrt(np.einsum("ij,ij->i", lead, lead))
        held = dist > self.settings.max_lead
        if held.any():
            scale = self.settings.max_lead / dist[held]
            ref_pos[held] = state.pos[held] + lead[held] * scale[:, None]
            ref_vel[held] = limit_speed(state.vel[held], self._speed_cap[held])
            acc[held] = 0.0
        low = ref_pos[:, 2] < self.settings.min_altitude
        if low.any():
            ref_pos[low, 2] = self.settings.min_altitude
            ref_vel[low, 2] = np.maximum(ref_vel[low, 2], 0.0)
            acc[low, 2] = np.maximum(acc[low, 2], 0.0)
        if self.loss is not None:
            self.loss.land(world.time, ref_pos, ref_vel, acc)
        self.ref_acc = acc
        self.ref_vel = ref_vel
        self.ref_pos = ref_pos
        return Reference(
            pos=self.ref_pos.copy(),
            vel=self.ref_vel.copy(),
            acc=acc,
            yaw=np.full(self.n, yaw),
            yaw_rate=np.full(self.n, yaw_rate),
        )


def leader_goal(
    path: object, world: WorldState, *, t0: float, heading: bool, yaw0: float
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The leader's goal: the target (``world.target_pos``, ``target_vel``, ``(3,)``) unless
    ``path`` is a :class:`~mjswarm.planning.paths.Path`, then its sample at ``world.time -
    t0`` [s]; the heading [rad] and its rate [rad/s]: the path's where ``heading``, else
    ``yaw0`` and 0."""
    if not isinstance(path, Path):
        return world.target_pos, world.target_vel, yaw0, 0.0
    s = path.sample(world.time - t0)
    yaw = float(s.yaw) if heading else yaw0
    rate = float(s.yaw_rate) if heading else 0.0
    return np.asarray(s.pos, float), np.asarray(s.vel, float), yaw, rate
