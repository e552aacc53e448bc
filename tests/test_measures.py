"""The standard measures of :mod:`mjswarm.io.measures` on hand-made data with known answers.

Each answer is worked out by hand in the test: straight lines and sinusoids whose jerk
integrals have a closed form, rotors at known speeds, speed profiles with a known number
of stops, shapes similar by construction or with a disparity derived on paper, point sets
with a known Hausdorff distance, headings with a known mean cosine, and graphs (a chain,
a cycle, a complete graph) with known Laplacian spectra.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.io import measures as ms

T10 = np.arange(1001) / 100.0  # 0 to 10 s at 100 Hz


def _hexagon(side: float = 1.0) -> np.ndarray:
    """``(6, 3)`` a regular hexagon in the plane z = 0 (circumradius = side)."""
    a = np.arange(6) * math.pi / 3
    return np.stack([side * np.cos(a), side * np.sin(a), np.zeros(6)], axis=-1)


def _rotation(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about ``axis`` by ``angle`` [rad]."""
    k = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


# ---------------------------------------------------------------- smoothness
def test_a_straight_line_at_constant_speed_has_no_jerk_or_snap() -> None:
    vel = np.tile([1.5, -0.5, 0.25], (T10.size, 2, 1))
    np.testing.assert_array_equal(ms.jerk_integral(T10, vel), [0.0, 0.0])
    np.testing.assert_array_equal(ms.snap_integral(T10, vel), [0.0, 0.0])
    # constant acceleration (v = a t): jerk still zero, up to rounding
    ramp = 2.0 * T10[:, None, None] * np.array([1.0, 0.0, 0.0])
    assert ms.jerk_integral(T10, ramp)[0] == pytest.approx(0.0, abs=1e-12)


def test_the_jerk_and_snap_integrals_of_a_sinusoid() -> None:
    # x = A sin(w t): jerk -A w^3 cos(w t), snap A w^4 sin(w t). Over whole periods
    # (10 s of a 2 s period) int jerk^2 = A^2 w^6 T / 2 and int snap^2 = A^2 w^8 T / 2.
    # The differences shrink the squared amplitude by about (w dt)^2 / 6 (1.6e-4 here),
    # and the mean over the 998 or 999 interior samples misses up to two samples' worth
    # at the ends (2e-3): hence 3e-3.
    a, w, t_end = 0.5, math.pi, 10.0
    vel = np.zeros((T10.size, 1, 3))
    vel[:, 0, 0] = a * w * np.cos(w * T10)
    assert ms.jerk_integral(T10, vel)[0] == pytest.approx(a**2 * w**6 * t_end / 2, rel=3e-3)
    assert ms.snap_integral(T10, vel)[0] == pytest.approx(a**2 * w**8 * t_end / 2, rel=3e-3)
    # not a whole number of periods (9.3 s): int_0^T cos^2 = T / 2 + sin(2 w T) / (4 w);
    # the mean over the samples misses O(dt / T) at the ends
    t = T10[:931]
    exact = a**2 * w**6 * (t[-1] / 2 + math.sin(2 * w * t[-1]) / (4 * w))
    assert ms.jerk_integral(t, vel[:931])[0] == pytest.approx(exact, rel=5e-3)
    # two samples cannot hold a jerk
    assert np.isnan(ms.jerk_integral(T10[:2], vel[:2])).all()


# -------------------------------------------------------------------- effort
def test_rotor_energy_of_rotors_at_known_speeds() -> None:
    # c_d = 1e-7 N m s^2: four rotors at 500 rad/s deliver 4 * 1e-7 * 500^3 = 50 W, at
    # 1000 rad/s 400 W; for 10 s (the final row, uncommanded, delivers nothing): 500 J
    # and 4000 J. A drone whose rotors are off for the first 5 s: 250 J.
    time = np.arange(101) / 10.0
    speed = np.empty((101, 3, 4))
    speed[:, 0], speed[:, 1], speed[:, 2] = 500.0, 1000.0, 500.0
    speed[:50, 2] = 0.0
    speed[-1] = np.nan
    energy = ms.rotor_energy(time, speed, np.full(3, 1e-7))
    np.testing.assert_allclose(energy, [500.0, 4000.0, 250.0], rtol=1e-12)
    # each drone its own coefficient
    energy = ms.rotor_energy(time, speed, np.array([2e-7, 1e-7, 1e-7]))
    assert energy[0] == pytest.approx(1000.0, rel=1e-12)


