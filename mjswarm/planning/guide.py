"""The global guide: a path around the obstacles as they are, on a grid at flight altitude.

The guide sees every obstacle by its exact signed distance (each shape's own
``distance`` in its frame, :mod:`mjswarm.world.shapes`), never by a bounding
sphere. On a square grid over the arena's floor plan, at the formation's flight
altitude, a cell is free when its centre is at least ``inflation`` (the drone's
collision radius plus a clearance) from every surface, sampled at the altitude
and half an inflation above and below it. A moving obstacle is inflated further
by the distance it covers in ``moving_horizon`` seconds at its current speed.

A Dijkstra search from the goal over the free cells (8-connected, each step's
length weighted up where the clearance is small, so that paths keep to the middle
of corridors) gives the cost-to-go of every cell: a navigation function with no
local minimum, from which the path of any start follows by descending it. The
path is shortened by line-of-sight checks on the same grid (string pulling).

The searches and the line-of-sight checks are compiled (:mod:`mjswarm.kernels.guide`):
the cost-to-go is the same bits as any Dijkstra search's, and the walk's cells those of
SciPy's search from the goal (asked where two cells tie for a predecessor on the walk).
No MuJoCo. A 120 m x 130 m floor plan at 0.5 m is 60,000 cells: one plan costs a few
milliseconds, so the planner can re-plan at a few hertz for moving obstacles without
stalling the control loop.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

# at import, not where a goal is first out of reach: SciPy's ndimage takes about 0.07 s
from scipy.ndimage import label
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mjswarm.errors import ConfigError
from mjswarm.kernels import guide as kernels
from mjswarm.rotations import quat_to_mat
from mjswarm.settings import check_number

__all__ = ["MAX_CELLS", "SIGHT_SPACING", "GuideGrid", "GuidePath", "ObstacleShape"]

#: the spacing [m] of the samples along a segment whose exact distance
#: :meth:`GuideGrid.least_distance` measures: between two samples the distance dips by at
#: most half of it (distances are 1-Lipschitz), which the bound it returns takes off
SIGHT_SPACING = 0.02

#: the most cells a grid may have (a 30 m x 110 m floor plan at 0.03 m; a plan on it
#: takes seconds)
MAX_CELLS = 4_000_000

# 8-connected moves: (di, dj) and their lengths in cells
_MOVES = np.array(
    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=np.int64
)
_STEP = np.hypot(_MOVES[:, 0], _MOVES[:, 1])


class ObstacleShape(Protocol):
    """What the guide needs of an obstacle (a mission's ``Obstacle``)."""

    @property
    def geometry(self) -> Any: ...  # a Shape: distance(points in its frame) -> (P,)
    @property
    def quat(self) -> np.ndarray: ...
    @property
    def radius(self) -> float: ...


@dataclass(frozen=True)
class GuidePath:
    """A path from a start to the goal.

    Attributes:
        points: ``(K, 2)`` corners of the shortened path [m], start first, goal last.
        found: whether the goal was reached from the start over free cells (False: the
            path leads to the free cell nearest the goal that the start can reach).
        cost: the start's cost-to-go [m of weighted length] (``inf`` when not found).
    """

    points: np.ndarray
    found: bool
    cost: float

    @property
    def length(self) -> float:
        """Length of the path [m]."""
        return float(np.sum(np.linalg.norm(np.diff(self.points, axis=0), axis=1)))

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        seg = np.diff(pts, axis=0)
        seg_len = np.linalg.norm(seg, axis=1)
        object.__setattr__(self, "_pts", np.ascontiguousarray(pts))
        object.__setattr__(self, "_seg", seg)
        object.__setattr__(self, "_len", seg_len)
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(seg_len)]))

    def carrot(self, pos: np.ndarray, lookahead: float) -> tuple[np.ndarray, np.ndarray]:
        """The point ``lookahead`` [m] along the path beyond the point nearest ``pos`` (2,).

        Returns:
            ``(point (2,), unit tangent (2,))`` there; at the end, the goal and the last
            segment's direction.
        """
        pts = self.points
        if len(pts) < 2:
            return pts[-1].copy(), np.zeros(2)
        path: Any = self  # the arrays of __post_init__
        out: tuple[np.ndarray, np.ndarray] = kernels.carrot(
            path._pts, path._seg, path._len, path._cum, np.asarray(pos, dtype=np.float64),
            float(lookahead),
        )  # fmt: skip
        return out


