"""Communication graphs: who listens to whom, how the graph switches, who is in the swarm.

A graph is an adjacency matrix ``a``, shape (N, N), weights >= 0: ``a[i, j] > 0`` means
drone i uses the state of drone j (j's messages are delivered to i).  The diagonal is
ignored.  Graphs here: the paper's chain (:func:`chain`), the complete graph, a list of
directed edges, and the range-induced graph (every pair within a distance).

Switching (:class:`ScheduledGraphs`, :class:`MarkovGraphs`) picks one of several graphs
at each time; :class:`Membership` says which drones are in the swarm at each time (joined
and neither left nor failed).  :func:`algebraic_connectivity` is lambda_2 of the Laplacian
of the symmetrised graph.  No MuJoCo import here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry

__all__ = [
    "GRAPHS",
    "MEMBER_EVENTS",
    "MarkovGraphs",
    "MemberEvent",
    "Membership",
    "ScheduledGraphs",
    "algebraic_connectivity",
    "chain",
    "complete",
    "from_edges",
    "laplacian",
    "range_graph",
    "spectral_radius",
]


def _count(n: object) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ConfigError(f"number of drones must be an integer >= 1; got {n!r}")
    return int(n)


def chain(n: int, *, leader: int = 0) -> np.ndarray:
    """The paper's graph, shape (N, N), weights 0 or 1.

    Every follower listens to the leader, and each follower to the followers just before
    and after it in drone-index order (an undirected chain of followers); the leader
    listens to nobody.  H = L_chain + I (the followers' block of the Laplacian) then has
    its eigenvalues in [1, 5) for any N.
    """
    n = _count(n)
    if isinstance(leader, bool) or not isinstance(leader, int | np.integer):
        raise ConfigError(f"leader must be an integer index; got {leader!r}")
    if not 0 <= leader < n:
        raise ConfigError(f"leader index {leader} out of range; valid: 0..{n - 1}")
    adj = np.zeros((n, n))
    fol = np.flatnonzero(np.arange(n) != leader)
    adj[fol, leader] = 1.0
    adj[fol[:-1], fol[1:]] = 1.0
    adj[fol[1:], fol[:-1]] = 1.0
    return adj


def complete(n: int) -> np.ndarray:
    """Everybody listens to everybody: shape (N, N), ones off the diagonal."""
    n = _count(n)
    return np.ones((n, n)) - np.eye(n)


def from_edges(n: int, edges: Sequence[Sequence[int]]) -> np.ndarray:
    """Directed edges ``(i, j)``: drone i listens to drone j. Shape (N, N), weights 0 or 1."""
    n = _count(n)
    arr = np.asarray(edges, dtype=np.float64).reshape(-1, 2) if len(edges) else np.zeros((0, 2))
    if not np.all(np.isfinite(arr)) or not np.array_equal(arr, np.round(arr)):
        raise ConfigError(f"graph edges must be pairs of drone indices; got {list(edges)!r}")
    idx = arr.astype(np.intp)
    bad = (idx < 0) | (idx >= n)
    if bad.any():
        i, j = (int(v) for v in idx[np.flatnonzero(bad.any(axis=1))[0]])
        raise ConfigError(f"graph edge ({i}, {j}) out of range; valid drone indices: 0..{n - 1}")
    loops = idx[:, 0] == idx[:, 1]
    if loops.any():
        i = int(idx[np.flatnonzero(loops)[0], 0])
        raise ConfigError(f"graph edge ({i}, {i}) is a self-loop; an edge joins two drones")
    adj = np.zeros((n, n))
    adj[idx[:, 0], idx[:, 1]] = 1.0
    return adj


def range_graph(positions: np.ndarray, radius: float) -> np.ndarray:
    """Every pair closer than ``radius`` [m] (inclusive), both ways; shape (..., N, N), 0 or 1.

    Args:
        positions: shape (..., N, 3) [m] (a leading axis: one graph per world).
        radius: [m] > 0.
    """
    pos = np.asarray(positions, dtype=np.float64)
    diff = pos[..., :, None, :] - pos[..., None, :, :]
    dist = np.sqrt(np.einsum("...ijk,...ijk->...ij", diff, diff))
    adj = (dist <= radius).astype(np.float64)
    i = np.arange(pos.shape[-2])
    adj[..., i, i] = 0.0
    return adj


GraphBuilder = Callable[..., np.ndarray]

#: Graphs a mission can name under ``network.graph.type``: name -> ``build(n, *, leader,
#: edges, radius, positions)`` returning the adjacency, shape (N, N).  ``positions`` (N, 3)
#: [m] is None where the caller has none (only ``range`` needs them; given (W, N, 3), one
#: graph per world, (W, N, N)).
GRAPHS: Registry[GraphBuilder] = Registry("graph")


@GRAPHS.register("chain")
def _chain(n: int, *, leader: int, **_: object) -> np.ndarray:
    return chain(n, leader=leader)


@GRAPHS.register("complete")
def _complete(n: int, **_: object) -> np.ndarray:
    return complete(n)


@GRAPHS.register("edges")
def _edges(n: int, *, edges: Sequence[Sequence[int]], **_: object) -> np.ndarray:
    return from_edges(n, edges)


@GRAPHS.register("range")
def _range(n: int, *, radius: float, positions: np.ndarray | None, **_: object) -> np.ndarray:
    if positions is None:
        raise ConfigError("graph type range needs the drones' positions")
    pos = np.asarray(positions, dtype=np.float64)
    if pos.shape[-2:] != (n, 3):
        raise ConfigError(f"positions must have shape (..., {n}, 3); got {pos.shape}")
    return range_graph(pos, radius)


def laplacian(adjacency: np.ndarray) -> np.ndarray:
    """L = D - A with D the row sums (in-degrees), shape (N, N); the diagonal of A ignored."""
    a = np.array(adjacency, dtype=np.float64)
    np.fill_diagonal(a, 0.0)
    return np.diag(a.sum(axis=1)) - a


def algebraic_connectivity(adjacency: np.ndarray) -> float:
    """lambda_2 of the Laplacian of the symmetrised graph (A + A^T) / 2 [1].

    Positive exactly when the graph, its edges taken both ways, is connected; 0 for a single
    drone.  Shape of ``adjacency``: (N, N), weights >= 0.
    """
    a = np.asarray(adjacency, dtype=np.float64)
    if a.shape[0] < 2:
        return 0.0
    lam = np.linalg.eigvalsh(laplacian(0.5 * (a + a.T)))
    return float(lam[1])


def spectral_radius(adjacency: np.ndarray) -> float:
    """lambda_max(L): the largest eigenvalue modulus of the Laplacian of ``adjacency`` [1].

    For a symmetric graph, and for the paper's chain (whose Laplacian has the real spectrum
    {0} and that of H), this is the lambda_max of the delay margin pi / (2 lambda_max).
    """
    return float(np.abs(np.linalg.eigvals(laplacian(adjacency))).max())


def check_times(times: Sequence[float]) -> np.ndarray:
    """Switching times, shape (K,) [s]: increasing from 0, or a ConfigError."""
    out = np.asarray(times, dtype=np.float64).reshape(-1)
    if out.size == 0 or out[0] != 0.0 or np.any(np.diff(out) <= 0):
        raise ConfigError(f"times: must increase from 0 s; got {out.tolist()}")
    return out


def check_transition(transition: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """A Markov chain's matrix, shape (K, K), rows of probabilities summing to 1."""
    p = np.asarray(transition, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] != p.shape[1] or p.shape[0] == 0:
        raise ConfigError(f"transition: must be a square matrix; got shape {p.shape}")
    if not np.all(np.isfinite(p)) or np.any(p < 0) or not np.allclose(p.sum(axis=1), 1.0):
        raise ConfigError(f"transition: rows must be probabilities summing to 1; got {p.tolist()}")
    return p


