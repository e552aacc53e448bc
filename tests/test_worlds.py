"""Seeded world families: valid missions, the same world for the same seed, rules kept."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from mjswarm.experiments.worlds import BAND_X, BAND_Y, WORLDS, as_spheres, forest, wall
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