# ------------------------------------------------------------------ progress
def test_stops_are_counted_once_each_and_not_at_the_start_or_the_end() -> None:
    # speeds [m/s] with stop 0.1 and move 0.2: at rest at the start (not a stop), moving,
    # stopped (1), noise between the thresholds (still stopped), moving, hovering with
    # noise across 0.1 only (one stop, 2), moving, and stopped to the end (the arrival).
    profile = (
        [0.0] * 5
        + [1.0] * 5
        + [0.05] * 3
        + [0.15, 0.05, 0.15]
        + [1.0] * 3
        + [0.09, 0.15, 0.09, 0.15, 0.09]
        + [1.0] * 3
        + [0.0] * 4
    )
    speed = np.array(profile)[:, None]
    assert ms.count_stops(speed, stop_speed=0.1, move_speed=0.2).tolist() == [2]
    # the same, still moving at the end: the last stop counts (3); never moving: 0
    moving_on = np.r_[profile, [1.0, 1.0]][:, None]
    assert ms.count_stops(moving_on, stop_speed=0.1, move_speed=0.2).tolist() == [3]
    assert ms.count_stops(np.zeros((10, 1)), stop_speed=0.1, move_speed=0.2).tolist() == [0]


def test_time_below_a_danger_distance() -> None:
    # 0.1 s samples; drone 0 under 0.5 m on 7 rows, drone 1 never (0.5 is not under)
    time = np.arange(20) / 10.0
    dist = np.full((20, 2), 2.0)
    dist[3:10, 0] = 0.2
    dist[:, 1] = 0.5
    np.testing.assert_allclose(ms.time_below(time, dist, 0.5), [0.7, 0.0], rtol=1e-12)


def test_path_length_of_a_square_and_of_an_l() -> None:
    # round a unit square (4 m) and along 3 m of x then 4 m of y (7 m)
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]], dtype=float)
    ell = np.array([[0, 0, 0], [1.5, 0, 0], [3, 0, 0], [3, 2, 0], [3, 4, 0]], dtype=float)
    np.testing.assert_allclose(
        ms.path_length(np.stack([square, ell], axis=1)), [4.0, 7.0], rtol=1e-12
    )


def test_time_to_goal_is_when_the_drone_arrives_to_stay() -> None:
    # drone 0 from x = 10 m towards the goal at 0 at 1 m/s, then holds at 0: within 1 m
    # from t = 9 s. Drone 1 flies through the goal and on: never arrives to stay. Drone 2
    # has no goal.
    t = np.arange(201) / 10.0
    pos = np.zeros((201, 3, 3))
    pos[:, 0, 0] = np.maximum(10.0 - t, 0.0)
    pos[:, 1, 0] = 10.0 - t
    goal = np.zeros((3, 3))
    goal[2] = np.nan
    got = ms.time_to_goal(t, pos, goal, tolerance=1.0)
    assert got[0] == pytest.approx(9.0, abs=1e-12)
    assert math.isinf(got[1]) and math.isnan(got[2])
    # a goal that moves away at the end is left again: never arrived to stay
    moving = np.broadcast_to(goal, (201, 3, 3)).copy()
    moving[-1, 0] = [5.0, 0.0, 0.0]
    assert math.isinf(ms.time_to_goal(t, pos, moving, tolerance=1.0)[0])


# ------------------------------------------------------------ formation shape
def test_a_rotated_scaled_translated_hexagon_has_the_hexagons_shape() -> None:
    hexagon = _hexagon()
    moved = 2.5 * hexagon @ _rotation((1, 2, 3), 0.7).T + [10.0, -4.0, 7.0]
    assert ms.procrustes_disparity(moved, hexagon) == pytest.approx(0.0, abs=1e-12)
    assert ms.laplacian_distance(moved, hexagon) == pytest.approx(0.0, abs=1e-12)
    # batched over time: (T, N, 3) against one shape
    both = np.stack([moved, hexagon])
    np.testing.assert_allclose(ms.procrustes_disparity(both, hexagon), [0, 0], atol=1e-12)


