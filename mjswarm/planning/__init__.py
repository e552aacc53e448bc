"""Planning: leader paths, formation slots and consensus, potential fields, planners.

:data:`PLANNERS` names every planner a mission (``planner.type``) or the
command line (``--planner``) can choose:

- ``paper``: the paper's method, the leader's path or target, consensus
  formation references and the potential field (``apf``) on each reference;
- ``none``: the same references with no avoidance at all (no obstacle or
  inter-agent repulsion): the counterfactual run for any world;
- ``guided``: a global guide around the obstacles as they are, a formation that
  shrinks or files into a line where it does not fit, deadlock handling, and the
  paper's field on each reference (:mod:`mjswarm.planning.guided`);
- ``orca``: 3-D optimal reciprocal collision avoidance towards the formation's slots
  (:mod:`mjswarm.planning.orca`), a baseline;
- ``flocking``: Olfati-Saber's flocking to the leader's goal
  (:mod:`mjswarm.planning.flocking`), a baseline.

Add one with ``PLANNERS.register("mine", PlannerType(build_mine))`` where
``build_mine(mission, airframe, dt_control)`` returns a
:class:`~mjswarm.planning.base.Planner`; a planner with settings of its own
names their dataclass (``PlannerType(build_mine, MySettings)``), which the
mission's ``planner.mine`` section fills.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mjswarm.planning.base import MissionInputs, Planner
from mjswarm.planning.baseline_settings import FlockingSettings, OrcaSettings
from mjswarm.planning.settings import GuidedSettings
from mjswarm.registry import Registry

if TYPE_CHECKING:
    from mjswarm.planning.planner import PaperSettings
    from mjswarm.vehicle.airframe import Airframe

__all__ = ["PLANNERS", "Planner", "PlannerType", "paper_settings"]


@dataclass(frozen=True)
class PlannerType:
    """A registered planner.

    Attributes:
        build: ``(mission, airframe, dt_control) -> Planner``; the mission is read through
            :class:`~mjswarm.planning.base.MissionInputs`.
        settings: the dataclass of the planner's own settings (``planner.NAME``), if any.
        slots: whether the followers fly to their formation slots (a flock's shape is its
            lattice's, not the slots'): where a mission states no end positions, a run's
            verdict then judges each follower at its slot at the end
            (:func:`mjswarm.io.metrics.compute_metrics`).
    """

    build: Callable[[MissionInputs, Airframe, float], Planner]
    settings: type | None = None
    slots: bool = True


def paper_settings(mission: MissionInputs) -> PaperSettings:
    """The paper planner's settings from a mission (its formation, leader and ``apf``)."""
    from mjswarm.network import NetworkSettings
    from mjswarm.planning.paths import LEADER_PATHS, PathContext
    from mjswarm.planning.planner import PaperSettings

    leader = mission.drones.leader
    spec = mission.leader
    context = PathContext(
        start=np.asarray(mission.drones.start[leader], dtype=np.float64),
        yaw=float(mission.drones.start_yaw[leader]),
        speed=float(spec.speed),
    )
    return PaperSettings(
        offsets=np.asarray(mission.formation.offsets, dtype=np.float64),
        leader=int(leader),
        start_yaw=np.asarray(mission.drones.start_yaw, dtype=np.float64),
        gains=mission.formation.gains,
        apf=mission.apf_settings,
        path=LEADER_PATHS.get(spec.path).build(spec.settings, context),
        leader_speed=float(spec.speed),
        yaw=spec.yaw,
        network=getattr(mission, "network", None) or NetworkSettings(),
        seed=int(getattr(mission, "seed", 0)),
    )


def _paper(mission: MissionInputs, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.planner import MissionPlanner

    return MissionPlanner(paper_settings(mission), airframe=airframe, dt=dt)


def _none(mission: MissionInputs, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.planner import MissionPlanner

    settings = paper_settings(mission)
    off = dataclasses.replace(settings, apf=dataclasses.replace(settings.apf, field="off"))
    return MissionPlanner(off, airframe=airframe, dt=dt)


def _guided(mission: MissionInputs, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.guided import GuidedPlanner

    settings = mission.planner_settings.get("guided") or GuidedSettings()
    safety = getattr(mission, "safety", None)
    margin = float(safety.margin) if safety is not None and safety.active("guided") else None
    return GuidedPlanner(
        paper_settings(mission),
        settings,
        filter_margin=margin,
        obstacles=mission.obstacles,
        lower=np.asarray(mission.arena.lower, dtype=np.float64),
        upper=np.asarray(mission.arena.upper, dtype=np.float64),
        airframe=airframe,
        dt=dt,
        # a mission that says where each drone ends (a swap) keeps each on its own slot
        reassign=getattr(mission.formation, "expected_final", None) is None,
    )


def _orca(mission: MissionInputs, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.orca import OrcaPlanner

    settings = mission.planner_settings.get("orca") or OrcaSettings()
    return OrcaPlanner(paper_settings(mission), settings, airframe=airframe, dt=dt)


def _flocking(mission: MissionInputs, airframe: Airframe, dt: float) -> Planner:
    from mjswarm.planning.flocking import FlockingPlanner

    settings = mission.planner_settings.get("flocking") or FlockingSettings()
    return FlockingPlanner(paper_settings(mission), settings, airframe=airframe, dt=dt)


PLANNERS: Registry[PlannerType] = Registry("planner")
PLANNERS.register("paper", PlannerType(_paper))
PLANNERS.register("none", PlannerType(_none))
PLANNERS.register("guided", PlannerType(_guided, GuidedSettings))
PLANNERS.register("orca", PlannerType(_orca, OrcaSettings))
PLANNERS.register("flocking", PlannerType(_flocking, FlockingSettings, slots=False))
