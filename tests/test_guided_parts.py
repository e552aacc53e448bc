"""The guided planner's parts, each on small hand-made inputs with a known answer: slot
assignment, the formation's fitting (squeeze and file), the file along the leader's
track, deadlock resolution and the guide's ways."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from test_guide import IDENTITY, Ob  # an obstacle as the guide reads it (static)

from mjswarm.errors import NoPassageError
from mjswarm.planning.deadlock import ARRIVED, YIELD_REACH, Deadlocks
from mjswarm.planning.filing import TRAIL_STEP, LeaderTrack
from mjswarm.planning.fitting import FILE_HOLD, FormationFit
from mjswarm.planning.guide import GuideGrid
from mjswarm.planning.settings import GuidedSettings
from mjswarm.planning.slots import (
    assigned_ranks,
    assigned_slots,
    filing_ranks,
    min_spacing,
    slot_positions,
    turned_offsets,
)
from mjswarm.planning.ways import Ways, finest_cell
from mjswarm.world.shapes import Box


@dataclass(frozen=True)
class World:
    """The part of a WorldState the ways read."""

    obstacle_pos: np.ndarray
    obstacle_vel: np.ndarray
    time: float = 0.0


def _corridor(gap: float, *, inflation: float, resolution: float = 0.1) -> GuideGrid:
    """Two walls along x, their inner faces at y = +- gap / 2, full height; measured at
    z = 3 m."""
    wall = Box(half_size=(20.0, 1.0, 5.0))
    obs = [Ob(wall, IDENTITY, wall.bounding_radius) for _ in range(2)]
    grid = GuideGrid(
        obs, np.array([-10.0, -6.0, 0.0]), np.array([10.0, 6.0, 10.0]),
        inflation=inflation, resolution=resolution,
    )  # fmt: skip
    centres = np.array([[0.0, gap / 2 + 1.0, 5.0], [0.0, -(gap / 2 + 1.0), 5.0]])
    grid.update(centres, np.zeros((2, 3)), 3.0)
    return grid


# ------------------------------------------------------------------------ slot assignment
SQUARE = np.array([[0.0, 0.0, 0.0], [-3.0, 0.0, 0.0], [0.0, -3.0, 0.0], [-3.0, -3.0, 0.0]])


def test_the_file_order_is_front_first_then_nearest_the_axis() -> None:
    # the slot level with the leader (x = 0) first; of the two 3 m behind, the one on
    # the axis (y = 0) before the one 3 m aside
    np.testing.assert_array_equal(filing_ranks(SQUARE, 0), [0.0, 2.0, 1.0, 3.0])
    # a tie in x and |y| goes by index
    line = np.array([[0.0, 0.0, 0.0], [-2.0, 1.0, 0.0], [-2.0, -1.0, 0.0]])
    np.testing.assert_array_equal(filing_ranks(line, 0), [0.0, 1.0, 2.0])
    # another leader: its own rank is 0, the others follow the same rule
    np.testing.assert_array_equal(filing_ranks(SQUARE - SQUARE[3], 3), [2.0, 3.0, 1.0, 0.0])


def test_the_file_places_go_to_the_followers_nearest_them() -> None:
    # followers already strung out behind the leader (the track along -y), in the
    # reverse of their indices: each keeps the place it is at
    line = np.array([[0.0, 0.0, 4.0], [0.0, -4.8, 4.0], [0.0, -3.2, 4.0], [0.0, -1.6, 4.0]])
    places = np.array([[0.0, -1.6 * k, 4.0] for k in range(1, 4)])
    np.testing.assert_array_equal(assigned_ranks(line, places, np.array([1, 2, 3])),
                                  [0.0, 3.0, 2.0, 1.0])  # fmt: skip
    # a hexagon's front pair ahead of the leader at a wall, its rear pair behind it;
    # places 1.6 m apart behind the leader
    pos = np.array([[0.0, 0.0, 4.0], [-1.5, 2.6, 4.0], [1.5, 2.6, 4.0],
                    [-1.5, -2.6, 4.0], [1.5, -2.6, 4.0]])  # fmt: skip
    places = np.array([[0.0, -1.6 * k, 4.0] for k in range(1, 5)])
    ranks = assigned_ranks(pos, places, np.array([1, 2, 3, 4]))
    # the least total distance, by brute force over the 24 assignments
    from itertools import permutations

    def cost(order: tuple[int, ...]) -> float:
        return sum(float(np.linalg.norm(pos[1 + f] - places[k])) for f, k in enumerate(order))

    best = min(permutations(range(4)), key=cost)
    assert cost(tuple(int(r) - 1 for r in ranks[1:])) == pytest.approx(cost(best), abs=1e-12)
    # by hand: the front pair 4.46 and 5.99 m from the first two places, the rear pair
    # 2.66 and 4.09 m from the last two (17.20 m), against 20.09 m the other way round
    assert set(ranks[[1, 2]]) == {1.0, 2.0} and set(ranks[[3, 4]]) == {3.0, 4.0}
    assert cost((0, 1, 2, 3)) == pytest.approx(17.20, abs=0.01)
    assert cost((2, 3, 0, 1)) == pytest.approx(20.09, abs=0.01)
    # a drone not in the file (the leader, one that failed) has rank 0
    np.testing.assert_array_equal(assigned_ranks(pos, places[:2], np.array([3, 4]))[:3], 0.0)


def test_the_file_places_lie_one_spacing_apart_along_the_track() -> None:
    track = _straight_track()  # points every 0.5 m along x from 0 to 10
    places = track.places(np.array([10.0, 0.0, 0.0]), 3)
    np.testing.assert_allclose(places, [[8.4, 0.0, 0.0], [6.8, 0.0, 0.0], [5.2, 0.0, 0.0]],
                               atol=1e-12)  # fmt: skip
    # beyond the track's start, its start
    far = track.places(np.array([10.0, 0.0, 0.0]), 8)
    np.testing.assert_allclose(far[-1], [0.0, 0.0, 0.0], atol=1e-12)


def test_the_last_out_of_a_narrow_place_takes_the_slot_nearest_it() -> None:
    # three followers come out of one gap: each way is the way to the gap (2.0, 1.9 and
    # 3.3 m) plus the way on to the slot (5.0, 1.0 and 3.2 m). Every assignment has the
    # same plain sum (6.2 + 9.2 = 15.4 m); the squared sum pairs the follower furthest
    # back with the slot nearest the gap, the nearest with the furthest (rearrangement)
    from itertools import permutations

    to_gap, on = np.array([2.0, 1.9, 3.3]), np.array([5.0, 1.0, 3.2])
    cost = to_gap[:, None] + on[None, :]
    sums = {sum(cost[f, k] for f, k in enumerate(order)) for order in permutations(range(3))}
    assert max(sums) - min(sums) < 1e-12  # the plain sum cannot choose
    take = assigned_slots(cost)
    np.testing.assert_array_equal(take, [2, 0, 1])
    # by hand: 5.2^2 + 6.9^2 + 4.3^2 = 93.14 m^2, the least of the six
    assert float(np.sum(cost[np.arange(3), take] ** 2)) == pytest.approx(93.14, abs=1e-9)
    best = min(permutations(range(3)), key=lambda o: sum(cost[f, k] ** 2 for f, k in enumerate(o)))
    np.testing.assert_array_equal(take, best)


def test_slots_are_assigned_so_that_straight_ways_do_not_cross() -> None:
    # two followers at (0, 0) and (0, 2), slots at (4, 2) and (4, 0): each to the slot
    # in front of it (4 m each), not across (sqrt 20 m each, the ways crossing)
    pos = np.array([[0.0, 0.0], [0.0, 2.0]])
    slots = np.array([[4.0, 2.0], [4.0, 0.0]])
    cost = np.linalg.norm(pos[:, None] - slots[None], axis=-1)
    np.testing.assert_array_equal(assigned_slots(cost), [1, 0])
    # a slot a follower has no way to is taken only where nothing else is left
    cost = np.array([[np.inf, 9.0], [1.0, 1.0]])
    np.testing.assert_array_equal(assigned_slots(cost), [1, 0])
    cost = np.array([[np.inf, np.inf], [1.0, 1.0]])
    assert sorted(assigned_slots(cost)) == [0, 1]


def test_slots_turn_with_the_leader_and_scale_about_it() -> None:
    turned = turned_offsets(SQUARE, np.pi / 2)  # x forward becomes +y
    np.testing.assert_allclose(turned[1], [0.0, -3.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(turned[2], [3.0, 0.0, 0.0], atol=1e-12)
    slots = slot_positions(np.array([10.0, 20.0, 5.0]), turned, 0.5)
    np.testing.assert_allclose(slots[3], [11.5, 18.5, 5.0], atol=1e-12)
    np.testing.assert_array_equal(slots[0], [10.0, 20.0, 5.0])
    assert min_spacing(SQUARE) == 3.0
    assert min_spacing(SQUARE[:1]) == 0.0


# ------------------------------------------------------------------------ the fitting
ABREAST = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, -2.0, 0.0]])


def _fit(min_scale: float = 0.5, *, drone_radius: float = 0.2, margin: float = 0.3) -> FormationFit:
    return FormationFit(
        ABREAST, 0, drone_radius=drone_radius, margin=margin, min_scale=min_scale,
        grow_rate=0.25, dt=0.01,
    )  # fmt: skip


def test_a_line_abreast_squeezes_to_the_largest_scale_the_gap_holds() -> None:
    # 4 m between the walls, 0.5 m inflation: a slot at |y| = 2 s is free for s <= 0.75;
    # of the ladder 1, 0.85, 0.7, ... the largest is 0.7 (slots 1.4 m out, 0.1 m to spare)
    grid = _corridor(4.0, inflation=0.5)
    fit = _fit()
    centre = np.array([0.0, 0.0, 3.0])
    assert fit.fitting_scale(grid, centre, ABREAST) == 0.7
    # 6 m: the full formation (2.0 + 0.5 <= 3.0)
    assert fit.fitting_scale(_corridor(6.0, inflation=0.5), centre, ABREAST) == 1.0
    # 2 m: a slot would need s <= 0.25, below min_scale: no scale fits (the file)
    assert fit.fitting_scale(_corridor(2.0, inflation=0.5), centre, ABREAST) is None
    # smaller drones, the ladder down to 0.2: 0.2 (slots 0.4 m out, 0.1 m to spare)
    small = _fit(0.2, drone_radius=0.1, margin=0.1)
    assert small.fitting_scale(_corridor(2.0, inflation=0.5), centre, ABREAST) == 0.2


def test_no_scale_brings_two_slots_closer_than_the_drones_and_their_margin() -> None:
    # slots 2 m apart, drones of 0.2 m with a 0.3 m margin: at least 0.7 m apart, s >= 0.35
    assert min(_fit(0.2).scales) == 0.4
    assert _fit(0.5).scales == (1.0, 0.85, 0.7, 0.6, 0.5)


def test_a_slot_hidden_from_the_leader_does_not_fit() -> None:
    # a thin post between the leader and its right slot: the slot is free, not seen
    post = Box(half_size=(0.05, 0.05, 5.0))
    grid = GuideGrid(
        [Ob(post, IDENTITY, post.bounding_radius)], np.array([-5.0, -5.0, 0.0]),
        np.array([5.0, 5.0, 10.0]), inflation=0.2, resolution=0.05,
    )  # fmt: skip
    grid.update(np.array([[0.0, -1.0, 5.0]]), np.zeros((1, 3)), 3.0)
    offsets = np.array([[0.0, 0.0, 0.0], [0.0, -2.0, 0.0]])
    fit = FormationFit(offsets, 0, drone_radius=0.1, margin=0.1, min_scale=0.6, grow_rate=0.25,
                       dt=0.01)  # fmt: skip
    # at every scale of the ladder (slot 1.2 .. 2 m out) the post (0.75 .. 1.25 m blocked
    # with the inflation) is between: none fits
    assert fit.fitting_scale(grid, np.array([0.0, 0.0, 3.0]), offsets) is None
    # turned the other way (the slot at +y) the post is not in the way
    assert fit.fitting_scale(grid, np.array([0.0, 0.0, 3.0]), -offsets) == 1.0
    # not asked to be seen (the leader at its goal): the free slot behind the post fits
    assert fit.fitting_scale(grid, np.array([0.0, 0.0, 3.0]), offsets, seen=False) == 1.0
    # ... but not on the post: a slot 1 m out is inside its inflation at every scale
    near = np.array([[0.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    fit = FormationFit(near, 0, drone_radius=0.1, margin=0.1, min_scale=1.0, grow_rate=0.25,
                       dt=0.01)  # fmt: skip
    assert fit.fitting_scale(grid, np.array([0.0, 0.0, 3.0]), near, seen=False) is None


def test_the_formation_files_for_the_hold_then_grows_back_at_its_rate() -> None:
    fit = _fit()
    narrow, wide = _corridor(2.0, inflation=0.5), _corridor(6.0, inflation=0.5)
    centre = np.array([0.0, 0.0, 3.0])
    fit.update(narrow, centre, ABREAST, 10.0, check=True)
    assert fit.fit is None and fit.filing and fit.scale == 1.0
    # the gap opens: filing goes on until FILE_HOLD after the last check that failed
    fit.update(wide, centre, ABREAST, 10.0 + FILE_HOLD - 0.01, check=True)
    assert fit.filing
    fit.update(wide, centre, ABREAST, 10.0 + FILE_HOLD, check=True)
    assert not fit.filing
    # squeezed to 0.7 at once, then back up at 0.25 / s (0.0025 per tick of 0.01 s)
    fit.update(_corridor(4.0, inflation=0.5), centre, ABREAST, 20.0, check=True)
    assert fit.scale == 0.7
    for k in range(40):
        fit.update(wide, centre, ABREAST, 20.01 + 0.01 * k, check=k == 0)
    assert fit.scale == pytest.approx(0.7 + 40 * 0.0025, abs=1e-12)
    # without a check, what fitted last stands (the wide gap: grows to 1 and stays)
    for k in range(200):
        fit.update(narrow, centre, ABREAST, 21.0 + 0.01 * k, check=False)
    assert fit.scale == 1.0 and not fit.filing


# ------------------------------------------------------------------------ the file
class Open:
    """A grid with everything free and seen."""

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return True

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        return np.ones(len(a), dtype=bool)


class Blind(Open):
    """A grid on which no follower sees any track point."""

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        return np.zeros(len(a), dtype=bool)


def _straight_track() -> LeaderTrack:
    """The leader flew from (0, 0) to (10, 0) in steps of 0.5 m (a point at each)."""
    track = LeaderTrack(np.array([0.0, 1.0, 2.0]), file_spacing=1.6)
    track.reset(np.zeros(3), 0.0)
    for k in range(1, 21):
        track.record(np.array([0.5 * k, 0.0, 0.0]), 0.1 * k)
    return track


def test_followers_file_one_spacing_apart_along_the_track() -> None:
    track = _straight_track()
    leader = np.array([10.0, 0.0, 0.0])
    pos = np.array([[10.0, 0.0, 0.0], [8.0, 1.0, 0.0], [6.0, -1.0, 0.0]])
    calls: list[int] = []

    def own_way(i: int, p: np.ndarray, goal: np.ndarray, t: float) -> np.ndarray:
        calls.append(i)
        return goal

    goals, moving, dest = track.goals(pos, leader, np.array([1, 2]), 2.0, grid=Open(),
                                      own_way=own_way)  # fmt: skip
    # rank 1 at 1.6 m of track behind the leader, rank 2 at 3.2 m: between the points
    np.testing.assert_allclose(goals, [[8.4, 0.0, 0.0], [6.8, 0.0, 0.0]], atol=1e-12)
    assert moving.all() and not calls
    np.testing.assert_array_equal(dest, goals)
    assert track.last is not None and np.array_equal(track.last[0], [1, 2])


def test_a_follower_that_sees_no_track_point_takes_a_way_of_its_own() -> None:
    track = _straight_track()
    pos = np.array([[10.0, 0.0, 0.0], [8.0, 3.0, 0.0], [6.0, -1.0, 0.0]])
    asked: list[tuple[int, np.ndarray]] = []

    def own_way(i: int, p: np.ndarray, goal: np.ndarray, t: float) -> np.ndarray:
        asked.append((i, goal.copy()))
        return np.array([-1.0, -1.0, -1.0])

    goals, moving, dest = track.goals(pos, np.array([10.0, 0.0, 0.0]), np.array([1]), 2.0,
                                      grid=Blind(), own_way=own_way)  # fmt: skip
    # its way leads to the track point nearest the leader at its place or behind it
    # (2 m of track behind, at x = 8); its goal is the way's carrot, and it stays put
    assert len(asked) == 1 and asked[0][0] == 1
    np.testing.assert_array_equal(asked[0][1], [8.0, 0.0, 0.0])
    np.testing.assert_array_equal(goals[0], [-1.0, -1.0, -1.0])
    np.testing.assert_array_equal(dest[0], [8.0, 0.0, 0.0])
    assert not moving[0]


def test_the_track_gets_a_point_each_quarter_spacing() -> None:
    track = LeaderTrack(np.array([0.0, 1.0]), file_spacing=2.0)
    track.reset(np.zeros(3), 0.0)
    step = TRAIL_STEP * 2.0
    track.record(np.array([0.99 * step, 0.0, 0.0]), 0.1)
    assert track.points == 1
    track.record(np.array([step, 0.0, 0.0]), 0.2)
    assert track.points == 2
    # a message stamped at 0.15 s carried the first point only, one at 0.2 s both
    np.testing.assert_array_equal(track.points_before(np.array([0.15, 0.2]), 1e-9), [1, 2])


# ------------------------------------------------------------------------ deadlocks
def _deadlocks() -> Deadlocks:
    return Deadlocks(stuck_time=3.0, stuck_progress=0.3, side_step=1.5)


def test_a_head_on_pair_that_makes_no_progress_is_stuck_and_passes_on_its_right() -> None:
    pos = np.array([[0.0, 0.0, 3.0], [2.0, 0.0, 3.0]])
    dead = _deadlocks()
    dead.reset(pos, 0.0)
    dead.dest = np.array([[4.0, 0.0, 3.0], [-2.0, 0.0, 3.0]])  # through each other
    # they jitter (0.1 m, less than stuck_progress) for 3 s: not yet stuck
    assert not dead.stuck(pos + 0.1, 3.0).any()
    stuck = dead.stuck(pos + 0.1, 3.01)
    np.testing.assert_array_equal(stuck, [True, True])
    assert dead.count == 2
    goals = dead.dest.copy()
    dead.resolve(goals, pos, pos, 3.01)
    # each goal 1.5 m to the right of its way: the first flies +x (right is -y), the
    # second -x (right is +y): they pass each other side by side
    np.testing.assert_allclose(goals, [[4.0, -1.5, 3.0], [-2.0, 1.5, 3.0]], atol=1e-12)
    # the side-step lasts stuck_time, then the goals are their own again
    goals = dead.dest.copy()
    dead.resolve(goals, pos, pos, 3.01 + 3.0)
    np.testing.assert_array_equal(goals, dead.dest)


def test_a_drone_that_moves_or_is_there_is_never_stuck() -> None:
    pos = np.array([[0.0, 0.0, 3.0], [10.0, 0.0, 3.0]])
    dead = _deadlocks()
    dead.reset(pos, 0.0)
    dead.dest = np.array([[20.0, 0.0, 3.0], [10.0 + 0.9 * ARRIVED, 0.0, 3.0]])
    for k in range(1, 80):  # 8 s; the first moves 0.05 m per 0.1 s, the second stays
        moved = pos + np.array([[0.05 * k, 0.0, 0.0], [0.0, 0.0, 0.0]])
        assert not dead.stuck(moved, 0.1 * k).any()
    assert dead.count == 0


def test_a_parked_drone_beside_a_stuck_one_gives_way() -> None:
    pos = np.array([[0.0, 0.0, 3.0], [0.0, 1.0, 3.0], [0.0, 1.0 + YIELD_REACH, 3.0]])
    dead = _deadlocks()
    dead.reset(pos, 0.0)
    dead.dest = np.array([[5.0, 0.0, 3.0], pos[1], pos[2]])  # 1 and 2 parked at their goals
    np.testing.assert_array_equal(dead.stuck(pos, 3.5), [True, False, False])
    goals = dead.dest.copy()
    dead.resolve(goals, pos, pos, 3.5)
    np.testing.assert_allclose(goals[0], [5.0, -1.5, 3.0], atol=1e-12)
    # drone 1, 1 m beside the stuck one, steps 1.5 m straight away from it; drone 2,
    # YIELD_REACH away, does not
    np.testing.assert_allclose(goals[1], [0.0, 2.5, 3.0], atol=1e-12)
    np.testing.assert_array_equal(goals[2], pos[2])


# ------------------------------------------------------------------------ the ways
def _ways(gap: float, *, filter_margin: float | None = 0.3) -> tuple[Ways, World]:
    """A full-height wall across y = 0 from x = -20 to 20 (the arena's width) with one
    gap of ``gap`` m about x = 0; the drones' radius 0.35 m."""
    half = (20.0 - gap / 2) / 2
    wall = Box(half_size=(half, 0.25, 10.0))
    obs = [Ob(wall, IDENTITY, wall.bounding_radius) for _ in range(2)]
    ways = Ways(
        obs, np.array([-20.0, -15.0, 0.0]), np.array([20.0, 15.0, 20.0]),
        settings=GuidedSettings(), drone_radius=0.35, filter_margin=filter_margin,
        min_altitude=0.5,
    )  # fmt: skip
    ways.reset(np.array([-20.0, -15.0]), np.array([20.0, 15.0]))
    centres = np.array([[-(gap / 2 + half), 0.0, 10.0], [gap / 2 + half, 0.0, 10.0]])
    return ways, World(centres, np.zeros((2, 3)))


START, GOAL = np.array([0.0, -10.0, 3.0]), np.array([0.0, 10.0, 3.0])


def test_a_gap_too_narrow_for_the_guide_is_flown_on_the_passage_grid() -> None:
    # 1.5 m: closed on the guide's grid (2 (0.35 + 0.5) = 1.7 m), open on the passage
    # grid's (2 (0.35 + 0.3) + 0.15 = 1.45 m)
    ways, world = _ways(1.5)
    assert ways.grid is not None
    ways.plan(START, GOAL, world, goal_moves=False)
    assert not ways.grid.path(START, GOAL).found
    assert ways.path is not None and ways.path.found
    assert np.abs(ways.path.points[:, 0]).max() < 0.75  # through the gap
    # 1.3 m: no grid has a way, nothing moves: no passage, the run ends
    ways, world = _ways(1.3)
    with pytest.raises(NoPassageError, match="no way from"):
        ways.plan(START, GOAL, world, goal_moves=False)
    # ... unless the goal moves: a way may open, the leader goes as near as it can
    ways, world = _ways(1.3)
    ways.plan(START, GOAL, world, goal_moves=True)
    assert ways.path is not None and not ways.path.found


def test_the_ways_length_to_each_slot_goes_round_the_wall() -> None:
    # the 1.5 m gap of the test above: closed on the guide's grid, open on the passage
    # grid. From (-6, -5) and (6, -5), below the wall, to (0, 5) above it and (4, -5)
    ways, world = _ways(1.5)
    ways.plan(START, GOAL, world, goal_moves=False)
    points = np.array([[-6.0, -5.0, 3.0], [6.0, -5.0, 3.0]])
    goals = np.array([[0.0, 5.0, 3.0], [4.0, -5.0, 3.0]])
    cost = ways.distances(points, goals)
    assert np.isfinite(cost).all()
    # through the gap: the way by its middle, sqrt(6^2 + 5^2) + 5 = 12.81 m, as the
    # grid's eight moves go (a line at angle t to an axis costs cos t + (sqrt 2 - 1) sin t
    # of its length, at most 1.0824 at 22.5 deg), to a cell (0.15 m) at each end
    through = np.hypot(6.0, 5.0) + 5.0
    for c in cost[:, 0]:
        assert through - 0.3 <= c <= 1.083 * through + 0.3
    # on the same side in the open: the straight line, 2 m and 10 m, to the grid's cells
    assert cost[1, 1] == pytest.approx(2.0, abs=0.5)
    assert cost[0, 1] == pytest.approx(10.0, abs=0.5)
    # a wall with no gap a drone fits through: no way across, on either grid
    ways, world = _ways(1.3)
    ways.plan(START, GOAL, world, goal_moves=True)
    cost = ways.distances(points, goals)
    assert np.isinf(cost[:, 0]).all() and np.isfinite(cost[:, 1]).all()


def _ways_and_room(door: float) -> tuple[Ways, World]:
    """The wall of :func:`_ways` with a 6 m gap, and south of it a closed room (inner
    faces x = 6 .. 10, y = -10 .. -6, walls 0.2 m thick, full height) with one door of
    ``door`` m about x = 8 in its north wall."""
    half = (20.0 - 3.0) / 2
    boxes = [  # (half size, centre)
        ((half, 0.25, 10.0), (-(3.0 + half), 0.0, 10.0)),
        ((half, 0.25, 10.0), (3.0 + half, 0.0, 10.0)),
        ((2.2, 0.1, 10.0), (8.0, -10.1, 10.0)),  # south
        ((0.1, 2.2, 10.0), (5.9, -8.0, 10.0)),  # west
        ((0.1, 2.2, 10.0), (10.1, -8.0, 10.0)),  # east
    ]
    side = (4.4 - door) / 4  # the north wall's two halves about the door
    boxes += [((side, 0.1, 10.0), (8.0 + s * (door / 2 + side), -5.9, 10.0)) for s in (-1, 1)]
    obs = [Ob(b, IDENTITY, b.bounding_radius) for b in (Box(half_size=h) for h, _ in boxes)]
    ways = Ways(
        obs, np.array([-20.0, -15.0, 0.0]), np.array([20.0, 15.0, 20.0]),
        settings=GuidedSettings(), drone_radius=0.35, filter_margin=0.3, min_altitude=0.5,
    )  # fmt: skip
    ways.reset(np.array([-20.0, -15.0]), np.array([20.0, 15.0]))
    centres = np.array([c for _, c in boxes])
    return ways, World(centres, np.zeros((len(boxes), 3)))


def test_a_leader_in_a_pocket_it_came_into_is_not_a_world_without_passage() -> None:
    # the room's 1.35 m door is free for the drone with the filter's margins (1.3 m) but
    # not on the passage grid (1.45 m); the leader's reference in the room, 0.5 m from its
    # west wall (inside the passage grid's 0.65 m): no grid has a way from there, yet the
    # leader came in from START, which has one through the wall's 6 m gap
    room = np.array([6.5, -8.0, 3.0])
    ways, world = _ways_and_room(1.35)
    ways.plan(START, GOAL, world, goal_moves=False)
    assert ways.path is not None and ways.path.found
    ways.plan(room, GOAL, world, goal_moves=False)  # no NoPassageError
    assert ways.path is not None and not ways.path.found  # as near as it can
    assert ways._arena_grid is not None and not ways._arena_grid.path(room, GOAL).found
    # the same room with a door of 1.0 m, planned from inside first: no way out exists
    ways, world = _ways_and_room(1.0)
    with pytest.raises(NoPassageError, match=r"no way from \(6\.5, -8\.0\)"):
        ways.plan(room, GOAL, world, goal_moves=False)


def test_the_leader_is_drawn_a_lookahead_along_its_way_until_it_is_there() -> None:
    ways, world = _ways(6.0)
    ways.plan(START, GOAL, world, goal_moves=False)
    ref = np.array([0.0, -5.0, 3.0])
    pos, vel, arrived = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0)
    assert not arrived  # 3 m ahead on the straight way, at 2 m/s along it
    np.testing.assert_allclose(pos, [0.0, -2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(vel, [0.0, 2.0, 0.0], atol=1e-12)
    # within the lookahead of the goal: the goal, at its own velocity
    pos, vel, arrived = ways.leader_goal(GOAL - [0, 2.9, 0], GOAL, np.array([0.1, 0, 0]),
                                         speed=2.0)  # fmt: skip
    assert arrived
    np.testing.assert_array_equal(pos, GOAL)
    np.testing.assert_array_equal(vel, [0.1, 0.0, 0.0])


def test_a_leader_pushed_off_its_way_flies_only_to_a_carrot_it_can_fly_straight_to() -> None:
    # the way goes straight through the wall's 6 m gap (x = -3 .. 3); the leader is
    # pushed 5 m east of it, 1 m below the wall, its reference on the way beside it
    ways, world = _ways(6.0)
    ways.plan(START, GOAL, world, goal_moves=False)
    ref, at = np.array([4.0, -0.9, 3.0]), np.array([5.0, -1.0, 3.0])
    # the carrot 3 m along (0, 2.1) is across the wall's end (the line meets y = 0 at
    # x = 3.4); 1.5 m along (0, 0.6) passes 0.1 m from its corner (3, -0.25); 0.75 m
    # along, 0.4 m from its face: the leader goes back to the way's point nearest it,
    # and waits there (no velocity along the way)
    pos, vel, arrived = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0, at=at)
    assert not arrived
    np.testing.assert_allclose(pos, [0.0, -1.0, 3.0], atol=1e-12)
    np.testing.assert_array_equal(vel, 0.0)
    # without its position the carrot across the wall's end
    pos, _, _ = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0)
    np.testing.assert_allclose(pos, [0.0, 2.1, 3.0], atol=1e-12)
    # 2 m off the way, 3 m below the wall: the 3 m carrot (0, 0) is in the clear
    pos, vel, _ = ways.leader_goal(np.array([0.0, -3.0, 3.0]), GOAL, np.zeros(3), speed=2.0,
                                   at=np.array([2.0, -3.0, 3.0]))  # fmt: skip
    np.testing.assert_allclose(pos, [0.0, 0.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(vel, [0.0, 2.0, 0.0], atol=1e-12)
    # between looks (``look`` false) the one the last look chose, the 3 m carrot
    pos, vel, _ = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0, at=at, look=False)
    np.testing.assert_allclose(pos, [0.0, 2.1, 3.0], atol=1e-12)


def test_a_leader_on_its_way_that_sees_no_carrot_takes_the_nearest(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # a way nearer a surface than the exact measure allows (free on the guide's cells):
    # every carrot out of sight. On the way (within the filter's 0.3 m margin of it) the
    # leader takes the nearest carrot, 0.75 m along, and flies on; 1 m off it, the way's
    # point nearest it, at rest
    ways, world = _ways(6.0)
    ways.plan(START, GOAL, world, goal_moves=False)
    assert ways.grid is not None
    monkeypatch.setattr(ways.grid, "clear_of", lambda a, b, d: np.zeros(len(a), dtype=bool))
    ref = np.array([0.0, -5.0, 3.0])
    pos, vel, _ = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0, at=ref + [0.2, 0, 0])
    np.testing.assert_allclose(pos, [0.0, -4.25, 3.0], atol=1e-12)
    np.testing.assert_allclose(vel, [0.0, 2.0, 0.0], atol=1e-12)
    pos, vel, _ = ways.leader_goal(ref, GOAL, np.zeros(3), speed=2.0, at=ref + [1.0, 0, 0])
    np.testing.assert_allclose(pos, [0.0, -5.0, 3.0], atol=1e-12)
    np.testing.assert_array_equal(vel, 0.0)


def test_a_leader_that_can_fly_to_no_point_of_its_way_is_given_a_way_from_where_it_is() -> None:
    # the way from START runs along x = 0; the leader is in the room (x = 6 .. 10), whose
    # west wall stands between it and every carrot and the way's point nearest it: the
    # next plan (due without any other reason) starts where the leader is, and leaves by
    # the room's 2.5 m door
    ways, world = _ways_and_room(2.5)
    ways.plan(START, GOAL, world, goal_moves=False)
    assert ways.path is not None and np.abs(ways.path.points[:, 0]).max() < 1e-9
    at = np.array([8.0, -8.0, 3.0])
    pos, vel, _ = ways.leader_goal(at, GOAL, np.zeros(3), speed=2.0, at=at)
    np.testing.assert_allclose(pos, [0.0, -8.0, 3.0], atol=1e-12)  # the nearest point
    period = 1.0 / GuidedSettings().replan_hz
    assert ways.needs_plan(period, GOAL, stuck=False)
    ways.plan(START, GOAL, World(world.obstacle_pos, world.obstacle_vel, period), goal_moves=False)
    assert ways.path is not None and ways.path.found
    np.testing.assert_array_equal(ways.path.points[0], at[:2])
    assert ways.path.points[1, 1] > -8.0 and 6.0 < ways.path.points[1, 0] < 10.0  # the door
    assert not ways.needs_plan(2 * period, GOAL, stuck=False)  # once


def test_replanning_waits_for_its_period_and_a_reason() -> None:
    ways, world = _ways(6.0)
    ways.plan(START, GOAL, world, goal_moves=False)
    period = 1.0 / GuidedSettings().replan_hz
    assert not ways.needs_plan(period / 2, GOAL, stuck=True)  # too soon
    assert not ways.needs_plan(period, GOAL, stuck=False)  # nothing changed
    assert ways.needs_plan(period, GOAL, stuck=True)
    assert ways.needs_plan(period, GOAL + [0.6, 0.0, 0.0], stuck=False)  # moved > a cell


def test_the_finest_cell_fills_the_cell_limit() -> None:
    # 2 km x 2 km in 4,000,000 cells: 1 m cells
    assert finest_cell(np.array([0.0, 0.0]), np.array([2000.0, 2000.0])) == 1.0


# ------------------------------------------------------------------------ on a world family
def test_a_follower_that_sees_only_where_it_is_on_the_track_is_not_left_waiting() -> None:
    """The closed 1.5 m wall of seed 1 on the defaults: a follower whose only visible
    track point is where it is, far behind its place in the file, takes a way of its own
    (:mod:`mjswarm.planning.filing`); waiting there, the flight ends stuck before the gap."""
    from mjswarm.experiments.bench import bench_mission
    from mjswarm.experiments.overrides import Overrides, apply_overrides
    from mjswarm.experiments.runs import fly_metrics
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict

    mission = mission_from_dict(bench_mission("wall15", 1), origin="wall15")
    scene = apply_overrides(build_scene(mission), Overrides().merged(seed=1, planner="guided"))
    metrics = fly_metrics(scene)
    assert metrics["success"] and not metrics["stuck"]
    assert sum(metrics["collisions"].values()) == 0
