"""Leader loss for the guided planner and the baselines (ORCA, flocking).

The mission of tests/test_leader_loss.py (four drones at 2 m/s towards a target 20 m
ahead, the leader failing at 3 s) flown by ``guided``, ``orca`` and ``flocking``. The
failed leader falls silent and its reference stays where it was at the failure; every
follower takes it for lost ``timeout`` (0.5 s) after its last message (of the tick before
3 s) and within one more tick. Then ``hold``: a guided or ORCA follower flies back to its
slot about the leader's last message (the leader's reference point it carried, sent at
2.99 s: the reference of 2.98 s, plus the follower's offset, the heading fixed) and hovers
there; a flocking follower (a flock has no slots) stops where its reference was when it
noticed. ``land``: each descends to the floor and lands there. ``elect``: drone 1, the
lowest-index follower still in the swarm, leads from the tick after it noticed; it flies
to the target and the others re-form about it, the verdict judging drone 1; without it
(``dead_reckon``) the followers stop about the leader's last message dead-reckoned, far
from the target.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from test_leader_loss import DT, FAIL, OFFSETS, TARGET, TIMEOUT, _mission

from mjswarm.experiments.runs import prepare
from mjswarm.io.metrics import GOAL_TOLERANCE, Leadership, compute_metrics
from mjswarm.io.record import Recorder, Recording
from mjswarm.network import network_settings
from mjswarm.planning.received import Received
from mjswarm.sim.simulation import Simulation

PLANNERS = ["guided", "orca", "flocking"]


def _scene(tmp_path: Path, planner: str, policy: str, duration: float, **mission: object) -> Any:
    spec = _mission(policy, duration)
    spec["planner"] = {"type": planner}
    spec.update(mission)
    path = tmp_path / f"{planner}_{policy}.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    return prepare(path)


def _record(
    tmp_path: Path, planner: str, policy: str, duration: float, **mission: object
) -> tuple[Simulation, Recording]:
    scene = _scene(tmp_path, planner, policy, duration, **mission)
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene)
    sim.run(duration, [rec])
    return sim, rec.recording()


def _fly(
    tmp_path: Path, planner: str, policy: str, duration: float, **mission: object
) -> tuple[Simulation, dict[str, np.ndarray]]:
    sim, run = _record(tmp_path, planner, policy, duration, **mission)
    return sim, run.arrays


def _noticed(sim: Simulation) -> np.ndarray:
    """The followers' detection times [s], checked against ``timeout`` and one tick."""
    loss = getattr(sim.planner, "loss", None)
    assert loss is not None and loss.failed.tolist() == [True, False, False, False]
    late = loss.detected[1:] - FAIL
    assert np.all(late > TIMEOUT - DT) and np.all(late <= TIMEOUT + 2 * DT), late
    return np.asarray(loss.detected[1:])


@pytest.mark.parametrize("planner", PLANNERS)
def test_hold(tmp_path: Path, planner: str) -> None:
    sim, a = _fly(tmp_path, planner, "hold", 12.0)
    detected = _noticed(sim)
    k = int(round(FAIL / DT))
    final = a["pos"][-1]
    # the failed leader hovers at its reference of the failure
    assert np.linalg.norm(final[0] - a["ref_pos"][k, 0]) < 0.05
    if planner == "flocking":  # at its reference of the tick before it noticed
        rows = np.rint(detected / DT).astype(int) - 1
        want = a["ref_pos"][rows, [1, 2, 3]]
    else:  # at its slot about the leader's last message: its reference of 2.98 s
        want = a["ref_pos"][k - 2, 0] + np.asarray(OFFSETS, dtype=float)[1:]
    assert np.linalg.norm(final[1:] - want, axis=1).max() < 0.05
    moved = np.linalg.norm(a["pos"][k + 50, 1:] - a["pos"][k, 1:], axis=1)
    assert moved.min() > 0.8  # they flew on at 2 m/s until they noticed
    late = a["time"] >= a["time"][-1] - 1.0
    assert np.abs(a["vel"][late, 1:]).max() < 0.05  # at rest
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    assert not a["contact_floor"].any()


