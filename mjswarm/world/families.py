"""Seeded world families: obstacles that fill a band of the ground between two places.

A family is a function ``fill(rng, band, params) -> Filled`` registered in :data:`WORLD_FAMILIES`
with its parameters' frozen dataclass. It places obstacle mappings (the entries of a
mission's ``obstacles`` list) in a :class:`Band`: a rectangle on the ground, ``across`` by
``along`` metres in its own frame, turned about z by a multiple of 90 deg, from the floor
to the ceiling. The same generator state gives the same obstacles. A mission's ``world:``
section (:mod:`mjswarm.scene.mission`) makes the band the slab of the arena between the
drones' starts and the target, and passes a ``clear`` test that refuses any obstacle
whose exact surface comes too close to a start or the goal;
:mod:`mjswarm.experiments.worlds` flies the same families in its own benchmark missions.

The families:

- ``forest``: full-height cylindrical trunks, at least ``min_gap`` metres of free air
  between trunk surfaces, placed by rejection sampling;
- ``city``: box buildings on a grid of blocks separated by streets of random width;
- ``wall``: one wall across the band at mid-band, with one gap of ``gap`` metres;
- ``doorway``: one full-height wall across the band, longer than it, with one door of
  ``width`` by ``height`` metres from the floor;
- ``swap``: the antipodal circle swap: ``drones`` starts on a circle, each drone's goal the
  opposite point, with optional static and moving spheres inside the circle (the family
  places the drones: :attr:`Filled.starts`, :attr:`Filled.goals`);
- ``spheres``: random spheres at the flight altitude, static or moving;
- ``capsules``: tilted poles planted in the ground, at least ``min_gap`` metres apart seen
  from above;
- ``rocks``: convex boulders (``mesh`` obstacles given inline as ``parts``).

A user's own family registers like the others::

    from mjswarm.world.families import WORLD_FAMILIES, WorldFamily

    WORLD_FAMILIES.register("posts", WorldFamily(PostsParams, fill_posts))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_number

__all__ = [
    "WORLD_FAMILIES",
    "Band",
    "CapsulesParams",
    "CityParams",
    "DoorwayParams",
    "Filled",
    "ForestParams",
    "RocksParams",
    "SpheresParams",
    "SwapParams",
    "WallParams",
    "SIDE_WALL",
    "WorldFamily",
    "segment_gap",
    "side_walls",
]

Obstacle = dict[str, Any]

#: the turns a band may have about z [deg]: its ``along`` axis is world +y, -x, -y or +x
BAND_YAWS = (0, 90, 180, -90)
#: thickness [m] of the walls that close a band at its sides (:func:`side_walls`): the
#: wall family's own
SIDE_WALL = 0.5


@dataclass(frozen=True)
class Band:
    """Where a family places its obstacles.

    Attributes:
        across: ``(lo, hi)`` extent [m] across the flight, the band frame's u axis.
        along: ``(lo, hi)`` extent [m] along the flight, its v axis.
        yaw_deg: the band frame turned about z from the world's, one of
            :data:`BAND_YAWS` (0: u is world x, v is world y; 90: v is world -x).
        altitude: the flight altitude [m] (spheres sit at it, rocks below it).
        floor: z of the ground [m].
        ceiling: z of the arena's top [m] (full-height obstacles reach it).
        clear: ``obstacle mapping -> bool``: False refuses it (default: every one kept).
    """

    across: tuple[float, float]
    along: tuple[float, float]
    yaw_deg: int = 0
    altitude: float = 4.0
    floor: float = 0.0
    ceiling: float = 40.0
    clear: Callable[[Obstacle], bool] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.yaw_deg not in BAND_YAWS:
            raise ConfigError(f"band yaw_deg: one of {BAND_YAWS}, got {self.yaw_deg!r}")
        for name in ("across", "along"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise ConfigError(f"band {name}: expected lo < hi, got ({lo}, {hi})")

    @property
    def area(self) -> float:
        """The band's area on the ground [m^2]."""
        return (self.across[1] - self.across[0]) * (self.along[1] - self.along[0])

    def xy(self, u: float, v: float) -> tuple[float, float]:
        """World ``(x, y)`` [m] of band point ``(u, v)`` (exact: the turns are quarter turns)."""
        if self.yaw_deg == 0:
            return u, v
        if self.yaw_deg == 180:
            return -u, -v
        if self.yaw_deg == 90:
            return -v, u
        return v, -u

    def extent(self, hu: float, hv: float) -> tuple[float, float]:
        """World half-extents ``(hx, hy)`` [m] of a box of half-extents ``(hu, hv)``."""
        return (hv, hu) if self.yaw_deg in (90, -90) else (hu, hv)

    def bounds(self) -> tuple[list[float], list[float]]:
        """The band's world ``(lower xy, upper xy)`` [m]."""
        corners = [self.xy(u, v) for u in self.across for v in self.along]
        xs, ys = [c[0] for c in corners], [c[1] for c in corners]
        return [min(xs), min(ys)], [max(xs), max(ys)]

    def keeps(self, obstacle: Obstacle) -> bool:
        """Whether ``obstacle`` passes the band's ``clear`` test."""
        return self.clear is None or bool(self.clear(obstacle))


