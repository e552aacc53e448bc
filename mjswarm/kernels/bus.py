"""The network's message bus and log per exchange, compiled (Numba): their one implementation.

:class:`mjswarm.network.exchange.Network` draws every link's outcome (NumPy's seeded
generators, one call per model) and then makes, whatever the number of drones and links,
one call of :func:`post` (the messages put on their way, the links' counters), one of
:func:`deliver` (what has arrived handed over in arrival order, the inbox updated) and one
of :func:`log_exchange` (the log's per-link flags and ages).  The bus and the log are
described in :mod:`mjswarm.network.bus` and :mod:`mjswarm.network.log`.

The messages on their way are slots of a pool (``arrival``, ``stamp``, ``pair``,
``state``) with a stack of free slots.  Each :func:`post` is one batch: its slots sorted
by arrival time (in the order NumPy's ``argsort`` gives, computed by the caller), written
in order into a ring of slot indices; the batches form a queue.  A delivery takes from
each batch its due prefix and skips, by one comparison, every batch whose next message is
not due (with a constant delay, every batch but the oldest), so its cost grows with the
messages delivered and the batches in flight (the longest delay over the exchange
period), not with the messages in flight; messages of several batches are merged by
arrival time (of equal ones, the older batch's first).  The slots of a delivery stay
taken until the next one (what was delivered can be read until then).  ``meta`` holds the
counts and positions (:data:`FREE` ...); positions in the rings count up, the entry of
position ``p`` at ``p % size``.  Compilation is cached on disk, as
:mod:`mjswarm.kernels.networked`'s.
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max

#: columns of ``meta``: free slots; messages on their way; the ring's first live and next
#: free position; the batch queue's first and next position; messages of the last
#: delivery (their slots freed by the next)
FREE, PENDING, RING_HEAD, RING_TAIL, BATCH_HEAD, BATCH_TAIL, LAST = range(7)
META = 7
#: rows of the links' counters (``counts`` (6, links))
ATTEMPTS, DELIVERED, DUPLICATES, OUT_OF_RANGE, BLOCKED, LOST = range(6)


# fmt: off
@_jit
def post(meta: np.ndarray, free: np.ndarray, ring: np.ndarray, batch_start: np.ndarray,
         batch_end: np.ndarray, pool_arrival: np.ndarray, pool_stamp: np.ndarray,
         pool_pair: np.ndarray, pool_state: np.ndarray, counts: np.ndarray, time: float,
         pair: np.ndarray, sender: np.ndarray, states: np.ndarray, arrival: np.ndarray,
         lost: np.ndarray, dup: np.ndarray, dup_delay: float, out_of_range: np.ndarray,
         blocked: np.ndarray, order: np.ndarray) -> None:
    # fmt: on
    """Put this exchange's messages on their way, one batch, and count them.

    A message tried on a link is out of range, else blocked, else lost, else posted (and,
    where ``dup``, posted again ``dup_delay`` [s] later); the batch in ``order``.

    Args:
        meta, free, ring, batch_start, batch_end, pool_*: the bus (see the module), with
            room for ``2 M`` more messages and one more batch.
        counts: (6, links) int, the links' counters, incremented.
        time: [s] the messages' stamp.
        pair: (M,) the tried links (``receiver_global * N + sender``), each once;
            sender: (M,) each message's sender (global); states: (W N, D).
        arrival: (M,) [s] when each would arrive.
        lost: (M,) bool, the loss model's draws.
        dup: (M,) bool, the duplication's draws (size 0: none).
        out_of_range, blocked: (M,) bool (size 0: not tried).
        order: the messages by arrival time, indices into the originals (0 ... M-1) and
            the copies (M ... 2M-1) (size 0: in that order already).
    """
    m = pair.size
    dim = states.shape[1]
    nfree = meta[FREE]
    total = m if dup.size == 0 else 2 * m
    slots = np.empty(total, dtype=np.int64)
    count = 0
    for r in range(total):
        c = order[r] if order.size else r
        copy = c >= m
        q = c - m if copy else c
        if (out_of_range.size and out_of_range[q]) or (blocked.size and blocked[q]):
            continue
        if lost[q] or (copy and not dup[q]):
            continue
        nfree -= 1
        slot = free[nfree]
        pool_arrival[slot] = arrival[q] + dup_delay if copy else arrival[q]
        pool_stamp[slot] = time
        pool_pair[slot] = pair[q]
        s = sender[q]
        for k in range(dim):
            pool_state[slot, k] = states[s, k]
        slots[count] = slot
        count += 1
    meta[FREE] = nfree
    if count:
        rsize, tail = ring.size, meta[RING_TAIL]
        for q in range(count):
            ring[(tail + q) % rsize] = slots[q]
        b = meta[BATCH_TAIL] % batch_start.size
        batch_start[b], batch_end[b] = tail, tail + count
        meta[RING_TAIL] = tail + count
        meta[BATCH_TAIL] += 1
        meta[PENDING] += count
    for q in range(m):
        p = pair[q]
        counts[ATTEMPTS, p] += 1
        if out_of_range.size and out_of_range[q]:
            counts[OUT_OF_RANGE, p] += 1
        elif blocked.size and blocked[q]:
            counts[BLOCKED, p] += 1
        elif lost[q]:
            counts[LOST, p] += 1
        else:
            counts[DELIVERED, p] += 1
            if dup.size and dup[q]:
                counts[DUPLICATES, p] += 1


@_inline
def _before(arrival: np.ndarray, src: np.ndarray, at: np.ndarray, a: int, b: int) -> bool:
    """Whether run ``a``'s next entry comes before run ``b``'s."""
    ka, kb = arrival[src[at[a]]], arrival[src[at[b]]]
    return ka < kb or (ka == kb and a < b)


@_inline
def _sift(heap: np.ndarray, size: int, j: int, arrival: np.ndarray, src: np.ndarray,
          at: np.ndarray) -> None:  # fmt: skip
    """Move ``heap[j]`` down the heap of ``size`` runs to its place."""
    while True:
        c = 2 * j + 1
        if c >= size:
            break
        if c + 1 < size and _before(arrival, src, at, heap[c + 1], heap[c]):
            c += 1
        if not _before(arrival, src, at, heap[c], heap[j]):
            break
        heap[c], heap[j] = heap[j], heap[c]
        j = c


@_jit
def _merge(slots: np.ndarray, count: int, run_end: np.ndarray, arrival: np.ndarray) -> None:
    """Merge the sorted runs ``slots[run_end[r-1]:run_end[r]]`` (by ``arrival[slot]``) of
    the first ``count`` slots into one sorted sequence, in place; of equal arrivals the
    earlier run's first (a heap of the runs' heads, keyed by arrival and run)."""
    runs = run_end.size
    at = np.empty(runs, dtype=np.int64)  # each run's next entry
    for r in range(runs):
        at[r] = run_end[r - 1] if r else 0
    src = slots[:count].copy()
    heap = np.arange(runs)  # runs, the earliest head first
    for i in range(runs // 2 - 1, -1, -1):
        _sift(heap, runs, i, arrival, src, at)
    size = runs
    for q in range(count):
        r = heap[0]
        slots[q] = src[at[r]]
        at[r] += 1
        if at[r] == run_end[r]:  # run done: the last run to the top
            size -= 1
            heap[0] = heap[size]
        _sift(heap, size, 0, arrival, src, at)


# fmt: off
@_jit
def deliver(meta: np.ndarray, free: np.ndarray, ring: np.ndarray, batch_start: np.ndarray,
            batch_end: np.ndarray, pool_arrival: np.ndarray, pool_stamp: np.ndarray,
            pool_pair: np.ndarray, pool_state: np.ndarray, limit: float,
            held_stamp: np.ndarray, held_state: np.ndarray, newest: np.ndarray,
            taken: np.ndarray, out_slot: np.ndarray, out_pair: np.ndarray,
            out_fresh: np.ndarray) -> int:
    # fmt: on
    """Hand over every message whose arrival is at most ``limit`` [s], in arrival order;
    how many (K).

    The inbox (``held_stamp`` (L,), ``held_state`` (L, D), flat over the links) keeps per
    link the newest stamp: a message is fresh where its stamp is the newest of its link in
    this delivery and newer than what was held (of copies, the first).  ``newest`` (L,)
    and ``taken`` (L,) bool are scratch (``taken`` all False on entry and on return).
    Written, the first K entries of: ``out_slot`` each message's slot in the pool (kept
    until the next delivery frees it), ``out_pair`` its link, ``out_fresh``.
    """
    nfree = meta[FREE]
    for q in range(meta[LAST]):  # the slots of the delivery before, free now
        free[nfree] = out_slot[q]
        nfree += 1
    rsize, bsize = ring.size, batch_start.size
    count = 0
    batches = 0
    run_end = np.empty(meta[BATCH_TAIL] - meta[BATCH_HEAD], dtype=np.int64)
    for b in range(meta[BATCH_HEAD], meta[BATCH_TAIL]):
        at, end = batch_start[b % bsize], batch_end[b % bsize]
        if at == end or pool_arrival[ring[at % rsize]] > limit:
            continue  # delivered, or its next message not due
        while at < end and pool_arrival[ring[at % rsize]] <= limit:
            out_slot[count] = ring[at % rsize]
            count += 1
            at += 1
        batch_start[b % bsize] = at
        run_end[batches] = count
        batches += 1
    head = meta[BATCH_HEAD]
    while head < meta[BATCH_TAIL] and batch_start[head % bsize] == batch_end[head % bsize]:
        head += 1
    meta[BATCH_HEAD] = head
    meta[RING_HEAD] = batch_start[head % bsize] if head < meta[BATCH_TAIL] else meta[RING_TAIL]
    meta[PENDING] -= count
    if batches > 1:
        _merge(out_slot, count, run_end[:batches], pool_arrival)
    dim = pool_state.shape[1]
    for q in range(count):
        out_pair[q] = pool_pair[out_slot[q]]
        out_fresh[q] = False
    meta[FREE], meta[LAST] = nfree, count
    for q in range(count):
        newest[out_pair[q]] = held_stamp[out_pair[q]]
    for q in range(count):
        p = out_pair[q]
        newest[p] = _max(newest[p], pool_stamp[out_slot[q]])
    for q in range(count):
        p, stamp = out_pair[q], pool_stamp[out_slot[q]]
        if stamp == newest[p] and stamp > held_stamp[p] and not taken[p]:
            out_fresh[q] = True
            taken[p] = True
    for q in range(count):
        p, slot = out_pair[q], out_slot[q]
        if out_fresh[q]:
            held_stamp[p] = pool_stamp[slot]
            for k in range(dim):
                held_state[p, k] = pool_state[slot, k]
        taken[p] = False
    return count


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
