"""mjswarm: multi-quadrotor formation flight in MuJoCo.

The public API (see ``docs/api.md``)::

    import mjswarm

    scene = mjswarm.load_scene("scenes/hexagon_dynamic.xml")   # or a mission .yaml
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(20.0, hooks=[rec])
    metrics = mjswarm.compute_metrics(rec.recording())

Names are imported on first use, so ``import mjswarm`` stays cheap and does not
import MuJoCo (the OpenGL backend must be chosen before MuJoCo is loaded).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

from mjswarm.errors import ConfigError, MjswarmError, RecordingError, SceneError

#: public name -> module that defines it
_LAZY: dict[str, str] = {
    # scenes and missions
    "Scene": "mjswarm.scene.builder",
    "load_scene": "mjswarm.scene.builder",
    "build_scene": "mjswarm.scene.builder",
    "Mission": "mjswarm.scene.mission",
    "load_mission": "mjswarm.scene.mission",
    "mission_from_dict": "mjswarm.scene.mission",
    "perturbed": "mjswarm.scene.mission",
    # the loop
    "Simulation": "mjswarm.sim.simulation",
    "DivergedError": "mjswarm.sim.simulation",
    "SimView": "mjswarm.sim.hooks",
    "Hook": "mjswarm.sim.hooks",
    "Tick": "mjswarm.sim.hooks",
    # values
    "DroneState": "mjswarm.state",
    "Reference": "mjswarm.state",
    "WorldState": "mjswarm.state",
    # roles and registries
    "Controller": "mjswarm.control.base",
    "CONTROLLERS": "mjswarm.control",
    "ControllerType": "mjswarm.control",
    "Planner": "mjswarm.planning.base",
    "PLANNERS": "mjswarm.planning",
    "PlannerType": "mjswarm.planning",
    "Force": "mjswarm.vehicle.forces",
    "ForceContext": "mjswarm.vehicle.forces",
    "SubstepState": "mjswarm.vehicle.forces",
    "FORCES": "mjswarm.vehicle.forces",
    "Airframe": "mjswarm.vehicle.airframe",
    "AIRFRAMES": "mjswarm.vehicle.airframe",
    "LEADER_PATHS": "mjswarm.planning.paths",
    "MOTIONS": "mjswarm.world.motions",
    "SHAPES": "mjswarm.world.shapes",
    "WORLD_FAMILIES": "mjswarm.world.families",
    "Registry": "mjswarm.registry",
    # recordings and metrics
    "Recorder": "mjswarm.io.record",
    "Recording": "mjswarm.io.record",
    "load_recording": "mjswarm.io.record",
    "compute_metrics": "mjswarm.io.metrics",
    # runs
    "Overrides": "mjswarm.experiments.overrides",
}

__all__ = [
    "ConfigError",
    "MjswarmError",
    "RecordingError",
    "SceneError",
    "__version__",
    "Scene",
    "load_scene",
    "build_scene",
    "Mission",
    "load_mission",
    "mission_from_dict",
    "perturbed",
    "Simulation",
    "DivergedError",
    "SimView",
    "Hook",
    "Tick",
    "DroneState",
    "Reference",
    "WorldState",
    "Controller",
    "CONTROLLERS",
    "ControllerType",
    "Planner",
    "PLANNERS",
    "PlannerType",
    "Force",
    "ForceContext",
    "SubstepState",
    "FORCES",
    "Airframe",
    "AIRFRAMES",
    "LEADER_PATHS",
    "MOTIONS",
    "SHAPES",
    "WORLD_FAMILIES",
    "Registry",
    "Recorder",
    "Recording",
    "load_recording",
    "compute_metrics",
    "Overrides",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mjswarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:
    from mjswarm.control import CONTROLLERS, ControllerType
    from mjswarm.control.base import Controller
    from mjswarm.experiments.overrides import Overrides
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder, Recording, load_recording
    from mjswarm.planning import PLANNERS, PlannerType
    from mjswarm.planning.base import Planner
    from mjswarm.planning.paths import LEADER_PATHS
    from mjswarm.registry import Registry
    from mjswarm.scene.builder import Scene, build_scene, load_scene
    from mjswarm.scene.mission import Mission, load_mission, mission_from_dict, perturbed
    from mjswarm.sim.hooks import Hook, SimView, Tick
    from mjswarm.sim.simulation import DivergedError, Simulation
    from mjswarm.state import DroneState, Reference, WorldState
    from mjswarm.vehicle.airframe import AIRFRAMES, Airframe
    from mjswarm.vehicle.forces import FORCES, Force, ForceContext, SubstepState
    from mjswarm.world.families import WORLD_FAMILIES
    from mjswarm.world.motions import MOTIONS
    from mjswarm.world.shapes import SHAPES
