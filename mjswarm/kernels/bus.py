"""The network's message bus and log per exchange, compiled (Numba): their one implementation.

:class:`mjswarm.network.exchange.Network` draws every link's outcome (NumPy's seeded
generators, one call per model) and then makes, whatever the number of drones and links,
one call of :func:`post` (the messages put on their way, the links' counters), one of
:func:`deliver` (what has arrived handed over in arrival order, the inbox updated) and one
of :func:`log_exchange` (the log's per-link flags and ages).  The bus and the log are
described in :mod:`mjswarm.network.bus` and :mod:`mjswarm.network.log`.

The messages on their way are slots of a pool (``arrival``, ``stamp``, ``pair``,
``state``) with a stack of free slots, and a binary heap of the slots keyed by (arrival
time, posting order): a delivery pops the heap's due prefix, so its cost grows with the
messages delivered (times the log of those in flight), and messages of one arrival time
come in the order they were posted.  ``meta`` holds [free slots, heap size, messages
posted so far].
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max

#: columns of ``meta``
FREE, SIZE, SEQ = range(3)
#: rows of the links' counters (``counts`` (6, links))
ATTEMPTS, DELIVERED, DUPLICATES, OUT_OF_RANGE, BLOCKED, LOST = range(6)


@_inline
def _earlier(ka: float, sa: int, kb: float, sb: int) -> bool:
    return ka < kb or (ka == kb and sa < sb)


@_inline
def _push(hkey: np.ndarray, hseq: np.ndarray, hslot: np.ndarray, size: int, key: float,
          seq: int, slot: int) -> None:  # fmt: skip
    i = size
    while i > 0:
        up = (i - 1) // 2
        if not _earlier(key, seq, hkey[up], hseq[up]):
            break
        hkey[i], hseq[i], hslot[i] = hkey[up], hseq[up], hslot[up]
        i = up
    hkey[i], hseq[i], hslot[i] = key, seq, slot


@_inline
def _pop(hkey: np.ndarray, hseq: np.ndarray, hslot: np.ndarray, size: int) -> int:
    """Remove the heap's first entry (``size`` > 0 entries before); its slot."""
    top = hslot[0]
    size -= 1
    key, seq, slot = hkey[size], hseq[size], hslot[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _earlier(hkey[c + 1], hseq[c + 1], hkey[c], hseq[c]):
            c += 1
        if not _earlier(hkey[c], hseq[c], key, seq):
            break
        hkey[i], hseq[i], hslot[i] = hkey[c], hseq[c], hslot[c]
        i = c
    if size > 0:
        hkey[i], hseq[i], hslot[i] = key, seq, slot
    return top


# fmt: off
@_jit
def post(meta: np.ndarray, free: np.ndarray, hkey: np.ndarray, hseq: np.ndarray,
         hslot: np.ndarray, pool_arrival: np.ndarray, pool_stamp: np.ndarray,
         pool_pair: np.ndarray, pool_state: np.ndarray, counts: np.ndarray, time: float,
         pair: np.ndarray, sender: np.ndarray, states: np.ndarray, ok: np.ndarray,
         arrival: np.ndarray, lost: np.ndarray, dup: np.ndarray, dup_delay: float,
         out_of_range: np.ndarray, blocked: np.ndarray) -> None:
    # fmt: on
    """Put this exchange's messages on their way and count them.

    Args:
        meta, free, hkey, hseq, hslot, pool_*: the bus (see the module); the pool has room
            for ``2 M`` more messages.
        counts: (6, links) int, the links' counters, incremented.
        time: [s] the messages' stamp.
        pair: (M,) the tried links (``receiver_global * N + sender``), each once;
            sender: (M,) each message's sender (global); states: (W N, D).
        ok: (M,) bool, delivered (posted); arrival: (M,) [s] when each arrives.
        lost: (M,) bool, lost to the loss model.
        dup: (M,) bool, posted twice, the copy ``dup_delay`` [s] later (size 0: none);
        out_of_range, blocked: (M,) bool (size 0: not tried).
    """
    m = pair.size
    dim = states.shape[1]
    nfree, size, seq = meta[FREE], meta[SIZE], meta[SEQ]
    for copy in range(2):
        if copy == 1 and dup.size == 0:
            break
        for q in range(m):
            if not (ok[q] if copy == 0 else dup[q]):
                continue
            nfree -= 1
            slot = free[nfree]
            t = arrival[q] if copy == 0 else arrival[q] + dup_delay
            pool_arrival[slot] = t
            pool_stamp[slot] = time
            pool_pair[slot] = pair[q]
            s = sender[q]
            for k in range(dim):
                pool_state[slot, k] = states[s, k]
            _push(hkey, hseq, hslot, size, t, seq, slot)
            size += 1
            seq += 1
    meta[FREE], meta[SIZE], meta[SEQ] = nfree, size, seq
    for q in range(m):
        p = pair[q]
        counts[ATTEMPTS, p] += 1
        if ok[q]:
            counts[DELIVERED, p] += 1
        if lost[q]:
            counts[LOST, p] += 1
        if dup.size and dup[q]:
            counts[DUPLICATES, p] += 1
        if out_of_range.size and out_of_range[q]:
            counts[OUT_OF_RANGE, p] += 1
        if blocked.size and blocked[q]:
            counts[BLOCKED, p] += 1


# fmt: off
@_jit
def deliver(meta: np.ndarray, free: np.ndarray, hkey: np.ndarray, hseq: np.ndarray,
            hslot: np.ndarray, pool_arrival: np.ndarray, pool_stamp: np.ndarray,
            pool_pair: np.ndarray, pool_state: np.ndarray, limit: float,
            held_stamp: np.ndarray, held_state: np.ndarray, newest: np.ndarray,
            taken: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                        np.ndarray]:
    # fmt: on
    """Hand over every message whose arrival is at most ``limit`` [s], in arrival order.

    The inbox (``held_stamp`` (L,), ``held_state`` (L, D), flat over the links) keeps per
    link the newest stamp: a message is fresh where its stamp is the newest of its link in
    this delivery and newer than what was held (of copies, the first).  ``newest`` (L,)
    and ``taken`` (L,) bool are scratch (``taken`` all False on entry and on return).

    Returns:
        (stamp, pair, arrival, state, fresh), (K,) each and (K, D).
    """
    size = meta[SIZE]
    count = 0
    order = np.empty(size, dtype=np.int64)
    while size > 0 and hkey[0] <= limit:
        order[count] = _pop(hkey, hseq, hslot, size)
        size -= 1
        count += 1
    dim = pool_state.shape[1]
    stamp = np.empty(count)
    pair = np.empty(count, dtype=np.int64)
    arrival = np.empty(count)
    state = np.empty((count, dim))
    fresh = np.zeros(count, dtype=np.bool_)
    nfree = meta[FREE]
    for q in range(count):
        slot = order[q]
        stamp[q], pair[q], arrival[q] = pool_stamp[slot], pool_pair[slot], pool_arrival[slot]
        for k in range(dim):
            state[q, k] = pool_state[slot, k]
        free[nfree] = slot
        nfree += 1
    meta[FREE], meta[SIZE] = nfree, size
    for q in range(count):
        newest[pair[q]] = held_stamp[pair[q]]
    for q in range(count):
        newest[pair[q]] = _max(newest[pair[q]], stamp[q])
    for q in range(count):
        p = pair[q]
        if stamp[q] == newest[p] and stamp[q] > held_stamp[p] and not taken[p]:
            fresh[q] = True
            taken[p] = True
    for q in range(count):
        p = pair[q]
        if fresh[q]:
            held_stamp[p] = stamp[q]
            for k in range(dim):
                held_state[p, k] = state[q, k]
        taken[p] = False
    return stamp, pair, arrival, state, fresh


@_jit
def log_exchange(flag: np.ndarray, age_sum: np.ndarray, age_max: np.ndarray,
                 age_count: np.ndarray, inforce: np.ndarray, delivered: np.ndarray,
                 stamp: np.ndarray, time: float) -> None:  # fmt: skip
    """The log's step at one exchange: ``flag`` (L,) set on the ``delivered`` links, and on
    every link in force (``inforce``) whose receiver holds something of its sender (its
    ``stamp`` (L,) [s] finite), the message age ``time - stamp`` added to ``age_sum``,
    ``age_max`` and ``age_count``."""
    for q in range(delivered.size):
        flag[delivered[q]] = True
    for q in range(inforce.size):
        p = inforce[q]
        age = time - stamp[p]
        if age < np.inf:
            age_sum[p] += age
            age_max[p] = _max(age_max[p], age)
            age_count[p] += 1
