"""Olfati-Saber flocking: the lattice's equilibrium on hand-made pairs, and a flock to a goal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from baseline_missions import fly, pillar

import mjswarm
from mjswarm.errors import ConfigError
from mjswarm.planning.baseline import Surfaces
from mjswarm.planning.baseline_settings import FlockingSettings
from mjswarm.planning.flocking import bump, lattice_term, navigation_term, surface_term

F = FlockingSettings()  # d = 2 m, r = 2.4 m, eps = 0.1, a = b = 5, h_alpha = 0.2


def _pair(distance: float, v1: tuple = (0.0, 0.0, 0.0)) -> np.ndarray:
    pos = np.array([[0.0, 0.0, 3.0], [distance, 0.0, 3.0]])
    vel = np.array([[0.0, 0.0, 0.0], v1])
    return lattice_term(pos, vel, F)


def test_the_force_on_two_drones_at_the_lattice_spacing_is_zero() -> None:
    np.testing.assert_allclose(_pair(2.0), 0.0, atol=1e-12)
    # along any direction: three drones on an equilateral triangle of side d
    tri = np.array([[0.0, 0, 0], [2.0, 0, 0], [1.0, math.sqrt(3.0), 0]]) + [0.0, 0.0, 3.0]
    np.testing.assert_allclose(lattice_term(tri, np.zeros((3, 3)), F), 0.0, atol=1e-12)


def test_nearer_than_the_spacing_repels_farther_attracts_beyond_the_range_nothing() -> None:
    near, far = _pair(1.6), _pair(2.2)
    assert near[0, 0] < 0.0 < near[1, 0]  # pushed apart
    assert far[0, 0] > 0.0 > far[1, 0]  # drawn together
    for u in (near, far):
        np.testing.assert_allclose(u[0], -u[1], atol=1e-12)  # equal and opposite
        np.testing.assert_allclose(u[:, 1:], 0.0, atol=1e-12)  # along the pair's line
    np.testing.assert_array_equal(_pair(2.5), 0.0)  # beyond r = 1.2 d = 2.4 m


def test_velocity_consensus_at_the_spacing_is_the_bump_weighted_difference() -> None:
    # at |z| = d the gradient term is zero: u_0 = c2 a_01 (p_1 - p_0), by hand:
    # |2|_s = (sqrt(1.4) - 1) / 0.1, r_s = (sqrt(1.576) - 1) / 0.1, a_01 = rho_0.2(|2|_s / r_s)
    x = (math.sqrt(1.4) - 1.0) / (math.sqrt(1.576) - 1.0)
    a01 = 0.5 * (1.0 + math.cos(math.pi * (x - 0.2) / 0.8))
    u = _pair(2.0, v1=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(u[0], [2.0 * 1.0 * a01, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(u[1], -u[0], atol=1e-12)


def test_the_bump_function_by_hand() -> None:
    np.testing.assert_allclose(bump(np.array([0.1, 0.6, 1.0, 1.2, -0.1]), 0.2), [1, 0.5, 0, 0, 0])


def test_a_surface_repels_and_damps_only_the_approach() -> None:
    # a wall 0.5 m ahead in +x (d' = 2 m), the drone flying at (1, 1, 0); none 2.5 m ahead
    surf = Surfaces(np.array([0]), np.array([0.5]), np.array([[1.0, 0, 0]]), np.zeros((1, 3)))
    u = surface_term(surf, np.array([[1.0, 1.0, 0.0]]), F, radius=0.35)
    assert u[0, 0] < 0.0  # away from the wall
    np.testing.assert_allclose(u[0, 1:], 0.0, atol=1e-12)  # the slide along it is left alone
    far = Surfaces(np.array([0]), np.array([2.5]), np.array([[1.0, 0, 0]]), np.zeros((1, 3)))
    np.testing.assert_array_equal(
        surface_term(far, np.array([[1.0, 1.0, 0.0]]), F, radius=0.35), 0.0
    )


def test_navigation_is_zero_on_the_moving_goal_and_bounded_far_from_it() -> None:
    goal, gv = np.array([5.0, 0.0, 3.0]), np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(navigation_term(goal[None], gv[None], goal, gv, F), 0.0)
    far = navigation_term(np.array([[1005.0, 0.0, 3.0]]), gv[None], goal, gv, F)
    assert -F.c1_gamma < far[0, 0] < -0.999 * F.c1_gamma  # sigma_1 saturates at c1


STARTS = [[0, 0, 3], [2.5, 0, 3], [0, 2.5, 3], [2.5, 2.5, 3], [1.2, 1.2, 5.0], [1.2, -2, 4]]
GOAL = [1.0, 20.0, 4.0]


def _flock(flocking: dict) -> dict:
    return {
        "name": "flock",
        "timing": {"duration": 25.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 40, 20]},
        "planner": {"type": "flocking", "flocking": flocking},
        "drones": {"start": STARTS},
        "formation": {"offsets": (np.array(STARTS, float) - STARTS[0]).tolist()},
        "leader": {"path": "target", "speed": 1.5},
        "target": {"pos": GOAL},
    }


def test_a_flock_reaches_the_goal_keeping_the_lattice_spacing() -> None:
    scene = mjswarm.build_scene(mjswarm.mission_from_dict(_flock({})))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(scene.mission.timing.duration, [rec])
    a = rec.recording().arrays
    assert not a["crashed"].any() and not a["contact_drone"].any()
    end = a["pos"][-1]
    assert np.linalg.norm(end.mean(axis=0) - GOAL) < 0.5
    gaps = np.linalg.norm(end[:, None] - end[None], axis=-1)
    np.fill_diagonal(gaps, np.inf)
    # every drone's nearest neighbour near d = 2 m (the goal's pull compresses it a little)
    np.testing.assert_allclose(gaps.min(axis=1), F.distance, rtol=0.05)
    # and on the way (from 5 s on, once the lattice formed from the 2.5 m grid)
    moving = a["time"] > 5.0
    p = a["pos"][moving]
    g = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    g[:, np.arange(6), np.arange(6)] = np.inf
    np.testing.assert_allclose(g.min(axis=2), F.distance, rtol=0.05)


def test_a_drone_flies_round_a_cylinder_it_hits_without_avoidance() -> None:
    _, a = fly(pillar("none"))
    assert a["contact_obstacle"].any()  # the counterfactual hits it
    mission = pillar("flocking")
    mission["timing"]["duration"] = 20.0
    _, a = fly(mission)
    assert not a["crashed"].any() and not a["contact_obstacle"].any()
    assert np.nanmin(a["clearance"]) > 0.5
    assert a["pos"][-1, 0, 1] > 11.5  # past the cylinder (y = 10 +- 1)


@pytest.mark.parametrize(
    ("flocking", "match"),
    [({"distance": 0.0}, r"planner\.flocking\.distance"),
     ({"a": 6.0}, r"planner\.flocking\.a: must be <= b"),
     ({"h_alpha": 1.0}, r"planner\.flocking\.h_alpha"),
     ({"range_ratio": 1.0}, r"planner\.flocking\.range_ratio"),
     ({"spacing": 2.0}, r"planner\.flocking\.spacing: unknown key")],
)  # fmt: skip
def test_bad_flocking_settings_are_refused_at_load(flocking: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        mjswarm.mission_from_dict(_flock(flocking))


def test_a_drone_out_of_the_flock_only_repels() -> None:
    """``repel_only`` (a leader replaced under ``elect``): beyond the spacing d = 2 m (and
    within kappa d = 2.4 m) the flock's term draws drone 0 to drone 1 and to its velocity,
    the repel-only one not at all; nearer than d, at the same velocity, the repulsion is
    the same; drone 1's own row is the flock's as ever."""
    f = FlockingSettings()
    out = np.array([False, True])
    pos = np.array([[0.0, 0.0, 3.0], [2.2, 0.0, 3.0]])
    vel = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    plain = lattice_term(pos, vel, f)
    apart = lattice_term(pos, vel, f, repel_only=out)
    assert plain[0, 0] > 0.0
    np.testing.assert_array_equal(apart[0], 0.0)
    np.testing.assert_array_equal(apart[1], plain[1])
    near = np.array([[0.0, 0.0, 3.0], [1.0, 0.0, 3.0]])
    rest = np.zeros((2, 3))
    pushed = lattice_term(near, rest, f, repel_only=out)
    np.testing.assert_array_equal(pushed, lattice_term(near, rest, f))
    assert pushed[0, 0] < 0.0
