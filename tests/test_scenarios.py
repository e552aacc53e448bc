"""Canonical scenarios as world families: the antipodal circle swap and the doorway."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import mjswarm
from mjswarm.errors import ConfigError
from mjswarm.experiments.worlds import world_mission
from mjswarm.world.families import WORLD_FAMILIES, Band, DoorwayParams, Filled, SwapParams

BAND = Band(across=(-15.0, 15.0), along=(15.0, 65.0), altitude=4.0)
CENTRE = np.array([0.0, 40.0, 4.0])  # the band's centre at the flight altitude


def _swap(seed: int, **params: Any) -> Filled:
    return WORLD_FAMILIES.get("swap").fill(np.random.default_rng(seed), BAND, SwapParams(**params))


def test_swap_starts_and_goals_are_antipodal_on_the_circle() -> None:
    f = _swap(0, drones=4, radius=10.0)
    assert f.starts is not None and f.goals is not None
    # by hand: four drones at 0, 90, 180 and 270 deg about (0, 40)
    assert_allclose(f.starts, [[10, 40, 4], [0, 50, 4], [-10, 40, 4], [0, 30, 4]], atol=1e-12)
    assert_allclose(f.goals, [[-10, 40, 4], [0, 30, 4], [10, 40, 4], [0, 50, 4]], atol=1e-12)
    g = _swap(0, drones=32, radius=12.0)
    assert g.starts is not None and g.goals is not None
    assert_allclose(np.linalg.norm(g.starts - CENTRE, axis=1), 12.0)
    assert_allclose(g.starts + g.goals, np.broadcast_to(2 * CENTRE, (32, 3)), atol=1e-12)
    assert f.obstacles == []  # bare by default


def test_swap_obstacles_keep_clear_of_starts_and_goals() -> None:
    f = _swap(5, drones=32, static=25, moving=25, clear=1.5)
    points = np.concatenate([f.starts, f.goals])
    static = [o for o in f.obstacles if "motion" not in o]
    moving = [o for o in f.obstacles if "motion" in o]
    assert (len(static), len(moving)) == (25, 25)
    for ob in f.obstacles:
        if "motion" in ob:  # anywhere in its reflection box: the box's nearest point
            lo, hi = np.array(ob["motion"]["lower"]), np.array(ob["motion"]["upper"])
            near = np.clip(points, lo, hi)
        else:
            near = np.broadcast_to(np.array(ob["pos"]), points.shape)
        # (a box's corner lies exactly r + clear inside the circle: equal up to rounding)
        assert np.min(np.linalg.norm(points - near, axis=1)) - ob["radius"] >= 1.5 - 1e-9


def test_swap_same_seed_same_world() -> None:
    a, b, c = (_swap(s, static=10, moving=5) for s in (3, 3, 4))
    assert a.obstacles == b.obstacles
    assert_array_equal(a.starts, b.starts)
    assert a.obstacles != c.obstacles


def test_swap_parameters_checked() -> None:
    with pytest.raises(ConfigError, match="at least 2"):
        SwapParams(drones=1)
    with pytest.raises(ConfigError, match="does not fit"):
        SwapParams(radius=2.0, obstacle_radius=(0.5, 1.0), clear=1.5)


def test_swap_benchmark_mission_puts_the_drones_on_the_circle() -> None:
    m = world_mission("swap", 2, drones=10, static=5)
    mission = mjswarm.mission_from_dict(m)
    f = _swap(2, drones=10, static=5)
    assert f.goals is not None
    assert_array_equal(mission.drones.start, f.starts)
    assert_array_equal(mission.formation.expected_final, f.goals)
    assert mission.target is not None
    assert_array_equal(mission.target.pos, f.goals[0])
    assert len(mission.obstacles) == 5


def test_swap_in_a_mission_world_is_refused_in_one_line() -> None:
    m = world_mission("spheres", 0)
    m["obstacles"] = []
    m["world"] = {"family": "swap"}
    with pytest.raises(ConfigError, match="places the drones itself"):
        mjswarm.mission_from_dict(m)


def test_doorway_has_one_door_and_no_way_around() -> None:
    p = DoorwayParams(width=2.0, height=6.0, overhang=30.0)
    f = WORLD_FAMILIES.get("doorway").fill(np.random.default_rng(1), BAND, p)
    boxes = sorted(f.obstacles, key=lambda o: o["pos"][0])
    assert len(boxes) == 3
    lo = [np.array(o["pos"]) - o["half_size"] for o in boxes]
    hi = [np.array(o["pos"]) + o["half_size"] for o in boxes]
    left, lintel, right = range(3)
    # the wall reaches 30 m past each side of the band, floor to ceiling
    assert lo[left][0] == pytest.approx(-45.0) and hi[right][0] == pytest.approx(45.0)
    assert lo[left][2] == pytest.approx(0.0) and hi[left][2] == pytest.approx(40.0)
    # the door: 2 m between the side pieces, the lintel from 6 m up
    assert lo[right][0] - hi[left][0] == pytest.approx(2.0)
    assert lo[lintel][2] == pytest.approx(6.0)
    assert lo[lintel][0] == pytest.approx(hi[left][0]) and hi[lintel][0] == pytest.approx(
        lo[right][0]
    )
    # a point in the door at flight altitude is in no box
    door = np.array([0.5 * (hi[left][0] + lo[right][0]), 40.0, 4.0])
    assert not any(np.all((door >= a) & (door <= b)) for a, b in zip(lo, hi))
    other = WORLD_FAMILIES.get("doorway").fill(np.random.default_rng(2), BAND, p)
    assert other.obstacles != f.obstacles
