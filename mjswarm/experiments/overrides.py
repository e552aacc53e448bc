"""The run overrides, defined once: what ``sim``, ``sweep``, the envs and Python may change.

:class:`Overrides` holds every choice a run may make over its mission's (controller,
planner, field, physics preset, turbulence, safety filter, airframe, world, perturbation,
seed); :func:`apply_overrides` applies them to a scene. Each field's metadata
(:func:`option`) carries its command-line form, from which :mod:`mjswarm.cli.options`
builds the options of every subcommand that flies, so that they take the same ones::

    from mjswarm.experiments.overrides import Overrides, apply_overrides

    scene = apply_overrides(load_scene("scenes/square_static.yaml"),
                            Overrides(planner="guided", world="forest:density=0.12,seed=3"))
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mjswarm.errors import ConfigError

__all__ = ["Option", "Overrides", "apply_overrides", "option", "world_from_text"]


@dataclass(frozen=True)
class Option:
    """How an override is written on the command line (``--NAME``, from the field's name).

    Attributes:
        help: the option's help text.
        metavar: its value's placeholder.
        kind: how the text is read: ``"name"`` (one of ``choices``), ``"number>=0"``,
            ``"number>0"``, ``"probability"`` (0 to 1), ``"seed"``,
            ``"on/off"`` (a boolean) or ``"text"`` (read by the field itself).
        choices: the valid names, asked for when the parser is built (so that a name
            registered before then is valid).
        cli: whether the subcommands take it as an override (``--seed`` is the run's
            choice: ``sim --seed``, ``sweep --seeds``).
    """

    help: str
    metavar: str | None = None
    kind: str = "name"
    choices: Callable[[], tuple[str, ...]] | None = None
    cli: bool = True


def option(help: str, **kwargs: Any) -> dict[str, Option]:
    """A field's metadata: its :class:`Option`."""
    return {"option": Option(help, **kwargs)}


def _controllers() -> tuple[str, ...]:
    from mjswarm.control import CONTROLLERS

    return CONTROLLERS.names()


def _planners() -> tuple[str, ...]:
    from mjswarm.planning import PLANNERS

    return PLANNERS.names()


def _fields() -> tuple[str, ...]:
    from mjswarm.planning.apf import FIELDS

    return FIELDS


def _presets() -> tuple[str, ...]:
    from mjswarm.vehicle.physics import PRESETS

    return PRESETS


def _airframes() -> tuple[str, ...]:
    from mjswarm.vehicle.airframe import AIRFRAMES

    return AIRFRAMES.names()


def _families() -> tuple[str, ...]:
    from mjswarm.world.families import WORLD_FAMILIES

    return WORLD_FAMILIES.names()


@dataclass(frozen=True)
class Overrides:
    """A run's changes to its mission; None (or 0) keeps the mission's own.

    Attributes:
        controller: the controller's registered name (``controller.type``).
        planner: the planner's registered name (``planner.type``).
        apf: the potential field (``apf.field``).
        physics: the physics preset (``physics.preset``).
        turbulence: Dryden turbulence of this intensity on every axis [m/s]
            (``physics.wind.turbulence.sigma``; 0: calm air).
        safety: the safety filter on or off (``safety.enabled``).
        airframe: every drone's airframe: a registered name or an airframe ``.xml``
            (``drones.airframe``).
        world: a world family and its parameters (the ``world:`` section, which it
            replaces): a mapping, or the text ``FAMILY:KEY=VALUE,...``
            (:func:`world_from_text`).
        perturb: the largest move of each drone and obstacle start [m], drawn from the
            seed (0: none).
        seed: the run's seed (``seed``; a world without its own seed follows it).
    """

    controller: str | None = field(
        default=None,
        metadata=option(
            "override the mission's controller: {choices} "
            "(those registered in mjswarm.control.CONTROLLERS)",
            metavar="NAME",
            choices=_controllers,
        ),
    )
    planner: str | None = field(
        default=None,
        metadata=option(
            "override the mission's planner: {choices} "
            "(those registered in mjswarm.planning.PLANNERS; none: no avoidance at all)",
            metavar="NAME",
            choices=_planners,
        ),
    )
    apf: str | None = field(
        default=None,
        metadata=option(
            "override the potential field: {choices}", metavar="FIELD", choices=_fields
        ),
    )
    physics: str | None = field(
        default=None,
        metadata=option(
            "override the mission's physics.preset: ideal (the paper's rigid body) or "
            "realistic (motor lag, drag, ground effect, downwash, Dryden turbulence of 1 m/s; "
            "see docs/physics.md)",
            metavar="PRESET",
            choices=_presets,
        ),
    )
    turbulence: float | None = field(
        default=None,
        metadata=option(
            "Dryden turbulence of this intensity [m/s] on every axis, over the mission's "
            "physics.wind.turbulence.sigma and the preset's (1 in realistic); 0: calm air. The "
            "wind acts through the realistic preset's aerodynamics: refused in ideal physics",
            metavar="SIGMA",
            kind="number>=0",
        ),
    )
    safety: bool | None = field(
        default=None,
        metadata=option(
            "turn the safety filter on or off (default: the mission's safety.enabled, else "
            "on for the guided planner only; see docs/safety.md)",
            kind="on/off",
        ),
    )
    airframe: str | None = field(
        default=None,
        metadata=option(
            "fly every drone on this airframe: a registered name ({choices}) or an airframe "
            ".xml (default: the mission's drones.airframe)",
            metavar="NAME",
            kind="text",
            choices=_airframes,
        ),
    )
    world: Mapping[str, Any] | str | None = field(
        default=None,
        metadata=option(
            "fill the space between the starts and the target with a seeded world family "
            "({choices}), e.g. forest:density=0.12,seed=3; replaces the mission's world "
            "(see docs/missions.md)",
            metavar="FAMILY:K=V,...",
            kind="text",
            choices=_families,
        ),
    )
    delay: float | None = field(
        default=None,
        metadata=option(
            "every link's delay [ms], constant, over the mission's network (0 with --loss 0: "
            "the ideal network; see docs/network.md)",
            metavar="MS",
            kind="number>=0",
        ),
    )
    loss: float | None = field(
        default=None,
        metadata=option(
            "each message lost independently with probability P (0-1), over the mission's network",
            metavar="P",
            kind="probability",
        ),
    )
    comm_range: float | None = field(
        default=None,
        metadata=option(
            "radio range [m]: no message farther, over the mission's network",
            metavar="M",
            kind="number>0",
        ),
    )
    perturb: float = field(
        default=0.0,
        metadata=option(
            "move drone and obstacle starts by up to M metres, drawn from the run's seed "
            "(default 0: as written)",
            metavar="M",
            kind="number>=0",
        ),
    )
    seed: int | None = field(
        default=None,
        metadata=option(
            "random seed (default: the mission's)", metavar="N", kind="seed", cli=False
        ),
    )

    def __post_init__(self) -> None:
        if isinstance(self.world, str):
            object.__setattr__(self, "world", world_from_text(self.world))
        elif self.world is not None:
            if not isinstance(self.world, Mapping):
                raise ConfigError(
                    f"world: expected a mapping or FAMILY:KEY=VALUE,..., got {self.world!r}"
                )
            object.__setattr__(self, "world", dict(self.world))
        for name in ("perturb", "turbulence", "delay"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value) and value >= 0
            ):  # fmt: skip
                raise ConfigError(f"{name}: expected a finite number >= 0, got {value!r}")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise ConfigError(f"seed: expected a whole number >= 0, got {self.seed!r}")
        for name, low, high in (("loss", 0.0, 1.0), ("comm_range", 0.0, math.inf)):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, (int, float)) and not isinstance(value, bool)
                and (low <= value <= high if name == "loss" else low < value < high)
            ):  # fmt: skip
                want = "a probability from 0 to 1" if name == "loss" else "a finite number > 0"
                raise ConfigError(f"{name}: expected {want}, got {value!r}")
        if self.safety is not None and not isinstance(self.safety, bool):
            raise ConfigError(f"safety: expected true or false, got {self.safety!r}")

    def merged(self, **values: Any) -> Overrides:
        """These overrides with ``values`` (field name -> value) where a value is not None
        (a perturbation of 0 keeps this one's)."""
        if not values.get("perturb"):
            values.pop("perturb", None)
        return dataclasses.replace(self, **{k: v for k, v in values.items() if v is not None})

    def given(self) -> dict[str, Any]:
        """The overrides that change something, by field name."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and value != f.default:
                out[f.name] = dict(value) if isinstance(value, Mapping) else value
        return out


def world_from_text(text: str) -> dict[str, Any]:
    """A ``world:`` mapping from ``FAMILY`` or ``FAMILY:KEY=VALUE,KEY=VALUE``.

    A value is a whole number, a number (``0.12``, ``1e-3``), ``true``/``false`` (or
    ``on``/``off``), ``null``, or else text; ``LOW:HIGH`` is a range (``radius=0.2:0.5``).
    Whether the family and its keys exist is checked with the mission.

    Raises:
        ConfigError: text that is not of that form (one line, naming it).
    """
    family, _, rest = str(text).partition(":")
    family = family.strip()
    if not family or any(c.isspace() or c in "=," for c in family):
        raise ConfigError(f"--world {text!r}: expected FAMILY or FAMILY:KEY=VALUE,...")
    out: dict[str, Any] = {"family": family}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key or key == "family" or key in out:
            what = "repeated" if key in out else "expected KEY=VALUE"
            raise ConfigError(f"--world {text!r}: {item!r}: {what}")
        read = [_value(p) for p in value.split(":")]
        out[key] = read[0] if len(read) == 1 else read
    return out


_WORDS = {"true": True, "on": True, "false": False, "off": False, "null": None, "none": None}


def _value(text: str) -> Any:
    """One value of ``--world``: a whole number, a number, a word of :data:`_WORDS`, or text."""
    word = text.strip()
    for kind in (int, float):
        try:
            return kind(word)
        except ValueError:
            pass
    return _WORDS.get(word.lower(), word)


def apply_overrides(scene: Any, overrides: Overrides) -> Any:
    """``scene`` (a :class:`~mjswarm.scene.builder.Scene`) with ``overrides`` applied.

    What changes the model (``world``, ``airframe``, a seed a world follows, ``perturb``)
    rebuilds the scene from its mission's source; the rest replaces the mission's values.
    Every override is then written into the mission's source
    (:func:`~mjswarm.experiments.runs.flown_scene`), so the scene's MJCF says how it flies.
    The run's seed is the mission's ``seed`` afterwards.

    Raises:
        ConfigError: an override the mission rejects (an unknown name, a world that does
            not fit, turbulence in ideal physics).
    """
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict, perturbed, with_physics

    ov = overrides
    mission = scene.mission
    run_seed = mission.seed if ov.seed is None else int(ov.seed)
    source = dict(mission.source)
    rebuild = []
    if isinstance(ov.world, Mapping):  # (text is read into a mapping when made)
        source["world"] = dict(ov.world)
        rebuild.append("--world")
    if ov.airframe is not None:
        source["drones"] = {**dict(source.get("drones") or {}), "airframe": ov.airframe}
        rebuild.append("--airframe")
    world = source.get("world")
    if isinstance(world, Mapping) and "seed" not in world and run_seed != mission.seed:
        rebuild.append("--seed")  # a world without its own seed follows the run's
    if rebuild:
        source["seed"] = run_seed
        origin = f"{mission.name} with {', '.join(rebuild)}"
        mission = mission_from_dict(source, origin=origin)
        scene = build_scene(mission, source=scene.source)
    if ov.perturb:
        mission = perturbed(mission, seed=run_seed, amount=ov.perturb)  # built by flown_scene
    changes: dict[str, Any] = {"seed": run_seed}
    if ov.controller:
        changes["controller"] = ov.controller
    if ov.planner:
        from mjswarm.planning import PLANNERS

        PLANNERS.get(ov.planner)  # unknown: a ConfigError listing the valid names
        changes["planner"] = ov.planner
    if ov.apf:
        changes["apf_settings"] = dataclasses.replace(mission.apf_settings, field=ov.apf)
    if ov.physics or ov.turbulence is not None:
        mission = with_physics(mission, ov.physics, turbulence=ov.turbulence)
    if ov.safety is not None:
        changes["safety"] = dataclasses.replace(mission.safety, enabled=bool(ov.safety))
    if ov.delay is not None or ov.loss is not None or ov.comm_range is not None:
        from mjswarm.network.settings import with_overrides

        changes["network"] = with_overrides(
            mission.network, delay_ms=ov.delay, loss=ov.loss, comm_range=ov.comm_range
        )
    from mjswarm.experiments.runs import flown_scene

    return flown_scene(scene, dataclasses.replace(mission, **changes), overrides=ov.given())