@pytest.mark.parametrize("planner", PLANNERS)
def test_land(tmp_path: Path, planner: str) -> None:
    # the guided planner's safety filter would hold them at its floor margin (below)
    sim, a = _fly(tmp_path, planner, "land", 11.0, safety={"enabled": False})
    _noticed(sim)
    fol = slice(1, None)
    assert a["contact_floor"][:, fol].any(axis=0).all()  # each landed
    assert not a["contact_floor"][:, 0].any()  # the failed leader hovers on
    assert (a["pos"][-1, fol, 2] < 0.1).all() and np.abs(a["vel"][-1, fol]).max() < 0.02
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    assert {str(r) for r in sim.crash.crash_reason[fol]} == {"floor"}


def test_guided_land_stops_at_the_safety_filters_floor_margin(tmp_path: Path) -> None:
    sim, a = _fly(tmp_path, "guided", "land", 11.0)
    _noticed(sim)
    # they come down to the filter's floor clearance (0.3 m) and stay there
    margin = float(sim.mission.safety.margin)
    np.testing.assert_allclose(a["floor_clearance"][-1, 1:], margin, atol=0.01)
    assert np.abs(a["vel"][-1, 1:]).max() < 0.02
    assert not a["contact_floor"].any()


@pytest.mark.parametrize("planner", PLANNERS)
def test_a_failed_leader_that_falls_stops_its_rotors(tmp_path: Path, planner: str) -> None:
    events = [{"time": FAIL, "drone": 0, "kind": "fail", "falls": True}]
    spec = _mission("hold", 6.0)
    sim, a = _fly(tmp_path, planner, "hold", 6.0, network={**spec["network"], "events": events})
    k = int(round(FAIL / DT))
    assert (a["rotor_speed"][k + 1 : -1, 0] == 0.0).all()
    assert a["pos"][-1, 0, 2] < 0.1 and a["contact_floor"][:, 0].any()
    assert not a["contact_floor"][:, 1:].any()


@pytest.mark.parametrize("planner", PLANNERS)
def test_elect_makes_drone_1_the_leader_to_the_target(tmp_path: Path, planner: str) -> None:
    sim, run = _record(tmp_path, planner, "elect", 20.0)
    a = run.arrays
    detected = _noticed(sim)
    loss = sim.planner.loss
    # drone 1, the lowest-index follower still in the swarm, elected when it noticed
    # (timeout after the leader's last message, at 2.99 s: within timeout and one tick)
    assert [drone for _, drone in loss.elections] == [1]
    when = loss.elections[0][0]
    assert when == detected[0]
    assert TIMEOUT - DT < when - FAIL <= TIMEOUT + DT + 1e-9
    assert Leadership.of(sim.mission).elections == ((FAIL, 1),)  # the verdict's pick
    assert sim.planner.leader == 1 and sim.planner.network.leader == 1
    # the chain re-formed about drone 1: drone 3 (before: the leader and drone 2) hears it
    adjacency = sim.planner.network.adjacency
    assert adjacency[3, 1] > 0 and adjacency[2, 1] > 0 and not adjacency[:, 0].any()
    final = a["pos"][-1]
    k = int(round(FAIL / DT))
    assert np.linalg.norm(final[0] - a["ref_pos"][k, 0]) < 0.05  # the failed leader hovers
    assert not (a["contact_drone"].any() or a["contact_obstacle"].any())
    assert not a["contact_floor"].any()
    m = compute_metrics(run)  # judged on drone 1: at the target, the others about it
    assert m["success"] is True and m["failure_reasons"] == []
    assert m["leader_to_target_final"] == pytest.approx(np.linalg.norm(final[1] - TARGET))
    assert [p["drone"] for p in m["slot_error"]["per_follower"]] == ["drone2", "drone3"]
    if planner == "flocking":  # a flock has no slots: drone 2 beside drone 1 at the target
        assert m["leader_to_target_final"] < GOAL_TOLERANCE
        spacing = sim.planner.flocking.distance
        assert abs(np.linalg.norm(final[2] - final[1]) - spacing) < 0.2
        return
    assert m["leader_to_target_final"] < 0.1
    for i in (2, 3):  # in their slots about drone 1: the offsets less its own
        slot = final[1] + np.asarray(OFFSETS[i], dtype=float) - np.asarray(OFFSETS[1])
        assert np.linalg.norm(final[i] - slot) < 0.1, i
    assert np.abs(a["vel"][-1, 1:]).max() < 0.05


