"""Metrics on hand-made recordings whose answers are worked out by hand in each test.

Every recording here is built in NumPy, not simulated: drones on straight lines
and circles, obstacles at known distances, scripted contacts, a drone that stops,
a follower off its slot by a known distance. Samples are 0.1 s apart (``time =
k / 10``), the drone radius is 0.25 m (so 2 r = 0.5 m), and, as in a version-2
recording, the final row has no command or reference (NaN).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.io.metrics import compute_metrics, formation_yaw
from mjswarm.io.record import Recording

R_DRONE = 0.25


def _recording(
    pos: np.ndarray,
    *,
    vel: np.ndarray | None = None,
    quat: np.ndarray | None = None,
    ref_yaw: float = 0.0,
    obstacles: list[tuple[tuple[float, float, float], float]] = (),  # type: ignore[assignment]
    target: tuple[float, float, float] | None = None,
    contact_obstacle: np.ndarray | None = None,
    contact_drone: np.ndarray | None = None,
    offsets: np.ndarray | None = None,
    expected: list[list[float]] | None = None,
    columns: dict[str, np.ndarray] | None = None,
    **meta_extra: object,
) -> Recording:
    """A version-2 recording of ``pos`` ``(T, N, 3)``; drone 0 leads.

    Without ``columns`` it is a file of mjswarm 0.2.0 (no clearance, floor or crash
    columns); ``columns`` gives them (the missing ones filled: no contact, no crash,
    nothing within range). ``meta_extra`` goes into meta as given.
    """
    t, n, _ = pos.shape
    time = np.arange(t) / 10.0
    if vel is None:
        vel = np.gradient(pos, time, axis=0)
    if quat is None:
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (t, n, 1))
    if offsets is None:
        offsets = pos[0] - pos[0, 0]

    def command(shape: tuple[int, ...], value: float = 0.0) -> np.ndarray:
        arr = np.full((t, *shape), value)
        arr[-1] = np.nan  # the final state: nothing was commanded after it
        return arr

    m = len(obstacles)
    obs = np.array([c for c, _ in obstacles], dtype=np.float64).reshape(1, m, 3)
    arrays = {
        "time": time,
        "pos": pos,
        "quat": quat,
        "vel": vel,
        "omega": np.zeros((t, n, 3)),
        "rotor_speed": command((n, 4), 500.0),
        "wrench": command((n, 4)),
        "ref_pos": command((n, 3)),
        "ref_vel": command((n, 3)),
        "ref_acc": command((n, 3)),
        "ref_yaw": command((n,), ref_yaw),
        "obstacle_pos": np.repeat(obs, t, axis=0),
        "obstacle_vel": np.zeros((t, m, 3)),
        "obstacle_radius": np.array([r for _, r in obstacles], dtype=np.float64),
        "target_pos": np.tile(target if target is not None else [np.nan] * 3, (t, 1)),
        "contact_obstacle": np.zeros((t, n), bool)
        if contact_obstacle is None
        else contact_obstacle,
        "contact_drone": np.zeros((t, n), bool) if contact_drone is None else contact_drone,
        "drone_radius": np.array(R_DRONE),
    }
    meta = {
        "schema_version": 2,
        "drone_names": [f"d{i}" for i in range(n)],
        "leader_index": 0,
        "formation_offsets": np.asarray(offsets).tolist(),
        "dt_control": 0.1,
        "record_dt": 0.1,
        "truncated": False,
    }
    if expected is not None:
        meta["expected_final_pos"] = expected
    if columns is not None:
        arrays["contact_floor"] = columns.get("contact_floor", np.zeros((t, n), bool))
        arrays["crashed"] = columns.get("crashed", np.zeros((t, n), bool))
        arrays["clearance"] = columns.get("clearance", np.full((t, n), np.inf))
        arrays["floor_clearance"] = columns.get("floor_clearance", np.full((t, n), np.inf))
    meta.update(meta_extra)
    return Recording(arrays=arrays, meta=meta)


def _line(t: np.ndarray, start: tuple[float, float, float], velocity: tuple[float, float, float]):
    """``(T, 3)`` positions of a straight line at constant velocity."""
    return np.asarray(start) + t[:, None] * np.asarray(velocity)


T20 = np.arange(201) / 10.0  # 0 to 20 s


# ------------------------------------------------------------------ formation
def test_slot_error_counts_only_the_samples_after_the_settle_time() -> None:
    # leader along x at 1 m/s; follower's slot 2 m behind it (offset (-2, 0, 0), heading 0).
    # The follower is beside its slot by y: 2.0 m for rows 0-99 (t < 10 s, excluded),
    # 0.3 m for rows 100-149 (50 rows) and 0.5 m for rows 150-200 (51 rows).
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    follower = _line(T20, (-2, 0, 5), (1, 0, 0))
    follower[:100, 1], follower[100:150, 1], follower[150:, 1] = 2.0, 0.3, 0.5
    rec = _recording(np.stack([leader, follower], axis=1), offsets=[[0, 0, 0], [-2, 0, 0]])
    m = compute_metrics(rec)

    # RMS over rows 100-200: sqrt((50 * 0.3^2 + 51 * 0.5^2) / 101) = sqrt(17.25 / 101)
    (row,) = m["slot_error"]["per_follower"]
    assert row["drone"] == "d1"
    assert row["rms"] == pytest.approx(math.sqrt(17.25 / 101), abs=1e-12)
    assert row["max"] == pytest.approx(0.5, abs=1e-12)
    assert m["slot_error"]["rms"] == row["rms"] and m["slot_error"]["max"] == row["max"]
    # the closest the two come: 2 m apart in x, 0.3 m in y -> sqrt(4.09)
    assert m["min_inter_agent_distance"] == pytest.approx(math.sqrt(4.09), abs=1e-12)
    assert m["min_clearance"] is None and m["time_to_reform"] is None
    assert m["duration"] == pytest.approx(20.0) and m["drones"] == 2
    # with no settling time the 2 m of the first ten seconds count
    assert compute_metrics(rec, settle_time=0.0)["slot_error"]["max"] == pytest.approx(2.0)


def test_slot_error_at_the_end_is_the_worst_followers_rms_over_the_last_five_seconds() -> None:
    # two followers 2 m behind and 2 m beside the leader (offsets (-2, 0, 0), (0, -2, 0)).
    # Over the last 5 s (t >= 15 s: rows 150-200, 51 rows) follower 1 is 0.4 m off its slot
    # on 20 rows and on its slot on 31; follower 2 is 0.1 m off on all 51. Before that
    # both are 3 m off, which the end must not see.
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    f1, f2 = _line(T20, (-2, 0, 5), (1, 0, 0)), _line(T20, (0, -2, 5), (1, 0, 0))
    f1[:150, 2] += 3.0
    f2[:150, 2] += 3.0
    f1[150:170, 1] += 0.4
    f2[150:, 0] += 0.1
    rec = _recording(
        np.stack([leader, f1, f2], axis=1), offsets=[[0, 0, 0], [-2, 0, 0], [0, -2, 0]]
    )
    slot = compute_metrics(rec)["slot_error"]
    # follower 1: sqrt(20 * 0.16 / 51) = 0.2505 m; follower 2: 0.1 m; the worst is the end
    assert slot["end_window"] == 5.0
    assert slot["end"] == pytest.approx(math.sqrt(20 * 0.16 / 51), abs=1e-12)
    assert slot["max"] == pytest.approx(3.0, abs=1e-12)  # the whole run after 10 s sees the 3 m


def test_slots_turn_with_the_leaders_yaw_reference_through_the_final_row() -> None:
    # heading 90 deg: the offset (-2, 0, 0) "behind" the leader is (0, -2, 0) in the world.
    # A follower flying 2 m to the leader's -y side is exactly in its slot at every row,
    # the final row too (it has no reference: the previous row's heading holds).
    leader = _line(T20, (0, 0, 5), (0, 1, 0))
    in_slot = _line(T20, (0, -2, 5), (0, 1, 0))
    rec = _recording(
        np.stack([leader, in_slot], axis=1), ref_yaw=math.pi / 2, offsets=[[0, 0, 0], [-2, 0, 0]]
    )
    m = compute_metrics(rec, settle_time=0.0)
    assert m["slot_error"]["max"] == pytest.approx(0.0, abs=1e-12)
    # the unturned slot, 2 m behind in world x, is |(-2, 0) - (0, -2)| = 2 sqrt(2) off
    unturned = _line(T20, (-2, 0, 5), (0, 1, 0))
    rec = _recording(
        np.stack([leader, unturned], axis=1), ref_yaw=math.pi / 2, offsets=[[0, 0, 0], [-2, 0, 0]]
    )
    m = compute_metrics(rec, settle_time=0.0)
    assert m["slot_error"]["rms"] == pytest.approx(2 * math.sqrt(2), abs=1e-12)
    assert m["slot_error"]["max"] == pytest.approx(2 * math.sqrt(2), abs=1e-12)


def test_formation_yaw_holds_the_last_reference_over_rows_without_one() -> None:
    ref = np.array([[np.nan], [0.5], [0.7], [np.nan], [np.nan]])
    quat = np.tile([1.0, 0, 0, 0], (5, 1, 1))
    np.testing.assert_array_equal(
        formation_yaw({"ref_yaw": ref, "quat": quat}, 0), [0.5, 0.5, 0.7, 0.7, 0.7]
    )
    # no reference at all: the attitude's yaw (here 0)
    none = np.full((5, 1), np.nan)
    np.testing.assert_array_equal(formation_yaw({"ref_yaw": none, "quat": quat}, 0), 0.0)


def test_attitude_settling_time_of_a_follower_that_levels_out() -> None:
    # two drones hovering in their slots, level reference (ref_acc = 0, yaw 0). The follower
    # is rolled 5 deg (outside the 2 deg tolerance) for rows 0-19 and level from row 20
    # (t = 2.0 s) on, for longer than the 10 s hold: it settles at 2.0 s.
    pos = np.stack([_line(T20, (0, 0, 5), (0, 0, 0)), _line(T20, (-3, 0, 5), (0, 0, 0))], axis=1)
    quat = np.tile([1.0, 0, 0, 0], (201, 2, 1))
    half = math.radians(5.0) / 2
    quat[:20, 1] = [math.cos(half), math.sin(half), 0, 0]
    m = compute_metrics(_recording(pos, quat=quat))
    att = m["attitude_settling"]
    assert att["tolerance_deg"] == 2.0
    assert att["per_follower"]["d1"] == pytest.approx([2.0, 0.0, 0.0], abs=1e-12)
    assert att["max"] == pytest.approx([2.0, 0.0, 0.0], abs=1e-12)


# ------------------------------------------------------------------ obstacles
def test_clearance_to_a_sphere_passed_at_a_known_distance() -> None:
    # one drone along y = 0 from x = -10 to 10; a sphere of radius 1 centred at (0, 3, 5).
    # Centre distance sqrt(x^2 + 9), least at x = 0 (row 100): 3 - 1 - 0.25 = 1.75 m.
    # Within 5 m of clearance while sqrt(x^2 + 9) < 6.25, |x| < 5.48: last at x = 5.4, t = 15.4.
    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    m = compute_metrics(_recording(pos, obstacles=[((0, 3, 5), 1.0)]))
    assert m["min_clearance"] == pytest.approx(1.75, abs=1e-12)
    assert m["last_obstacle_time"] == pytest.approx(15.4, abs=1e-12)
    assert m["time_to_reform"] is None  # no followers
    assert m["collisions"] == {
        "drone_obstacle_by_distance": 0,
        "drone_obstacle_by_contact": 0,
        "drone_drone_by_distance": 0,
        "drone_drone_by_contact": 0,
        "drone_floor_by_distance": 0,
        "drone_floor_by_contact": 0,
        "total": 0,
    }
    # a hand-made file without scene or clearance column: its obstacles are spheres
    assert m["clearance"] == {"source": "spheres", "range": math.inf}
    assert m["min_floor_clearance"] is None and m["crashes"] == []
    assert m["min_inter_agent_distance"] is None
    assert m["path_length_ratio"] == pytest.approx({"mean": 1.0, "max": 1.0})
    assert m["success"] is True and m["failure_reasons"] == []


def test_time_to_reform_after_the_last_obstacle_encounter() -> None:
    # leader along x (y = 0); follower's slot (-2, 0, 0); sphere of radius 1 at (5, 4, 5).
    # The follower flies 1 m to the -y side of its slot until row 119 and 0.2 m to the +y
    # side from row 120 (t = 12.0 s) on.
    # Leader within 5 m of clearance while (t - 5)^2 + 16 < 6.25^2: up to t = 9.8 s.
    # Follower (y = -1): (t - 7)^2 + 25 < 39.0625 -> |t - 7| < 3.75: up to t = 10.7 s;
    # at y = 0.2 from 12 s: (t - 7)^2 + 14.44 > 39.0625 -> never near again.
    # Last encounter 10.7 s; all followers within 0.5 m of their slots from 12.0 s to the
    # end: re-formed 1.3 s after it.
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    follower = _line(T20, (-2, 0, 5), (1, 0, 0))
    follower[:120, 1], follower[120:, 1] = -1.0, 0.2
    rec = _recording(
        np.stack([leader, follower], axis=1),
        obstacles=[((5, 4, 5), 1.0)],
        offsets=[[0, 0, 0], [-2, 0, 0]],
    )
    m = compute_metrics(rec)
    assert m["last_obstacle_time"] == pytest.approx(10.7, abs=1e-12)
    assert m["time_to_reform"] == pytest.approx(1.3, abs=1e-12)
    # leader passes 4 m from the centre: 4 - 1.25; the follower 5 m: 3.75
    assert m["min_clearance"] == pytest.approx(2.75, abs=1e-12)
    # after 10 s: rows 100-119 at 1.0 m (20), rows 120-200 at 0.2 m (81)
    assert m["slot_error"]["rms"] == pytest.approx(math.sqrt((20 + 81 * 0.04) / 101), abs=1e-12)
    assert m["slot_error"]["max"] == pytest.approx(1.0, abs=1e-12)
    # nearest: 2 m in x and 0.2 m in y
    assert m["min_inter_agent_distance"] == pytest.approx(math.sqrt(4.04), abs=1e-12)
    assert m["success"] is True


def test_never_reforming_has_no_reform_time() -> None:
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    follower = _line(T20, (-2, -1, 5), (1, 0, 0))  # 1 m off its slot throughout
    rec = _recording(
        np.stack([leader, follower], axis=1),
        obstacles=[((5, 4, 5), 1.0)],
        offsets=[[0, 0, 0], [-2, 0, 0]],
    )
    m = compute_metrics(rec)
    assert m["last_obstacle_time"] == pytest.approx(10.7, abs=1e-12)
    assert m["time_to_reform"] is None


def test_collision_with_an_obstacle_by_distance_and_by_scripted_contact() -> None:
    # one drone along y = 0; a sphere of radius 0.5 at (0, 0.5, 5): least clearance
    # 0.5 - 0.5 - 0.25 = -0.25 m; overlapping while x^2 + 0.25 < 0.75^2, |x| < 0.56: one event.
    # Contacts scripted on rows 95-105 and 150-152: two events.
    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    contact = np.zeros((201, 1), bool)
    contact[95:106, 0] = contact[150:153, 0] = True
    m = compute_metrics(_recording(pos, obstacles=[((0, 0.5, 5), 0.5)], contact_obstacle=contact))
    assert m["min_clearance"] == pytest.approx(-0.25, abs=1e-12)
    col = m["collisions"]
    assert col["drone_obstacle_by_distance"] == 1
    assert col["drone_obstacle_by_contact"] == 2
    assert col["total"] == 2  # the larger of the two ways of counting
    assert m["success"] is False and m["failure_reasons"] == ["collision"]


def test_two_drones_passing_too_close_and_touching() -> None:
    # A along x at z = 5, B along y at z = 5.4, both through (0, 0) at t = 10 s: distance
    # sqrt(2 (t - 10)^2 + 0.16), least 0.4 m; under 2 r = 0.5 m while 2 (t - 10)^2 < 0.09,
    # |t - 10| < 0.21: rows 98-102, one event. MuJoCo marks a drone-drone contact on both
    # drones (rows 100-101): one contact, not two.
    a = _line(T20, (-10, 0, 5), (1, 0, 0))
    b = _line(T20, (0, -10, 5.4), (0, 1, 0))
    contact = np.zeros((201, 2), bool)
    contact[100:102] = True
    rec = _recording(np.stack([a, b], axis=1), contact_drone=contact)
    m = compute_metrics(rec)
    assert m["min_inter_agent_distance"] == pytest.approx(0.4, abs=1e-12)
    col = m["collisions"]
    assert col["drone_drone_by_distance"] == 1
    assert col["drone_drone_by_contact"] == 1
    assert col["total"] == 1
    assert m["failure_reasons"] == ["collision", "drones too close"]


# -------------------------------------------------------------------- stuck
def _stopping(stop_rows: int) -> Recording:
    # a leader flying +x at 1 m/s towards a target at (30, 0, 5), stopped at x = 5 from
    # row 50 for ``stop_rows`` rows (at rest: velocity 0), then flying on
    t = np.arange(301) / 10.0
    x = np.empty(301)
    resume = 50 + stop_rows
    x[:50] = t[:50]
    x[50:resume] = 5.0
    x[resume:] = 5.0 + (t[resume:] - t[resume - 1])
    pos = np.stack([x, np.zeros(301), np.full(301, 5.0)], axis=-1)[:, None]
    vel = np.zeros_like(pos)
    vel[:50, 0, 0] = vel[resume:, 0, 0] = 1.0
    return _recording(pos, vel=vel, target=(30, 0, 5))


def test_a_drone_at_rest_for_three_seconds_far_from_its_goal_is_stuck() -> None:
    # rows 50-80 at rest: 31 samples spanning 3.0 s, 25 m from the target (> 2 m)
    m = compute_metrics(_stopping(31))
    assert m["stuck"] is True and m["stuck_drones"] == ["d0"]
    assert "stuck" in m["failure_reasons"]
    # rows 50-79: 2.9 s, not yet
    m = compute_metrics(_stopping(30))
    assert m["stuck"] is False and m["stuck_drones"] == []
    # flying on from t = 7.9 s, it ends at x = 5 + (30.0 - 7.9) = 27.1 m: 2.9 m short
    assert m["leader_to_target_final"] == pytest.approx(2.9, abs=1e-9)
    assert m["failure_reasons"] == ["leader not at target"]


def test_a_drone_hovering_at_its_goal_is_not_stuck() -> None:
    # flies to the target at (10, 0, 5) in 10 s, then hovers there for 10 s
    x = np.minimum(T20, 10.0)
    pos = np.stack([x, np.zeros(201), np.full(201, 5.0)], axis=-1)[:, None]
    vel = np.zeros_like(pos)
    vel[:100, 0, 0] = 1.0
    m = compute_metrics(_recording(pos, vel=vel, target=(10, 0, 5)))
    assert m["stuck"] is False
    assert m["leader_to_target_final"] == pytest.approx(0.0, abs=1e-12)
    assert m["success"] is True


# ------------------------------------------------------------------ verdict
def _arrival(target_x: float, d2_end_y: float) -> Recording:
    # leader (0, 0, 5) -> (10, 0, 5) in 10 s, then hovers; followers exactly in their slots
    # (-3, 0, 0) and (0, -3, 0); expected ends (10, 0, 5), (7, 0, 5), (10, d2_end_y, 5)
    x = np.minimum(T20, 10.0)
    leader = np.stack([x, np.zeros(201), np.full(201, 5.0)], axis=-1)
    pos = np.stack([leader, leader + [-3, 0, 0], leader + [0, -3, 0]], axis=1)
    vel = np.zeros_like(pos)
    vel[:100, :, 0] = 1.0
    return _recording(
        pos,
        vel=vel,
        target=(target_x, 0, 5),
        expected=[[10, 0, 5], [7, 0, 5], [10, d2_end_y, 5]],
    )


def test_verdict_success_when_every_goal_is_met() -> None:
    m = compute_metrics(_arrival(10.3, -3.4))
    assert m["leader_to_target_final"] == pytest.approx(0.3, abs=1e-12)
    assert m["final_position_error"] == pytest.approx({"d0": 0.0, "d1": 0.0, "d2": 0.4})
    assert m["final_position_error_max"] == pytest.approx(0.4, abs=1e-12)
    assert m["min_inter_agent_distance"] == pytest.approx(3.0, abs=1e-12)
    assert m["slot_error"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert m["stuck"] is False
    assert m["success"] is True and m["failure_reasons"] == []


def test_verdict_names_each_missed_goal() -> None:
    # the leader ends 1.5 m from the target, drone 2 1.2 m from its expected end (> 1 m)
    m = compute_metrics(_arrival(11.5, -4.2))
    assert m["leader_to_target_final"] == pytest.approx(1.5, abs=1e-12)
    assert m["final_position_error_max"] == pytest.approx(1.2, abs=1e-12)
    assert m["success"] is False
    assert m["failure_reasons"] == ["leader not at target", "follower not at expected position"]


def _left_behind(**meta: object):
    """The leader flies 10 m along x at 1 m/s and hovers at the target (10, 0, 5) from
    10 s to 20 s; follower 1 keeps its slot 3 m behind; follower 2 (slot 3 m to the
    leader's right) moves to 1.1 m beside that slot (y = -1.9) and stays there, still."""
    leader = np.column_stack([np.minimum(T20, 10.0), np.zeros_like(T20), np.full_like(T20, 5.0)])
    f1 = leader + [-3.0, 0.0, 0.0]
    f2 = leader + [0.0, -3.0, 0.0]
    f2[:, 1] = np.where(T20 >= 15.0, -1.9, -3.0)
    vel = np.zeros((T20.size, 3, 3))
    vel[:100, :2, 0] = 1.0
    vel[:100, 2, 0] = 1.0
    return _recording(np.stack([leader, f1, f2], axis=1), vel=vel, target=(10, 0, 5),
                      offsets=[[0, 0, 0], [-3, 0, 0], [0, -3, 0]], **meta)  # fmt: skip


def test_a_follower_off_its_slot_at_the_end_fails_where_the_planner_flies_slots() -> None:
    # no expected end positions in the mission: the followers' slots at the end are
    # (7, 0, 5) and (10, -3, 5); follower 2 ends 1.1 m from its own (> 1 m)
    m = compute_metrics(_left_behind(followers_to_slots=True))
    assert m["final_position_error"] == pytest.approx({"d0": 0.0, "d1": 0.0, "d2": 1.1})
    assert m["final_position_error_max"] == pytest.approx(1.1, abs=1e-12)
    assert m["failure_reasons"] == ["follower not at expected position"]
    # time to goal goes by the same ends: follower 1 is within 1 m of (7, 0, 5) from
    # t = 9 s (x = 6 m) on; follower 2 leaves the 1 m about (10, -3, 5) at 15 s for good
    goals = m["time_to_goal"]["per_drone"]
    assert goals["d1"] == pytest.approx(9.0, abs=1e-9) and goals["d2"] == math.inf  # never
    # a flock (the planner flies no slots) and a file without the key: not judged there
    for rec in (_left_behind(followers_to_slots=False), _left_behind()):
        m = compute_metrics(rec)
        assert m["final_position_error"] is None and m["success"] is True


def _swapped(**meta: object):
    """The leader of ``_left_behind`` (10 m along x, at the target (10, 0, 5) from 10 s);
    followers 1 (slot 3 m behind) and 2 (slot 3 m to the right) on their slots until
    10 s, then each flies to the other's, there at 12 s: across at a constant speed,
    ``s = (t - 10) / 2``, follower 1 rising and 2 sinking ``1.5 sin(pi s)`` m to pass."""
    leader = np.column_stack([np.minimum(T20, 10.0), np.zeros_like(T20), np.full_like(T20, 5.0)])
    s = np.clip((T20 - 10.0) / 2.0, 0.0, 1.0)[:, None]
    own1, own2 = leader + [-3.0, 0.0, 0.0], leader + [0.0, -3.0, 0.0]
    bump = np.hstack([np.zeros((T20.size, 2)), 1.5 * np.sin(np.pi * s)])
    f1, f2 = own1 + s * (own2 - own1) + bump, own2 + s * (own1 - own2) - bump
    return _recording(np.stack([leader, f1, f2], axis=1), target=(10, 0, 5),
                      offsets=[[0, 0, 0], [-3, 0, 0], [0, -3, 0]], followers_to_slots=True,
                      **meta)  # fmt: skip


def test_followers_that_took_each_others_slots_are_judged_at_the_slots_they_took() -> None:
    # the run says from 11 s on follower 1 flies to follower 2's slot and 2 to 1's
    m = compute_metrics(_swapped(slot_assignments=[[11.0, [0, 2, 1]]]))
    assert m["success"] is True, m["failure_reasons"]
    assert m["final_position_error"] == pytest.approx({"d0": 0.0, "d1": 0.0, "d2": 0.0}, abs=1e-12)
    # each comes within 1 m of the slot it took where ((1 - s) 3 sqrt 2)^2 +
    # (1.5 sin(pi s))^2 = 1: s = 0.8386, t = 11.677 s, so from the row at 11.7 s
    goals = m["time_to_goal"]["per_drone"]
    assert goals["d1"] == pytest.approx(11.7, abs=1e-9)
    assert goals["d2"] == pytest.approx(11.7, abs=1e-9)
    # the slot error goes by the slot in force: before 11 s their own, from 11 s on the
    # one taken. At 10.5 s (s = 1/4) each is 3 sqrt 2 / 4 across and 1.5 sin(pi / 4) up
    # or down from its own, 1.5 m; at 11.5 s (s = 3/4) the same from the one it took
    from mjswarm.io.metrics import _Run

    rec = _swapped(slot_assignments=[[11.0, [0, 2, 1]]])
    err = _Run.of(rec.arrays, rec.meta).slot_err
    np.testing.assert_allclose(err[:101, 1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(err[120:, 1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(err[105, 1:], 1.5, atol=1e-12)
    np.testing.assert_allclose(err[115, 1:], 1.5, atol=1e-12)
    # the same run without the run's word: each follower 3 sqrt 2 m from its own slot
    # (and, still there for the last 8 s, stuck)
    m = compute_metrics(_swapped())
    assert m["success"] is False
    assert m["failure_reasons"] == ["follower not at expected position", "stuck"]
    assert m["final_position_error_max"] == pytest.approx(3 * np.sqrt(2), abs=1e-12)
    # a later change back (an election gives every drone its own slot again) holds from
    # its time on: on their own slots' word from 11.5 s, the swapped ends fail
    m = compute_metrics(_swapped(slot_assignments=[[11.0, [0, 2, 1]], [11.5, [0, 1, 2]]]))
    assert m["final_position_error_max"] == pytest.approx(3 * np.sqrt(2), abs=1e-12)


# -------------------------------------------------------------------- paths
def test_drones_on_a_circle_path_length_ratio_and_spacing() -> None:
    # four drones a quarter turn apart on a circle of radius 3 m, turning half a turn in
    # K = 100 steps. Neighbours are 3 sqrt(2) m apart throughout. Each path is K chords of
    # 2 R sin(pi / (2 K)), the straight line between its ends 2 R: ratio K sin(pi / (2 K)).
    k_steps, radius = 100, 3.0
    theta = np.pi * np.arange(k_steps + 1) / k_steps
    phase = np.pi / 2 * np.arange(4)
    ang = theta[:, None] + phase[None, :]
    pos = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.full(ang.shape, 5.0)], -1)
    m = compute_metrics(_recording(pos))
    ratio = k_steps * math.sin(math.pi / (2 * k_steps))
    assert m["path_length_ratio"]["mean"] == pytest.approx(ratio, abs=1e-12)
    assert m["path_length_ratio"]["max"] == pytest.approx(ratio, abs=1e-12)
    assert m["min_inter_agent_distance"] == pytest.approx(3 * math.sqrt(2), abs=1e-12)


# -------------------------------------------------------------------- forms
def test_the_recording_and_the_arrays_meta_forms_agree() -> None:
    rec = _arrival(10.3, -3.4)
    assert compute_metrics(rec) == compute_metrics(rec.arrays, rec.meta)
    with pytest.raises(TypeError, match="meta is missing"):
        compute_metrics(rec.arrays)
    with pytest.raises(TypeError, match="takes its meta from the recording"):
        compute_metrics(rec, rec.meta)


# ------------------------------------------------- exact clearance, recorded
def _past_a_trunk(reach: float) -> np.ndarray:
    """``(201, 1)`` clearance of a drone along x (1 m/s, y = 0) past a trunk at (0, 1).

    As the recorder writes it: ``sqrt(x^2 + 1) - 0.75`` (trunk radius 0.5 m plus the
    drone's 0.25 m), ``inf`` where that is beyond the query range ``reach``.
    """
    x = T20 - 10.0
    clear = np.sqrt(x**2 + 1.0) - 0.75
    return np.where(clear < reach, clear, np.inf)[:, None]


def test_the_recorded_exact_clearance_is_used_not_the_bounding_sphere() -> None:
    # the trunk is 30 m tall: its bounding sphere (radius 15 m, centre at mid-height 15 m)
    # would put the drone 10.05 - 15 - 0.25 = -5.2 m "inside" it. The recorded exact
    # clearance is least at x = 0: 1 - 0.75 = 0.25 m.
    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    rec = _recording(
        pos,
        obstacles=[((0, 1, 15), 15.0)],
        columns={"clearance": _past_a_trunk(8.3)},
        clearance_range=8.3,
    )
    m = compute_metrics(rec)
    assert m["clearance"] == {"source": "recorded", "range": 8.3}
    assert m["min_clearance"] == pytest.approx(0.25, abs=1e-12)
    assert m["collisions"]["drone_obstacle_by_distance"] == 0 and m["collisions"]["total"] == 0
    # near (under 5 m) while sqrt(x^2 + 1) < 5.75: |x| < 5.662, last at x = 5.6, t = 15.6 s
    assert m["last_obstacle_time"] == pytest.approx(15.6, abs=1e-12)
    # the floor column is inf throughout (never within range): never touched
    assert m["min_floor_clearance"] == math.inf
    assert m["success"] is True and m["failure_reasons"] == []


def test_an_encounter_is_judged_within_the_range_the_clearance_was_measured() -> None:
    # measured only to 3 m (the query range without a field): near is under 3 m there,
    # sqrt(x^2 + 1) < 3.75: |x| < 3.614, last at x = 3.6, t = 13.6 s
    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    rec = _recording(
        pos,
        obstacles=[((0, 1, 15), 15.0)],
        columns={"clearance": _past_a_trunk(3.0)},
        clearance_range=3.0,
    )
    m = compute_metrics(rec)
    assert m["last_obstacle_time"] == pytest.approx(13.6, abs=1e-12)
    assert m["min_clearance"] == pytest.approx(0.25, abs=1e-12)


def test_nothing_within_range_is_an_infinite_clearance_written_as_null(tmp_path) -> None:
    import json

    from mjswarm.io.metrics import write_metrics

    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    rec = _recording(pos, obstacles=[((0, 40, 5), 1.0)], columns={}, clearance_range=8.3)
    m = compute_metrics(rec)
    # the sphere 40 m off the path never came within the 8.3 m measured: inf, not a number
    assert m["min_clearance"] == math.inf and m["last_obstacle_time"] is None
    path = tmp_path / "m.json"
    write_metrics(m, path)
    text = path.read_text()
    assert "Infinity" not in text and "NaN" not in text

    def refuse(name: str) -> None:
        raise AssertionError(f"non-JSON constant {name}")

    data = json.loads(text, parse_constant=refuse)
    assert data["min_clearance"] is None and data["min_floor_clearance"] is None
    assert data["clearance"] == {"source": "recorded", "range": 8.3}
    assert data["success"] is True


def test_collisions_by_exact_distance_and_by_contact_and_the_crash_they_caused() -> None:
    # recorded clearance 1 m except two dips: rows 50-54 at -0.1 m and rows 120-121 at
    # -0.02 m (two events by distance); contacts scripted on rows 50-53 only (one event by
    # contact): total max(2, 1) = 2
    pos = _line(T20, (-10, 0, 5), (1, 0, 0))[:, None]
    clear = np.full((201, 1), 1.0)
    clear[50:55], clear[120:122] = -0.1, -0.02
    contact = np.zeros((201, 1), bool)
    contact[50:54] = True
    crashed = np.zeros((201, 1), bool)
    crashed[50:] = True
    kwargs = {
        "obstacles": [((0, 1.5, 5), 0.5)],
        "contact_obstacle": contact,
        "clearance_range": 8.3,
    }
    m = compute_metrics(_recording(pos, columns={"clearance": clear}, **kwargs))
    col = m["collisions"]
    assert col["drone_obstacle_by_distance"] == 2 and col["drone_obstacle_by_contact"] == 1
    assert col["total"] == 2
    assert m["min_clearance"] == pytest.approx(-0.1, abs=1e-12)
    assert m["crashes"] == [] and m["failure_reasons"] == ["collision"]
    # the crash monitor marked it at t = 4.996 s: a crash, a failure reason of its own
    rec = _recording(
        pos,
        columns={"clearance": clear, "crashed": crashed},
        crash_time=[4.996],
        crash_reason=["obstacle"],
        **kwargs,
    )
    m = compute_metrics(rec)
    assert m["crashes"] == [{"drone": "d0", "time": 4.996, "reason": "obstacle"}]
    assert m["success"] is False and m["failure_reasons"] == ["collision", "crash"]


def test_a_drone_sinking_to_the_floor_is_a_floor_collision_and_a_crash() -> None:
    # one drone sinking at 0.5 m/s from z = 5 m, resting on the floor (z = 0.03 m, its
    # 0.04 m half-height pressed 1 cm in) from t = 10 s. Floor clearance z - 0.04: below
    # zero from row 100 on (at t = 9.9 s z = 0.05 m): one event; the floor contact
    # scripted on rows 100-200: one event. No obstacles.
    z = np.maximum(5.0 - 0.5 * T20, 0.03)
    pos = np.stack([np.zeros(201), np.zeros(201), z], axis=-1)[:, None]
    touch = np.zeros((201, 1), bool)
    touch[100:] = True
    rec = _recording(
        pos,
        columns={"floor_clearance": z[:, None] - 0.04, "contact_floor": touch, "crashed": touch},
        crash_time=[10.0],
        crash_reason=["floor"],
        clearance_range=3.0,
    )
    m = compute_metrics(rec)
    assert m["min_clearance"] is None  # no obstacles
    assert m["min_floor_clearance"] == pytest.approx(-0.01, abs=1e-12)
    col = m["collisions"]
    assert col["drone_floor_by_distance"] == 1 and col["drone_floor_by_contact"] == 1
    assert col["total"] == 1
    assert m["crashes"] == [{"drone": "d0", "time": 10.0, "reason": "floor"}]
    assert m["failure_reasons"] == ["collision", "crash"]


def test_a_spin_out_without_any_touch_fails_the_verdict() -> None:
    # two drones hovering in their slots; the follower spun out at t = 3.25 s (no contact)
    pos = np.stack([_line(T20, (0, 0, 5), (0, 0, 0)), _line(T20, (-3, 0, 5), (0, 0, 0))], axis=1)
    crashed = np.zeros((201, 2), bool)
    crashed[33:, 1] = True  # first marked at the row of t = 3.3 s
    rec = _recording(
        pos,
        columns={"crashed": crashed},
        crash_time=[None, 3.25],
        crash_reason=["", "spin"],
    )
    m = compute_metrics(rec)
    assert m["collisions"]["total"] == 0
    assert m["crashes"] == [{"drone": "d1", "time": 3.25, "reason": "spin"}]
    assert m["success"] is False and m["failure_reasons"] == ["crash"]
    # a file whose meta does not name the crash: from the first marked row, no reason
    rec = _recording(pos, columns={"crashed": crashed})
    assert compute_metrics(rec)["crashes"] == [{"drone": "d1", "time": 3.3, "reason": ""}]


def test_a_dropped_drone_on_the_floor_far_from_its_goal_is_crashed_and_stuck() -> None:
    # flies +x at 1 m/s towards a target at (30, 0, 5), crashes at t = 5 s and lies on the
    # floor at (5, 0, 0.04) from row 50 on, at rest, 25 m from the target: stuck from then
    pos = _line(T20, (0, 0, 5), (1, 0, 0))[:, None]
    pos[50:, 0] = [5.0, 0.0, 0.04]
    vel = np.zeros_like(pos)
    vel[:50, 0, 0] = 1.0
    down = np.zeros((201, 1), bool)
    down[50:] = True
    rec = _recording(
        pos,
        vel=vel,
        target=(30, 0, 5),
        columns={"crashed": down},
        crash_time=[5.0],
        crash_reason=["tilt"],
    )
    m = compute_metrics(rec)
    assert m["stuck"] is True and m["stuck_drones"] == ["d0"]
    assert m["failure_reasons"] == ["crash", "leader not at target", "stuck"]


def test_time_to_reform_from_the_recorded_clearance() -> None:
    # leader along x, follower's slot (-2, 0, 0): 1 m off it until row 119, 0.2 m from row
    # 120 (t = 12.0 s) on. Recorded clearance 2 m (an encounter) on rows 50-107, 9 m (not
    # near) elsewhere: last encounter t = 10.7 s, re-formed 1.3 s after it.
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    follower = _line(T20, (-2, 0, 5), (1, 0, 0))
    follower[:120, 1], follower[120:, 1] = -1.0, 0.2
    clear = np.full((201, 2), 9.0)
    clear[50:108, 1] = 2.0
    rec = _recording(
        np.stack([leader, follower], axis=1),
        obstacles=[((50, 50, 5), 1.0)],
        offsets=[[0, 0, 0], [-2, 0, 0]],
        columns={"clearance": clear},
        clearance_range=10.0,
    )
    m = compute_metrics(rec)
    assert m["last_obstacle_time"] == pytest.approx(10.7, abs=1e-12)
    assert m["time_to_reform"] == pytest.approx(1.3, abs=1e-12)
    assert m["min_clearance"] == pytest.approx(2.0, abs=1e-12)


# ---------------------------------------------------------- formation bound
def _follower_off_by(error_after_settle: np.ndarray, path: str | None) -> Recording:
    # leader along x at 1 m/s; follower's slot (-2, 0, 0); it flies 2 m beside its slot
    # for t < 10 s (not counted) and ``error_after_settle`` beside it on rows 100-200
    leader = _line(T20, (0, 0, 5), (1, 0, 0))
    follower = _line(T20, (-2, 0, 5), (1, 0, 0))
    follower[:100, 1] = 2.0
    follower[100:, 1] = error_after_settle
    extra = {} if path is None else {"leader_path": path}
    return _recording(
        np.stack([leader, follower], axis=1), offsets=[[0, 0, 0], [-2, 0, 0]], **extra
    )


@pytest.mark.parametrize("path", ["s_path", "spiral"])
def test_a_path_mission_fails_when_its_formation_bound_is_exceeded(path: str) -> None:
    # 0.6 m throughout: RMS 0.6 > 0.5 m
    m = compute_metrics(_follower_off_by(np.full(101, 0.6), path))
    assert m["formation_bound"] == {"applies": True, "rms": 0.5, "max": 1.0, "ok": False}
    assert m["failure_reasons"] == ["formation bound exceeded"]
    # 0.3 m with one row at 1.2 m: RMS sqrt((100 * 0.09 + 1.44) / 101) = 0.32 m, max 1.2 > 1
    spike = np.full(101, 0.3)
    spike[50] = 1.2
    m = compute_metrics(_follower_off_by(spike, path))
    assert m["slot_error"]["rms"] == pytest.approx(math.sqrt(10.44 / 101), abs=1e-12)
    assert m["formation_bound"]["ok"] is False and m["success"] is False
    # 0.45 m throughout (the 2 m before the settle time do not count): within the bound
    m = compute_metrics(_follower_off_by(np.full(101, 0.45), path))
    assert m["formation_bound"]["ok"] is True
    assert m["success"] is True and m["failure_reasons"] == []


@pytest.mark.parametrize("path", ["target", None])
def test_the_formation_bound_applies_to_path_missions_only(path: str | None) -> None:
    # the same 0.6 m error on a target mission, or a file that does not say its path (and
    # carries no scene to read it from): no bound
    m = compute_metrics(_follower_off_by(np.full(101, 0.6), path))
    assert m["formation_bound"]["applies"] is False and m["formation_bound"]["ok"] is None
    assert m["success"] is True


# -------------------------------------------- files without the clearance column
@pytest.fixture(scope="module")
def wall_scene():
    import mjswarm

    # one drone by a wall 1 m thick, 10 m wide and 10 m tall: box of half sizes
    # (0.5, 5, 5) centred at (0, 0, 5); its bounding sphere has radius sqrt(50.25) = 7.09 m
    mission = mjswarm.mission_from_dict(
        {
            "name": "wall",
            "timing": {"duration": 2.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
            "drones": {"start": [[2, -8, 5]]},
            "formation": {"offsets": [[0, 0, 0]]},
            "leader": {"path": "hover"},
            "obstacles": [{"shape": "box", "half_size": [0.5, 5, 5], "pos": [0, 0, 5]}],
        }
    )
    return mjswarm.build_scene(mission)


def _along_the_wall(scene) -> Recording:
    # level, along y from -8 to 8 m at x = 2 m, z = 5 m (0.8 m/s): a file of mjswarm 0.2.0
    pos = _line(T20, (2, -8, 5), (0, 0.8, 0))[:, None]
    rec = _recording(pos, obstacles=[((0, 0, 5), math.sqrt(50.25))])
    rec.arrays["scene_xml"] = np.array(scene.xml)
    rec.arrays["drone_radius"] = np.array(0.35)
    return rec


def test_a_file_without_clearance_is_measured_exactly_from_its_scene(wall_scene) -> None:
    from mjswarm.io.metrics import evaluate_clearance, sphere_clearance

    rec = _along_the_wall(wall_scene)
    # the drone's collision disc (radius 0.35 m) beside the face x = 0.5 m while |y| <= 5:
    # 2 - 0.5 - 0.35 = 1.15 m; beyond, the wall's vertical edge at (0.5, +-5):
    # sqrt(1.5^2 + (|y| - 5)^2) - 0.35
    y = -8.0 + 0.8 * T20
    known = np.sqrt(1.5**2 + np.maximum(np.abs(y) - 5.0, 0.0) ** 2) - 0.35
    exact = evaluate_clearance(rec)
    assert exact.source == "exact" and exact.range == math.inf
    np.testing.assert_allclose(exact.obstacle[:, 0], known, atol=1e-6)
    # the floor (z = 0) under the disc's lower face (0.04 m below its centre): 4.96 m
    np.testing.assert_allclose(exact.floor[:, 0], 4.96, atol=1e-6)
    # the metrics use it: the bounding sphere would have said 2 - 7.09 - 0.35 = -5.44 m
    assert sphere_clearance(rec.arrays).min() == pytest.approx(2 - math.sqrt(50.25) - 0.35)
    m = compute_metrics(rec)
    assert m["clearance"] == {"source": "exact", "range": math.inf}
    assert m["min_clearance"] == pytest.approx(1.15, abs=1e-6)
    assert m["min_floor_clearance"] == pytest.approx(4.96, abs=1e-6)
    assert m["collisions"]["total"] == 0 and m["success"] is True
    # measured to 1.5 m only: the samples farther than that (|y| > 5.87 m) read inf
    near = evaluate_clearance(rec, max_distance=1.5)
    np.testing.assert_array_equal(np.isinf(near.obstacle[:, 0]), known >= 1.5)
