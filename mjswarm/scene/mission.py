"""Mission files: the human-editable source of every scene.

A mission is a YAML mapping (see ``docs/missions.md`` and ``scenes/*.yaml``)
with the sections ``name``, ``description``, ``seed``, ``timing``, ``arena``,
``drones``, ``formation``, ``leader``, ``target``, ``obstacles``,
``controller``, ``apf``, ``planner``, ``physics``, ``render`` and ``world`` (a seeded
world family, :data:`~mjswarm.world.families.WORLD_FAMILIES`, filling the space between the
starts and the target).
:func:`load_mission` reads and validates all of it strictly, when it is loaded:
an unknown key, a wrong type, a NaN or a negative size is an error that names
the file, the section and the key. Every section becomes a typed value: the
controllers' settings (:data:`~mjswarm.control.CONTROLLERS`), the field's
:class:`~mjswarm.planning.apf.APFSettings`, the consensus gains, the leader
path's settings (:data:`~mjswarm.planning.paths.LEADER_PATHS`), obstacle
shapes (:data:`~mjswarm.world.shapes.SHAPES`) and motions
(:data:`~mjswarm.world.motions.MOTIONS`), forces
(:data:`~mjswarm.vehicle.forces.FORCES`) and the airframe
(:data:`~mjswarm.vehicle.airframe.AIRFRAMES`), each looked up in its registry.

The same mapping, as JSON, is embedded in every generated scene XML, so a
scene carries its mission: :func:`mission_from_json`.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import yaml

from mjswarm.control import CONTROLLERS
from mjswarm.errors import ConfigError
from mjswarm.network.settings import NetworkSettings, network_settings
from mjswarm.planning import PLANNERS
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.consensus import ConsensusGains
from mjswarm.planning.paths import LEADER_PATHS, PathContext
from mjswarm.planning.safety import SafetySettings
from mjswarm.rotations import euler_to_quat, quat_to_mat
from mjswarm.scene.catalog import scene_path
from mjswarm.scene.schema import Section
from mjswarm.settings import settings_from_mapping
from mjswarm.vehicle.airframe import (
    AIRFRAMES,
    APF_GAIN_KEYS,
    APF_LENGTH_KEYS,
    SAFETY_LENGTH_KEYS,
    AirframeSource,
    airframe_file,
    airframe_radius,
    apf_defaults_of,
    check_airframe,
    embedded_airframe,
    registered_airframe,
    scaled_defaults,
)
from mjswarm.vehicle.crash import CrashSettings
from mjswarm.vehicle.forces import FORCES
from mjswarm.vehicle.physics import PRESETS, PhysicsSettings, physics_settings
from mjswarm.world.families import WORLD_FAMILIES, Band, side_walls
from mjswarm.world.motions import MOTIONS, Motion, MotionContext, StaticMotion
from mjswarm.world.shapes import SHAPES, Shape

__all__ = [
    "Arena",
    "Drones",
    "FormationSpec",
    "LeaderSpec",
    "Mission",
    "Motion",
    "Obstacle",
    "RenderSpec",
    "Target",
    "Timing",
    "World",
    "load_mission",
    "mission_from_dict",
    "mission_from_json",
    "perturbed",
]

#: ``leader.yaw``: hold the start heading, or turn along the path
YAW_MODES = ("fixed", "heading")


@dataclass(frozen=True)
class Timing:
    """Time settings.

    Attributes:
        duration: default length of a run [s].
        dt_physics: MuJoCo time step [s].
        control_hz: control rate [Hz]; ``1 / control_hz`` must be a whole
            multiple of ``dt_physics``.
    """

    duration: float = 30.0
    dt_physics: float = 0.001
    control_hz: float = 200.0

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(1.0 / (self.control_hz * self.dt_physics)))

    @property
    def dt_control(self) -> float:
        """Control period [s] (exactly ``substeps * dt_physics``)."""
        return self.substeps * self.dt_physics


@dataclass(frozen=True)
class Arena:
    """Axis-aligned box [m] that bounds moving obstacles and the floor drawing."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def center(self) -> np.ndarray:
        """``(3,)`` centre of the box [m]."""
        return (self.lower + self.upper) / 2.0

    @property
    def size(self) -> np.ndarray:
        """``(3,)`` edge lengths [m]."""
        return self.upper - self.lower


#: the identity orientation (wxyz)
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
IDENTITY.setflags(write=False)


