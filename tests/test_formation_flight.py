"""Formation flight in MuJoCo: the S-path and spiral scenes against the issue's bounds.

After the first 10 s the followers' RMS slot error must stay <= 0.5 m and its maximum
<= 1.0 m, drones never come closer than twice the collision radius, and the followers'
attitude settles within the paper's (6, 6, 9) s. The runs are shortened to 30 s (the
leader is at full speed on a bend by then), never weakened.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mjswarm.cli.main import main
from mjswarm.io.metrics import feedforward_attitude, settling_times, slot_positions

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module", params=["formation_s_path", "formation_spiral"])
def metrics(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp(request.param) / "m.json"
    scene = ROOT / "scenes" / f"{request.param}.xml"
    assert main(["sim", str(scene), "--duration", "30", "--metrics", str(out), "-q"]) == 0
    return json.loads(out.read_text())


def test_slot_error_after_settling(metrics: dict) -> None:
    assert metrics["slot_error"]["settle_time"] == 10.0
    assert len(metrics["slot_error"]["per_follower"]) == 5
    for row in metrics["slot_error"]["per_follower"]:
        assert row["rms"] <= 0.5, row
        assert row["max"] <= 1.0, row
    series = metrics["slot_error"]["series"]
    t = np.array(series["time"])
    assert set(series) == {"time"} | {r["drone"] for r in metrics["slot_error"]["per_follower"]}
    assert t.size > 100 and np.all(np.diff(t) > 0)
    for row in metrics["slot_error"]["per_follower"]:
        e = np.array(series[row["drone"]])
        assert e.size == t.size
        assert e[t >= 10.0].max() <= row["max"] + 1e-6  # a thinned copy of the same error


def test_drones_keep_apart(metrics: dict) -> None:
    assert metrics["min_inter_agent_distance"] >= 2 * metrics["drone_radius"]
    assert metrics["collisions"]["total"] == 0


def test_attitude_settles_within_the_papers_times(metrics: dict) -> None:
    roll, pitch, yaw = metrics["attitude_settling"]["max"]
    assert roll <= 6.0 and pitch <= 6.0 and yaw <= 9.0


def test_slot_positions_for_a_rotated_leader() -> None:
    pos = np.zeros((3, 2, 3))
    pos[:, 0] = [10.0, 20.0, 5.0]
    offsets = np.array([[0.0, 0.0, 0.0], [-10.0, 2.0, 1.0]])
    yaw = np.deg2rad([0.0, 90.0, 180.0])
    slots = slot_positions(pos, yaw, offsets, leader=0)
    np.testing.assert_allclose(slots[0, 1], [0.0, 22.0, 6.0], atol=1e-12)
    np.testing.assert_allclose(slots[1, 1], [8.0, 10.0, 6.0], atol=1e-12)  # (-2, -10) turned
    np.testing.assert_allclose(slots[2, 1], [20.0, 18.0, 6.0], atol=1e-12)
    np.testing.assert_allclose(slots[:, 0], pos[:, 0])


def test_feedforward_attitude_by_hand() -> None:
    g = 9.81
    acc = np.array([[g * np.tan(0.2), 0.0, 0.0], [0.0, g * np.tan(0.1), 0.0]])
    att = feedforward_attitude(acc, np.zeros(2), gravity=g)
    np.testing.assert_allclose(att[0], [0.0, 0.2, 0.0], atol=1e-12)  # forward: pitch down
    assert att[1, 0] < 0 and att[1, 1] == pytest.approx(0.0)  # left: negative roll
    # facing +y, accelerating along +y is pitch
    att = feedforward_attitude(np.array([[0.0, g * np.tan(0.2), 0.0]]), np.array([np.pi / 2]))
    np.testing.assert_allclose(att[0, :2], [0.0, 0.2], atol=1e-12)


def test_settling_times_by_hand() -> None:
    t = np.arange(0.0, 30.0, 0.01)
    e = np.where(t < 4.0, 5.0, 0.0)[:, None] * np.ones((1, 2))
    e[(t > 20.0) & (t < 21.0), 1] = 5.0  # a late excursion after a 16 s hold: ignored
    np.testing.assert_allclose(settling_times(t, e, 2.0, hold=10.0), [4.0, 4.0])
    e[(t > 10.0) & (t < 11.0), 1] = 5.0  # now no 10 s hold before the end's 9 s tail
    assert settling_times(t, e, 2.0, hold=10.0)[1] == pytest.approx(21.0)
    assert settling_times(t, e, 2.0, hold=7.0)[1] == pytest.approx(11.0)  # 11-20 s: 9 s
    assert settling_times(t, np.full((t.size, 1), 3.0), 2.0)[0] == np.inf
