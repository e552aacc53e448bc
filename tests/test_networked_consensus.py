"""The followers' consensus over the network: each follower's own law from its inbox.

Against the central exact law (:class:`ConsensusPlanner`, whose matrix exponential
tests/test_formation.py checks against hand-derived solutions): with the ideal network the
networked law flies a paper mission's trajectory to 1e-9 m (followers on their slots from
the start, the slots bit for bit), follows the exact law to second order in dt from off
the slots; with delay and loss it still converges, and a mission still flies, with a larger
slot error. On the command line, ``--delay 0 --loss 0`` is today's flight and a delay is
another; a bad ``network`` key is one line and exit 2.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from mjswarm.cli.main import main
from mjswarm.network import Network, NetworkSettings, network_settings
from mjswarm.network.links import ConstantDelay
from mjswarm.planning.consensus import ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.planning.networked import MESSAGE_DIM, NetworkedConsensus

ROOT = Path(__file__).resolve().parent.parent
HEXAGON = ROOT / "scenes" / "hexagon_dynamic.xml"

OFFSETS = np.array([[0, 0, 0], [-2, 1, 0], [-2, -1, 0], [-4, 2, 0], [-4, -2, 0], [-6, 0, 0.0]])


def _laws(
    dt: float, settings: NetworkSettings, *, duration: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Both laws from the same off-slot start, the leader at 1 m/s along x: the followers'
    references (T, N, 3) of the central and the networked law."""
    form = Formation.from_offsets(OFFSETS, leader=0, drone_radius=0.2)
    start = OFFSETS + np.random.default_rng(0).normal(0.0, 1.0, OFFSETS.shape)
    start[0] = 0.0
    central = ConsensusPlanner(form)
    net = Network(settings, 6, dim=MESSAGE_DIM, seed=3)
    networked = NetworkedConsensus(form, network=net)
    lead0, vel0 = np.zeros(3), np.array([1.0, 0.0, 0.0])
    central.reset(start, leader_pos=lead0, leader_vel=vel0, leader_yaw=0.0)
    networked.reset(start, leader_pos=lead0, leader_vel=vel0, leader_yaw=0.0, time=0.0, dt=dt)
    out_c, out_n = [], []
    zero = np.zeros(3)
    for k in range(1, int(round(duration / dt)) + 1):
        t = k * dt
        pos, vel = np.array([t, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
        out_c.append(
            central.step(pos, vel, leader_acc=zero, leader_jerk=zero, leader_yaw=0.0,
                         leader_yaw_rate=0.0, dt=dt)[0]
        )  # fmt: skip
        out_n.append(
            networked.step(pos, vel, leader_acc=zero, leader_jerk=zero, leader_yaw=0.0,
                           leader_yaw_rate=0.0, dt=dt, time=t)[0]
        )  # fmt: skip
    return np.array(out_c), np.array(out_n)


def _slot_error(refs: np.ndarray, dt: float) -> np.ndarray:
    """|reference - slot| per tick and follower, (T, F) [m] (slot: leader at (t, 0, z))."""
    t = dt * np.arange(1, refs.shape[0] + 1)
    slots = OFFSETS[None, :, :] + np.stack([t, 0 * t, 0 * t], axis=1)[:, None, :]
    return np.linalg.norm(refs - slots, axis=2)[:, 1:]


def test_ideal_network_follows_the_exact_law_to_second_order_in_dt() -> None:
    coarse = _laws(0.02, NetworkSettings())
    fine = _laws(0.01, NetworkSettings())
    gap_coarse = np.abs(coarse[0] - coarse[1]).max()
    gap_fine = np.abs(fine[0] - fine[1]).max()
    start_error = _slot_error(fine[0], 0.01)[0].max()
    assert start_error > 1.0  # the followers start well off their slots
    assert gap_fine < 2e-3  # of metres of initial error
    assert 3.0 < gap_coarse / gap_fine < 5.0  # halving dt quarters the gap
    for refs in fine:  # both converge onto the slots
        assert _slot_error(refs, 0.01)[-1].max() < 1e-3


def test_delay_and_loss_converge_later() -> None:
    ideal = _laws(0.01, NetworkSettings(), duration=20.0)[1]
    lossy_settings = network_settings(
        {
            "delay": {"type": "constant", "delay": 0.1},
            "loss": {"type": "bernoulli", "probability": 0.3},
        }
    )
    lossy = _laws(0.01, lossy_settings, duration=20.0)[1]
    e_ideal, e_lossy = _slot_error(ideal, 0.01), _slot_error(lossy, 0.01)
    assert np.isfinite(e_lossy).all()
    assert e_lossy[-1].max() < 1e-2  # converged all the same
    assert np.abs(lossy - ideal).max() > 1e-3  # the network changed the references
    settle = int(3.0 / 0.01)  # after 3 s the delayed swarm is further off its slots
    assert e_lossy[settle:].sum() > e_ideal[settle:].sum()


def _fly(consensus: str, duration: float, network: dict | None = None) -> dict[str, np.ndarray]:
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.record import Recorder
    from mjswarm.planning import paper_settings
    from mjswarm.planning.planner import MissionPlanner
    from mjswarm.sim.simulation import Simulation

    prep = prepare(HEXAGON)
    if network is not None:
        mission = dataclasses.replace(prep.mission, network=network_settings(network))
        prep = dataclasses.replace(prep, mission=mission)
    sim = Simulation(prep)
    settings = dataclasses.replace(paper_settings(prep.mission), consensus=consensus)
    sim.planner = MissionPlanner(settings, airframe=sim.airframe, dt=sim.dt_control)
    kind = {"central": ConsensusPlanner, "networked": NetworkedConsensus}[consensus]
    assert isinstance(sim.planner.consensus, kind)
    sim.reset()
    rec = Recorder.for_scene(prep, duration=duration)
    sim.run(duration, [rec])
    return rec.recording().arrays


def test_ideal_network_flies_the_central_trajectory_of_a_paper_mission() -> None:
    central = _fly("central", 20.0)
    networked = _fly("networked", 20.0)
    assert central["pos"].shape[0] == 2001
    for key in ("pos", "ref_pos", "ref_vel"):
        np.testing.assert_allclose(networked[key], central[key], rtol=0.0, atol=1e-9)
    moved = np.linalg.norm(central["pos"][-1] - central["pos"][0], axis=1)
    assert moved.min() > 10.0  # a real flight, not a hover


@pytest.mark.slow
def test_a_paper_mission_flies_through_delay_and_loss(tmp_path: Path) -> None:
    def metrics(*extra: str) -> dict:
        out = tmp_path / f"m{len(extra)}.json"
        rc = main(["sim", str(HEXAGON), "--metrics", str(out), "-q", *extra])
        assert rc == 0
        return json.loads(out.read_text())

    ideal = metrics()
    lossy = metrics("--delay", "100", "--loss", "0.3")
    assert lossy["success"] and lossy["collisions"]["total"] == 0
    assert lossy["final_position_error_max"] <= 1.0
    assert ideal["slot_error"]["rms"] < lossy["slot_error"]["rms"] < 2 * ideal["slot_error"]["rms"]


def test_cli_delay_0_loss_0_is_todays_flight_and_a_delay_is_not(tmp_path: Path) -> None:
    def fly(*extra: str) -> np.ndarray:
        out = tmp_path / f"r{len(extra)}.npz"
        rc = main(["sim", str(HEXAGON), "--duration", "3", "--out", str(out), "-q", *extra])
        assert rc == 0
        with np.load(out) as f:
            return np.array(f["pos"])

    today = fly()
    np.testing.assert_array_equal(fly("--delay", "0", "--loss", "0"), today)
    delayed = fly("--delay", "100", "--loss", "0.3", "--comm-range", "50")
    assert np.abs(delayed - today).max() > 1e-3


def test_mission_network_section_is_read_and_checked(tmp_path: Path, capsys) -> None:
    from mjswarm.scene.mission import load_mission

    mission = yaml.safe_load((ROOT / "tests" / "data" / "tiny.yaml").read_text())
    assert load_mission(ROOT / "tests" / "data" / "tiny.yaml").network.ideal
    mission["network"] = {
        "delay": {"type": "constant", "delay": 0.05},
        "graph": {"type": "complete"},
    }
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(mission))
    loaded = load_mission(good).network
    assert loaded.delay == ConstantDelay(delay=0.05) and not loaded.ideal
    mission["network"] = {"dealy": 0.1}
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(mission))
    assert main(["sim", str(bad), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "network.dealy: unknown key; valid keys here: rate_hz, delay, loss" in err[0]


def test_sweep_runs_take_the_network_overrides(tiny_yaml: Path) -> None:
    from mjswarm.experiments.overrides import Overrides
    from mjswarm.experiments.sweep import RunSpec, run_batch, run_one

    plain = run_one(RunSpec(scene=str(tiny_yaml), overrides=Overrides(perturb=0.3)), 0)
    lossy_overrides = Overrides(perturb=0.3, delay=50.0, loss=0.1)
    spec = RunSpec(scene=str(tiny_yaml), overrides=lossy_overrides)
    lossy = run_one(spec, 0)
    assert plain.ok and lossy.ok
    assert lossy.min_inter_agent_distance != plain.min_inter_agent_distance
    (batched,) = run_batch(spec, [0])
    assert batched.min_inter_agent_distance == lossy.min_inter_agent_distance


def test_a_silent_leader_is_dead_reckoned_at_its_velocity_beyond_the_horizon() -> None:
    """The leader accelerates at 0.2 m/s^2 along x from rest and fails at 1 s: its last
    message, of t0 = 0.99 s (out from 1 s on), says x = 0.1 t0^2, v = 0.2 t0; it is
    extrapolated by its acceleration for LEADER_HORIZON = 0.5 s (v1 = v + 0.1 m/s), at v1
    after: 10 s later every follower's reference moves at v1 with no acceleration, its
    slot where that leader would be (the offsets added)."""
    from mjswarm.planning.networked import LEADER_HORIZON

    assert LEADER_HORIZON == 0.5
    form = Formation.from_offsets(OFFSETS, leader=0, drone_radius=0.2)
    settings = network_settings({"events": [{"time": 1.0, "drone": 0, "kind": "fail"}]})
    law = NetworkedConsensus(form, network=Network(settings, 6, dim=MESSAGE_DIM))
    dt, acc = 0.01, np.array([0.2, 0.0, 0.0])
    law.reset(OFFSETS, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0, dt=dt)
    for k in range(1, 1101):
        t = k * dt
        pos, vel, a = law.step(
            np.array([0.1 * t * t, 0, 0]), t * acc, leader_acc=acc, leader_jerk=np.zeros(3),
            leader_yaw=0.0, leader_yaw_rate=0.0, dt=dt, time=t,
        )  # fmt: skip
    t, t0 = 11.0, 0.99
    v1 = 0.2 * t0 + 0.2 * 0.5
    x_slot = 0.1 * t0**2 + 0.2 * t0 * 0.5 + 0.5 * 0.2 * 0.5**2 + v1 * (t - t0 - 0.5)
    np.testing.assert_allclose(vel[1:], np.tile([v1, 0.0, 0.0], (5, 1)), atol=1e-9)
    np.testing.assert_allclose(a[1:], 0.0, atol=1e-9)
    np.testing.assert_allclose(pos[1:], OFFSETS[1:] + [x_slot, 0.0, 0.0], atol=1e-9)


def test_a_reset_starts_the_network_over(tiny_yaml: Path) -> None:
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    prep = prepare(tiny_yaml, delay=50.0, loss=0.3)
    sim = Simulation(prep)
    assert isinstance(sim.planner.consensus, NetworkedConsensus)  # type: ignore[attr-defined]
    runs = []
    for _ in range(2):
        rec = Recorder.for_scene(prep, duration=1.0)
        sim.run(1.0, [rec])
        runs.append(rec.recording().arrays["ref_pos"])
        sim.reset()
    np.testing.assert_array_equal(runs[0], runs[1])
