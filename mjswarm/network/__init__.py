"""The network between the drones: messages, links, graphs (see docs/network.md).

What each drone knows of the others is what it received: every drone broadcasts
timestamped states at its own rate through links with delay, loss, range, line of sight
and a bandwidth limit, over a communication graph that may switch and lose or gain
drones.  The defaults are the ideal network (everything delivered at once).

- :mod:`~mjswarm.network.settings`: :class:`NetworkSettings` and its parser;
- :mod:`~mjswarm.network.links`: delay, loss and range models (registries
  :data:`DELAYS`, :data:`LOSSES`, :data:`RANGES`);
- :mod:`~mjswarm.network.graphs`: the graphs (:data:`GRAPHS`), switching, membership,
  algebraic connectivity;
- :mod:`~mjswarm.network.sight`: line of sight by MuJoCo's ray casts (the package's only
  MuJoCo import);
- :mod:`~mjswarm.network.bus`: messages in flight and each drone's inbox;
- :mod:`~mjswarm.network.log`: what happened on the network (delivery, message ages,
  lambda_2 of the links that delivered, over time);
- :mod:`~mjswarm.network.exchange`: :class:`Network`, the stages together.

No import of planning, control or the simulation loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mjswarm.network.bus import Delivery, Inbox, MessageBus
from mjswarm.network.exchange import LinkCounts, Network, Sight
from mjswarm.network.graphs import (
    GRAPHS,
    MarkovGraphs,
    MemberEvent,
    Membership,
    ScheduledGraphs,
    algebraic_connectivity,
    chain,
    complete,
    from_edges,
    laplacian,
    range_graph,
    spectral_radius,
)
from mjswarm.network.links import DELAYS, LOSSES, RANGES
from mjswarm.network.log import NetworkLog, NetworkRecord
from mjswarm.network.settings import (
    LEADER_LOSS,
    SWITCHING,
    GraphSettings,
    LeaderLossSettings,
    NetworkSettings,
    SwitchingSettings,
    network_settings,
)

if TYPE_CHECKING:
    from mjswarm.network.sight import LineOfSight


def __getattr__(name: str) -> object:
    # MuJoCo is imported only by whoever asks for line of sight (planning imports the graphs)
    if name == "LineOfSight":
        from mjswarm.network.sight import LineOfSight

        return LineOfSight
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "DELAYS",
    "GRAPHS",
    "LEADER_LOSS",
    "LOSSES",
    "RANGES",
    "SWITCHING",
    "Delivery",
    "GraphSettings",
    "Inbox",
    "LeaderLossSettings",
    "LineOfSight",
    "LinkCounts",
    "MarkovGraphs",
    "MemberEvent",
    "Membership",
    "MessageBus",
    "Network",
    "NetworkLog",
    "NetworkRecord",
    "NetworkSettings",
    "ScheduledGraphs",
    "Sight",
    "SwitchingSettings",
    "algebraic_connectivity",
    "chain",
    "complete",
    "from_edges",
    "laplacian",
    "network_settings",
    "range_graph",
    "spectral_radius",
]
