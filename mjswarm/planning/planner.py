"""The mission planner: leader path, formation slots, potential field, reference.

Per control tick, for all drones at once (no MuJoCo):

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

With the central, dense consensus (fewer than 16 followers, or a directed graph) and the
field's drone pairs all taken (fewer than 72 drones, no k-d tree) the whole tick, steps 1
to 4, is one call of :func:`mjswarm.kernels.planner.paper_tick` (a path is sampled before
it); otherwise (the networked or the modal consensus, the k-d tree, a planner that chooses
its own goals or field) the goals and the field are computed apart and step 4 is
:func:`mjswarm.kernels.planner.advance`. The same compiled functions compute both.
:class:`JointTick` makes the one-call ticks of several worlds' planners one call (a
:class:`~mjswarm.sim.batch.Batch`), each world's rows its own alone.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network import Membership, Network, NetworkSettings, Sight
from mjswarm.planning import apf as _apf
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.avoidance import _MODE, _TREE_MIN_AGENT_PAIRS, apf_velocity
from mjswarm.planning.base import Planner
from mjswarm.planning.consensus import ConsensusGains, ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.planning.networked import MESSAGE_DIM, LeaderLoss, NetworkedConsensus
from mjswarm.planning.paths import Path, StepSchedule
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["CONSENSUS_MODES", "JointTick", "MissionPlanner", "PaperSettings", "StepSchedule"]

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
_NO_POINTS = np.zeros((0, 3))
_NO_POINTS.setflags(write=False)
_NO_RADII = np.zeros(0)
_NO_RADII.setflags(write=False)
_NO_INDEX = np.zeros(0, dtype=np.intp)

#: :mod:`mjswarm.kernels.planner`, imported at the first tick (importing Numba costs a few
#: tenths of a second, which the commands that never fly skip)
_kern: Any = None


def _kernels() -> Any:
    """:mod:`mjswarm.kernels.planner` (imported now if not yet)."""
    global _kern
    from mjswarm.kernels import planner

    _kern = planner
    return planner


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


class _NotReset:
    """The line of sight of a planner's network before its first reset, which gives it
    the world's (``WorldState.sight``): asked, it refuses."""

    def blocked(
        self, positions: np.ndarray, sender: np.ndarray, receiver: np.ndarray
    ) -> np.ndarray:
        raise ConfigError(
            "network.line_of_sight: the planner flies the world's line of sight, which its "
            "reset gives it (WorldState.sight); reset it first"
        )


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
            # the obstacles' line of sight is the world's (WorldState.sight): it comes with
            # the reset, which starts the network over anyway
            unseen = _NotReset() if settings.network.line_of_sight else None
            self.network = self._new_network(unseen)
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
        self.yaw0 = float(settings.start_yaw[self.leader])
        self._t0 = 0.0
        self._schedule = isinstance(self.path, StepSchedule)
        self._on_path = isinstance(self.path, Path)
        self._setup_kernels(dt)

    def _setup_kernels(self, dt: float) -> None:
        """The compiled tick's arrays, each with a world axis in front (one world here).

        ``ref_pos``, ``ref_vel``, ``ref_acc`` ``(N, 3)`` are views of the memory, which the
        kernels update in place.
        """
        n, s = self.n, self.settings
        kern_consts = _kernels()
        self._mem = np.zeros((3, 1, n, 3))
        self.ref_pos, self.ref_vel, self.ref_acc = self._mem[0, 0], self._mem[1, 0], self._mem[2, 0]
        self._cap_w = self._speed_cap[None]
        gains = _apf._gains(s, self.drone_radius)
        floor = (
            gains
            if self._floor_settings is None
            else _apf._gains(self._floor_settings, self.drone_radius)
        )
        self._gains_w, self._floor_gains_w = gains[None], floor[None]
        sc = self._scalars = np.zeros((1, kern_consts.SCALARS))
        sc[0, kern_consts.YAW] = self.yaw0
        sc[0, kern_consts.MAX_DV] = s.max_acc * dt
        sc[0, kern_consts.DT] = dt
        sc[0, kern_consts.MAX_LEAD] = s.max_lead
        sc[0, kern_consts.MIN_ALTITUDE] = s.min_altitude
        flags = self._flags = np.zeros((1, kern_consts.FLAGS), dtype=np.int64)
        flags[0, kern_consts.LEADER] = self.leader
        flags[0, kern_consts.MODE] = _MODE[s.field]
        flags[0, kern_consts.FLOOR_APART] = self._floor_settings is not None
        c = self.consensus
        # the whole tick in one call: the central, dense consensus; all drone pairs
        self._fused = (
            isinstance(c, ConsensusPlanner)
            and c.dense_state() is not None
            and n * (n - 1) // 2 < _TREE_MIN_AGENT_PAIRS
            and type(self)._goals is MissionPlanner._goals
            and type(self)._surface_gradient is MissionPlanner._surface_gradient
        )
        if self._fused:
            assert isinstance(c, ConsensusPlanner)
            phi_h, phi_v = c._transition(dt)
            self._consensus_w = (
                c._jerk_w, c._xh_w, c._xv_w, phi_h[None], phi_v[None], c._h[None],
                c.gains.gamma[None], c._fol[None],
            )  # fmt: skip
            self._heading: tuple[float, float] | None = None
            self._offset_w = np.zeros((1, 4, n, 3))

    @property
    def motors_off(self) -> np.ndarray | None:
        """(N,) bool: the drones whose rotors must stop (a ``fail`` event that ``falls``),
        or None where none."""
        loss = self.loss
        return None if loss is None or not loss.fallen.any() else loss.fallen

    def _new_network(self, sight: Sight | None) -> Network:
        """The network as it starts (nothing sent yet), seeded by the mission's seed;
        ``sight`` the world's line of sight (``WorldState.sight``)."""
        settings = self.config
        return Network(
            settings.network, self.n, dim=MESSAGE_DIM, leader=self.leader, seed=settings.seed,
            sight=sight,
        )  # fmt: skip

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Reference points start at the drones, at rest; the consensus at their offsets
        (over the network: a network that starts over, the same messages again)."""
        self.ref_start = state.pos.copy()
        self.yaw_start = np.array(self.config.start_yaw, dtype=np.float64)
        self.ref_pos[:] = state.pos
        self.ref_vel[:] = 0.0
        self.ref_acc[:] = 0.0
        self._t0 = world.time
        network: Network | None = None
        if self.loss is not None:
            self.loss.reset()
            if self.leader != self.config.leader:  # one was elected: the mission's again
                self._new_leader(self.config.leader)
                network = self._new_network(world.sight)
                self.consensus = NetworkedConsensus(
                    self.formation, self.config.gains, network=network
                )
        lp = state.pos[self.leader]
        if isinstance(self.consensus, NetworkedConsensus):
            if network is None:  # the network starts over
                network = self._new_network(world.sight)
            self.network = self.consensus.network = network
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
        """The obstacle and floor field ``(N, 3)`` at the reference points, from the exact
        distances (:func:`mjswarm.kernels.planner.surface_pairs`); None without a field."""
        if self.settings.field == "off":
            return None
        prox = world.proximity
        if prox is None:
            self._check_proximity(world)
            return None
        pairs = prox.pairs
        grad: np.ndarray = (_kern or _kernels()).surface_pairs(
            self.ref_pos, self.ref_vel, state.pos, pairs.drone, pairs.other, pairs.dist,
            pairs.direction, pairs.point_other, world.obstacle_vel, self._inset(world),
            self.settings.field == "improved", self._floor_settings is not None,
            self._gains_w[0], self._floor_gains_w[0],
        )  # fmt: skip
        return grad

    @staticmethod
    def _check_proximity(world: WorldState) -> None:
        """A world with obstacles must come with its exact distances."""
        if world.obstacle_pos.shape[0]:
            raise ConfigError(
                "the planner needs the exact distances of the world (WorldState.proximity)"
            )

    @staticmethod
    def _inset(world: WorldState) -> np.ndarray:
        """``(M,)`` the obstacles' insets (zeros where the world has none)."""
        inset = world.obstacle_inset
        return inset if inset is not None else np.zeros(world.obstacle_pos.shape[0])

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
        self._flags[0, (_kern or _kernels()).LEADER] = leader

    def _tick_inputs(
        self, world: WorldState
    ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
        """The one-call tick's inputs from ``world``: the leader's goal and heading written
        into the scalars (the slots' offsets again where the heading changed); the pairs
        (drone, other, dist, direction, point) and the obstacles' insets ``(M,)``."""
        kern = _kern or _kernels()
        sc = self._scalars
        goal, goal_vel = kern.GOAL_X, kern.GOAL_VX
        if self._on_path:
            goal_pos, goal_v, yaw, yaw_rate = self._leader_goal(world)
            sc[0, goal : goal + 3] = goal_pos
            sc[0, goal_vel : goal_vel + 3] = goal_v
            heading = (yaw, yaw_rate)
        else:  # the target (leader_goal)
            sc[0, goal : goal + 3] = world.target_pos
            sc[0, goal_vel : goal_vel + 3] = world.target_vel
            heading = (self.yaw0, 0.0)
        if heading != self._heading:  # a leader holding its heading: once
            assert isinstance(self.consensus, ConsensusPlanner)
            self._offset_w[0] = self.consensus.offset_stack(*heading)
            sc[0, kern.YAW], sc[0, kern.YAW_RATE] = heading
            self._heading = heading
        prox = world.proximity
        if prox is None:
            self._check_proximity(world)
            pairs = (_NO_INDEX, _NO_INDEX, _NO_RADII, _NO_POINTS, _NO_POINTS)
        else:
            pp = prox.pairs
            pairs = (pp.drone, pp.other, pp.dist, pp.direction, pp.point_other)
        inset = world.obstacle_inset
        if inset is None:
            inset = self._inset(world)
        return pairs, inset

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References for this tick (see the module docstring)."""
        if self._schedule:
            assert isinstance(self.path, StepSchedule)
            return self.path.reference(world.time - self._t0, self.ref_start, self.yaw_start)
        if self._fused:  # the whole tick in one call of kernels.planner.paper_tick
            kern = _kern or _kernels()
            pairs, inset = self._tick_inputs(world)
            mem = self._mem
            out, yaws = kern.paper_tick(
                mem[0], mem[1], mem[2], *self._consensus_w, self._offset_w, state.pos[None],
                state.vel[None], *pairs, world.obstacle_vel[None], inset[None], self._cap_w,
                self._gains_w, self._floor_gains_w, self._scalars, self._flags,
            )  # fmt: skip
            return Reference(pos=out[0, 0], vel=out[1, 0], acc=out[2, 0], yaw=yaws[0, 0],
                             yaw_rate=yaws[1, 0])  # fmt: skip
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
        kern = _kern or _kernels()
        sc = self._scalars
        sc[0, kern.YAW], sc[0, kern.YAW_RATE] = yaw, yaw_rate
        mem = self._mem
        out, yaws = kern.advance(
            mem[0], mem[1], mem[2], state.pos[None], state.vel[None], v_des[None], self._cap_w, sc
        )
        if self.loss is not None:  # the followers that lost the leader land, in place
            self.loss.land(world.time, self.ref_pos, self.ref_vel, self.ref_acc)
            out[:, 0] = mem[:, 0]
        return Reference(pos=out[0, 0], vel=out[1, 0], acc=out[2, 0], yaw=yaws[0, 0],
                         yaw_rate=yaws[1, 0])  # fmt: skip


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


class JointTick:
    """The one-call tick (:func:`mjswarm.kernels.planner.paper_tick`) of K worlds' planners
    in one call.

    Each planner's memory and constants move into arrays with the K worlds first, of which
    planner ``k``'s own arrays become the views of row ``k`` (so it still plans alone, on
    the same memory, where the loop asks it to). A world's rows in the joint call are its
    rows alone, bit for bit (the kernel computes world by world; ``tests/test_batch.py``).
    Use :meth:`of`, which says whether the planners can share the call.

    Args:
        planners: K :class:`MissionPlanner` of the one-call tick (``_fused``), of the same
            shapes.
    """

    def __init__(self, planners: list[MissionPlanner]) -> None:
        self.planners = tuple(planners)
        k = len(planners)

        def stack(arrays: list[np.ndarray]) -> np.ndarray:
            return np.ascontiguousarray(np.concatenate(arrays))

        mem = np.ascontiguousarray(np.concatenate([p._mem for p in planners], axis=1))
        cons = [stack([p._consensus_w[i] for p in planners]) for i in range(8)]
        offset = stack([p._offset_w for p in planners])
        cap = stack([p._cap_w for p in planners])
        gains = stack([p._gains_w for p in planners])
        floor = stack([p._floor_gains_w for p in planners])
        scalars = stack([p._scalars for p in planners])
        flags = stack([p._flags for p in planners])
        for w, p in enumerate(planners):
            one = slice(w, w + 1)
            p._mem = mem[:, one]
            p.ref_pos, p.ref_vel, p.ref_acc = mem[0, w], mem[1, w], mem[2, w]
            p._speed_cap, p._cap_w = cap[w], cap[one]
            p._gains_w, p._floor_gains_w = gains[one], floor[one]
            p._scalars, p._flags, p._offset_w = scalars[one], flags[one], offset[one]
            p._consensus_w = tuple(c[one] for c in cons)  # type: ignore[assignment]
            c = p.consensus
            assert isinstance(c, ConsensusPlanner)
            c._jerk_w, c._jerk = cons[0][one], cons[0][w]
            c._xh_w, c._xh = cons[1][one], cons[1][w]
            c._xv_w, c._xv = cons[2][one], cons[2][w]
        self._mem, self._cons, self._offset, self._cap = mem, tuple(cons), offset, cap
        self._gains, self._floor, self._scalars, self._flags = gains, floor, scalars, flags
        self._start = _kernels().PAIRS_START
        self.k = k

    @staticmethod
    def of(planners: list[Planner]) -> JointTick | None:
        """The joint tick of ``planners``, or None where one of them cannot share it (not a
        :class:`MissionPlanner` of the one-call tick, a scripted step schedule, other
        shapes of memory than the first's)."""
        if len(planners) < 2:
            return None
        ready: list[MissionPlanner] = []
        for p in planners:
            if not isinstance(p, MissionPlanner) or not p._fused or p._schedule:
                return None
            ready.append(p)
        first = ready[0]
        shapes = [a.shape for a in (first._mem, *first._consensus_w, first._gains_w)]
        for p in ready[1:]:
            if [a.shape for a in (p._mem, *p._consensus_w, p._gains_w)] != shapes:
                return None
        return JointTick(ready)

    def plan(
        self, pos: np.ndarray, vel: np.ndarray, worlds: list[WorldState]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Every world's tick: what each planner's :meth:`MissionPlanner.plan` computes.

        Args:
            pos, vel: ``(K, N, 3)`` the state each world's planner flies on [m, m/s].
            worlds: the K worlds now (their obstacles of one count).

        Returns:
            ``(3, K, N, 3)`` the new reference positions, velocities, accelerations and
            ``(2, K, N)`` the headings and their rates (fresh arrays).
        """
        inputs = [p._tick_inputs(w) for p, w in zip(self.planners, worlds)]
        flags, start = self._flags, self._start
        lo = 0
        for w, (pairs, _) in enumerate(inputs):
            flags[w, start] = lo
            lo += pairs[0].shape[0]
        cols = [np.concatenate([x[0][i] for x in inputs]) for i in range(5)]
        obstacle_vel = np.stack([w.obstacle_vel for w in worlds])
        inset = np.stack([x[1] for x in inputs])
        mem = self._mem
        out, yaws = (_kern or _kernels()).paper_tick(
            mem[0], mem[1], mem[2], *self._cons, self._offset, pos, vel, *cols, obstacle_vel,
            inset, self._cap, self._gains, self._floor, self._scalars, flags,
        )  # fmt: skip
        flags[:, start] = 0  # each planner alone reads its pairs from its own start
        return out, yaws
