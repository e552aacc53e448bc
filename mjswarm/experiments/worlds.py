"""Seeded worlds to fly through: forests, city blocks, walls with gaps, random spheres.

Each family is a function ``family(seed, **options) -> mission mapping`` (the
mapping a mission ``.yaml`` holds; :func:`mjswarm.mission_from_dict` validates it),
registered in :data:`WORLDS`. The same seed gives the same world. A formation flies
from south of an obstacle band to a target north of it:

- ``forest``: full-height cylindrical trunks, at least ``min_gap`` metres of free air
  between trunk surfaces (the spacing rule of EGO-Swarm's and Swarm-Formation's
  forests), placed by rejection sampling;
- ``city``: box buildings on a grid of blocks separated by streets of random width;
- ``wall``: one wall across the band with a single gap of a given width;
- ``spheres``: random spheres at the flight altitude, static or moving.

:func:`as_spheres` turns any world into "the same layout made of spheres": every
obstacle becomes a sphere at the flight altitude centred where the obstacle crosses
it, of the obstacle's horizontal half-extent, the kind of world the paper flew.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from mjswarm.registry import Registry

__all__ = ["WORLDS", "as_spheres", "city", "forest", "spheres", "wall"]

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
    start_leader = np.array([0.0, BAND_Y[0] - 10.0, altitude])
    start = [(start_leader + np.asarray(o)).tolist() for o in offsets]
    return {
        "name": name,
        "seed": int(seed),
        "timing": {"duration": duration, "dt_physics": 0.002, "control_hz": 100},
        "arena": {
            "lower": [BAND_X[0] - 25.0, BAND_Y[0] - 30.0, 0.0],
            "upper": [BAND_X[1] + 25.0, BAND_Y[1] + 30.0, 40.0],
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


def as_spheres(mission: Mission) -> Mission:
    """The same layout made of spheres at the flight altitude (the paper's kind of world).

    Each obstacle becomes a sphere centred at the leader's start altitude above the
    obstacle's centre, of radius its horizontal half-extent (a trunk's radius, half the
    shorter side of a box).
    """
    out = copy.deepcopy(mission)
    z = float(out["drones"]["start"][0][2])
    balls = []
    for ob in out["obstacles"]:
        shape = ob.get("shape", "sphere")
        if shape == "sphere":
            r = float(ob["radius"])
        elif shape == "box":
            r = float(min(ob["half_size"][0], ob["half_size"][1]))
        else:
            r = float(ob["radius"])
        balls.append({"radius": r, "pos": [ob["pos"][0], ob["pos"][1], z]})
    out["obstacles"] = balls
    out["name"] = f"{mission['name']}_as_spheres"
    return out
