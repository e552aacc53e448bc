"""The global guide: free space from exact shapes, paths wherever a brute-force search finds one."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import pytest

from mjswarm.planning.guide import GuideGrid
from mjswarm.world.shapes import Box, Cylinder, Sphere

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Ob:
    geometry: object
    quat: np.ndarray
    radius: float


def _yaw(deg: float) -> np.ndarray:
    h = np.deg2rad(deg) / 2
    return np.array([np.cos(h), 0.0, 0.0, np.sin(h)])


def test_free_space_is_the_exact_inflated_shape_not_a_sphere() -> None:
    # a long thin wall along x: its bounding sphere (radius ~10 m) would block (0, 5)
    wall = Box(half_size=(10.0, 0.2, 3.0))
    grid = GuideGrid(
        [Ob(wall, IDENTITY, wall.bounding_radius)], np.array([-15, -8, 0]),
        np.array([15, 8, 10]), inflation=0.6, resolution=0.25,
    )  # fmt: skip
    grid.update(np.array([[0.0, 0.0, 3.0]]), np.zeros((1, 3)), 3.0)
    # clearance of a cell centre = its distance to the box minus the inflation
    for x, y in [(0.125, 1.375), (0.125, 5.125), (12.125, 0.125), (-11.125, 2.125)]:
        d = np.hypot(max(abs(x) - 10.0, 0.0), max(abs(y) - 0.2, 0.0))
        assert grid.clearance_at(np.array([[x, y]]))[0] == pytest.approx(d - 0.6, abs=1e-9)
    assert grid.clearance_at(np.array([[0.125, 0.125]]))[0] < 0.0
    # turned by 90 degrees it blocks the other way
    grid = GuideGrid(
        [Ob(wall, _yaw(90.0), wall.bounding_radius)], np.array([-15, -15, 0]),
        np.array([15, 15, 10]), inflation=0.6, resolution=0.25,
    )  # fmt: skip
    grid.update(np.array([[0.0, 0.0, 3.0]]), np.zeros((1, 3)), 3.0)
    assert grid.clearance_at(np.array([[0.125, 5.125]]))[0] < 0.0
    assert grid.clearance_at(np.array([[5.125, 0.125]]))[0] > 0.0


def test_a_sphere_below_the_flight_altitude_leaves_the_cells_free() -> None:
    ball = Sphere(radius=1.0)
    grid = GuideGrid(
        [Ob(ball, IDENTITY, 1.0)], np.array([-5, -5, 0]), np.array([5, 5, 10]),
        inflation=0.5, resolution=0.25,
    )  # fmt: skip
    grid.update(np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 3)), 4.0)  # 2 m above its top
    assert grid.free.all()
    grid.update(np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 3)), 1.5)
    assert not grid.free.all()


def _bfs_reachable(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> bool:
    """Brute force: flood fill over 8-connected free cells, no corner cutting."""
    nx, ny = free.shape
    seen = np.zeros_like(free)
    todo = deque([start])
    seen[start] = True
    while todo:
        i, j = todo.popleft()
        if (i, j) == goal:
            return True
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < nx and 0 <= b < ny and free[a, b] and not seen[a, b]:
                    if di and dj and not (free[i + di, j] and free[i, j + dj]):
                        continue
                    seen[a, b] = True
                    todo.append((a, b))
    return False


@pytest.mark.parametrize("seed", range(12))
def test_the_guide_finds_a_path_wherever_brute_force_does(seed: int) -> None:
    rng = np.random.default_rng(seed)
    obstacles, centres = [], []
    for _ in range(int(rng.integers(10, 40))):
        kind = rng.integers(3)
        if kind == 0:
            g = Cylinder(radius=float(rng.uniform(0.2, 1.5)), half_height=5.0)
        elif kind == 1:
            g = Box(half_size=(float(rng.uniform(0.2, 3)), float(rng.uniform(0.2, 3)), 5.0))
        else:
            g = Sphere(radius=float(rng.uniform(0.5, 2.0)))
        obstacles.append(Ob(g, _yaw(float(rng.uniform(0, 180))), g.bounding_radius))
        centres.append([rng.uniform(-10, 10), rng.uniform(-10, 10), 3.0])
    grid = GuideGrid(
        obstacles, np.array([-12, -12, 0]), np.array([12, 12, 10]), inflation=0.5,
        resolution=0.5,
    )  # fmt: skip
    grid.update(np.array(centres), np.zeros((len(centres), 3)), 3.0)
    start, goal = np.array([-11.0, -11.0, 3.0]), np.array([11.0, 11.0, 3.0])
    s, g_cell = grid.nearest_free(start), grid.nearest_free(goal)
    assert s is not None and g_cell is not None
    path = grid.path(start, goal)
    assert path.found == _bfs_reachable(grid.free, s, g_cell)
    if path.found:
        # every leg of the shortened path keeps to free cells (the first leg starts at
        # the start itself, which may lie in a blocked cell)
        assert grid.segments_free(path.points[1:-1], path.points[2:]).all()
        assert np.allclose(path.points[-1], grid.centres[g_cell] if not grid.free[
            grid.cell(goal)] else goal[:2])  # fmt: skip


def _ball_grid() -> GuideGrid:
    """A ball of radius 0.5 m in a 20 m x 20 m arena: 0.25 m cells, inflation 0.5 m, a
    moving horizon of 2 s (not yet measured)."""
    ball = Sphere(radius=0.5)
    return GuideGrid(
        [Ob(ball, IDENTITY, 0.5)], np.array([-10, -10, 0]), np.array([10, 10, 10]),
        inflation=0.5, resolution=0.25, moving_horizon=2.0,
    )  # fmt: skip


def test_a_moving_obstacle_blocks_what_it_can_reach_in_the_horizon() -> None:
    grid = _ball_grid()
    grid.update(np.array([[0.0, 0.0, 3.0]]), np.array([[1.5, 0.0, 0.0]]), 3.0)
    # 1.5 m/s for 2 s: 3 m more than the static inflation, in every direction
    assert grid.clearance_at(np.array([[3.875, 0.125]]))[0] < 0.0
    assert grid.clearance_at(np.array([[4.375, 0.125]]))[0] > 0.0


def test_the_static_only_grid_leaves_out_the_moving_obstacles_alone() -> None:
    wall = Ob(Box(half_size=(0.25, 5.0, 5.0)), IDENTITY, 6.0)
    ball = Ob(Sphere(radius=0.5), IDENTITY, 0.5)

    def grid_of(moving: list[bool], vel: list[list[float]]) -> GuideGrid:
        grid = GuideGrid(
            [wall, ball], np.array([-10, -10, 0]), np.array([10, 10, 10]),
            inflation=0.5, resolution=0.25, moving_horizon=2.0,
        )  # fmt: skip
        centres = np.array([[5.0, 0.0, 3.0], [-5.0, 0.0, 3.0]])
        grid.update(centres, np.array(vel), 3.0, moving=np.array(moving))
        return grid

    # nothing moves: the grid itself
    assert grid_of([False, False], [[0.0, 0.0, 0.0]] * 2).static_only() is None
    grid = grid_of([False, True], [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    static = grid.static_only()
    assert static is not None
    at = np.array([[-5.125, 0.125], [-3.625, 0.125], [5.125, 0.125], [6.125, 0.125]])
    # the ball (and the 1 m it could cover in the horizon) blocks the grid, not the copy;
    # the wall blocks both, a cell beside it neither
    assert list(grid.clearance_at(at) < 0.0) == [True, True, True, False]
    assert list(static.clearance_at(at) < 0.0) == [False, False, True, False]
    np.testing.assert_array_equal(static.free, static.clearance >= 0.0)
    assert grid.path(np.array([-8.0, 0.0]), np.array([-2.0, 0.0])).length > 6.5  # round it
    assert static.path(np.array([-8.0, 0.0]), np.array([-2.0, 0.0])).length == pytest.approx(6.0)


def test_the_carrot_walks_along_the_path() -> None:
    grid = GuideGrid([], np.array([-10, -10, 0]), np.array([10, 10, 10]), inflation=0.5)
    grid.update(np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    path = grid.path(np.array([-8.0, 0.0]), np.array([8.0, 0.0]))
    assert path.found and len(path.points) == 2  # open space: one straight leg
    point, tangent = path.carrot(np.array([-8.0, 1.0]), 3.0)
    np.testing.assert_allclose(point, [-5.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(tangent, [1.0, 0.0], atol=1e-9)
    point, _ = path.carrot(np.array([7.0, 0.0]), 3.0)
    np.testing.assert_allclose(point, [8.0, 0.0])  # the goal at the end


def _gap_wall(width: float, centre: float) -> tuple[list[Ob], np.ndarray]:
    """A wall 0.5 m thick along x at y = 0, from x = -20 to 20, with one gap of ``width``
    centred at x = ``centre``: its two pieces and their centres."""
    left = (-20.0, centre - width / 2)
    right = (centre + width / 2, 20.0)
    obs, centres = [], []
    for x0, x1 in (left, right):
        obs.append(Ob(Box(half_size=((x1 - x0) / 2, 0.25, 5.0)), IDENTITY, 30.0))
        centres.append([(x0 + x1) / 2, 0.0, 5.0])
    return obs, np.array(centres)


# the passage grid's rule: inflation I = radius + the filter's margin (0.35 + 0.3 m), cell h;
# in a gap of width w the free cell centres lie in [c - w/2 + I, c + w/2 - I], an interval
# w - 2 I wide: it holds a cell centre wherever the gap is when w - 2 I >= h, and none when
# w < 2 I (the drone, kept at the margin, does not fit)
INFLATION, CELL = 0.65, 0.15


@pytest.mark.parametrize("shift", np.linspace(0.0, CELL, 7, endpoint=False))
def test_a_gap_one_cell_wider_than_the_drone_needs_is_found_wherever_it_lies(shift: float) -> None:
    width = 2 * INFLATION + CELL + 1e-9  # 1.45 m
    obs, centres = _gap_wall(width, 0.3 + shift)
    grid = GuideGrid(
        obs, np.array([-6.0, -6.0, 0.0]), np.array([6.0, 6.0, 10.0]), inflation=INFLATION,
        resolution=CELL,
    )  # fmt: skip
    grid.update(centres, np.zeros((2, 3)), 3.0)
    path = grid.path(np.array([0.0, -5.0]), np.array([0.0, 5.0]))
    assert path.found
    # through the gap, not round the wall's ends
    assert np.abs(path.points[:, 0]).max() < 2.0


@pytest.mark.parametrize("shift", np.linspace(0.0, CELL, 7, endpoint=False))
def test_a_gap_the_drone_does_not_fit_through_is_never_free(shift: float) -> None:
    obs, centres = _gap_wall(2 * INFLATION - 0.01, 0.3 + shift)
    grid = GuideGrid(
        obs, np.array([-6.0, -6.0, 0.0]), np.array([6.0, 6.0, 10.0]), inflation=INFLATION,
        resolution=CELL,
    )  # fmt: skip
    grid.update(centres, np.zeros((2, 3)), 3.0)
    assert not grid.path(np.array([0.0, -5.0]), np.array([0.0, 5.0])).found


def test_the_guides_own_grid_misses_a_gap_below_its_bound() -> None:
    # the default guide (0.5 m cells, 0.35 + 0.5 m inflation) needs 2.2 m to be sure of a
    # gap: a 1.5 m gap (the benchmark's wall15) is blocked on it wherever it lies
    for shift in np.linspace(0.0, 0.5, 5, endpoint=False):
        obs, centres = _gap_wall(1.5, 0.3 + shift)
        grid = GuideGrid(
            obs, np.array([-6.0, -6.0, 0.0]), np.array([6.0, 6.0, 10.0]), inflation=0.85,
            resolution=0.5,
        )  # fmt: skip
        grid.update(centres, np.zeros((2, 3)), 3.0)
        assert not grid.path(np.array([0.0, -5.0]), np.array([0.0, 5.0])).found


def test_the_least_distance_along_a_segment_is_the_exact_one_to_within_its_bound() -> None:
    # a trunk (cylinder, radius 0.4 m, full height) at the origin, a tilted box at (5, 0)
    trunk = Cylinder(radius=0.4, half_height=10.0)
    box = Box(half_size=(1.0, 0.5, 10.0))
    obs = [Ob(trunk, IDENTITY, trunk.bounding_radius), Ob(box, _yaw(30.0), box.bounding_radius)]
    grid = GuideGrid(
        obs, np.array([-10, -10, 0]), np.array([10, 10, 20]), inflation=0.5, resolution=0.5,
    )  # fmt: skip
    grid.update(np.array([[0.0, 0.0, 10.0], [5.0, 0.0, 10.0]]), np.zeros((2, 3)), 3.0)
    a = np.array([[-2.0, 1.0], [-2.0, -3.0], [5.0, -4.0], [1.0, 1.0]])
    b = np.array([[2.0, 1.0], [2.0, -3.0], [5.0, 4.0], [1.0, 1.0]])
    least = grid.least_distance(a, b, upto=10.0)
    # past the trunk 1 m from its axis: 0.6 m; 3 m from it: 2.6 m (the box's nearest
    # corner, 5 + R(30 deg) (-1, -0.5) = (4.38, -0.93), is 3.2 m from the segment's end);
    # through the box's centre: -0.5 m, its half thickness; a point: its own distance
    exact = [0.6, 2.6, -0.5, np.sqrt(2.0) - 0.4]
    half = 0.01  # half the spacing of the samples, taken off
    for s in range(4):
        assert exact[s] - half - 1e-9 <= least[s] <= exact[s] + 1e-9
    # capped: nothing farther than ``upto`` is measured
    assert grid.least_distance(a[:1], b[:1], upto=0.3)[0] == 0.3
    # far from both: the cap
    assert grid.least_distance(np.array([[-9.0, 9.0]]), np.array([[-9.0, -9.0]]), 2.0)[0] == 2.0


def test_the_least_distance_sees_a_moving_obstacle_nearer_by_its_horizon() -> None:
    grid = _ball_grid()
    a, b = np.array([[-3.0, 2.0]]), np.array([[3.0, 2.0]])
    grid.update(np.array([[0.0, 0.0, 3.0]]), np.zeros((1, 3)), 3.0)
    still = grid.least_distance(a, b, upto=5.0)[0]
    assert 1.5 - 0.01 <= still <= 1.5
    # 0.5 m/s for 2 s: 1 m nearer
    grid.update(np.array([[0.0, 0.0, 3.0]]), np.array([[0.0, 0.5, 0.0]]), 3.0)
    assert grid.least_distance(a, b, upto=5.0)[0] == pytest.approx(still - 1.0)
    # a ball 2 m below the flight altitude: measured at the altitude and half an
    # inflation below it, 1.75 m from its centre, 1.25 m from its surface
    grid.update(np.array([[0.0, 2.0, 1.0]]), np.zeros((1, 3)), 3.0)
    assert 1.25 - 0.01 <= grid.least_distance(a, b, upto=5.0)[0] <= 1.25


@pytest.mark.parametrize("resolution", [0.05, 0.25, 0.5])
def test_the_cells_settle_a_least_distance_only_where_the_exact_one_is_the_cap(
    resolution: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    # full-height trunks and tilted walls; short segments about them whose exact distance
    # lies within a few centimetres either side of the cap
    rng = np.random.default_rng(int(resolution * 100))
    shapes = [Cylinder(radius=0.4, half_height=10.0), Box(half_size=(1.0, 0.3, 10.0))]
    obs = [Ob(s, _yaw(rng.uniform(0, 180)), s.bounding_radius) for s in shapes for _ in range(3)]
    grid = GuideGrid(
        obs, np.array([-8.0, -8.0, 0.0]), np.array([8.0, 8.0, 6.0]), inflation=0.45,
        resolution=resolution,
    )  # fmt: skip
    centres = np.array([[-4.0, -4.0], [0.0, -4.0], [4.0, -4.0], [-4.0, 3.0], [0.5, 3.0],
                        [4.5, 3.0]])  # fmt: skip
    grid.update(np.column_stack([centres, np.full(6, 3.0)]), np.zeros((6, 3)), 3.0)
    upto = 0.4
    # around each trunk, at upto + delta from its surface (delta in -4 cm .. +12 cm)
    angle = rng.uniform(0.0, 2 * np.pi, 600)
    k = rng.integers(0, 3, 600)
    r = 0.4 + upto + rng.uniform(-0.04, 0.12 + resolution, 600)
    a = centres[k] + r[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    b = a + 0.05 * rng.normal(size=(600, 2))
    got = grid.least_distance(a, b, upto)
    # the exact distances alone: no segment settled by its cells
    settled = grid.segments_free(a, b, margin=upto - 0.45)
    monkeypatch.setattr(grid, "segments_free", lambda a, b, margin=0.0: np.zeros(len(a), bool))
    exact = grid.least_distance(a, b, upto)
    np.testing.assert_array_equal(got, exact)
    assert (exact < upto).sum() > 50 and settled[exact < upto].sum() > 5  # near the cap
    assert (got == upto).sum() > 50


def test_upright_shapes_measured_point_by_point_give_the_turned_path_s_bits() -> None:
    # upright shapes skip the turn into their frame and measure a cell's three heights in
    # one call; forced through the general path, every clearance and distance is the same
    shapes = [Sphere(radius=0.7), Box(half_size=(1.0, 0.4, 2.0)),
              Cylinder(radius=0.3, half_height=1.5)]  # fmt: skip
    obs = [Ob(s, IDENTITY, s.bounding_radius) for s in shapes]

    def grid() -> GuideGrid:
        return GuideGrid(
            obs, np.array([-6.0, -6.0, 0.0]), np.array([6.0, 6.0, 6.0]), inflation=0.45,
            resolution=0.2,
        )  # fmt: skip

    plain, turned = grid(), grid()
    assert all(plain._plain)
    turned._plain = [False] * len(obs)
    centres = np.array([[-3.0, 1.0, 2.4], [1.5, -2.0, 3.9], [3.0, 3.0, 2.0]])
    vel = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -0.5, 0.1]])
    for g in (plain, turned):
        g.update(centres, vel, 3.0, moving=np.array([True, False, True]))
    np.testing.assert_array_equal(plain.clearance, turned.clearance)
    assert np.isfinite(plain.clearance).sum() > 100 and (plain.clearance < 0).sum() > 10
    rng = np.random.default_rng(4)
    a = rng.uniform(-5, 5, (50, 2))
    b = a + rng.normal(size=(50, 2))
    np.testing.assert_array_equal(plain.least_distance(a, b, 2.0), turned.least_distance(a, b, 2.0))
