"""The guided planner and the baselines over the network (docs/network.md, "Other planners").

The ideal network flies today's trajectories bit for bit; the guided followers' view of
the leader lags by a constant delay exactly as the delay says; the guided planner flies
square_static through 100 ms of delay and 10 % loss with no contact, where the same
mission without avoidance collides.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from mjswarm.cli.main import main
from mjswarm.network import network_settings

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.yaml"


def _sim(planner: str, network: dict | None, *, consensus: str = "auto"):  # type: ignore[no-untyped-def]
    """A simulation of square_static flown by ``planner`` (its followers' law forced
    by ``consensus``) over ``network``."""
    from mjswarm.experiments.runs import prepare
    from mjswarm.planning import PLANNERS, paper_settings
    from mjswarm.sim.simulation import Simulation

    prep = prepare(SQUARE, planner=planner)
    if network is not None:
        mission = dataclasses.replace(prep.mission, network=network_settings(network))
        prep = dataclasses.replace(prep, mission=mission)
    sim = Simulation(prep)
    if consensus != "auto":
        import mjswarm.planning as planning

        real = planning.paper_settings
        forced = dataclasses.replace(paper_settings(prep.mission), consensus=consensus)
        planning.paper_settings = lambda mission: forced  # type: ignore[assignment]
        try:
            sim.planner = PLANNERS.get(planner).build(prep.mission, sim.airframe, sim.dt_control)
        finally:
            planning.paper_settings = real
    sim.prep = prep  # type: ignore[attr-defined]
    return sim


def _fly(sim, duration: float) -> dict[str, np.ndarray]:  # type: ignore[no-untyped-def]
    from mjswarm.io.record import Recorder

    sim.reset()
    rec = Recorder.for_scene(sim.prep, duration=duration)
    sim.run(duration, [rec])
    return rec.recording().arrays


@pytest.mark.parametrize("planner", ["guided", "orca", "flocking"])
def test_the_ideal_network_through_the_networked_path_is_todays_flight(planner: str) -> None:
    """Every message of the same tick, on the complete graph: what each drone received
    is the truth, and the run is today's bit for bit."""
    today = _fly(_sim(planner, None), 4.0)
    sim = _sim(planner, {"graph": {"type": "complete"}}, consensus="networked")
    networked = _fly(sim, 4.0)
    assert sim.planner.network.counts().attempts.sum() > 0  # it did go through the network
    for key in ("pos", "ref_pos", "ref_vel"):
        np.testing.assert_array_equal(networked[key], today[key])
    moved = np.linalg.norm(today["pos"][-1] - today["pos"][0], axis=1)
    assert moved.min() > 1.0  # a flight, not a hover


def test_cli_delay_0_loss_0_is_todays_guided_flight_and_a_delay_is_not(tmp_path: Path) -> None:
    def fly(*extra: str) -> np.ndarray:
        out = tmp_path / f"r{len(extra)}.npz"
        rc = main(["sim", str(SQUARE), "--planner", "guided", "--duration", "3",
                   "--out", str(out), "-q", *extra])  # fmt: skip
        assert rc == 0
        with np.load(out) as f:
            return np.array(f["pos"])

    today = fly()
    np.testing.assert_array_equal(fly("--delay", "0", "--loss", "0"), today)
    assert np.abs(fly("--delay", "100", "--loss", "0.1") - today).max() > 1e-3


