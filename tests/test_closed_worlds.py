"""Closed worlds: side walls longer than the arena, so that every way to the target crosses
the band of clutter (checked on the walls' exact boxes and by MuJoCo's own ray casts)."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from mjswarm.experiments.bench import BENCH_FAMILIES, bench_mission
from mjswarm.experiments.worlds import BAND_X, BAND_Y, WORLDS, world_mission
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.world.families import SIDE_WALL

#: geom group 0 only: the obstacles and the floor (the drones are groups 2 and 3)
OBSTACLES_ONLY = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)


def _blocked(model: mujoco.MjModel, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the straight line ``a`` -> ``b`` meets an obstacle (MuJoCo's ray cast)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geom = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, a, b - a, OBSTACLES_ONLY, 1, -1, geom)
    return bool(0.0 <= dist <= 1.0)  # dist in units of |b - a|


def _beside(arena: dict) -> list[np.ndarray]:
    """Points of the arena beside the band (|x| past its sides) at four heights."""
    lo, hi = arena["lower"], arena["upper"]
    xs = (BAND_X[0] - 1.0, lo[0] + 1.0, BAND_X[1] + 1.0, hi[0] - 1.0)
    ys = np.linspace(lo[1] + 1.0, hi[1] - 1.0, 7)
    zs = (0.5, 4.0, 20.0, hi[2] - 0.5)
    return [np.array(p) for p in itertools.product(xs, ys, zs)]


@pytest.mark.parametrize("family", [f for f in WORLDS.names() if f != "swap"])
def test_a_closed_world_leaves_no_way_round_its_band(family: str) -> None:
    open_, closed = world_mission(family, 3), world_mission(family, 3, closed=True)
    # the family's own world is the same; two walls more
    assert closed["obstacles"][:-2] == open_["obstacles"]
    arena = closed["arena"]
    lo, hi = arena["lower"], arena["upper"]
    # exact geometry: each wall's box holds the band's side plane x = +-15 m over the
    # arena's whole length, from the floor to the top
    for wall, side in zip(closed["obstacles"][-2:], BAND_X, strict=True):
        (cx, cy, cz), (hx, hy, hz) = wall["pos"], wall["half_size"]
        assert wall["shape"] == "box"
        assert cx - hx <= side <= cx + hx and hx == SIDE_WALL / 2
        assert cy - hy < lo[1] and cy + hy > hi[1]  # longer than the arena
        assert cz - hz <= lo[2] and cz + hz >= hi[2]
        assert abs(cx) - hx == pytest.approx(BAND_X[1])  # the inner face on the band's side
    # every start and the target lie between the walls; between them, a way from the
    # starts (south of the band) to the target (north of it) crosses the band
    starts = np.array(closed["drones"]["start"])
    target = np.array(closed["target"]["pos"])
    for p in (*starts, target):
        assert BAND_X[0] < p[0] < BAND_X[1]
    assert starts[:, 1].max() < BAND_Y[0] and target[1] > BAND_Y[1]
    # MuJoCo's ray casts: no straight line from the leader's start or the target to the
    # arena beside the band is free in the closed world
    model = build_scene(mission_from_dict(closed)).model
    for a in (starts[0], target):
        for b in _beside(arena):
            assert _blocked(model, a, b), (a, b)


def test_the_open_world_has_a_way_round_the_closed_one_shuts() -> None:
    # the counterfactual: beside the band of the open wall family (the benchmark's 20 m
    # overhang leaves 5 m) a straight way round is free
    start, target = np.array([0.0, 5.0, 4.0]), np.array([0.0, 80.0, 4.0])
    corners = (np.array([-38.0, 5.0, 4.0]), np.array([-38.0, 80.0, 4.0]))
    legs = [(start, corners[0]), corners, (corners[1], target)]
    for closed, free in ((False, True), (True, False)):
        model = build_scene(mission_from_dict(world_mission("wall", 0, closed=closed))).model
        assert all(not _blocked(model, a, b) for a, b in legs) is free


def test_the_benchmark_flies_closed_worlds() -> None:
    for name, fam in BENCH_FAMILIES.items():
        if fam.world == "swap":  # no band: the drones swap places inside a circle
            continue
        assert fam.options.get("closed") is True, name
    walls = bench_mission("spheres20", 0)["obstacles"][-2:]
    assert [w["pos"][0] for w in walls] == [-15.25, 15.25]
    assert bench_mission("forest", 0)["name"].endswith("_closed")  # a family on its defaults


def test_closed_must_be_true_or_false() -> None:
    with pytest.raises(TypeError, match="closed"):
        world_mission("forest", 0, closed="yes")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "family", [f for f, fam in BENCH_FAMILIES.items() if "closed" in fam.options]
)
def test_every_closed_family_starts_and_ends_inside_its_walls(family: str) -> None:
    # each drone's start, and its slot about the target, lies between the side walls'
    # inner faces (x = -15, 15) by more than its collision radius (0.35 m): the
    # formations wider than the band with a spacing to spare at each side (49 drones,
    # 18 m; 100 drones, 27 m, with the leader at one corner) are centred on the band's
    # axis, and their targets with them. Before, drone 35 of swarm49 started inside the
    # left wall and every run of swarm49 and swarm100 was refused at load
    mapping = bench_mission(family, 0)
    mission = mission_from_dict(mapping)  # loads: no drone starts touching a wall
    starts = np.asarray(mission.drones.start)
    offsets = np.asarray(mission.formation.offsets) - np.asarray(mission.formation.offsets)[0]
    ends = np.asarray(mapping["target"]["pos"]) + offsets
    for points in (starts, ends):
        assert np.all(points[:, 0] > BAND_X[0] + 0.35) and np.all(points[:, 0] < BAND_X[1] - 0.35)
    # a formation that fits with its leader on the axis keeps it there (x = 0), as it
    # always started
    spacing = 3.0  # the benchmark formations' spacing
    if offsets[:, 0].min() >= BAND_X[0] + spacing and offsets[:, 0].max() <= BAND_X[1] - spacing:
        assert starts[0, 0] == 0.0 and mapping["target"]["pos"][0] == 0.0
    else:
        assert family in ("swarm49", "swarm100")