@dataclass(frozen=True)
class Filled:
    """What a family placed: the obstacle mappings and a one-line description; a family
    that places the drones too (``swap``) gives their starts and each drone's own goal.

    Attributes:
        obstacles: the obstacle mappings.
        description: one line.
        starts: ``(N, 3)`` the drones' starts [m] (None: the mission's).
        goals: ``(N, 3)`` each drone's goal [m] (None: the mission's target and formation).
    """

    obstacles: list[Obstacle]
    description: str = ""
    starts: np.ndarray | None = None
    goals: np.ndarray | None = None


@dataclass(frozen=True)
class WorldFamily:
    """A registered family: its parameters' frozen dataclass and the function that fills.

    Attributes:
        params: a frozen dataclass whose fields are the family's parameters (checked in
            its ``__post_init__``); a mission's ``world:`` keys besides ``family``,
            ``seed`` and ``clear`` fill it.
        fill: ``(rng, band, params) -> Filled``; draws only from ``rng``.
    """

    params: type
    fill: Callable[[np.random.Generator, Band, Any], Filled]


#: World families by name (``WORLD_FAMILIES.get("forest")``).
WORLD_FAMILIES: Registry[WorldFamily] = Registry("world family")


def _family(name: str, params: type) -> Callable[[Callable[..., Filled]], Callable[..., Filled]]:
    def add(fill: Callable[..., Filled]) -> Callable[..., Filled]:
        WORLD_FAMILIES.register(name, WorldFamily(params, fill))
        return fill

    return add


def side_walls(
    band: Band, along: tuple[float, float], *, thickness: float = SIDE_WALL
) -> list[Obstacle]:
    """The two walls that close ``band`` at its sides: boxes from the floor to the ceiling,
    ``thickness`` [m] thick, their inner faces on the band's sides (``across``), reaching
    along the flight over ``along`` ``(lo, hi)`` [m] of the band's frame (the arena's
    length and more, so that no way leads round their ends) plus ``thickness`` at each
    end. Between them every way along the flight crosses the band.
    """
    _positive(thickness, "thickness")
    lo, hi = along
    v0, v1 = min(lo, band.along[0]) - thickness, max(hi, band.along[1]) + thickness
    z0, z1 = band.floor, band.ceiling
    out = []
    for u in (band.across[0] - thickness / 2, band.across[1] + thickness / 2):
        hx, hy = band.extent(thickness / 2, (v1 - v0) / 2)
        x, y = band.xy(u, (v0 + v1) / 2)
        out.append(
            {"shape": "box", "half_size": [hx, hy, (z1 - z0) / 2], "pos": [x, y, (z0 + z1) / 2]}
        )
    return out


