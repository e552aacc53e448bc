"""What happened on the network: delivery, message age and the delivering graph over time.

:class:`NetworkLog` is kept by :class:`~mjswarm.network.exchange.Network`, which tells it,
at the end of every exchange, the links in force and what was delivered.  Per exchange it
costs one compiled pass over the links in force (O(links), :func:`mjswarm.kernels.bus.
log_exchange`); every ``window`` seconds
it takes a sample:

- the **delivering graph** of the window: link ``[i, j]`` (drone i listens to drone j)
  is in it when at least one message of j reached i since the previous sample (the
  window ``(t_{k-1}, t_k]``, copies and overtaken messages included);
- the **message age** on every link in force at that instant: the time since the newest
  state i holds of j was sent (+inf where i holds nothing of j yet, NaN off the links in
  force);
- the drones in the swarm.

Samples are at ``t_0 + k window``, ``k >= 1`` (``t_0`` the first exchange; each at the
first exchange at or after it), so every delivery after ``t_0`` falls in exactly one
window.  The algebraic connectivity of a sample (:func:`delivering_lambda2`) is lambda_2 of
the Laplacian of the symmetrised delivering graph ``(A + A^T) / 2`` among the drones then
in the swarm (:func:`~mjswarm.network.graphs.algebraic_connectivity`): positive exactly when
the links that delivered in the window connect the swarm.  It is computed from the samples
when asked, not at every exchange.

Besides the samples, over every exchange: per link the mean and the largest message age
(over the exchanges on which it was a link in force and its receiver held something of its
sender).  The links' message counters are the network's
(:meth:`~mjswarm.network.exchange.Network.counts`).  No MuJoCo import here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjswarm.network import bus as _bus
from mjswarm.network.graphs import algebraic_connectivity

__all__ = [
    "DEFAULT_WINDOW",
    "NetworkLog",
    "NetworkRecord",
    "age_quantiles",
    "delivering_lambda2",
    "delivery_ratio",
]

#: [s] the default window of the delivering graph (``network.window``)
DEFAULT_WINDOW = 0.25

#: times closer than this [s] count as equal (as the bus's)
_TOLERANCE = 1e-9


@dataclass(frozen=True)
class NetworkRecord:
    """The network's log of one world, as recorded (``net_*`` columns of a recording).

    ``K`` samples, ``N`` drones; ``[i, j]``: receiver i, sender j.

    Attributes:
        time: (K,) [s] the sample times.
        active: (K, N) bool, the drones in the swarm.
        delivering: (K, N, N) bool, the links that delivered within the window ending there.
        age: (K, N, N) [s] message age on the links in force (+inf: nothing received yet;
            NaN: not a link in force).
        lambda2: (K,) [1] algebraic connectivity of the delivering graph among the drones in
            the swarm.
        attempts, delivered: (N, N) messages sent on each link, and not lost, over the run.
        age_mean, age_max: (N, N) [s] per link over every exchange it was in force with
            something held (NaN where never).
        window: [s] the window.
    """

    time: np.ndarray
    active: np.ndarray
    delivering: np.ndarray
    age: np.ndarray
    lambda2: np.ndarray
    attempts: np.ndarray
    delivered: np.ndarray
    age_mean: np.ndarray
    age_max: np.ndarray
    window: float


def delivering_lambda2(delivering: np.ndarray, active: np.ndarray) -> np.ndarray:
    """lambda_2 of each sample's delivering graph among its drones in the swarm [1].

    Args:
        delivering: (K, N, N), weights >= 0 (``[i, j] > 0``: j's messages reached i).
        active: (K, N) bool.

    Returns:
        (K,): :func:`~mjswarm.network.graphs.algebraic_connectivity` of each sample's
        graph restricted to its active drones (0 with fewer than two).
    """
    a = np.asarray(delivering, dtype=np.float64)
    act = np.asarray(active, dtype=bool)
    out = np.zeros(a.shape[0])
    for k in range(a.shape[0]):
        keep = np.flatnonzero(act[k])
        out[k] = algebraic_connectivity(a[k][np.ix_(keep, keep)])
    return out


def delivery_ratio(attempts: np.ndarray, delivered: np.ndarray) -> tuple[float, np.ndarray]:
    """The overall delivery ratio and the per-link one.

    Args:
        attempts, delivered: (N, N) message counts per link.

    Returns:
        (overall, per_link): ``sum(delivered) / sum(attempts)`` (NaN where nothing was
        sent) and ``delivered / attempts`` per link, (N, N) (NaN where nothing was sent).
    """
    att = np.asarray(attempts, dtype=np.float64)
    got = np.asarray(delivered, dtype=np.float64)
    total = float(att.sum())
    overall = float(got.sum()) / total if total > 0 else math.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        per_link = np.where(att > 0, got / np.where(att > 0, att, 1.0), np.nan)
    return overall, per_link


def age_quantiles(age: np.ndarray, q: tuple[float, ...] = (0.5, 0.95)) -> tuple[float, ...]:
    """Quantiles of the message ages of the samples [s], over every (sample, link in force)
    with something received (NaN and +inf left out; NaN each where none is left).

    Args:
        age: (K, N, N) [s] as in :attr:`NetworkRecord.age`.
        q: the quantiles wanted, each in [0, 1] (linear interpolation, NumPy's default).
    """
    a = np.asarray(age, dtype=np.float64).reshape(-1)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return tuple(math.nan for _ in q)
    return tuple(float(v) for v in np.quantile(a, q))


class NetworkLog:
    """The network's log over a batch of W worlds (one world: W = 1), see the module.

    Args:
        n: drones per world.
        worlds: W.
        window: [s] > 0, the time between two samples.
    """

    def __init__(self, n: int, *, worlds: int = 1, window: float = DEFAULT_WINDOW) -> None:
        self.n = n
        self.worlds = worlds
        self.window = float(window)
        links = worlds * n * n
        self._flag = np.zeros(links, dtype=bool)  # delivered since the last sample
        self._age_sum = np.zeros(links)
        self._age_max = np.full(links, -math.inf)
        self._age_count = np.zeros(links, dtype=np.int64)
        self._start = math.nan  # the first exchange's time
        self._next = 1  # index k of the next sample, at start + k window
        self._times: list[float] = []
        self._active: list[np.ndarray] = []
        self._delivering: list[np.ndarray] = []
        self._ages: list[np.ndarray] = []

    def exchange(
        self,
        time: float,
        inforce: np.ndarray,
        delivered: np.ndarray,
        stamp: np.ndarray,
        active: np.ndarray,
    ) -> None:
        """One exchange at ``time`` [s], after its deliveries.

        Args:
            inforce: link indices ``(world N + receiver) N + sender`` of the graph in force
                among the drones in the swarm.
            delivered: link indices of the messages handed over by this exchange.
            stamp: (W N N,) the inbox's stamps [s] (-inf where nothing held), flat.
            active: (N,) bool, the drones in the swarm.
        """
        (_bus._kern or _bus._kernel()).log_exchange(
            self._flag, self._age_sum, self._age_max, self._age_count, inforce, delivered,
            stamp, float(time),
        )  # fmt: skip
        if math.isnan(self._start):
            self._start = time
            return
        if time + _TOLERANCE < self._start + self._next * self.window:
            return
        self._next = int(math.floor((time + _TOLERANCE - self._start) / self.window)) + 1
        shape = (self.worlds, self.n, self.n)
        ages = np.full(self._flag.size, math.nan)
        ages[inforce] = time - stamp[inforce]  # +inf where nothing is held
        self._times.append(float(time))
        self._active.append(np.array(active, dtype=bool))
        self._delivering.append(self._flag.reshape(shape).copy())
        self._ages.append(ages.reshape(shape))
        self._flag[:] = False

    def record(self, attempts: np.ndarray, delivered: np.ndarray, world: int = 0) -> NetworkRecord:
        """World ``world``'s log as a :class:`NetworkRecord`; ``attempts`` and ``delivered``
        (N, N) are its links' counters (:meth:`Network.counts`)."""
        n = self.n
        k = len(self._times)
        sl = slice(world * n * n, (world + 1) * n * n)
        count = self._age_count[sl].reshape(n, n)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(count > 0, self._age_sum[sl].reshape(n, n) / count, np.nan)
        top = np.where(count > 0, self._age_max[sl].reshape(n, n), np.nan)
        active = np.array(self._active).reshape(k, n) if k else np.zeros((0, n), dtype=bool)
        if k:
            delivering = np.array([d[world] for d in self._delivering])
            age = np.array([a[world] for a in self._ages])
        else:
            delivering = np.zeros((0, n, n), dtype=bool)
            age = np.zeros((0, n, n))
        return NetworkRecord(
            time=np.array(self._times, dtype=np.float64),
            active=active,
            delivering=delivering,
            age=age,
            lambda2=delivering_lambda2(delivering, active),
            attempts=np.asarray(attempts, dtype=np.int64).reshape(n, n).copy(),
            delivered=np.asarray(delivered, dtype=np.int64).reshape(n, n).copy(),
            age_mean=mean,
            age_max=top,
            window=self.window,
        )