@pytest.mark.parametrize("planner", PLANNERS)
def test_without_elect_the_followers_do_not_take_over(tmp_path: Path, planner: str) -> None:
    """``dead_reckon``, the same mission: no one leads; the slots of ``guided`` and ``orca``
    stay about the leader's last message, dead-reckoned 0.5 s on (held there: the
    followers stop short, 13 m or more from the target); the flock, pulled along by the
    failed leader's dead-reckoned state, flies into it."""
    sim, run = _record(tmp_path, planner, "dead_reckon", 20.0)
    a = run.arrays
    assert sim.planner.leader == 0 and sim.planner.loss.elections == []
    m = compute_metrics(run)
    assert m["success"] is False and "leader not at target" in m["failure_reasons"]
    if planner == "flocking":
        assert a["contact_drone"][:, [0, 3]].any(axis=0).all()  # drone 3 hits drone 0
        return
    to_target = np.linalg.norm(a["pos"][-1, 1:] - TARGET, axis=1)
    assert to_target.min() > 10.0


@pytest.mark.parametrize("planner", PLANNERS)
def test_a_reset_after_an_election_flies_the_mission_again(tmp_path: Path, planner: str) -> None:
    scene = _scene(tmp_path, planner, "elect", 5.0)
    sim = Simulation(scene)
    first, again = Recorder.for_scene(scene), Recorder.for_scene(scene)
    sim.run(5.0, [first])
    assert sim.planner.leader == 1
    sim.reset()  # the mission's leader again, nothing failed, nothing lost
    assert sim.planner.leader == 0 and sim.planner.network.leader == 0
    assert sim.planner.loss.elections == [] and not sim.planner.loss.failed.any()
    sim.run(5.0, [again])
    assert sim.planner.leader == 1
    a, b = first.recording().arrays, again.recording().arrays
    for key in ("pos", "vel", "ref_pos"):
        np.testing.assert_array_equal(b[key], a[key], err_msg=key)


def test_an_elected_leaders_state_is_known_to_all_until_its_messages_arrive() -> None:
    """Four drones on the chain, a constant delay of three exchanges (3/8 s at 1/8 s): drone
    1 elected at t = 1 with the state [99, 99].  Drone 2, which heard drone 1 before, holds
    that state (aged from 1 s) while what arrives was sent before the election, and the
    message of 1 s at 1.375 s; drone 3, which did not listen to drone 1 on the old chain,
    holds it until the first message sent on the new chain, 1.125 s, arrives at 1.5 s."""
    settings = network_settings({"delay": {"type": "constant", "delay": 0.375}})
    rx = Received(settings, 4, dim=2, leader=0, seed=0)
    rx.reset(np.zeros((4, 2)), 0.0)
    where = np.zeros((4, 3))

    def exchange(k: int) -> tuple[np.ndarray, np.ndarray]:
        sent = np.column_stack([np.full(4, k), np.arange(4)]).astype(float)
        return rx.exchange(k / 8, sent, where)

    for k in range(9):  # up to t = 1
        held, _ = exchange(k)
    assert held[2, 1].tolist() == [5.0, 1.0] and np.isnan(held[3, 1]).all()
    rx.elect(1, time=1.0, state=np.array([99.0, 99.0]))
    assert rx.leader == 1 and rx.network is not None and rx.network.leader == 1
    got = {k: exchange(k) for k in range(9, 13)}
    for k, (held, age) in got.items():
        t = k / 8
        want_2 = [99.0, 99.0] if k < 11 else [k - 3.0, 1.0]  # sent at 1 s and after
        want_3 = [99.0, 99.0] if k < 12 else [k - 3.0, 1.0]  # sent on the new chain
        assert held[2, 1].tolist() == want_2 and held[3, 1].tolist() == want_3, k
        assert age[2, 1] == pytest.approx(min(t - 1.0, 0.375)), k
        assert age[3, 1] == pytest.approx(t - 1.0 if k < 12 else 0.375), k
    rx.reset(np.zeros((4, 2)), 0.0, leader=0)  # the mission's leader again
    assert rx.leader == 0 and rx.network is not None and rx.network.leader == 0
    held, _ = exchange(0)
    assert np.isnan(held[3, 1]).all()


