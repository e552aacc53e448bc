"""The network: who sends, which graph holds, what each link does, what arrives.

:class:`Network` is the one object a loop calls: once per control tick,
:meth:`Network.exchange` with the time and every drone's state; it returns the
:class:`~mjswarm.network.bus.Inbox`, what each drone has received of the others and how old
it is.  Inside, in this order, every stage batched over all links:

1. who sends: each drone on its own clock (``rate_hz``), at most once per exchange, if it
   is in the swarm (:class:`~mjswarm.network.graphs.Membership`);
2. the graph in force (switching, range-induced from the positions) gives each message's
   receivers: the drones in the swarm that listen to its sender;
3. the sender's radio (``bandwidth_bps``): queueing and transmission time, drops when its
   queue is full;
4. per link (receiver, sender): range, line of sight, loss, delay, duplication;
5. the bus hands over everything whose arrival time has come.

Seeded: the generator of each model is spawned from ``seed``, so the same seed and the
same calls give the same messages, bit for bit.

A batch of W worlds (``worlds=W``) runs in the same calls: states (W, N, D), positions
(W, N, 3), the inbox (W, N, N, D); every world has the same settings, graph schedule and
membership, its own links, draws and radios, and no message crosses from one world to
another.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network.bus import TIME_TOLERANCE, Delivery, Inbox, MessageBus
from mjswarm.network.graphs import (
    MarkovGraphs,
    Membership,
    ScheduledGraphs,
    algebraic_connectivity,
)
from mjswarm.network.log import NetworkLog, NetworkRecord
from mjswarm.network.settings import NetworkSettings

__all__ = ["LinkCounts", "Network", "Sight"]


class Sight(Protocol):
    """The links' line-of-sight test (:class:`~mjswarm.network.sight.LineOfSight`)."""

    def blocked(
        self, positions: np.ndarray, sender: np.ndarray, receiver: np.ndarray
    ) -> np.ndarray:
        """(M,) bool: True where an obstacle cuts the segment sender -> receiver
        (``positions`` (N, 3) [m], ``sender``, ``receiver`` (M,) drone indices)."""
        ...


#: the links' counters, in the rows of the bus's (:mod:`mjswarm.kernels.bus`)
_COUNTERS = ("attempts", "delivered", "duplicates", "out_of_range", "blocked", "lost")


@dataclass(frozen=True)
class LinkCounts:
    """What the links did so far, per link ``[receiver, sender]``, each shape (N, N) (a
    batch: (W, N, N)), int.

    Attributes:
        attempts: messages a sender addressed to a receiver (its neighbour then).
        delivered: those not lost (some may still be in flight).
        duplicates: extra copies posted.
        out_of_range, blocked, lost: lost to range, to an obstacle in the line of sight, to
            the loss model (a message is counted under the first of these that applies).
        dropped: per sender, shape (N,) (a batch: (W, N)): messages its radio's full queue
            dropped.
    """

    attempts: np.ndarray
    delivered: np.ndarray
    duplicates: np.ndarray
    out_of_range: np.ndarray
    blocked: np.ndarray
    lost: np.ndarray
    dropped: np.ndarray

    def delivery_ratio(self) -> np.ndarray:
        """delivered / attempts per link, NaN where nothing was attempted."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.delivered / np.where(self.attempts > 0, self.attempts, np.nan)


class _Links:
    """A graph's links over every world: global receiver and sender indices (w N + i),
    sender within its world, and the link's index ``receiver_global * N + sender``."""

    def __init__(self, adjacency: np.ndarray, n: int, worlds: int) -> None:
        adj = np.broadcast_to(adjacency, (worlds, n, n))
        w, recv, sender = np.nonzero(adj > 0)
        self.recv = w * n + recv
        self.sender = w * n + sender
        self.local = sender
        self.pair = self.recv * n + sender


