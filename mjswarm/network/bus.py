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
        sender, receiver: (M,) drone indices.
        arrival: (M,) [s] when each arrived.
        state: (M, D) the states.
        fresh: (M,) bool, True where the message was newer than what its receiver held
            (False: overtaken or a duplicate).
    """

    stamp: np.ndarray
    sender: np.ndarray
    receiver: np.ndarray
    arrival: np.ndarray
    state: np.ndarray
    fresh: np.ndarray

    def __len__(self) -> int:
        return int(self.stamp.shape[0])


class Inbox:
    """Per receiver, the newest received state of each sender.

    Args:
        n: number of drones.
        dim: D, the length of a state.

    Attributes:
        state: (N, N, D): ``state[i, j]`` is the newest state drone i received from drone j
            (NaN where none).
        stamp: (N, N) [s]: its timestamp (-inf where none).
    """

    def __init__(self, n: int, dim: int) -> None:
        self.n = n
        self.dim = dim
        self.state = np.full((n, n, dim), np.nan)
        self.stamp = np.full((n, n), -np.inf)

    @property
    def received(self) -> np.ndarray:
        """(N, N) bool: whether receiver i holds any state of sender j."""
        return np.isfinite(self.stamp)

    def age(self, time: float) -> np.ndarray:
        """(N, N) [s]: ``time`` minus the stamp of what i holds of j (+inf where nothing)."""
        return time - self.stamp

    def update(
        self, receiver: np.ndarray, sender: np.ndarray, stamp: np.ndarray, state: np.ndarray
    ) -> np.ndarray:
        """Keep each message that is newer than what its receiver holds; (M,) bool kept.

        Several messages of one pair in one call: the newest wins.
        """
        if stamp.size == 0:
            return np.zeros(0, dtype=bool)
        pair = receiver * self.n + sender
        # newest per pair: sort by (pair, stamp), take the last of each pair
        order = np.lexsort((stamp, pair))
        last = np.ones(order.size, dtype=bool)
        last[:-1] = pair[order[1:]] != pair[order[:-1]]
        best = order[last]
        newer = stamp[best] > self.stamp.reshape(-1)[pair[best]]
        best = best[newer]
        self.stamp.reshape(-1)[pair[best]] = stamp[best]
        self.state.reshape(-1, self.dim)[pair[best]] = state[best]
        kept = np.zeros(stamp.size, dtype=bool)
        kept[best] = True
        return kept

    def forget(self, senders: np.ndarray) -> None:
        """Drop everything held of ``senders`` ((N,) bool), at every receiver."""
        self.stamp[:, senders] = -np.inf
        self.state[:, senders] = np.nan


class MessageBus:
    """Messages on their way, handed over at their arrival time.

    Args:
        n: number of drones.
        dim: D, the length of a state.
    """

    def __init__(self, n: int, dim: int) -> None:
        self.n = n
        self.dim = dim
        self.inbox = Inbox(n, dim)
        self._stamp = np.zeros(0)
        self._sender = np.zeros(0, dtype=np.intp)
        self._receiver = np.zeros(0, dtype=np.intp)
        self._arrival = np.zeros(0)
        self._state = np.zeros((0, dim))
        self._order = np.zeros(0, dtype=np.int64)  # post order, to break arrival ties
        self._posted = 0

    @property
    def pending(self) -> int:
        """Messages still on their way."""
        return int(self._arrival.size)

    def post(
        self,
        *,
        stamp: np.ndarray,
        sender: np.ndarray,
        receiver: np.ndarray,
        arrival: np.ndarray,
        state: np.ndarray,
    ) -> None:
        """Put M messages on their way: shapes (M,) each and ``state`` (M, D)."""
        m = int(np.shape(stamp)[0])
        if m == 0:
            return
        self._stamp = np.concatenate([self._stamp, stamp])
        self._sender = np.concatenate([self._sender, sender])
        self._receiver = np.concatenate([self._receiver, receiver])
        self._arrival = np.concatenate([self._arrival, arrival])
        self._state = np.concatenate([self._state, np.reshape(state, (m, self.dim))])
        self._order = np.concatenate([self._order, self._posted + np.arange(m)])
        self._posted += m

    def deliver(self, time: float) -> Delivery:
        """Hand over every message arrived by ``time`` [s], update :attr:`inbox`."""
        due = self._arrival <= time + TIME_TOLERANCE
        idx = np.flatnonzero(due)
        idx = idx[np.lexsort((self._order[idx], self._arrival[idx]))]
        out_stamp = self._stamp[idx]
        out_sender = self._sender[idx]
        out_receiver = self._receiver[idx]
        out_arrival = self._arrival[idx]
        out_state = self._state[idx]
        if idx.size:
            keep = ~due
            self._stamp = self._stamp[keep]
            self._sender = self._sender[keep]
            self._receiver = self._receiver[keep]
            self._arrival = self._arrival[keep]
            self._state = self._state[keep]
            self._order = self._order[keep]
        fresh = self.inbox.update(out_receiver, out_sender, out_stamp, out_state)
        return Delivery(out_stamp, out_sender, out_receiver, out_arrival, out_state, fresh)
