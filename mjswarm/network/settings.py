"""The network's settings: one frozen dataclass, and its parser from a mapping.

The defaults are the ideal network: every drone sends its state at every exchange, to its
neighbours in the paper's chain, and every message arrives at once.  The parser
(:func:`network_settings`) takes the shape a mission file would give::

    rate_hz: 50                       # per drone, or a list of N rates; omitted: every tick
    delay: {type: exponential, minimum: 0.005, mean: 0.05}
    loss: {type: gilbert_elliott, p_good_bad: 0.02, p_bad_good: 0.25}
    range: {type: log_distance, exponent: 2.7}
    line_of_sight: true
    bandwidth_bps: 250000
    graph: {type: range, radius: 8.0}
    switching: {type: markov, graphs: [{type: chain}, {type: complete}],
                transition: [[0.9, 0.1], [0.5, 0.5]], period: 1.0}
    events: [{time: 10.0, drone: 0, kind: fail}]
    leader_loss: {policy: elect, timeout: 0.5}
    window: 0.25                      # the record's delivering graph [s]

and rejects an unknown key in one line that lists the valid ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.network.graphs import GRAPHS, MemberEvent, check_times, check_transition
from mjswarm.network.links import (
    DELAYS,
    LOSSES,
    RANGES,
    BernoulliLoss,
    ConstantDelay,
    DelayModel,
    DiskRange,
    LossModel,
    NoLoss,
    RangeModel,
    UnlimitedRange,
)
from mjswarm.network.log import DEFAULT_WINDOW
from mjswarm.registry import Registry
from mjswarm.settings import check_boolean, check_number, settings_from_mapping

__all__ = [
    "LEADER_LOSS",
    "SWITCHING",
    "GraphSettings",
    "LeaderLossSettings",
    "NetworkSettings",
    "SwitchingSettings",
    "changed_models",
    "network_settings",
    "with_overrides",
]

#: How the graph may switch (``network.switching.type``): ``none`` (``graph`` holds
#: throughout), ``scheduled`` (``graphs[k]`` from ``times[k]`` on), ``markov`` (a Markov
#: chain over ``graphs`` with matrix ``transition``, one step every ``period`` seconds).
SWITCHING: Registry[str] = Registry("graph switching")
for _name in ("none", "scheduled", "markov"):
    SWITCHING.register(_name, _name)


@dataclass(frozen=True, kw_only=True)
class GraphSettings:
    """One communication graph.

    Attributes:
        type: a name of :data:`~mjswarm.network.graphs.GRAPHS`: ``chain`` (the paper's),
            ``complete``, ``edges`` (directed, from ``edges``), ``range`` (every pair within
            ``radius``, recomputed from the positions at each exchange).
        edges: for ``edges``, pairs ``(i, j)``: drone i listens to drone j.
        radius: for ``range`` [m].
    """

    type: str = "chain"
    edges: tuple[tuple[int, int], ...] = ()
    radius: float = 10.0

    def __post_init__(self) -> None:
        GRAPHS.get(self.type)
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))

        def index(a: object) -> bool:
            return isinstance(a, int | np.integer) and not isinstance(a, bool) and bool(a >= 0)

        edges = self.edges
        if not all(
            isinstance(e, tuple | list) and len(e) == 2 and all(index(a) for a in e) for e in edges
        ):
            raise ConfigError(f"edges: expected pairs of drone indices [i, j], got {edges!r}")
        object.__setattr__(self, "edges", tuple((int(i), int(j)) for i, j in edges))

    def build(self, n: int, *, leader: int = 0, positions: np.ndarray | None = None) -> np.ndarray:
        """The adjacency matrix, shape (N, N); ``positions`` (N, 3) [m] for ``range``."""
        return GRAPHS.get(self.type)(
            n, leader=leader, edges=self.edges, radius=self.radius, positions=positions
        )


@dataclass(frozen=True, kw_only=True)
class SwitchingSettings:
    """How the graph switches (see :data:`SWITCHING`).

    Attributes:
        type: ``none``, ``scheduled`` or ``markov``.
        graphs: the graphs switched between (for ``scheduled`` and ``markov``).
        times: for ``scheduled``, shape (K,) [s]: graph k from times[k] on, times[0] = 0.
        transition: for ``markov``, shape (K, K), row-stochastic.
        period: for ``markov``, the time between two steps of the chain [s].
    """

    type: str = "none"
    graphs: tuple[GraphSettings, ...] = ()
    times: tuple[float, ...] = ()
    transition: tuple[tuple[float, ...], ...] = ()
    period: float = 1.0

    def __post_init__(self) -> None:
        SWITCHING.get(self.type)
        object.__setattr__(self, "period", check_number(self.period, "period", positive=True))
        k = len(self.graphs)
        if self.type == "none":
            return
        if k == 0:
            raise ConfigError(f"graphs: switching {self.type} needs at least one graph")
        if self.type == "scheduled":
            if len(self.times) != k:
                raise ConfigError(f"times: one start time per graph ({k}); got {len(self.times)}")
            check_times(self.times)
        if self.type == "markov":
            p = check_transition(self.transition)
            if p.shape != (k, k):
                raise ConfigError(f"transition: expected shape ({k}, {k}), got {p.shape}")


#: What the followers do when they lose the leader (``network.leader_loss.policy``):
#: ``dead_reckon`` (fly on, on slots dead-reckoned from its last message), ``hold`` (hover
#: at the last reference), ``land`` (descend to the floor where they are), ``elect`` (the
#: lowest-index follower still heard from leads to the target; the formation re-forms
#: around it).
LEADER_LOSS = ("dead_reckon", "hold", "land", "elect")


@dataclass(frozen=True, kw_only=True)
class LeaderLossSettings:
    """What the followers do when the leader falls silent.

    Attributes:
        policy: one of :data:`LEADER_LOSS`.
        timeout: [s] > 0, a follower takes the leader for lost when the newest message it
            holds of it is older than this (it must exceed the links' delay).
        land_speed: [m/s] > 0, the descent speed of ``land``.
    """

    policy: str = "dead_reckon"
    timeout: float = 0.5
    land_speed: float = 0.5

    def __post_init__(self) -> None:
        if self.policy not in LEADER_LOSS:
            raise ConfigError(
                f"policy: unknown leader-loss policy {self.policy!r}; valid: "
                f"{', '.join(LEADER_LOSS)}"
            )
        for name in ("timeout", "land_speed"):
            value = check_number(getattr(self, name), name, positive=True)
            object.__setattr__(self, name, value)


@dataclass(frozen=True, kw_only=True)
class NetworkSettings:
    """Everything about the network; the defaults are today's ideal network.

    Attributes:
        rate_hz: each drone's broadcast rate [Hz]: one number for all, a tuple of N, or
            None (default): every exchange (every control tick).  A drone sends at most
            once per exchange, the state it has then.
        delay: a :data:`~mjswarm.network.links.DELAYS` model (default constant 0 s).
        loss: a :data:`~mjswarm.network.links.LOSSES` model (default none).
        range: a :data:`~mjswarm.network.links.RANGES` model (default unlimited).
        line_of_sight: an obstacle between sender and receiver blocks the message.
        duplicate: probability (0-1) that a delivered message arrives a second time (a
            retransmission whose acknowledgement was lost), ``duplicate_delay`` later.
        duplicate_delay: [s] >= 0.
        bandwidth_bps: each drone's radio rate [bit/s]: one number for all, a tuple of N,
            or None (default): unlimited.  A message occupies its sender's radio for
            ``8 message_bytes / bandwidth_bps`` seconds;
            messages wait in a queue of ``queue`` places and are dropped when it is full.
        message_bytes: the size of one message [byte] (64: a timestamped 13-number state
            in float32 plus a header).
        queue: messages a drone's radio can hold waiting (>= 1).
        graph: the communication graph (default: the paper's chain).
        switching: how the graph switches (default: it does not).
        events: drones joining, leaving or failing.
        leader_loss: what the followers do when the leader is lost.
        window: [s] > 0, the record's sampling period and the window of its delivering
            graph (:mod:`~mjswarm.network.log`).
    """

    rate_hz: float | tuple[float, ...] | None = None
    delay: DelayModel = field(default_factory=ConstantDelay)
    loss: LossModel = field(default_factory=NoLoss)
    range: RangeModel = field(default_factory=UnlimitedRange)
    line_of_sight: bool = False
    duplicate: float = 0.0
    duplicate_delay: float = 0.0
    bandwidth_bps: float | tuple[float, ...] | None = None
    message_bytes: int = 64
    queue: int = 16
    graph: GraphSettings = field(default_factory=GraphSettings)
    switching: SwitchingSettings = field(default_factory=SwitchingSettings)
    events: tuple[MemberEvent, ...] = ()
    leader_loss: LeaderLossSettings = field(default_factory=LeaderLossSettings)
    window: float = DEFAULT_WINDOW

    def __post_init__(self) -> None:
        object.__setattr__(self, "window", check_number(self.window, "window", positive=True))
        for name in ("rate_hz", "bandwidth_bps"):
            value = getattr(self, name)
            if value is not None:
                several = isinstance(value, tuple)
                checked = tuple(
                    check_number(v, name, positive=True) for v in (value if several else (value,))
                )
                object.__setattr__(self, name, checked if several else checked[0])
        object.__setattr__(
            self, "line_of_sight", check_boolean(self.line_of_sight, "line_of_sight")
        )
        object.__setattr__(
            self, "duplicate", check_number(self.duplicate, "duplicate", minimum=0.0, maximum=1.0)
        )
        object.__setattr__(
            self,
            "duplicate_delay",
            check_number(self.duplicate_delay, "duplicate_delay", minimum=0.0),
        )
        for name in ("message_bytes", "queue"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name}: must be an integer >= 1, got {value!r}")
        for name, registry in (("delay", DELAYS), ("loss", LOSSES), ("range", RANGES)):
            model = getattr(self, name)
            if type(model) not in {registry.get(k) for k in registry.names()}:
                raise ConfigError(
                    f"{name}: expected a {registry.kind} model, one of "
                    f"{', '.join(registry.names())}; got {model!r}"
                )

    @property
    def ideal(self) -> bool:
        """True when every message is sent at every exchange and delivered at once."""
        return (
            self.rate_hz is None
            and isinstance(self.delay, ConstantDelay)
            and self.delay.delay == 0.0
            and isinstance(self.loss, NoLoss)
            and isinstance(self.range, UnlimitedRange)
            and not self.line_of_sight
            and self.duplicate == 0.0
            and self.bandwidth_bps is None
            and not self.events
        )

    @property
    def fixed_ideal(self) -> bool:
        """True when the network is :attr:`ideal` and its graph fixed (it neither switches
        nor follows the range): every listener holds every state of now, on one graph."""
        fixed = self.switching.type == "none" and self.graph.type != "range"
        return self.ideal and fixed

    def rates(self, n: int) -> np.ndarray | None:
        """Shape (N,) broadcast rates [Hz], or None (every exchange)."""
        return _per_drone(self.rate_hz, n, "rate_hz")

    def transmit_times(self, n: int) -> np.ndarray | None:
        """Shape (N,) time one message holds each drone's radio [s], or None (unlimited)."""
        bandwidth = _per_drone(self.bandwidth_bps, n, "bandwidth_bps")
        return None if bandwidth is None else 8.0 * self.message_bytes / bandwidth


def _per_drone(value: float | tuple[float, ...] | None, n: int, name: str) -> np.ndarray | None:
    """A setting given for all drones or per drone, as shape (N,); None stays None."""
    if value is None:
        return None
    if isinstance(value, tuple):
        if len(value) != n:
            raise ConfigError(f"network.{name}: one value per drone ({n}); got {len(value)}")
        return np.asarray(value, dtype=np.float64)
    return np.full(n, float(value))


# ------------------------------------------------------------------------------ parser


def _valid(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls) if f.init]


def _mapping(data: Any, where: str) -> Mapping[str, Any]:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
    return data


def _model(registry: Registry[type], data: Any, where: str, default: type) -> Any:
    """A registered model from ``{type: NAME, ...settings}`` (or a bare ``NAME``)."""
    if data is None:
        return default()
    if isinstance(data, str):
        data = {"type": data}
    data = _mapping(data, where)
    name = data.get("type")
    if name is None:
        raise ConfigError(f"{where}.type: missing; valid: {', '.join(registry.names())}")
    if name not in registry:
        raise ConfigError(
            f"{where}.type: unknown {registry.kind} {name!r}; valid: {', '.join(registry.names())}"
        )
    rest = {k: v for k, v in data.items() if k != "type"}
    return settings_from_mapping(registry.get(name), rest, where)


def _graph(data: Any, where: str) -> GraphSettings:
    data = _mapping(data, where)
    if "type" in data and data["type"] not in GRAPHS:
        raise ConfigError(
            f"{where}.type: unknown graph {data['type']!r}; valid: {', '.join(GRAPHS.names())}"
        )
    return settings_from_mapping(GraphSettings, data, where)


def _switching(data: Any, where: str) -> SwitchingSettings:
    data = dict(_mapping(data, where))
    if "type" in data and data["type"] not in SWITCHING:
        raise ConfigError(
            f"{where}.type: unknown graph switching {data['type']!r}; "
            f"valid: {', '.join(SWITCHING.names())}"
        )
    graphs = data.get("graphs", ())
    if not isinstance(graphs, list | tuple):
        raise ConfigError(f"{where}.graphs: expected a list of graphs")
    data["graphs"] = tuple(_graph(g, f"{where}.graphs[{k}]") for k, g in enumerate(graphs))
    return settings_from_mapping(SwitchingSettings, data, where)


def _events(data: Any, where: str) -> tuple[MemberEvent, ...]:
    if data is None:
        return ()
    if not isinstance(data, list | tuple):
        raise ConfigError(f"{where}: expected a list of {{time, drone, kind}}")
    return tuple(settings_from_mapping(MemberEvent, e, f"{where}[{k}]") for k, e in enumerate(data))


def network_settings(data: Any, where: str = "network") -> NetworkSettings:
    """:class:`NetworkSettings` from a mapping (a mission's ``network:`` section) or None.

    Raises:
        ConfigError: one line naming ``where`` and the key, for an unknown key (listing the
            valid ones), an unknown model name (listing the valid ones) or a bad value.
    """
    if isinstance(data, NetworkSettings):
        return data
    data = _mapping(data, where)
    valid = _valid(NetworkSettings)
    for key in data:
        if key not in valid:
            raise ConfigError(f"{where}.{key}: unknown key; valid keys here: {', '.join(valid)}")
    out = dict(data)
    out["delay"] = _model(DELAYS, data.get("delay"), f"{where}.delay", ConstantDelay)
    out["loss"] = _model(LOSSES, data.get("loss"), f"{where}.loss", NoLoss)
    out["range"] = _model(RANGES, data.get("range"), f"{where}.range", UnlimitedRange)
    out["graph"] = _graph(data.get("graph"), f"{where}.graph")
    out["switching"] = _switching(data.get("switching"), f"{where}.switching")
    out["events"] = _events(data.get("events"), f"{where}.events")
    out["leader_loss"] = settings_from_mapping(
        LeaderLossSettings, data.get("leader_loss"), f"{where}.leader_loss"
    )
    return settings_from_mapping(NetworkSettings, out, where)


def with_overrides(
    settings: NetworkSettings,
    *,
    delay_ms: float | None = None,
    loss: float | None = None,
    comm_range: float | None = None,
) -> NetworkSettings:
    """``settings`` with the command line's ``--delay``, ``--loss``, ``--comm-range``.

    Args:
        settings: the mission's network.
        delay_ms: every link's delay [ms], constant (the delay model replaced); None: kept.
        loss: each message lost independently with this probability (the loss model
            replaced; 0: no loss); None: kept.
        comm_range: [m] a disk range of this radius (the range model replaced); None: kept.

    ``delay_ms=0, loss=0`` on a mission without a ``network`` section is the ideal network.
    """
    changes: dict[str, Any] = {}
    if delay_ms is not None:
        ms = check_number(delay_ms, "--delay", minimum=0.0)
        changes["delay"] = ConstantDelay(delay=ms / 1000.0)
    if loss is not None:
        p = check_number(loss, "--loss", minimum=0.0, maximum=1.0)
        changes["loss"] = BernoulliLoss(probability=p) if p > 0.0 else NoLoss()
    if comm_range is not None:
        changes["range"] = DiskRange(radius=check_number(comm_range, "--comm-range", positive=True))
    return dataclasses.replace(settings, **changes) if changes else settings


def changed_models(now: NetworkSettings, was: NetworkSettings) -> dict[str, Any]:
    """The link models (``delay``, ``loss``, ``range``) of ``now`` that differ from ``was``,
    as a mission's ``network:`` section writes them (``{type: NAME, ...settings}``)."""
    out: dict[str, Any] = {}
    for key, registry in (("delay", DELAYS), ("loss", LOSSES), ("range", RANGES)):
        model = getattr(now, key)
        if model != getattr(was, key):
            name = next(k for k in registry.names() if registry.get(k) is type(model))
            out[key] = {"type": name, **dataclasses.asdict(model)}
    return out
