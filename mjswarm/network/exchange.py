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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network.bus import TIME_TOLERANCE, Delivery, Inbox, MessageBus
from mjswarm.network.graphs import (
    MarkovGraphs,
    Membership,
    ScheduledGraphs,
    algebraic_connectivity,
)
from mjswarm.network.settings import NetworkSettings

if TYPE_CHECKING:
    from mjswarm.network.sight import LineOfSight

__all__ = ["LinkCounts", "Network"]


@dataclass(frozen=True)
class LinkCounts:
    """What the links did so far, per link ``[receiver, sender]``, each shape (N, N), int.

    Attributes:
        attempts: messages a sender addressed to a receiver (its neighbour then).
        delivered: those not lost (some may still be in flight).
        duplicates: extra copies posted.
        out_of_range, blocked, lost: lost to range, to an obstacle in the line of sight, to
            the loss model (a message is counted under the first of these that applies).
        dropped: per sender, shape (N,): messages its radio's full queue dropped.
    """

    attempts: np.ndarray
    delivered: np.ndarray
    duplicates: np.ndarray
    out_of_range: np.ndarray
    blocked: np.ndarray
    lost: np.ndarray
    dropped: np.ndarray

    def delivery_ratio(self) -> np.ndarray:
        """(N, N) delivered / attempts, NaN where nothing was attempted."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.delivered / np.where(self.attempts > 0, self.attempts, np.nan)


def _links(adjacency: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The graph's links: receivers (L,) and senders (L,), receiver-major."""
    recv, sender = np.nonzero(adjacency > 0)
    return recv, sender


