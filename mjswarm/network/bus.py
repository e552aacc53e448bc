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

    @property
    def received(self) -> np.ndarray:
        """(N, N) (or (W, N, N)) bool: whether receiver i holds any state of sender j."""
        return np.isfinite(self.stamp)

    def age(self, time: float) -> np.ndarray:
        """(N, N) (or (W, N, N)) [s]: ``time`` minus the stamp of what i holds of j (+inf
        where nothing)."""
        return time - self.stamp

    def put(self, pair: np.ndarray, time: float, state: np.ndarray) -> None:
        """Write ``state`` (M, D) stamped ``time`` [s] at ``pair`` (M,), each pair once, as
        the newest (the ideal network, whose messages of now are newer than any held)."""
        self._stamp.reshape(-1)[pair] = time
        self._state.reshape(-1, self.dim)[pair] = state

    def forget(self, senders: np.ndarray) -> None:
        """Drop everything held of ``senders`` ((N,) bool), at every receiver, every world."""
        self._stamp[..., senders] = -np.inf
        self._state[..., senders, :] = np.nan


def _kernel() -> Any:
    """:mod:`mjswarm.kernels.bus` (imported now if not yet)."""
    global _kern
    from mjswarm.kernels import bus

    _kern = bus
    return bus


_kern: Any = None
_NONE = np.zeros(0, dtype=bool)
_NO_ORDER = np.zeros(0, dtype=np.int64)