class GuideGrid:
    """Free space of a world at one altitude, and the searches on it.

    Args:
        obstacles: the world's obstacles (shape, orientation, bounding radius).
        lower, upper: ``(3,)`` the arena's corners [m]; the grid covers their x-y box.
        inflation: a cell is free at least this far [m] from every surface.
        resolution: the cell size [m].
        corridor_weight: a step's length is multiplied by ``1 + corridor_weight *
            max(0, 1 - clearance / corridor)``: paths keep to the middle of narrow ways.
        corridor: the clearance [m] beyond which a cell costs its length alone.
        moving_horizon: a moving obstacle is inflated by its speed times this [s].
    """

    def __init__(
        self,
        obstacles: Sequence[ObstacleShape],
        lower: np.ndarray,
        upper: np.ndarray,
        *,
        inflation: float,
        resolution: float = 0.5,
        corridor_weight: float = 2.0,
        corridor: float = 2.0,
        moving_horizon: float = 1.0,
    ) -> None:
        self.resolution = check_number(resolution, "guide resolution", positive=True)
        self.inflation = check_number(inflation, "guide inflation", minimum=0.0)
        self.corridor_weight = check_number(corridor_weight, "corridor_weight", minimum=0.0)
        self.corridor = check_number(corridor, "corridor", positive=True)
        self.moving_horizon = check_number(moving_horizon, "moving_horizon", minimum=0.0)
        lo = np.asarray(lower, dtype=np.float64)[:2]
        hi = np.asarray(upper, dtype=np.float64)[:2]
        h = self.resolution
        self.shape = (
            max(2, int(np.ceil((hi[0] - lo[0]) / h))),
            max(2, int(np.ceil((hi[1] - lo[1]) / h))),
        )
        if self.shape[0] * self.shape[1] > MAX_CELLS:
            raise ConfigError(
                f"guide grid of {self.shape[0]} x {self.shape[1]} cells is too large: "
                "raise planner.guided.resolution"
            )
        self.origin = lo + 0.5 * h  # centre of cell (0, 0)
        ii, jj = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        self.centres = np.stack([self.origin[0] + ii * h, self.origin[1] + jj * h], axis=-1)
        self.obstacles = tuple(obstacles)
        self._rot = [quat_to_mat(np.asarray(o.quat, dtype=np.float64)) for o in self.obstacles]
        # upright (unturned) shapes measured point by point: their frame's points are the
        # world's less the centre (a product with the identity returns its rows), and the
        # three heights of a cell go to the shape in one call, the same bits
        self._plain = [
            bool(getattr(o.geometry, "pointwise", False)) and bool((r == np.eye(3)).all())
            for o, r in zip(self.obstacles, self._rot, strict=True)
        ]
        self._heap: _HeapGraph | None = None  # SciPy's search's graph, made when first asked
        self.clearance = np.full(self.shape, np.inf)
        self.free = np.ones(self.shape, dtype=bool)
        self._static: np.ndarray | None = None
        self.altitude = float("nan")
        self._centres = np.zeros((len(self.obstacles), 3))  # as at the last update
        self._extra = np.zeros(len(self.obstacles))  # each one's moving inflation [m]
        self._any_moving = False  # whether an obstacle moved at the last update
        self._static_view: GuideGrid | None = None  # static_only's, made once per altitude
        self._radius = np.array([float(o.radius) for o in self.obstacles])
        # each one's reach from its centre's plumb line [m]: its silhouette's farthest
        # point (a round silhouette's corners lie on it: 1 % more), within its radius
        self._reach = np.array([
            min(float(o.radius), 1.01 * float(np.max(np.hypot(*o.geometry.outline(r).T))))
            for o, r in zip(self.obstacles, self._rot, strict=True)
        ])  # fmt: skip

    # ---------------------------------------------------------------- free space
    def update(
        self,
        centres: np.ndarray,
        velocities: np.ndarray,
        altitude: float,
        *,
        moving: np.ndarray | None = None,
    ) -> None:
        """Measure the free space with the obstacles at ``centres`` ``(M, 3)`` [m].

        Static obstacles (``moving[j]`` false) are measured once per altitude and kept;
        moving ones every call, inflated by ``|velocity| * moving_horizon``.
        """
        m = len(self.obstacles)
        centres = np.asarray(centres, dtype=np.float64).reshape(m, 3)
        velocities = np.asarray(velocities, dtype=np.float64).reshape(m, 3)
        if moving is None:
            moving = np.linalg.norm(velocities, axis=1) > 0.0
        moving = np.asarray(moving, dtype=bool)
        if self._static is None or altitude != self.altitude:
            static = np.full(self.shape, np.inf)
            for j in np.flatnonzero(~moving):
                self._lower_clearance(static, int(j), centres[j], altitude, 0.0)
            self._static = static
            self._static_view = None
            self.altitude = float(altitude)
        clearance = self._static.copy()
        speed = np.linalg.norm(velocities, axis=1)
        self._centres = centres.copy()
        self._extra = np.where(moving, speed * self.moving_horizon, 0.0)
        self._any_moving = bool(moving.any())
        for j in np.flatnonzero(moving):
            self._lower_clearance(clearance, int(j), centres[j], altitude, float(self._extra[j]))
        self.clearance = clearance
        self.free = clearance >= 0.0

    def static_only(self) -> GuideGrid | None:
        """The grid's cells as the static obstacles alone leave them (a copy sharing its
        arrays, made once per altitude), for the searches on cells (:meth:`path`,
        :meth:`segments_free`); None where nothing moved at the last :meth:`update` (it is
        this grid). Its :meth:`least_distance` is not static-only: it is not asked."""
        if self._static is None or not self._any_moving:
            return None
        if self._static_view is None:
            view = copy.copy(self)
            view.clearance = self._static
            view.free = self._static >= 0.0
            view._extra = np.zeros_like(self._extra)
            view._any_moving = False
            self._static_view = view
        return self._static_view

    def _lower_clearance(
        self, out: np.ndarray, j: int, centre: np.ndarray, altitude: float, extra: float
    ) -> None:
        """``out = min(out, distance to obstacle j - inflation - extra)`` near the obstacle."""
        ob = self.obstacles[j]
        reach = float(ob.radius) + self.inflation + extra + self.corridor + self.resolution
        lo = np.floor((centre[:2] - reach - self.origin) / self.resolution).astype(int)
        hi = np.ceil((centre[:2] + reach - self.origin) / self.resolution).astype(int) + 1
        lo = np.clip(lo, 0, self.shape)
        hi = np.clip(hi, 0, self.shape)
        if np.any(hi <= lo):
            return
        if abs(altitude - centre[2]) > reach:
            return
        block = self.centres[lo[0] : hi[0], lo[1] : hi[1]].reshape(-1, 2)
        heights = (-0.5 * self.inflation, 0.0, 0.5 * self.inflation)
        if self._plain[j]:
            cells = block.shape[0]
            local = np.empty((3 * cells, 3))
            local[:, :2] = np.tile(block - centre[:2], (3, 1))
            for k, dz in enumerate(heights):
                local[k * cells : (k + 1) * cells, 2] = (altitude + dz) - centre[2]
            d = np.asarray(ob.geometry.distance(local), dtype=np.float64).reshape(3, cells)
            best = np.minimum(np.minimum(d[0], d[1]), d[2])
        else:
            rot = self._rot[j]
            best = np.full(block.shape[0], np.inf)
            pts = np.empty((block.shape[0], 3))
            pts[:, :2] = block
            for dz in heights:
                pts[:, 2] = altitude + dz
                local = (pts - centre) @ rot  # rot^T (p - c), row-wise
                best = np.minimum(best, np.asarray(ob.geometry.distance(local), dtype=np.float64))
        view = out[lo[0] : hi[0], lo[1] : hi[1]]
        np.minimum(view, (best - self.inflation - extra).reshape(view.shape), out=view)

    def least_distance(self, a: np.ndarray, b: np.ndarray, upto: float) -> np.ndarray:
        """``(S,)`` a lower bound of the least exact distance [m] from each segment
        ``a[s]`` -> ``b[s]`` (``(S, 2+)`` [m], at the grid's altitude and half an inflation
        above and below it, as its cells are measured) to the surfaces of the obstacles as
        at the last :meth:`update`, each moving one nearer by the distance it covers in
        ``moving_horizon``; at most ``upto`` [m] (the obstacles whose silhouette from above
        is farther are not measured).

        Each segment is sampled every :data:`SIGHT_SPACING` (its ends included), and half
        of that is taken off the least sample. A segment whose cells keep ``upto`` from
        every surface, the cells' slack (:attr:`_cell_slack`) and that half spacing added,
        is ``upto`` without the exact distances.
        """
        a = np.asarray(a, dtype=np.float64).reshape(-1, np.shape(a)[-1])[:, :2]
        b = np.asarray(b, dtype=np.float64).reshape(-1, np.shape(b)[-1])[:, :2]
        if not self.obstacles:
            return np.full(a.shape[0], float(upto))
        margin = upto - self.inflation + (self._cell_slack + 0.5 * SIGHT_SPACING)
        return self._measured(a, b, upto, np.flatnonzero(~self.segments_free(a, b, margin)))

    def _measured(self, a: np.ndarray, b: np.ndarray, upto: float, rows: np.ndarray) -> np.ndarray:
        """:meth:`least_distance` of the segments ``rows`` of ``a`` -> ``b`` (each ``(S, 2)``
        [m]) by the exact distances; ``upto`` [m] for the others."""
        out = np.full(a.shape[0], float(upto))
        if not self.obstacles:
            return out
        centres, extra, reach = self._centres, self._extra, self._reach
        dz = 0.5 * self.inflation * np.array([-1.0, 0.0, 1.0])
        for s in rows:
            d = b[s] - a[s]
            length = float(np.hypot(d[0], d[1]))
            # the obstacles whose silhouette comes within ``upto`` of the segment
            rel = centres[:, :2] - a[s]
            u = np.clip(rel @ d / max(length * length, 1e-24), 0.0, 1.0)
            gap = np.hypot(*(rel - u[:, None] * d).T) - reach - extra
            near = np.flatnonzero(
                (gap < upto) & (np.abs(centres[:, 2] - self.altitude) < self._radius + upto + dz[2])
            )
            if not near.size:
                continue
            t = np.linspace(0.0, 1.0, int(np.ceil(length / SIGHT_SPACING)) + 1)
            xy = np.repeat(a[s] + t[:, None] * d, 3, axis=0)
            pts = np.column_stack([xy, np.tile(self.altitude + dz, t.size)])
            best = np.inf
            for j in near:
                local = pts - centres[j] if self._plain[j] else (pts - centres[j]) @ self._rot[j]
                dist = np.asarray(self.obstacles[j].geometry.distance(local), dtype=np.float64)
                best = min(best, float(dist.min()) - float(extra[j]))
            out[s] = min(best - 0.5 * SIGHT_SPACING, upto)
        return out

    @property
    def _cell_slack(self) -> float:
        """[m] how much nearer a surface a point of a segment may be than the centres of
        the cells :meth:`segments_free` samples it in: half a cell's diagonal, and an
        eighth of a cell between its samples (distances are 1-Lipschitz)."""
        return float(self.resolution * (np.sqrt(0.5) + 0.125))

    def clear_of(self, a: np.ndarray, b: np.ndarray, distance: float) -> np.ndarray:
        """``(S,)`` whether each segment ``a[s]`` -> ``b[s]`` (``(S, 2+)`` [m]) keeps at
        least ``distance`` [m] from every surface, as :meth:`least_distance` measures.

        The cells settle it first, with their slack (:attr:`_cell_slack`); where they do
        not, the exact distances do.
        """
        a = np.asarray(a, dtype=np.float64).reshape(-1, np.shape(a)[-1])[:, :2]
        b = np.asarray(b, dtype=np.float64).reshape(-1, np.shape(b)[-1])[:, :2]
        out = self.segments_free(a, b, margin=distance - self.inflation + self._cell_slack)
        rest = np.flatnonzero(~out)
        if rest.size:
            # (the cells, failing here, would fail least_distance's larger margin too)
            least = self._measured(a[rest], b[rest], distance, np.arange(rest.size))
            out[rest] = least >= distance
        return out

    # -------------------------------------------------------------------- cells
    def cell(self, xy: np.ndarray) -> tuple[int, int]:
        """The cell holding the point ``xy`` (2,), clipped to the grid."""
        ij = np.round((np.asarray(xy, dtype=np.float64)[:2] - self.origin) / self.resolution)
        i = int(np.clip(ij[0], 0, self.shape[0] - 1))
        j = int(np.clip(ij[1], 0, self.shape[1] - 1))
        return i, j

    def clearance_at(self, points: np.ndarray) -> np.ndarray:
        """Clearance [m] of the cells holding ``points`` ``(P, 2+)`` (outside the grid: -inf)."""
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, np.shape(points)[-1])
        out: np.ndarray = kernels.clearance_at(self.clearance, self.origin, self.resolution, pts)
        return out

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether every cell along the segment ``a`` -> ``b`` (2,) is free."""
        return bool(self.segments_free(np.asarray(a)[None, :2], np.asarray(b)[None, :2])[0])

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """``(S,)`` whether each segment ``a[s]`` -> ``b[s]`` (``(S, 2)``) is free throughout.

        Each segment is sampled every quarter cell (the same samples whatever else is
        asked in the same call), and each sample is looked up in the cell it falls in;
        with ``margin`` [m], every sample's clearance must be at least that.
        """
        a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, np.shape(a)[-1])
        b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, np.shape(b)[-1])
        out: np.ndarray = kernels.segments_free(
            self.clearance, self.origin, self.resolution, a, b, float(margin)
        )
        return out

    def nearest_free(self, xy: np.ndarray) -> tuple[int, int] | None:
        """The free cell nearest ``xy`` (None if no cell is free)."""
        if not self.free.any():
            return None
        i, j = self.cell(xy)
        if self.free[i, j]:
            return i, j
        fi, fj = np.nonzero(self.free)
        k = int(np.argmin((fi - i) ** 2 + (fj - j) ** 2))
        return int(fi[k]), int(fj[k])

    # ------------------------------------------------------------------ search
    def cost_to_go(
        self, goal: np.ndarray, start: tuple[int, int] | None = None, *, weighted: bool = True
    ) -> tuple[np.ndarray, tuple[int, int]]:
        """Cost-to-go [m] of every cell to the free cell nearest ``goal``
        (:func:`mjswarm.kernels.guide.cost_to_go`); with a ``start`` cell, final for it
        and the cells that cost less than it (the others' at least their own). Not
        ``weighted``: the way's length alone (no ``corridor_weight`` near surfaces).

        Returns:
            ``(cost (nx, ny), goal cell)``; blocked or unreachable cells cost ``inf``.
        """
        g = self.nearest_free(goal)
        if g is None:
            raise ConfigError("the guide found no free cell: the world leaves no room to fly")
        cost = kernels.cost_to_go(
            self.free, self.clearance, _MOVES, _STEP, self.resolution,
            self.corridor_weight if weighted else 0.0, self.corridor, g[0] * self.shape[1] + g[1],
            -1 if start is None else start[0] * self.shape[1] + start[1],
        )  # fmt: skip
        return cost.reshape(self.shape), g

    def path(self, start: np.ndarray, goal: np.ndarray) -> GuidePath:
        """The shortened path from ``start`` to ``goal`` (each ``(2+,)`` [m])."""
        s = self.nearest_free(start)
        cost, g = self.cost_to_go(goal, s)  # no free cell (s None): the error
        assert s is not None
        found = bool(np.isfinite(cost[s]))
        if not found:
            # the part of the world the start can reach: aim at its cell nearest the goal
            reach = self._reachable(s)
            ri, rj = np.nonzero(reach)
            k = int(np.argmin((ri - g[0]) ** 2 + (rj - g[1]) ** 2))
            sub = self._sub_goal(s, (int(ri[k]), int(rj[k])))
            return GuidePath(sub, False, float("inf"))
        pts = self._walk(cost, s, g)
        pts[0] = np.asarray(start, dtype=np.float64)[:2]
        if self.free[self.cell(goal)]:
            pts[-1] = np.asarray(goal, dtype=np.float64)[:2]
        return GuidePath(self.shorten(pts), True, float(cost[s]))

    def _reachable(self, s: tuple[int, int]) -> np.ndarray:
        labels, _ = label(self.free, structure=np.ones((3, 3), dtype=int))
        return labels == labels[s]

    def _sub_goal(self, s: tuple[int, int], g: tuple[int, int]) -> np.ndarray:
        cost, _ = self.cost_to_go(self.centres[g], s)
        return self.shorten(self._walk(cost, s, g))

    def _walk(self, cost: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> np.ndarray:
        """``(K, 2)`` centres of the cells from ``s`` to ``g`` along the predecessors of a
        Dijkstra search from ``g`` of costs ``cost`` (up to where they end, if ``g`` cannot
        be reached): :func:`mjswarm.kernels.guide.walk`'s, or where a tie or a cell out of
        reach leaves them to the search's heap, SciPy's search's."""
        ny = self.shape[1]
        cells, ok = kernels.walk(
            self.free, self.clearance, cost.ravel(), _MOVES, _STEP, self.resolution,
            self.corridor_weight, self.corridor, s[0] * ny + s[1], g[0] * ny + g[1],
        )  # fmt: skip
        if not ok:
            cells = self._heap_walk(s, g)
        return self.centres.reshape(-1, 2)[cells]

    def _heap_walk(self, s: tuple[int, int], g: tuple[int, int]) -> np.ndarray:
        """``(K,)`` the cells from ``s`` to ``g`` along the predecessors of SciPy's
        Dijkstra search from ``g`` (its Fibonacci heap breaks the ties), up to where they
        end."""
        if self._heap is None:
            self._heap = _HeapGraph(self.shape)
        heap = self._heap
        w = kernels.move_weights(
            self.free, self.clearance, heap.src, heap.dst, heap.corner_a, heap.corner_b,
            heap.length, self.resolution, self.corridor_weight, self.corridor,
        )  # fmt: skip
        heap.csr.data[:] = w[heap.order]
        ny = self.shape[1]
        node, target = s[0] * ny + s[1], g[0] * ny + g[1]
        # every move has its reverse at the same weight: the distances from the goal
        # are the costs to go
        _, pred = dijkstra(heap.csr, directed=True, indices=target, return_predecessors=True)
        cells = [node]
        while node != target:
            node = int(pred[node])
            if node < 0:
                break
            cells.append(node)
        return np.array(cells, dtype=np.int64)

    def shorten(self, pts: np.ndarray) -> np.ndarray:
        """Drop the corners of a path ``(K, 2)`` that line of sight can skip (string pulling)."""
        if len(pts) <= 2:
            return np.asarray(pts, dtype=np.float64)
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            # the farthest corner visible from pts[i] (binary search would miss gaps)
            cand = np.arange(len(pts) - 1, i, -1)
            vis = self.segments_free(np.repeat(pts[i][None], cand.size, axis=0), pts[cand])
            j = int(cand[np.argmax(vis)]) if vis.any() else i + 1
            out.append(pts[j])
            i = j
        return np.array(out)


class _HeapGraph:
    """Every move of a grid of ``shape`` cells as a sparse graph for SciPy's Dijkstra
    search: ``src``, ``dst`` (cell numbers), the corners each cuts, its ``length`` in
    cells; ``csr.data[k]`` is the weight of move ``order[k]``."""

    def __init__(self, shape: tuple[int, int]) -> None:
        nx, ny = shape
        idx = np.arange(nx * ny).reshape(nx, ny)
        src, dst, length = [], [], []
        for (di, dj), step in zip(_MOVES, _STEP, strict=True):
            a = idx[max(0, -di) : nx - max(0, di), max(0, -dj) : ny - max(0, dj)]
            b = idx[max(0, di) : nx + min(0, di), max(0, dj) : ny + min(0, dj)]
            src.append(a.ravel())
            dst.append(b.ravel())
            length.append(np.full(a.size, step))
        self.src, self.dst = np.concatenate(src), np.concatenate(dst)
        self.length = np.concatenate(length)
        n = nx * ny
        order = np.arange(1, self.src.size + 1, dtype=np.float64)
        self.csr = csr_matrix((order, (self.src, self.dst)), shape=(n, n))
        self.order = self.csr.data.astype(np.int64) - 1
        si, sj = np.divmod(self.src, ny)
        ti, tj = np.divmod(self.dst, ny)
        diag = (si != ti) & (sj != tj)
        self.corner_a = np.where(diag, si * ny + tj, self.src)
        self.corner_b = np.where(diag, ti * ny + sj, self.dst)