class Network:
    """Drones' states over the network of ``settings``.

    Args:
        settings: the network.
        n: number of drones.
        dim: D, the length of the state each drone sends (for instance 6: position and
            velocity [m, m/s]).
        leader: the leader's index (for the paper's chain).
        seed: seeds every draw of the network.
        sight: the obstacles' line-of-sight test; required when
            ``settings.line_of_sight`` is on (the caller keeps it up to date with
            :meth:`LineOfSight.update`).
    """

    def __init__(
        self,
        settings: NetworkSettings,
        n: int,
        *,
        dim: int,
        leader: int = 0,
        seed: int = 0,
        sight: LineOfSight | None = None,
    ) -> None:
        if settings.line_of_sight and sight is None:
            raise ConfigError("network.line_of_sight is on but the scene gave no obstacles' rays")
        self.settings = settings
        self.n = n
        self.dim = dim
        self.leader = leader
        self.sight = sight if settings.line_of_sight else None
        rng = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)]
        self._rng_delay, self._rng_loss, self._rng_range, self._rng_dup, rng_switch, rng_start = rng
        links = n * n
        self._delay_state = settings.delay.start(rng_start, links)
        self._loss_state = settings.loss.start(rng_start, links)
        sw = settings.switching
        self._graphs = sw.graphs if sw.type != "none" else (settings.graph,)
        self._switch: ScheduledGraphs | MarkovGraphs | None = None
        if sw.type == "scheduled":
            self._switch = ScheduledGraphs(sw.times)
        elif sw.type == "markov":
            self._switch = MarkovGraphs(np.asarray(sw.transition), period=sw.period, rng=rng_switch)
        self._fixed = {
            k: g.build(n, leader=leader) for k, g in enumerate(self._graphs) if g.type != "range"
        }
        # each fixed graph's links (receiver, sender), receiver-major
        self._links = {k: _links(a) for k, a in self._fixed.items()}
        self._needs_positions = (
            settings.range.limited
            or settings.line_of_sight
            or any(g.type == "range" for g in self._graphs)
        )
        self.membership = Membership(n, settings.events)
        self._ideal = settings.ideal
        self._everyone = np.ones(n, dtype=bool)
        self._rates = settings.rates(n)
        self._next = np.zeros(n, dtype=np.int64)  # index of each drone's next message
        self._tx_time = settings.transmit_times(n)  # (N,) [s] or None
        self._radio_free = np.zeros(n)  # when each drone's radio is next free [s]
        self.bus = MessageBus(n, dim)
        self._count = {
            k: np.zeros(links, dtype=np.int64)
            for k in ("attempts", "delivered", "duplicates", "out_of_range", "blocked", "lost")
        }
        self._dropped = np.zeros(n, dtype=np.int64)
        self._time = -math.inf
        self._adj = np.zeros((n, n))
        self._active = self._everyone
        self.last_delivery: Delivery | None = None

    @property
    def adjacency(self) -> np.ndarray:
        """The last exchange's graph among the drones then in the swarm, shape (N, N)."""
        act = self._active
        return self._adj * (act[:, None] & act[None, :])

    @property
    def inbox(self) -> Inbox:
        """What each drone holds of the others (see :class:`~mjswarm.network.bus.Inbox`)."""
        return self.bus.inbox

    def counts(self) -> LinkCounts:
        """The links' counters so far."""
        n = self.n
        c = {k: v.reshape(n, n).copy() for k, v in self._count.items()}
        return LinkCounts(dropped=self._dropped.copy(), **c)

    def algebraic_connectivity(self) -> float:
        """lambda_2 of the last exchange's graph among the drones then in the swarm [1]."""
        return algebraic_connectivity(self.adjacency[np.ix_(self._active, self._active)])

    def graph(self, time: float, positions: np.ndarray | None = None) -> np.ndarray:
        """The graph in force at ``time`` [s], shape (N, N) (membership not applied)."""
        return self._graph_links(time, positions)[0]

    def _graph_links(
        self, time: float, positions: np.ndarray | None
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The graph at ``time`` and its links (receivers, senders), receiver-major."""
        k = 0 if self._switch is None else self._switch.index(time)
        links = self._links.get(k)
        if links is not None:
            return self._fixed[k], links
        adj = self._graphs[k].build(self.n, leader=self.leader, positions=positions)
        return adj, _links(adj)

    def exchange(
        self, time: float, states: np.ndarray, positions: np.ndarray | None = None
    ) -> Inbox:
        """Send what is due at ``time`` [s], hand over what has arrived; the inbox.

        Args:
            time: [s], not earlier than the previous call's.
            states: (N, D), every drone's state at ``time`` (what it would send).
            positions: (N, 3) [m], needed for range, line of sight and the range graph.
        """
        n = self.n
        time = float(time)
        if not math.isfinite(time) or time < self._time - TIME_TOLERANCE:
            raise ConfigError(f"network time must not go back: {time} s after {self._time} s")
        states = np.asarray(states, dtype=np.float64)
        if states.shape != (n, self.dim):
            raise ConfigError(
                f"network states must have shape ({n}, {self.dim}); got {states.shape}"
            )
        pos = None
        if self._needs_positions:
            if positions is None:
                raise ConfigError("this network needs the drones' positions at each exchange")
            pos = np.asarray(positions, dtype=np.float64)
            if pos.shape != (n, 3):
                raise ConfigError(f"positions must have shape ({n}, 3); got {pos.shape}")
        active = self._everyone
        if self.membership.events:
            active = self.membership.active(time)
        self._time = time
        self._active = active
        # 2. the graph's links
        self._adj, (recv, sender) = self._graph_links(time, pos)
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
            wait = np.zeros(n)
            wait[who] = start + tx - time
        if due is not self._everyone:
            keep = due[sender] & active[recv]
            recv, sender = recv[keep], sender[keep]
        if self._ideal:
            return self._deliver_at_once(time, states, recv, sender)
        link = recv * n + sender
        m = link.size
        # 4. the links
        ok = np.ones(m, dtype=bool)
        out_of_range = blocked = None
        if self.settings.range.limited and m:
            assert pos is not None
            d = pos[recv] - pos[sender]
            dist = np.sqrt(np.einsum("ij,ij->i", d, d))
            out_of_range = ~self.settings.range.reached(self._rng_range, dist)
            ok &= ~out_of_range
        if self.sight is not None and ok.any():
            assert pos is not None
            blocked = np.zeros(m, dtype=bool)
            tried = np.flatnonzero(ok)
            blocked[tried] = self.sight.blocked(pos, sender[tried], recv[tried])
            ok &= ~blocked
        lost = self.settings.loss.lost(self._rng_loss, self._loss_state, link) & ok
        ok &= ~lost
        arrival = time + self.settings.delay.sample(self._rng_delay, self._delay_state, link)
        if wait is not None:
            arrival += wait[sender]
        dup = None
        post = np.flatnonzero(ok)
        post_arrival = arrival[post]
        if self.settings.duplicate > 0.0:
            dup = (self._rng_dup.random(m) < self.settings.duplicate) & ok
            copies = np.flatnonzero(dup)
            post = np.concatenate([post, copies])
            post_arrival = np.concatenate(
                [post_arrival, arrival[copies] + self.settings.duplicate_delay]
            )
        self.bus.post(
            stamp=np.full(post.size, time),
            sender=sender[post],
            receiver=recv[post],
            arrival=post_arrival,
            state=states[sender[post]],
        )
        # each link carries at most one message per exchange: plain increments count
        count = self._count
        count["attempts"][link] += 1
        for key, mask in (
            ("delivered", ok),
            ("duplicates", dup),
            ("out_of_range", out_of_range),
            ("blocked", blocked),
            ("lost", lost),
        ):
            if mask is not None:
                count[key][link[mask]] += 1
        # 5. what has arrived (of a drone that left, nothing is kept, even if still in flight)
        self.last_delivery = self.bus.deliver(time)
        if self.membership.events:
            gone = self.membership.departed(time)
            if gone.any():
                self.inbox.forget(gone)
        return self.inbox

    def _deliver_at_once(
        self, time: float, states: np.ndarray, recv: np.ndarray, sender: np.ndarray
    ) -> Inbox:
        """The ideal network: every message of this exchange arrives now (no draws)."""
        inbox = self.inbox
        sent = states[sender]
        inbox.stamp[recv, sender] = time
        inbox.state[recv, sender] = sent
        link = recv * self.n + sender
        self._count["attempts"][link] += 1
        self._count["delivered"][link] += 1
        stamp = np.full(link.size, time)
        self.last_delivery = Delivery(
            stamp, sender, recv, stamp, sent, np.ones(link.size, dtype=bool)
        )
        return inbox
