"""The environments' observations of the other drones come from the messages received.

Three drones 2 m apart fly random velocity actions at 50 Hz (two control ticks a step,
100 Hz). Over a network that is not ideal each drone observes the others as it holds them:
the newest message of each (position and velocity as sent), its position predicted to now
at its velocity by its age (:func:`mjswarm.planning.received.predict`, 0.5 s at most); a
drone never received is not observed. The expected rows are worked out here from the
recorded trajectory (a row at every control tick) with plain NumPy; the ideal network
keeps today's observations bit for bit.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import mjswarm
from mjswarm.envs.core import SwarmCore, rerun_episode
from mjswarm.errors import ConfigError
from mjswarm.experiments.overrides import Overrides
from mjswarm.vehicle.physics import physics_settings

DT = 0.01  # control period [s]
HORIZON = 0.5  # the predictor's longest extrapolation [s]
NEIGH = slice(15, 29)  # two neighbours of 7 numbers


def _scene(
    network: dict[str, Any] | None = None, obstacles: list[dict[str, Any]] | None = None
) -> mjswarm.Scene:
    mission: dict[str, Any] = {
        "name": "probe",
        "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 10]},
        "drones": {"start": [[0, 0, 2], [2, 0, 2], [0, 2, 2]]},
        "formation": {"offsets": [[0, 0, 0], [2, 0, 0], [0, 2, 0]]},
        "leader": {"path": "hover"},
        "controller": {"type": "mpc"},
        "apf": {"field": "off"},
    }
    if network is not None:
        mission["network"] = network
    if obstacles is not None:
        mission["obstacles"] = obstacles
    return mjswarm.build_scene(mjswarm.mission_from_dict(mission))


def _core(network: dict[str, Any] | None = None, **options: Any) -> SwarmCore:
    options.setdefault("action", "velocity")
    return SwarmCore(_scene(network), neighbours=2, record=True, **options)


def _episode(core: SwarmCore, steps: int, *, seed: int = 3) -> np.ndarray:
    """``(steps + 1, 3, D)`` observations of a seeded random policy, from the reset on."""
    rng = np.random.default_rng(seed)
    out = [core.reset(np.random.default_rng(seed), seed=seed)]
    for _ in range(steps):
        out.append(core.step(rng.uniform(-0.6, 0.6, (3, 3)))[0])
    return np.stack(out)


def _matrix(q: np.ndarray) -> np.ndarray:
    """``world_R_body`` of a wxyz unit quaternion."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _expected(rec: Any, row: int, i: int, held: dict[int, tuple[int, float]]) -> np.ndarray:
    """Drone i's neighbours' part at recorded ``row``: each drone j of ``held`` as of the
    row ``held[j][0]`` (its message), aged ``held[j][1]`` seconds, nearest first (``rec`` a
    recording, or a mapping of ``pos``, ``vel``, ``quat``)."""
    a = rec.arrays if hasattr(rec, "arrays") else rec
    pos, vel, quat = a["pos"], a["vel"], a["quat"]
    rot = _matrix(quat[row, i])
    rows = []
    for j, (sent, age) in held.items():
        p = pos[sent, j] + vel[sent, j] * min(age, HORIZON)
        rel = p - pos[row, i]
        rows.append((rel @ rel, j, np.concatenate([rel @ rot, (vel[sent, j] - vel[row, i]) @ rot])))
    rows.sort(key=lambda r: (r[0], r[1]))
    out = np.zeros(14)
    for m, (_, _, v) in enumerate(rows[:2]):
        out[7 * m : 7 * m + 6] = v
        out[7 * m + 6] = 1.0
    return out


def test_an_ideal_network_section_keeps_todays_observations() -> None:
    today = _episode(_core(), 40)
    ideal = _core({"delay": {"type": "constant", "delay": 0.0}, "graph": {"type": "chain"}})
    assert ideal.received is None  # the ideal network: the states as they are
    np.testing.assert_array_equal(_episode(ideal, 40), today)
    # through the messages of the ideal network on the complete graph: the same, bit for bit
    on = _core({"graph": {"type": "complete"}}, messages="on")
    assert on.received is not None
    np.testing.assert_array_equal(_episode(on, 40), today)


