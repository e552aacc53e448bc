"""How hard a tunnel world is, from its obstacles' shapes alone (the idea of BARN's measures).

A *tunnel* is the strip ``across = (x_lo, x_hi)`` of the horizontal plane at the flight
altitude between a start and a goal on opposite sides of the clutter (the benchmark's closed
worlds: the side walls' inner faces bound it). The measures are of the obstacles' exact
sections in that plane (:func:`sections`): a vertical cylinder's is a disc, a box turned
about z only is its rectangle, a sphere's the disc of radius ``sqrt(r^2 - dz^2)``; no shape
is replaced by a sphere it is not, and a shape whose section is not one of these (a tilted
pole, a mesh, an ellipsoid) is refused. For full-height obstacles (trunks, walls) the
section is the whole story; elsewhere it is the plane's.

- :func:`bottleneck`: the widest channel on the best way through, in metres: the largest
  ``w`` such that a disc of diameter ``w`` passes from the start's end of the strip to the
  goal's. Exact: the way is blocked for a disc of diameter ``w`` exactly when a chain of
  sections, each less than ``w`` from the next, joins one side of the strip to the other,
  so the bottleneck is the least, over such chains, of the chain's widest link (the minimax
  path between the two sides in the graph of surface-to-surface distances, found by
  Kruskal's order). Two trunks ``d`` apart in a strip that leaves them no way round: ``d``
  less their radii. An empty strip: its width.
- :func:`clearance_map`: the exact distance from cell centres of a grid over the tunnel to
  the nearest section or side.
- :func:`mean_clearance`: BARN's distance to the closest obstacle, averaged over the free
  cells.
- :func:`tortuosity`: the shortest way of a disc of radius ``c`` (the drone's size and the
  safety filter's margin) from the start to the goal, over the straight line: a grid search
  (8 neighbours) over the cells at least ``c`` from everything, then shortened where the
  exact segment distances allow (each step as far ahead as the segment stays ``c`` clear).
  Longer than the true shortest way by a fraction of the cell at each corner; ``inf`` where
  no way exists (where the bottleneck is narrower than the drone needs; a world whose
  bottleneck is within a cell of that may read ``inf`` too: the grid misses the gap).
- :func:`difficulty`: all of them for a tunnel and a drone, and whether it passes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError

__all__ = [
    "Difficulty",
    "Disc",
    "Polygon",
    "Tunnel",
    "bottleneck",
    "clearance_map",
    "difficulty",
    "mean_clearance",
    "sections",
    "tortuosity",
]


@dataclass(frozen=True)
class Disc:
    """A disc in the plane: ``centre`` ``(2,)`` [m], ``radius`` [m]."""

    centre: np.ndarray
    radius: float


@dataclass(frozen=True)
class Polygon:
    """A convex polygon in the plane: ``vertices`` ``(K, 2)`` [m], counter-clockwise."""

    vertices: np.ndarray


Section = Disc | Polygon


@dataclass(frozen=True)
class Tunnel:
    """The strip between ``across`` ``(x_lo, x_hi)`` [m] from ``start`` to ``goal`` ``(2,)``
    [m]: the start below every section in y, the goal above it."""

    across: tuple[float, float]
    start: np.ndarray
    goal: np.ndarray

    @property
    def width(self) -> float:
        """The strip's width [m]."""
        return float(self.across[1] - self.across[0])