def test_the_followers_view_of_the_leader_lags_by_the_delay() -> None:
    """Constant 100 ms delay, no loss, messages every 10 ms tick: from 0.1 s on, each
    follower holds the leader's message sent exactly 0.1 s before, and puts the leader
    at that message's position plus 0.1 s times its velocity."""
    from mjswarm.planning.guided import GuidedPlanner

    sim = _sim("guided", {"delay": {"type": "constant", "delay": 0.1}})
    planner = sim.planner
    assert isinstance(planner, GuidedPlanner)
    sent: dict[float, np.ndarray] = {}
    heard: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    sim.reset()
    received = planner._received
    assert received is not None
    exchange = received.exchange

    def spy(time: float, states: np.ndarray, positions: np.ndarray):  # type: ignore[no-untyped-def]
        held, age = exchange(time, states, positions)
        sent[round(time, 6)] = states[planner.leader].copy()
        heard[round(time, 6)] = (held[:, planner.leader].copy(), age[:, planner.leader].copy())
        return held, age

    received.exchange = spy  # type: ignore[method-assign]
    hear = planner._hear
    views: dict[float, np.ndarray] = {}

    def hear_spy(state, world, yaw, yaw_rate, arrived):  # type: ignore[no-untyped-def]
        out = hear(state, world, yaw, yaw_rate, arrived)
        assert out is not None
        views[round(world.time, 6)] = out.pos.copy()
        return out

    planner._hear = hear_spy  # type: ignore[method-assign]
    sim.run(3.0)
    followers = [i for i in range(planner.n) if i != planner.leader]
    times = sorted(sent)
    assert len(times) >= 299
    checked = 0
    for t in times:
        if t < 0.1 + 1e-9:
            continue
        before = round(t - 0.1, 6)
        msg = sent[before]
        held, age = heard[t]
        for i in followers:
            np.testing.assert_array_equal(held[i], msg)
            assert age[i] == pytest.approx(0.1, abs=1e-9)
            want = msg[:3] + 0.1 * msg[3:6]
            np.testing.assert_allclose(views[t][i], want, rtol=0.0, atol=1e-12)
        checked += 1
    assert checked >= 280
    # the leader moved: a lag of 0.1 s is a real offset (its speed times 0.1 s)
    last = sent[times[-1]]
    assert np.linalg.norm(last[3:6]) > 0.5


@pytest.mark.slow
def test_guided_flies_square_static_through_delay_and_loss_without_contact(tmp_path: Path) -> None:
    def run(*extra: str) -> tuple[dict, np.ndarray]:
        out, met = tmp_path / f"r{len(extra)}.npz", tmp_path / f"m{len(extra)}.json"
        rc = main(["sim", str(SQUARE), "--delay", "100", "--loss", "0.1", "--out", str(out),
                   "--metrics", str(met), "-q", *extra])  # fmt: skip
        assert rc == 0
        with np.load(out) as f:
            pos = np.array(f["pos"])
        return json.loads(met.read_text()), pos

    guided, pos = run("--planner", "guided")
    assert guided["success"]
    assert guided["collisions"]["total"] == 0
    assert guided["network"]["delivery_ratio"] == pytest.approx(0.9, abs=0.01)
    assert guided["network"]["age"]["median"] == pytest.approx(0.1, abs=1e-6)
    # the closest two drones came, from the recording: apart by more than two radii
    radius = guided["drone_radius"]
    assert 0.05 < radius < 1.0
    gap = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
    gap[:, np.arange(4), np.arange(4)] = np.inf
    assert np.nanmin(gap) > 2.0 * radius
    # the same run without its avoidance (no safety filter, no field) collides
    bare, _ = run("--planner", "guided", "--safety", "off", "--apf", "off")
    assert bare["collisions"]["drone_drone_by_contact"] > 0


@pytest.mark.parametrize("planner", ["guided", "orca", "flocking"])
@pytest.mark.parametrize(
    ("network", "names"),
    [
        ({"events": [{"time": 1.0, "drone": 0, "kind": "leave"}]}, "network.events"),
        ({"events": [{"time": 1.0, "drone": 2, "kind": "join"}]}, "network.events"),
    ],
)
def test_what_these_planners_do_not_fly_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], planner: str, network: dict, names: str
) -> None:
    import yaml

    mission = yaml.safe_load((ROOT / "tests" / "data" / "tiny.yaml").read_text())
    mission["network"] = network
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(mission))
    assert main(["sim", str(bad), "--planner", planner, "--duration", "0.1", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert names in err[0] and planner in err[0]


@pytest.mark.parametrize("planner", ["guided", "orca", "flocking"])
def test_elect_is_flown(tmp_path: Path, planner: str) -> None:
    """``leader_loss: {policy: elect}`` flies (the elections themselves:
    tests/test_leader_loss_planners.py)."""
    import yaml

    mission = yaml.safe_load((ROOT / "tests" / "data" / "tiny.yaml").read_text())
    mission["network"] = {
        "delay": {"type": "constant", "delay": 0.05},
        "leader_loss": {"policy": "elect"},
    }
    path = tmp_path / "elect.yaml"
    path.write_text(yaml.safe_dump(mission))
    out = tmp_path / "m.json"
    argv = ["sim", str(path), "--planner", planner, "--duration", "0.5", "-q"]
    assert main([*argv, "--metrics", str(out)]) == 0
    assert json.loads(out.read_text())["duration"] == pytest.approx(0.5, abs=0.02)
