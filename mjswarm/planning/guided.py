"""The guided planner: a global guide, a formation that adapts, deadlock handling.

Per control tick, for all drones at once (pure NumPy and SciPy, no MuJoCo):

1. **Guide** (:class:`~mjswarm.planning.guide.GuideGrid`): a path for the
   leader from where its reference is to its goal (the target, or the current
   point of its path), around the obstacles as they are, on a grid at the
   formation's altitude. Planned at the start; re-planned at ``replan_hz`` while
   obstacles move, the goal moves, or the leader makes no progress. Where the
   guide's grid has no way to the goal, the way is planned on the passage grid
   (:meth:`GuidedPlanner._passage`: inflated by the drone's radius plus the safety
   filter's margin, on cells of ``passage_resolution``), on which every gap the drone
   fits through with a cell to spare is free; where that has none either, on a passage
   grid over the whole arena. Where nothing moves (obstacles, target, path) and that
   grid has no way either, there is none the drones fit through at the flight altitude:
   the planner raises :class:`~mjswarm.errors.NoPassageError`, and the run ends with
   it instead of hovering at the clutter. The leader is drawn to the point
   ``lookahead`` along the path, at the leader's speed.
2. **Formation that adapts**: the followers' slots are the formation's offsets in
   the leader's yaw frame about the leader's reference, scaled down (to
   ``min_scale`` at least) until every slot is in free space and in line of sight
   of the leader. Where no scale fits, the followers file in a line along the
   track the leader flew (its positions, which the safety filter let it reach),
   ``file_spacing`` apart, the most forward slot first; a follower whose goal is a
   track point that stays put (further back than its place in the file) is not
   given the leader's velocity. The formation grows back at ``grow_rate`` in the
   open. Once the leader is at its goal the file stops moving: a follower that
   cannot fly straight to its slot then takes a guide path of its own to it.
3. **Deadlock handling**: a drone far from where it flies to (its goal; on a way of
   its own, its slot or the track point the way leads back to) that gets no closer
   for ``stuck_time`` side-steps: its goal moves ``side_step`` to its right for a
   while. Every drone turns the same way, so
   symmetric crossings unlock. A drone parked at its goal within ``YIELD_REACH`` of
   a side-stepping one gives way: its goal steps ``side_step`` away from it (a
   follower parked in a gap's mouth otherwise holds the next one in the gap).
4. Then as the paper's planner: the field on every reference (the other drones;
   the obstacle surfaces only with ``obstacle_field``), speed and acceleration
   limits, references tied to the drones
   (:class:`~mjswarm.planning.planner.MissionPlanner`). The distance to the
   obstacles is kept by the safety filter (:mod:`mjswarm.planning.safety`, on by
   default under this planner).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import NoPassageError
from mjswarm.planning.guide import MAX_CELLS, GuideGrid, GuidePath
from mjswarm.planning.networked import LEADER_HORIZON
from mjswarm.planning.paths import Path
from mjswarm.planning.planner import MissionPlanner, PaperSettings
from mjswarm.planning.received import LostLeader, Received, check_planner_network, predict
from mjswarm.planning.settings import GuidedSettings
from mjswarm.state import DroneState, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["GuidedPlanner"]

logger = logging.getLogger(__name__)

_SCALES = (1.0, 0.85, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)
#: how often [s] the planner looks again at which slots fit and which followers see theirs
CHECK_PERIOD = 0.05
#: how far [m] a follower looks for the leader's track before it plans its own way back
SIGHT = 12.0
#: the passage grid's cell in safety-filter margins (``passage_resolution`` left out):
#: every gap ``2 radius + 2.5 margin`` wide is free on it (1.45 m for the paper
#: airframe; a 1.5 m gap leaves the drone's centre 0.2 m with the margin kept)
PASSAGE_CELL_MARGINS = 0.5
#: a drone parked at its goal within this distance [m] of a stuck one gives way
YIELD_REACH = 2.0
#: a follower on a path of its own aims this far along it, in lookaheads: the farthest seen
OWN_WAY_CARROTS = np.array([1.0, 0.5, 0.25])
#: a guided message over the network: the reference's position and velocity [m, m/s]; the
#: leader's also its yaw [rad] and yaw rate [rad/s], the formation's scale, filing (0/1)
#: and arrived (0/1)
MESSAGE_DIM = 11


class GuidedPlanner(MissionPlanner):
    """References from a global guide, an adaptive formation and the paper's field.

    Args:
        settings: the paper planner's settings (formation, gains, field, leader path).
        guided: the guide's, the formation's and the deadlock handling's settings.
        obstacles: the world's obstacles (shape, orientation, motion), as the mission has them.
        lower, upper: ``(3,)`` the arena's corners [m].
        airframe: gives the collision radius.
        dt: control period [s].
        filter_margin: the safety filter's obstacle margin [m] when it runs (None when
            not): the way out of a pocket is looked for with this clearance, so that
            the filter lets the drone fly it.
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
    ) -> None:
        super().__init__(settings, airframe=airframe, dt=dt)
        self.guided = guided
        self.filter_margin = filter_margin
        self.obstacles = tuple(obstacles)
        self._moving = np.array([bool(getattr(o, "moving", False)) for o in self.obstacles])
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        offsets = np.asarray(settings.offsets, dtype=np.float64)
        self._offsets = offsets - offsets[self.leader]
        # filing order: the most forward slot first, then the nearest to the axis
        followers = [i for i in range(self.n) if i != self.leader]
        followers.sort(key=lambda i: (-self._offsets[i, 0], abs(self._offsets[i, 1]), i))
        self._rank = np.zeros(self.n)
        for k, i in enumerate(followers):
            self._rank[i] = k + 1
        spacing = _min_spacing(self._offsets)
        floor = (2.0 * self.drone_radius + self.settings.margin) / spacing if spacing else 0.0
        self._scales = tuple(s for s in _SCALES if s >= max(guided.min_scale, floor))
        self.grid: GuideGrid | None = None
        self.path_: GuidePath | None = None
        self._received = self._over_network(settings)

    # ------------------------------------------------------------------ reset
    def reset(self, state: DroneState, world: WorldState) -> None:
        super().reset(state, world)
        g = self.guided
        goal, _, _, _ = self._leader_goal(world)
        pts = [state.pos[:, :2], np.asarray(goal, dtype=np.float64)[None, :2]]
        if isinstance(self.path, Path):
            end = self.path.duration if np.isfinite(self.path.duration) else 600.0
            times = np.linspace(0.0, max(end, 1.0), 200)
            pts.append(np.array([np.asarray(self.path.sample(t).pos)[:2] for t in times]))
        pts_all = np.concatenate(pts)
        # the crop holds the whole formation about any point of the way, too
        margin = g.crop + float(np.linalg.norm(self._offsets[:, :2], axis=1).max(initial=0.0))
        lo = np.maximum(self.lower[:2], pts_all.min(axis=0) - margin)
        hi = np.minimum(self.upper[:2], pts_all.max(axis=0) + margin)
        if not isinstance(self.path, Path) and np.any(np.asarray(world.target_vel) != 0.0):
            lo, hi = self.lower[:2], self.upper[:2]  # a moving target: the whole arena
        self.grid = self._make_grid(lo, hi, g.clearance)
        self.scale = 1.0
        self.filing = False
        self.on_track = np.zeros(self.n, dtype=bool)
        self._file_until = -np.inf
        self._trail = [state.pos[self.leader].copy()]
        self._trail_t = [world.time]  # when each point of the track was flown [s]
        self._last_plan = -np.inf
        self._plan_goal = np.full(3, np.nan)
        self._anchor = state.pos.copy()
        self._anchor_t = np.full(self.n, world.time)
        self._last_goals = state.pos.copy()
        self._dest = state.pos.copy()  # what each drone flies to (its slot on a way of its own)
        self._side_until = np.full(self.n, -np.inf)
        self.deadlocks = 0
        self.replans = 0
        self._tick = 0
        self._check_every = max(1, int(round(CHECK_PERIOD / self.dt)))
        self._fit: float | None = 1.0
        self._blocked = np.zeros(self.n - 1, dtype=bool)
        self._own_paths: dict[tuple[int, str], tuple[GuidePath, float, GuideGrid]] = {}
        self._track: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._passage_grid: GuideGrid | None = None
        self._passage_at = -np.inf  # the plan time the passage grid was measured at
        self._arena_grid: GuideGrid | None = None  # the passage grid over the whole arena
        self._reset_network(state, world)
        self._replan(world, goal)

    def _make_grid(
        self, lo: np.ndarray, hi: np.ndarray, clearance: float, resolution: float | None = None
    ) -> GuideGrid:
        """The guide's grid over the floor plan ``lo`` .. ``hi`` ``(2,)`` [m]."""
        g = self.guided
        return GuideGrid(
            self.obstacles,
            np.array([lo[0], lo[1], self.lower[2]]),
            np.array([hi[0], hi[1], self.upper[2]]),
            inflation=self.drone_radius + clearance,
            resolution=g.resolution if resolution is None else resolution,
            corridor=g.corridor,
            corridor_weight=g.corridor_weight,
            moving_horizon=g.moving_horizon,
        )

    # ------------------------------------------------------------------ guide
    def _replan(self, world: WorldState, goal: np.ndarray) -> None:
        assert self.grid is not None
        altitude = float(np.clip(goal[2], self.settings.min_altitude, self.upper[2]))
        self.grid.update(world.obstacle_pos, world.obstacle_vel, altitude, moving=self._moving)
        self._world_pos, self._world_vel = world.obstacle_pos, world.obstacle_vel
        self._last_plan = world.time
        self.path_ = self.grid.path(self.ref_pos[self.leader], goal)
        if not self.path_.found:
            # no way with the guide's clearance: the passage grid's (every gap the
            # drone fits through with a cell to spare), when it has one
            way = self._passage().path(self.ref_pos[self.leader], goal)
            if not way.found and not self._anything_moves(world):
                way = self._no_passage_unless_in_arena(goal, way)
            if way.found:
                self.path_ = way
        self._plan_goal = np.asarray(goal, dtype=np.float64).copy()
        self.replans += 1

    def _anything_moves(self, world: WorldState) -> bool:
        """Whether a way may open later: an obstacle, the target or the leader's path moves."""
        return bool(
            self._moving.any()
            or isinstance(self.path, Path)
            or np.any(np.asarray(world.target_vel) != 0.0)
        )

    def _no_passage_unless_in_arena(self, goal: np.ndarray, way: GuidePath) -> GuidePath:
        """The leader's way on a passage grid over the whole arena (the guide's grids are
        cropped to the flight's surroundings), or :class:`~mjswarm.errors.NoPassageError`
        where it has none: nothing moves, so none will open.

        Where the arena needs cells coarser than the passage grid's (more than
        ``MAX_CELLS``), a gap the drone fits through might not be free on it: the way not
        found proves nothing: ``way`` (the cropped passage grid's) comes back, and the
        flight goes on as before.
        """
        passage = self._passage()
        lo, hi = self.lower[:2], self.upper[:2]
        res = passage.resolution
        if res < _finest_cell(lo, hi):
            return way
        if self._arena_grid is None:
            self._arena_grid = self._make_grid(lo, hi, passage.inflation - self.drone_radius, res)
        arena = self._arena_grid
        arena.update(self._world_pos, self._world_vel, passage.altitude, moving=self._moving)
        start = self.ref_pos[self.leader]
        way = arena.path(start, goal)
        if not way.found:
            gap = 2.0 * passage.inflation + res
            raise NoPassageError(
                f"guided planner: no way from ({start[0]:.1f}, {start[1]:.1f}) to the goal "
                f"({goal[0]:.1f}, {goal[1]:.1f}) at the flight altitude "
                f"{passage.altitude:.2f} m within the arena that the drones fit through "
                f"(none of its gaps is {gap:.2f} m wide, the drone's size and the safety "
                "margin with a cell to spare); nothing moves, so none will open: the run ends"
            )
        return way

    def _needs_plan(self, world: WorldState, goal: np.ndarray, stuck: bool) -> bool:
        if world.time - self._last_plan < 1.0 / self.guided.replan_hz:
            return False
        moved = np.linalg.norm(goal[:2] - self._plan_goal[:2]) > self.guided.resolution
        return bool(self._moving.any() or moved or stuck or not self.path_.found)  # type: ignore[union-attr]

    def _surface_gradient(self, state: DroneState, world: WorldState) -> np.ndarray | None:
        if not self.guided.obstacle_field:
            return None
        return super()._surface_gradient(state, world)

    # ------------------------------------------------------------------ goals
    def _goals(
        self, state: DroneState, world: WorldState
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        g = self.guided
        lead = self.leader
        goal_pos, goal_vel, yaw, yaw_rate = self._leader_goal(world)
        goal_pos = np.asarray(goal_pos, dtype=np.float64)
        stuck = self._stuck(state, world)
        if self._needs_plan(world, goal_pos, bool(stuck[lead])):
            self._replan(world, goal_pos)
        assert self.path_ is not None and self.grid is not None
        ref = self.ref_pos
        # the leader: the carrot on the guide's path, at the leader's speed
        point, tangent = self.path_.carrot(ref[lead], g.lookahead)
        to_goal = float(np.linalg.norm(goal_pos[:2] - ref[lead, :2]))
        goals = np.empty((self.n, 3))
        vels = np.empty((self.n, 3))
        arrived = bool(self.path_.found and to_goal <= g.lookahead)
        if arrived:
            goals[lead], vels[lead] = goal_pos, goal_vel
        else:
            goals[lead, :2] = point
            goals[lead, 2] = goal_pos[2]
            vels[lead, :2] = tangent * self.leader_speed
            vels[lead, 2] = 0.0
            if np.array_equal(point, self.path_.points[-1]):
                # the carrot is the path's end, the goal: it moves as the goal does (the
                # path's tangent there would hold a leader that overshot it speed / k_att
                # beyond it, 4 m in the city's seed 0)
                vels[lead] = goal_vel
        self._record_trail(state.pos[lead], world.time)  # where the leader flew (the filter let it)
        # the followers: slots scaled to fit, or a file along the leader's track
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        turned = self._offsets @ rot.T
        # what fits is looked at every CHECK_PERIOD seconds (the free space changes
        # slowly at flight speeds); the scale and the slots move every tick
        check = self._tick % self._check_every == 0
        self._tick += 1
        if check:
            self._fit = self._fitting_scale(ref[lead], turned)
        if self._fit is None:
            self._file_until = world.time + 1.0
        self.filing = world.time < self._file_until
        if self._fit is not None:
            self.scale = min(self._fit, self.scale + g.grow_rate * self.dt)
        slots = ref[lead] + self.scale * turned
        lead_vel = np.broadcast_to(self.ref_vel[lead], (self.n, 3))
        filing = np.full(self.n, self.filing)
        own_way = np.full(self.n, arrived and not self.filing)
        heard = self._hear(state, world, yaw, yaw_rate, arrived)
        if heard is not None:  # each follower from the leader's last message
            slots, lead_vel, filing = heard.slots, heard.vel, heard.filing
            own_way = heard.arrived & ~heard.filing
        followers = np.flatnonzero(np.arange(self.n) != lead)
        # a follower that cannot fly straight to its slot with room to spare (all of
        # them while the formation does not fit) follows the leader's track instead
        if check:
            self._blocked = ~self.grid.segments_free(
                state.pos[followers], slots[followers], margin=g.clearance
            )
        blocked = self._blocked | filing[followers]
        self.on_track = np.zeros(self.n, dtype=bool)
        self.on_track[followers[blocked]] = True
        goals[followers] = slots[followers]
        vels[followers] = lead_vel[followers]
        if heard is not None and self.loss is not None:  # failures, a leader lost
            lost = LostLeader.of(heard.held, heard.age, lead, heard.held_slots)
            lost.goals(self.loss, world.time, goals, vels, self.ref_pos)
        # the leader at its goal: the file behind it no longer moves, and each follower
        # that cannot fly straight to its slot takes a guide path to it (``own``)
        own = followers[blocked & own_way[followers]]
        who = followers[blocked & ~own_way[followers]]
        if own.size:
            self._track = None
        for i in own:
            goals[i] = self._own_way(int(i), state.pos[i], slots[i], world.time, to="slot")
        if who.size:
            if check or self._track is None or not np.array_equal(self._track[0], who):
                track = self._track_goals(state, ref[lead], who, world.time, heard)
                self._track = (who, *track)
            goals[who] = self._track[1]
            # a goal that stays put (a track point further back, the carrot of a way of
            # its own) has no velocity: the leader's would draw the reference past it,
            # held a lead away beyond a trunk while the drone waits at the trunk
            vels[who[~self._track[2]]] = 0.0
        else:
            self._track = None
        # deadlocks: a stuck drone's goal steps to its right for a while
        side = world.time < self._side_until
        if side.any():
            away = goals[side] - ref[side]
            right = np.column_stack([away[:, 1], -away[:, 0], np.zeros(int(side.sum()))])
            norm = np.linalg.norm(right, axis=1, keepdims=True)
            goals[side] += g.side_step * right / np.maximum(norm, 1e-9)
            # and a drone parked at its goal beside a stuck one gives way: its goal steps
            # away from the stuck drone (one in a gap's mouth holds the next one in the gap)
            gap = state.pos[:, None, :2] - state.pos[None, side, :2]  # (N, S, 2)
            dist = np.linalg.norm(gap, axis=2)
            parked = np.linalg.norm(goals - state.pos, axis=1) < 1.0
            near = (dist < YIELD_REACH) & (dist > 1e-9) & (parked & ~side)[:, None]
            if near.any():
                push = np.where(near[..., None], gap / np.maximum(dist, 1e-9)[..., None], 0.0)
                step = push.sum(axis=1)
                size = np.linalg.norm(step, axis=1, keepdims=True)
                goals[:, :2] += g.side_step * step / np.maximum(size, 1e-9) * (size > 0)
        self._last_goals = goals
        # stuck or not is judged by where a drone flies to: on a way of its own, its slot
        # (not the carrot just ahead of it)
        self._dest = goals.copy()
        self._dest[own] = slots[own]
        if self._track is not None:  # on a way of its own back to the track: that point
            self._dest[self._track[0]] = self._track[3]
        return goals, vels, yaw, yaw_rate

    def _fitting_scale(self, centre: np.ndarray, turned: np.ndarray) -> float | None:
        """The largest formation scale whose slots are free and seen from ``centre``."""
        assert self.grid is not None
        followers = np.arange(self.n) != self.leader
        if not followers.any():
            return 1.0
        off = turned[followers]
        for scale in self._scales:
            slots = centre + scale * off
            if (self.grid.clearance_at(slots) >= 0.0).all() and self.grid.segments_free(
                np.repeat(centre[None, :2], len(slots), axis=0), slots[:, :2]
            ).all():
                return scale
        return None

    def _record_trail(self, pos: np.ndarray, time: float) -> None:
        if np.linalg.norm(pos - self._trail[-1]) >= 0.25 * self.guided.file_spacing:
            self._trail.append(pos.copy())
            self._trail_t.append(time)
            keep = int(400 / self.guided.file_spacing) + 4 * self.n
            if len(self._trail) > keep:
                del self._trail[: len(self._trail) - keep]
                del self._trail_t[: len(self._trail_t) - keep]

    def _track_goals(
        self,
        state: DroneState,
        leader: np.ndarray,
        who: np.ndarray,
        world_time: float,
        heard: _Heard | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Goals on the leader's track for the followers ``who`` (indices).

        Each follower is drawn to the point of the track nearest the leader that it can
        see, but at least its rank times ``file_spacing`` behind the leader (the file's
        order); one that sees none follows a guide path of its own back to the track.
        Over the network (``heard``) each follower's track is the leader's as it heard it.

        Returns:
            the goals ``(len(who), 3)``; which of them keep their distance behind the
            leader (moving with it, the others stay where they are on the track or are a
            carrot of the follower's own way); and where each flies to ``(len(who), 3)``:
            its goal, or on a way of its own the track point the way leads to (what
            its deadlock is judged by: the carrot is always near).
        """
        assert self.grid is not None
        shared = self._track_of(leader, len(self._trail)) if heard is None else None
        out = np.empty((who.size, 3))
        moving = np.zeros(who.size, dtype=bool)
        dest = np.empty((who.size, 3))
        for k, i in enumerate(who):
            if shared is not None:
                trail, seg, behind = shared
            else:
                assert heard is not None
                trail, seg, behind = self._track_of(heard.pos[i], int(heard.points[i]))
            want = self._rank[i] * self.guided.file_spacing
            cand = np.flatnonzero(behind >= want)
            if cand.size == 0:
                out[k] = dest[k] = trail[-1]
                continue
            # only the track within sight's reach is looked at (a few metres of it)
            gap = trail[cand, :2] - state.pos[i, :2]
            near = cand[np.einsum("ij,ij->i", gap, gap) <= SIGHT**2]
            if near.size == 0:
                out[k] = self._own_way(i, state.pos[i], trail[cand[0]], world_time)
                dest[k] = trail[cand[0]]
                continue
            cand = near
            seen = self.grid.segments_free(
                np.repeat(state.pos[i][None, :2], cand.size, axis=0), trail[cand, :2]
            )
            if not seen.any():
                # lost the track (pushed aside, or behind a trunk): a path of its own
                out[k] = self._own_way(i, state.pos[i], trail[cand[0]], world_time)
                dest[k] = trail[cand[0]]
                continue
            j = int(cand[np.argmax(seen)])  # the first seen, i.e. the nearest the leader
            far_back = behind[j] > want + self.guided.file_spacing
            if far_back and np.linalg.norm(trail[j, :2] - state.pos[i, :2]) < 0.5 * (
                self.guided.file_spacing
            ):
                # the only track point it sees is where it is: it would wait there
                out[k] = self._own_way(i, state.pos[i], trail[cand[0]], world_time)
                dest[k] = trail[cand[0]]
                continue
            # on the file's spacing: between the track points about it
            out[k] = trail[j]
            moving[k] = behind[j] <= want  # exactly at its place in the file
            if j > 0 and behind[j] > want:
                f = (behind[j] - want) / max(seg[j - 1], 1e-9)
                if f <= 1.0 and self.grid.segment_free(state.pos[i], trail[j - 1]):
                    out[k] = trail[j] + f * (trail[j - 1] - trail[j])
                    moving[k] = True
            dest[k] = out[k]
        return out, moving, dest

    def _track_of(
        self, leader: np.ndarray, points: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The track ``(P, 3)`` [m] from ``leader`` back over the first ``points`` points
        of the trail, the lengths of its segments ``(P - 1,)`` and the track length behind
        the leader at each point ``(P,)`` [m]."""
        trail = np.array([leader, *self._trail[:points][::-1]])  # the leader first, then back
        seg = np.linalg.norm(np.diff(trail, axis=0), axis=1)
        return trail, seg, np.concatenate([[0.0], np.cumsum(seg)])

    def _passage(self) -> GuideGrid:
        """The passage grid (``passage_resolution``), made when first needed and measured
        again when the world has moved since.

        With the safety filter its inflation is the drone's collision radius plus the
        filter's obstacle margin: a way the filter lets the drone fly is free on it, and
        every gap ``2 (radius + margin) + cell`` wide has a free cell across it. Without
        the filter, a tenth of the guide's clearance beyond the radius.
        """
        assert self.grid is not None
        grid = self.grid
        if self._passage_grid is None:
            g = self.guided
            lo = grid.origin - 0.5 * grid.resolution
            hi = lo + np.array(grid.shape) * grid.resolution
            if self.filter_margin is None:
                clearance = 0.1 * g.clearance
                res = g.resolution if g.passage_resolution is None else g.passage_resolution
            else:
                clearance = self.filter_margin
                res = (
                    PASSAGE_CELL_MARGINS * self.filter_margin
                    if g.passage_resolution is None
                    else g.passage_resolution
                )
            # within the grid's limit (a tiny airframe in a large arena): coarser cells
            floor = _finest_cell(lo, hi)
            if res < floor:
                logger.warning(
                    "guided planner: passage grid at %.3g m, not %.3g m (at most %d cells): "
                    "gaps narrower than %.3g m are not found",
                    floor, res, MAX_CELLS, 2 * (self.drone_radius + clearance) + floor,
                )  # fmt: skip
                res = 1.01 * floor
            self._passage_grid = self._make_grid(lo, hi, clearance, res)
        passage = self._passage_grid
        if passage.altitude != grid.altitude or self._passage_at != self._last_plan:
            passage.update(self._world_pos, self._world_vel, grid.altitude, moving=self._moving)
            self._passage_at = self._last_plan
        return passage

    def _own_way(
        self, i: int, pos: np.ndarray, goal: np.ndarray, now: float, to: str = "track"
    ) -> np.ndarray:
        """The carrot of follower ``i``'s own guide path to ``goal``, re-planned each second.

        ``to`` names what the goal is (``track`` or ``slot``): each has its own path.
        """
        assert self.grid is not None
        key = (i, to)
        path, when, grid = self._own_paths.get(key, (None, -np.inf, self.grid))
        if path is None or now - when >= 1.0:
            grid = self.grid
            path = grid.path(pos, goal)
            if not path.found:
                # pushed into a pocket whose ways out are narrower than the guide's
                # clearance: look again on the passage grid
                grid = self._passage()
                path = grid.path(pos, goal)
            self._own_paths[key] = (path, now, grid)
            self.replans += 1
        # the farthest of a few carrots that the drone sees: one beyond a corner would
        # pull it straight at the obstacle the path goes round
        ahead = self.guided.lookahead * OWN_WAY_CARROTS
        points = np.array([path.carrot(pos, a)[0] for a in ahead])
        seen = grid.segments_free(np.repeat(pos[None, :2], len(points), axis=0), points)
        point = points[int(np.argmax(seen))] if seen.any() else points[-1]
        return np.array([point[0], point[1], goal[2]])

    def _stuck(self, state: DroneState, world: WorldState) -> np.ndarray:
        """Drones that moved less than ``stuck_progress`` in ``stuck_time``, far from their goals.

        A stuck drone side-steps for ``stuck_time`` (see the module docstring).
        """
        g = self.guided
        moved = np.linalg.norm(state.pos - self._anchor, axis=1) > g.stuck_progress
        self._anchor[moved] = state.pos[moved]
        self._anchor_t[moved] = world.time
        far = np.linalg.norm(self._dest - state.pos, axis=1) > 1.0
        stuck = far & (world.time - self._anchor_t > g.stuck_time)
        if stuck.any():
            self._side_until[stuck] = world.time + g.stuck_time
            self._anchor_t[stuck] = world.time
            self.deadlocks += int(stuck.sum())
        return stuck

    # ---------------------------------------------------------------- network
    def _over_network(self, settings: PaperSettings) -> Received | None:
        """What the followers hear of the leader, over a network that is not ideal (None:
        the ideal network, today's shared information)."""
        if self.network is None:
            return None
        check_planner_network(settings.network, "guided")
        # self.loss (MissionPlanner's): the failures and hold or land (elect is refused)
        return Received(
            settings.network, self.n, dim=MESSAGE_DIM, leader=self.leader, seed=settings.seed
        )

    def _reset_network(self, state: DroneState, world: WorldState) -> None:
        """The network starts over; every drone knows the others' start (at rest, the
        formation at full scale)."""
        if self._received is None:
            return
        initial = np.zeros((self.n, MESSAGE_DIM))
        initial[:, :3] = state.pos
        initial[:, 6], initial[:, 8] = self.yaw0, 1.0
        self._received.reset(initial, world.time)
        self._leader_start = initial[self.leader]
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
        msg[lead, 6:] = yaw, yaw_rate, self.scale, float(self.filing), float(arrived)
        held, ages = self._received.exchange(world.time, msg, state.pos)
        got, age = held[:, lead].copy(), ages[:, lead].copy()
        unheard = np.isnan(got[:, 0])  # not listening to the leader: its start, at rest
        got[unheard], age[unheard] = self._leader_start, 0.0
        pos = predict(got[:, :3], got[:, 3:6], age)
        heading = got[:, 6] + got[:, 7] * np.minimum(age, LEADER_HORIZON)
        stamp = world.time - age
        return _Heard(
            pos=pos,
            vel=got[:, 3:6],
            slots=pos + got[:, 8:9] * self._turned(heading),
            filing=got[:, 9] > 0.5,
            arrived=got[:, 10] > 0.5,
            points=np.searchsorted(np.asarray(self._trail_t), stamp + 1e-9, side="right"),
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


def _finest_cell(lo: np.ndarray, hi: np.ndarray) -> float:
    """The finest cell [m] a grid over the floor plan ``lo`` .. ``hi`` ``(2,)`` [m] may have
    within ``MAX_CELLS`` cells."""
    return float(np.sqrt(np.prod(hi - lo) / MAX_CELLS))


def _min_spacing(offsets: np.ndarray) -> float:
    """The least distance between two slots [m] (0 with fewer than two)."""
    if len(offsets) < 2:
        return 0.0
    d = np.linalg.norm(offsets[:, None] - offsets[None], axis=-1)
    d[np.diag_indices(len(offsets))] = np.inf
    return float(d.min())