# ------------------------------------------------------------ plane geometry
def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(P,)`` distance [m] from points ``(P, 2)`` to the segment ``ab``."""
    d = b - a
    t = np.clip(((p - a) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + t[:, None] * d), axis=1))


def _edges(poly: Polygon) -> list[tuple[np.ndarray, np.ndarray]]:
    v = poly.vertices
    return [(v[k], v[(k + 1) % len(v)]) for k in range(len(v))]


def _inside(poly: Polygon, p: np.ndarray) -> np.ndarray:
    """``(P,)`` whether points ``(P, 2)`` lie in the (counter-clockwise) polygon."""
    inside = np.ones(len(p), dtype=bool)
    for a, b in _edges(poly):
        inside &= (b[0] - a[0]) * (p[:, 1] - a[1]) - (b[1] - a[1]) * (p[:, 0] - a[0]) >= 0.0
    return inside


def point_distance(section: Section, p: np.ndarray) -> np.ndarray:
    """``(P,)`` distance [m] from points ``(P, 2)`` to ``section`` (0 inside it)."""
    p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
    if isinstance(section, Disc):
        return np.maximum(np.linalg.norm(p - section.centre, axis=1) - section.radius, 0.0)
    d = np.min([_point_segment(p, a, b) for a, b in _edges(section)], axis=0)
    return np.where(_inside(section, p), 0.0, d)


def _segment_distance(section: Section, a: np.ndarray, b: np.ndarray) -> float:
    """Distance [m] from the segment ``ab`` to ``section`` (0 where they meet)."""
    from mjswarm.world.families import segment_gap

    if isinstance(section, Disc):
        return max(float(_point_segment(section.centre[None], a, b)[0]) - section.radius, 0.0)
    if _inside(section, np.array([a]))[0]:
        return 0.0
    return min(segment_gap(a, b, p, q) for p, q in _edges(section))


def gap(s: Section, t: Section) -> float:
    """The free distance [m] between two sections, surface to surface (0 where they meet)."""
    if isinstance(s, Disc) and isinstance(t, Disc):
        return max(float(np.linalg.norm(s.centre - t.centre)) - s.radius - t.radius, 0.0)
    if isinstance(s, Disc):
        return max(float(point_distance(t, s.centre[None])[0]) - s.radius, 0.0)
    if isinstance(t, Disc):
        return gap(t, s)
    if _inside(s, t.vertices).any() or _inside(t, s.vertices).any():
        return 0.0
    return min(_segment_distance(s, a, b) for a, b in _edges(t))


def _x_extent(s: Section) -> tuple[float, float]:
    if isinstance(s, Disc):
        return float(s.centre[0] - s.radius), float(s.centre[0] + s.radius)
    return float(s.vertices[:, 0].min()), float(s.vertices[:, 0].max())


def _y_extent(s: Section) -> tuple[float, float]:
    if isinstance(s, Disc):
        return float(s.centre[1] - s.radius), float(s.centre[1] + s.radius)
    return float(s.vertices[:, 1].min()), float(s.vertices[:, 1].max())


# ------------------------------------------------------------------ sections
def sections(obstacles: Sequence[Any], altitude: float) -> list[Section]:
    """The exact sections of parsed obstacles (:class:`mjswarm.scene.mission.Obstacle`) by
    the plane ``z = altitude`` [m] as they stand at the start (none where one does not reach
    the plane).

    Raises:
        ConfigError: a shape whose section is not a disc or a rectangle (a capsule, an
            ellipsoid, a mesh, a cylinder or a box turned other than about z).
    """
    out: list[Section] = []
    for ob in obstacles:
        rot = ob.rot
        dz = altitude - float(ob.pos[2])
        upright = bool(np.allclose(rot[:, 2], [0.0, 0.0, 1.0], rtol=0.0, atol=1e-9))
        centre = np.asarray(ob.pos[:2], dtype=np.float64)
        size = ob.size
        if ob.shape == "sphere":
            if abs(dz) < size[0]:
                out.append(Disc(centre, math.sqrt(size[0] ** 2 - dz**2)))
        elif ob.shape == "cylinder" and upright:
            if abs(dz) <= size[1]:
                out.append(Disc(centre, float(size[0])))
        elif ob.shape == "box" and upright:
            if abs(dz) <= size[2]:
                hx, hy = float(size[0]), float(size[1])
                corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
                out.append(Polygon(centre + corners @ rot[:2, :2].T))
        else:
            raise ConfigError(
                f"difficulty: obstacle {ob.name} ({ob.shape}, as turned) has no exact section "
                "measured here (spheres, upright cylinders and boxes turned about z only)"
            )
    return out


def _in_strip(tunnel: Tunnel, found: Sequence[Section]) -> list[Section]:
    """The sections that reach into the strip (those wholly beyond a side are the sides' own,
    such as the side walls); refuses one that reaches past the start or the goal in y."""
    lo, hi = tunnel.across
    y0, y1 = sorted((float(tunnel.start[1]), float(tunnel.goal[1])))
    out = []
    for s in found:
        a, b = _x_extent(s)
        if b <= lo or a >= hi:
            continue
        c, d = _y_extent(s)
        if c <= y0 or d >= y1:
            raise ConfigError(
                f"difficulty: a section reaches past the start or the goal (y {c:.2f} to "
                f"{d:.2f} m, the tunnel {y0:.2f} to {y1:.2f} m): not a tunnel world"
            )
        out.append(s)
    return out


# ------------------------------------------------------------------ measures
def bottleneck(tunnel: Tunnel, found: Sequence[Section]) -> float:
    """The widest channel [m] on the best way along the strip (exact; see the module)."""
    inside = _in_strip(tunnel, found)
    lo, hi = tunnel.across
    n = len(inside)
    left, right = n, n + 1
    links: list[tuple[float, int, int]] = [(tunnel.width, left, right)]
    for i, s in enumerate(inside):
        a, b = _x_extent(s)
        links.append((max(a - lo, 0.0), left, i))
        links.append((max(hi - b, 0.0), i, right))
        links += [(gap(s, inside[j]), i, j) for j in range(i + 1, n)]
    parent = list(range(n + 2))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for w, i, j in sorted(links, key=lambda link: link[0]):
        parent[root(i)] = root(j)
        if root(left) == root(right):
            return float(w)
    raise AssertionError("the direct link joins the sides")  # pragma: no cover


@dataclass(frozen=True)
class ClearanceMap:
    """Exact clearances at cell centres over a tunnel.

    Attributes:
        x, y: ``(NX,)``, ``(NY,)`` the cell centres [m].
        clearance: ``(NY, NX)`` distance [m] from each centre to the nearest section or side
            (0 inside a section).
        cell: the cell's edge [m].
    """

    x: np.ndarray
    y: np.ndarray
    clearance: np.ndarray
    cell: float


def clearance_map(tunnel: Tunnel, found: Sequence[Section], *, cell: float = 0.1) -> ClearanceMap:
    """Clearances at the centres of square cells of edge about ``cell`` [m] that fill the
    strip from the start's cross-section to the goal's."""
    if not (math.isfinite(cell) and cell > 0.0):
        raise ConfigError(f"difficulty: cell must be > 0, got {cell!r}")
    inside = _in_strip(tunnel, found)
    lo, hi = tunnel.across
    y0, y1 = sorted((float(tunnel.start[1]), float(tunnel.goal[1])))
    nx, ny = max(1, round((hi - lo) / cell)), max(1, round((y1 - y0) / cell))
    x = lo + (np.arange(nx) + 0.5) * (hi - lo) / nx
    y = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    pts = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    clear = np.minimum(pts[:, 0] - lo, hi - pts[:, 0])
    for s in inside:
        a, b = _x_extent(s)
        c, d = _y_extent(s)
        near = (pts[:, 0] > a - clear) & (pts[:, 0] < b + clear)
        near &= (pts[:, 1] > c - clear) & (pts[:, 1] < d + clear)
        if near.any():
            clear[near] = np.minimum(clear[near], point_distance(s, pts[near]))
    return ClearanceMap(x, y, clear.reshape(ny, nx), float((hi - lo) / nx))


def mean_clearance(grid: ClearanceMap) -> float:
    """The mean distance [m] to the nearest obstacle or side over the free cells."""
    free = grid.clearance[grid.clearance > 0.0]
    return float(free.mean()) if free.size else 0.0


def tortuosity(
    tunnel: Tunnel, found: Sequence[Section], grid: ClearanceMap, *, clearance: float
) -> float:
    """The shortest way [m] of a disc of radius ``clearance`` [m] from the start to the goal
    over their straight distance (``inf``: none); see the module for the method."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    inside = _in_strip(tunnel, found)
    free = grid.clearance >= clearance
    ny, nx = free.shape
    index = np.full(free.shape, -1)
    index[free] = np.arange(int(free.sum()))
    rows, cols, cost = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        c0, c1 = max(0, -dx), nx - max(0, dx)  # cells (r, c) whose (r + dy, c + dx) exists
        here, there = (slice(0, ny - dy), slice(c0, c1)), (slice(dy, ny), slice(c0 + dx, c1 + dx))
        both = free[here] & free[there]
        if dx and dy:  # a diagonal step also needs both cells beside it free
            both &= free[here[0], there[1]] & free[there[0], here[1]]
        i, j = index[here][both], index[there][both]
        rows += [i, j]
        cols += [j, i]
        cost += [np.full(len(i), grid.cell * math.hypot(dx, dy))] * 2
    count = int(free.sum())
    start, goal = _nearest_free(grid, free, tunnel.start), _nearest_free(grid, free, tunnel.goal)
    if start is None or goal is None:
        return math.inf
    graph = coo_matrix(
        (np.concatenate(cost), (np.concatenate(rows), np.concatenate(cols))), (count, count)
    ).tocsr()
    dist, pred = dijkstra(graph, indices=index[start], return_predecessors=True)
    if not np.isfinite(dist[index[goal]]):
        return math.inf
    cells = np.argwhere(free)
    chain, k = [], int(index[goal])
    while k >= 0:
        chain.append(k)
        k = int(pred[k])
    centres = [np.array([grid.x[cells[k][1]], grid.y[cells[k][0]]]) for k in reversed(chain)]
    points = [np.asarray(tunnel.start, float), *centres, np.asarray(tunnel.goal, float)]
    length = _shortened(points, inside, tunnel, clearance)
    return length / float(np.linalg.norm(np.asarray(tunnel.goal) - np.asarray(tunnel.start)))


