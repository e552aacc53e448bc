"""Running a scene from Python: the steps the CLI takes, as library functions.

:func:`prepare` loads a scene or mission and applies a run's
:class:`~mjswarm.experiments.overrides.Overrides` (a seeded perturbation, the controller,
planner, field, physics, safety, airframe and world); :func:`run_metrics` flies it and returns its
metrics (what ``mjswarm sweep`` runs in each worker).

The scene :func:`prepare` returns flies what it says: its mission's ``source`` (embedded
in its ``xml``, hence in a recording's ``scene_xml``) has every override written in
(:func:`flown_scene`), so a recording names the planner, the field, the safety filter and
the physics it flew, and flies again from ``scene_xml`` alone.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mjswarm.experiments.overrides import Overrides, apply_overrides
from mjswarm.scene.builder import Scene, build_scene, load_scene
from mjswarm.scene.flown import written_mission
from mjswarm.scene.mission import Mission


def prepare(
    scene: str | Path | Scene,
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
    overrides: Overrides | None = None,
) -> Scene:
    """Load ``scene`` (``.xml`` or ``.yaml``) for one run, its mission's seed set to the run's
    (a :class:`~mjswarm.scene.builder.Scene` already loaded: that scene, left as it is).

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
        delay, loss, comm_range: over the mission's ``network``: every link's delay [ms]
            (constant), independent loss probability (0-1), disk range [m]
            (:func:`mjswarm.network.settings.with_overrides`).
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
        delay=delay,
        loss=loss,
        comm_range=comm_range,
    )
    return apply_overrides(scene if isinstance(scene, Scene) else load_scene(scene), ov)


def flown_scene(
    scene: Scene, mission: Mission, *, overrides: Mapping[str, Any] | None = None
) -> Scene:
    """``scene`` flying ``mission``: its ``source`` and the scene's MJCF say so.

    ``mission`` is ``scene.mission`` with overrides applied to its fields (``seed``,
    ``controller``, ``planner``, ``apf_settings``, ``safety``, ``crash``) or to its
    ``source`` (``physics`` by :func:`~mjswarm.scene.mission.with_physics`, starts by
    :func:`~mjswarm.scene.mission.perturbed`). The fields that differ from the source's
    are written into it and the scene is built again from it, so that its embedded
    mission is the one flown; the mission read back from that source must equal
    ``mission`` in every field (else an error: an override this function cannot write down).

    Args:
        scene: the scene as loaded (or perturbed).
        mission: the mission to fly.
        overrides: what was set, as given (:attr:`Scene.overrides`).

    Raises:
        ConfigError: an override that the mission's source cannot hold.
    """
    kept = dict(overrides or {})
    again = written_mission(mission, scene.mission)
    if again is mission:
        done = dataclasses.replace(scene, mission=mission, overrides=kept)
        return done.made() if scene.checked else done
    built = build_scene(again, source=scene.source)
    return dataclasses.replace(built, overrides=kept).made()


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
    prep = prepare(
        scene,
        seed=seed,
        perturb=perturb,
        controller=controller,
        planner=planner,
        apf=apf,
        overrides=overrides,
    )
    return fly_metrics(prep, duration=duration)


def fly_metrics(scene: Scene, *, duration: float | None = None) -> dict[str, Any]:
    """Fly a prepared ``scene`` once (no video) for ``duration`` [s] (None: its mission's)
    and return :func:`mjswarm.io.metrics.compute_metrics`."""
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    length = duration or scene.mission.timing.duration
    sim = Simulation(scene)
    rec = Recorder.for_scene(scene, duration=length)
    sim.run(length, [rec])
    return compute_metrics(rec.recording())
