"""The network library against its definitions (mjswarm.network).

Statistical tests draw enough messages that their tolerance, four standard errors of the
quantity tested (stated at each), is small against the effect it would miss; the draws are
seeded, so each test gives the same numbers every run.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mjswarm.errors import ConfigError
from mjswarm.network import (
    GraphSettings,
    LineOfSight,
    MemberEvent,
    Network,
    NetworkSettings,
    SwitchingSettings,
    algebraic_connectivity,
    chain,
    complete,
    from_edges,
    network_settings,
    range_graph,
    spectral_radius,
)
from mjswarm.network.graphs import MarkovGraphs, Membership, ScheduledGraphs
from mjswarm.network.links import (
    BernoulliLoss,
    ConstantDelay,
    DiskRange,
    ExponentialDelay,
    GilbertElliottDelay,
    GilbertElliottLoss,
    LogDistanceRange,
    UniformDelay,
)
from mjswarm.planning.consensus import default_adjacency


def _states(n: int, k: int) -> np.ndarray:
    """A state per drone that tells sender and time apart: (N, 2) = (drone, tick)."""
    return np.stack([np.arange(n, dtype=float), np.full(n, float(k))], axis=1)


# ---------------------------------------------------------------------------- ideal


@pytest.mark.parametrize("graph", ["chain", "complete"])
def test_ideal_network_delivers_everything_at_once(graph: str) -> None:
    n = 7
    settings = NetworkSettings(graph=GraphSettings(type=graph))
    assert settings.ideal
    adj = chain(n) if graph == "chain" else complete(n)
    net = Network(settings, n, dim=2)
    for k in range(5):
        t = 0.01 * k
        inbox = net.exchange(t, _states(n, k))
        listens = adj > 0
        assert_array_equal(inbox.received, listens)
        # every neighbour's state of this very tick, age 0
        assert_array_equal(inbox.state[listens], _states(n, k)[np.nonzero(listens)[1]])
        assert_array_equal(inbox.age(t)[listens], 0.0)
        assert net.bus.pending == 0
    c = net.counts()
    assert_array_equal(c.attempts, 5 * listens)
    assert_array_equal(c.delivered, 5 * listens)


def test_ideal_shortcut_equals_the_general_path() -> None:
    # the ideal network writes the inbox without the bus; zero-width uniform delays take
    # the general path (draws, bus) to the same inbox and the same deliveries
    n = 6
    rng = np.random.default_rng(0)
    fast = Network(NetworkSettings(), n, dim=3)
    slow = Network(NetworkSettings(delay=UniformDelay(low=0.0, high=0.0)), n, dim=3)
    assert fast.settings.ideal and not slow.settings.ideal
    for k in range(5):
        x = rng.normal(size=(n, 3))
        a, b = fast.exchange(0.01 * k, x), slow.exchange(0.01 * k, x)
        assert_array_equal(a.state, b.state)
        assert_array_equal(a.stamp, b.stamp)
        da, db = fast.last_delivery, slow.last_delivery
        assert da is not None and db is not None
        order_a = np.lexsort((da.sender, da.receiver))
        order_b = np.lexsort((db.sender, db.receiver))
        for f in ("stamp", "sender", "receiver", "arrival", "state", "fresh"):
            assert_array_equal(getattr(da, f)[order_a], getattr(db, f)[order_b])
    assert_array_equal(fast.counts().delivered, slow.counts().delivered)


def test_chain_is_the_planners_default_graph() -> None:
    # hand-written: 4 drones, leader 1: followers 0, 2, 3 each see 1; chain 0-2-3
    want = np.zeros((4, 4))
    want[[0, 2, 3], 1] = 1
    want[0, 2] = want[2, 0] = want[2, 3] = want[3, 2] = 1
    assert_array_equal(chain(4, leader=1), want)
    assert_array_equal(default_adjacency(4, leader=1), want)


# ---------------------------------------------------------------------------- seeds


def _run(seed: int) -> list[tuple[np.ndarray, ...]]:
    settings = NetworkSettings(
        delay=ExponentialDelay(minimum=0.005, mean=0.03),
        loss=BernoulliLoss(probability=0.2),
        duplicate=0.1,
        duplicate_delay=0.002,
        graph=GraphSettings(type="complete"),
    )
    n = 5
    net = Network(settings, n, dim=2, seed=seed)
    out: list[tuple[np.ndarray, ...]] = []
    for k in range(60):
        net.exchange(0.01 * k, _states(n, k))
        d = net.last_delivery
        assert d is not None
        out.append((d.stamp, d.sender, d.receiver, d.arrival, d.state))
    return out


def test_same_seed_same_messages_other_seed_other_messages() -> None:
    a, b, c = _run(3), _run(3), _run(4)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            assert_array_equal(u, v)
    flat = [np.concatenate([m[3] for m in run]) for run in (a, c)]
    assert flat[0].shape != flat[1].shape or not np.array_equal(flat[0], flat[1])


# ---------------------------------------------------------------------------- loss


def test_independent_loss_ratio() -> None:
    # complete graph of 20: 380 links x 400 exchanges = 152,000 messages; binomial
    # standard error sqrt(p (1 - p) / M) = 0.00118, tolerance 4 SE
    p = 0.3
    n, steps = 20, 400
    net = Network(
        NetworkSettings(loss=BernoulliLoss(probability=p), graph=GraphSettings(type="complete")),
        n,
        dim=1,
        seed=1,
    )
    for k in range(steps):
        net.exchange(0.01 * k, np.zeros((n, 1)))
    c = net.counts()
    m = c.attempts.sum()
    assert m == n * (n - 1) * steps
    se = math.sqrt(p * (1 - p) / m)
    assert abs(c.delivered.sum() / m - (1 - p)) < 4 * se
    assert_array_equal(c.lost + c.delivered, c.attempts)


def _markov_se(pi: float, p_gb: float, p_bg: float, m: int) -> float:
    """Standard error of a mean of M indicators of a stationary two-state chain's state.

    The binomial one, sqrt(pi (1 - pi) / M), times sqrt((1 + rho) / (1 - rho)), rho =
    1 - p_gb - p_bg the chain's lag-one correlation (its lag-k one is rho^k); for an
    indicator drawn per state with other probabilities it is an upper bound.
    """
    rho = 1.0 - p_gb - p_bg
    return math.sqrt(pi * (1 - pi) / m * (1 + rho) / (1 - rho))


def _runs(flags: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in each row of ``flags`` (links, steps), those cut by
    the window's ends left out."""
    lengths = []
    for row in np.diff(flags.astype(np.int8), axis=1):
        starts, ends = np.flatnonzero(row == 1), np.flatnonzero(row == -1)
        ends = ends[ends > starts[0]] if starts.size else ends[:0]
        k = min(starts.size, ends.size)
        lengths.append(ends[:k] - starts[:k])
    return np.concatenate(lengths)


