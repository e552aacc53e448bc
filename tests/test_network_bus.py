"""The message bus against a brute-force oracle; the graph's version in the consensus.

The bus (compiled, :mod:`mjswarm.kernels.bus`) keeps every exchange's messages as one batch
sorted by arrival and grows as needed.  The oracle here keeps a plain list of every message
ever sent with its arrival time and hands over, at each exchange, those due since the last:
the same messages, in arrival order, and the inbox the newest of each link.
"""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_array_equal

from mjswarm.network import (
    GraphSettings,
    MemberEvent,
    Network,
    NetworkSettings,
    SwitchingSettings,
    complete,
)
from mjswarm.network.links import ConstantDelay, ExponentialDelay
from mjswarm.planning.formation import Formation
from mjswarm.planning.networked import MESSAGE_DIM, NetworkedConsensus

DT = 0.01


def _states(n: int, k: int) -> np.ndarray:
    """(N, 2): (drone, tick), telling sender and time apart."""
    return np.stack([np.arange(n, dtype=float), np.full(n, float(k))], axis=1)


def test_delivery_equals_a_list_of_every_message_sent() -> None:
    # 7 drones, complete graph (42 links), exponential delays of mean 80 ms with a 200 ms
    # tail: messages of many exchanges arrive together (batches merged), hundreds are in
    # flight at once (the bus grows past its first 64 slots)
    n, minimum, mean = 7, 0.005, 0.08
    settings = NetworkSettings(
        delay=ExponentialDelay(minimum=minimum, mean=mean), graph=GraphSettings(type="complete")
    )
    net = Network(settings, n, dim=2, seed=11)
    # the delay model's own generator (the first of the network's six), drawn alike
    rng = np.random.default_rng(np.random.SeedSequence(11).spawn(6)[0])
    recv, send = np.nonzero(complete(n))
    flight: list[tuple[float, float, int, int, int]] = []  # arrival, stamp, recv, send, k
    held = np.full((n, n), -np.inf)
    most = 0
    for k in range(300):
        t = DT * k
        delays = minimum + (mean - minimum) * rng.standard_exponential(recv.size)
        flight += [(t + float(d), t, int(i), int(j), k) for d, i, j in zip(delays, recv, send)]
        inbox = net.exchange(t, _states(n, k))
        due = sorted(m for m in flight if m[0] <= t + 1e-9)
        flight = [m for m in flight if m[0] > t + 1e-9]
        most = max(most, len(flight))
        d = net.last_delivery
        assert d is not None
        assert_array_equal(d.arrival, [m[0] for m in due])
        assert_array_equal(d.stamp, [m[1] for m in due])
        assert_array_equal(d.receiver, [m[2] for m in due])
        assert_array_equal(d.sender, [m[3] for m in due])
        assert_array_equal(d.state[:, 1], [m[4] for m in due])
        for m in due:
            held[m[2], m[3]] = max(held[m[2], m[3]], m[1])
        assert_array_equal(inbox.stamp, held)
        assert net.bus.pending == len(flight)
    assert most > 256  # the pool grew three times from its first 64 slots


def test_a_constant_delay_delivers_the_exchange_of_its_age() -> None:
    # 250 ms at 100 Hz: each exchange hands over exactly the messages of 25 exchanges ago
    n = 9
    settings = NetworkSettings(
        delay=ConstantDelay(delay=0.25), graph=GraphSettings(type="complete")
    )
    net = Network(settings, n, dim=2)
    links = n * (n - 1)
    for k in range(80):
        inbox = net.exchange(DT * k, _states(n, k))
        d = net.last_delivery
        assert d is not None
        if k < 25:
            assert len(d) == 0 and not inbox.received.any()
        else:
            assert len(d) == links
            assert_array_equal(d.state[:, 1], k - 25)
            assert_array_equal(inbox.state[:, :, 1][complete(n) > 0], k - 25)
        assert net.bus.pending == links * min(k + 1, 25)


def test_graph_version_changes_where_the_graph_in_force_does() -> None:
    settings = NetworkSettings(
        switching=SwitchingSettings(
            type="scheduled",
            graphs=(GraphSettings(type="chain"), GraphSettings(type="complete")),
            times=(0.0, 0.5),
        ),
        events=(MemberEvent(time=0.8, drone=3, kind="leave"),),
    )
    net = Network(settings, 5, dim=2)
    versions = []
    for k in range(100):
        net.exchange(DT * k, _states(5, k))
        versions.append(net.graph_version)
    v = np.array(versions)
    # one value up to the switch, another to the departure, a third after
    assert len(set(v[:50])) == 1 and len(set(v[50:80])) == 1 and len(set(v[80:])) == 1
    assert v[0] != v[50] != v[80]


def test_the_followers_weigh_the_graph_in_force_after_a_switch() -> None:
    # followers off their slots, the chain until 1 s, then the complete graph: the same
    # references as on the chain alone until the switch, other ones after, and the pairs
    # weighed then are the complete graph's (every follower, every other follower)
    n = 5
    offsets = np.zeros((n, 3))
    offsets[:, 0] = -2.0 * np.arange(n)
    form = Formation.from_offsets(offsets, leader=0, drone_radius=0.2)
    chain_only = NetworkSettings()
    switching = NetworkSettings(
        switching=SwitchingSettings(
            type="scheduled",
            graphs=(GraphSettings(type="chain"), GraphSettings(type="complete")),
            times=(0.0, 1.0),
        )
    )
    start = offsets + np.array([0.5, -0.3, 0.2]) * np.arange(n)[:, None]
    refs = []
    laws = []
    for settings in (chain_only, switching):
        law = NetworkedConsensus(form, network=Network(settings, n, dim=MESSAGE_DIM))
        law.reset(start, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0, dt=DT)
        out = []
        for k in range(1, 151):
            t = DT * k
            p, _, _ = law.step(np.array([t, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]),
                               leader_acc=np.zeros(3), leader_jerk=np.zeros(3), leader_yaw=0.0,
                               leader_yaw_rate=0.0, dt=DT, time=t)  # fmt: skip
            out.append(p)
        refs.append(np.array(out))
        laws.append(law)
    assert_array_equal(refs[0][:99], refs[1][:99])  # steps at 0.01 ... 0.99 s
    assert np.abs(refs[0][100:] - refs[1][100:]).max() > 1e-6
    pf, pj, pw, d, _ = laws[1]._pairs(DT)
    fol = form.followers
    want = [(f, j) for f in range(fol.size) for j in range(n) if j not in (0, fol[f])]
    assert_array_equal(np.column_stack([pf, pj]), want)
    assert_array_equal(pw, 1.0)
    assert_array_equal(d, n - 1)


def test_batches_are_merged_by_arrival_the_older_first_where_equal() -> None:
    # the delivery's merge of sorted batches against a stable sort of them all, with many
    # equal arrival times (a tick's twentieths)
    from mjswarm.kernels.bus import _merge

    rng = np.random.default_rng(1)
    for runs in (2, 3, 47):
        per = rng.integers(1, 50, runs)
        arrival = np.round(rng.random(int(per.sum())) * 20) / 20
        ends = np.cumsum(per)
        slots = np.concatenate(
            [
                np.arange(a, b)[np.argsort(arrival[a:b], kind="stable")]
                for a, b in zip(ends - per, ends)
            ]
        )
        merged = slots.copy()
        _merge(merged, merged.size, ends, arrival)
        assert_array_equal(merged, slots[np.argsort(arrival[slots], kind="stable")])