# ------------------------------------------------------------------ checks
def _positive(value: Any, name: str) -> None:
    check_number(value, name, positive=True)


def _nonnegative(value: Any, name: str) -> None:
    check_number(value, name, minimum=0.0)


def _range(value: Any, name: str, *, minimum: float = 0.0, positive: bool = True) -> None:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigError(f"{name}: expected [low, high], got {value!r}")
    lo = check_number(value[0], f"{name}[0]", minimum=minimum, positive=positive)
    hi = check_number(value[1], f"{name}[1]", minimum=minimum, positive=positive)
    if hi < lo:
        raise ConfigError(f"{name}: low must be <= high, got {list(value)}")


def _count(value: Any, name: str) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ConfigError(f"{name}: expected a whole number >= 0, got {value!r}")


def _how_many(count: int | None, density: float, band: Band) -> int:
    """``count`` when given, else ``density`` [1/m^2] times the band's area, rounded."""
    return int(count) if count is not None else int(round(density * band.area))


def _uniform(rng: np.random.Generator, span: tuple[float, float]) -> float:
    return float(rng.uniform(*span))


# ------------------------------------------------------------------ forest
@dataclass(frozen=True)
class ForestParams:
    """``forest``: full-height trunks.

    Attributes:
        density: trunks per square metre of band [1/m^2] (used when ``trunks`` is not
            given; fewer when the spacing rule cannot fit them).
        trunks: how many trunks to place (None: from ``density``).
        radius: range of trunk radii [m].
        min_gap: least free distance between two trunk surfaces [m].
        height: trunk height [m] (None: from the floor to the ceiling).
    """

    density: float = 0.02
    trunks: int | None = None
    radius: tuple[float, float] = (0.15, 0.4)
    min_gap: float = 1.2
    height: float | None = None

    def __post_init__(self) -> None:
        _nonnegative(self.density, "density")
        _count(self.trunks, "trunks")
        _range(self.radius, "radius")
        _nonnegative(self.min_gap, "min_gap")
        if self.height is not None:
            _positive(self.height, "height")


@_family("forest", ForestParams)
def forest(rng: np.random.Generator, band: Band, p: ForestParams) -> Filled:
    """Trunks by rejection sampling, ``min_gap`` of free air between any two surfaces."""
    trunks = _how_many(p.trunks, p.density, band)
    height = band.ceiling - band.floor if p.height is None else float(p.height)
    placed: list[tuple[float, float, float]] = []
    xs, ys, rs = np.empty(trunks), np.empty(trunks), np.empty(trunks)
    obstacles: list[Obstacle] = []
    for _ in range(200 * trunks):
        if len(placed) == trunks:
            break
        r = _uniform(rng, p.radius)
        u, v = _uniform(rng, band.across), _uniform(rng, band.along)
        x, y = band.xy(u, v)
        k = len(placed)
        if k and not np.all(np.hypot(x - xs[:k], y - ys[:k]) - r - rs[:k] >= p.min_gap):
            continue
        ob = {
            "shape": "cylinder",
            "radius": r,
            "half_height": height / 2,
            "pos": [x, y, band.floor + height / 2],
        }
        if not band.keeps(ob):
            continue
        xs[k], ys[k], rs[k] = x, y, r
        placed.append((x, y, r))
        obstacles.append(ob)
    return Filled(
        obstacles,
        f"{len(placed)} trunks, {len(placed) / band.area:.3f} per m^2, "
        f">= {p.min_gap} m between surfaces",
    )


# -------------------------------------------------------------------- city
@dataclass(frozen=True)
class CityParams:
    """``city``: box buildings on a grid of blocks.

    Attributes:
        street: range of street widths [m] (each street its own).
        block: range of building footprints' edge lengths [m].
        height: range of building heights [m].
    """

    street: tuple[float, float] = (6.0, 10.0)
    block: tuple[float, float] = (4.0, 10.0)
    height: tuple[float, float] = (8.0, 30.0)

    def __post_init__(self) -> None:
        _range(self.street, "street", positive=False)
        _range(self.block, "block")
        _range(self.height, "height")