def test_gilbert_elliott_delivery_ratio_and_burst_length() -> None:
    # Gilbert's model: lost exactly in the bad state.  pi_bad = 0.05 / 0.3 = 1/6, so the
    # delivery ratio is 5/6; a burst of losses is a bad spell, geometric with mean
    # 1 / p_bad_good = 4 and variance (1 - r) / r^2 = 12 messages.
    p_gb, p_bg = 0.05, 0.25
    n, steps = 30, 600  # 870 links x 600 = 522,000 messages
    net = Network(
        NetworkSettings(
            loss=GilbertElliottLoss(p_good_bad=p_gb, p_bad_good=p_bg),
            graph=GraphSettings(type="complete"),
        ),
        n,
        dim=1,
        seed=2,
    )
    got = np.zeros((steps, n, n), dtype=bool)  # delivered at step k on link (i, j)
    for k in range(steps):
        inbox = net.exchange(float(k), np.zeros((n, 1)))
        got[k] = inbox.stamp == float(k)
    off = ~np.eye(n, dtype=bool)
    seq = got[:, off]  # (steps, links)
    m = seq.size
    pi_bad = p_gb / (p_gb + p_bg)
    assert abs(seq.mean() - (1 - pi_bad)) < 4 * _markov_se(pi_bad, p_gb, p_bg, m)
    # bursts: runs of losses, those cut by the window's ends left out
    runs = _runs(~seq.T)  # bursts of losses on each link
    se = math.sqrt((1 - p_bg) / p_bg**2 / runs.size)
    assert runs.size > 20_000  # expected M pi_good p_good_bad = 21,750
    assert abs(runs.mean() - 1 / p_bg) < 4 * se


def test_gilbert_elliott_loss_in_both_states() -> None:
    # loss 0.02 when good, 0.7 when bad: ratio 1 - (5/6 0.02 + 1/6 0.7) = 0.86667;
    # tolerance 4 x the chain-inflated binomial SE (an upper bound here)
    p_gb, p_bg = 0.05, 0.25
    model = GilbertElliottLoss(p_good_bad=p_gb, p_bad_good=p_bg, loss_good=0.02, loss_bad=0.7)
    links, steps = 2000, 400
    rng = np.random.default_rng(5)
    state = model.start(rng, links)
    idx = np.arange(links)
    lost = np.stack([model.lost(rng, state, idx) for _ in range(steps)])
    want = 1 - (5 / 6 * 0.02 + 1 / 6 * 0.7)
    pi = 1 - want
    assert abs((~lost).mean() - want) < 4 * _markov_se(pi, p_gb, p_bg, lost.size)


