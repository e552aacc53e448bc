"""3-D ORCA: the linear programme on hand-made cases, the reciprocal half-spaces, a swap."""

from __future__ import annotations

import numpy as np
import pytest
from baseline_missions import circle, fly, pillar, swap

import mjswarm
from mjswarm.errors import ConfigError
from mjswarm.planning.orca import orca_halfspaces, solve_velocity_lp, surface_halfspaces


def _lp(
    normals: list, bounds: list, pref: list, vmax: float = 10.0, soft: list | None = None
) -> tuple[np.ndarray, bool]:
    n = np.array(normals, dtype=float)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    v, ok = solve_velocity_lp(
        n[None], np.array([bounds], dtype=float), np.array([pref], dtype=float), vmax,
        soft=None if soft is None else np.array([soft]),
    )  # fmt: skip
    return v[0], bool(ok[0])


def test_one_half_space_projects_the_preferred_velocity_onto_its_plane() -> None:
    v, ok = _lp([[1, 0, 0]], [1.0], [0.0, 2.0, 0.0])
    assert ok
    np.testing.assert_allclose(v, [1.0, 2.0, 0.0], atol=1e-12)
    v, ok = _lp([[1, 0, 0]], [1.0], [3.0, 2.0, 0.0])  # already inside: unchanged
    np.testing.assert_allclose(v, [3.0, 2.0, 0.0], atol=1e-12)


