"""Seeded world families: valid missions, the same world for the same seed, rules kept."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from mjswarm.experiments.worlds import (
    BAND_X,
    BAND_Y,
    WORLDS,
    _segment_gap,
    as_spheres,
    capsules,
    forest,
    rocks,
    wall,
)
from mjswarm.rotations import quat_to_mat
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import mission_from_dict


@pytest.mark.parametrize("family", WORLDS.names())
def test_each_family_is_a_valid_mission_and_reproducible(family: str) -> None:
    make = WORLDS.get(family)
    a, b, c = make(7), make(7), make(8)
    assert a == b
    assert a["obstacles"] != c["obstacles"]
    mission = mission_from_dict(a)
    assert len(mission.obstacles) == len(a["obstacles"]) > 0
    spheres = mission_from_dict(as_spheres(a))
    assert all(o.shape == "sphere" for o in spheres.obstacles)
    assert len(spheres.obstacles) == len(mission.obstacles)


def test_forest_keeps_the_free_gap_between_trunk_surfaces() -> None:
    m = forest(3, trunks=60, min_gap=1.2)
    trunks = [(o["pos"][0], o["pos"][1], o["radius"]) for o in m["obstacles"]]
    assert len(trunks) > 30
    for (x1, y1, r1), (x2, y2, r2) in itertools.combinations(trunks, 2):
        assert math.hypot(x1 - x2, y1 - y2) - r1 - r2 >= 1.2
    for x, y, r in trunks:
        assert BAND_X[0] <= x <= BAND_X[1] and BAND_Y[0] <= y <= BAND_Y[1]
        assert 0.15 <= r <= 0.4
    # full height: from the ground up
    assert all(o["pos"][2] == pytest.approx(o["half_height"]) for o in m["obstacles"])


def test_wall_has_exactly_the_gap_asked_for() -> None:
    m = wall(5, gap=1.5)
    left, right = sorted(m["obstacles"], key=lambda o: o["pos"][0])
    inner_left = left["pos"][0] + left["half_size"][0]
    inner_right = right["pos"][0] - right["half_size"][0]
    assert inner_right - inner_left == pytest.approx(1.5)
    assert left["pos"][1] == right["pos"][1]


def test_unknown_world_options_are_refused() -> None:
    with pytest.raises(TypeError, match="trunkz"):
        forest(0, trunkz=3)
    with pytest.raises(Exception, match="unknown world family"):
        WORLDS.get("jungle")
    assert np.isfinite(forest(0)["drones"]["start"]).all()


def test_poles_lean_from_the_ground_and_keep_their_gap() -> None:
    m = capsules(2, count=30, tilt_deg=(10.0, 40.0), min_gap=1.2)
    mission = mission_from_dict(m)
    assert len(mission.obstacles) > 15
    shadows = []
    for ob in mission.obstacles:
        assert ob.shape == "capsule"
        axis = quat_to_mat(ob.quat)[:, 2]
        tilt = math.degrees(math.acos(axis[2]))
        assert 10.0 - 1e-3 <= tilt <= 40.0 + 1e-3
        hh, r = ob.geometry.half_height, ob.geometry.radius
        foot, top = ob.pos - hh * axis, ob.pos + hh * axis
        assert foot[2] == pytest.approx(0.0, abs=1e-3)  # planted in the ground
        assert BAND_X[0] <= foot[0] <= BAND_X[1] and BAND_Y[0] <= foot[1] <= BAND_Y[1]
        shadows.append((foot[:2], top[:2], r))
    for (a, b, r1), (p, q, r2) in itertools.combinations(shadows, 2):
        # the free gap between the poles, measured on dense samples of their axes' shadows
        s = np.linspace(0.0, 1.0, 200)[:, None]
        u, v = a + s * (b - a), p + s * (q - p)
        gap = np.min(np.linalg.norm(u[:, None] - v[None], axis=-1)) - r1 - r2
        assert gap >= 1.2 - 1e-3


def test_segment_gap_by_hand() -> None:
    o, x = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    assert _segment_gap(o, x, np.array([1.0, 1.0]), np.array([1.0, 3.0])) == pytest.approx(1.0)
    assert _segment_gap(o, x, np.array([1.0, -1.0]), np.array([1.0, 1.0])) == 0.0  # crossing
    assert _segment_gap(o, x, np.array([3.0, 1.0]), np.array([4.0, 1.0])) == pytest.approx(
        math.sqrt(2)
    )


def test_rocks_are_convex_meshes_inline_and_fly() -> None:
    m = rocks(1, count=8)
    for ob in m["obstacles"]:
        assert ob["shape"] == "mesh" and "file" not in ob and len(ob["parts"]) == 1
    mission = mission_from_dict(m)
    assert len(mission.obstacles) == 8
    scene = build_scene(mission)
    for ob in mission.obstacles:
        bid = scene.model.body(ob.name).id
        assert scene.model.body_geomnum[bid] == 1
        assert ob.geometry.inset > 0.3  # a rock of semi-axes >= 1 m, points within 15 %
    # apart by their bounding spheres
    for a, b in itertools.combinations(mission.obstacles, 2):
        assert np.linalg.norm(a.pos - b.pos) - a.radius - b.radius >= 1.5 - 1e-6


def test_as_spheres_takes_each_shapes_own_half_width() -> None:
    m = wall(0)
    m["obstacles"] = [
        {"shape": "box", "half_size": [3, 1, 2], "pos": [0, 30, 2], "euler_deg": [0, 0, 90]},
        {"shape": "cylinder", "radius": 0.4, "half_height": 5, "pos": [5, 30, 5]},
        {
            "shape": "capsule",
            "radius": 0.3,
            "half_height": 4,
            "pos": [-5, 30, 3],
            "euler_deg": [0, 60, 0],
        },
        {"shape": "ellipsoid", "radii": [2, 1, 3], "pos": [8, 40, 4]},
    ]
    balls = as_spheres(m)["obstacles"]
    radii = [b["radius"] for b in balls]
    # the box turned 90 deg is 2 m wide along x, 6 m along y: half the smaller, 1 m
    np.testing.assert_allclose(radii, [1.0, 0.4, 0.3, 1.0], rtol=2e-3)
    assert all(b["pos"][2] == m["drones"]["start"][0][2] for b in balls)
    assert [b["pos"][:2] for b in balls] == [o["pos"][:2] for o in m["obstacles"]]


@pytest.mark.parametrize("drones", [4, 25, 49, 100])
def test_large_formations_start_and_end_clear_of_every_sphere(drones: int) -> None:
    # a 10 x 10 square reaches 27 m ahead of its leader: it must start behind the band and
    # its slots at the target must lie beyond it, inside the arena
    from mjswarm.planning.formation import Formation

    for seed in range(5):
        m = WORLDS.get("spheres")(seed, count=60, drones=drones, shape="square")
        start = np.array(m["drones"]["start"])
        offsets = Formation.shape(
            "square", drones, spacing=3.0, leader=0, drone_radius=1e-9
        ).offsets
        slots = np.array(m["target"]["pos"]) + offsets
        lo, hi = np.array(m["arena"]["lower"]), np.array(m["arena"]["upper"])
        for points in (start, slots):
            xy = points[:, :2]
            assert np.all(xy > lo[:2] + 5.0) and np.all(xy < hi[:2] - 5.0)
            for o in m["obstacles"]:
                gap = np.linalg.norm(points - np.array(o["pos"]), axis=1) - o["radius"]
                assert gap.min() > 3.0, (seed, o)
        if drones == 4:  # the small formations start where they always did
            assert start[0].tolist() == [0.0, BAND_Y[0] - 10.0, 4.0]