def test_guided_elect_over_a_delayed_lossy_network(tmp_path: Path) -> None:
    """100 ms delay and 30 % loss: the loss is noticed as soon (the age runs from the last
    message's stamp), drone 1 takes the formation to the target, no contact."""
    spec = _mission("elect", 20.0)
    network = {
        **spec["network"],
        "delay": {"type": "constant", "delay": 0.1},
        "loss": {"type": "bernoulli", "probability": 0.3},
    }
    sim, run = _record(tmp_path, "guided", "elect", 20.0, network=network)
    _noticed(sim)
    assert [drone for _, drone in sim.planner.loss.elections] == [1]
    final = run.arrays["pos"][-1]
    assert np.linalg.norm(final[1] - TARGET) < 0.1
    m = compute_metrics(run)
    assert m["success"] is True and m["collisions"]["total"] == 0


def test_guided_the_replaced_leader_stays_out_of_the_file(tmp_path: Path) -> None:
    """After the election, a guide on which no segment is free (no follower flies straight
    to its slot, no scale fits: the formation files): drones 2 and 3 file behind drone 1,
    the failed leader is left out of the file and hovers (its reference moved only by the
    field of the drones filing past, less than 1 m; in the file it would fly on)."""
    sim = Simulation(_scene(tmp_path, "guided", "elect", 10.0))
    sim.run(3.6)
    planner = sim.planner
    assert planner.leader == 1
    hover = planner.ref_pos[0].copy()
    grid = planner.ways.grid
    grid.segments_free = lambda a, b, margin=0.0: np.zeros(len(a), dtype=bool)
    sim.run(6.0)
    assert planner.filing and planner.on_track.tolist() == [False, False, True, True]
    assert np.linalg.norm(planner.ref_pos[0] - hover) < 1.0


@pytest.mark.parametrize("planner", ["guided", "orca"])
def test_a_leader_replaced_alive_flies_on_as_a_follower(tmp_path: Path, planner: str) -> None:
    # no failure: the leader only talks slowly (0.5 Hz), so the followers take it for lost
    # 0.5 s (the timeout) after its first message and elect drone 1; drone 0 is alive,
    # so it is neither held where last heard nor kept out of the file: a follower
    network = {
        "rate_hz": [0.5, 100, 100, 100],
        "leader_loss": {"policy": "elect", "timeout": TIMEOUT},
    }
    sim, a = _fly(tmp_path, planner, "elect", 14.0, network=network)
    loss = getattr(sim.planner, "loss", None)
    assert loss is not None and not loss.failed.any()
    assert [new for _, new in loss.elections] == [1]
    replaced = getattr(sim.planner, "_deposed", None)
    if replaced is None:
        replaced = sim.planner._replaced  # type: ignore[attr-defined]
    assert not replaced.any()
    # drone 0 ends in its slot about the elected leader (the offsets less drone 1's)
    slot = a["pos"][-1, 1] + np.asarray(OFFSETS[0]) - np.asarray(OFFSETS[1])
    assert np.linalg.norm(a["pos"][-1, 0] - slot) < 0.1