class ScheduledGraphs:
    """Graph k of K from ``times[k]`` on (``times[0]`` must be 0).

    Args:
        times: shape (K,) [s], increasing, the first 0.
    """

    def __init__(self, times: Sequence[float]) -> None:
        self.times = check_times(times)

    def index(self, time: float) -> int:
        """Which graph holds at ``time`` [s]."""
        return max(int(np.searchsorted(self.times, time, side="right")) - 1, 0)


class MarkovGraphs:
    """A Markov chain over K graphs, one transition every ``period`` seconds.

    Args:
        transition: shape (K, K), row-stochastic: ``transition[a, b]`` is the probability of
            going from graph a to graph b at each period.
        period: [s] > 0.
        rng: the generator of the chain's draws (seeded by the caller).
        start: the graph at time 0.

    The chain's path is drawn as time advances and kept, so :meth:`index` may be asked
    any time, in any order, and answers the same path.
    """

    def __init__(
        self,
        transition: np.ndarray,
        *,
        period: float,
        rng: np.random.Generator,
        start: int = 0,
    ) -> None:
        p = check_transition(transition)
        k = p.shape[0]
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"markov graphs: period must be > 0 s; got {period}")
        if not 0 <= start < k:
            raise ConfigError(f"markov graphs: start graph {start} out of range; valid: 0..{k - 1}")
        self.transition = p
        self.period = float(period)
        self._cum = np.cumsum(p, axis=1)
        self._rng = rng
        self._path = [int(start)]

    def index(self, time: float) -> int:
        """Which graph holds at ``time`` [s]."""
        step = max(int(np.floor(time / self.period + 1e-9)), 0)
        while len(self._path) <= step:
            u = self._rng.random()
            row = self._cum[self._path[-1]]
            self._path.append(min(int(np.searchsorted(row, u, side="right")), row.size - 1))
        return self._path[step]


