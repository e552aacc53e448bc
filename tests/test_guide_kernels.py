"""The guide's compiled searches against SciPy's Dijkstra search and a sampling written here."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mjswarm.kernels import guide as kernels
from mjswarm.planning.guide import _MOVES, _STEP, GuideGrid

MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]


def _scipy(free, clearance, res, cw, corridor, goal):
    """Distances and predecessors of SciPy's search over a graph built here, move by move."""
    nx, ny = free.shape
    rows, cols, w = [], [], []
    for i in range(nx):
        for j in range(ny):
            for di, dj in MOVES:
                a, b = i + di, j + dj
                if not (0 <= a < nx and 0 <= b < ny):
                    continue
                rows.append(i * ny + j)
                cols.append(a * ny + b)
                if free[i, j] and free[a, b] and free[i, b] and free[a, j]:
                    c = np.minimum(clearance[i, j], clearance[a, b])
                    x = np.clip(1.0 - c / corridor, 0.0, 1.0)
                    w.append(np.hypot(di, dj) * res * (1.0 + cw * x))
                else:
                    w.append(np.inf)
    graph = csr_matrix((w, (rows, cols)), shape=(nx * ny, nx * ny))
    return dijkstra(graph, directed=True, indices=goal, return_predecessors=True)


def _world(seed, nx=23, ny=19):
    rng = np.random.default_rng(seed)
    clearance = rng.uniform(-0.6, 3.0, size=(nx, ny))
    clearance[rng.random((nx, ny)) < 0.05] = np.inf
    free = clearance >= 0.0
    goal = int(np.flatnonzero(free.ravel())[0])
    return free, clearance, goal


@pytest.mark.parametrize("seed", range(6))
def test_the_cost_to_go_is_scipys_distances_bit_for_bit(seed: int) -> None:
    free, clearance, goal = _world(seed)
    res, cw, corridor = [(0.5, 2.0, 2.0), (0.13, 0.0, 1.0), (0.25, 7.5, 0.7)][seed % 3]
    want, _ = _scipy(free, clearance, res, cw, corridor, goal)
    got = kernels.cost_to_go(free, clearance, _MOVES, _STEP, res, cw, corridor, goal, -1)
    assert_array_equal(got, want)
    assert np.isinf(got[~free.ravel()]).all()