def _nearest_free(grid: ClearanceMap, free: np.ndarray, p: np.ndarray) -> tuple[int, int] | None:
    """The free cell ``(row, col)`` whose centre is nearest ``p`` (None: no free cell)."""
    if not free.any():
        return None
    cells = np.argwhere(free)
    d = np.hypot(grid.x[cells[:, 1]] - p[0], grid.y[cells[:, 0]] - p[1])
    r, c = cells[int(np.argmin(d))]
    return int(r), int(c)


def _shortened(
    points: list[np.ndarray], inside: Sequence[Section], tunnel: Tunnel, clearance: float
) -> float:
    """The length [m] of the polyline through ``points`` pulled taut: each step taken as far
    along it as the straight segment stays ``clearance`` from every section and side, the
    result sampled again at the points' spacing and pulled again from the other end and
    back, until it shortens by less than a micrometre (or 30 times)."""
    lo, hi = tunnel.across
    discs = [s for s in inside if isinstance(s, Disc)]
    polygons = [s for s in inside if isinstance(s, Polygon)]
    centres = np.array([d.centre for d in discs]).reshape(-1, 2)
    reach = np.array([d.radius for d in discs]) + clearance - 1e-12
    step = min(
        (float(np.linalg.norm(b - a)) for a, b in zip(points, points[1:], strict=False)),
        default=1.0,
    )
    step = max(step, 1e-3)

    def clear(a: np.ndarray, b: np.ndarray) -> bool:
        if min(a[0], b[0]) < lo + clearance - 1e-12 or max(a[0], b[0]) > hi - clearance + 1e-12:
            return False
        if len(discs) and bool(np.any(_point_segment(centres, a, b) < reach)):
            return False
        return all(_segment_distance(s, a, b) >= clearance - 1e-12 for s in polygons)

    def pull(pts: list[np.ndarray]) -> list[np.ndarray]:
        out, k = [pts[0]], 1
        while k < len(pts):
            j = k
            while j + 1 < len(pts) and clear(out[-1], pts[j + 1]):
                j += 1
            out.append(pts[j])
            k = j + 1
        return out

    def length(pts: list[np.ndarray]) -> float:
        return float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:], strict=False)))

    def sampled(pts: list[np.ndarray]) -> list[np.ndarray]:
        out = [pts[0]]
        for a, b in zip(pts, pts[1:], strict=False):
            n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
            out += [a + (b - a) * (k / n) for k in range(1, n + 1)]
        return out

    taut = pull(points)
    for _ in range(30):  # back and forth: a vertex left where a step stopped is pulled out
        again = pull(sampled(taut)[::-1])[::-1]
        again = pull(sampled(again))
        if length(again) > length(taut) - 1e-6:
            return min(length(again), length(taut))
        taut = again
    return length(taut)