#: What can happen to a drone: ``join`` (in from then on; absent before, if it is the
#: drone's first event), ``leave`` (out, and it says so: its neighbours drop its state at
#: once), ``fail`` (out, silently: its neighbours keep its last state, which ages).
MEMBER_EVENTS = ("join", "leave", "fail")


@dataclass(frozen=True)
class MemberEvent:
    """One change of the swarm's membership.

    Attributes:
        time: [s] >= 0.
        drone: the drone's index.
        kind: one of :data:`MEMBER_EVENTS`.
        falls: for ``fail``: the drone's rotors stop too (it falls), where the simulation
            flies the planner that reads the events; otherwise its radio alone fails.
    """

    time: float
    drone: int
    kind: str
    falls: bool = False

    def __post_init__(self) -> None:
        if not (isinstance(self.time, int | float) and np.isfinite(self.time) and self.time >= 0):
            raise ConfigError(f"time: must be a finite number >= 0 s, got {self.time!r}")
        if isinstance(self.drone, bool) or not isinstance(self.drone, int) or self.drone < 0:
            raise ConfigError(f"drone: must be a drone index >= 0, got {self.drone!r}")
        if self.kind not in MEMBER_EVENTS:
            raise ConfigError(
                f"kind: unknown member event {self.kind!r}; valid: {', '.join(MEMBER_EVENTS)}"
            )
        if not isinstance(self.falls, bool):
            raise ConfigError(f"falls: must be true or false, got {self.falls!r}")
        if self.falls and self.kind != "fail":
            raise ConfigError(f"falls: only a fail event falls, not a {self.kind}")


class Membership:
    """Which drones are in the swarm at each time, from a list of events.

    A drone whose first event is ``join`` is absent until then; every other drone is in
    from time 0.  An event takes effect at its time (inclusive).

    Args:
        n: number of drones.
        events: the events, in any order.
    """

    def __init__(self, n: int, events: Sequence[MemberEvent] = ()) -> None:
        self.n = _count(n)
        for e in events:
            if e.drone >= self.n:
                raise ConfigError(
                    f"member event for drone {e.drone}: out of range; valid: 0..{self.n - 1}"
                )
        self.events = sorted(events, key=lambda e: (e.time, e.drone))
        self._initial = np.ones(self.n, dtype=bool)
        seen: set[int] = set()
        for e in self.events:
            if e.drone not in seen and e.kind == "join":
                self._initial[e.drone] = False
            seen.add(e.drone)
        self._times = np.array([e.time for e in self.events])

    def active(self, time: float) -> np.ndarray:
        """Shape (N,) bool: the drones in the swarm at ``time`` [s]."""
        out = self._initial.copy()
        for e in self.events[: int(np.searchsorted(self._times, time, side="right"))]:
            out[e.drone] = e.kind == "join"
        return out

    def departed(self, time: float) -> np.ndarray:
        """Shape (N,) bool: the drones whose latest event by ``time`` [s] is ``leave``."""
        return self._latest(time, "leave")

    def failed(self, time: float) -> np.ndarray:
        """Shape (N,) bool: the drones whose latest event by ``time`` [s] is ``fail``."""
        return self._latest(time, "fail")

    def fallen(self, time: float) -> np.ndarray:
        """Shape (N,) bool: the drones whose latest event by ``time`` [s] is a ``fail`` that
        ``falls``."""
        return self._latest(time, "fail", falls=True)

    def _latest(self, time: float, kind: str, *, falls: bool = False) -> np.ndarray:
        out = np.zeros(self.n, dtype=bool)
        for e in self.events[: int(np.searchsorted(self._times, time, side="right"))]:
            out[e.drone] = e.kind == kind and (e.falls or not falls)
        return out