# ---------------------------------------------------------------------------- range


def test_disk_range_delivers_inside_never_outside() -> None:
    n, radius = 40, 8.0
    rng = np.random.default_rng(7)
    net = Network(
        NetworkSettings(range=DiskRange(radius=radius), graph=GraphSettings(type="complete")),
        n,
        dim=1,
    )
    off = ~np.eye(n, dtype=bool)
    for k in range(10):
        pos = rng.uniform(-10, 10, size=(n, 3))
        inbox = net.exchange(float(k), np.zeros((n, 1)), pos)
        dist = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        arrived = inbox.stamp == float(k)
        assert_array_equal(arrived[off], dist[off] <= radius)
        assert 0 < (dist[off] <= radius).mean() < 1  # both sides tried
    c = net.counts()
    assert_array_equal(c.out_of_range + c.delivered, c.attempts)


def test_log_distance_delivery_probability_is_the_gaussian_cdf() -> None:
    # PL(d) = 40 + 10 * 3 * log10(d / 1 m) dB, 0 dBm out, -80 dBm sensitivity, 6 dB
    # shadowing: P(received) = Phi((40 - 30 log10 d) / 6), one half at d = 21.54 m
    model = LogDistanceRange(
        tx_power_dbm=0.0,
        reference_loss_db=40.0,
        reference_distance=1.0,
        exponent=3.0,
        shadowing_db=6.0,
        sensitivity_dbm=-80.0,
    )
    rng = np.random.default_rng(11)
    samples = 40_000
    for d in (2.0, 8.0, 15.0, 21.54, 30.0, 50.0, 90.0):
        want = 0.5 * (1 + math.erf((40 - 30 * math.log10(d)) / 6 / math.sqrt(2)))
        got = model.reached(rng, np.full(samples, d)).mean()
        se = math.sqrt(max(want * (1 - want), 1e-6) / samples)
        assert abs(got - want) < 4 * se + 1e-4, (d, got, want)
    assert model.median_range() == pytest.approx(10 ** (40 / 30))


def test_log_distance_without_shadowing_is_a_sharp_cut() -> None:
    model = LogDistanceRange(shadowing_db=0.0)  # median range 501.19 m
    rng = np.random.default_rng(0)
    r = 10 ** (54 / 20)
    assert_array_equal(model.reached(rng, np.array([1.0, r * 0.999, r * 1.001])), [1, 1, 0])


# ---------------------------------------------------------------------------- line of sight

_WALL = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="obstacle0" pos="0 0 1">
      <geom name="wall" type="box" size="0.1 1 1" rgba="1 0 0 0"/>
    </body>
    <body name="other" pos="0 5 1">
      <geom name="decor" type="box" size="0.1 1 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_wall_blocks_the_message() -> None:
    model = mujoco.MjModel.from_xml_string(_WALL)
    wall = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
    sight = LineOfSight(model, obstacle_geoms=[wall])
    # 0 -> 1 crosses the wall (an invisible collision box: it blocks all the same); 2 -> 3
    # passes beside it (y = 3 > 1); 0 -> 4 ends before it; 5 -> 6 crosses "decor", which is
    # not an obstacle; 0 -> 7 passes over its top (z = 2.5 > 2)
    pos = np.array(
        [
            [-2.0, 0.0, 1.0],
            [2.0, 0.0, 1.0],
            [-2.0, 3.0, 1.0],
            [2.0, 3.0, 1.0],
            [-0.5, 0.0, 1.0],
            [-2.0, 5.0, 1.0],
            [2.0, 5.0, 1.0],
            [2.0, 0.0, 4.0],
        ]
    )
    sender = np.array([0, 1, 2, 0, 4, 5, 0, 7])
    receiver = np.array([1, 0, 3, 4, 0, 6, 7, 0])
    want = np.array([True, True, False, False, False, False, False, False])
    assert_array_equal(sight.blocked(pos, sender, receiver), want)
    nested = LineOfSight(model, obstacle_geoms=[[wall], []])  # per obstacle, as GeometryQuery
    assert_array_equal(nested.blocked(pos, sender, receiver), want)
    with pytest.raises(ConfigError, match=r"obstacle geom ids must be in 0\.\.2; got \[7\]"):
        LineOfSight(model, obstacle_geoms=[7])
    # through the network: the blocked pair never hears each other, the others do
    edges = tuple(zip(receiver.tolist(), sender.tolist()))
    settings = NetworkSettings(line_of_sight=True, graph=GraphSettings(type="edges", edges=edges))
    net = Network(settings, 8, dim=1, sight=sight)
    inbox = net.exchange(0.0, np.zeros((8, 1)), pos)
    assert_array_equal(inbox.received[receiver, sender], ~want)
    assert net.counts().blocked.sum() == 2
    with pytest.raises(ConfigError, match="line_of_sight"):
        Network(settings, 8, dim=1)