def test_a_constant_delay_shows_each_drone_as_it_was_the_delay_before() -> None:
    delay = 0.05  # 5 control ticks
    core = _core({"delay": {"type": "constant", "delay": delay}, "graph": {"type": "complete"}})
    obs = _episode(core, 30)
    rec = core.recording()
    time = rec.arrays["time"]
    lag = int(round(delay / DT))
    for step in range(obs.shape[0]):
        row = 2 * step  # two control ticks a step, a recorded row each
        assert time[row] == pytest.approx(step * 2 * DT, abs=1e-12)
        for i in range(3):
            got = obs[step, i, NEIGH]
            if row < lag:  # nothing arrived yet: no neighbour observed
                np.testing.assert_array_equal(got, np.zeros(14))
                continue
            held = {j: (row - lag, delay) for j in range(3) if j != i}
            np.testing.assert_allclose(got, _expected(rec, row, i, held), rtol=0, atol=1e-9)
    # the delayed view is not the present one
    assert np.abs(obs[-1, :, NEIGH] - _episode(_core(), 30)[-1, :, NEIGH]).max() > 1e-3


def test_a_formation_slot_is_about_the_leader_as_it_was_the_delay_before() -> None:
    delay = 0.05
    core = _core({"delay": {"type": "constant", "delay": delay}}, task="formation")
    obs = _episode(core, 20)
    a = core.recording().arrays
    pos, vel, quat = a["pos"], a["vel"], a["quat"]
    offsets = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0]], dtype=float)
    lag = int(round(delay / DT))
    for step in range(obs.shape[0]):
        row = 2 * step
        for i in (1, 2):
            if row < lag:  # nothing of the leader yet: about its start in the mission, at rest
                lead, lead_vel, yaw = np.array([0.0, 0.0, 2.0]), np.zeros(3), 0.0
            else:
                sent = row - lag
                lead = pos[sent, 0] + delay * vel[sent, 0]
                lead_vel = vel[sent, 0]
                w, x, y, z = quat[sent, 0]
                yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            c, s = np.cos(yaw), np.sin(yaw)
            slot = lead + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ offsets[i]
            rot = _matrix(quat[row, i])
            want = np.concatenate([(slot - pos[row, i]) @ rot, (lead_vel - vel[row, i]) @ rot])
            np.testing.assert_allclose(obs[step, i, 9:15], want, rtol=0, atol=1e-9)


def test_a_link_that_stops_delivering_holds_its_last_message() -> None:
    # from 0.5 s on drone 0 no longer listens to drone 1 (everything else as before)
    cut = 0.5
    rest = [[i, j] for i in range(3) for j in range(3) if i != j and (i, j) != (0, 1)]
    network = {
        "switching": {
            "type": "scheduled",
            "graphs": [{"type": "complete"}, {"type": "edges", "edges": rest}],
            "times": [0.0, cut],
        }
    }
    core = _core(network)
    assert core.received is not None  # a switching graph goes through the messages
    obs = _episode(core, 60)  # 1.2 s: the last message of drone 1 ages past the horizon
    rec = core.recording()
    last = int(round(cut / DT)) - 1  # the last exchange on the complete graph
    for step in range(obs.shape[0]):
        row = 2 * step
        held = {1: (min(row, last), (row - min(row, last)) * DT), 2: (row, 0.0)}
        want = _expected(rec, row, 0, held)
        np.testing.assert_allclose(obs[step, 0, NEIGH], want, rtol=0, atol=1e-9)
    # past the horizon drone 1 stays where its last message put it, 0.5 s on at its velocity
    a = rec.arrays
    frozen = a["pos"][last, 1] + HORIZON * a["vel"][last, 1]
    assert np.linalg.norm(a["pos"][-1, 1] - frozen) > 0.05  # it flew elsewhere meanwhile


def test_a_drone_never_received_is_not_observed() -> None:
    core = _core({"loss": {"type": "bernoulli", "probability": 1.0}})
    obs = _episode(core, 20)
    np.testing.assert_array_equal(obs[:, :, NEIGH], 0.0)  # no neighbour, flag 0
    # by the command line's overrides too: --loss 1 over a mission without a network
    over = SwarmCore(_scene(), overrides=Overrides(loss=1.0), neighbours=2, action="velocity")
    np.testing.assert_array_equal(_episode(over, 5)[:, :, NEIGH], 0.0)
    # and the truth on request, whatever the network
    off = _core({"loss": {"type": "bernoulli", "probability": 1.0}}, messages="off")
    np.testing.assert_array_equal(_episode(off, 20), _episode(_core(), 20))


def test_the_chain_graph_shows_only_the_drones_listened_to() -> None:
    # the paper's chain of three: the followers listen to the leader and to each other, the
    # leader to nobody; over a 10 ms delay each follower holds both others, the leader none
    core = _core({"delay": {"type": "constant", "delay": 0.01}})
    obs = _episode(core, 10)
    adjacency = core.received.network.adjacency  # type: ignore[union-attr]
    np.testing.assert_array_equal(adjacency, [[0, 0, 0], [1, 0, 1], [1, 1, 0]])
    assert (obs[1:, 1:, 15 + 6] == 1.0).all() and (obs[1:, 1:, 22 + 6] == 1.0).all()
    np.testing.assert_array_equal(obs[:, 0, NEIGH], 0.0)


