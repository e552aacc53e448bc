"""A tunnel world's difficulty (mjswarm.world.difficulty) on hand-made worlds with known
answers: trunks at a known spacing, an empty tunnel, a zig-zag of walls, no passage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.world.difficulty import (
    Disc,
    Polygon,
    Tunnel,
    bottleneck,
    clearance_map,
    difficulty,
    mean_clearance,
    sections,
    tortuosity,
)


def _tunnel(lo: float, hi: float, start: tuple, goal: tuple) -> Tunnel:
    return Tunnel((lo, hi), np.array(start, float), np.array(goal, float))


def _rect(x0: float, x1: float, y0: float, y1: float) -> Polygon:
    return Polygon(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float))


def test_two_trunks_the_bottleneck_is_their_spacing_less_the_radii() -> None:
    # a 6 m tunnel; trunks of 0.4 and 0.6 m at x = -1.4 and 1.6: the gaps beside them are
    # 1.2 and 0.8 m, between them 3.0 - 1.0 = 2.0 m, and no way round: every way passes
    # between them or beside one (2.0 against the others' chains, each with a link >= 2)
    t = _tunnel(-3.0, 3.0, (0.0, 0.0), (0.0, 20.0))
    trunks = [Disc(np.array([-1.4, 10.0]), 0.4), Disc(np.array([1.6, 10.0]), 0.6)]
    assert bottleneck(t, trunks) == pytest.approx(2.0, abs=1e-12)
    # moved 0.5 m apart, a third trunk in the middle: its two gaps are the bottleneck
    trunks = [Disc(np.array([-2.0, 10.0]), 0.5), Disc(np.array([0.0, 10.0]), 0.3),
              Disc(np.array([2.0, 10.0]), 0.5)]  # fmt: skip
    assert bottleneck(t, trunks) == pytest.approx(2.0 - 0.5 - 0.3, abs=1e-12)


def test_an_empty_tunnel_is_its_width() -> None:
    t = _tunnel(-4.0, 4.0, (-2.0, 0.0), (2.0, 20.0))
    assert bottleneck(t, []) == 8.0
    grid = clearance_map(t, [], cell=0.1)
    # the distance to the nearer side, averaged across: W / 4 (80 cell centres, symmetric)
    assert mean_clearance(grid) == pytest.approx(2.0, abs=1e-12)
    # the straight way is free: no detour
    assert tortuosity(t, [], grid, clearance=0.65) == pytest.approx(1.0, abs=1e-12)


def test_a_zig_zag_of_walls_has_the_tortuosity_of_its_way_round_their_ends() -> None:
    # a 10 m tunnel from (5, 0) to (5, 30); two walls 0.2 m thick, at y = 10 from the left
    # side to x = 8 and at y = 20 from x = 2 to the right side: the way of a disc of radius
    # c goes round the first wall's right end and the second's left end: tangents to the
    # circles of radius c about the four corners, arcs about them, and the two end faces
    c, h = 0.3, 0.05
    t = _tunnel(0.0, 10.0, (5.0, 0.0), (5.0, 30.0))
    walls = [_rect(0.0, 8.0, 9.9, 10.1), _rect(2.0, 10.0, 19.9, 20.1)]
    assert bottleneck(t, walls) == pytest.approx(2.0, abs=1e-12)
    s, g = np.array([5.0, 0.0]), np.array([5.0, 30.0])
    a, b = np.array([8.0, 9.9]), np.array([8.0, 10.1])  # the first wall's end, passed left
    p, q = np.array([2.0, 19.9]), np.array([2.0, 20.1])  # the second's, passed right

    def heading(v: np.ndarray) -> float:
        return math.atan2(v[1], v[0])

    # from s to the circle about a (on the way's left): a tangent of sqrt(D^2 - c^2), its
    # heading the line's turned clockwise by asin(c / D)
    d1 = float(np.linalg.norm(a - s))
    h1 = heading(a - s) - math.asin(c / d1)
    # b to p, crossing over (b on the left, p on the right): an inner tangent
    d2 = float(np.linalg.norm(p - b))
    h2 = heading(p - b) + math.asin(2 * c / d2)
    d3 = float(np.linalg.norm(g - q))
    h3 = heading(g - q) - math.asin(c / d3)
    up = math.pi / 2
    arcs = c * ((up - h1) + (h2 - up) + (h2 - up) + (up - h3))
    length = (math.sqrt(d1**2 - c**2) + 0.2 + math.sqrt(d2**2 - 4 * c**2) + 0.2
              + math.sqrt(d3**2 - c**2) + arcs)  # fmt: skip
    exact = length / 30.0
    found = tortuosity(t, walls, clearance_map(t, walls, cell=h), clearance=c)
    # the way shortened over grid cells: never shorter, longer by a part of a cell at each of
    # the four corners (a bound of one cell each)
    assert exact <= found <= exact + 4 * h / 30.0
    assert found > 1.05  # a real detour (exact: 1.0898)


def test_no_passage_the_bottleneck_and_the_way_agree() -> None:
    # three trunks of 0.5 m, 2 m apart across a 6 m tunnel: gaps of 0.5, 1.0, 1.0, 0.5 m
    t = _tunnel(-3.0, 3.0, (0.0, 0.0), (0.0, 20.0))
    trunks = [Disc(np.array([x, 10.0]), 0.5) for x in (-2.0, 0.0, 2.0)]
    assert bottleneck(t, trunks) == pytest.approx(1.0, abs=1e-12)
    # a drone needing 1.3 m finds no way; one needing 0.9 m does
    tight = difficulty(t, trunks, drone_radius=0.35, margin=0.3, cell=0.05)
    assert tight.need == pytest.approx(1.3) and not tight.passable
    assert math.isinf(tight.tortuosity)
    # the grid search alone finds no way either (the gap is 0.3 m, six cells, too narrow)
    grid = clearance_map(t, trunks, cell=0.05)
    assert math.isinf(tortuosity(t, trunks, grid, clearance=0.65))
    loose = difficulty(t, trunks, drone_radius=0.25, margin=0.2, cell=0.05)
    assert loose.passable and math.isfinite(loose.tortuosity) and loose.tortuosity >= 1.0


def _mission(obstacles: list[dict]) -> object:
    from mjswarm.experiments.worlds import world_mission
    from mjswarm.scene.mission import mission_from_dict

    mapping = world_mission("wall", 0)
    mapping["obstacles"] = obstacles
    return mission_from_dict(mapping)


def test_sections_are_the_exact_cuts_at_the_altitude() -> None:
    mission = _mission([
        {"radius": 2.0, "pos": [0.0, 30.0, 3.0]},  # a sphere 1 m below: r sqrt(3)
        {"radius": 1.0, "pos": [5.0, 30.0, 10.0]},  # a sphere above the plane: none
        {"shape": "cylinder", "radius": 0.3, "half_height": 5.0, "pos": [-5.0, 30.0, 5.0]},
        {"shape": "box", "half_size": [1.0, 2.0, 5.0], "pos": [8.0, 40.0, 5.0],
         "euler_deg": [0.0, 0.0, 90.0]},  # turned a quarter: 4 m across, 2 m along
    ])  # fmt: skip
    found = sections(mission.obstacles, 4.0)  # type: ignore[attr-defined]
    assert len(found) == 3
    sphere, trunk, box = found
    assert isinstance(sphere, Disc) and sphere.radius == pytest.approx(math.sqrt(3.0))
    assert isinstance(trunk, Disc) and trunk.radius == 0.3
    assert isinstance(box, Polygon)
    np.testing.assert_allclose(box.vertices.min(axis=0), [6.0, 39.0], atol=1e-12)
    np.testing.assert_allclose(box.vertices.max(axis=0), [10.0, 41.0], atol=1e-12)


def test_a_shape_with_no_exact_section_is_refused() -> None:
    mission = _mission([{"shape": "capsule", "radius": 0.3, "half_height": 3.0,
                         "pos": [0.0, 30.0, 3.0], "euler_deg": [0.0, 30.0, 0.0]}])  # fmt: skip
    with pytest.raises(ConfigError, match="no exact section"):
        sections(mission.obstacles, 4.0)  # type: ignore[attr-defined]


def test_a_section_past_the_start_is_not_a_tunnel() -> None:
    t = _tunnel(-3.0, 3.0, (0.0, 0.0), (0.0, 20.0))
    with pytest.raises(ConfigError, match="not a tunnel"):
        bottleneck(t, [Disc(np.array([0.0, 0.2]), 0.5)])
