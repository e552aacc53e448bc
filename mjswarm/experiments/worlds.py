"""Seeded worlds to fly through: forests, city blocks, walls, poles, rocks, random spheres.

Each family is a function ``family(seed, **options) -> mission mapping`` (the
mapping a mission ``.yaml`` holds; :func:`mjswarm.mission_from_dict` validates it),
registered in :data:`WORLDS`. The same seed gives the same world. A formation flies
from south of an obstacle band to a target north of it:

- ``forest``: full-height cylindrical trunks, at least ``min_gap`` metres of free air
  between trunk surfaces (the spacing rule of EGO-Swarm's and Swarm-Formation's
  forests), placed by rejection sampling;
- ``city``: box buildings on a grid of blocks separated by streets of random width;
- ``wall``: one wall across the band with a single gap of a given width;
- ``capsules``: tilted poles (capsules planted in the ground, each leaning its own way
  by a random tilt), at least ``min_gap`` metres apart seen from above;
- ``rocks``: convex boulders (``mesh`` obstacles, each the hull of random points about
  an ellipsoid, randomly turned), their points inline in the mission (``parts``), so
  the mission needs no mesh file;
- ``spheres``: random spheres at the flight altitude, static or moving.

:func:`as_spheres` turns any world into "the same layout made of spheres": every
obstacle becomes a sphere at the flight altitude above the obstacle's centre, of the
obstacle's horizontal half-extent (half the smallest width of its silhouette from
above, as turned, from the shape's own ``outline``), the kind of world the paper flew.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from mjswarm.registry import Registry

__all__ = ["WORLDS", "as_spheres", "capsules", "city", "forest", "rocks", "spheres", "wall"]

Mission = dict[str, Any]

#: World families by name: ``WORLDS.get("forest")(seed, trunks=40)``.
WORLDS: Registry[Callable[..., Mission]] = Registry("world family")

BAND_Y = (15.0, 65.0)  # the obstacle band [m] along the flight direction (y)
BAND_X = (-15.0, 15.0)  # and across it


def _base(
    name: str,
    seed: int,
    *,
    drones: int,
    spacing: float,
    altitude: float,
    speed: float,
    duration: float,
    shape: str,
) -> Mission:
    """A formation south of the band, its target north of it."""
    target = [0.0, BAND_Y[1] + 15.0, altitude]
    from mjswarm.planning.formation import Formation

    offsets = Formation.shape(shape, drones, spacing=spacing, leader=0, drone_radius=1e-9).offsets
    # the formation keeps its world orientation; one that reaches more than 3 m ahead of its
    # leader starts that much further back, so that every drone starts, and ends, clear of
    # the band (the small formations start where they always did)
    ahead = max(0.0, float(np.max(offsets[:, 1])) - 3.0)
    start_leader = np.array([0.0, BAND_Y[0] - 10.0 - ahead, altitude])
    start = [(start_leader + np.asarray(o)).tolist() for o in offsets]
    return {
        "name": name,
        "seed": int(seed),
        "timing": {"duration": duration, "dt_physics": 0.002, "control_hz": 100},
        "arena": {
            "lower": [BAND_X[0] - 25.0, BAND_Y[0] - 30.0 - ahead, 0.0],
            "upper": [BAND_X[1] + 25.0, BAND_Y[1] + 30.0 + ahead, 40.0],
        },
        "drones": {"start": start, "leader": 0},
        "formation": {"shape": {"name": shape, "spacing": spacing}},
        "leader": {"path": "target", "speed": speed},
        "target": {"pos": target},
        "obstacles": [],
        "controller": {"type": "mpc"},
        "apf": {"field": "improved"},
    }


def _common(options: dict[str, Any]) -> dict[str, Any]:
    out = {
        "drones": 4,
        "spacing": 3.0,
        "altitude": 4.0,
        "speed": 2.0,
        "duration": 90.0,
        "shape": "square",
    }
    unknown = sorted(set(options) - set(out))
    if unknown:
        raise TypeError(f"unknown world option(s): {', '.join(unknown)}")
    out.update(options)
    return out


@WORLDS.register("forest")
def forest(
    seed: int,
    *,
    trunks: int = 30,
    radius: tuple[float, float] = (0.15, 0.4),
    min_gap: float = 1.2,
    height: float = 30.0,
    **options: Any,
) -> Mission:
    """Full-height trunks (cylinders from the ground to ``height``) in the band.

    Args:
        seed: the world's seed.
        trunks: how many trunks to place (fewer when the spacing rule cannot fit them;
            the mission's ``description`` says how many were placed).
        radius: range of trunk radii [m].
        min_gap: least free distance between two trunk surfaces [m].
        height: trunk height [m].
        options: formation and flight (``drones``, ``spacing``, ``altitude``, ``speed``,
            ``duration``, ``shape``).
    """
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"forest_{trunks}_{seed}", seed, **o)
    placed: list[tuple[float, float, float]] = []
    for _ in range(200 * trunks):
        if len(placed) == trunks:
            break
        r = float(rng.uniform(*radius))
        x, y = float(rng.uniform(*BAND_X)), float(rng.uniform(*BAND_Y))
        if all(math.hypot(x - px, y - py) - r - pr >= min_gap for px, py, pr in placed):
            placed.append((x, y, r))
    mission["obstacles"] = [
        {"shape": "cylinder", "radius": r, "half_height": height / 2, "pos": [x, y, height / 2]}
        for x, y, r in placed
    ]
    area = (BAND_X[1] - BAND_X[0]) * (BAND_Y[1] - BAND_Y[0])
    mission["description"] = (
        f"{len(placed)} trunks, {len(placed) / area:.3f} per m^2, >= {min_gap} m between surfaces"
    )
    return mission


@WORLDS.register("city")
def city(
    seed: int,
    *,
    street: tuple[float, float] = (6.0, 10.0),
    block: tuple[float, float] = (4.0, 10.0),
    height: tuple[float, float] = (8.0, 30.0),
    **options: Any,
) -> Mission:
    """Box buildings on a grid of blocks, streets of random width between them.

    Args:
        seed: the world's seed.
        street: range of street widths [m] (each street its own).
        block: range of building footprints' edge lengths [m].
        height: range of building heights [m].
        options: formation and flight, as for :func:`forest`.
    """
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"city_{seed}", seed, **o)

    def cuts(lo: float, hi: float) -> list[tuple[float, float]]:
        """Blocks along one axis, separated by streets; the first street is at ``lo``."""
        out: list[tuple[float, float]] = []
        at = lo + float(rng.uniform(*street)) / 2
        while True:
            size = float(rng.uniform(*block))
            if at + size > hi:
                return out
            out.append((at, at + size))
            at += size + float(rng.uniform(*street))

    obstacles = []
    for x0, x1 in cuts(*BAND_X):
        for y0, y1 in cuts(*BAND_Y):
            h = float(rng.uniform(*height))
            obstacles.append(
                {
                    "shape": "box",
                    "half_size": [(x1 - x0) / 2, (y1 - y0) / 2, h / 2],
                    "pos": [(x0 + x1) / 2, (y0 + y1) / 2, h / 2],
                }
            )
    mission["obstacles"] = obstacles
    mission["description"] = f"{len(obstacles)} buildings, streets {street[0]}-{street[1]} m"
    return mission


@WORLDS.register("wall")
def wall(
    seed: int,
    *,
    gap: float = 5.0,
    thickness: float = 0.5,
    height: float = 20.0,
    **options: Any,
) -> Mission:
    """One wall across the band at mid-band, with one gap of ``gap`` metres.

    The gap's position across the band is drawn from the seed.

    Args:
        seed: the world's seed.
        gap: width of the opening [m].
        thickness: wall thickness [m].
        height: wall height [m].
        options: formation and flight, as for :func:`forest`.
    """
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"wall_{gap:g}_{seed}", seed, **o)
    y = 0.5 * (BAND_Y[0] + BAND_Y[1])
    left, right = BAND_X[0] - 20.0, BAND_X[1] + 20.0
    centre = float(rng.uniform(BAND_X[0] / 2, BAND_X[1] / 2))
    pieces = [(left, centre - gap / 2), (centre + gap / 2, right)]
    mission["obstacles"] = [
        {
            "shape": "box",
            "half_size": [(x1 - x0) / 2, thickness / 2, height / 2],
            "pos": [(x0 + x1) / 2, y, height / 2],
        }
        for x0, x1 in pieces
    ]
    mission["description"] = f"a wall with one {gap:g} m gap centred at x = {centre:.2f} m"
    return mission


@WORLDS.register("spheres")
def spheres(
    seed: int,
    *,
    count: int = 20,
    radius: tuple[float, float] = (1.0, 2.0),
    moving: bool = False,
    speed_range: tuple[float, float] = (0.5, 1.5),
    **options: Any,
) -> Mission:
    """Random spheres at the flight altitude, static or moving (reflected in the band).

    Args:
        seed: the world's seed.
        count: number of spheres.
        radius: range of radii [m].
        moving: constant-velocity spheres, reflected at the band's edges.
        speed_range: range of their speeds [m/s].
        options: formation and flight, as for :func:`forest`.
    """
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"spheres_{count}_{'moving' if moving else 'static'}_{seed}", seed, **o)
    z = o["altitude"]
    obstacles = []
    for _ in range(count):
        r = float(rng.uniform(*radius))
        ob: dict[str, Any] = {
            "radius": r,
            "pos": [float(rng.uniform(*BAND_X)), float(rng.uniform(*BAND_Y)), z],
        }
        if moving:
            v = float(rng.uniform(*speed_range))
            heading = float(rng.uniform(0.0, 2.0 * np.pi))
            ob["motion"] = {
                "type": "linear",
                "velocity": [v * math.cos(heading), v * math.sin(heading), 0.0],
                "lower": [BAND_X[0], BAND_Y[0], z - 0.5],
                "upper": [BAND_X[1], BAND_Y[1], z + 0.5],
            }
        obstacles.append(ob)
    mission["obstacles"] = obstacles
    return mission


@WORLDS.register("capsules")
def capsules(
    seed: int,
    *,
    count: int = 25,
    radius: tuple[float, float] = (0.2, 0.5),
    length: tuple[float, float] = (8.0, 16.0),
    tilt_deg: tuple[float, float] = (10.0, 40.0),
    min_gap: float = 1.2,
    **options: Any,
) -> Mission:
    """Tilted poles: capsules planted in the ground, each leaning its own way.

    Each pole is a capsule of a random radius and length (end to end of its axis),
    tilted from the vertical by a random angle towards a random heading
    (``euler_deg: [0, tilt, heading]``), its lower axis end on the ground. Seen from
    above, the shadows of any two poles' axes keep ``min_gap`` metres of free air
    between their surfaces (a bound on the free distance in space too).

    Args:
        seed: the world's seed.
        count: how many poles to place (fewer when the spacing rule cannot fit them).
        radius: range of pole radii [m].
        length: range of axis lengths [m].
        tilt_deg: range of tilts from the vertical [deg].
        min_gap: least free distance between two poles [m].
        options: formation and flight, as for :func:`forest`.
    """
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"capsules_{count}_{seed}", seed, **o)
    placed: list[dict[str, Any]] = []
    shadows: list[tuple[np.ndarray, np.ndarray, float]] = []
    for _ in range(200 * count):
        if len(placed) == count:
            break
        r = float(rng.uniform(*radius))
        half = 0.5 * float(rng.uniform(*length))
        tilt = float(rng.uniform(*tilt_deg))
        heading = float(rng.uniform(-180.0, 180.0))
        axis = _pole_axis(tilt, heading)
        foot = np.array([rng.uniform(*BAND_X), rng.uniform(*BAND_Y), 0.0])
        centre = foot + half * axis
        a, b = foot[:2], (foot + 2 * half * axis)[:2]
        if all(_segment_gap(a, b, p, q) - r - pr >= min_gap for p, q, pr in shadows):
            shadows.append((a, b, r))
            placed.append(
                {
                    "shape": "capsule",
                    "radius": round(r, 4),
                    "half_height": round(half, 4),
                    "euler_deg": [0.0, round(tilt, 3), round(heading, 3)],
                    "pos": [round(float(x), 4) for x in centre],
                }
            )
    mission["obstacles"] = placed
    mission["description"] = (
        f"{len(placed)} poles tilted {tilt_deg[0]:g}-{tilt_deg[1]:g} deg, >= {min_gap} m apart"
    )
    return mission


def _pole_axis(tilt_deg: float, heading_deg: float) -> np.ndarray:
    """The unit axis of a capsule turned by ``euler_deg: [0, tilt, heading]``."""
    t, h = math.radians(tilt_deg), math.radians(heading_deg)
    return np.array([math.sin(t) * math.cos(h), math.sin(t) * math.sin(h), math.cos(t)])


def _segment_gap(a: np.ndarray, b: np.ndarray, p: np.ndarray, q: np.ndarray) -> float:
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


@WORLDS.register("rocks")
def rocks(
    seed: int,
    *,
    count: int = 20,
    size: tuple[float, float] = (1.0, 3.0),
    points: int = 24,
    min_gap: float = 1.5,
    **options: Any,
) -> Mission:
    """Convex boulders: ``mesh`` obstacles, each the hull of random points, randomly turned.

    A rock's points lie on an ellipsoid of random semi-axes in ``size``, pushed in or out
    by up to 15 %; its hull is the rock (one convex part, given inline as ``parts``, so
    the mission needs no file). Centres lie in the band at heights from the ground to
    the flight altitude; any two rocks' bounding spheres keep ``min_gap`` metres apart.

    Args:
        seed: the world's seed.
        count: how many rocks to place (fewer when the spacing rule cannot fit them).
        size: range of the semi-axes [m].
        points: points per rock (>= 8).
        min_gap: least distance between two rocks' bounding spheres [m].
        options: formation and flight, as for :func:`forest`.
    """
    if points < 8:
        raise TypeError(f"rocks: points must be >= 8, got {points}")
    o = _common(options)
    rng = np.random.default_rng(seed)
    mission = _base(f"rocks_{count}_{seed}", seed, **o)
    placed: list[tuple[np.ndarray, float]] = []
    obstacles: list[dict[str, Any]] = []
    for _ in range(200 * count):
        if len(obstacles) == count:
            break
        axes = rng.uniform(*size, size=3)
        u = rng.normal(size=(points, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        pts = np.round(u * axes * rng.uniform(0.85, 1.15, size=(points, 1)), 4)
        bound = float(np.linalg.norm(pts, axis=1).max())
        centre = np.array(
            [rng.uniform(*BAND_X), rng.uniform(*BAND_Y), rng.uniform(0.0, o["altitude"])]
        )
        euler = rng.uniform(-180.0, 180.0, size=3) * np.array([1.0, 0.5, 1.0])
        if all(np.linalg.norm(centre - c) - bound - b >= min_gap for c, b in placed):
            placed.append((centre, bound))
            obstacles.append(
                {
                    "shape": "mesh",
                    "parts": [pts.tolist()],
                    "euler_deg": [round(float(x), 3) for x in euler],
                    "pos": [round(float(x), 4) for x in centre],
                }
            )
    mission["obstacles"] = obstacles
    mission["description"] = f"{len(obstacles)} convex rocks of {size[0]:g}-{size[1]:g} m"
    return mission


def as_spheres(mission: Mission) -> Mission:
    """The same layout made of spheres at the flight altitude (the paper's kind of world).

    Each obstacle becomes a sphere centred at the leader's start altitude above the
    obstacle's centre, of radius its horizontal half-extent: half the smallest width of
    its silhouette from above, as turned (a trunk's radius, half the shorter side of a
    box, a tilted pole's radius), from its shape's own ``outline``.
    """
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.world.shapes import half_width

    parsed = mission_from_dict(copy.deepcopy(mission), origin=str(mission.get("name")))
    out = copy.deepcopy(mission)
    z = float(out["drones"]["start"][0][2])
    out["obstacles"] = [
        {
            "radius": half_width(ob.outline()),
            "pos": [float(ob.pos[0]), float(ob.pos[1]), z],
        }
        for ob in parsed.obstacles
    ]
    out["name"] = f"{mission['name']}_as_spheres"
    return out
