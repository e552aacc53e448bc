"""The verdict of a run whose leader failed and a follower was elected, on hand-made arrays.

Four drones in the shape of tests/test_leader_loss.py (offsets (0, 0), (-2, 1.5), (-2,
-1.5), (-4, 0) m, at 3 m) fly +x at 1 m/s; the leader, drone 0, fails at 3 s and hovers
where it is, (3, 0, 3). The mission says ``leader_loss: elect``: drone 1 (the lowest-index
follower in the swarm) leads from the failure on; it flies on in a straight line from
(1, 1.5, 3) to the target (20, 6, 3), reached at 22 s, and the others keep the formation's
shape about it (their offsets less drone 1's: drone 2 at (0, -3), drone 3 at (-2, -1.5)
from it), passing the hovering drone 0 more than 0.9 m away. Samples 0.1 s apart to 25 s.
The recording carries its scene (the mission with its network), as a run's does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from test_metrics import _recording

import mjswarm
from mjswarm.io.metrics import Leadership, compute_metrics
from mjswarm.io.record import Recording

OFFSETS = np.array([[0, 0, 0], [-2, 1.5, 0], [-2, -1.5, 0], [-4, 0, 0]], dtype=float)
TARGET = (20.0, 6.0, 3.0)
FAIL = 3.0
T = np.arange(251) / 10.0  # 0 to 25 s


def _mission(policy: str = "elect", *, falls: bool = False) -> mjswarm.Mission:
    return mjswarm.mission_from_dict(
        {
            "name": "election",
            "timing": {"duration": 25.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-10, -10, 0], "upper": [40, 10, 20]},
            "drones": {"start": [[x, y, 3.0] for x, y, _ in OFFSETS]},
            "formation": {"offsets": OFFSETS.tolist()},
            "leader": {"path": "target", "speed": 1.0},
            "target": {"pos": list(TARGET)},
            "controller": {"type": "baseline"},
            "network": {
                "events": [{"time": FAIL, "drone": 0, "kind": "fail", "falls": falls}],
                "leader_loss": {"policy": policy, "timeout": 0.5},
            },
        }
    )


def _flight(*, elected: bool = True) -> np.ndarray:
    """``(T, 4, 3)``: the leader to 3 s, then hovering; the others in their slots about it
    to 3 s, then (``elected``) drone 1 leading to the target, 2 and 3 in their slots about
    drone 1."""
    x = np.minimum(T, 22.0)
    ref = np.stack([x, np.zeros_like(T), np.full_like(T, 3.0)], axis=1)
    pos = ref[:, None] + OFFSETS[None]
    after = T >= FAIL
    pos[after, 0] = [FAIL, 0.0, 3.0]  # the failed leader hovers
    if elected:
        start, goal = np.array([FAIL - 2.0, 1.5, 3.0]), np.array(TARGET)
        k = np.clip((T[after] - FAIL) / (goal[0] - start[0]), 0.0, 1.0)[:, None]
        pos[after, 1] = start + k * (goal - start)
        pos[after, 2] = pos[after, 1] + (OFFSETS[2] - OFFSETS[1])
        pos[after, 3] = pos[after, 1] + (OFFSETS[3] - OFFSETS[1])
    return pos


def _election(pos: np.ndarray, **kwargs: Any) -> Recording:
    scene = kwargs.pop("scene", mjswarm.build_scene(_mission()))
    rec = _recording(
        pos,
        target=TARGET,
        offsets=OFFSETS,
        expected=[[20, 6, 3], [18, 7.5, 3], [18, 4.5, 3], [16, 6, 3]],
        columns=kwargs.pop("columns", {}),
        **kwargs,
    )
    rec.arrays["scene_xml"] = np.array(scene.xml)
    return rec


def test_the_leadership_of_a_mission() -> None:
    lead = Leadership.of(_mission())
    assert lead.leader == 0 and lead.failures == ((FAIL, 0),) and lead.elections == ((FAIL, 1),)
    leaders, failed = lead.rows(np.array([0.0, 2.9, 3.0, 10.0]), 4)
    assert leaders.tolist() == [0, 0, 1, 1]
    assert failed.tolist() == [[False] * 4, [False] * 4, [True] + [False] * 3, [True] + [False] * 3]
    # without elect the failed leader stays the leader (its followers hold, land, reckon)
    assert Leadership.of(_mission("hold")).elections == ()


def test_an_election_is_judged_about_the_elected_leader() -> None:
    pos = _flight()
    m = compute_metrics(_election(pos))
    assert m["min_inter_agent_distance"] > 0.9
    assert m["leader_to_target_final"] == pytest.approx(0.0, abs=1e-12)
    # drone 2 ends at (20, 3), drone 3 at (18, 4.5): the expected ends moved by (2, -1.5)
    err = m["final_position_error"]
    assert err["d1"] == pytest.approx(0.0, abs=1e-12)
    assert err["d2"] == pytest.approx(0.0, abs=1e-12)
    assert err["d3"] == pytest.approx(0.0, abs=1e-12)
    # the failed leader, hovering at (3, 0, 3), is (19, 4.5) m from where it would have
    # ended, (22, 4.5, 3): listed, not judged
    assert err["d0"] == pytest.approx(float(np.hypot(19.0, 4.5)), abs=1e-9)
    assert m["final_position_error_max"] == pytest.approx(0.0, abs=1e-12)
    # after the settle time drone 1 leads: the followers judged are 2 and 3, in their slots
    assert [p["drone"] for p in m["slot_error"]["per_follower"]] == ["d2", "d3"]
    assert m["slot_error"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert m["time_to_goal"]["per_drone"]["d0"] is None  # a failed drone has no goal left
    assert m["stuck"] is False  # the failed leader hovers far from any goal: not stuck
    # the shape and graph measures are of the drones in the swarm: the three, in shape and
    # connected (2.5 and 3 m apart, links of 1.2 times the designed formation's 2.5 m)
    shape = m["formation_shape"]
    assert shape["procrustes"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert shape["hausdorff"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert m["swarm"]["union"] == {"max": 1, "final": 1}
    assert m["success"] is True and m["failure_reasons"] == []
    # judged as though drone 0 still led (no scene: no election known), the run fails
    rec = _election(pos)
    del rec.arrays["scene_xml"]
    old = compute_metrics(rec)
    assert old["leader_to_target_final"] == pytest.approx(float(np.hypot(17.0, 6.0)), abs=1e-9)
    assert old["failure_reasons"] == [
        "leader not at target",
        "follower not at expected position",
        "stuck",
    ]


def test_followers_off_their_slots_about_the_elected_leader_fail() -> None:
    # as above, but drone 3 stays in its slot about the failed leader, (-1, 0, 3): 19.58 m
    # from its end about drone 1, (18, 4.5, 3)
    pos = _flight()
    pos[T >= FAIL, 3] = [FAIL - 4.0, 0.0, 3.0]
    m = compute_metrics(_election(pos))
    off = float(np.hypot(19.0, 4.5))
    assert m["final_position_error"]["d3"] == pytest.approx(off, abs=1e-9)
    assert m["final_position_error_max"] == pytest.approx(off, abs=1e-9)
    worst = m["slot_error"]["per_follower"][1]
    assert worst["drone"] == "d3" and worst["max"] == pytest.approx(off, abs=1e-9)
    assert m["failure_reasons"] == ["follower not at expected position", "stuck"]


def test_an_elected_leader_that_crashes_fails_the_verdict() -> None:
    # drone 1 tips over at 12 s and lies where it fell, on the floor, the others with it
    pos = _flight()
    down = T >= 12.0
    pos[down, 1:] = pos[np.flatnonzero(down)[0], 1:] * [1, 1, 0] + [0, 0, 0.04]
    crashed = np.zeros((T.size, 4), bool)
    crashed[down, 1] = True
    m = compute_metrics(
        _election(
            pos,
            columns={"crashed": crashed},
            crash_time=[None, 12.0, None, None],
            crash_reason=["", "tilt", "", ""],
        )
    )
    assert m["crashes"] == [{"drone": "d1", "time": 12.0, "reason": "tilt"}]
    assert m["success"] is False
    assert m["failure_reasons"][:2] == ["crash", "leader not at target"]


def test_the_failed_leader_falling_is_still_a_crash() -> None:
    # as in the election above, the failed leader falls to the floor at 3.5 s instead
    pos = _flight()
    fallen = T >= 3.5
    pos[fallen, 0] = [FAIL, 0.0, 0.04]
    crashed = np.zeros((T.size, 4), bool)
    crashed[fallen, 0] = True
    m = compute_metrics(
        _election(
            pos,
            scene=mjswarm.build_scene(_mission(falls=True)),
            columns={"crashed": crashed},
            crash_time=[3.5, None, None, None],
            crash_reason=["floor", "", "", ""],
        )
    )
    assert m["crashes"] == [{"drone": "d0", "time": 3.5, "reason": "floor"}]
    assert m["leader_to_target_final"] == pytest.approx(0.0, abs=1e-12)
    assert m["final_position_error_max"] == pytest.approx(0.0, abs=1e-12)
    assert m["failure_reasons"] == ["crash"]


def test_the_benchmark_judges_the_elected_leader() -> None:
    # a benchmark run with failures is judged on the survivors (survivors_verdict), about
    # the drone that leads at the end: the one elected, not the failed mission leader
    from mjswarm.experiments.bench import final_leader
    from mjswarm.io.metrics import survivors_verdict

    assert final_leader(_mission(), 25.0) == "drone1"
    assert final_leader(_mission(), FAIL - 0.1) == "drone0"  # the failure not yet flown
    # failed, but the followers notice it only 0.5 s (the timeout) later: not yet elected
    assert final_leader(_mission(), FAIL + 0.49) == "drone0"
    assert final_leader(_mission(), FAIL + 0.5) == "drone1"
    assert final_leader(_mission("hold"), 25.0) == "drone0"  # no election: the failed one
    # the hand-made recordings name the drones d0-d3
    elected = "d" + final_leader(_mission(), 25.0).removeprefix("drone")
    failed = {"d0": FAIL}
    m = compute_metrics(_election(_flight()))
    assert survivors_verdict(m, failed, leader=elected) == []
    # drone 1 elected but hovering where it was when the leader failed, the others in
    # their slots about it: the target is never reached, which the verdict must say
    pos = _flight(elected=False)
    pos[T >= FAIL, 1:] = pos[np.flatnonzero(T >= FAIL)[0], 1:]
    stalled = compute_metrics(_election(pos))
    reasons = survivors_verdict(stalled, failed, leader=elected)
    assert reasons[0] == "leader not at target"
    # judged about the failed mission leader instead, the stalled run would pass
    assert survivors_verdict(stalled, failed, leader="d0") == []