@_family("city", CityParams)
def city(rng: np.random.Generator, band: Band, p: CityParams) -> Filled:
    """Blocks along each axis separated by streets; one building per block."""

    def cuts(lo: float, hi: float) -> list[tuple[float, float]]:
        """Blocks along one axis, separated by streets; the first street is at ``lo``."""
        out: list[tuple[float, float]] = []
        at = lo + _uniform(rng, p.street) / 2
        while True:
            size = _uniform(rng, p.block)
            if at + size > hi:
                return out
            out.append((at, at + size))
            at += size + _uniform(rng, p.street)

    obstacles = []
    for u0, u1 in cuts(*band.across):
        for v0, v1 in cuts(*band.along):
            h = _uniform(rng, p.height)
            hx, hy = band.extent((u1 - u0) / 2, (v1 - v0) / 2)
            x, y = band.xy((u0 + u1) / 2, (v0 + v1) / 2)
            ob = {"shape": "box", "half_size": [hx, hy, h / 2], "pos": [x, y, band.floor + h / 2]}
            if band.keeps(ob):
                obstacles.append(ob)
    return Filled(obstacles, f"{len(obstacles)} buildings, streets {p.street[0]}-{p.street[1]} m")


# -------------------------------------------------------------------- wall
@dataclass(frozen=True)
class WallParams:
    """``wall``: one wall across the band with one gap; the gap's place is drawn.

    Attributes:
        gap: width of the opening [m].
        thickness: wall thickness [m].
        height: wall height [m] (None: from the floor to the ceiling).
        overhang: how far the wall reaches beyond each side of the band [m].
    """

    gap: float = 5.0
    thickness: float = 0.5
    height: float | None = None
    overhang: float = 0.0

    def __post_init__(self) -> None:
        _positive(self.gap, "gap")
        _positive(self.thickness, "thickness")
        if self.height is not None:
            _positive(self.height, "height")
        _nonnegative(self.overhang, "overhang")


@_family("wall", WallParams)
def wall(rng: np.random.Generator, band: Band, p: WallParams) -> Filled:
    """Two pieces at mid-band; the gap's centre in the middle half of the band's width."""
    lo, hi = band.across
    height = band.ceiling - band.floor if p.height is None else float(p.height)
    v = 0.5 * (band.along[0] + band.along[1])
    left, right = lo - p.overhang, hi + p.overhang
    quarter = (hi - lo) / 4
    centre = _uniform(rng, (lo + quarter, hi - quarter))
    pieces = [(left, centre - p.gap / 2), (centre + p.gap / 2, right)]
    obstacles = []
    for u0, u1 in pieces:
        hx, hy = band.extent((u1 - u0) / 2, p.thickness / 2)
        x, y = band.xy((u0 + u1) / 2, v)
        ob = {
            "shape": "box",
            "half_size": [hx, hy, height / 2],
            "pos": [x, y, band.floor + height / 2],
        }
        if u1 > u0 and band.keeps(ob):
            obstacles.append(ob)
    where = "x" if band.yaw_deg in (0, 180) else "y"
    at = band.xy(centre, v)[0 if where == "x" else 1]
    return Filled(obstacles, f"a wall with one {p.gap:g} m gap centred at {where} = {at:.2f} m")


# ----------------------------------------------------------------- doorway
@dataclass(frozen=True)
class DoorwayParams:
    """``doorway``: a full-height wall across the band with one door; the door's place is drawn.

    Attributes:
        width: the door's width [m].
        height: the door's height from the floor [m] (above the flight altitude to fly
            through level).
        thickness: the wall's thickness [m].
        overhang: how far the wall reaches beyond each side of the band [m] (longer than
            the benchmark missions' arena by default: no way around).
    """

    width: float = 2.0
    height: float = 6.0
    thickness: float = 0.5
    overhang: float = 30.0

    def __post_init__(self) -> None:
        _positive(self.width, "width")
        _positive(self.height, "height")
        _positive(self.thickness, "thickness")
        _nonnegative(self.overhang, "overhang")


