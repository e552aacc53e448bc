"""The guided planner: a global guide, a formation that adapts, deadlock resolution.

Per control tick, for all drones at once (pure NumPy and SciPy, no MuJoCo), the
planner's parts, each with one job:

1. **The guide** (:class:`~mjswarm.planning.ways.Ways` on the grids of
   :class:`~mjswarm.planning.guide.GuideGrid`): a way for the leader from its reference
   to its goal (the target, or the current point of its path), around the obstacles as
   they are, at the formation's altitude: planned at the start, again at ``replan_hz``
   while obstacles move, the goal moves or the leader is stuck; on the passage grid
   where the guide's grid has none; where nothing moves and no grid has one,
   :class:`~mjswarm.errors.NoPassageError` ends the run. The leader is drawn to the
   point ``lookahead`` along its way, at the leader's speed, or nearer where it cannot
   fly straight to that point (exact distances); where it can fly to none, back to its
   way.
2. **The formation's fitting** (:class:`~mjswarm.planning.fitting.FormationFit`): the
   largest scale (down to ``min_scale``) whose slots are free and in the leader's line
   of sight; where none is, the formation files. It grows back at ``grow_rate``.
3. **Slot assignment** (:mod:`mjswarm.planning.slots`): each follower's slot about the
   leader's reference at that scale, and its place in the file. A follower that cannot
   fly straight to its slot with the guide's clearance (all of them while the formation
   files) flies the leader's track instead (:class:`~mjswarm.planning.filing.LeaderTrack`);
   once the leader is at its goal, a guide path of its own to its slot (the slots then
   fit where they are free, in the leader's sight or not). As the formation starts to
   file, each follower takes the file's place nearest it; as it forms again, the slot
   of least total squared way length
   (:func:`~mjswarm.planning.slots.assigned_slots`; not where the mission says which
   drone ends where, nor over a network on which the leader's word does not reach every
   follower at once).
4. **Deadlock resolution** (:class:`~mjswarm.planning.deadlock.Deadlocks`): a drone far
   from where it flies to that gets no closer for ``stuck_time`` side-steps to its right;
   a parked drone beside it gives way.
5. Then as the paper's planner: the field on every reference (the other drones; the
   obstacle surfaces only with ``obstacle_field``), speed and acceleration limits,
   references tied to the drones (:class:`~mjswarm.planning.planner.MissionPlanner`).
   The distance to the obstacles is kept by **the safety filter**
   (:mod:`mjswarm.planning.safety`, on by default under this planner): its rows bound
   the acceleration the controller commands. The guide's passage grid keeps the
   filter's margin, so that the filter lets a drone fly the way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.kernels import filing as filing_kernels
from mjswarm.planning.deadlock import Deadlocks
from mjswarm.planning.filing import LeaderTrack
from mjswarm.planning.fitting import FormationFit
from mjswarm.planning.guide import GuideGrid, GuidePath
from mjswarm.planning.networked import LEADER_HORIZON
from mjswarm.planning.paths import Path
from mjswarm.planning.planner import MissionPlanner, PaperSettings
from mjswarm.planning.received import LostLeader, Received, check_planner_network, predict
from mjswarm.planning.settings import GuidedSettings
from mjswarm.planning.slots import (
    assigned_ranks,
    assigned_slots,
    filing_ranks,
    slot_positions,
    turned_offsets,
)
from mjswarm.planning.ways import Ways
from mjswarm.state import DroneState, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["GuidedPlanner", "drawn_to"]

#: how often [s] the planner looks again at which slots fit and which followers see theirs
#: (the free space about the formation changes slowly at flight speeds; the scale and the
#: slots move every tick)
CHECK_PERIOD = 0.05
#: guards a division by a distance of zero [m]
_TINY = 1e-9
#: a guided message over the network: the reference's position and velocity [m, m/s]; the
#: leader's also its yaw [rad] and yaw rate [rad/s], the formation's scale, filing (0/1)
#: and arrived (0/1)
MESSAGE_DIM = 11
#: a flag sent as 0 or 1 reads true above this
_FLAG = 0.5
#: a trail point recorded up to this long [s] after a message's stamp was in the message
#: (the two times are the same tick's, up to rounding)
_STAMP_TOLERANCE = 1e-9
#: the guide's grid covers an endless leader path over its first this many seconds
ENDLESS_PATH = 600.0
#: ... and a path of no duration over this long [s]
SHORTEST_PATH = 1.0
#: the points of the leader's path the grid's crop is made to hold
PATH_SAMPLES = 200


class GuidedPlanner(MissionPlanner):
    """References from a global guide, an adaptive formation and the paper's field.

    Args:
        settings: the paper planner's settings (formation, gains, field, leader path).
        guided: the guide's, the formation's and the deadlock resolution's settings.
        obstacles: the world's obstacles (shape, orientation, motion), as the mission has them.
        lower, upper: ``(3,)`` the arena's corners [m].
        airframe: gives the collision radius.
        dt: control period [s].
        filter_margin: the safety filter's obstacle margin [m] when it runs (None when
            not): the way out of a pocket is looked for with this clearance, so that
            the filter lets the drone fly it.
        reassign: whether the followers may take each other's slots as the formation
            forms again after a file (False where the mission says which drone ends
            where, as a swap does).

    Attributes:
        ways: the guide (the leader's way, the followers' own ways).
        fit: the formation's fitting (its scale, whether it files).
        track: the leader's track and the file on it.
        deadlock: the stuck drones and their side-steps.
        on_track: ``(N,)`` bool, the followers that fly the leader's track this tick.
    """

    def __init__(
        self,
        settings: PaperSettings,
        guided: GuidedSettings,
        *,
        obstacles: Sequence[Any],
        lower: np.ndarray,
        upper: np.ndarray,
        airframe: Airframe,
        dt: float,
        filter_margin: float | None = None,
        reassign: bool = True,
    ) -> None:
        super().__init__(settings, airframe=airframe, dt=dt)
        self.guided = guided
        self.reassign = reassign
        self.filter_margin = filter_margin
        self.obstacles = tuple(obstacles)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        offsets = np.asarray(settings.offsets, dtype=np.float64)
        self._offsets = offsets - offsets[self.leader]
        #: ``(N,)`` whose formation slot each drone flies to (its own until the followers
        #: take each other's as the formation forms again after a file), and since when:
        #: ``(time [s], slot_of)`` at every change since the reset (an election gives
        #: every drone its own again)
        self.slot_of = np.arange(self.n)
        self.slot_log: list[tuple[float, np.ndarray]] = []
        self.ways = Ways(
            self.obstacles, self.lower, self.upper, settings=guided,
            drone_radius=self.drone_radius, filter_margin=filter_margin,
            min_altitude=self.settings.min_altitude,
        )  # fmt: skip
        self.fit = FormationFit(
            self._offsets, self.leader, drone_radius=self.drone_radius,
            margin=self.settings.margin, min_scale=guided.min_scale,
            grow_rate=guided.grow_rate, dt=dt,
        )  # fmt: skip
        self.track = LeaderTrack(
            filing_ranks(self._offsets, self.leader), file_spacing=guided.file_spacing
        )
        self.deadlock = Deadlocks(
            stuck_time=guided.stuck_time,
            stuck_progress=guided.stuck_progress,
            side_step=guided.side_step,
        )
        self._received = self._over_network(settings)
        self._initial = np.zeros((self.n, MESSAGE_DIM))  # every drone's start, known to all
        #: ``elect``: the drone elected this tick (it leads from the next), the leaders
        #: it replaced (out of the file and of their own ways: they hover where they failed)
        self._elect: int | None = None
        self._replaced = np.zeros(self.n, dtype=bool)

    # ------------------------------------------------------------------ the parts' state
    @property
    def grid(self) -> GuideGrid | None:
        """The guide's grid (None before the reset)."""
        return self.ways.grid

    @property
    def path_(self) -> GuidePath | None:
        """The leader's way (None before the reset)."""
        return self.ways.path

    @property
    def scale(self) -> float:
        """The formation's scale now."""
        return self.fit.scale

    @property
    def filing(self) -> bool:
        """Whether the formation files."""
        return self.fit.filing

    @property
    def deadlocks(self) -> int:
        """How many times a drone was found stuck since the reset."""
        return self.deadlock.count

    @property
    def replans(self) -> int:
        """How many guide paths were planned since the reset (the leader's and the
        followers' own)."""
        return self.ways.replans

    # ------------------------------------------------------------------ reset
    def reset(self, state: DroneState, world: WorldState) -> None:
        super().reset(state, world)
        self.slot_log.clear()
        self._own_slots()
        self.track.ranks = filing_ranks(self._offsets, self.leader)
        goal, _, _, _ = self._leader_goal(world)
        self.ways.reset(*self._crop(state, world, goal))
        self.fit.reset()
        self.track.reset(state.pos[self.leader], world.time)
        self.deadlock.reset(state.pos, world.time)
        self.on_track = np.zeros(self.n, dtype=bool)
        self._tick = 0
        self._check_every = max(1, int(round(CHECK_PERIOD / self.dt)))
        self._blocked = np.zeros(self.n - 1, dtype=bool)
        self._others_of: tuple[int, np.ndarray] | None = None  # _others' last answer
        self._recheck = False
        self._elect = None
        self._replaced[:] = False
        self._reset_network(state, world)
        self._plan(world, goal)

    def _crop(
        self, state: DroneState, world: WorldState, goal: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The guide's floor plan ``lo``, ``hi`` ``(2,)`` [m]: the starts, the goal and the
        leader's path with ``crop`` plus the formation's extent about them (the whole
        formation about any point of the way), within the arena; a moving target: the
        whole arena."""
        pts = [state.pos[:, :2], np.asarray(goal, dtype=np.float64)[None, :2]]
        if isinstance(self.path, Path):
            end = self.path.duration if np.isfinite(self.path.duration) else ENDLESS_PATH
            times = np.linspace(0.0, max(end, SHORTEST_PATH), PATH_SAMPLES)
            pts.append(np.array([np.asarray(self.path.sample(t).pos)[:2] for t in times]))
        pts_all = np.concatenate(pts)
        margin = self.guided.crop + float(
            np.linalg.norm(self._offsets[:, :2], axis=1).max(initial=0.0)
        )
        lo = np.maximum(self.lower[:2], pts_all.min(axis=0) - margin)
        hi = np.minimum(self.upper[:2], pts_all.max(axis=0) + margin)
        if self._target_moves(world):
            lo, hi = self.lower[:2], self.upper[:2]
        return lo, hi

    def _target_moves(self, world: WorldState) -> bool:
        """Whether the leader flies to a target that moves (no path)."""
        return not isinstance(self.path, Path) and bool(np.any(np.asarray(world.target_vel) != 0.0))

    def _plan(self, world: WorldState, goal: np.ndarray) -> None:
        """The leader's way from its reference to ``goal`` ``(3,)`` [m]; a way may open
        later where the leader's path or the target moves."""
        moves = isinstance(self.path, Path) or self._target_moves(world)
        self.ways.plan(self.ref_pos[self.leader], goal, world, goal_moves=moves)

    def _surface_gradient(self, state: DroneState, world: WorldState) -> np.ndarray | None:
        if not self.guided.obstacle_field:
            return None
        return super()._surface_gradient(state, world)

    @property
    def sensing_range(self) -> float:
        """The field's reach where it acts on the obstacles (``obstacle_field``), else 0:
        the guide measures the obstacles itself, and the safety filter asks for its own
        range."""
        return super().sensing_range if self.guided.obstacle_field else 0.0

    # ------------------------------------------------------------------ the tick
    def _goals(
        self, state: DroneState, world: WorldState
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        goal_pos, goal_vel, yaw, yaw_rate = self._leader_goal(world)
        goal_pos = np.asarray(goal_pos, dtype=np.float64)
        if self._elect is not None:  # elected last tick: it leads from now on
            self._take_lead(self._elect, state, world, goal_pos, yaw, yaw_rate)
        lead, ref, ways = self.leader, self.ref_pos, self.ways
        # who is stuck (by where each flew to last tick); the leader's way
        stuck = self.deadlock.stuck(state.pos, world.time)
        if ways.needs_plan(world.time, goal_pos, stuck=bool(stuck[lead])):
            self._plan(world, goal_pos)
        assert ways.grid is not None
        goals = np.empty((self.n, 3))
        vels = np.empty((self.n, 3))
        # the leader's carrot in its sight and the formation's fit, looked at every
        # CHECK_PERIOD
        check = self._tick % self._check_every == 0 or self._recheck
        self._recheck = False
        self._tick += 1
        goals[lead], vels[lead], arrived = ways.leader_goal(
            ref[lead], goal_pos, goal_vel, speed=self.leader_speed, at=state.pos[lead],
            look=check,
        )  # fmt: skip
        self.track.record(state.pos[lead], world.time)  # where the leader flew (the filter let it)
        # the slots at the fit's scale
        turned = turned_offsets(self._offsets, yaw)
        was_filing = self.fit.filing
        # the leader at its goal: the slots need not be in its sight (each follower that
        # cannot fly straight to its slot takes a way of its own)
        self.fit.update(ways.grid, ref[lead], turned, world.time, check=check, seen=not arrived)
        # (where the leader's word does not reach every follower at once, each keeps its
        # place and slot)
        if self.fit.filing and not was_filing:
            if self._decided_for_all():
                self._assign_file(state.pos, ref[lead])
        elif self.reassign and was_filing and not self.fit.filing and self._decided_for_all():
            self._assign_slots(state.pos, ref[lead], yaw, world.time)
            turned = turned_offsets(self._offsets, yaw)
        slots = slot_positions(ref[lead], turned, self.fit.scale)
        heard = self._hear(state, world, yaw, yaw_rate, arrived)
        slots, own = self._followers(state, world, goals, vels, slots, arrived, heard, check)
        self.deadlock.resolve(goals, ref, state.pos, world.time)
        # stuck or not is judged by where a drone flies to: on a way of its own, its slot
        # or the track point the way leads back to (not the carrot just ahead of it)
        dest = goals.copy()
        dest[own] = slots[own]
        last = self.track.last
        if last is not None:
            dest[last[0]] = last[3]
        self.deadlock.dest = dest
        return goals, vels, yaw, yaw_rate

    def _followers(
        self,
        state: DroneState,
        world: WorldState,
        goals: np.ndarray,
        vels: np.ndarray,
        slots: np.ndarray,
        arrived: bool,
        heard: _Heard | None,
        check: bool,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The followers' goals and goal velocities, written into ``goals`` and ``vels``
        ``(N, 3)`` [m, m/s]: each its slot ``slots`` ``(N, 3)`` [m] at the leader's
        velocity; one that cannot fly straight to it with the guide's clearance (looked
        at with ``check``; every one while the formation files) the leader's track, or
        once the leader ``arrived`` (whether the formation files or not) a guide path of
        its own to its slot. Over the network (``heard``) each follower goes by the
        leader's last message it holds.

        Returns:
            the slots ``(N, 3)`` [m] the followers went by, and the followers on a way of
            their own to their slots (indices).
        """
        lead, grid = self.leader, self.ways.grid
        assert grid is not None
        followers = self._others(lead)
        lead_vel = self.ref_vel[lead]  # (3,) for every follower
        filing = np.full(self.n, self.fit.filing)
        own_way = np.full(self.n, arrived)
        if heard is not None:  # each follower from the leader's last message
            slots, filing, own_way = heard.slots, heard.filing, heard.arrived
            lead_vel = heard.vel[followers]
        if check:
            self._blocked = ~grid.segments_free(
                state.pos[followers], slots[followers], margin=self.guided.clearance
            )
        # the leader at its goal: the file no longer leads anywhere (a follower held on
        # the track behind a leader that waits among obstacles would wait there too)
        filed = filing[followers] & ~own_way[followers]
        blocked = (self._blocked | filed) & ~self._replaced[followers]
        self.on_track = np.zeros(self.n, dtype=bool)
        self.on_track[followers[blocked]] = True
        goals[followers] = slots[followers]
        vels[followers] = lead_vel
        if heard is not None and self.loss is not None:  # failures, a leader lost
            lost = LostLeader.of(heard.held, heard.age, lead, heard.held_slots)
            self._elect = lost.goals(self.loss, world.time, goals, vels, self.ref_pos)
        # the leader at its goal: the file behind it no longer moves, and each follower
        # that cannot fly straight to its slot takes a guide path to it (``own``), drawn
        # to the path's carrot (:func:`drawn_to`: the carrot stays put)
        own = followers[blocked & own_way[followers]]
        who = followers[blocked & ~own_way[followers]]
        if own.size:
            self.track.forget()
            for i in own:
                goals[i] = self.ways.own_way(int(i), state.pos[i], slots[i], world.time, to="slot")
            vels[own] = self._toward(goals[own], own)
        if not who.size:
            self.track.forget()
            return slots, own
        last = self.track.last
        if check or last is None or not np.array_equal(last[0], who):
            self.track.goals(
                state.pos, self.ref_pos[lead], who, world.time, grid=grid,
                own_way=self.ways.own_way,
                heard=None if heard is None else (heard.pos, heard.points),
            )  # fmt: skip
        last = self.track.last
        assert last is not None
        goals[who] = last[1]
        # a goal that stays put (a track point further back, the carrot of a way of its
        # own) does not have the leader's velocity, which would draw the reference past
        # it, held a lead away beyond an obstacle while the drone waits at the obstacle.
        # Forward along the track it draws the follower to it (:func:`drawn_to`); back
        # along it (a follower ahead of its place) the follower is left to the field: one
        # drawn back at the leader's speed met the leader head-on in a door's mouth, and
        # the formation hovered there
        still = who[~last[2]]
        if still.size:  # the goals' and the followers' track lengths, in one pass
            behind = self.track.behind_at(self.ref_pos[lead], goals[still], state.pos[still])
            ahead = behind[: still.size] < behind[still.size :]
            vels[still[~ahead]] = 0.0
            still = still[ahead]
            vels[still] = self._toward(goals[still], still)
        return slots, own

    def _others(self, lead: int) -> np.ndarray:
        """``(N - 1,)`` the drones but ``lead`` (indices, ascending; kept while it leads)."""
        if self._others_of is None or self._others_of[0] != lead:
            self._others_of = (lead, np.flatnonzero(np.arange(self.n) != lead))
        return self._others_of[1]

    def _toward(self, goals: np.ndarray, who: np.ndarray) -> np.ndarray:
        """:func:`drawn_to` from the references of followers ``who`` to their ``goals``."""
        return drawn_to(self.ref_pos[who], goals, self.leader_speed, self.guided.lookahead)

    def _assign_file(self, pos: np.ndarray, leader: np.ndarray) -> None:
        """The formation starts to file: each follower's place in the file is the one
        nearest where it is (:func:`~mjswarm.planning.slots.assigned_ranks`), the places
        ``k file_spacing`` of track behind the leader's reference ``leader`` ``(3,)``
        [m]. A drone held where it failed keeps out of the file."""
        followers = np.flatnonzero((np.arange(self.n) != self.leader) & ~self._replaced)
        places = self.track.places(leader, followers.size)
        ranks = assigned_ranks(pos, places, followers)
        ranks[self._replaced] = self.track.ranks[self._replaced]
        self.track.ranks = ranks

    def _assign_slots(self, pos: np.ndarray, leader: np.ndarray, yaw: float, time: float) -> None:
        """The file is over (the formation forms again): each follower takes the slot
        that the assignment of least total squared way length gives it
        (:func:`~mjswarm.planning.slots.assigned_slots`), the ways the guide's
        (:meth:`~mjswarm.planning.ways.Ways.distances`) from the followers' positions
        ``pos`` ``(N, 3)`` [m] to the slots about the leader's reference ``leader``
        ``(3,)`` [m] at the heading ``yaw`` [rad], at ``time`` [s]. A drone held where it
        failed keeps its slot. :attr:`slot_of` says whose slot each drone flies to, and
        :attr:`slot_log` when it changed."""
        followers = np.flatnonzero((np.arange(self.n) != self.leader) & ~self._replaced)
        if followers.size < 2:
            return
        slots = slot_positions(leader, turned_offsets(self._offsets, yaw), self.fit.scale)
        take = assigned_slots(self.ways.distances(pos[followers], slots[followers]))
        if np.array_equal(take, np.arange(followers.size)):
            return
        src = followers[take]
        self._offsets[followers] = self._offsets[src]
        self.slot_of[followers] = self.slot_of[src]
        self.slot_log.append((time, self.slot_of.copy()))
        self.fit.offsets = self._offsets
        self.ways.forget_own_ways()
        self._recheck = True

    # ---------------------------------------------------------------- election
    def _take_lead(
        self,
        leader: int,
        state: DroneState,
        world: WorldState,
        goal: np.ndarray,
        yaw: float,
        yaw_rate: float,
    ) -> None:
        """``leader``, elected at the last tick (``elect``), leads from now: the leader's
        track starts at it, its way to ``goal`` ``(3,)`` [m] is planned from its reference,
        the followers' slots are looked at again, and its message of now (its reference,
        the heading ``yaw`` [rad] and ``yaw_rate`` [rad/s], the formation's scale and file)
        is known to all until its first as leader reaches them."""
        self._elect = None
        # a failed leader leaves the file and the followers' ways (it hovers where it
        # failed); one replaced while alive (silent: out of range, out of sight) follows
        assert self.loss is not None  # an election comes from the leader-loss policy
        self._replaced[self.leader] = self.loss.failed[self.leader]
        traded = not np.array_equal(self.slot_of, np.arange(self.n))
        self._new_leader(leader)  # every drone its own slot again
        if traded:
            self.slot_log.append((world.time, self.slot_of.copy()))
        self.track.reset(state.pos[leader], world.time)
        self._plan(world, goal)
        self._recheck = True
        if self._received is not None:
            now = np.zeros(MESSAGE_DIM)
            now[:3], now[3:6] = self.ref_pos[leader], self.ref_vel[leader]
            now[6:10] = yaw, yaw_rate, self.fit.scale, float(self.fit.filing)
            # a follower that does not listen to the new leader slots about this state
            self._initial[leader] = now
            self._received.elect(leader, time=world.time, state=now)

    def _new_leader(self, leader: int) -> None:
        """``leader`` leads (an election, or the mission's leader again at a reset): the
        formation's offsets less its own, the file's ranks behind it."""
        super()._new_leader(leader)
        self._replaced[leader] = False
        self.fit.leader = leader
        self._own_slots()
        self.track = LeaderTrack(
            filing_ranks(self._offsets, leader), file_spacing=self.guided.file_spacing
        )

    def _own_slots(self) -> None:
        """Every drone flies to its own slot of the formation (the offsets less the
        leader's)."""
        offsets = np.asarray(self.config.offsets, dtype=np.float64)
        self._offsets = offsets - offsets[self.leader]
        self.slot_of = np.arange(self.n)
        self.fit.offsets = self._offsets

    # ---------------------------------------------------------------- network
    def _over_network(self, settings: PaperSettings) -> Received | None:
        """What the followers hear of the leader, over a network that is not ideal (None:
        the ideal network, today's shared information)."""
        if self.network is None:
            return None
        check_planner_network(settings.network, "guided")
        # self.loss (MissionPlanner's): the failures, hold, land and elect (_take_lead)
        return Received(
            settings.network, self.n, dim=MESSAGE_DIM, leader=self.leader, seed=settings.seed
        )

    def _decided_for_all(self) -> bool:
        """Whether what the leader decides for the followers (their places in the file,
        their slots) reaches every follower at the tick it decides, from what it knows
        of them then: on shared information, and on a network that is ideal with a
        fixed graph on which the leader and every follower hear each other. Elsewhere
        the followers keep the formation's order."""
        if self._received is None:
            return True
        if not self.config.network.fixed_ideal:
            return False
        network = self._received.network
        assert network is not None  # made at the reset
        adj = network.adjacency > 0
        lead = self.leader
        others = np.arange(self.n) != lead
        return bool(adj[others, lead].all() and adj[lead, others].all())

    def _reset_network(self, state: DroneState, world: WorldState) -> None:
        """The network starts over; every drone knows the others' start (at rest, the
        formation at full scale)."""
        if self._received is None:
            return
        initial = self._initial
        initial[:] = 0.0
        initial[:, :3] = state.pos
        initial[:, 6], initial[:, 8] = self.yaw0, 1.0
        self._received.reset(initial, world.time, leader=self.leader, sight=world.sight)
        self.network = self._received.network

    def _hear(
        self, state: DroneState, world: WorldState, yaw: float, yaw_rate: float, arrived: bool
    ) -> _Heard | None:
        """Every drone sends its message (the leader's decisions of this tick included);
        what each follower makes of the leader's last one it holds (None: ideal network).

        The leader's reference and yaw are predicted by the message's age at its
        velocity and yaw rate (:func:`~mjswarm.planning.received.predict`); the track
        is the leader's up to the message's stamp.
        """
        if self._received is None:
            return None
        lead = self.leader
        msg = np.zeros((self.n, MESSAGE_DIM))
        msg[:, :3], msg[:, 3:6] = self.ref_pos, self.ref_vel
        msg[lead, 6:] = yaw, yaw_rate, self.fit.scale, float(self.fit.filing), float(arrived)
        held, ages = self._received.exchange(world.time, msg, state.pos)
        got, age = held[:, lead].copy(), ages[:, lead].copy()
        unheard = np.isnan(got[:, 0])  # not listening to the leader: its start, at rest
        got[unheard], age[unheard] = self._initial[lead], 0.0
        pos = predict(got[:, :3], got[:, 3:6], age)
        heading = got[:, 6] + got[:, 7] * np.minimum(age, LEADER_HORIZON)
        stamp = world.time - age
        return _Heard(
            pos=pos,
            vel=got[:, 3:6],
            slots=pos + got[:, 8:9] * self._turned(heading),
            filing=got[:, 9] > _FLAG,
            arrived=got[:, 10] > _FLAG,
            points=self.track.points_before(stamp, _STAMP_TOLERANCE),
            held=held,
            age=ages,
            held_slots=got[:, :3] + got[:, 8:9] * self._turned(got[:, 6]),
        )

    def _turned(self, heading: np.ndarray) -> np.ndarray:
        """``(N, 3)`` each drone's slot offset turned by ``heading`` ``(N,)`` [rad]."""
        c, s = np.cos(heading), np.sin(heading)
        off = self._offsets
        return np.column_stack(
            [c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1], off[:, 2]]
        )


@dataclass(frozen=True)
class _Heard:
    """What each drone makes of the leader's last message it holds (rows: receivers).

    Attributes:
        pos, vel: ``(N, 3)`` the leader's reference predicted to now [m], its velocity [m/s].
        slots: ``(N, 3)`` each drone's slot about it, at the heard scale and heading [m].
        filing, arrived: ``(N,)`` bool, the leader's word: the formation files; the
            leader is at its goal.
        points: ``(N,)`` how many points of the leader's trail the message carried.
        held, age: what every drone holds of every other, ``(N, N, D)``, and how old it
            is, ``(N, N)`` [s] (:meth:`~mjswarm.planning.received.Received.exchange`).
        held_slots: ``(N, 3)`` each drone's slot about the leader's message, not carried
            forward (where ``hold`` holds it) [m].
    """

    pos: np.ndarray
    vel: np.ndarray
    slots: np.ndarray
    filing: np.ndarray
    arrived: np.ndarray
    points: np.ndarray
    held: np.ndarray
    age: np.ndarray
    held_slots: np.ndarray


def drawn_to(ref: np.ndarray, goals: np.ndarray, speed: float, reach: float) -> np.ndarray:
    """``(W, 3)`` [m/s] the goal velocities that draw references ``ref`` ``(W, 3)`` [m] to
    goals that stay put, ``goals`` ``(W, 3)`` [m] (a point in a follower's sight on its
    way to where it belongs): pointing at the goal, ``speed`` [m/s] at most, and within
    ``reach`` [m] of it in proportion to the distance left, so that the reference slows
    to the goal and does not overshoot it.

    With the field's attraction alone (``k_att`` times the metre or so to such a point)
    a follower made a third of the leader's speed and trailed ever further behind it.
    """
    out: np.ndarray = filing_kernels.drawn_to(
        np.asarray(ref, dtype=np.float64).reshape(-1, 3),
        np.asarray(goals, dtype=np.float64).reshape(-1, 3),
        float(speed), float(reach), _TINY,
    )  # fmt: skip
    return out
