"""Messages in flight and what each drone has received.

:class:`MessageBus` holds the messages that are on their way: each with its timestamp
(the time of the state it carries), sender, receiver, arrival time and state.  It is told
the outcome of every link (the caller, :class:`~mjswarm.network.exchange.Network`, draws
them) and hands each message over at the first :meth:`~MessageBus.deliver` whose time has
reached its arrival: messages arrive in arrival order, which is not send order when delays
differ (out-of-order), and a message posted twice arrives twice (duplicate).

:class:`Inbox` keeps, per receiver, the newest state (by timestamp) received from each
sender, and so its age.  A message older than what the receiver already holds (it was
overtaken, or it is a duplicate) is delivered and counted, and changes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TIME_TOLERANCE", "Delivery", "Inbox", "MessageBus"]

#: Times closer than this [s] count as equal (a message due at t + tau is handed over at
#: the exchange at t + tau even where the two sums round differently).
TIME_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Delivery:
    """Messages handed over by one :meth:`MessageBus.deliver`, in arrival order.

    Attributes:
        stamp: (M,) [s] the time of the state each carries.
        sender, receiver: (M,) drone indices (within their world).
        arrival: (M,) [s] when each arrived.
        state: (M, D) the states.
        fresh: (M,) bool, True where the message was newer than what its receiver held
            (False: overtaken or a duplicate).
        world: (M,) the world of each (0 for a single world).
    """

    stamp: np.ndarray
    sender: np.ndarray
    receiver: np.ndarray
    arrival: np.ndarray
    state: np.ndarray
    fresh: np.ndarray
    world: np.ndarray

    def __len__(self) -> int:
        return int(self.stamp.shape[0])


class Inbox:
    """Per receiver, the newest received state of each sender.

    Args:
        n: number of drones (per world).
        dim: D, the length of a state.
        worlds: W for a batch of worlds, or None for one world.

    Attributes:
        state: (N, N, D), or (W, N, N, D) for a batch: ``state[i, j]`` is the newest state
            drone i received from drone j (NaN where none).
        stamp: (N, N) or (W, N, N) [s]: its timestamp (-inf where none).
    """

    def __init__(self, n: int, dim: int, worlds: int | None = None) -> None:
        self.n = n
        self.dim = dim
        w = 1 if worlds is None else worlds
        self._state = np.full((w, n, n, dim), np.nan)
        self._stamp = np.full((w, n, n), -np.inf)
        self.state = self._state[0] if worlds is None else self._state
        self.stamp = self._stamp[0] if worlds is None else self._stamp
        self._mark = np.zeros(w * n * n, dtype=np.intp)  # scratch for update

    @property
    def received(self) -> np.ndarray:
        """(N, N) (or (W, N, N)) bool: whether receiver i holds any state of sender j."""
        return np.isfinite(self.stamp)

    def age(self, time: float) -> np.ndarray:
        """(N, N) (or (W, N, N)) [s]: ``time`` minus the stamp of what i holds of j (+inf
        where nothing)."""
        return time - self.stamp

    def update(self, pair: np.ndarray, stamp: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Keep each message that is newer than what its receiver holds; (M,) bool kept.

        ``pair`` (M,) is ``(world * N + receiver) * N + sender``.  Several messages of one
        pair in one call: the newest wins (of copies of one message, the first is kept).
        """
        m = stamp.size
        if m == 0:
            return np.zeros(0, dtype=bool)
        held = self._stamp.reshape(-1)
        before = held[pair]
        np.maximum.at(held, pair, stamp)  # each pair's newest stamp
        win = np.flatnonzero((stamp == held[pair]) & (stamp > before))
        # messages of one pair with one stamp are copies of one message: the first counts
        mark = self._mark
        mark[pair[win]] = win
        first = mark[pair[win]] == win
        if not first.all():
            _, at = np.unique(pair[win], return_index=True)
            win = win[at]
        self._state.reshape(-1, self.dim)[pair[win]] = state[win]
        kept = np.zeros(m, dtype=bool)
        kept[win] = True
        return kept

    def put(self, pair: np.ndarray, time: float, state: np.ndarray) -> None:
        """Write ``state`` (M, D) stamped ``time`` [s] at ``pair`` (M,), each pair once, as
        the newest (the ideal network, whose messages of now are newer than any held)."""
        self._stamp.reshape(-1)[pair] = time
        self._state.reshape(-1, self.dim)[pair] = state

    def forget(self, senders: np.ndarray) -> None:
        """Drop everything held of ``senders`` ((N,) bool), at every receiver, every world."""
        self._stamp[..., senders] = -np.inf
        self._state[..., senders, :] = np.nan


