"""The guided planner's ways: the leader's on the guide's grids, and the followers' own.

:class:`Ways` holds three grids of :class:`~mjswarm.planning.guide.GuideGrid` at the flight
altitude:

- the guide's (``resolution``, inflated by the drone's radius plus ``clearance``), over the
  flight's surroundings: the way with room to spare;
- the passage grid (inflated by the radius plus the safety filter's obstacle margin, on
  cells of ``passage_resolution``), made when the guide's has no way: every gap the drone
  fits through with a cell to spare is free on it, and a way the filter lets the drone fly;
- the passage grid over the whole arena, made when the other two have no way and nothing
  moves: where it has none either, from where the leader is nor from where its first plan
  began, no gap at the flight altitude lets the drones through, and
  :class:`~mjswarm.errors.NoPassageError` ends the run instead of a hover at the clutter.

The leader is drawn to the point ``lookahead`` along its way, or nearer where it cannot fly
straight to that point (:meth:`Ways.leader_goal`); a follower that cannot reach its place
flies a guide path of its own (:meth:`Ways.own_way`). Pure NumPy and SciPy; positions
[m], times [s].
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from mjswarm.errors import NoPassageError
from mjswarm.planning.guide import MAX_CELLS, GuideGrid, GuidePath
from mjswarm.planning.settings import GuidedSettings

__all__ = [
    "CELL_OVER_FINEST",
    "OWN_WAY_CARROTS",
    "OWN_WAY_PERIOD",
    "PASSAGE_CELL_MARGINS",
    "UNFILTERED_PASSAGE_CLEARANCE",
    "Ways",
    "finest_cell",
]

logger = logging.getLogger(__name__)

#: the passage grid's cell in safety-filter margins (``passage_resolution`` left out):
#: every gap ``2 radius + 2.5 margin`` wide is free on it (1.45 m for the paper
#: airframe; a 1.5 m gap leaves the drone's centre 0.2 m with the margin kept)
PASSAGE_CELL_MARGINS = 0.5
#: without the safety filter, the passage grid's clearance beyond the drone's radius in
#: fractions of the guide's: the gaps the guide's clearance closes, with a little room kept
UNFILTERED_PASSAGE_CLEARANCE = 0.1
#: a cell this much coarser than the finest ``MAX_CELLS`` allows (when that limit sets the
#: cell): the cell count, rounded up per axis, stays within the limit
CELL_OVER_FINEST = 1.01
#: a follower on a path of its own aims this far along it, in lookaheads: the farthest seen
OWN_WAY_CARROTS = np.array([1.0, 0.5, 0.25])
#: how often [s] a follower's own path is planned again (it moves, the others move)
OWN_WAY_PERIOD = 1.0


def finest_cell(lo: np.ndarray, hi: np.ndarray) -> float:
    """The finest cell [m] a grid over the floor plan ``lo`` .. ``hi`` ``(2,)`` [m] may have
    within ``MAX_CELLS`` cells."""
    return float(np.sqrt(np.prod(hi - lo) / MAX_CELLS))


class Ways:
    """The guide's grids and the ways on them.

    Args:
        obstacles: the world's obstacles (shape, orientation, motion).
        lower, upper: ``(3,)`` the arena's corners [m].
        settings: the guided planner's settings (grids, clearance, lookahead, replanning).
        drone_radius: the drones' collision radius [m].
        filter_margin: the safety filter's obstacle margin [m] (None: no filter).
        min_altitude: the lowest flight altitude [m] (the field's floor).

    Attributes:
        grid: the guide's grid (after :meth:`reset`).
        path: the leader's way (after :meth:`plan`).
        replans: how many plans were made (the leader's and the followers' own).
    """

    def __init__(
        self,
        obstacles: Sequence[Any],
        lower: np.ndarray,
        upper: np.ndarray,
        *,
        settings: GuidedSettings,
        drone_radius: float,
        filter_margin: float | None,
        min_altitude: float,
    ) -> None:
        self.obstacles = tuple(obstacles)
        self.moving = np.array([bool(getattr(o, "moving", False)) for o in self.obstacles])
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.settings = settings
        self.drone_radius = drone_radius
        self.filter_margin = filter_margin
        self.min_altitude = min_altitude
        self.grid: GuideGrid | None = None
        self.path: GuidePath | None = None
        self.replans = 0

    def reset(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """The guide's grid over the floor plan ``lo`` .. ``hi`` ``(2,)`` [m]; no plan yet."""
        self.grid = self._make_grid(lo, hi, self.settings.clearance)
        self.path = None
        self.replans = 0
        self._last_plan = -np.inf
        self._plan_goal = np.full(3, np.nan)
        self._own_paths: dict[tuple[int, str], tuple[GuidePath, float, GuideGrid]] = {}
        self._passage_grid: GuideGrid | None = None
        self._passage_at = -np.inf  # the plan time the passage grid was measured at
        self._arena_grid: GuideGrid | None = None  # the passage grid over the whole arena
        self._first_start: np.ndarray | None = None  # where the leader's first plan began
        self._open_to: np.ndarray | None = None  # a goal the first start was seen to reach
        self._sighted = 0  # the leader's carrot in sight (of OWN_WAY_CARROTS; past: nearest)
        self._lost: np.ndarray | None = None  # where the leader could fly to no point of its way

    def _make_grid(
        self, lo: np.ndarray, hi: np.ndarray, clearance: float, resolution: float | None = None
    ) -> GuideGrid:
        """A grid over the floor plan ``lo`` .. ``hi`` ``(2,)`` [m] inflated by the drone's
        radius plus ``clearance`` [m], on the guide's cells unless ``resolution`` [m]."""
        g = self.settings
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

    # ---------------------------------------------------------------- the leader's
    def needs_plan(self, time: float, goal: np.ndarray, *, stuck: bool) -> bool:
        """Whether to plan again at ``time`` [s] for ``goal`` ``(3,)`` [m]: at most at
        ``replan_hz``, while obstacles move, the goal moved a cell, the leader is
        ``stuck`` or could fly to no point of its way (then from where it is), or the last
        plan found no way."""
        if time - self._last_plan < 1.0 / self.settings.replan_hz:
            return False
        moved = np.linalg.norm(goal[:2] - self._plan_goal[:2]) > self.settings.resolution
        lost = self._lost is not None
        return bool(self.moving.any() or moved or stuck or lost or not self.path.found)  # type: ignore[union-attr]

    def plan(self, start: np.ndarray, goal: np.ndarray, world: Any, *, goal_moves: bool) -> None:
        """The leader's way from ``start`` ``(3,)`` [m] to ``goal`` ``(3,)`` [m] with the
        obstacles of ``world`` (a :class:`~mjswarm.state.WorldState`) as they are now.

        On the guide's grid; where it has none, the passage grid's; where that has none
        and nothing moves (no obstacle moves, nor the goal: not ``goal_moves``), the
        arena's passage grid's, or :class:`~mjswarm.errors.NoPassageError`.
        """
        assert self.grid is not None
        if self._lost is not None:  # the leader could fly to no point of its way
            start, self._lost = self._lost, None
        altitude = float(np.clip(goal[2], self.min_altitude, self.upper[2]))
        self.grid.update(world.obstacle_pos, world.obstacle_vel, altitude, moving=self.moving)
        self._world_pos, self._world_vel = world.obstacle_pos, world.obstacle_vel
        self._last_plan = world.time
        if self._first_start is None:
            self._first_start = np.asarray(start, dtype=np.float64).copy()
        self.path = self.grid.path(start, goal)
        if not self.path.found:
            # no way with the guide's clearance: the passage grid's (every gap the
            # drone fits through with a cell to spare), when it has one
            way = self._passage().path(start, goal)
            if not way.found and not (self.moving.any() or goal_moves):
                way = self._no_passage_unless_in_arena(start, goal, way)
            if way.found:
                self.path = way
        self._plan_goal = np.asarray(goal, dtype=np.float64).copy()
        self.replans += 1

    def _no_passage_unless_in_arena(
        self, start: np.ndarray, goal: np.ndarray, way: GuidePath
    ) -> GuidePath:
        """The leader's way on a passage grid over the whole arena (the guide's grids are
        cropped to the flight's surroundings), or :class:`~mjswarm.errors.NoPassageError`
        where it has none: nothing moves, so none will open.

        Where the arena needs cells coarser than the passage grid's (more than
        ``MAX_CELLS``), a gap the drone fits through might not be free on it: the way not
        found proves nothing: ``way`` (the cropped passage grid's) comes back, and the
        flight goes on as before. Nor does it where the leader's first plan began at a
        point with a way to the goal on that grid: the leader came from there, so it is
        in a pocket it can leave the way it came (one whose ways out are free for the
        drone but narrower than the grid's gaps, or one the search from the free cell
        nearest a start inside the inflation lands in), not in a world with no passage.
        """
        passage = self._passage()
        lo, hi = self.lower[:2], self.upper[:2]
        res = passage.resolution
        if res < finest_cell(lo, hi):
            return way
        if self._arena_grid is None:
            self._arena_grid = self._make_grid(lo, hi, passage.inflation - self.drone_radius, res)
        arena = self._arena_grid
        arena.update(self._world_pos, self._world_vel, passage.altitude, moving=self.moving)
        way_here = arena.path(start, goal)
        if way_here.found:
            return way_here
        if self._first_start is not None and not np.array_equal(self._first_start, start):
            if self._open_to is not None and np.array_equal(self._open_to, goal):
                return way
            if arena.path(self._first_start, goal).found:
                self._open_to = np.asarray(goal, dtype=np.float64).copy()
                logger.info(
                    "guided planner: no way from (%.1f, %.1f) on the arena's passage grid, "
                    "but one from the first plan's start (%.1f, %.1f): a pocket, not a "
                    "world without a passage",
                    start[0], start[1], self._first_start[0], self._first_start[1],
                )  # fmt: skip
                return way
        gap = 2.0 * passage.inflation + res
        raise NoPassageError(
            f"guided planner: no way from ({start[0]:.1f}, {start[1]:.1f}) to the goal "
            f"({goal[0]:.1f}, {goal[1]:.1f}) at the flight altitude "
            f"{passage.altitude:.2f} m within the arena that the drones fit through "
            f"(none of its gaps is {gap:.2f} m wide, the drone's size and the safety "
            "margin with a cell to spare); nothing moves, so none will open: the run ends"
        )

    def leader_goal(
        self,
        ref: np.ndarray,
        goal: np.ndarray,
        goal_vel: np.ndarray,
        *,
        speed: float,
        at: np.ndarray | None = None,
        look: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """The leader's goal ``(3,)`` [m] and goal velocity ``(3,)`` [m/s] from its
        reference ``ref`` ``(3,)`` [m]: the point ``lookahead`` along its way at ``speed``
        [m/s], at the goal's altitude; within ``lookahead`` of the goal ``goal`` ``(3,)``
        [m] on a way found, the goal itself at ``goal_vel`` ``(3,)`` [m/s] (arrived: the
        third value).

        With the leader's position ``at`` ``(3,)`` [m]: the farthest of
        :data:`OWN_WAY_CARROTS` along the way that the leader can fly straight to
        (:meth:`in_sight`); where it sees none, the nearest of them if it is on its way
        (nearer it than that carrot is along it), else the way's point nearest it, at
        rest, and where it cannot fly even there its next plan starts where it is. A
        leader pushed off its way (by the others, a side-step) would otherwise be drawn
        straight at the carrot, across whatever the way goes round. Which carrot is
        looked at with ``look``, else the one chosen last is kept.
        """
        assert self.path is not None
        lookahead = self.settings.lookahead
        point, tangent = self.path.carrot(ref, lookahead)
        if at is not None:
            point, tangent = self._carrot_in_sight(ref, at, point, tangent, look)
        to_goal = float(np.linalg.norm(goal[:2] - ref[:2]))
        pos, vel = np.empty(3), np.empty(3)
        arrived = bool(self.path.found and to_goal <= lookahead)
        if arrived:
            pos[:], vel[:] = goal, goal_vel
            return pos, vel, arrived
        pos[:2] = point
        pos[2] = goal[2]
        vel[:2] = tangent * speed
        vel[2] = 0.0
        if np.array_equal(point, self.path.points[-1]):
            # the carrot is the way's end, the goal: it moves as the goal does (the way's
            # tangent there would hold a leader that overshot the goal speed / k_att
            # beyond it)
            vel[:] = goal_vel
        return pos, vel, arrived

    def _carrot_in_sight(
        self,
        ref: np.ndarray,
        at: np.ndarray,
        point: np.ndarray,
        tangent: np.ndarray,
        look: bool,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The farthest carrot (``point``, ``tangent``: the first of
        :data:`OWN_WAY_CARROTS`) along the way from ``ref`` that the leader at ``at``
        flies straight to (exact distances), else the way's point nearest ``at``, or
        where the leader is that near already, the nearest carrot; with ``look``, else
        the one chosen last."""
        assert self.grid is not None and self.path is not None
        ahead = self.settings.lookahead * OWN_WAY_CARROTS
        if look:
            cands = [point] + [self.path.carrot(ref, x)[0] for x in ahead[1:]]
            cands.append(self.path.carrot(at, 0.0)[0])
            ends = np.array(cands)
            sight = self.in_sight(at, ends)
            seen = np.flatnonzero(sight[:-1])
            k = int(seen[0]) if seen.size else len(ahead)
            if k == len(ahead):
                if np.hypot(*(ends[-1] - at[:2])) <= ahead[-1]:
                    # on its way (nearer it than the nearest carrot is along it): the
                    # nearest carrot, the safety filter taking the drone into a gap it is
                    # not yet in line with (or the way, free on the guide's cells, is
                    # nearer a surface than the exact measure allows)
                    k = len(ahead) - 1
                elif not sight[-1]:
                    # nor can it fly back to the way: a way from where it is
                    self._lost = np.asarray(at, dtype=np.float64).copy()
            self._sighted = k
        k = self._sighted
        if k == 0:
            return point, tangent
        if k < len(ahead):
            return self.path.carrot(ref, float(ahead[k]))
        # back to the way first: the point waits there (no tangent), so the leader does
        # not fly on along the way beside it
        return self.path.carrot(at, 0.0)[0], np.zeros(2)

    def in_sight(self, at: np.ndarray, points: np.ndarray) -> np.ndarray:
        """``(P,)`` whether a drone at ``at`` ``(2+,)`` [m] flies straight to each of
        ``points`` ``(P, 2+)`` [m]: the segment keeps the drone's radius and the passage
        grid's clearance from every surface (what the safety filter lets it fly), or where
        the drone is nearer already, no nearer than it is (exact distances, the obstacles
        as the guide last measured them)."""
        assert self.grid is not None
        at2 = np.asarray(at, dtype=np.float64)[None, :2]
        need = self.drone_radius + self._flyable_clearance()
        here = float(self.grid.least_distance(at2, at2, need)[0])
        starts = np.repeat(at2, len(points), axis=0)
        out: np.ndarray = self.grid.clear_of(starts, points, min(need, here))
        return out

    def _flyable_clearance(self) -> float:
        """The clearance [m] beyond the drone's radius that the passage grid keeps: the
        safety filter's obstacle margin, or without the filter
        :data:`UNFILTERED_PASSAGE_CLEARANCE` of the guide's clearance."""
        if self.filter_margin is None:
            return UNFILTERED_PASSAGE_CLEARANCE * self.settings.clearance
        return self.filter_margin

    # ---------------------------------------------------------------- the passage grid
    def _passage(self) -> GuideGrid:
        """The passage grid (``passage_resolution``), made when first needed and measured
        again when the world has moved since.

        With the safety filter its inflation is the drone's collision radius plus the
        filter's obstacle margin: a way the filter lets the drone fly is free on it, and
        every gap ``2 (radius + margin) + cell`` wide has a free cell across it. Without
        the filter, :data:`UNFILTERED_PASSAGE_CLEARANCE` of the guide's clearance beyond
        the radius.
        """
        assert self.grid is not None
        grid = self.grid
        if self._passage_grid is None:
            g = self.settings
            lo = grid.origin - 0.5 * grid.resolution
            hi = lo + np.array(grid.shape) * grid.resolution
            clearance = self._flyable_clearance()
            if self.filter_margin is None:
                res = g.resolution if g.passage_resolution is None else g.passage_resolution
            else:
                res = (
                    PASSAGE_CELL_MARGINS * self.filter_margin
                    if g.passage_resolution is None
                    else g.passage_resolution
                )
            # within the grid's limit (a tiny airframe in a large arena): coarser cells
            floor = finest_cell(lo, hi)
            if res < floor:
                logger.warning(
                    "guided planner: passage grid at %.3g m, not %.3g m (at most %d cells): "
                    "gaps narrower than %.3g m are not found",
                    floor, res, MAX_CELLS, 2 * (self.drone_radius + clearance) + floor,
                )  # fmt: skip
                res = CELL_OVER_FINEST * floor
            self._passage_grid = self._make_grid(lo, hi, clearance, res)
        passage = self._passage_grid
        if passage.altitude != grid.altitude or self._passage_at != self._last_plan:
            passage.update(self._world_pos, self._world_vel, grid.altitude, moving=self.moving)
            self._passage_at = self._last_plan
        return passage

    # ---------------------------------------------------------------- the followers' own
    def forget_own_ways(self) -> None:
        """The followers' own ways are planned afresh at their next call (their goals
        changed)."""
        self._own_paths.clear()

    def distances(self, points: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """``(P, G)`` the length [m] of the way round the obstacles from each of
        ``points`` ``(P, 2+)`` to each of ``goals`` ``(G, 2+)`` [m] (the grid's moves,
        no weight near surfaces): on the guide's grid, and where it has no way on the
        passage grid; ``inf`` where neither has one.

        One cost-to-go per goal (a point in a blocked cell is costed from the free cell
        nearest it)."""
        assert self.grid is not None
        out = np.full((len(points), len(goals)), np.inf)
        for grid in (self.grid, None):
            missing = np.flatnonzero(~np.isfinite(out).all(axis=0))
            if not missing.size:
                break
            grid = self._passage() if grid is None else grid
            cells = [grid.nearest_free(p) for p in points]
            for j in missing:
                cost, _ = grid.cost_to_go(goals[j], weighted=False)
                out[:, j] = [np.inf if c is None else cost[c] for c in cells]
        return out

    def own_way(
        self, i: int, pos: np.ndarray, goal: np.ndarray, now: float, to: str = "track"
    ) -> np.ndarray:
        """The goal ``(3,)`` [m] of follower ``i`` at ``pos`` ``(3,)`` [m] on its own guide
        path to ``goal`` ``(3,)`` [m], planned again every :data:`OWN_WAY_PERIOD`: the
        farthest of :data:`OWN_WAY_CARROTS` along it that it sees, at the goal's altitude.

        ``to`` names what the goal is (``track`` or ``slot``): each has its own path. A
        follower pushed into a pocket whose ways out are narrower than the guide's
        clearance looks on the passage grid. Where obstacles move, the path goes among
        the static ones alone (:meth:`~mjswarm.planning.guide.GuideGrid.static_only`).
        """
        assert self.grid is not None
        key = (i, to)
        path, when, grid = self._own_paths.get(key, (None, -np.inf, self.grid))
        if path is None or now - when >= OWN_WAY_PERIOD:
            # among moving obstacles, the way among the static ones: the moving ones are
            # past by the field and the filter (a way among them as they are now, each
            # inflated by where it could be within the horizon, went the long way round
            # and swapped sides from one plan to the next)
            grid = self.grid.static_only() or self.grid
            path = grid.path(pos, goal)
            if not path.found:
                grid = self._passage()
                grid = grid.static_only() or grid
                path = grid.path(pos, goal)
            self._own_paths[key] = (path, now, grid)
            self.replans += 1
        # the farthest of a few carrots that the drone sees: one beyond a corner would
        # pull it straight at the obstacle the path goes round
        ahead = self.settings.lookahead * OWN_WAY_CARROTS
        points = np.array([path.carrot(pos, a)[0] for a in ahead])
        seen = grid.segments_free(np.repeat(pos[None, :2], len(points), axis=0), points)
        point = points[int(np.argmax(seen))] if seen.any() else points[-1]
        return np.array([point[0], point[1], goal[2]])
