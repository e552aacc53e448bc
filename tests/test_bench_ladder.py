"""The benchmark's forest density ladder, the 1.5 m wall with a hexagon, the drone failing
mid-flight, and each world's difficulty in the rows (short flights only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mjswarm
from mjswarm.experiments.bench import (
    BENCH_FAMILIES,
    FAIL_TIME,
    bench,
    bench_mission,
    world_difficulty,
)
from mjswarm.experiments.worlds import BAND_X, BAND_Y, world_mission
from mjswarm.io.metrics import survivors_verdict
from mjswarm.scene.mission import mission_from_dict
from mjswarm.world.difficulty import mission_difficulty

BAND_AREA = (BAND_X[1] - BAND_X[0]) * (BAND_Y[1] - BAND_Y[0])

LADDER = [  # family, trunks per m^2, drones, shape, speed [m/s]
    ("forest012", 0.12, 7, "hexagon", 1.5),
    ("forest015", 0.15, 10, "square", 2.0),
    ("forest020", 0.20, 7, "hexagon", 1.5),
    ("forest020_10", 0.20, 10, "square", 2.0),
]


@pytest.mark.parametrize(("family", "density", "drones", "shape", "speed"), LADDER)
def test_the_forest_ladder(family: str, density: float, drones: int, shape: str,
                           speed: float) -> None:  # fmt: skip
    m = bench_mission(family, 0)
    trunks = [o for o in m["obstacles"] if o.get("shape") == "cylinder"]
    assert len(trunks) == pytest.approx(density * BAND_AREA, abs=0.5)
    assert len(m["drones"]["start"]) == drones and m["formation"]["shape"]["name"] == shape
    assert m["leader"]["speed"] == speed
    assert BENCH_FAMILIES[family].options["closed"] is True
    # closed: the last two obstacles are the side walls on the band's sides
    walls = m["obstacles"][-2:]
    assert [w["shape"] for w in walls] == ["box", "box"]
    assert [w["pos"][0] for w in walls] == [-15.25, 15.25]


@pytest.mark.parametrize("seed", range(2))
def test_a_forest_s_bottleneck_is_at_least_its_spacing(seed: int) -> None:
    # every two trunk surfaces keep min_gap (1.2 m) apart, and a chain of trunks from one
    # side wall to the other has a link between two trunks: no chain is all tighter
    d = world_difficulty("forest020", seed)
    assert d["bottleneck"] >= 1.2 - 1e-9
    assert d["passable"] is (d["bottleneck"] >= d["need"])
    assert d["tortuosity"] >= 1.0


def test_the_hexagon_flies_the_wall_of_wall15() -> None:
    for seed in range(3):
        hexagon, square = bench_mission("wall15_hex", seed), bench_mission("wall15", seed)
        assert hexagon["obstacles"] == square["obstacles"]
        assert len(hexagon["drones"]["start"]) == 7
        assert hexagon["formation"]["shape"]["name"] == "hexagon"
    # the wall's one gap is the bottleneck, exactly; the drone needs 2 (0.35 + 0.3) m
    d = world_difficulty("wall15_hex", 0)
    assert d["bottleneck"] == pytest.approx(1.5, abs=1e-12)
    assert d["need"] == pytest.approx(1.3, abs=1e-12) and d["passable"] is True


def test_worlds_that_are_not_measured() -> None:
    for family in ("swap8", "moving20"):  # no tunnel; obstacles that move
        assert set(world_difficulty(family, 0).values()) == {None}


@pytest.mark.parametrize(("gap", "passes"), [(1.0, False), (1.5, True)])
def test_the_score_and_the_guided_planner_agree_on_a_closed_wall(gap: float,
                                                                 passes: bool) -> None:  # fmt: skip
    from mjswarm.errors import NoPassageError

    mapping = world_mission("wall", 0, gap=gap, closed=True, duration=30.0)
    mapping["planner"] = {"type": "guided"}
    mission = mission_from_dict(mapping)
    d = mission_difficulty(mission, BAND_X)
    assert d.bottleneck == pytest.approx(gap, abs=1e-12) and d.passable is passes
    assert math.isinf(d.tortuosity) is not passes
    scene = mjswarm.build_scene(mission)
    if passes:
        mjswarm.Simulation(scene)  # plans its first way: none is proved missing
    else:
        with pytest.raises(NoPassageError, match="no way from"):
            mjswarm.Simulation(scene)


def _metrics(**over: object) -> dict:
    """Metrics of a run of drone0 (leader) .. drone3, every check passed."""
    base = {
        "collided": {}, "crashes": [], "min_inter_agent_distance": 2.0, "drone_radius": 0.35,
        "leader_to_target_final": 0.1, "final_position_error": None, "stuck_drones": [],
    }  # fmt: skip
    return {**base, **over}


def test_survivors_verdict_by_hand() -> None:
    fell = {"drone1": 10.0}
    crash = [{"drone": "drone1", "time": 10.9, "reason": "floor"}]
    # the failed drone's fall after its failure: expected
    m = _metrics(collided={"drone1": 10.9}, crashes=crash, stuck_drones=["drone1"])
    assert survivors_verdict(m, fell, leader="drone0") == []
    # a collision before it failed, a survivor's crash or collision, a survivor stuck
    assert survivors_verdict(_metrics(collided={"drone1": 9.0}), fell,
                             leader="drone0") == ["collision"]  # fmt: skip
    early = [{"drone": "drone1", "time": 9.5, "reason": "obstacle"}]
    assert survivors_verdict(_metrics(crashes=early), fell, leader="drone0") == ["crash"]
    assert survivors_verdict(_metrics(collided={"drone2": 30.0}), fell,
                             leader="drone0") == ["collision"]  # fmt: skip
    assert survivors_verdict(_metrics(stuck_drones=["drone3"]), fell,
                             leader="drone0") == ["stuck"]  # fmt: skip
    errors = {"drone0": 0.1, "drone1": 40.0, "drone2": 0.2, "drone3": 1.5}
    assert survivors_verdict(_metrics(final_position_error=errors), fell,
                             leader="drone0") == ["follower not at expected position"]  # fmt: skip
    # the leader failed: its target is no one's, only the others' safety is judged
    lost = {"drone0": 10.0}
    far = _metrics(leader_to_target_final=50.0, stuck_drones=["drone3"])
    assert survivors_verdict(far, lost, leader="drone0") == []
    assert survivors_verdict({**far, "collided": {"drone2": 20.0}}, lost,
                             leader="drone0") == ["collision"]  # fmt: skip


def test_the_failing_drone_fails_at_its_time() -> None:
    # spheres20_fail: follower 1 fails at 10 s and falls; flown 12 s by the paper planner
    mapping = bench_mission("spheres20_fail", 0)
    assert mapping["network"]["events"] == [
        {"time": FAIL_TIME, "drone": 1, "kind": "fail", "falls": True}
    ]
    assert mapping["obstacles"] == bench_mission("spheres20", 0)["obstacles"]
    scene = mjswarm.build_scene(mission_from_dict(mapping))
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(12.0, [rec])
    r = rec.recording()
    a = r.arrays
    t, z = a["time"], a["pos"][:, 1, 2]
    before = t < FAIL_TIME
    assert np.all(np.abs(z[before & (t > 5.0)] - 4.0) < 0.3)  # flying level until then
    assert z[-1] < 0.5  # on the floor 2 s later (a fall of 4 m from rest takes 0.9 s)
    m = mjswarm.compute_metrics(r)
    [crash] = m["crashes"]
    assert crash["drone"] == "drone1" and crash["reason"] == "floor"
    assert FAIL_TIME < crash["time"] < FAIL_TIME + 1.5
    assert {"crash", "collision"} <= set(m["failure_reasons"])  # the plain verdict
    reasons = survivors_verdict(m, {"drone1": FAIL_TIME}, leader="drone0")
    assert "crash" not in reasons and "collision" not in reasons
    # at 12 s the leader is on its way, and follower 3 has been held behind a sphere since
    # 6 s (on this world with or without the failure), over 1 m from its slot: the
    # survivors' own failures
    assert m["stuck_drones"] == ["drone3"]
    assert m["final_position_error"]["drone3"] > 1.0
    assert reasons == ["leader not at target", "follower not at expected position", "stuck"]


def test_the_failure_families_in_a_bench_row(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = bench(["spheres20_leader_fail"], [0], ["paper:improved", "guided"],
                 rows_path=tmp_path / "rows.jsonl", duration=12.0)  # fmt: skip
    paper, guided = rows
    # the leader falls at 10 s; the followers fly on untouched: the family's success
    assert paper["ok"] and paper["success"] is True and paper["failure_reasons"] == ""
    assert paper["collisions"] >= 1  # the leader's own landing, counted and forgiven
    # the guided planner flies failures too: the same judgement
    assert guided["ok"] and guided["success"] is True and guided["failure_reasons"] == ""
    assert guided["collisions"] >= 1
    assert paper["bottleneck"] == guided["bottleneck"] and paper["bottleneck"] > 1.3
