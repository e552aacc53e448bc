"""Running a scene from Python: the steps the CLI takes, as library functions.

:func:`prepare` loads a scene or mission and applies a run's
:class:`~mjswarm.experiments.overrides.Overrides` (a seeded perturbation, the controller,
planner, field, physics, safety, airframe and world); :func:`run_metrics` flies it and returns its
metrics (what ``mjswarm sweep`` runs in each worker).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mjswarm.experiments.overrides import Overrides, apply_overrides
from mjswarm.scene.builder import Scene, load_scene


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
    overrides: Overrides | None = None,
) -> Scene:
    """Load ``scene`` (``.xml`` or ``.yaml``) for one run, its mission's seed set to the run's.

    ``overrides`` (:class:`~mjswarm.experiments.overrides.Overrides`) holds every override,
    the world and the airframe included; the other keywords are its fields by name
    (a keyword given wins over the same field of ``overrides``).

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
        overrides: all of them, and ``world`` and ``airframe``.

    Raises:
        ConfigError: ``planner`` is not a registered planner, or another override does not
            fit the mission.
    """
    ov = (overrides or Overrides()).merged(
        seed=seed,
        perturb=perturb,
        controller=controller,
        planner=planner,
        apf=apf,
        physics=physics,
        safety=safety,
        turbulence=turbulence,
    )
    return apply_overrides(load_scene(scene), ov)


def run_metrics(
    scene: str | Path,
    *,
    seed: int | None = None,
    perturb: float = 0.0,
    duration: float | None = None,
    controller: str | None = None,
    planner: str | None = None,
    apf: str | None = None,
    overrides: Overrides | None = None,
) -> dict[str, Any]:
    """Fly ``scene`` once (no video) and return :func:`mjswarm.io.metrics.compute_metrics`.

    The overrides as for :func:`prepare`.
    """
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    prep = prepare(
        scene,
        seed=seed,
        perturb=perturb,
        controller=controller,
        planner=planner,
        apf=apf,
        overrides=overrides,
    )
    length = duration or prep.mission.timing.duration
    sim = Simulation(prep)
    rec = Recorder.for_scene(prep, duration=length)
    sim.run(length, [rec])
    return compute_metrics(rec.recording())