@_family("doorway", DoorwayParams)
def doorway(rng: np.random.Generator, band: Band, p: DoorwayParams) -> Filled:
    """Three boxes at mid-band: left of the door, right of it, and the lintel above it (none
    when the door reaches the ceiling); the door's centre in the middle half of the band."""
    lo, hi = band.across
    v = 0.5 * (band.along[0] + band.along[1])
    quarter = (hi - lo) / 4
    centre = _uniform(rng, (lo + quarter, hi - quarter))
    top = min(band.floor + p.height, band.ceiling)
    d0, d1 = centre - p.width / 2, centre + p.width / 2
    # (u0, u1, z0, z1) of each piece
    pieces = [
        (lo - p.overhang, d0, band.floor, band.ceiling),
        (d1, hi + p.overhang, band.floor, band.ceiling),
        (d0, d1, top, band.ceiling),
    ]
    obstacles = []
    for u0, u1, z0, z1 in pieces:
        if u1 <= u0 or z1 <= z0:
            continue
        hx, hy = band.extent((u1 - u0) / 2, p.thickness / 2)
        x, y = band.xy((u0 + u1) / 2, v)
        ob = {"shape": "box", "half_size": [hx, hy, (z1 - z0) / 2], "pos": [x, y, (z0 + z1) / 2]}
        if band.keeps(ob):
            obstacles.append(ob)
    return Filled(obstacles, f"a wall with one {p.width:g} m x {p.height:g} m door")


# ----------------------------------------------------------------- spheres
@dataclass(frozen=True)
class SpheresParams:
    """``spheres``: random spheres at the flight altitude, static or moving.

    Attributes:
        density: spheres per square metre of band [1/m^2] (used when ``count`` is not
            given).
        count: number of spheres (None: from ``density``).
        radius: range of radii [m].
        moving: constant-velocity spheres, reflected at the band's edges.
        speed_range: range of their speeds [m/s].
    """

    density: float = 0.0133
    count: int | None = None
    radius: tuple[float, float] = (1.0, 2.0)
    moving: bool = False
    speed_range: tuple[float, float] = (0.5, 1.5)

    def __post_init__(self) -> None:
        _nonnegative(self.density, "density")
        _count(self.count, "count")
        _range(self.radius, "radius")
        if not isinstance(self.moving, (bool, np.bool_)):
            raise ConfigError(f"moving: expected true or false, got {self.moving!r}")
        _range(self.speed_range, "speed_range", positive=False)


@_family("spheres", SpheresParams)
def spheres(rng: np.random.Generator, band: Band, p: SpheresParams) -> Filled:
    """Spheres anywhere in the band at the flight altitude (a refused draw is drawn again)."""
    count = _how_many(p.count, p.density, band)
    z = band.altitude
    lower, upper = band.bounds()
    obstacles: list[Obstacle] = []
    for _ in range(200 * max(count, 1)):
        if len(obstacles) == count:
            break
        r = _uniform(rng, p.radius)
        x, y = band.xy(_uniform(rng, band.across), _uniform(rng, band.along))
        ob: Obstacle = {"radius": r, "pos": [x, y, z]}
        if p.moving:
            speed = _uniform(rng, p.speed_range)
            heading = float(rng.uniform(0.0, 2.0 * np.pi))
            ob["motion"] = {
                "type": "linear",
                "velocity": [speed * math.cos(heading), speed * math.sin(heading), 0.0],
                "lower": [lower[0], lower[1], z - 0.5],
                "upper": [upper[0], upper[1], z + 0.5],
            }
        if band.keeps(ob):
            obstacles.append(ob)
    return Filled(obstacles)