def test_the_same_seed_gives_the_same_observations() -> None:
    network = {
        "delay": {"type": "exponential", "minimum": 0.005, "mean": 0.04},
        "loss": {"type": "bernoulli", "probability": 0.3},
        "graph": {"type": "complete"},
    }
    core = _core(network)
    first = _episode(core, 30, seed=5)
    np.testing.assert_array_equal(_episode(core, 30, seed=5), first)  # again, same env
    np.testing.assert_array_equal(_episode(_core(network), 30, seed=5), first)  # another env
    assert not np.array_equal(_episode(core, 30, seed=6)[:, :, NEIGH], first[:, :, NEIGH])


def test_a_recorded_episode_over_the_network_flies_again_bit_for_bit() -> None:
    network = {
        "delay": {"type": "exponential", "minimum": 0.005, "mean": 0.04},
        "loss": {"type": "bernoulli", "probability": 0.3},
    }
    core = _core(network)
    _episode(core, 25)
    rec = core.recording()
    assert rec.meta["env"]["messages"] == "auto"
    again = rerun_episode(rec)
    assert set(again.arrays) == set(rec.arrays)
    for key, value in rec.arrays.items():
        np.testing.assert_array_equal(again.arrays[key], value, err_msg=key)


@pytest.mark.parametrize(
    ("network", "options", "message"),
    [
        (None, {"messages": "sometimes"}, "messages: unknown mode 'sometimes'; valid: auto"),
    ],
)
def test_bad_message_settings_are_one_line(
    network: dict[str, Any] | None, options: dict[str, Any], message: str
) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        _core(network, **options)
    assert "\n" not in str(err.value)


def test_a_wall_hides_a_drone_from_the_one_behind_it() -> None:
    """With ``line_of_sight`` a wall across the segment between drones 0 (0, 0) and 2 (0, 2)
    (x in [-0.3, 0.3] m at y = 1 m) cuts their link both ways; the others pass beside it
    (0 - 1 along y = 0, 1 - 2 across y = 1 at x = 1 m). Drone 0 observes drone 1 alone,
    drone 1 both."""
    wall = {"shape": "box", "half_size": [0.3, 0.05, 1.0], "pos": [0.0, 1.0, 2.0]}
    network = {"line_of_sight": True, "graph": {"type": "complete"}}
    core = SwarmCore(_scene(network, [wall]), neighbours=2, action="velocity")
    obs = _episode(core, 20)
    assert core.received is not None and core.received.network is not None
    counts = core.received.network.counts()
    cut = np.zeros((3, 3), dtype=bool)
    cut[0, 2] = cut[2, 0] = True
    assert_array_equal(counts.blocked[cut], counts.attempts[cut])
    exchanges = 1 + 2 * 20  # at the reset and after each control tick (two a step)
    assert (counts.attempts[~np.eye(3, dtype=bool)] == exchanges).all()
    assert_array_equal(counts.blocked[cut], np.full(2, exchanges))
    assert (counts.blocked[~cut] == 0).all()
    flags = obs[:, :, [NEIGH.start + 6, NEIGH.start + 13]]  # each neighbour slot: observed
    assert_array_equal(flags[:, 0], np.tile([1.0, 0.0], (obs.shape[0], 1)))
    assert_array_equal(flags[:, 1], np.ones((obs.shape[0], 2)))
    assert_array_equal(flags[:, 2], np.tile([1.0, 0.0], (obs.shape[0], 1)))


def test_with_sensors_each_drone_sends_its_estimate() -> None:
    """With the default (noisy) sensors a drone sends what it knows of itself, its estimate:
    the neighbours are the recorded estimates of the delay before, predicted, seen from the
    observer's own estimate (its position and attitude)."""
    delay = 0.03
    scene = _scene({"delay": {"type": "constant", "delay": delay}, "graph": {"type": "complete"}})
    mission = dataclasses.replace(scene.mission, physics=physics_settings("ideal", sensors={}))
    core = SwarmCore(
        dataclasses.replace(scene, mission=mission), neighbours=2, action="velocity",
        record=True,
    )  # fmt: skip
    obs = _episode(core, 15)
    a = core.recording().arrays
    est = {"pos": a["est_pos"], "vel": a["est_vel"], "quat": a["est_quat"]}
    assert np.abs(est["pos"] - a["pos"]).max() > 1e-4  # the estimate is not the truth
    lag = int(round(delay / DT))
    for step in range(2, obs.shape[0]):
        row = 2 * step
        for i in range(3):
            held = {j: (row - lag, delay) for j in range(3) if j != i}
            want = _expected(est, row, i, held)
            np.testing.assert_allclose(obs[step, i, NEIGH], want, rtol=0, atol=1e-9)