class MessageBus:
    """Messages on their way, handed over at their arrival time.

    Args:
        n: number of drones (per world).
        dim: D, the length of a state.
        worlds: W for a batch of worlds, or None for one world.

    Each :meth:`post` is kept as one batch sorted by arrival time, so a delivery takes
    from each batch a prefix (a view, no copy) and skips, by one comparison, every batch
    whose earliest message is not due yet: its cost grows with the messages delivered
    and the batches in flight (the longest delay over the exchange period), not with
    the messages in flight.
    """

    def __init__(self, n: int, dim: int, worlds: int | None = None) -> None:
        self.n = n
        self.dim = dim
        self.inbox = Inbox(n, dim, worlds)
        # per batch: [first not yet delivered, arrival, stamp, pair, state], pair the
        # index receiver * N + sender
        self._batches: list[list[Any]] = []
        self._pending = 0

    @property
    def pending(self) -> int:
        """Messages still on their way."""
        return self._pending

    def post(
        self,
        *,
        stamp: np.ndarray,
        sender: np.ndarray,
        receiver: np.ndarray,
        arrival: np.ndarray,
        state: np.ndarray,
        world: np.ndarray | int = 0,
    ) -> None:
        """Put M messages on their way: shapes (M,) each and ``state`` (M, D).

        ``world`` (M,), for a batch of worlds, is each message's world (default 0).
        """
        arrival = np.asarray(arrival, dtype=np.float64)
        m = arrival.size
        if m == 0:
            return
        pair = (np.asarray(world) * self.n + np.asarray(receiver)) * self.n + np.asarray(sender)
        stamp = np.broadcast_to(np.asarray(stamp, dtype=np.float64), (m,))
        state = np.reshape(state, (m, self.dim))
        if m > 1 and np.any(arrival[1:] < arrival[:-1]):
            srt = np.argsort(arrival)
            arrival, stamp, pair, state = arrival[srt], stamp[srt], pair[srt], state[srt]
        self._batches.append([0, arrival, stamp, pair, state, float(arrival[0])])
        self._pending += m

    def deliver(self, time: float) -> Delivery:
        """Hand over every message arrived by ``time`` [s], update :attr:`inbox`.

        They come in arrival order (messages with the same arrival time in an order fixed
        by the calls so far, so the same calls give the same order).
        """
        limit = time + TIME_TOLERANCE
        parts = []
        left = []
        for batch in self._batches:
            if batch[5] > limit:  # its earliest message is not due
                left.append(batch)
                continue
            a, arrival = batch[0], batch[1]
            b = int(np.searchsorted(arrival, limit, side="right"))
            parts.append((arrival[a:b], batch[2][a:b], batch[3][a:b], batch[4][a:b]))
            if b < arrival.size:
                batch[0] = b
                batch[5] = float(arrival[b])
                left.append(batch)
        self._batches = left
        if not parts:
            return self._empty()
        if len(parts) == 1:
            arrival, stamp, pair, state = parts[0]
        else:
            arrival, stamp, pair, state = (np.concatenate(c) for c in zip(*parts))
            srt = np.argsort(arrival)
            arrival, stamp, pair, state = arrival[srt], stamp[srt], pair[srt], state[srt]
        self._pending -= arrival.size
        fresh = self.inbox.update(pair, stamp, state)
        rest, sender = np.divmod(pair, self.n)
        world, receiver = np.divmod(rest, self.n)
        return Delivery(stamp, sender, receiver, arrival, state, fresh, world)

    def _empty(self) -> Delivery:
        none = np.zeros(0)
        idx = np.zeros(0, dtype=np.intp)
        empty = np.zeros((0, self.dim))
        return Delivery(none, idx, idx, none, empty, np.zeros(0, dtype=bool), idx)
