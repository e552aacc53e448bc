"""Running a scene from Python: the steps the CLI takes, as library functions.

:func:`prepare` loads a scene or mission, applies a seeded perturbation and the
controller / planner / field overrides; :func:`run_metrics` flies it and returns its
metrics (what ``mjswarm sweep`` runs in each worker).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from mjswarm.scene.builder import Scene, build_scene, load_scene
from mjswarm.scene.mission import perturbed


def prepare(
    scene: str | Path,
    *,
    seed: int | None = None,
    perturb: float = 0.0,
    controller: str | None = None,
    planner: str | None = None,
    apf: str | None = None,
    physics: str | None = None,
    safety: bool | None = None,
    turbulence: float | None = None,
    delay: float | None = None,
    loss: float | None = None,
    comm_range: float | None = None,
) -> Scene:
    """Load ``scene`` (``.xml`` or ``.yaml``) for one run, its mission's seed set to the run's.

    Args:
        scene: scene or mission file.
        seed: the run's seed (default: the mission's).
        perturb: move drone and obstacle starts by up to this many metres (0: none).
        controller: ``"mpc"`` or ``"baseline"`` to override the mission's.
        planner: a name in :data:`mjswarm.planning.PLANNERS` (``"paper"``, ``"none"``) to
            override the mission's ``planner.type``.
        apf: ``"improved"``, ``"classic"`` or ``"off"`` to override the field.
        physics: ``"ideal"`` or ``"realistic"`` to override ``physics.preset``.
        turbulence: Dryden turbulence of this intensity [m/s] on every axis, to override
            ``physics.wind.turbulence.sigma`` and the preset's (the rest of the mission's
            wind kept; 0: calm air).
        safety: True or False to turn the safety filter on or off (``safety.enabled``;
            None: the mission's).
        delay, loss, comm_range: over the mission's ``network``: every link's delay [ms]
            (constant), independent loss probability (0-1), disk range [m]; None: the
            mission's (:func:`mjswarm.network.settings.with_overrides`).

    Raises:
        ConfigError: ``planner`` is not a registered planner.
    """
    loaded = load_scene(scene)
    mission = loaded.mission
    run_seed = mission.seed if seed is None else int(seed)
    if perturb:
        mission = perturbed(mission, seed=run_seed, amount=perturb)
        loaded = build_scene(mission, source=loaded.source)
    changes: dict[str, Any] = {"seed": run_seed}
    if controller:
        changes["controller"] = controller
    if planner:
        from mjswarm.planning import PLANNERS

        PLANNERS.get(planner)  # unknown: a ConfigError listing the valid names
        changes["planner"] = planner
    if apf:
        changes["apf_settings"] = dataclasses.replace(mission.apf_settings, field=apf)
    if physics or turbulence is not None:
        from mjswarm.scene.mission import with_physics

        mission = with_physics(mission, physics, turbulence=turbulence)
    if safety is not None:
        changes["safety"] = dataclasses.replace(mission.safety, enabled=bool(safety))
    if delay is not None or loss is not None or comm_range is not None:
        from mjswarm.network.settings import with_overrides

        net = with_overrides(mission.network, delay_ms=delay, loss=loss, comm_range=comm_range)
        changes["network"] = net
    return dataclasses.replace(loaded, mission=dataclasses.replace(mission, **changes))


def run_metrics(
    scene: str | Path,
    *,
    seed: int | None = None,
    perturb: float = 0.0,
    duration: float | None = None,
    controller: str | None = None,
    planner: str | None = None,
    apf: str | None = None,
    delay: float | None = None,
    loss: float | None = None,
    comm_range: float | None = None,
) -> dict[str, Any]:
    """Fly ``scene`` once (no video) and return :func:`mjswarm.io.metrics.compute_metrics`."""
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    prep = prepare(
        scene, seed=seed, perturb=perturb, controller=controller, planner=planner, apf=apf,
        delay=delay, loss=loss, comm_range=comm_range,
    )  # fmt: skip
    length = duration or prep.mission.timing.duration
    sim = Simulation(prep)
    rec = Recorder.for_scene(prep, duration=length)
    sim.run(length, [rec])
    return compute_metrics(rec.recording())