def test_procrustes_disparity_of_shapes_worked_out_by_hand() -> None:
    # An equilateral triangle of unit norm (side 1) against three evenly spaced collinear
    # points b = (-1, 0, 1) / sqrt(2) along x: A^T B = (A^T b) x^T has the one singular
    # value |a3 - a1| / sqrt(2) = 1 / sqrt(2), so the disparity is 1 - 1/2 = 1/2.
    tri = np.array([[1.0, 0, 0], [-0.5, math.sqrt(3) / 2, 0], [-0.5, -math.sqrt(3) / 2, 0]])
    line = np.array([[-1.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0]])
    assert ms.procrustes_disparity(tri, line) == pytest.approx(0.5, abs=1e-12)
    # a square against itself with two corners swapped (a bow tie): A^T B = diag(1/2, 0),
    # disparity 1 - 1/4 = 3/4; the assignment counts
    square = np.array([[1.0, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 0]])
    assert ms.procrustes_disparity(square[[0, 2, 1, 3]], square) == pytest.approx(0.75, abs=1e-12)
    # one point (all drones at one place) has no shape
    assert np.isnan(ms.procrustes_disparity(np.zeros((3, 3)), tri))


def test_laplacian_distance_of_two_triangles_worked_out_by_hand() -> None:
    # Equilateral: every off-diagonal entry of the normalised Laplacian is -1/2. The right
    # isosceles triangle (0,0), (1,0), (0,1): squared sides 1, 1, 2, degrees 2, 3, 3, so
    # entries -1/sqrt(6), -1/sqrt(6), -2/3. Squared Frobenius distance:
    # 4 (1/2 - 1/sqrt(6))^2 + 2 (1/6)^2.
    tri = np.array([[1.0, 0, 0], [-0.5, math.sqrt(3) / 2, 0], [-0.5, -math.sqrt(3) / 2, 0]])
    right = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    known = 4 * (0.5 - 1 / math.sqrt(6)) ** 2 + 2 / 36
    assert ms.laplacian_distance(right, tri) == pytest.approx(known, abs=1e-12)
    assert ms.laplacian_distance(tri, right) == pytest.approx(known, abs=1e-12)


def test_hausdorff_distance_of_known_point_sets() -> None:
    # {0, 1} and {0, 3} on x: 1 is 1 m from 0, 3 is 2 m from 1: 2 m, whatever the order
    a = np.array([[0.0, 0, 0], [1, 0, 0]])
    b = np.array([[0.0, 0, 0], [3, 0, 0]])
    assert ms.hausdorff(a, b) == pytest.approx(2.0, abs=1e-12)
    assert ms.hausdorff(b[::-1], a) == pytest.approx(2.0, abs=1e-12)
    # a set of three against one of its points: the farthest of the three from it
    c = np.array([[0.0, 0, 0], [3, 4, 0], [0, 0, 2]])
    assert ms.hausdorff(c, c[:1]) == pytest.approx(5.0, abs=1e-12)


def test_hausdorff_formation_ignores_where_the_formation_is_and_the_drones_order() -> None:
    slots = np.array([[[-1.5, 0, 5], [1.5, 0, 5]]])  # one sample, two slots 3 m apart
    # the drones 1 m apart about another centre: centred, +-0.5 against +-1.5 -> 1 m
    pos = np.array([[[20.5, 7, 1], [19.5, 7, 1]]])
    np.testing.assert_allclose(ms.hausdorff_formation(pos, slots), [1.0], atol=1e-12)
    # the slots' shape anywhere, drones swapped: 0
    np.testing.assert_allclose(
        ms.hausdorff_formation(slots[:, ::-1] + [3.0, 2.0, 1.0], slots), [0.0], atol=1e-12
    )