def test_two_and_three_half_spaces_meet_at_their_line_and_corner() -> None:
    v, ok = _lp([[1, 0, 0], [0, 1, 0]], [1.0, 1.0], [0.0, 0.0, 0.5])
    assert ok
    np.testing.assert_allclose(v, [1.0, 1.0, 0.5], atol=1e-12)
    v, ok = _lp([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(v, [1.0, 1.0, 1.0], atol=1e-12)
    # a wedge y >= 0, x + y >= 2, -x + y >= 2 (normals unit, bounds sqrt(2)): apex (0, 2, 0)
    s = np.sqrt(2.0)
    v, ok = _lp([[0, 1, 0], [1, 1, 0], [-1, 1, 0]], [0.0, s, s], [0.0, 0.0, 0.0])
    assert ok
    np.testing.assert_allclose(v, [0.0, 2.0, 0.0], atol=1e-12)


def test_the_speed_limit_holds_on_the_plane() -> None:
    # x >= 1 and |v| <= 2, wanted (0, 5, 0): on the plane's disc of radius sqrt(3)
    v, ok = _lp([[1, 0, 0]], [1.0], [0.0, 5.0, 0.0], vmax=2.0)
    assert ok
    np.testing.assert_allclose(v, [1.0, np.sqrt(3.0), 0.0], atol=1e-12)


def test_infeasible_sets_fall_back_to_the_least_violation() -> None:
    # x >= 1 and x <= -1: the least violation is 1 on both, at x = 0; y is free
    v, ok = _lp([[1, 0, 0], [-1, 0, 0]], [1.0, 1.0], [0.0, 0.5, 0.0])
    assert not ok
    np.testing.assert_allclose(v, [0.0, 0.5, 0.0], atol=1e-9)
    # x >= 3 with |v| <= 2: as near as the ball allows
    v, ok = _lp([[1, 0, 0]], [3.0], [0.0, 0.0, 0.0], vmax=2.0)
    assert not ok
    np.testing.assert_allclose(v, [2.0, 0.0, 0.0], atol=1e-9)
    # a hard row is kept whole; the soft one takes the whole violation
    v, ok = _lp([[1, 0, 0], [-1, 0, 0]], [1.0, 1.0], [0.0, 0.0, 0.0], soft=[False, True])
    np.testing.assert_allclose(v, [1.0, 0.0, 0.0], atol=1e-9)


def test_drones_are_solved_as_a_batch_each_as_alone() -> None:
    rng = np.random.default_rng(3)
    n = rng.normal(size=(40, 5, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    b = rng.uniform(-1.0, 1.5, size=(40, 5))
    pref = rng.normal(size=(40, 3))
    v, ok = solve_velocity_lp(n, b, pref, 2.0)
    assert ok.any() and (~ok).any()
    for i in range(40):
        vi, oki = solve_velocity_lp(n[i : i + 1], b[i : i + 1], pref[i : i + 1], 2.0)
        np.testing.assert_array_equal(vi[0], v[i])
        assert oki[0] == ok[i]
    # where feasible, every row holds and the ball too
    slack = np.einsum("nkj,nj->nk", n, v) - b
    assert slack[ok].min() > -1e-9
    assert np.linalg.norm(v, axis=1).max() <= 2.0 + 1e-9


def _pair(p_b: list, v_a: list, v_b: list, *, radius: float, horizon: float) -> tuple:
    """Both drones' ORCA velocities (preferred: their current ones), A at the origin."""
    pa, pb = np.zeros(3), np.array(p_b, dtype=float)
    va, vb = np.array(v_a, dtype=float), np.array(v_b, dtype=float)
    rel_pos = np.array([pb - pa, pa - pb])
    rel_vel = np.array([va - vb, vb - va])
    own = np.array([va, vb])
    n, b = orca_halfspaces(rel_pos, rel_vel, own, radius=radius, horizon=horizon, dt=0.01)
    out, ok = solve_velocity_lp(n[:, None], b[:, None], own, 100.0)
    assert ok.all()
    return out[0] - va, out[1] - vb, out[0] - out[1]


def test_two_drones_head_on_each_take_half_the_avoidance_on_the_cone() -> None:
    # p = (4, 0, 0), R = 1: the cone's half-angle asin(1/4); v_rel = (2, 0.2, 0) is inside it
    dva, dvb, rel = _pair([4.0, 0, 0], [1.0, 0.1, 0], [-1.0, -0.1, 0], radius=1.0, horizon=2.0)
    np.testing.assert_allclose(dva, -dvb, atol=1e-12)  # reciprocal: equal and opposite halves
    alpha, theta = np.arcsin(0.25), np.arctan2(0.2, 2.0)
    v = np.hypot(2.0, 0.2)
    # the new relative velocity is the nearest point of the cone's side: angle alpha
    assert np.arctan2(rel[1], rel[0]) == pytest.approx(alpha, abs=1e-12)
    assert np.linalg.norm(rel) == pytest.approx(v * np.cos(alpha - theta), abs=1e-12)
    assert np.linalg.norm(dva) == pytest.approx(v * np.sin(alpha - theta) / 2, abs=1e-12)
    # exactly head-on: each turns to its own right, the same amount
    dva, dvb, rel = _pair([4.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], radius=1.0, horizon=2.0)
    np.testing.assert_allclose(dva, -dvb, atol=1e-12)
    assert dva[1] < 0.0 < dvb[1] and dva[2] == 0.0
    assert np.arctan2(abs(rel[1]), rel[0]) == pytest.approx(np.arcsin(0.25), abs=1e-12)


def test_a_pair_inside_the_truncation_is_moved_onto_its_sphere() -> None:
    # p = (4, 0, 0), tau = 1, R = 1: v_rel = (3.5, 0.1, 0) is within R / tau of p / tau
    _, _, rel = _pair([4.0, 0, 0], [1.75, 0.05, 0], [-1.75, -0.05, 0], radius=1.0, horizon=1.0)
    assert np.linalg.norm(rel - [4.0, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-12)


def test_an_overlapping_pair_separates_within_one_tick() -> None:
    # centres 0.5 m apart, R = 1, at rest, dt = 0.01 s: the relative velocity must reach
    # (R - 0.5) / dt = 50 m/s apart, 25 m/s each
    dva, dvb, _ = _pair([0.5, 0, 0], [0.0, 0, 0], [0.0, 0, 0], radius=1.0, horizon=2.0)
    np.testing.assert_allclose(dva, [-25.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(dvb, [25.0, 0.0, 0.0], atol=1e-9)


def test_a_pair_already_apart_in_velocity_keeps_its_velocities() -> None:
    dva, dvb, _ = _pair([4.0, 0, 0], [-1.0, 0, 0], [1.0, 0, 0], radius=1.0, horizon=2.0)
    np.testing.assert_allclose(dva, 0.0, atol=1e-12)
    np.testing.assert_allclose(dvb, 0.0, atol=1e-12)


def test_a_surface_lets_the_gap_close_by_the_gap_less_the_margin_per_horizon() -> None:
    n, b = surface_halfspaces(
        np.array([2.0, 2.0]), np.array([[1.0, 0, 0], [1.0, 0, 0]]),
        np.array([[0.0, 0, 0], [-1.0, 0, 0]]), margin=0.5, horizon=1.0,
    )  # fmt: skip
    v, ok = solve_velocity_lp(
        n[:, None], b[:, None], np.array([[3.0, 1.0, 0], [3.0, 1.0, 0]]), 10.0
    )
    assert ok.all()
    # static: v_x <= (2 - 0.5) / 1; coming at 1 m/s: v_x + 1 <= 1.5
    np.testing.assert_allclose(v, [[1.5, 1.0, 0.0], [0.5, 1.0, 0.0]], atol=1e-12)


def test_two_drones_swapping_collide_without_avoidance_and_not_with_orca() -> None:
    _, a = fly(swap("none"))
    assert a["crashed"].any() and a["contact_drone"].any()  # the counterfactual collides
    sim, a = fly(swap("orca"))
    assert not a["crashed"].any() and not a["contact_drone"].any()
    gap = np.linalg.norm(a["pos"][:, 0] - a["pos"][:, 1], axis=1)
    assert gap.min() > 2.0 * sim.planner.drone_radius  # type: ignore[attr-defined]
    # both got where they were going
    np.testing.assert_allclose(a["pos"][-1], [[0.0, 16.0, 3.0], [0.0, 0.0, 3.0]], atol=0.3)


@pytest.mark.parametrize(
    ("orca", "match"),
    [({"time_horizon": 0.0}, r"planner\.orca\.time_horizon"),
     ({"max_neighbours": 2.5}, r"planner\.orca\.max_neighbours"),
     ({"drone_margin": float("nan")}, r"planner\.orca\.drone_margin"),
     ({"horizon": 1.0}, r"planner\.orca\.horizon: unknown key")],
)  # fmt: skip
def test_bad_orca_settings_are_refused_at_load(orca: dict, match: str) -> None:
    mission = swap("orca")
    mission["planner"]["orca"] = orca
    with pytest.raises(ConfigError, match=match):
        mjswarm.mission_from_dict(mission)


def test_eight_drones_swapping_through_the_centre_collide_without_avoidance_not_with_orca() -> None:
    mission, _ = circle("none")
    _, a = fly(mission)
    assert a["contact_drone"].any()  # the counterfactual collides
    mission, final = circle("orca")
    sim, a = fly(mission)
    assert not a["crashed"].any() and not a["contact_drone"].any()
    np.testing.assert_allclose(a["pos"][-1], final, atol=0.3)
    # eight at once leave some drones no velocity in every half-space: the least-violation
    # programme flew them
    assert sim.planner.infeasible > 0  # type: ignore[attr-defined]


def test_a_drone_flies_round_a_cylinder_it_hits_without_avoidance() -> None:
    _, a = fly(pillar("none"))
    assert a["contact_obstacle"].any()  # the counterfactual hits it
    sim, a = fly(pillar("orca"))
    assert not a["crashed"].any() and not a["contact_obstacle"].any()
    # the surface half-spaces keep about obstacle_margin (0.3 m) from the exact cylinder
    assert np.nanmin(a["clearance"]) > 0.2
    np.testing.assert_allclose(a["pos"][-1, 0], [0.0, 20.0, 3.0], atol=0.3)


def test_surfaces_are_moved_to_the_reference_points_and_the_nearest_kept() -> None:
    from mjswarm.planning import paper_settings
    from mjswarm.planning.baseline_settings import OrcaSettings
    from mjswarm.planning.orca import OrcaPlanner
    from mjswarm.state import DroneState, WorldState
    from mjswarm.vehicle.airframe import Airframe
    from mjswarm.world.geometry import PairDistances, Proximity

    mission = mjswarm.mission_from_dict(swap("orca"))
    planner = OrcaPlanner(
        paper_settings(mission), OrcaSettings(), airframe=Airframe.default(), dt=0.01
    )
    pos = np.array([[0.0, 0.0, 3.0], [5.0, 0.0, 3.0]])
    state = DroneState(pos, np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((2, 3)), np.zeros((2, 3)))
    # drone 0: obstacle 0 at 3 m in +x, obstacle 1 at 1 m in +y, the floor 2 m below;
    # drone 1: obstacle 0 at 0.5 m in -x. Codes: obstacles N + j, the floor N + M.
    rows = [(0, 2, 3.0, [1, 0, 0]), (0, 3, 1.0, [0, 1, 0]), (0, 4, 2.0, [0, 0, -1]),
            (1, 2, 0.5, [-1, 0, 0])]  # fmt: skip
    d = np.array([r[3] for r in rows], dtype=float)
    pts = np.zeros((4, 3))
    pairs = PairDistances(
        np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]), pts, pts, d,
    )  # fmt: skip
    world = WorldState(
        time=0.0, obstacle_pos=np.zeros((2, 3)),
        obstacle_vel=np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 0.0]]), obstacle_radius=np.ones(2),
        target_pos=np.zeros(3), target_vel=np.zeros(3),
        proximity=Proximity(0.0, 10.0, 2, 2, pairs),
    )  # fmt: skip
    planner.reset(state, world)
    planner.ref_pos = pos + [[0.2, 0.5, 0.0], [0.0, 0.0, 0.0]]  # drone 0's reference ahead
    s = planner.surfaces(state, world, limit=2)
    got = sorted(zip(s.drone.tolist(), s.gap.tolist(), map(tuple, s.velocity.tolist())))
    # gaps less the reference's lead along each direction; the nearest two of drone 0
    assert got == [(0, 0.5, (2.0, 0.0, 0.0)), (0, 2.0, (0.0, 0.0, 0.0)),
                   (1, 0.5, (0.0, 0.0, 1.0))]  # fmt: skip