def test_line_of_sight_follows_a_moving_obstacle() -> None:
    xml = _WALL.replace(
        '<body name="obstacle0" pos="0 0 1">', '<body name="obstacle0" mocap="true" pos="0 0 1">'
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    wall = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
    sight = LineOfSight(model, obstacle_geoms=[wall])
    pos = np.array([[-2.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
    assert sight.blocked(pos, np.array([0]), np.array([1]))[0]
    data.mocap_pos[0] = [0.0, 4.0, 1.0]  # the wall slides out of the way
    sight.update(data)
    assert not sight.blocked(pos, np.array([0]), np.array([1]))[0]


# ---------------------------------------------------------------------------- delays


def test_constant_delay_delivers_at_the_receive_time() -> None:
    n = 3
    net = Network(
        NetworkSettings(delay=ConstantDelay(delay=0.03), graph=GraphSettings(type="complete")),
        n,
        dim=2,
    )
    dt = 0.01
    for k in range(10):
        inbox = net.exchange(k * dt, _states(n, k))
        if k < 3:
            assert not inbox.received.any()
        else:
            # the state sent 3 ticks ago, 0.03 s old
            assert_array_equal(inbox.state[0, 1], [1.0, k - 3])
            assert inbox.age(k * dt)[0, 1] == pytest.approx(0.03, abs=1e-12)


def test_bursty_delay_delivers_out_of_order_and_duplicates() -> None:
    # p_gb = p_bg = 1: the chain alternates, so do the delays (0.2 s, 0.01 s): a message
    # in a bad slot is overtaken by the next one
    settings = NetworkSettings(
        delay=GilbertElliottDelay(good=0.01, bad=0.2, p_good_bad=1.0, p_bad_good=1.0),
        duplicate=1.0,
        duplicate_delay=0.001,
        graph=GraphSettings(type="edges", edges=((1, 0),)),
        events=(MemberEvent(time=0.395, drone=0, kind="fail"),),  # then what flies lands
    )
    net = Network(settings, 2, dim=2, seed=0)
    arrived: list[tuple[float, float, bool]] = []
    for k in range(80):
        net.exchange(0.01 * k, _states(2, k))
        d = net.last_delivery
        assert d is not None
        arrived += zip(d.stamp.tolist(), d.arrival.tolist(), d.fresh.tolist())
    stamps = np.array([a[0] for a in arrived])
    assert np.any(np.diff(stamps) < 0)  # out of order
    uniq, counts = np.unique(stamps, return_counts=True)
    assert_array_equal(uniq, 0.01 * np.arange(40))
    assert np.all(counts == 2)  # every message twice
    # the inbox always holds the newest stamp received so far, never an overtaken one
    fresh = np.array([a[2] for a in arrived])
    newest = np.maximum.accumulate(stamps)
    assert_array_equal(fresh, np.r_[True, stamps[1:] > newest[:-1]])
    assert net.inbox.stamp[1, 0] == newest[-1]


def test_gilbert_elliott_delay_mean_and_spell_length() -> None:
    # good 10 ms, bad 200 ms; pi_bad = 0.1 / (0.1 + 0.4) = 0.2: mean 0.8 * 0.01 + 0.2 * 0.2
    # = 0.048 s; a late spell lasts 1 / 0.4 = 2.5 messages (variance 0.6 / 0.16 = 3.75)
    model = GilbertElliottDelay(good=0.01, bad=0.2, p_good_bad=0.1, p_bad_good=0.4)
    assert model.mean == pytest.approx(0.048)
    links, steps = 1000, 500
    rng = np.random.default_rng(8)
    state = model.start(rng, links)
    idx = np.arange(links)
    late = np.stack([model.sample(rng, state, idx) for _ in range(steps)]).T == 0.2
    se = _markov_se(0.2, 0.1, 0.4, late.size)  # of the late fraction; delay = 0.01 + 0.19 late
    assert abs(late.mean() - 0.2) < 4 * se
    spells = _runs(late)
    assert abs(spells.mean() - 2.5) < 4 * math.sqrt(3.75 / spells.size)


def test_random_delays_have_their_means() -> None:
    rng = np.random.default_rng(3)
    idx = np.arange(100_000)
    u = UniformDelay(low=0.01, high=0.05).sample(rng, np.zeros(0, bool), idx)
    assert u.min() >= 0.01 and u.max() <= 0.05
    # uniform: sd (0.04 / sqrt(12)) / sqrt(M) = 3.7e-5; exponential: sd 0.045 / sqrt(M)
    assert abs(u.mean() - 0.03) < 4 * 0.04 / math.sqrt(12) / math.sqrt(idx.size)
    e = ExponentialDelay(minimum=0.005, mean=0.05).sample(rng, np.zeros(0, bool), idx)
    assert e.min() >= 0.005
    assert abs(e.mean() - 0.05) < 4 * 0.045 / math.sqrt(idx.size)


# ---------------------------------------------------------------------------- radio


def test_bandwidth_queues_and_drops() -> None:
    # 64-byte messages at 5,120 bit/s: 0.1 s on the air each; offered every 0.02 s.  With a
    # queue of 2 the radio sends back to back: arrivals 0.1, 0.2, 0.3, ... s
    settings = NetworkSettings(
        bandwidth_bps=5120.0, queue=2, graph=GraphSettings(type="edges", edges=((1, 0),))
    )
    net = Network(settings, 2, dim=2)
    arrivals = []
    steps = 100
    for k in range(steps):
        net.exchange(0.02 * k, _states(2, k))
        d = net.last_delivery
        assert d is not None
        arrivals += d.arrival[d.sender == 0].tolist()
    np.testing.assert_allclose(np.diff(arrivals), 0.1, atol=1e-12)
    assert arrivals[0] == pytest.approx(0.1)
    c = net.counts()
    sent = c.attempts[1, 0]
    assert sent + c.dropped[0] == steps
    # in 1.98 s the radio finishes at most 19 messages, 2 more wait or fly
    assert len(arrivals) == 19
    assert sent <= 19 + 3


def test_bandwidth_per_drone() -> None:
    # 64-byte messages: 0.1 s on the air at 5,120 bit/s, 0.05 s at 10,240 bit/s
    settings = NetworkSettings(
        bandwidth_bps=(5120.0, 10240.0, 5120.0),
        graph=GraphSettings(type="edges", edges=((2, 0), (2, 1))),
    )
    net = Network(settings, 3, dim=2)
    first: dict[int, float] = {}
    for k in range(20):
        net.exchange(0.01 * k, _states(3, k))
        d = net.last_delivery
        assert d is not None
        for j, a in zip(d.sender.tolist(), d.arrival.tolist()):
            first.setdefault(j, a)
    assert first[0] == pytest.approx(0.1) and first[1] == pytest.approx(0.05)
    with pytest.raises(ConfigError, match=r"bandwidth_bps: one value per drone \(4\); got 3"):
        Network(settings, 4, dim=2)


def test_each_drone_broadcasts_at_its_own_rate() -> None:
    settings = NetworkSettings(rate_hz=(10.0, 25.0, 100.0), graph=GraphSettings(type="complete"))
    net = Network(settings, 3, dim=1)
    for k in range(101):  # 0 to 1 s at 100 Hz
        net.exchange(0.01 * k, np.zeros((3, 1)))
    sent = net.counts().attempts.sum(axis=0) / 2  # each message goes to 2 receivers
    assert_array_equal(sent, [11, 26, 101])


# ---------------------------------------------------------------------------- worlds


@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"delay": ConstantDelay(delay=0.02), "range": DiskRange(radius=6.0)},
        {"bandwidth_bps": (5120.0, 10240.0, 20480.0, 5120.0, 5120.0), "queue": 1},
        {"graph": GraphSettings(type="range", radius=6.0)},
    ],
    ids=["ideal", "delay-disk", "radio", "range-graph"],
)
def test_a_batch_of_worlds_is_each_world_alone(extra: dict) -> None:
    # deterministic settings: three worlds in one network give, world by world, what three
    # networks give; the states carry their world, so a message that crossed would show
    n, w = 5, 3
    settings = NetworkSettings(**{"graph": GraphSettings(type="complete"), **extra})
    batch = Network(settings, n, dim=3, worlds=w)
    alone = [Network(settings, n, dim=3) for _ in range(w)]
    rng = np.random.default_rng(4)
    for k in range(12):
        pos = rng.uniform(-5, 5, size=(w, n, 3))
        x = np.concatenate(
            [rng.normal(size=(w, n, 2)), np.repeat(np.arange(w)[:, None, None], n, axis=1)], axis=2
        )
        inbox = batch.exchange(0.01 * k, x, pos)
        for i, net in enumerate(alone):
            one = net.exchange(0.01 * k, x[i], pos[i])
            assert_array_equal(inbox.state[i], one.state)
            assert_array_equal(inbox.stamp[i], one.stamp)
            assert_array_equal(batch.counts().attempts[i], net.counts().attempts)
            assert_array_equal(batch.adjacency[i], net.adjacency)
        held = inbox.state[..., 2]
        worlds = np.arange(w)[:, None, None] * np.ones((w, n, n))
        assert_array_equal(held[inbox.received], worlds[inbox.received])
    assert batch.counts().attempts.shape == (w, n, n)
    assert batch.counts().dropped.shape == (w, n)


def test_line_of_sight_per_world() -> None:
    xml = _WALL.replace(
        '<body name="obstacle0" pos="0 0 1">', '<body name="obstacle0" mocap="true" pos="0 0 1">'
    )
    model = mujoco.MjModel.from_xml_string(xml)
    wall = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
    sights = [LineOfSight(model, obstacle_geoms=[wall]) for _ in range(2)]
    data = mujoco.MjData(model)
    data.mocap_pos[0] = [0.0, 4.0, 1.0]  # in world 1 the wall stands aside
    sights[1].update(data)
    settings = NetworkSettings(line_of_sight=True, graph=GraphSettings(type="complete"))
    net = Network(settings, 2, dim=1, sight=sights, worlds=2)
    pos = np.array([[[-2.0, 0.0, 1.0], [2.0, 0.0, 1.0]]] * 2)
    inbox = net.exchange(0.0, np.zeros((2, 2, 1)), pos)
    assert_array_equal(inbox.received, [[[0, 0], [0, 0]], [[0, 1], [1, 0]]])
    with pytest.raises(ConfigError, match="one per world"):
        Network(settings, 2, dim=1, sight=sights[:1], worlds=2)


# ---------------------------------------------------------------------------- graphs


def test_algebraic_connectivity_of_known_graphs() -> None:
    assert algebraic_connectivity(complete(5)) == pytest.approx(5.0)
    # the path on n nodes: 2 - 2 cos(pi / n)
    n = 6
    path = from_edges(n, [(i, i + 1) for i in range(n - 1)] + [(i + 1, i) for i in range(n - 1)])
    assert algebraic_connectivity(path) == pytest.approx(2 - 2 * math.cos(math.pi / n))
    # one directed edge, symmetrised to weight 1/2 both ways: lambda_2 = 1
    assert algebraic_connectivity(from_edges(2, [(0, 1)])) == pytest.approx(1.0)
    assert algebraic_connectivity(from_edges(4, [(0, 1), (2, 3)])) == pytest.approx(0.0, abs=1e-12)
    # the chain: lambda_max of L is that of H = L_chain + I, in [1, 5)
    assert 1.0 <= spectral_radius(chain(9)) < 5.0
    assert spectral_radius(complete(6)) == pytest.approx(6.0)


def test_range_graph() -> None:
    pos = np.array([[0.0, 0, 0], [3.0, 0, 0], [3.0, 4.0, 0]])
    want = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=float)
    assert_array_equal(range_graph(pos, 4.0), want)
    assert_array_equal(range_graph(pos, 5.0), complete(3))


