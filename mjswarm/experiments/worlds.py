"""Seeded benchmark worlds: a formation flies through a band of forest, city, wall, poles,
rocks or spheres to a target beyond it.

The families themselves (what each places, its parameters) are
:mod:`mjswarm.world.families`, registered in
:data:`~mjswarm.world.families.WORLD_FAMILIES`; this module puts one in a benchmark mission:
``family(seed, **options) -> mission mapping`` (the mapping a mission ``.yaml`` holds;
:func:`mjswarm.mission_from_dict` validates it), the band :data:`BAND_X` by :data:`BAND_Y`
with 25 m of open arena beside it (``closed``: walled off, so that no way leads round the
band), the formation 10 m south of it and the target 15 m north. The same seed gives the
same world. :data:`WORLDS` holds every registered family
as such a maker, a user's own included. A mission names a family itself in its
``world:`` section (docs/missions.md), which fills the space between its own starts and
its target.

:func:`as_spheres` turns any world into "the same layout made of spheres": every
obstacle becomes a sphere at the flight altitude above the obstacle's centre, of the
obstacle's horizontal half-extent (half the smallest width of its silhouette from
above, as turned, from the shape's own ``outline``), the kind of world the paper flew.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from mjswarm.settings import settings_from_mapping
from mjswarm.world.families import WORLD_FAMILIES, Band, side_walls
from mjswarm.world.families import segment_gap as _segment_gap  # noqa: F401 (the old name)

__all__ = [
    "BAND_X",
    "BAND_Y",
    "CLASSIC",
    "WORLDS",
    "as_spheres",
    "capsules",
    "city",
    "forest",
    "rocks",
    "spheres",
    "wall",
    "world_mission",
]

Mission = dict[str, Any]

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
    closed: bool = False,
) -> Mission:
    """A formation south of the band, its target north of it (``closed``: the band is
    walled at its sides)."""
    target = [0.0, BAND_Y[1] + 15.0, altitude]
    from mjswarm.planning.formation import Formation

    offsets = Formation.shape(shape, drones, spacing=spacing, leader=0, drone_radius=1e-9).offsets
    # the formation keeps its world orientation; one that reaches more than 3 m ahead of its
    # leader starts that much further back, so that every drone starts, and ends, clear of
    # the band (the small formations start where they always did)
    ahead = max(0.0, float(np.max(offsets[:, 1])) - 3.0)
    # in a closed world, one that does not fit across the band with a spacing to spare at
    # each side (the band's side walls would cut through it) is centred on the band's
    # axis, its target with it (the narrower formations start where they always did)
    across = 0.0
    lo, hi = float(np.min(offsets[:, 0])), float(np.max(offsets[:, 0]))
    if closed and (lo < BAND_X[0] + spacing or hi > BAND_X[1] - spacing):
        across = 0.5 * (BAND_X[0] + BAND_X[1]) - 0.5 * (lo + hi)
    target[0] += across
    start_leader = np.array([across, BAND_Y[0] - 10.0 - ahead, altitude])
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


_FORMATION = {
    "drones": 4,
    "spacing": 3.0,
    "altitude": 4.0,
    "speed": 2.0,
    "duration": 90.0,
    "shape": "square",
}

#: Each family's parameters in these benchmark worlds, where they differ from the
#: family's own defaults (:mod:`mjswarm.world.families`): counts, not densities, and the
#: heights the tables of docs/results.md were flown with.
CLASSIC: dict[str, dict[str, Any]] = {
    "forest": {"trunks": 30, "height": 30.0},
    "wall": {"height": 20.0, "overhang": 20.0},
    "spheres": {"count": 20},
    "capsules": {"count": 25},
    "rocks": {"count": 20},
    "swap": {"static": 10},
}


def world_mission(family: str, seed: int, *, closed: bool = False, **options: Any) -> Mission:
    """The benchmark mission of ``family``: a formation south of the band, a target north.

    Args:
        family: a name in :data:`~mjswarm.world.families.WORLD_FAMILIES`.
        seed: the world's seed (the same seed, the same world).
        closed: close the band at its sides with two full-height walls longer than the
            arena (:func:`~mjswarm.world.families.side_walls`): no way leads round the
            band, every flight crosses it. They come after the family's obstacles; the
            family's own draws are the same.
        options: the family's parameters (its ``params`` dataclass's fields) and the
            formation and flight (``drones``, ``spacing``, ``altitude``, ``speed``,
            ``duration``, ``shape``).

    Raises:
        TypeError: an option that is neither.
    """
    kind = WORLD_FAMILIES.get(family)
    own = [f.name for f in dataclasses.fields(kind.params)]
    unknown = sorted(set(options) - set(own) - set(_FORMATION))
    if unknown:
        raise TypeError(
            f"unknown world option(s): {', '.join(unknown)}; valid: "
            f"{', '.join([*own, *_FORMATION, 'closed'])}"
        )
    if not isinstance(closed, bool):
        raise TypeError(f"world option closed: expected true or false, got {closed!r}")
    o = {**_FORMATION, **{k: v for k, v in options.items() if k in _FORMATION}}
    given = {k: v for k, v in options.items() if k in own}
    classic = dict(CLASSIC.get(family, {}))
    if "density" in given:  # a density asked for: no classic count
        classic = {k: v for k, v in classic.items() if k not in ("trunks", "count")}
    params: Any = settings_from_mapping(kind.params, {**classic, **given}, family)
    rng = np.random.default_rng(seed)
    band = Band(across=BAND_X, along=BAND_Y, altitude=float(o["altitude"]), ceiling=40.0)
    filled = kind.fill(rng, band, params)
    name = _name(family, seed, params) + ("_closed" if closed else "")
    mission = _base(name, seed, closed=closed, **o)
    mission["obstacles"] = filled.obstacles
    if closed:
        arena = mission["arena"]
        mission["obstacles"] = [
            *filled.obstacles,
            *side_walls(band, (arena["lower"][1], arena["upper"][1])),
        ]
    if filled.starts is not None and filled.goals is not None:  # the family places the drones
        _place_drones(mission, filled.starts, filled.goals)
    if filled.description:
        mission["description"] = filled.description
    return mission


def _place_drones(mission: Mission, starts: np.ndarray, goals: np.ndarray) -> None:
    """The drones at ``starts`` (``(N, 3)`` [m]), each to end at its goal: the formation is
    the goals' shape (``expected_final``), the leader's target its own goal."""
    mission["drones"] = {"start": np.asarray(starts).tolist(), "leader": 0}
    mission["formation"] = {"expected_final": np.asarray(goals).tolist()}
    mission["target"] = {"pos": np.asarray(goals[0]).tolist()}


def _name(family: str, seed: int, params: Any) -> str:
    """The mission's name: the family, its count (or gap, or motion) and the seed."""
    count = getattr(params, "trunks" if family == "forest" else "count", None)
    count = f"d{params.density:g}" if count is None and hasattr(params, "density") else count
    if family == "forest":
        return f"forest_{count}_{seed}"
    if family == "wall":
        return f"wall_{params.gap:g}_{seed}"
    if family == "spheres":
        return f"spheres_{count}_{'moving' if params.moving else 'static'}_{seed}"
    if family in ("capsules", "rocks"):
        return f"{family}_{count}_{seed}"
    return f"{family}_{seed}"


