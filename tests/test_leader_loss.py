"""Leader loss: the leader fails, the followers notice its silence and do what the mission says.

Four drones fly in formation at 2 m/s towards a target 20 m ahead; the leader fails at
3 s (its radio silent, it hovers where its reference was).  Its last message is of the tick
before 3 s, so every follower takes it for lost after ``timeout`` (0.5 s) and within one
more tick.  Then ``hold`` brings the followers back to their references of the failure and
keeps them there; ``land`` puts them on the floor, upright and touching nothing else;
``elect`` makes drone 1 the leader, which reaches the target, the others in their slots
around it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from mjswarm.cli.main import main
from mjswarm.errors import ConfigError
from mjswarm.experiments.runs import prepare
from mjswarm.io.metrics import compute_metrics
from mjswarm.io.record import Recorder, Recording
from mjswarm.network import network_settings
from mjswarm.planning.planner import MissionPlanner
from mjswarm.sim.simulation import Simulation

FAIL = 3.0
TIMEOUT = 0.5
DT = 0.01
OFFSETS: list[list[float]] = [[0, 0, 0], [-2, 1.5, 0], [-2, -1.5, 0], [-4, 0, 0]]
TARGET = [20.0, 0.0, 3.0]


def _mission(policy: str, duration: float, *, falls: bool = False) -> dict:
    return {
        "name": f"leader_loss_{policy}",
        "description": "four drones, the leader fails at 3 s",
        "timing": {"duration": duration, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-10, -10, 0], "upper": [40, 10, 20]},
        "drones": {"start": [[x, y, 3.0] for x, y, _ in OFFSETS]},
        "formation": {"offsets": OFFSETS},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": TARGET},
        "controller": {"type": "baseline"},
        "network": {
            "events": [{"time": FAIL, "drone": 0, "kind": "fail", "falls": falls}],
            "leader_loss": {"policy": policy, "timeout": TIMEOUT},
        },
    }


def _planner(sim: Simulation) -> MissionPlanner:
    planner = sim.planner
    assert isinstance(planner, MissionPlanner)
    return planner


def _fly(
    tmp_path: Path, policy: str, duration: float, *, falls: bool = False
) -> tuple[Simulation, Recording]:
    path = tmp_path / f"{policy}.yaml"
    path.write_text(yaml.safe_dump(_mission(policy, duration, falls=falls)), encoding="utf-8")
    scene = prepare(path)
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(duration, [rec])
    return sim, rec.recording()


def _detected_in_time(sim: Simulation) -> None:
    loss = _planner(sim).loss
    assert loss is not None and loss.failed.tolist() == [True, False, False, False]
    late = loss.detected[1:] - FAIL
    assert np.all(late > TIMEOUT - DT) and np.all(late <= TIMEOUT + 2 * DT), late


def test_hold_keeps_the_followers_at_their_references_of_the_failure(tmp_path: Path) -> None:
    sim, run = _fly(tmp_path, "hold", 12.0)
    a = run.arrays
    _detected_in_time(sim)
    k = int(round(FAIL / DT))
    at_fail = a["ref_pos"][k, 1:]
    moved = np.linalg.norm(a["ref_pos"][k + 50, 1:] - at_fail, axis=1)
    assert moved.min() > 0.8  # they flew on at 2 m/s until they noticed
    gap = np.linalg.norm(a["pos"][:, 1:] - at_fail, axis=2)
    after = a["time"] >= FAIL
    assert gap[after].max() < 2.5  # no farther than 0.5 s flown on, and braking
    late = a["time"] >= a["time"][-1] - 1.0
    assert gap[late].max() < 0.05  # back at their references of 3 s, hovering
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())


def test_land_puts_the_followers_on_the_floor(tmp_path: Path) -> None:
    sim, run = _fly(tmp_path, "land", 11.0)
    a = run.arrays
    _detected_in_time(sim)
    fol = slice(1, None)
    assert a["contact_floor"][:, fol].any(axis=0).all()  # each landed
    assert not a["contact_floor"][:, 0].any()  # the failed leader hovers on
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    # at rest on the floor at the end, upright (body z within 5 degrees of world up)
    assert (a["pos"][-1, fol, 2] < 0.1).all() and (a["floor_clearance"][-1, fol] < 0.01).all()
    assert np.abs(a["vel"][-1, fol]).max() < 0.02
    q = a["quat"][-1, fol]
    up = 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2)  # R[2, 2] of a wxyz quaternion
    assert (up > np.cos(np.radians(5.0))).all()
    reasons = {str(r) for r in sim.crash.crash_reason[fol]}
    assert reasons == {"floor"}  # the landing itself, nothing else


@pytest.mark.parametrize("falls", [False, True])
def test_elect_reaches_the_goal_with_the_new_leader(tmp_path: Path, falls: bool) -> None:
    """The failed leader hovers where it was, or (``falls``) drops to the floor."""
    sim, run = _fly(tmp_path, "elect", 20.0, falls=falls)
    a = run.arrays
    _detected_in_time(sim)
    planner = _planner(sim)
    assert planner.leader == 1 and getattr(planner.consensus, "leader", None) == 1
    final = a["pos"][-1]
    assert np.linalg.norm(final[1] - TARGET) < 0.1
    # the formation re-formed around drone 1: each follower at its offset from drone 1's
    for i in (2, 3):
        slot = final[1] + np.asarray(OFFSETS[i]) - np.asarray(OFFSETS[1])
        assert np.linalg.norm(final[i] - slot) < 0.1, i
    k = int(round(FAIL / DT))
    if falls:  # rotors stopped from the failure on: on the floor below where it was
        assert (a["rotor_speed"][k + 1 : -1, 0] == 0.0).all()
        assert a["pos"][-1, 0, 2] < 0.1 and a["contact_floor"][:, 0].any()
        # ballistic from the last tick before the failure: at its velocity for the
        # fall's time sqrt(2 h / g), h its height above its rest on the floor
        h = a["pos"][k, 0, 2] - a["pos"][-1, 0, 2]
        landing = a["pos"][k, 0, :2] + a["vel"][k, 0, :2] * np.sqrt(2.0 * h / 9.81)
        assert np.linalg.norm(final[0, :2] - landing) < 0.3
        assert not a["contact_floor"][:, 1:].any()
    else:
        assert np.linalg.norm(final[0] - a["ref_pos"][k, 0]) < 0.1
        assert not a["contact_floor"].any()
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    # the verdict judges drone 1 at the target and the others' slots about it; the failed
    # leader's fall is a crash (and a floor collision), which fails the run
    m = compute_metrics(run)
    assert m["leader_to_target_final"] < 0.1
    assert [p["drone"] for p in m["slot_error"]["per_follower"]] == ["drone2", "drone3"]
    assert m["slot_error"]["max"] < 0.5 and not m["stuck"]
    if falls:
        assert [c["drone"] for c in m["crashes"]] == ["drone0"]
        assert m["crashes"][0]["reason"] == "floor"
        assert m["failure_reasons"] == ["collision", "crash"]
    else:
        assert m["success"] is True and m["failure_reasons"] == []
    # a reset flies the mission's leader again
    sim.reset()
    planner = _planner(sim)
    assert planner.leader == 0 and getattr(planner.consensus, "leader", None) == 0


def test_dead_reckon_is_the_default() -> None:
    assert network_settings({}).leader_loss.policy == "dead_reckon"
    assert network_settings({"leader_loss": {"policy": "land"}}).leader_loss.timeout == TIMEOUT


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"policy": "panic"}, r"network\.leader_loss\.policy: unknown leader-loss policy "
                              r"'panic'; valid: dead_reckon, hold, land, elect"),
        ({"timeout": -1}, r"network\.leader_loss\.timeout: must be > 0"),
        ({"timout": 1}, r"network\.leader_loss\.timout: unknown key; valid keys here: policy"),
    ],
)  # fmt: skip
def test_bad_leader_loss_settings_are_one_line(section: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        network_settings({"leader_loss": section})


def test_only_a_fail_falls() -> None:
    with pytest.raises(ConfigError, match=r"network\.events\[0\]\.falls: only a fail event"):
        network_settings({"events": [{"time": 1.0, "drone": 2, "kind": "leave", "falls": True}]})


def test_a_bad_policy_in_a_mission_is_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mission = _mission("panic", 1.0)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(mission), encoding="utf-8")
    assert main(["sim", str(path), "--duration", "0.1", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown leader-loss policy 'panic'" in err[0]


def test_elect_over_a_delayed_lossy_network(tmp_path: Path) -> None:
    """100 ms delay, 30 % loss: the age runs from the last message's stamp, so the loss is
    noticed as soon (or, its last messages lost, sooner); drone 1 still takes the swarm to
    the target.  The record: the leader out of the swarm from 3 s; the followers' chain
    1 - 2 - 3 alone (P_3, lambda_2 = 2 (1 - cos(pi / 3)) = 1) until the election, then the
    chain around drone 1 (2 <- 1 and 3 <- 1 one way, 2 - 3 both: lambda_2 = 3/2)."""
    path = tmp_path / "lossy.yaml"
    path.write_text(yaml.safe_dump(_mission("elect", 20.0)), encoding="utf-8")
    scene = prepare(path, delay=100, loss=0.3)
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(20.0, [rec])
    loss = _planner(sim).loss
    assert loss is not None
    late = loss.detected[1:] - FAIL
    assert np.all(late > TIMEOUT - 0.1) and np.all(late <= TIMEOUT + 2 * DT), late
    a = rec.recording().arrays
    assert np.linalg.norm(a["pos"][-1, 1] - TARGET) < 0.1
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    t, lam = a["net_time"], a["net_lambda2"]
    assert not a["net_active"][t > FAIL + 1e-6, 0].any() and a["net_active"][t < FAIL, 0].all()
    between = (t > FAIL + 0.1) & (t < FAIL + TIMEOUT + 1e-6)  # 3.25 and 3.5 s
    assert between.sum() == 2
    np.testing.assert_allclose(lam[between], 1.0, rtol=1e-12)
    np.testing.assert_allclose(lam[t > FAIL + 0.99], 1.5, rtol=1e-12)
    m = compute_metrics(rec.recording())
    assert m["success"] is True and m["leader_to_target_final"] < 0.1


def test_a_leader_heard_too_late_counts_as_lost(tmp_path: Path) -> None:
    """No failure, but every message 0.6 s late with a 0.5 s timeout: the leader's newest
    state, the start's (of t = 0), is too old from 0.5 s on; ``hold`` keeps the followers at
    their references as of it, their starts, while the leader flies on to the target."""
    mission = _mission("hold", 8.0)
    mission["network"]["events"] = []
    path = tmp_path / "late.yaml"
    path.write_text(yaml.safe_dump(mission), encoding="utf-8")
    scene = prepare(path, delay=600)
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(8.0, [rec])
    loss = _planner(sim).loss
    assert loss is not None and not loss.failed.any()
    assert np.all((loss.detected[1:] > TIMEOUT) & (loss.detected[1:] <= TIMEOUT + 2 * DT))
    a = rec.arrays
    start = np.asarray(OFFSETS, dtype=float) + [0.0, 0.0, 3.0]
    assert np.linalg.norm(a["pos"][-1, 1:] - start[1:], axis=1).max() < 0.1
    assert a["pos"][-1, 0, 0] > 10.0  # the leader flew on