def test_scheduled_and_markov_switching() -> None:
    s = ScheduledGraphs([0.0, 2.0, 5.0])
    assert [s.index(t) for t in (0.0, 1.99, 2.0, 4.9, 5.0, 100.0)] == [0, 0, 1, 1, 2, 2]
    # stationary distribution of [[0.9, 0.1], [0.5, 0.5]]: (5/6, 1/6); 60,000 steps, rho =
    # 0.4: SE = sqrt(5/36 / 60000 * 1.4 / 0.6) = 0.00232
    m = MarkovGraphs(np.array([[0.9, 0.1], [0.5, 0.5]]), period=0.5, rng=np.random.default_rng(9))
    path = np.array([m.index(0.5 * k) for k in range(60_000)])
    assert abs(path.mean() - 1 / 6) < 4 * _markov_se(1 / 6, 0.1, 0.5, path.size)
    assert m.index(0.25) == path[0] and m.index(100.0) == path[200]
    # in the network: the complete graph from 1 s on
    settings = NetworkSettings(
        switching=SwitchingSettings(
            type="scheduled",
            graphs=(GraphSettings(type="chain"), GraphSettings(type="complete")),
            times=(0.0, 1.0),
        )
    )
    net = Network(settings, 4, dim=1)
    net.exchange(0.5, np.zeros((4, 1)))
    assert_array_equal(net.adjacency, chain(4))
    net.exchange(1.0, np.zeros((4, 1)))
    assert_array_equal(net.adjacency, complete(4))