class Network:
    """Drones' states over the network of ``settings``.

    Args:
        settings: the network.
        n: number of drones (per world).
        dim: D, the length of the state each drone sends (for instance 6: position and
            velocity [m, m/s]).
        leader: the leader's index (for the paper's chain).
        seed: seeds every draw of the network.
        sight: the obstacles' line-of-sight test; required when
            ``settings.line_of_sight`` is on (the caller keeps it up to date with
            :meth:`~mjswarm.network.sight.LineOfSight.update`; a simulation's world does,
            ``WorldState.sight``); for a batch, one per world.
        worlds: W for a batch of worlds (arrays gain a leading world axis), or None.
    """

    def __init__(
        self,
        settings: NetworkSettings,
        n: int,
        *,
        dim: int,
        leader: int = 0,
        seed: int = 0,
        sight: Sight | Sequence[Sight] | None = None,
        worlds: int | None = None,
    ) -> None:
        if worlds is not None and (
            isinstance(worlds, bool) or not isinstance(worlds, int) or worlds < 1
        ):
            raise ConfigError(f"worlds must be an integer >= 1 or None; got {worlds!r}")
        w = 1 if worlds is None else worlds
        self.settings = settings
        self.n = n
        self.dim = dim
        self.leader = leader
        self.worlds = worlds
        self._w = w
        self._sights: list[Sight] = []
        if settings.line_of_sight:
            if sight is None:
                raise ConfigError(
                    "network.line_of_sight is on but the scene gave no obstacles' rays"
                )
            self._sights = [sight] if not isinstance(sight, Sequence) else list(sight)
            if len(self._sights) != w:
                raise ConfigError(f"line of sight: one per world ({w}); got {len(self._sights)}")
        rng = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)]
        self._rng_delay, self._rng_loss, self._rng_range, self._rng_dup, rng_switch, rng_start = rng
        links = w * n * n
        self._delay_state = settings.delay.start(rng_start, links)
        self._loss_state = settings.loss.start(rng_start, links)
        sw = settings.switching
        self._graphs = sw.graphs if sw.type != "none" else (settings.graph,)
        self._switch: ScheduledGraphs | MarkovGraphs | None = None
        if sw.type == "scheduled":
            self._switch = ScheduledGraphs(sw.times)
        elif sw.type == "markov":
            self._switch = MarkovGraphs(np.asarray(sw.transition), period=sw.period, rng=rng_switch)
        self._fixed: dict[int, np.ndarray] = {}
        self._links: dict[int, _Links] = {}
        self.set_leader(leader)
        self._needs_positions = (
            settings.range.limited
            or settings.line_of_sight
            or any(g.type == "range" for g in self._graphs)
        )
        self.membership = Membership(n, settings.events)
        self._ideal = settings.ideal
        g = w * n  # drones over all worlds
        self._everyone = np.ones(g, dtype=bool)
        rates = settings.rates(n)
        self._rates = None if rates is None else np.tile(rates, w)
        self._next = np.zeros(g, dtype=np.int64)  # index of each drone's next message
        tx = settings.transmit_times(n)  # (N,) [s] or None
        self._tx_time = None if tx is None else np.tile(tx, w)
        self._radio_free = np.zeros(g)  # when each drone's radio is next free [s]
        self.bus = MessageBus(n, dim, worlds)
        # the links' counters, one row each (:data:`_COUNTERS`), of the bus's kernel
        self._counts = np.zeros((len(_COUNTERS), links), dtype=np.int64)
        self._count = dict(zip(_COUNTERS, self._counts))
        self._dropped = np.zeros(g, dtype=np.int64)
        self._time = -math.inf
        self._adj = np.zeros((n, n))
        self._active = np.ones(n, dtype=bool)
        #: changes at every exchange where :attr:`adjacency` may have changed (another
        #: graph in force, a range graph, a drone that joined or left); equal values, the
        #: same graph
        self.graph_version = 0
        self._delivered_now: Delivery | None = None  # the ideal network's last delivery
        #: what happened on the network (:mod:`~mjswarm.network.log`)
        self.log = NetworkLog(n, worlds=w, window=settings.window)

    def set_leader(self, leader: int) -> None:
        """Make ``leader`` the leader of the graphs built around one (the paper's chain),
        from the next exchange on (a new leader elected)."""
        self.leader = int(leader)
        self._fixed = {
            k: g.build(self.n, leader=self.leader)
            for k, g in enumerate(self._graphs)
            if g.type != "range"
        }
        self._links = {k: _Links(a, self.n, self._w) for k, a in self._fixed.items()}

    def _shape(self, *tail: int) -> tuple[int, ...]:
        return tail if self.worlds is None else (self._w, *tail)

    @property
    def adjacency(self) -> np.ndarray:
        """The last exchange's graph among the drones then in the swarm, shape (N, N) (a
        batch: (W, N, N))."""
        act = self._active
        adj = self._adj * (act[:, None] & act[None, :])
        return np.array(np.broadcast_to(adj, self._shape(self.n, self.n)))

    @property
    def inbox(self) -> Inbox:
        """What each drone holds of the others (see :class:`~mjswarm.network.bus.Inbox`)."""
        return self.bus.inbox

    def counts(self) -> LinkCounts:
        """The links' counters so far."""
        n = self.n
        c = {k: v.reshape(self._shape(n, n)).copy() for k, v in self._count.items()}
        return LinkCounts(dropped=self._dropped.reshape(self._shape(n)).copy(), **c)

    def algebraic_connectivity(self) -> float | np.ndarray:
        """lambda_2 of the last exchange's graph among the drones then in the swarm [1]; for
        a batch, shape (W,)."""
        act = self._active
        adj = self.adjacency
        if self.worlds is None:
            return algebraic_connectivity(adj[np.ix_(act, act)])
        return np.array([algebraic_connectivity(a[np.ix_(act, act)]) for a in adj])

    def graph(self, time: float, positions: np.ndarray | None = None) -> np.ndarray:
        """The graph in force at ``time`` [s], shape (N, N) (a range graph of a batch:
        (W, N, N)); membership not applied."""
        return self._graph_links(time, positions)[0]

    def _graph_links(self, time: float, positions: np.ndarray | None) -> tuple[np.ndarray, _Links]:
        k = 0 if self._switch is None else self._switch.index(time)
        links = self._links.get(k)
        if links is not None:
            return self._fixed[k], links
        adj = self._graphs[k].build(self.n, leader=self.leader, positions=positions)
        return adj, _Links(adj, self.n, self._w)

    def exchange(
        self, time: float, states: np.ndarray, positions: np.ndarray | None = None
    ) -> Inbox:
        """Send what is due at ``time`` [s], hand over what has arrived; the inbox.

        Args:
            time: [s], not earlier than the previous call's.
            states: (N, D) (a batch: (W, N, D)), every drone's state at ``time`` (what it
                would send).
            positions: (N, 3) (a batch: (W, N, 3)) [m], needed for range, line of sight and
                the range graph.
        """
        n, w = self.n, self._w
        time = float(time)
        if not math.isfinite(time) or time < self._time - TIME_TOLERANCE:
            raise ConfigError(f"network time must not go back: {time} s after {self._time} s")
        states = np.asarray(states, dtype=np.float64)
        if states.shape != self._shape(n, self.dim):
            raise ConfigError(
                f"network states must have shape {self._shape(n, self.dim)}; got {states.shape}"
            )
        states = states.reshape(w * n, self.dim)
        pos = None
        flat = None
        if self._needs_positions:
            if positions is None:
                raise ConfigError("this network needs the drones' positions at each exchange")
            pos = np.asarray(positions, dtype=np.float64)
            if pos.shape != self._shape(n, 3):
                raise ConfigError(f"positions must have shape {self._shape(n, 3)}; got {pos.shape}")
            flat = pos.reshape(w * n, 3)
        active = self._everyone
        if self.membership.events:
            now = self.membership.active(time)
            if not np.array_equal(now, self._active):
                self.graph_version += 1
            self._active = now
            active = np.tile(self._active, w)
        self._time = time
        # 2. the graph's links
        adj, links = self._graph_links(time, pos)
        if adj is not self._adj:  # a fixed graph is one array as long as it holds
            self.graph_version += 1
        self._adj = adj
        recv, sender, local, pair = links.recv, links.sender, links.local, links.pair
        inforce = pair
        if active is not self._everyone:
            inforce = pair[active[recv] & active[sender]]
        # 1. who sends
        due = active
        if self._rates is not None:
            due = active & (self._next <= (time + TIME_TOLERANCE) * self._rates)
            self._next[due] = (
                np.floor((time + TIME_TOLERANCE) * self._rates[due]).astype(np.int64) + 1
            )
        # 3. the radio (before the links: one transmission reaches every receiver)
        wait = None
        if self._tx_time is not None:
            who = np.flatnonzero(due)
            tx = self._tx_time[who]
            start = np.maximum(self._radio_free[who], time)
            # messages ahead, the one on the air counted whole; the queue holds ``queue``
            full = np.ceil((start - time) / tx - 1e-9) > self.settings.queue
            self._dropped[who[full]] += 1
            due = due.copy()
            due[who[full]] = False
            who, start, tx = who[~full], start[~full], tx[~full]
            self._radio_free[who] = start + tx
            wait = np.zeros(w * n)
            wait[who] = start + tx - time
        if due is not self._everyone:
            keep = due[sender] & active[recv]
            recv, sender, local, pair = recv[keep], sender[keep], local[keep], pair[keep]
        if self._ideal:
            inbox = self._deliver_at_once(time, states, sender, pair)
            self.log.exchange(time, inforce, pair, self.bus.inbox.stamp.reshape(-1), self._active)
            return inbox
        m = pair.size
        # 4. the links: range, line of sight, loss, delay, duplication, each model's draws
        # for every link tried; a message counts under the first of them that applies
        out_of_range = blocked = None
        if self.settings.range.limited and m:
            assert flat is not None
            d = flat[recv] - flat[sender]
            dist = np.sqrt(np.einsum("ij,ij->i", d, d))
            out_of_range = ~self.settings.range.reached(self._rng_range, dist)
        if self._sights:
            ok = np.ones(m, dtype=bool) if out_of_range is None else ~out_of_range
            if ok.any():
                assert pos is not None
                blocked = np.zeros(m, dtype=bool)
                world = recv // n
                for k, sight in enumerate(self._sights):  # rays: one call per sender anyway
                    tried = np.flatnonzero(ok & (world == k))
                    blocked[tried] = sight.blocked(
                        pos.reshape(w, n, 3)[k], local[tried], recv[tried] - k * n
                    )
        lost = self.settings.loss.lost(self._rng_loss, self._loss_state, pair)
        arrival = time + self.settings.delay.sample(self._rng_delay, self._delay_state, pair)
        if wait is not None:
            arrival += wait[sender]
        dup = None
        if self.settings.duplicate > 0.0:
            dup = self._rng_dup.random(m) < self.settings.duplicate
        # posted (copies after the originals) and counted, each link at most once
        self.bus.post(
            time, pair=pair, sender=sender, states=states, arrival=arrival, lost=lost,
            counts=self._counts, dup=dup, dup_delay=self.settings.duplicate_delay,
            out_of_range=out_of_range, blocked=blocked,
        )  # fmt: skip
        # 5. what has arrived (of a drone that left, nothing is kept, even if still in flight)
        self.bus.deliver(time)
        self._delivered_now = None
        if self.membership.events:
            gone = self.membership.departed(time)
            if gone.any():
                self.inbox.forget(gone)
        self.log.exchange(time, inforce, self.bus.last_pairs, self.bus.held_stamp, self._active)
        return self.inbox

    @property
    def last_delivery(self) -> Delivery | None:
        """What the last exchange handed over (None before the first)."""
        if self._delivered_now is not None:
            return self._delivered_now
        return self.bus.delivery

    def record(self, world: int = 0) -> NetworkRecord:
        """What happened on the network so far, of world ``world``
        (:class:`~mjswarm.network.log.NetworkRecord`)."""
        c = self.counts()
        if self.worlds is None:
            return self.log.record(c.attempts, c.delivered)
        return self.log.record(c.attempts[world], c.delivered[world], world)

    def _deliver_at_once(
        self, time: float, states: np.ndarray, sender: np.ndarray, pair: np.ndarray
    ) -> Inbox:
        """The ideal network: every message of this exchange arrives now (no draws)."""
        inbox = self.inbox
        sent = states[sender]
        inbox.put(pair, time, sent)
        self._count["attempts"][pair] += 1
        self._count["delivered"][pair] += 1
        stamp = np.full(pair.size, time)
        rest, local = np.divmod(pair, self.n)
        world, recv = np.divmod(rest, self.n)
        fresh = np.ones(pair.size, dtype=bool)
        self._delivered_now = Delivery(stamp, local, recv, stamp, sent, fresh, world)
        return inbox