@dataclass(frozen=True, eq=False)
class Obstacle:
    """One obstacle: a mocap body with its collision geoms (one, or one per convex part).

    Attributes:
        name: body name (``obstacle{j}`` by default).
        shape: the shape's registered name (:data:`~mjswarm.world.shapes.SHAPES`).
        geometry: the shape itself (geom type and size, distances, outline).
        pos: ``(3,)`` start position [m].
        motion: how it moves (a :data:`~mjswarm.world.motions.MOTIONS` settings instance);
            motions move the position only, the orientation stays.
        quat: ``(4,)`` orientation, wxyz unit quaternion ``world_R_shape`` (``euler_deg`` or
            ``quat`` in the mission; identity by default).
    """

    name: str
    shape: str
    geometry: Shape
    pos: np.ndarray
    motion: Motion
    quat: np.ndarray = dataclasses.field(default_factory=IDENTITY.copy)

    @property
    def size(self) -> np.ndarray:
        """The MJCF geom size [m]: ``[r]`` sphere, ``[hx, hy, hz]`` box, ``[r, hh]`` cylinder
        and capsule, ``[a, b, c]`` ellipsoid; a mesh's half-extents about its origin."""
        return np.array(self.geometry.geom_size, dtype=np.float64)

    @property
    def turned(self) -> bool:
        """Whether the obstacle is turned from the world's axes."""
        return not np.allclose(np.abs(self.quat[0]), 1.0, rtol=0.0, atol=1e-12)

    @property
    def rot(self) -> np.ndarray:
        """``(3, 3)`` ``world_R_shape``, the rotation of its orientation."""
        return quat_to_mat(self.quat)

    def outline(self) -> np.ndarray:
        """``(K, 2)`` its silhouette from above [m] about its centre, as turned (CCW)."""
        return np.asarray(self.geometry.outline(self.rot if self.turned else None), float)

    @property
    def radius(self) -> float:
        """Radius of the bounding sphere [m] (the sphere's own radius for spheres)."""
        return float(self.geometry.bounding_radius)

    @property
    def moving(self) -> bool:
        """Whether it has a motion other than ``static``."""
        return not isinstance(self.motion, StaticMotion)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` signed distance [m] from world ``points`` ``(P, 3)`` to its surface at start."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        local = (pts - self.pos) @ self.rot  # shape frame: rot^T (p - pos), row-wise
        return np.asarray(self.geometry.distance(local), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Target:
    """The leader's goal: a visual-only mocap body.

    Attributes:
        pos: ``(3,)`` start position [m]; motion as for obstacles.
        radius: radius of its marker sphere [m] (drawing only).
    """

    pos: np.ndarray
    motion: Motion
    radius: float = 0.5


@dataclass(frozen=True, eq=False)
class Drones:
    """The fleet.

    Attributes:
        start: ``(N, 3)`` start positions [m].
        start_yaw: ``(N,)`` start headings [rad].
        leader: index of the leader.
        names: MJCF prefixes without the slash, ``drone{i}`` by default.
        airframe: the leader's airframe: a registered name
            (:data:`~mjswarm.vehicle.airframe.AIRFRAMES`) or the file as the mission names it
            (every drone's when they share one).
        airframes: ``(N,)`` each drone's airframe (empty: every drone flies ``airframe``,
            which must then be a registered name).
    """

    start: np.ndarray
    start_yaw: np.ndarray
    leader: int
    names: tuple[str, ...]
    airframe: str = "paper"
    airframes: tuple[AirframeSource, ...] = ()

    @property
    def n(self) -> int:
        """Number of drones."""
        return int(self.start.shape[0])

    @property
    def sources(self) -> tuple[AirframeSource, ...]:
        """``(N,)`` each drone's airframe (:class:`~mjswarm.vehicle.airframe.AirframeSource`)."""
        if self.airframes:
            return self.airframes
        return (registered_airframe(self.airframe),) * self.n

    @property
    def groups(self) -> tuple[tuple[AirframeSource, np.ndarray], ...]:
        """The drones by airframe: ``(airframe, indices (K,))`` in order of first drone.

        Drones whose airframes have the same MJCF text share a group.
        """
        order: dict[str, list[int]] = {}
        first: dict[str, AirframeSource] = {}
        for i, src in enumerate(self.sources):
            order.setdefault(src.text, []).append(i)
            first.setdefault(src.text, src)
        return tuple((first[t], np.array(ix, dtype=np.intp)) for t, ix in order.items())

    @property
    def mixed(self) -> bool:
        """Whether the drones fly more than one airframe."""
        return len({src.text for src in self.sources}) > 1


@dataclass(frozen=True, eq=False)
class FormationSpec:
    """The formation as written in the mission.

    Attributes:
        offsets: ``(N, 3)`` slots in the leader's yaw frame [m], leader's zero.
        expected_final: ``(N, 3)`` expected end positions [m] or ``None``.
        gains: the consensus gains (their stability is checked when the scene is built).
    """

    offsets: np.ndarray
    expected_final: np.ndarray | None
    gains: ConsensusGains


@dataclass(frozen=True, eq=False)
class LeaderSpec:
    """How the leader moves.

    Attributes:
        path: the path's registered name (:data:`~mjswarm.planning.paths.LEADER_PATHS`).
        speed: cruise speed [m/s].
        yaw: ``"fixed"`` (hold the start heading) or ``"heading"`` (along the path).
        settings: the path's own settings (an instance of its entry's settings class).
    """

    path: str
    speed: float
    yaw: str
    settings: Any

    @property
    def params(self) -> Mapping[str, Any]:
        """The path's own settings as a read-only mapping (key -> parsed value)."""
        return MappingProxyType(
            {f.name: getattr(self.settings, f.name) for f in dataclasses.fields(self.settings)}
        )


@dataclass(frozen=True)
class RenderSpec:
    """Video defaults (each overridable on the command line)."""

    camera: str = "chase"
    fps: int = 30
    width: int = 640
    height: int = 480
    quality: str = "normal"  # draft | normal | high (mjswarm.viz.quality.QUALITIES)
    inset: str = "follow"  # follow | none: the follow camera in a corner of other cameras' videos


@dataclass(frozen=True, eq=False)
class World:
    """A mission's ``world:``: a seeded family's obstacles between the starts and the target.

    Attributes:
        family: the family's registered name (:data:`~mjswarm.world.families.WORLD_FAMILIES`).
        seed: the world's seed (``world.seed``, default the mission's).
        clear: free air kept between an obstacle's surface and a drone's collision sphere
            at every start and at the goal [m] (``world.clear``).
        params: the family's parameters (an instance of its ``params`` dataclass).
        band: where the family placed them (without its ``clear`` test).
        obstacles: the mappings it placed, appended to the mission's own ``obstacles``.
        shapes: the same, parsed (named ``obstacle0`` ... here: see :meth:`parsed`).
        closed: whether two walls on the arena's sides, longer than it, close the band
            (``world.closed``; the last two of ``obstacles``).
    """

    family: str
    seed: int
    clear: float
    params: Any
    band: Band
    obstacles: tuple[Mapping[str, Any], ...]
    shapes: tuple[Obstacle, ...] = ()
    closed: bool = False

    def parsed(self, first: int) -> tuple[Obstacle, ...]:
        """The world's obstacles named on from ``obstacle{first}`` (their own names kept)."""
        return tuple(
            dataclasses.replace(ob, name=str(item.get("name", f"obstacle{first + k}")))
            for k, (ob, item) in enumerate(zip(self.shapes, self.obstacles))
        )


@dataclass(frozen=True, eq=False)
class Mission:
    """A whole validated mission; ``source`` is the mapping it was read from.

    Attributes:
        controller: the controller's registered name (``controller.type``).
        controller_settings: controller name -> its settings instance, one for every
            controller registered when the mission was read (defaults where the mission
            gives none).
        apf_settings: the potential field's settings (``apf``).
        contacts: MuJoCo contacts on (``physics.contacts``).
        source: the mission mapping as written (embedded in scenes as JSON), except that
            a mesh obstacle that reads files carries their points instead (``parts``), so
            that a scene needs no file.
        planner: the planner's registered name (``planner.type``).
        planner_settings: the settings of every planner that has its own
            (``planner.NAME``, e.g. ``planner.guided``), by name.
        forces: ``physics.forces``, instances of registered force dataclasses.
        crash: when a drone counts as crashed and what happens then (``crash``).
        safety: the safety filter's settings (``safety``; on by default for ``guided``).
        physics: motors, aerodynamics and wind (``physics.preset``, ``physics.motors``,
            ``physics.aero``, ``physics.wind``; see :mod:`mjswarm.vehicle.physics`).
        network: the network between the drones (``network``; default: the ideal one; see
            docs/network.md).
        world: the ``world:`` section, its obstacles the last of ``obstacles`` (None: none).
    """

    name: str
    description: str
    seed: int
    timing: Timing
    arena: Arena
    drones: Drones
    formation: FormationSpec
    leader: LeaderSpec
    target: Target | None
    obstacles: tuple[Obstacle, ...]
    controller: str
    controller_settings: Mapping[str, Any]
    apf_settings: APFSettings
    contacts: bool
    render: RenderSpec
    source: Mapping[str, Any]
    planner: str = "paper"
    planner_settings: Mapping[str, Any] = dataclasses.field(
        default_factory=lambda: MappingProxyType({})
    )
    forces: tuple[Any, ...] = ()
    crash: CrashSettings = CrashSettings()
    physics: PhysicsSettings = PhysicsSettings()
    safety: SafetySettings = SafetySettings()
    network: NetworkSettings = NetworkSettings()
    world: World | None = None

    def to_json(self) -> str:
        """The source mapping as compact, key-sorted JSON (embedded in scenes)."""
        return json.dumps(self.source, sort_keys=True, separators=(",", ":"))


# ---------------------------------------------------------------------- loading
def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission YAML file.

    Args:
        path: the file, or the name of a shipped mission (``"hexagon_dynamic"``, see
            :mod:`mjswarm.scene.catalog`); an existing path wins.
    """
    p = scene_path(path, suffixes=(".yaml",))
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such mission file") from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a folder, not a mission file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read mission file ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise ConfigError(f"{p}: invalid YAML{where}: {problem}") from None
    return mission_from_dict(data, origin=str(p), base=p.parent)


def mission_from_json(text: str, *, origin: str = "scene") -> Mission:
    """A mission from the JSON a scene embeds."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{origin}: embedded mission is not valid JSON ({exc.msg})") from None
    return mission_from_dict(data, origin=origin)


def mission_from_dict(
    data: Any, *, origin: str = "mission", base: str | Path | None = None
) -> Mission:
    """Validate a mission mapping (as loaded from YAML or JSON).

    Args:
        data: the mapping.
        origin: where it came from, for messages.
        base: the folder relative file paths (mesh files) are read from (default: the
            working folder).
    """
    try:
        return _parse(data, Path(base) if base is not None else None)
    except ConfigError as exc:
        raise ConfigError(f"{origin}: {exc}") from None


def _parse(data: Any, base: Path | None = None) -> Mission:
    root = Section(data, "")
    name = root.string("name")
    if not name or any(c in name for c in "/\\ \t\n"):
        raise ConfigError(f"name: must be a non-empty word without spaces or slashes, got {name!r}")
    description = root.string("description", "")
    seed = root.integer("seed", 0, minimum=0)
    timing = _timing(root.section("timing"))
    arena = _arena(root.section("arena", required=True))
    drones, airframe_source = _drones(root.section("drones", required=True), base)
    formation = _formation(root.section("formation"), drones)
    target = _target(root.section("target"), arena) if root.has("target") else None
    if target is None:
        root.raw("target", None)
    leader = _leader(root.section("leader"), drones, has_target=target is not None)
    own = root.raw("obstacles", [])
    obstacles, inline = _obstacles(own, arena, base)
    world = None
    if root.has("world"):
        world = _world(root.section("world"), seed, arena, drones, formation, target)
        obstacles = _unique_names(obstacles + world.parsed(len(obstacles)))
    controller, controller_settings = _controller(root.section("controller"))
    apf_settings = _apf(root.raw("apf", None), _swarm_apf_defaults(drones))
    if leader.speed > apf_settings.max_speed:
        raise ConfigError(
            f"leader.speed: {leader.speed:g} m/s is faster than apf.max_speed "
            f"({apf_settings.max_speed:g} m/s), the limit on every reference: raise "
            "apf.max_speed or slow the leader"
        )
    physics = root.section("physics")
    contacts = physics.boolean("contacts", True)
    forces = _forces(physics.raw("forces", []))
    physics_settings = _physics(physics)
    physics.done()
    planner_section = root.section("planner")
    planner = planner_section.string("type", "paper", choices=PLANNERS.names())
    planner_settings: Mapping[str, Any] = MappingProxyType(
        {
            name: settings_from_mapping(kind.settings, planner_section.raw(name, None),
                                        f"planner.{name}")
            for name in PLANNERS
            if (kind := PLANNERS.get(name)).settings is not None
        }
    )  # fmt: skip
    planner_section.done()
    render = _render(root.section("render"))
    crash = settings_from_mapping(CrashSettings, root.raw("crash", None), "crash")
    safety = settings_from_mapping(
        SafetySettings, _with_defaults(root.raw("safety", None), _swarm_safety_defaults(drones)),
        "safety",
    )  # fmt: skip
    network = network_settings(root.raw("network", None), "network")
    root.done()
    return Mission(
        name=name,
        description=description,
        seed=seed,
        timing=timing,
        arena=arena,
        drones=drones,
        formation=formation,
        leader=leader,
        target=target,
        obstacles=obstacles,
        controller=controller,
        controller_settings=controller_settings,
        apf_settings=apf_settings,
        contacts=contacts,
        render=render,
        source=_with_airframes(_with_inline(_plain(data), inline), airframe_source),
        planner=planner,
        planner_settings=planner_settings,
        forces=forces,
        crash=crash,
        physics=physics_settings,
        safety=safety,
        network=network,
        world=world,
    )


#: ``world:`` keys of every family (the rest are the family's parameters)
WORLD_KEYS = ("family", "seed", "clear", "closed")


def _world(
    s: Section,
    seed: int,
    arena: Arena,
    drones: Drones,
    formation: FormationSpec,
    target: Target | None,
) -> World:
    """``world:``: the family's obstacles in the slab of the arena between starts and goal.

    The band runs along the world axis nearest the leader's line to the target, across the
    whole arena, from the starts' front to the goal's back, ``clear`` plus the drones'
    collision radius short of each (the goal: the formation's slots about the target in
    any heading, a sphere of its largest offset). An obstacle whose exact surface is closer
    than that to any start, to that goal sphere or to a ``formation.expected_final``
    position is drawn again (or, in a family that does not draw again, left out).
    """
    family = s.string("family", choices=WORLD_FAMILIES.names())
    kind = WORLD_FAMILIES.get(family)
    own = [f.name for f in dataclasses.fields(kind.params) if f.init]
    for key in s.data:
        if key not in (*WORLD_KEYS, *own):
            raise ConfigError(
                f"world.{key}: unknown key for family {family!r}; valid keys here: "
                f"{', '.join([*WORLD_KEYS, *own])}"
            )
    world_seed = s.integer("seed", seed, minimum=0)
    clear = s.number("clear", 1.0, minimum=0.0)
    closed = s.boolean("closed", False)
    params: Any = settings_from_mapping(
        kind.params, {k: s.raw(k) for k in own if s.has(k)}, "world"
    )
    s.done()
    if target is None:
        raise ConfigError(
            "world: a world fills the space between the starts and the target: give a target"
        )
    radius = max(check_airframe(src.text, src.where).collision_radius for src, _ in drones.groups)
    margin = float(radius) + clear
    start, goal = drones.start, target.pos
    reach = float(np.max(np.linalg.norm(formation.offsets, axis=1)))
    line = goal[:2] - start[drones.leader, :2]
    axis = int(np.argmax(np.abs(line)))
    if line[axis] == 0.0:
        raise ConfigError("world: the target is above the leader's start: no space between")
    yaw = {(1, 1): 0, (1, -1): 180, (0, 1): -90, (0, -1): 90}[(axis, int(np.sign(line[axis])))]
    probe = Band(across=(0.0, 1.0), along=(0.0, 1.0), yaw_deg=yaw)

    def local(xy: np.ndarray) -> np.ndarray:
        """``(P, 2)`` band coordinates ``(u, v)`` of world ``(P, 2)`` points."""
        e_u, e_v = np.array(probe.xy(1.0, 0.0)), np.array(probe.xy(0.0, 1.0))
        return np.stack([xy @ e_u, xy @ e_v], axis=1)

    lo, hi = arena.lower, arena.upper
    u = local(np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]]))[:, 0]
    begin = float(np.max(local(start[:, :2])[:, 1])) + margin
    end = float(local(goal[None, :2])[0, 1]) - reach - margin
    if end <= begin:
        raise ConfigError(
            f"world: the starts and the target leave no room for a world: the band from "
            f"{margin:g} m past the starts to {margin:g} m before the goal's slots is empty "
            "(lower world.clear or move the target away)"
        )
    expected = formation.expected_final
    points = start if expected is None else np.concatenate([start, expected])

    # id of a mapping asked about -> (the mapping, held so that its id stays its own; its
    # obstacle): each is parsed once
    parsed: dict[int, tuple[Mapping[str, Any], Obstacle]] = {}

    def obstacle(item: Mapping[str, Any]) -> Obstacle:
        if id(item) not in parsed:
            parsed[id(item)] = (item, _obstacles([dict(item)], arena, None)[0][0])
        return parsed[id(item)][1]

    def keeps(item: Mapping[str, Any]) -> bool:
        ob = obstacle(item)
        return bool(
            ob.distance(points).min() >= margin and ob.distance(goal[None])[0] >= margin + reach
        )

    band = Band(
        across=(float(u.min()), float(u.max())),
        along=(begin, end),
        yaw_deg=yaw,
        altitude=float(start[drones.leader, 2]),
        floor=float(arena.lower[2]),
        ceiling=float(arena.upper[2]),
        clear=keeps,
    )
    filled = kind.fill(np.random.default_rng(world_seed), band, params)
    if filled.starts is not None:
        raise ConfigError(
            f"world: family {family!r} places the drones itself, which a mission's world: "
            f"does not do (it keeps the mission's drones): fly it with mjswarm bench "
            f"--families {family}"
        )
    placed = list(filled.obstacles)
    if closed:
        # the band spans the arena: walls on the arena's sides, longer than it
        v = local(np.array([[lo[0], lo[1]], [hi[0], hi[1]]]))[:, 1]
        placed += side_walls(band, (float(v.min()), float(v.max())))
    return World(
        family=family,
        seed=world_seed,
        clear=clear,
        params=params,
        band=dataclasses.replace(band, clear=None),  # a value: the test stays here
        obstacles=tuple(_plain(ob) for ob in placed),
        shapes=tuple(obstacle(ob) for ob in placed),
        closed=closed,
    )


def _controller(s: Section) -> tuple[str, Mapping[str, Any]]:
    """``controller.type`` and every registered controller's settings (``controller.NAME``)."""
    controller = s.string("type", "mpc", choices=CONTROLLERS.names())
    settings = {
        name: CONTROLLERS.get(name).settings_from(s.raw(name, None), f"controller.{name}")
        for name in CONTROLLERS
    }
    s.done()
    return controller, MappingProxyType(settings)


def _apf(raw: Any, defaults: Mapping[str, float] | None = None) -> APFSettings:
    if isinstance(raw, Mapping) and raw.get("field") is False:
        raw = {**raw, "field": "off"}  # YAML 1.1 reads a bare `off` as false
    # the airframe's defaults; the mission's keys win
    return settings_from_mapping(APFSettings, _with_defaults(raw, defaults or {}), "apf")


def _physics(s: Section) -> PhysicsSettings:
    """``physics.preset`` and its parts (``motors``, ``aero``, ``wind``, ``sensors``)."""
    preset = s.string("preset", "ideal", choices=PRESETS)
    return physics_settings(
        preset,
        s.raw("motors", None),
        s.raw("aero", None),
        s.raw("wind", None),
        s.raw("sensors", None),
    )


def with_physics(
    mission: Mission, preset: str | None = None, *, turbulence: float | None = None
) -> Mission:
    """``mission`` under another ``physics.preset`` (its own ``physics`` keys kept).

    Args:
        mission: the mission.
        preset: ``ideal`` or ``realistic``; None: the mission's.
        turbulence: Dryden turbulence of this intensity [m/s] on every axis
            (``physics.wind.turbulence.sigma``, the rest of the mission's wind kept; 0: calm
            air); None: the mission's, else the preset's
            (:data:`~mjswarm.vehicle.physics.PRESET_TURBULENCE`: 1 m/s in ``realistic``).
    """
    source = dict(mission.source)
    section = dict(source.get("physics") or {})
    if preset is not None:
        section["preset"] = preset
    if turbulence is not None:
        wind = dict(section.get("wind") or {})
        turb = wind.get("turbulence")
        wind["turbulence"] = {**(turb if isinstance(turb, Mapping) else {}), "sigma": turbulence}
        section["wind"] = wind
    source["physics"] = section
    settings = physics_settings(
        str(section.get("preset", mission.physics.preset)),
        section.get("motors"),
        section.get("aero"),
        section.get("wind"),
        section.get("sensors"),
    )
    return dataclasses.replace(mission, physics=settings, source=source)


def _forces(raw: Any) -> tuple[Any, ...]:
    if not isinstance(raw, list):
        raise ConfigError("physics.forces: expected a list of {type: NAME, ...settings}")
    out: list[Any] = []
    for j, item in enumerate(raw):
        where = f"physics.forces[{j}]"
        if not isinstance(item, Mapping) or "type" not in item:
            raise ConfigError(
                f"{where}: expected a mapping with a 'type' (one of {', '.join(FORCES.names())})"
            )
        kind = item["type"]
        if kind not in FORCES:
            raise ConfigError(
                f"{where}.type: unknown force {kind!r}; valid: {', '.join(FORCES.names())}"
            )
        settings = {k: v for k, v in item.items() if k != "type"}
        out.append(settings_from_mapping(FORCES.get(kind), settings, where))
    return tuple(out)


def _timing(s: Section) -> Timing:
    t = Timing(
        duration=s.number("duration", Timing.duration, positive=True),
        dt_physics=s.number("dt_physics", Timing.dt_physics, positive=True, maximum=0.01),
        control_hz=s.number("control_hz", Timing.control_hz, minimum=100.0),
    )
    s.done()
    ratio = 1.0 / (t.control_hz * t.dt_physics)
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ConfigError(
            f"timing: control period 1/{t.control_hz:g} s is not a whole multiple of "
            f"dt_physics {t.dt_physics:g} s"
        )
    return t


def _arena(s: Section) -> Arena:
    lower, upper = s.vector("lower", 3), s.vector("upper", 3)
    s.done()
    if np.any(upper <= lower):
        raise ConfigError(f"arena: upper {upper.tolist()} must exceed lower {lower.tolist()}")
    return Arena(lower=lower, upper=upper)


def _drones(s: Section, base: Path | None = None) -> tuple[Drones, Any]:
    if s.raw("start") == []:
        raise ConfigError("drones.start: a mission needs at least one drone")
    start = s.array("start", (None, 3))
    n = start.shape[0]
    if n == 0:
        raise ConfigError("drones.start: a mission needs at least one drone")
    yaw_raw = s.raw("start_yaw_deg", 0.0)
    if isinstance(yaw_raw, list):
        yaw = s.array("start_yaw_deg", (n,))
    else:
        yaw = np.full(n, s.number("start_yaw_deg", 0.0))
    leader = s.integer("leader", 0, minimum=0)
    if leader >= n:
        raise ConfigError(f"drones.leader: index {leader} out of range for {n} drones")
    names_raw = s.raw("names", None)
    if names_raw is None:
        names = tuple(f"drone{i}" for i in range(n))
    else:
        if not isinstance(names_raw, list) or len(names_raw) != n:
            raise ConfigError(f"drones.names: expected a list of {n} names")
        names = tuple(str(x) for x in names_raw)
        for x in names:
            if not x or "/" in x or " " in x:
                raise ConfigError(f"drones.names: invalid name {x!r}")
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ConfigError(f"drones.names: duplicate name {dup[0]!r}")
    raw = s.raw("airframe", "paper")
    sources, embedded = _airframes(raw, names, base)
    s.done()
    leader_af = sources[leader]
    shared = all(src.text == leader_af.text for src in sources)
    drones = Drones(
        start=start,
        start_yaw=np.deg2rad(yaw),
        leader=leader,
        names=names,
        airframe=leader_af.label,
        # one registered airframe for all: as before (the sources follow from the name)
        airframes=() if shared and leader_af.registered else sources,
    )
    return drones, embedded


#: ``drones.airframe`` mapping key that gives the airframe of the drones it does not name
AIRFRAME_DEFAULT = "default"
#: key of an airframe given as MJCF text (how a scene embeds an airframe file)
AIRFRAME_MJCF = "mjcf"


def _airframe_entry(value: Any, where: str, base: Path | None) -> tuple[AirframeSource, Any]:
    """One airframe: a registered name, a file, or embedded MJCF; and its embedded form.

    The embedded form is what the scene's copy of the mission holds: a file becomes
    ``{file: <as written>, mjcf: <its text>}`` so that the scene needs no file to load.
    """
    if isinstance(value, Mapping):
        e = Section(value, where)
        text = e.string(AIRFRAME_MJCF)
        label = e.string("file", "embedded")
        e.done()
        try:
            return embedded_airframe(text, label=label), value
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    if not isinstance(value, str):
        raise ConfigError(
            f"{where}: expected an airframe name, a file path or {{mjcf: ...}}, got {value!r}"
        )
    if value in AIRFRAMES:
        return registered_airframe(value), value
    if value.lower().endswith(".xml") or "/" in value or "\\" in value:
        path = Path(_resolve(value, base))
        try:
            found = airframe_file(path, label=value)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        return found, {"file": value, AIRFRAME_MJCF: found.text}
    raise ConfigError(
        f"{where}: unknown value {value!r}; valid: {', '.join(AIRFRAMES.names())}, or the "
        "path of an airframe .xml file"
    )


def _airframes(
    raw: Any, names: tuple[str, ...], base: Path | None
) -> tuple[tuple[AirframeSource, ...], Any]:
    """``drones.airframe``: one airframe for all, a list (one per drone) or a mapping.

    A mapping's keys are drone names or indices and :data:`AIRFRAME_DEFAULT` (the airframe
    of the drones it does not name; default ``paper``). Returns each drone's airframe and
    ``raw`` with every file replaced by its embedded form.
    """
    where = "drones.airframe"
    n = len(names)
    if isinstance(raw, list):
        if len(raw) != n:
            raise ConfigError(f"{where}: a list needs one airframe per drone ({n}), got {len(raw)}")
        pairs = [_airframe_entry(v, f"{where}[{i}]", base) for i, v in enumerate(raw)]
        return tuple(p[0] for p in pairs), [p[1] for p in pairs]
    if isinstance(raw, Mapping) and AIRFRAME_MJCF not in raw:
        index = {name: i for i, name in enumerate(names)}
        default, embedded = registered_airframe("paper"), dict(raw)
        given: dict[int, AirframeSource] = {}
        for key, value in raw.items():
            key_text = str(key)
            src, embedded[key] = _airframe_entry(value, f"{where}.{key_text}", base)
            if key_text == AIRFRAME_DEFAULT:
                default = src
                continue
            if key_text in index:
                i = index[key_text]
            elif not isinstance(key, bool) and key_text.isdigit() and int(key_text) < n:
                i = int(key_text)
            else:
                raise ConfigError(
                    f"{where}.{key_text}: not a drone: the keys are drone names "
                    f"({', '.join(names[:4])}{', ...' if n > 4 else ''}), indices 0 to {n - 1} "
                    f"and {AIRFRAME_DEFAULT!r}"
                )
            if i in given:
                raise ConfigError(f"{where}.{key_text}: drone {names[i]} is given twice")
            given[i] = src
        return tuple(given.get(i, default) for i in range(n)), embedded
    src, embedded_one = _airframe_entry(raw, where, base)
    return (src,) * n, embedded_one


def _with_airframes(source: Any, embedded: Any) -> Any:
    """The source with ``drones.airframe``'s files as embedded MJCF (a scene needs no file)."""
    drones = source.get("drones") if isinstance(source, dict) else None
    if isinstance(drones, dict) and "airframe" in drones:
        drones["airframe"] = _plain(embedded)
    return source


def _swarm_apf_defaults(drones: Drones) -> dict[str, float]:
    """The ``apf`` defaults of the drones' airframes; for mixed airframes, the largest.

    Each airframe's are the paper's scaled to its collision radius
    (:func:`~mjswarm.vehicle.airframe.scaled_defaults`: lengths with the radius, gains with
    its cube; the paper airframe's are the field's own), over which the keys its file gives
    (``airframe/apf_<key>``, e.g. ``cf2``'s ``floor_influence`` 0.3 m) win. A swarm of
    several airframes takes, key by key, the largest over them (distances the largest
    airframe needs keep every pair apart); ``floor_influence`` counts as ``influence``
    for an airframe that gives none.
    """
    paper = {f.name: getattr(APFSettings(), f.name) for f in dataclasses.fields(APFSettings)}
    per = []
    for src, _ in drones.groups:
        own = scaled_defaults(airframe_radius(src), paper, (APF_LENGTH_KEYS, APF_GAIN_KEYS))
        per.append({**own, **apf_defaults_of(src)})
    if len(per) == 1:
        return per[0]
    out = {key: max(d[key] for d in per) for key in (*APF_LENGTH_KEYS, *APF_GAIN_KEYS)}
    floor = max(d.get("floor_influence", d["influence"]) for d in per)
    if floor != out["influence"]:
        out["floor_influence"] = floor
    return out


def _swarm_safety_defaults(drones: Drones) -> dict[str, float]:
    """The ``safety`` margins of the swarm's largest airframe, scaled to its radius."""
    radius = max(airframe_radius(src) for src, _ in drones.groups)
    paper = {key: getattr(SafetySettings(), key) for key in SAFETY_LENGTH_KEYS}
    return scaled_defaults(radius, paper, (SAFETY_LENGTH_KEYS,))


def _with_defaults(raw: Any, defaults: Mapping[str, float]) -> Any:
    """A section's mapping over ``defaults`` (the mission's keys win); other values as given."""
    if raw is None or isinstance(raw, Mapping):
        return {**defaults, **(raw or {})}
    return raw


def _formation(s: Section, drones: Drones) -> FormationSpec:
    n = drones.n
    expected = s.array("expected_final", (n, 3)) if s.has("expected_final") else None
    given = [k for k in ("offsets", "polar", "shape") if s.has(k)]
    if len(given) > 1:
        raise ConfigError(f"formation: give only one of offsets, polar, shape (got {given})")
    if s.has("offsets"):
        offsets = s.array("offsets", (n, 3))
    elif s.has("polar"):
        slots = s.array("polar", (n - 1, 3))
        lam, phi, dz = slots[:, 0], np.deg2rad(slots[:, 1]), slots[:, 2]
        if np.any(lam < 0):
            raise ConfigError("formation.polar: distances (lambda) must be >= 0")
        followers = np.stack([lam * np.cos(phi), lam * np.sin(phi), dz], axis=1)
        offsets = np.insert(followers, drones.leader, np.zeros(3), axis=0)
    elif s.has("shape"):
        shape = s.section("shape")
        from mjswarm.planning.formation import SHAPES as FORMATION_SHAPES
        from mjswarm.planning.formation import Formation

        name = shape.string("name", choices=FORMATION_SHAPES)
        spacing = shape.number("spacing", positive=True)
        shape.done()
        offsets = np.array(
            # geometry only here: slot spacing against the real radius is checked at build
            Formation.shape(
                name, n, spacing=spacing, leader=drones.leader, drone_radius=1e-9
            ).offsets
        )
    elif expected is not None:
        offsets = expected - expected[drones.leader]
    else:
        offsets = np.zeros((n, 3)) if n == 1 else None  # type: ignore[assignment]
        if offsets is None:
            raise ConfigError(
                "formation: give offsets, polar, shape or expected_final for every drone"
            )
    gains = settings_from_mapping(ConsensusGains, s.raw("gains", None), "formation.gains")
    s.done()
    if np.any(offsets[drones.leader] != 0.0):
        raise ConfigError("formation.offsets: the leader's row must be [0, 0, 0]")
    return FormationSpec(offsets=offsets, expected_final=expected, gains=gains)


def _leader(s: Section, drones: Drones, *, has_target: bool) -> LeaderSpec:
    path = s.string("path", "target", choices=LEADER_PATHS.names())
    speed = s.number("speed", 2.0, positive=True)
    entry = LEADER_PATHS.get(path)
    own = [f.name for f in dataclasses.fields(entry.settings) if f.init]
    for key in s.data:
        if key not in ("path", "speed", "yaw", *own):
            valid = ", ".join(["path", "speed", "yaw", *own])
            raise ConfigError(
                f"leader.{key}: unknown key for path {path!r}; valid keys here: {valid}"
            )
    settings: Any = settings_from_mapping(
        entry.settings, {k: v for k, v in s.data.items() if k in own}, "leader"
    )
    if entry.needs_target and not has_target:
        raise ConfigError(f"leader.path: {path!r} needs a target section")
    i = drones.leader
    context = PathContext(start=drones.start[i], yaw=float(drones.start_yaw[i]), speed=speed)
    try:  # built once here so that a path that cannot be flown fails when it is loaded
        built = entry.build(settings, context)
    except ConfigError as exc:
        raise ConfigError(f"leader: path {path!r}: {exc}") from None
    yaw = s.string("yaw", "fixed" if built is None else "heading", choices=YAW_MODES)
    return LeaderSpec(path=path, speed=speed, yaw=yaw, settings=settings)


def _target(s: Section, arena: Arena) -> Target:
    pos = s.vector("pos", 3)
    radius = s.number("radius", 0.5, positive=True)
    motion = _motion(s.raw("motion", None), "target.motion", MotionContext(pos, 0.0, *_box(arena)))
    s.done()
    return Target(pos=pos, motion=motion, radius=radius)


def _box(arena: Arena) -> tuple[np.ndarray, np.ndarray]:
    return arena.lower, arena.upper


#: the orientation keys of an obstacle (give at most one)
ORIENTATION_KEYS = ("euler_deg", "quat")


def _orientation(s: Section) -> np.ndarray:
    """``obstacles[j].euler_deg`` ([roll, pitch, yaw] [deg], Z-Y-X) or ``.quat`` (wxyz)."""
    given = [k for k in ORIENTATION_KEYS if s.has(k)]
    if len(given) > 1:
        raise ConfigError(f"{s.path}: give euler_deg or quat, not both")
    if not given:
        return IDENTITY
    if given[0] == "euler_deg":
        q = euler_to_quat(np.deg2rad(s.vector("euler_deg", 3)))
    else:
        q = s.vector("quat", 4)
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise ConfigError(f"{s.path}.quat: must not be zero, got {q.tolist()}")
        q = q / norm
    q = q if q[0] >= 0 else -q
    q.setflags(write=False)
    return q


def _resolve(value: Any, base: Path | None) -> Any:
    """File paths (strings, alone or in a list) read relative to ``base``."""
    if isinstance(value, str):
        return value if base is None or Path(value).is_absolute() else str(base / value)
    if isinstance(value, list):
        return [_resolve(v, base) if isinstance(v, str) else v for v in value]
    return value


def _reads_files(value: Any) -> bool:
    return isinstance(value, str) or (
        isinstance(value, list) and any(isinstance(v, str) for v in value)
    )


def _obstacles(
    raw: Any, arena: Arena, base: Path | None
) -> tuple[tuple[Obstacle, ...], dict[int, dict[str, Any]]]:
    """The obstacles, and for those whose shape read files, its keys without files."""
    if not isinstance(raw, list):
        raise ConfigError("obstacles: expected a list")
    out = []
    inline: dict[int, dict[str, Any]] = {}
    for j, item in enumerate(raw):
        where = f"obstacles[{j}]"
        s = Section(item, where)
        name = s.string("name", f"obstacle{j}")
        if not name or any(c in name for c in "/ \t\n"):
            raise ConfigError(f"{where}.name: must be a word without spaces or slashes")
        shape = s.string("shape", "sphere", choices=SHAPES.names())
        cls = SHAPES.get(shape)
        keys = [f.name for f in dataclasses.fields(cls) if f.init]
        file_keys = tuple(getattr(cls, "file_keys", ()))
        given = {k: s.raw(k) for k in keys if s.has(k)}
        files = any(_reads_files(given.get(k)) for k in file_keys)
        given = {k: _resolve(v, base) if k in file_keys else v for k, v in given.items()}
        geometry: Any = settings_from_mapping(cls, given, where)
        if files and hasattr(geometry, "inline"):
            inline[j] = {"keys": keys, "inline": geometry.inline()}
        quat = _orientation(s)
        pos = s.vector("pos", 3)
        context = MotionContext(pos, float(geometry.bounding_radius), *_box(arena))
        motion = _motion(s.raw("motion", None), f"{where}.motion", context)
        s.done()
        out.append(
            Obstacle(name=name, shape=shape, geometry=geometry, pos=pos, motion=motion, quat=quat)
        )
    return _unique_names(tuple(out)), inline


def _unique_names(obstacles: tuple[Obstacle, ...]) -> tuple[Obstacle, ...]:
    """``obstacles``, refused when two share a name."""
    seen: set[str] = set()
    for ob in obstacles:
        if ob.name in seen:
            raise ConfigError(f"obstacles: duplicate name {ob.name!r}")
        seen.add(ob.name)
    return obstacles


def _with_inline(source: Any, inline: dict[int, dict[str, Any]]) -> Any:
    """The source with each file-reading shape's keys replaced by its file-free form.

    A scene embeds its mission: with the mesh files read into the mission's points, the
    scene needs no file to load.
    """
    for j, entry in inline.items():
        item = source["obstacles"][j]
        kept = {k: v for k, v in item.items() if k not in entry["keys"]}
        source["obstacles"][j] = {**kept, **entry["inline"]}
    return source


def _motion(raw: Any, where: str, context: MotionContext) -> Motion:
    s = Section(raw, where)
    kind = s.string("type", "static", choices=MOTIONS.names())
    return MOTIONS.get(kind).parse({k: v for k, v in s.data.items() if k != "type"}, context, where)


def _render(s: Section) -> RenderSpec:
    r = RenderSpec(
        camera=s.string("camera", RenderSpec.camera),
        fps=s.integer("fps", RenderSpec.fps, minimum=1),
        width=s.integer("width", RenderSpec.width, minimum=16),
        height=s.integer("height", RenderSpec.height, minimum=16),
        quality=s.string("quality", RenderSpec.quality, choices=("draft", "normal", "high")),
        inset=s.string("inset", RenderSpec.inset, choices=("follow", "none")),
    )
    s.done()
    return r


def _plain(data: Any) -> Any:
    """A JSON-safe deep copy (tuples to lists, numpy scalars to Python)."""
    if isinstance(data, Mapping):
        return {str(k): _plain(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_plain(v) for v in data]
    if isinstance(data, np.generic):
        return data.item()
    return data


def perturbed(
    mission: Mission, *, seed: int, amount: float, clearance: float = 1.0, tries: int = 100
) -> Mission:
    """The same mission with drone starts and obstacle starts moved by up to ``amount`` [m].

    Each start moves horizontally by a uniform random offset in the disc of radius
    ``amount`` (altitudes are kept: they were chosen to put the obstacles in the way).
    Obstacles whose motion has a reflection box stay inside it. A draw that puts a drone
    within ``clearance`` of an obstacle's exact surface (as turned), or two drones
    within ``2 clearance`` of each other, is drawn again: a run must not start in a
    collision. The result records ``seed``.

    Args:
        mission: the mission to perturb.
        seed: seed of the random generator (``numpy.random.default_rng``).
        amount: largest horizontal displacement [m], >= 0.
        clearance: smallest start distance from a drone's centre to an obstacle's
            surface [m] (the airframe's collision radius is 0.35 m).
        tries: draws before giving up with a ConfigError.
    """
    if not np.isfinite(amount) or amount < 0:
        raise ConfigError(f"perturbation must be a finite distance >= 0 m, got {amount}")
    rng = np.random.default_rng(seed)
    source = json.loads(json.dumps(mission.source))
    if mission.world is not None:  # its obstacles move like the others: written out
        source["obstacles"] = [*source.get("obstacles", []), *_plain(mission.world.obstacles)]
        del source["world"]

    def disc(k: int) -> np.ndarray:
        r = amount * np.sqrt(rng.uniform(0.0, 1.0, k))
        a = rng.uniform(0.0, 2.0 * np.pi, k)
        return np.stack([r * np.cos(a), r * np.sin(a), np.zeros(k)], axis=1)

    for _ in range(tries):
        start = mission.drones.start + disc(mission.drones.n)
        moved = disc(len(mission.obstacles))
        obs = []
        for j, ob in enumerate(mission.obstacles):
            pos = ob.pos + moved[j]
            lower, upper = getattr(ob.motion, "lower", None), getattr(ob.motion, "upper", None)
            if lower is not None and upper is not None:
                pos = np.clip(pos, lower, upper)
            obs.append(pos)
        gap = np.array(
            [
                dataclasses.replace(ob, pos=p).distance(start)
                for ob, p in zip(mission.obstacles, obs)
            ]
        )  # (M, N): each moved obstacle's exact surface to each drone
        pair = np.linalg.norm(start[:, None] - start[None], axis=-1)
        np.fill_diagonal(pair, np.inf)
        if (gap.size == 0 or gap.min() >= clearance) and pair.min(initial=np.inf) >= 2 * clearance:
            break
    else:
        raise ConfigError(
            f"{mission.name}: no start within {amount} m keeps {clearance} m from the obstacles "
            f"after {tries} draws"
        )
    source["drones"]["start"] = start.tolist()
    for j, pos in enumerate(obs):
        source["obstacles"][j]["pos"] = pos.tolist()
    source["seed"] = int(seed)
    return mission_from_dict(source, origin=f"{mission.name} (perturbed, seed {seed})")