# ---------------------------------------------------------------- capsules
@dataclass(frozen=True)
class CapsulesParams:
    """``capsules``: tilted poles planted in the ground, each leaning its own way.

    Attributes:
        density: poles per square metre of band [1/m^2] (used when ``count`` is not given;
            fewer when the spacing rule cannot fit them).
        count: how many poles to place (None: from ``density``).
        radius: range of pole radii [m].
        length: range of axis lengths [m].
        tilt_deg: range of tilts from the vertical [deg].
        min_gap: least free distance between two poles seen from above [m].
    """

    density: float = 0.0167
    count: int | None = None
    radius: tuple[float, float] = (0.2, 0.5)
    length: tuple[float, float] = (8.0, 16.0)
    tilt_deg: tuple[float, float] = (10.0, 40.0)
    min_gap: float = 1.2

    def __post_init__(self) -> None:
        _nonnegative(self.density, "density")
        _count(self.count, "count")
        _range(self.radius, "radius")
        _range(self.length, "length")
        _range(self.tilt_deg, "tilt_deg", positive=False)
        if self.tilt_deg[1] >= 90.0:
            raise ConfigError(f"tilt_deg: must be below 90, got {list(self.tilt_deg)}")
        _nonnegative(self.min_gap, "min_gap")


@_family("capsules", CapsulesParams)
def capsules(rng: np.random.Generator, band: Band, p: CapsulesParams) -> Filled:
    """Each pole tilted by a drawn angle towards a drawn heading (``euler_deg: [0, tilt,
    heading]``), its lower axis end on the floor; the shadows of any two poles' axes keep
    ``min_gap`` of free air between their surfaces (a bound on the free distance in space)."""
    count = _how_many(p.count, p.density, band)
    placed: list[Obstacle] = []
    shadows: list[tuple[np.ndarray, np.ndarray, float]] = []
    for _ in range(200 * count):
        if len(placed) == count:
            break
        r = _uniform(rng, p.radius)
        half = 0.5 * _uniform(rng, p.length)
        tilt = _uniform(rng, p.tilt_deg)
        heading = float(rng.uniform(-180.0, 180.0))
        u, v = _uniform(rng, band.across), _uniform(rng, band.along)
        if band.yaw_deg:
            heading = (heading + band.yaw_deg + 180.0) % 360.0 - 180.0
        axis = _pole_axis(tilt, heading)
        foot = np.array([*band.xy(u, v), band.floor])
        centre = foot + half * axis
        a, b = foot[:2], (foot + 2 * half * axis)[:2]
        if not all(segment_gap(a, b, q0, q1) - r - pr >= p.min_gap for q0, q1, pr in shadows):
            continue
        ob = {
            "shape": "capsule",
            "radius": round(r, 4),
            "half_height": round(half, 4),
            "euler_deg": [0.0, round(tilt, 3), round(heading, 3)],
            "pos": [round(float(x), 4) for x in centre],
        }
        if band.keeps(ob):
            shadows.append((a, b, r))
            placed.append(ob)
    return Filled(
        placed,
        f"{len(placed)} poles tilted {p.tilt_deg[0]:g}-{p.tilt_deg[1]:g} deg, "
        f">= {p.min_gap} m apart",
    )


def _pole_axis(tilt_deg: float, heading_deg: float) -> np.ndarray:
    """The unit axis of a capsule turned by ``euler_deg: [0, tilt, heading]``."""
    t, h = math.radians(tilt_deg), math.radians(heading_deg)
    return np.array([math.sin(t) * math.cos(h), math.sin(t) * math.sin(h), math.cos(t)])


