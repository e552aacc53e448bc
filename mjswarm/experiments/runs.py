"""Running a scene from Python: the steps the CLI takes, as library functions.

:func:`prepare` loads a scene or mission, applies a seeded perturbation and the
controller / field overrides; :func:`run_metrics` flies it and returns its
metrics (what ``mjswarm sweep`` runs in each worker).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco

from mjswarm.scene.builder import build_model, build_xml, load_scene
from mjswarm.scene.mission import Mission, perturbed


@dataclass(frozen=True)
class Prepared:
    """A scene ready to simulate.

    Attributes:
        model: compiled model.
        mission: its mission, after perturbation and overrides.
        xml: the scene's MJCF (what a recording stores).
        seed: the run's seed.
    """

    model: mujoco.MjModel
    mission: Mission
    xml: str
    seed: int


def prepare(
    scene: str | Path,
    *,
    seed: int | None = None,
    perturb: float = 0.0,
    controller: str | None = None,
    apf: str | None = None,
) -> Prepared:
    """Load ``scene`` (``.xml`` or ``.yaml``) for one run.

    Args:
        scene: scene or mission file.
        seed: the run's seed (default: the mission's).
        perturb: move drone and obstacle starts by up to this many metres (0: none).
        controller: ``"mpc"`` or ``"baseline"`` to override the mission's.
        apf: ``"improved"``, ``"classic"`` or ``"off"`` to override the field.
    """
    model, mission, xml = load_scene(scene)
    run_seed = mission.seed if seed is None else int(seed)
    if perturb:
        mission = perturbed(mission, seed=run_seed, amount=perturb)
        xml = build_xml(mission)
        model = build_model(mission)
    changes: dict[str, Any] = {}
    if controller:
        changes["controller"] = controller
    if apf:
        changes["apf_settings"] = dict(mission.apf_settings, field=apf)
    if changes:
        mission = dataclasses.replace(mission, **changes)
    return Prepared(model=model, mission=mission, xml=xml, seed=run_seed)


def run_metrics(
    scene: str | Path,
    *,
    seed: int | None = None,
    perturb: float = 0.0,
    duration: float | None = None,
    controller: str | None = None,
    apf: str | None = None,
) -> dict[str, Any]:
    """Fly ``scene`` once (no video) and return :func:`mjswarm.io.metrics.compute_metrics`."""
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    prep = prepare(scene, seed=seed, perturb=perturb, controller=controller, apf=apf)
    length = duration or prep.mission.timing.duration
    sim = Simulation(prep.model, prep.mission, seed=prep.seed)
    rec = Recorder(length, scene_xml="", scene=str(scene))
    sim.run(length, [rec])
    return compute_metrics(rec.payload(), rec.meta(sim))