class _Missions:
    """:data:`~mjswarm.world.families.WORLD_FAMILIES` as benchmark-mission makers, by name."""

    def get(self, name: str) -> Callable[..., Mission]:
        """``(seed, **options) -> mission mapping`` of family ``name`` (:func:`world_mission`)."""
        WORLD_FAMILIES.get(name)  # unknown: a ConfigError listing the valid names
        return functools.partial(world_mission, name)

    def names(self) -> tuple[str, ...]:
        return WORLD_FAMILIES.names()

    def __contains__(self, name: object) -> bool:
        return name in WORLD_FAMILIES

    def __iter__(self) -> Iterator[str]:
        return iter(WORLD_FAMILIES.names())


#: World families by name as benchmark missions: ``WORLDS.get("forest")(seed, trunks=40)``
#: (the names are those of :data:`~mjswarm.world.families.WORLD_FAMILIES`, where a family is
#: registered).
WORLDS = _Missions()


def forest(seed: int, **options: Any) -> Mission:
    """The ``forest`` benchmark mission (:class:`~mjswarm.world.families.ForestParams`)."""
    return world_mission("forest", seed, **options)


def city(seed: int, **options: Any) -> Mission:
    """The ``city`` benchmark mission (:class:`~mjswarm.world.families.CityParams`)."""
    return world_mission("city", seed, **options)


def wall(seed: int, **options: Any) -> Mission:
    """The ``wall`` benchmark mission (:class:`~mjswarm.world.families.WallParams`)."""
    return world_mission("wall", seed, **options)


def spheres(seed: int, **options: Any) -> Mission:
    """The ``spheres`` benchmark mission (:class:`~mjswarm.world.families.SpheresParams`)."""
    return world_mission("spheres", seed, **options)


def capsules(seed: int, **options: Any) -> Mission:
    """The ``capsules`` benchmark mission (:class:`~mjswarm.world.families.CapsulesParams`)."""
    return world_mission("capsules", seed, **options)


def rocks(seed: int, **options: Any) -> Mission:
    """The ``rocks`` benchmark mission (:class:`~mjswarm.world.families.RocksParams`)."""
    return world_mission("rocks", seed, **options)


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