def segment_gap(a: np.ndarray, b: np.ndarray, p: np.ndarray, q: np.ndarray) -> float:
    """Distance [m] between the 2-D segments ``ab`` and ``pq`` (0 when they cross)."""

    def point_segment(x: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> float:
        d = s1 - s0
        t = float(np.clip(np.dot(x - s0, d) / max(float(np.dot(d, d)), 1e-300), 0.0, 1.0))
        return float(np.linalg.norm(x - (s0 + t * d)))

    def cross(o: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
        return float((u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0]))

    d1, d2 = cross(p, q, a), cross(p, q, b)
    d3, d4 = cross(a, b, p), cross(a, b, q)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(
        point_segment(a, p, q),
        point_segment(b, p, q),
        point_segment(p, a, b),
        point_segment(q, a, b),
    )


# ------------------------------------------------------------------- rocks
@dataclass(frozen=True)
class RocksParams:
    """``rocks``: convex boulders, each the hull of points about a drawn ellipsoid.

    A rock's points lie on an ellipsoid of semi-axes drawn from ``size``, pushed in or out
    by up to 15 %; its hull is the rock (one convex part, inline as ``parts``). Centres lie
    in the band at heights from the floor to the flight altitude; any two rocks' bounding
    spheres keep ``min_gap`` apart.

    Attributes:
        density: rocks per square metre of band [1/m^2] (used when ``count`` is not given;
            fewer when the spacing rule cannot fit them).
        count: how many rocks to place (None: from ``density``).
        size: range of the semi-axes [m].
        points: points per rock (>= 8).
        min_gap: least distance between two rocks' bounding spheres [m].
    """

    density: float = 0.0133
    count: int | None = None
    size: tuple[float, float] = (1.0, 3.0)
    points: int = 24
    min_gap: float = 1.5

    def __post_init__(self) -> None:
        _nonnegative(self.density, "density")
        _count(self.count, "count")
        _range(self.size, "size")
        _count(self.points, "points")
        if self.points < 8:
            raise ConfigError(f"points: must be >= 8, got {self.points}")
        _nonnegative(self.min_gap, "min_gap")


@_family("rocks", RocksParams)
def rocks(rng: np.random.Generator, band: Band, p: RocksParams) -> Filled:
    """Rocks by rejection sampling, randomly turned, apart by their bounding spheres."""
    count = _how_many(p.count, p.density, band)
    placed: list[tuple[np.ndarray, float]] = []
    obstacles: list[Obstacle] = []
    for _ in range(200 * count):
        if len(obstacles) == count:
            break
        axes = rng.uniform(*p.size, size=3)
        unit = rng.normal(size=(p.points, 3))
        unit /= np.linalg.norm(unit, axis=1, keepdims=True)
        pts = np.round(unit * axes * rng.uniform(0.85, 1.15, size=(p.points, 1)), 4)
        bound = float(np.linalg.norm(pts, axis=1).max())
        u, v = _uniform(rng, band.across), _uniform(rng, band.along)
        centre = np.array([*band.xy(u, v), float(rng.uniform(band.floor, band.altitude))])
        euler = rng.uniform(-180.0, 180.0, size=3) * np.array([1.0, 0.5, 1.0])
        if not all(np.linalg.norm(centre - c) - bound - b >= p.min_gap for c, b in placed):
            continue
        ob = {
            "shape": "mesh",
            "parts": [pts.tolist()],
            "euler_deg": [round(float(x), 3) for x in euler],
            "pos": [round(float(x), 4) for x in centre],
        }
        if band.keeps(ob):
            placed.append((centre, bound))
            obstacles.append(ob)
    return Filled(obstacles, f"{len(obstacles)} convex rocks of {p.size[0]:g}-{p.size[1]:g} m")


# -------------------------------------------------------------------- swap
@dataclass(frozen=True)
class SwapParams:
    """``swap``: the antipodal circle swap (each drone's own goal, no formation).

    Attributes:
        drones: how many drones, evenly spaced on the circle (>= 2).
        radius: the circle's radius [m].
        static: static spheres inside the circle.
        moving: moving spheres inside the circle (constant velocity, reflected in a box
            that keeps them ``clear`` of every start and goal).
        obstacle_radius: range of the spheres' radii [m].
        speed_range: range of the moving spheres' speeds [m/s].
        clear: least free air between a sphere's surface and any start or goal [m].
    """

    drones: int = 8
    radius: float = 10.0
    static: int = 0
    moving: int = 0
    obstacle_radius: tuple[float, float] = (0.5, 1.0)
    speed_range: tuple[float, float] = (0.5, 1.5)
    clear: float = 1.5

    def __post_init__(self) -> None:
        _count(self.drones, "drones")
        if self.drones < 2:
            raise ConfigError(f"drones: a swap needs at least 2, got {self.drones}")
        _positive(self.radius, "radius")
        _count(self.static, "static")
        _count(self.moving, "moving")
        _range(self.obstacle_radius, "obstacle_radius")
        _range(self.speed_range, "speed_range", positive=False)
        _nonnegative(self.clear, "clear")
        if self.obstacle_radius[1] + self.clear >= self.radius:
            raise ConfigError(
                f"obstacle_radius, clear: a sphere of {self.obstacle_radius[1]:g} m kept "
                f"{self.clear:g} m from the circle does not fit in a radius of {self.radius:g} m"
            )


@_family("swap", SwapParams)
def swap(rng: np.random.Generator, band: Band, p: SwapParams) -> Filled:
    """Starts evenly on a circle about the band's centre at the flight altitude, each goal
    the antipode; spheres drawn in the disc, any whose surface comes within ``clear`` of a
    start or goal drawn again; a moving sphere's reflection box stays inside the circle by
    its radius plus ``clear`` (so it never comes nearer either)."""
    cu, cv = 0.5 * sum(band.across), 0.5 * sum(band.along)
    cx, cy = band.xy(cu, cv)
    z = band.altitude
    angle = 2.0 * np.pi * np.arange(p.drones) / p.drones
    starts = np.stack(
        [cx + p.radius * np.cos(angle), cy + p.radius * np.sin(angle), np.full(p.drones, z)], 1
    )
    goals = np.stack([2 * cx - starts[:, 0], 2 * cy - starts[:, 1], starts[:, 2]], 1)
    points = np.concatenate([starts, goals])
    obstacles: list[Obstacle] = []
    wanted = p.static + p.moving
    for _ in range(200 * max(wanted, 1)):
        if len(obstacles) == wanted:
            break
        r = _uniform(rng, p.obstacle_radius)
        reach = p.radius - r - p.clear  # the centre's distance from the circle's centre at most
        rho, phi = reach * math.sqrt(float(rng.uniform())), float(rng.uniform(0.0, 2 * np.pi))
        x, y = cx + rho * math.cos(phi), cy + rho * math.sin(phi)
        if np.min(np.linalg.norm(points - [x, y, z], axis=1)) - r < p.clear:
            continue
        ob: Obstacle = {"radius": r, "pos": [x, y, z]}
        if len(obstacles) >= p.static:
            speed = _uniform(rng, p.speed_range)
            heading = float(rng.uniform(0.0, 2.0 * np.pi))
            half = reach / math.sqrt(2.0)  # the box's corners within ``reach`` of the centre
            if abs(x - cx) > half or abs(y - cy) > half:
                continue
            ob["motion"] = {
                "type": "linear",
                "velocity": [speed * math.cos(heading), speed * math.sin(heading), 0.0],
                "lower": [cx - half, cy - half, z - 0.5],
                "upper": [cx + half, cy + half, z + 0.5],
            }
        if band.keeps(ob):
            obstacles.append(ob)
    return Filled(
        obstacles,
        f"{p.drones} drones swap across a {p.radius:g} m circle, "
        f"{sum('motion' not in o for o in obstacles)} static and "
        f"{sum('motion' in o for o in obstacles)} moving spheres",
        starts=starts,
        goals=goals,
    )