# --------------------------------------------------------------- all of them
@dataclass(frozen=True)
class Difficulty:
    """A tunnel world's measures for a drone (see the module).

    Attributes:
        bottleneck: the widest channel on the best way through [m].
        need: the width the drone needs [m]: twice its collision radius plus the safety
            filter's obstacle margin.
        passable: ``bottleneck >= need``: some way fits the drone.
        mean_clearance: mean distance to the nearest obstacle over the free space [m].
        tortuosity: the drone's shortest way over the straight line (``inf``: none).
        sections: how many obstacle sections lie in the strip.
    """

    bottleneck: float
    need: float
    passable: bool
    mean_clearance: float
    tortuosity: float
    sections: int


def difficulty(
    tunnel: Tunnel,
    found: Sequence[Section],
    *,
    drone_radius: float,
    margin: float,
    cell: float = 0.1,
) -> Difficulty:
    """The measures of ``tunnel`` with the sections ``found`` for a drone of collision
    radius ``drone_radius`` [m] kept ``margin`` [m] from every surface."""
    for value, name in ((drone_radius, "drone_radius"), (margin, "margin")):
        if not (math.isfinite(value) and value >= 0.0):
            raise ConfigError(f"difficulty: {name} must be >= 0, got {value!r}")
    grid = clearance_map(tunnel, found, cell=cell)
    width = bottleneck(tunnel, found)
    reach = drone_radius + margin
    passable = width >= 2.0 * reach
    # the grid's way agrees with the exact bottleneck but within a cell of it (cells of
    # two sides of a barrier that narrow may neighbour each other): the bottleneck decides
    way = tortuosity(tunnel, found, grid, clearance=reach) if passable else math.inf
    return Difficulty(
        bottleneck=width,
        need=2.0 * reach,
        passable=passable,
        mean_clearance=mean_clearance(grid),
        tortuosity=way,
        sections=len(_in_strip(tunnel, found)),
    )


def mission_difficulty(
    mission: Any, across: tuple[float, float], *, cell: float = 0.1
) -> Difficulty:
    """:func:`difficulty` of a parsed mission (:class:`mjswarm.scene.mission.Mission`) in the
    strip ``across`` [m]: from the leader's start to the target at the leader's start
    altitude, for its largest airframe's collision radius and its safety filter's obstacle
    margin (``safety.margin``).

    Raises:
        ConfigError: a moving obstacle (the measures are of a world that stands still), or
            what :func:`sections` and the tunnel refuse.
    """
    from mjswarm.vehicle.airframe import check_airframe

    if any(ob.moving for ob in mission.obstacles):
        raise ConfigError("difficulty: the world has moving obstacles; measured: static ones")
    drones = mission.drones
    start = np.asarray(drones.start[drones.leader], dtype=np.float64)
    radius = max(check_airframe(src.text, src.where).collision_radius for src, _ in drones.groups)
    tunnel = Tunnel(across, start[:2], np.asarray(mission.target.pos[:2], dtype=np.float64))
    found = sections(mission.obstacles, float(start[2]))
    return difficulty(
        tunnel, found, drone_radius=float(radius), margin=float(mission.safety.margin), cell=cell
    )