# ------------------------------------------------------------------ the swarm
def test_order_of_parallel_opposite_and_spread_headings() -> None:
    parallel = np.tile([1.0, 2.0, 0.0], (1, 4, 1)) * np.array([1, 2, 3, 0.5])[None, :, None]
    assert ms.order(parallel, min_speed=0.1)[0] == pytest.approx(1.0, abs=1e-12)
    opposite = np.array([[[1.0, 0, 0], [-2.0, 0, 0]]])
    assert ms.order(opposite, min_speed=0.1)[0] == pytest.approx(-1.0, abs=1e-12)
    # two pairs flying opposite ways: pair cosines 1, 1 and four of -1 -> -2/6
    pairs = np.array([[[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]]])
    assert ms.order(pairs, min_speed=0.1)[0] == pytest.approx(-1 / 3, abs=1e-12)
    # k headings spread evenly round a circle: sum_{i != j} cos = |sum u|^2 - k = -k
    for k in (3, 4, 6):
        a = 2 * math.pi * np.arange(k) / k
        spread = np.stack([np.cos(a), np.sin(a), np.zeros(k)], axis=-1)[None]
        assert ms.order(spread, min_speed=0.1)[0] == pytest.approx(-1 / (k - 1), abs=1e-12)
    # a hovering drone has no heading; with fewer than two moving, no order
    hover = np.array([[[1.0, 0, 0], [1.0, 0, 0], [0.0, 0, 0]], [[1.0, 0, 0], [0, 0, 0], [0, 0, 0]]])
    got = ms.order(hover, min_speed=0.1)
    assert got[0] == pytest.approx(1.0, abs=1e-12) and math.isnan(got[1])


def _chain(n: int, spacing: float = 1.0) -> np.ndarray:
    """``(1, n, 3)`` drones on the x axis, ``spacing`` apart."""
    pos = np.zeros((1, n, 3))
    pos[0, :, 0] = spacing * np.arange(n)
    return pos


def test_union_counts_the_connected_groups() -> None:
    assert ms.components(_chain(5), 1.5).tolist() == [1]
    # 0, 1, 2 and then 6, 7 (a 4 m gap): two groups at 1.5 m, one at 4 m
    split = np.zeros((1, 5, 3))
    split[0, :, 0] = [0, 1, 2, 6, 7]
    assert ms.components(split, 1.5).tolist() == [2]
    assert ms.components(split, 4.0).tolist() == [1]
    # nobody in range: every drone alone; over several samples at once
    far = np.concatenate([_chain(7, 10.0), _chain(7, 1.0)])
    assert ms.components(far, 1.5).tolist() == [7, 1]


def test_algebraic_connectivity_of_a_chain_a_cycle_and_a_complete_graph() -> None:
    for n in range(2, 9):  # a path graph of n nodes: 2 (1 - cos(pi / n))
        got = ms.algebraic_connectivity(_chain(n), 1.5)[0]
        assert got == pytest.approx(2 * (1 - math.cos(math.pi / n)), abs=1e-12)
        assert ms.algebraic_connectivity(_chain(n), 100.0)[0] == pytest.approx(n, abs=1e-12)
    # a hexagon of side 1 with links to 1.2 m: the cycle C6, 2 (1 - cos(2 pi / 6)) = 1
    ring = _hexagon()[None]
    assert ms.algebraic_connectivity(ring, 1.2)[0] == pytest.approx(1.0, abs=1e-12)
    # split in two: 0
    assert ms.algebraic_connectivity(_chain(4, 2.0), 1.5)[0] == pytest.approx(0.0, abs=1e-12)


def test_bottleneck_range_is_the_longest_link_the_shape_needs() -> None:
    line = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0], [3.5, 0, 0]])
    assert ms.bottleneck_range(line) == pytest.approx(2.0, abs=1e-12)
    assert ms.bottleneck_range(_hexagon(2.0)) == pytest.approx(2.0, abs=1e-12)
    assert ms.bottleneck_range(line[:1]) == 0.0


# ---------------------------------------------- through compute_metrics
# hand-made recordings as in test_metrics.py: 0.1 s rows, drone 0 leads, radius 0.25 m
from test_metrics import T20, _line, _recording  # noqa: E402

from mjswarm.io.metrics import compute_metrics, drone_pairs  # noqa: E402