class MessageBus:
    """Messages on their way, handed over at their arrival time.

    Args:
        n: number of drones (per world).
        dim: D, the length of a state.
        worlds: W for a batch of worlds, or None for one world.

    Each :meth:`post` is kept as one batch sorted by arrival time, so a delivery takes
    from each batch a prefix and skips, by one comparison, every batch whose next message
    is not due: its cost grows with the messages delivered and the batches in flight (the
    longest delay over the exchange period), not with the messages in flight.  Compiled
    (:mod:`mjswarm.kernels.bus`); its arrays grow as needed.
    """

    def __init__(self, n: int, dim: int, worlds: int | None = None) -> None:
        self.n = n
        self.dim = dim
        self.inbox = Inbox(n, dim, worlds)
        links = self.inbox._stamp.size
        #: the inbox's stamps, flat over the links ``(world N + receiver) N + sender`` (a view)
        self.held_stamp = self.inbox._stamp.reshape(-1)
        self._held_state = self.inbox._state.reshape(-1, dim)
        self._newest = np.zeros(links)  # scratch of a delivery
        self._taken = np.zeros(links, dtype=bool)
        self._meta = np.zeros(7, dtype=np.int64)  # kernels.bus.META
        self._pool: tuple[np.ndarray, ...] = ()
        self._out: tuple[np.ndarray, ...] = ()  # the last delivery: slots, links, fresh
        self._grow(64)
        self._count = 0  # messages in the last delivery
        self._delivered = False  # a delivery was made
        self._delivery: Delivery | None = None  # the last one, once asked for

    @property
    def pending(self) -> int:
        """Messages still on their way."""
        return int(self._meta[1])

    @property
    def last_pairs(self) -> np.ndarray:
        """(K,) the links ``(world N + receiver) N + sender`` of the last delivery's
        messages, in arrival order (a view, valid until the next delivery)."""
        return self._out[1][: self._count]

    def _grow(self, capacity: int) -> None:
        """Room for ``capacity`` messages and as many batches in all (what is on its way
        kept)."""
        old, old_out, meta = self._pool, self._out, self._meta
        dim = self.dim
        new = (
            np.arange(capacity, dtype=np.int64)[::-1].copy(),  # stack of free slots
            np.zeros(capacity, dtype=np.int64),  # ring of slots, batch by batch
            np.zeros(capacity, dtype=np.int64), np.zeros(capacity, dtype=np.int64),  # batches
            np.zeros(capacity), np.zeros(capacity), np.zeros(capacity, dtype=np.int64),
            np.zeros((capacity, dim)),  # pool: arrival, stamp, pair, state
        )  # fmt: skip
        out = (
            np.zeros(capacity, dtype=np.int64), np.zeros(capacity, dtype=np.int64),
            np.zeros(capacity, dtype=bool),
        )  # fmt: skip
        if old:
            cap = old[0].size
            for a, b in zip(old[4:] + old_out, new[4:] + out):
                b[:cap] = a  # slots keep their index
            # the rings' live entries at the same positions, modulo the new size
            live = np.arange(meta[2], meta[3])  # kernels.bus.RING_HEAD, RING_TAIL
            new[1][live % capacity] = old[1][live % cap]
            live = np.arange(meta[4], meta[5])  # BATCH_HEAD, BATCH_TAIL
            new[2][live % capacity] = old[2][live % cap]
            new[3][live % capacity] = old[3][live % cap]
            nfree = int(meta[0])
            free = new[0]
            # the new slots, then the old free ones (on top of the stack)
            free[: capacity - cap] = np.arange(capacity - 1, cap - 1, -1)
            free[capacity - cap : capacity - cap + nfree] = old[0][:nfree]
            meta[0] = capacity - cap + nfree
        else:
            meta[0] = capacity
        self._pool, self._out = new, out

    def post(
        self,
        time: float,
        *,
        pair: np.ndarray,
        sender: np.ndarray,
        states: np.ndarray,
        arrival: np.ndarray,
        lost: np.ndarray,
        counts: np.ndarray,
        dup: np.ndarray | None = None,
        dup_delay: float = 0.0,
        out_of_range: np.ndarray | None = None,
        blocked: np.ndarray | None = None,
    ) -> None:
        """Put M messages tried on their links on their way, stamped ``time`` [s], and
        count every outcome per link: out of range, else blocked, else lost, else
        delivered (arriving at ``arrival``), and posted twice where ``dup``.

        Args:
            pair: (M,) the links, ``(world N + receiver) N + sender``, each once.
            sender: (M,) each sender's row in ``states`` (W N, D).
            arrival: (M,) [s] when each arrives.
            lost: (M,) bool, the loss model's draws.
            counts: (6, links) int, the links' counters (attempts, delivered, duplicates,
                out of range, blocked, lost), incremented.
            dup: (M,) bool, a copy posted ``dup_delay`` [s] later (None: none).
            out_of_range, blocked: (M,) bool, or None where not tried.
        """
        m = int(pair.size)
        meta, cap = self._meta, self._pool[0].size
        # free slots; ring entries; one batch (kernels.bus.FREE, RING_*, BATCH_*)
        if meta[0] < 2 * m or cap - (meta[3] - meta[2]) < 2 * m or meta[5] - meta[4] >= cap:
            self._grow(max(2 * cap, cap + 2 * m))
        # the batch sorted by arrival (of equal ones, in the order NumPy's argsort gives)
        every = arrival if dup is None else np.concatenate([arrival, arrival + dup_delay])
        order = _NO_ORDER
        if every.size > 1 and (every[1:] < every[:-1]).any():
            order = np.argsort(every)
        (_kern or _kernel()).post(
            self._meta, *self._pool, counts, float(time), pair, sender, states, arrival,
            lost, _NONE if dup is None else dup, float(dup_delay),
            _NONE if out_of_range is None else out_of_range,
            _NONE if blocked is None else blocked, order,
        )  # fmt: skip

    def deliver(self, time: float) -> None:
        """Hand over every message arrived by ``time`` [s] (:attr:`delivery`), update
        :attr:`inbox`.

        They come in arrival order (messages with the same arrival time in an order fixed
        by the calls so far, so the same calls give the same order).
        """
        self._count = (_kern or _kernel()).deliver(
            self._meta, *self._pool, time + TIME_TOLERANCE, self.held_stamp,
            self._held_state, self._newest, self._taken, *self._out,
        )  # fmt: skip
        self._delivered = True
        self._delivery = None

    @property
    def delivery(self) -> Delivery | None:
        """What the last :meth:`deliver` handed over (None before the first)."""
        if self._delivery is None and self._delivered:
            k = self._count
            slot, pair, fresh = (a[:k] for a in self._out)
            pool = self._pool
            rest, sender = np.divmod(pair, self.n)
            world, receiver = np.divmod(rest, self.n)
            self._delivery = Delivery(
                pool[5][slot], sender, receiver, pool[4][slot], pool[7][slot], fresh.copy(),
                world,
            )  # fmt: skip
        return self._delivery