def test_join_leave_fail() -> None:
    events = (
        MemberEvent(time=0.5, drone=3, kind="join"),
        MemberEvent(time=1.0, drone=1, kind="fail"),
        MemberEvent(time=1.0, drone=2, kind="leave"),
    )
    assert_array_equal(Membership(4, events).active(0.0), [1, 1, 1, 0])
    settings = NetworkSettings(events=events, graph=GraphSettings(type="complete"))
    net = Network(settings, 4, dim=2)
    inbox = net.exchange(0.0, _states(4, 0))
    assert not inbox.received[:, 3].any() and not inbox.received[3].any()
    inbox = net.exchange(0.5, _states(4, 1))
    assert inbox.received[0, 3] and inbox.received[3, 0]
    assert net.algebraic_connectivity() == pytest.approx(4.0)
    inbox = net.exchange(1.5, _states(4, 2))
    # drone 1 failed: its last state stays, and ages; drone 2 left: forgotten
    assert inbox.state[0, 1, 1] == 1.0 and inbox.age(1.5)[0, 1] == pytest.approx(1.0)
    assert not inbox.received[:, 2].any()
    assert inbox.state[0, 3, 1] == 2.0
    # two drones remain connected to each other: K2, lambda_2 = 2
    assert net.algebraic_connectivity() == pytest.approx(2.0)


