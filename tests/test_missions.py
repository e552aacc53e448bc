"""The paper's four missions, flown in full in MuJoCo.

Each must succeed (no collision, leader within 1 m of its target, every follower within
1 m of the paper's expected end position, nobody stuck) with at least 0.3 m of clearance
beyond the collision radius; and each must collide when flown with ``--apf off``, or its
obstacles would prove nothing. The counterfactual runs stop well after their first contact
(:data:`APF_OFF_DURATION`): the flight up to then is the full mission's, whatever the duration.

Each full flight is also held to the trajectory recorded before the potential field became
one compiled implementation (:data:`TRAJECTORIES`): the drones' positions every 0.5 s within
:data:`TRAJECTORY_TOL` and the end positions within :data:`END_TOL`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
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


#: positions [m] every 0.5 s of the four missions flown to the end, recorded by
#: ``mjswarm sim scenes/NAME.xml --out NAME.npz -q --record-hz 2`` on commit 818bfad (the
#: field in NumPy and a Numba copy of it): keys ``NAME/time`` (T,) and ``NAME/pos`` (T, N, 3)
TRAJECTORIES = ROOT / "tests" / "data" / "mission_trajectories.npz"
TRAJECTORY_TOL = 1e-4  # [m] at every sample
END_TOL = 1e-6  # [m] at the end
EVERY = 50  # control ticks (100 Hz) per 0.5 s sample


def _fly(name: str, tmp: Path, *extra: str) -> tuple[int, dict]:
    out = tmp / f"{name}.json"
    scene = ROOT / "scenes" / f"{name}.xml"
    rc = main(["sim", str(scene), "--metrics", str(out), "-q", "--assert-success", *extra])
    return rc, json.loads(out.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("name", MISSIONS)
def test_mission_succeeds(name: str, tmp_path: Path) -> None:
    rc, m = _fly(name, tmp_path, "--out", str(tmp_path / f"{name}.npz"))
    assert rc == 0, m["failure_reasons"]
    with np.load(tmp_path / f"{name}.npz") as rec, np.load(TRAJECTORIES) as ref:
        time, pos = rec["time"][::EVERY], rec["pos"][::EVERY]
        np.testing.assert_array_equal(time, ref[f"{name}/time"])
        gap = np.abs(pos - ref[f"{name}/pos"])
        assert gap.max() <= TRAJECTORY_TOL, f"{gap.max():.3g} m off the recorded trajectory"
        assert gap[-1].max() <= END_TOL, f"end positions {gap[-1].max():.3g} m off"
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
