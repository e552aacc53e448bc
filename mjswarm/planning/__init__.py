"""Planning: leader paths, formation slots and consensus, potential fields, planners.

:data:`PLANNERS` names every planner a mission (``planner.type``) or the
command line (``--planner``) can choose:

- ``paper``: the paper's method, the leader's path or target, consensus
  formation references and the potential field (``apf``) on each reference;
- ``none``: the same references with no avoidance at all (no obstacle or
  inter-agent repulsion): the counterfactual run for any world.

Add one with ``PLANNERS.register("mine", PlannerType(build_mine))`` where
``build_mine(mission, airframe, dt_control)`` returns a
:class:`~mjswarm.planning.base.Planner`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mjswarm.planning.base import Planner
from mjswarm.registry import Registry

if TYPE_CHECKING:
    from mjswarm.vehicle.airframe import Airframe

__all__ = ["PLANNERS", "Planner", "PlannerType"]


@dataclass(frozen=True)
class PlannerType:
    """A registered planner.

    Attributes:
        build: ``(mission, airframe, dt_control) -> Planner``.
    """

    build: Callable[[Any, Airframe, float], Planner]


def _paper(mission: Any, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.planner import MissionPlanner

    return MissionPlanner(mission, airframe=airframe, dt=dt)


def _none(mission: Any, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.apf import APFSettings
    from mjswarm.planning.planner import MissionPlanner

    apf = mission.apf_settings
    off: Any = (
        dataclasses.replace(apf, field="off")
        if isinstance(apf, APFSettings)
        else {**dict(apf), "field": "off"}
    )
    return MissionPlanner(dataclasses.replace(mission, apf_settings=off), airframe=airframe, dt=dt)


PLANNERS: Registry[PlannerType] = Registry("planner")
PLANNERS.register("paper", PlannerType(_paper))
PLANNERS.register("none", PlannerType(_none))