def test_what_a_departed_drone_had_in_flight_is_not_kept() -> None:
    # 0.1 s delay; at 0.05 s drone 1 fails and drone 2 leaves, their messages of 0 s still
    # flying: at 0.1 s the failed drone's arrives and stays, the departed one's is dropped
    events = (MemberEvent(time=0.05, drone=1, kind="fail"), MemberEvent(0.05, 2, "leave"))
    settings = NetworkSettings(
        delay=ConstantDelay(delay=0.1), events=events, graph=GraphSettings(type="complete")
    )
    net = Network(settings, 3, dim=2)
    for t in (0.0, 0.05, 0.1):
        inbox = net.exchange(t, _states(3, 0))
    assert inbox.received[0, 1] and inbox.age(0.1)[0, 1] == pytest.approx(0.1)
    assert not inbox.received[:, 2].any()
    assert net.last_delivery is not None and 2 in net.last_delivery.sender


# ---------------------------------------------------------------------------- settings


def test_settings_parser() -> None:
    s = network_settings(
        {
            "rate_hz": [10, 20],
            "delay": {"type": "gilbert_elliott", "good": 0.01, "bad": 0.2, "p_good_bad": 0.1},
            "loss": "bernoulli",
            "range": {"type": "disk", "radius": 12},
            "graph": {"type": "edges", "edges": [[1, 0]]},
            "switching": {
                "type": "markov",
                "graphs": [{"type": "chain"}, {"type": "range", "radius": 5}],
                "transition": [[0.5, 0.5], [0.5, 0.5]],
            },
            "events": [{"time": 3, "drone": 0, "kind": "fail"}],
        }
    )
    assert s.rate_hz == (10.0, 20.0)
    assert s.delay == GilbertElliottDelay(good=0.01, bad=0.2, p_good_bad=0.1)
    assert s.range == DiskRange(radius=12.0)
    assert s.graph.edges == ((1, 0),)
    assert s.switching.graphs[1] == GraphSettings(type="range", radius=5.0)
    assert s.events == (MemberEvent(time=3, drone=0, kind="fail"),)
    assert not s.ideal
    assert network_settings(None) == NetworkSettings() and NetworkSettings().ideal


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"dealy": 1}, r"network\.dealy: unknown key; valid keys here: rate_hz, delay, loss"),
        (
            {"delay": {"type": "gauss"}},
            r"network\.delay\.type: unknown link delay 'gauss'; valid: constant",
        ),
        (
            {"delay": {"type": "constant", "mean": 1}},
            r"network\.delay\.mean: unknown key; valid keys here: delay$",
        ),
        (
            {"loss": {"type": "bernoulli", "probability": 1.5}},
            r"network\.loss\.probability: must be <= 1",
        ),
        (
            {"graph": {"type": "ring"}},
            r"network\.graph\.type: unknown graph 'ring'; valid: chain, complete",
        ),
        (
            {"switching": {"type": "scheduled", "graphs": [{}], "times": []}},
            r"network\.switching\.times",
        ),
        ({"events": [{"time": 1, "drone": 0, "kind": "explode"}]}, r"kind: unknown member event"),
        (
            {"graph": {"type": "edges", "edges": [["a", 1]]}},
            r"network\.graph\.edges: expected pairs",
        ),
        (
            {"switching": {"type": "scheduled", "graphs": [{}, {}], "times": [0, 0]}},
            r"network\.switching\.times: must increase from 0 s",
        ),
        (
            {
                "switching": {
                    "type": "markov",
                    "graphs": [{}, {}],
                    "transition": [[0.5, 0.6], [1, 0]],
                }
            },
            r"network\.switching\.transition: rows must be probabilities summing to 1",
        ),
        ({"rate_hz": -5}, r"network\.rate_hz: must be > 0"),
        ({"queue": 0}, r"network\.queue: must be an integer >= 1"),
    ],
)
def test_settings_parser_rejects_bad_input_in_one_line(data: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        network_settings(data)
    assert "\n" not in str(err.value)


# ---------------------------------------------------------------------------- delay margin

#: Forward-Euler steps per delay in the delay-margin test.  The recursion
#: x[k+1] = x[k] - h lam x[k-d] of a mode lam is stable up to lam tau = 0.99501 pi / 2 for
#: d = 100 (roots of z^(d+1) - z^d + h lam; the continuous margin is pi / 2): the
#: discretisation moves the margin by 0.5 %, against the test's 10 %.
_STEPS_PER_DELAY = 100


def _euler_spectral_radius(lam_tau: float, d: int) -> float:
    """Largest root modulus of z^(d+1) - z^d + (lam tau / d): the Euler recursion's growth."""
    coeffs = np.zeros(d + 2)
    coeffs[0], coeffs[1], coeffs[-1] = 1.0, -1.0, lam_tau / d
    return float(np.abs(np.roots(coeffs)).max())


def test_euler_step_keeps_the_delay_margin() -> None:
    d = _STEPS_PER_DELAY
    assert _euler_spectral_radius(0.99 * math.pi / 2, d) < 1.0
    assert _euler_spectral_radius(1.0 * math.pi / 2, d) > 1.0


def _delayed_consensus(graph: str, n: int, tau: float, *, delays: float) -> np.ndarray:
    """Spread max x - min x over time of x' = -L x(t - tau), neighbours' states only received.

    Point agents, one scalar state each; each agent sends its state every step through a
    network with constant delay tau, and uses, for each neighbour j it has heard from,
    a_ij (x_i(s) - x_j(s)) with s the stamp of j's message (so s = t - tau: its own state
    at that time, from its own memory).  Forward Euler, tau / h = _STEPS_PER_DELAY.
    Returns the spread at each step, shape (steps + 1,).
    """
    d = _STEPS_PER_DELAY
    h = tau / d
    steps = int(round(delays * d))
    settings = NetworkSettings(delay=ConstantDelay(delay=tau), graph=GraphSettings(type=graph))
    net = Network(settings, n, dim=1)
    adj = chain(n) if graph == "chain" else complete(n)
    hist = np.empty((steps + 1, n))
    hist[0] = (-1.0) ** np.arange(n) + 0.1 * np.arange(n)  # every mode excited
    rows = np.arange(n)[:, None]
    for k in range(steps):
        t = k * h
        inbox = net.exchange(t, hist[k][:, None])
        heard = inbox.received & (adj > 0)
        lag = np.where(heard, np.rint(inbox.age(t) / h), 0).astype(np.intp)
        own = hist[k - lag, rows.repeat(n, axis=1)]
        other = np.where(heard, inbox.state[:, :, 0], 0.0)
        u = -np.sum(np.where(heard, adj * (own - other), 0.0), axis=1)
        hist[k + 1] = hist[k] + h * u
    return np.ptp(hist, axis=1)


@pytest.mark.slow
@pytest.mark.parametrize("graph", ["chain", "complete"])
def test_consensus_over_the_network_has_the_delay_margin(graph: str) -> None:
    # Olfati-Saber & Murray 2004: x' = -L x(t - tau) converges iff tau < pi / (2 lam_max).
    # Chain of 6 (leader 0): lam_max of H = L_chain + I = 3 + 2 cos(pi / 5) = 4.618;
    # complete graph of 6: lam_max = 6.  At 0.9 tau* the slowest mode decays as
    # exp(-0.0748 t / tau), at 1.1 tau* the fastest grows as exp(+0.0680 t / tau) (the
    # rightmost root of s tau = W0(-lam tau)): over 120 delays, factors 1.3e-4 and 3.5e3.
    n = 6
    lam = 3 + 2 * math.cos(math.pi / 5) if graph == "chain" else 6.0
    adj = chain(n) if graph == "chain" else complete(n)
    assert spectral_radius(adj) == pytest.approx(lam)
    tau_star = math.pi / (2 * lam)
    start = None
    for factor, converges in ((0.9, True), (1.1, False)):
        spread = _delayed_consensus(graph, n, factor * tau_star, delays=120)
        start = spread[0]
        tail = spread[-10 * _STEPS_PER_DELAY :]
        if converges:
            assert tail.max() < 1e-2 * start, (factor, tail.max() / start)
        else:
            assert tail.max() > 1e2 * start, (factor, tail.max() / start)


# ---------------------------------------------------------------------------- docs


def test_the_example_of_docs_network_runs_and_prints_what_it_says(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "network.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "docs/network.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    said = [line.split("# ")[1] for line in code.splitlines() if line.startswith("print(")]
    assert [p.strip() for p in printed] == [s.split(":")[0].strip() for s in said]