def test_an_open_grid_costs_its_straight_and_diagonal_steps() -> None:
    free = np.ones((6, 5), dtype=bool)
    clearance = np.full((6, 5), np.inf)  # beyond the corridor: a step costs its length
    cost = kernels.cost_to_go(free, clearance, _MOVES, _STEP, 0.5, 2.0, 2.0, 0, -1)
    # to (3, 1): one diagonal and two straight steps of 0.5 m
    assert cost[3 * 5 + 1] == pytest.approx(0.5 * (2.0 + np.sqrt(2.0)), abs=1e-12)
    # a clearance of 1 m at the corridor of 2 m doubles a step's weight (1 + 2 * 0.5)
    clearance[:] = 1.0
    cost = kernels.cost_to_go(free, clearance, _MOVES, _STEP, 0.5, 2.0, 2.0, 0, -1)
    assert cost[4 * 5 + 0] == pytest.approx(4 * 0.5 * 2.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_the_walk_follows_scipys_predecessors_where_it_says_so(seed: int) -> None:
    free, clearance, goal = _world(seed)
    res, cw, corridor = 0.5, 2.0, 2.0
    dist, pred = _scipy(free, clearance, res, cw, corridor, goal)
    cost = kernels.cost_to_go(free, clearance, _MOVES, _STEP, res, cw, corridor, goal, -1)
    walked = 0
    for start in np.flatnonzero(np.isfinite(dist))[::7]:
        cells, ok = kernels.walk(
            free, clearance, cost, _MOVES, _STEP, res, cw, corridor, int(start), goal
        )
        want = [int(start)]
        while want[-1] != goal:
            want.append(int(pred[want[-1]]))
        # stopped once the start's cost is final: the same walk
        early = kernels.cost_to_go(
            free, clearance, _MOVES, _STEP, res, cw, corridor, goal, int(start)
        )
        assert early[start] == dist[start]
        assert (early >= dist).all()
        again, ok_again = kernels.walk(
            free, clearance, early, _MOVES, _STEP, res, cw, corridor, int(start), goal
        )
        assert ok_again == ok
        assert_array_equal(again, cells)
        if ok:
            assert_array_equal(cells, want)
            walked += 1
        else:  # a tie: the walk stops there, on SciPy's cells so far
            assert_array_equal(cells, want[: len(cells)])
    assert walked > 10


def test_a_tie_for_a_predecessor_is_left_to_scipys_search() -> None:
    # an open grid with a one-cell pillar between the goal (0, 2) and (4, 2): (4, 2) is
    # reached round either side, by (3, 1) or (3, 3), at the same cost from cells of the
    # same cost; which is its predecessor is the order of the search's heap
    grid = GuideGrid([], np.array([0.0, 0.0, 0.0]), np.array([3.5, 2.5, 1.0]),
                     inflation=0.1, resolution=0.5)  # fmt: skip
    grid.clearance = np.full(grid.shape, np.inf)
    grid.clearance[2, 2] = -1.0
    grid.free = grid.clearance >= 0.0
    cost, g = grid.cost_to_go(grid.centres[0, 2])
    s = (4, 2)  # behind the pillar, seen from the goal's row
    cells, ok = kernels.walk(
        grid.free, grid.clearance, cost.ravel(), _MOVES, _STEP, 0.5, grid.corridor_weight,
        grid.corridor, s[0] * grid.shape[1] + s[1], g[0] * grid.shape[1] + g[1],
    )  # fmt: skip
    assert not ok and len(cells) == 1
    _, pred = _scipy(grid.free, grid.clearance, 0.5, grid.corridor_weight, grid.corridor,
                     g[0] * grid.shape[1] + g[1])  # fmt: skip
    want = [s[0] * grid.shape[1] + s[1]]
    while want[-1] != g[0] * grid.shape[1] + g[1]:
        want.append(int(pred[want[-1]]))
    assert_array_equal(grid._walk(cost, s, g), grid.centres.reshape(-1, 2)[want])


def _sampled(clearance, origin, res, a, b, margin):
    """Each segment sampled every quarter cell, each sample looked up in its cell."""
    out = []
    for p, q in zip(a, b, strict=True):
        count = int(np.ceil(np.linalg.norm(q - p) / (0.25 * res))) + 1
        ok = True
        for k in range(count):
            t = min(k / max(count - 1, 1), 1.0)
            i, j = np.round((p + t * (q - p) - origin) / res).astype(int)
            inside = 0 <= i < clearance.shape[0] and 0 <= j < clearance.shape[1]
            ok &= bool(inside and clearance[i, j] >= margin)
        out.append(ok)
    return np.array(out)


@pytest.mark.parametrize("margin", [0.0, 0.4])
def test_segments_free_samples_every_quarter_cell(margin: float) -> None:
    rng = np.random.default_rng(3)
    clearance = rng.uniform(-0.2, 2.0, size=(40, 30))
    clearance[rng.random((40, 30)) < 0.02] = np.nan
    origin, res = np.array([-5.125, 2.125]), 0.25
    a = rng.uniform([-6, 1], [6, 10], size=(300, 2))
    b = a + rng.normal(scale=1.5, size=(300, 2))
    got = kernels.segments_free(clearance, origin, res, a, b, margin)
    assert_array_equal(got, _sampled(clearance, origin, res, a, b, margin))
    assert 0 < got.sum() < got.size


def _discs(seed, nx=90, ny=70):
    """A grid with round obstacles of random size: clearances [m] at 0.25 m cells."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    clearance = np.full((nx, ny), np.inf)
    for _ in range(12):
        cx, cy, r = rng.uniform(0, nx), rng.uniform(0, ny), rng.uniform(1.0, 8.0)
        clearance = np.minimum(clearance, (np.hypot(x - cx, y - cy) - r) * 0.25)
    return clearance >= 0.0, clearance, rng


@pytest.mark.parametrize("seed", range(8))
def test_the_search_toward_a_start_walks_the_whole_grid_s_way(seed: int) -> None:
    free, clearance, rng = _discs(seed)
    res, cw, corridor = 0.25, 2.0, 1.0
    cells = np.flatnonzero(free.ravel())
    goal = int(rng.choice(cells))
    full = kernels.cost_to_go(free, clearance, _MOVES, _STEP, res, cw, corridor, goal, -1)
    for start in rng.choice(cells, 6):
        start = int(start)
        toward = kernels.cost_to_go(free, clearance, _MOVES, _STEP, res, cw, corridor, goal, start)
        assert toward[start] == full[start]  # inf == inf where none reaches it
        assert (toward >= full).all()  # the others at least their final costs
        if np.isfinite(full[start]):
            want = kernels.walk(
                free, clearance, full, _MOVES, _STEP, res, cw, corridor, start, goal
            )
            got = kernels.walk(
                free, clearance, toward, _MOVES, _STEP, res, cw, corridor, start, goal
            )
            assert got[1] == want[1]
            assert_array_equal(got[0], want[0])


def test_the_search_toward_a_start_keeps_near_the_way() -> None:
    # an open grid 100 x 100, the start 80 cells from the goal: the cells within the
    # start's cost of the goal are half the grid; the search toward the start reaches a
    # band about the straight way
    free = np.ones((100, 100), dtype=bool)
    clearance = np.full((100, 100), np.inf)
    goal, start = 10 * 100 + 50, 90 * 100 + 50
    cost = kernels.cost_to_go(free, clearance, _MOVES, _STEP, 0.25, 2.0, 1.0, goal, start)
    assert cost[start] == pytest.approx(80 * 0.25, abs=1e-9)
    assert np.isfinite(cost).sum() < 0.05 * cost.size