@pytest.fixture(scope="module")
def pair_scene():
    import mjswarm

    # two drones of the default airframe: collision discs of radius 0.35 m and half-height
    # 0.04 m (bounding sphere sqrt(0.35^2 + 0.04^2) = 0.352 m)
    mission = mjswarm.mission_from_dict(
        {
            "name": "pair",
            "timing": {"duration": 2.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
            "drones": {"start": [[0, 0, 5], [-3, 0, 5]]},
            "formation": {"offsets": [[0, 0, 0], [-3, 0, 0]]},
            "leader": {"path": "hover"},
        }
    )
    return mjswarm.build_scene(mission)


def _pair(scene, offset: tuple[float, float, float]):
    """Drone 1 held at ``offset`` from drone 0 (flying +x at 1 m/s) on rows 100-109."""
    lead = _line(T20, (0, 0, 5), (1, 0, 0))
    other = _line(T20, (-3, 0, 5), (1, 0, 0))
    other[100:110] = lead[100:110] + offset
    rec = _recording(np.stack([lead, other], axis=1), offsets=[[0, 0, 0], [-3, 0, 0]])
    if scene is not None:
        rec.arrays["scene_xml"] = np.array(scene.xml)
        rec.arrays["drone_radius"] = np.array(0.35)
    return rec


def test_drone_contact_is_counted_on_the_exact_shapes(pair_scene) -> None:
    # stacked 0.5 m apart: the bounding spheres (2 x 0.35 m) overlap, the flat discs do
    # not: 0.5 - 2 x 0.04 = 0.42 m between them. No collision; the centres are still
    # within 2 r (the verdict's "drones too close").
    m = compute_metrics(_pair(pair_scene, (0, 0, 0.5)))
    assert m["collisions"]["drone_drone_by_distance"] == 0
    assert m["min_drone_clearance"]["value"] == pytest.approx(0.42, abs=1e-6)
    assert m["min_drone_clearance"]["source"] == "exact"
    assert m["failure_reasons"] == ["drones too close"] and m["success"] is False
    # 0.42 m < 0.5 m of danger distance on the ten rows: 1.0 s each
    assert m["danger_time"]["drone"]["per_drone"] == pytest.approx({"d0": 1.0, "d1": 1.0})
    # side by side 0.6 m apart: the discs overlap by 0.1 m sideways on the ten rows, one
    # event; the shortest way apart is up, by the two half-heights: depth 0.08 m
    pairs = drone_pairs(_pair(pair_scene, (0, 0.6, 0)))
    assert pairs.source == "exact" and pairs.overlap_events() == 1
    assert pairs.dist.min() == pytest.approx(-0.08, abs=1e-6)
    m = compute_metrics(_pair(pair_scene, (0, 0.6, 0)))
    assert m["collisions"]["drone_drone_by_distance"] == 1
    assert m["failure_reasons"] == ["collision", "drones too close"]


@pytest.mark.parametrize(("gap", "known"), [(0.40, 0.01), (0.38, -0.01)])
def test_a_tilted_drone_is_measured_on_its_tilted_disc(pair_scene, gap, known) -> None:
    # drone 1 pitched 90 deg: its disc stands upright, faces 0.04 m either side of its
    # centre along x. Centred ``gap`` m behind drone 0 (level), its near face is at
    # -(gap - 0.04) while drone 0's rim reaches -0.35: 0.40 leaves 0.01 m between them;
    # 0.38 overlaps by 0.01 m along x, the shortest way apart (up would take 0.35 + 0.04)
    rec = _pair(pair_scene, (-gap, 0, 0))
    half = math.sqrt(0.5)
    rec.arrays["quat"][100:110, 1] = [half, 0.0, half, 0.0]
    pairs = drone_pairs(rec)
    assert pairs.dist.min() == pytest.approx(known, abs=1e-6)
    assert pairs.overlap_events() == (1 if known < 0 else 0)


def test_without_a_scene_drones_are_spheres() -> None:
    # the same stacked pair without scene_xml: spheres of 0.25 m, 0.5 - 0.5 = 0 apart:
    # not an overlap; at 0.4 m, -0.1 m: one event
    m = compute_metrics(_pair(None, (0, 0, 0.5)))
    assert m["min_drone_clearance"] == {"value": 0.0, "source": "spheres", "range": 0.5}
    assert m["collisions"]["drone_drone_by_distance"] == 0
    m = compute_metrics(_pair(None, (0, 0, 0.4)))
    assert m["min_drone_clearance"]["value"] == pytest.approx(-0.1, abs=1e-12)
    assert m["collisions"]["drone_drone_by_distance"] == 1


def test_rotor_energy_uses_the_scenes_airframe(pair_scene) -> None:
    from mjswarm.vehicle.airframe import Airframe

    # every rotor commanded 500 rad/s for 20 s (200 commanded rows): 4 c_d 500^3 x 20 s
    m = compute_metrics(_pair(pair_scene, (0, 0, 3)))
    c_d = Airframe.default().drag_coeff
    assert m["rotor_energy"]["per_drone"]["d0"] == pytest.approx(4 * c_d * 500**3 * 20, rel=1e-12)
    assert m["rotor_energy"]["speeds"] == "commanded"
    assert m["rotor_power"]["mean"] == pytest.approx(4 * c_d * 500**3, rel=1e-12)
    # without the scene there are no coefficients
    assert compute_metrics(_pair(None, (0, 0, 3)))["rotor_energy"] is None


def test_the_standard_measures_of_a_formation_flying_in_its_slots() -> None:
    # a leader along x at 1 m/s to a target at (20, 0, 5); followers in their slots
    # (-3, 0, 0) and (0, -4, 0) throughout: the shape is the designed one
    lead = _line(T20, (0, 0, 5), (1, 0, 0))
    pos = np.stack([lead, lead + [-3, 0, 0], lead + [0, -4, 0]], axis=1)
    rec = _recording(pos, offsets=[[0, 0, 0], [-3, 0, 0], [0, -4, 0]], target=(20, 0, 5))
    m = compute_metrics(rec)
    shape = m["formation_shape"]
    assert shape["procrustes"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert shape["laplacian"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert shape["hausdorff"]["max"] == pytest.approx(0.0, abs=1e-12)
    # straight lines at constant speed: no jerk, no stop until the end; 20 m each
    assert m["jerk_integral"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert m["stops"]["total"] == 0
    assert m["path_length"]["mean"] == pytest.approx(20.0, abs=1e-9)
    # the leader within 1 m of the target from x = 19 m, t = 19 s; no follower goal
    assert m["time_to_goal"]["per_drone"] == {"d0": pytest.approx(19.0), "d1": None, "d2": None}
    assert m["time_to_goal"]["all"] == pytest.approx(19.0)
    # the designed shape needs links of 4 m (slot 2 to the leader): 1.2 x 4 = 4.8 m; in
    # range: 0-1 (3 m), 0-2 (4 m), not 1-2 (5 m): a chain of three, lambda_2 = 1
    swarm = m["swarm"]
    assert swarm["link_range"] == pytest.approx(4.8)
    assert swarm["union"] == {"max": 1, "final": 1}
    assert swarm["connectivity"]["min"] == pytest.approx(1.0, abs=1e-12)
    assert swarm["order"]["min"] == pytest.approx(1.0, abs=1e-12)
    # a shorter range given: 3.5 m links 0-1 only, two groups
    assert compute_metrics(rec, link_range=3.5)["swarm"]["union"]["max"] == 2


def test_the_report_shows_the_standard_measures(pair_scene) -> None:
    import json

    from mjswarm.io.metrics import metrics_json
    from mjswarm.io.report import format_table

    rec = _pair(pair_scene, (0, 0, 0.5))
    m = compute_metrics(rec)
    rows = {}
    for line in format_table(m, rec.meta).splitlines():
        label, _, value = line.strip().partition("  ")
        rows[label] = value.strip()
    assert rows["stops"] == str(m["stops"]["total"])
    assert rows["min drone clearance"] == "0.420 m (exact)"
    assert rows["time within 0.5 m, drone"] == "1.00 / 1.00 s"
    energy = m["rotor_energy"]
    assert rows["rotor energy"] == (
        f"{energy['mean']:.4g} / {energy['max']:.4g} J (commanded speeds)"
    )
    assert rows["planning time per tick"] == "- (not recorded)"
    # strict JSON: a follower without a goal reads null
    data = json.loads(metrics_json(m))
    assert data["time_to_goal"]["per_drone"]["d1"] is None
    assert data["stops"]["total"] == 0
