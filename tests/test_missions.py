"""The paper's four missions, flown in full in MuJoCo.

Each must succeed (no collision, leader within 1 m of its target, every follower within
1 m of the paper's expected end position, nobody stuck) with at least 0.3 m of clearance
beyond the collision radius; and each must collide when flown with ``--apf off``, or its
obstacles would prove nothing. The counterfactual runs stop well after their first contact
(:data:`APF_OFF_DURATION`): the flight up to then is the full mission's, whatever the duration.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjswarm.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ["square_static", "square_dynamic", "hexagon_static", "hexagon_dynamic"]

#: [s] flown with ``--apf off``: the mission's first contact comes 8 s or more before the
#: end (in the full 60 / 60 / 100 / 60 s runs it is at 0.76, 12.05, 5.05 and 4.88 s)
APF_OFF_DURATION = {
    "square_static": 10.0,
    "square_dynamic": 20.0,
    "hexagon_static": 15.0,
    "hexagon_dynamic": 15.0,
}


def _fly(name: str, tmp: Path, *extra: str) -> tuple[int, dict]:
    out = tmp / f"{name}.json"
    scene = ROOT / "scenes" / f"{name}.xml"
    rc = main(["sim", str(scene), "--metrics", str(out), "-q", "--assert-success", *extra])
    return rc, json.loads(out.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_mission_succeeds(name: str, tmp_path: Path) -> None:
    rc, m = _fly(name, tmp_path)
    assert rc == 0, m["failure_reasons"]
    assert m["success"] and m["collisions"]["total"] == 0
    assert m["collisions"]["drone_obstacle_by_contact"] == 0
    assert m["min_clearance"] >= 0.3
    assert m["min_inter_agent_distance"] > 2 * m["drone_radius"]
    assert m["leader_to_target_final"] <= 1.0
    assert m["final_position_error_max"] <= 1.0
    assert not m["stuck"]


@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_mission_without_avoidance_collides(name: str, tmp_path: Path) -> None:
    rc, m = _fly(name, tmp_path, "--apf", "off", "--duration", str(APF_OFF_DURATION[name]))
    assert rc == 1  # --assert-success: the verdict is failure
    assert m["collisions"]["drone_obstacle_by_contact"] >= 1
    assert "collision" in m["failure_reasons"]
