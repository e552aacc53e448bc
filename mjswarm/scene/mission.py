"""Mission files: the human-editable source of every scene.

A mission is a YAML mapping (see ``docs/missions.md`` and ``scenes/*.yaml``)
with the sections ``name``, ``description``, ``seed``, ``timing``, ``arena``,
``drones``, ``formation``, ``leader``, ``target``, ``obstacles``,
``controller``, ``apf``, ``physics`` and ``render``. :func:`load_mission`
reads and validates it strictly (unknown keys, wrong types, NaN, negative
sizes are errors that name the entry) into frozen dataclasses.

The same mapping, as JSON, is embedded in every generated scene XML, so a
scene carries its mission: :func:`mission_from_json`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mjswarm.control import CONTROLLERS
from mjswarm.errors import ConfigError
from mjswarm.planning import PLANNERS
from mjswarm.scene.schema import Section
from mjswarm.settings import settings_from_mapping
from mjswarm.vehicle.forces import FORCES

MOTION_TYPES = ("static", "linear", "periodic", "waypoints")
SHAPES = ("sphere", "box", "cylinder")
LEADER_PATHS = ("target", "hover", "waypoints", "s_path", "spiral", "steps")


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


@dataclass(frozen=True)
class Motion:
    """How a mocap body (obstacle or target) moves; evaluated by :mod:`mjswarm.world.motions`.

    Attributes:
        kind: one of :data:`MOTION_TYPES`.
        velocity: ``(3,)`` [m/s] for ``linear`` (reflected at ``lower``/``upper``).
        lower, upper: ``(3,)`` reflection box [m] for ``linear`` (the arena by default).
        amplitude: ``(3,)`` [m] and ``period`` [s], ``phase`` [rad] for ``periodic``.
        points: ``(K, 3)`` [m], ``speed`` [m/s], ``loop`` for ``waypoints``
            (the body starts at the first point).
    """

    kind: str = "static"
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    period: float = 1.0
    phase: float = 0.0
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    speed: float = 0.0
    loop: bool = False


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: a mocap body with one collision geom.

    Attributes:
        name: body name (``obstacle{j}`` by default).
        shape: one of :data:`SHAPES`.
        size: MuJoCo geom size [m]: ``[r]`` sphere, ``[hx, hy, hz]`` box
            half-sizes, ``[r, half_height]`` cylinder.
        pos: ``(3,)`` start position [m].
        motion: how it moves.
    """

    name: str
    shape: str
    size: np.ndarray
    pos: np.ndarray
    motion: Motion

    @property
    def radius(self) -> float:
        """Radius of the bounding sphere [m] (the sphere's own radius for spheres)."""
        if self.shape == "sphere":
            return float(self.size[0])
        if self.shape == "box":
            return float(np.linalg.norm(self.size))
        return float(np.hypot(self.size[0], self.size[1]))


@dataclass(frozen=True)
class Target:
    """The leader's goal: a visual-only mocap body.

    Attributes:
        pos: ``(3,)`` start position [m]; motion as for obstacles.
    """

    pos: np.ndarray
    motion: Motion
    radius: float = 0.5


@dataclass(frozen=True)
class Drones:
    """The fleet.

    Attributes:
        start: ``(N, 3)`` start positions [m].
        start_yaw: ``(N,)`` start headings [rad].
        leader: index of the leader.
        names: MJCF prefixes without the slash, ``drone{i}`` by default.
    """

    start: np.ndarray
    start_yaw: np.ndarray
    leader: int
    names: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of drones."""
        return int(self.start.shape[0])


@dataclass(frozen=True)
class FormationSpec:
    """The formation as written in the mission.

    Attributes:
        offsets: ``(N, 3)`` slots in the leader's yaw frame [m], leader's zero.
        expected_final: ``(N, 3)`` expected end positions [m] or ``None``.
        gains: raw consensus gain mapping (``beta``, ``gamma``), validated by the planner.
    """

    offsets: np.ndarray
    expected_final: np.ndarray | None
    gains: Mapping[str, Any]


@dataclass(frozen=True)
class LeaderSpec:
    """How the leader moves: ``path`` is one of :data:`LEADER_PATHS`.

    Attributes:
        path: the kind of path.
        speed: cruise speed [m/s].
        params: the remaining path parameters, validated by the planner.
    """

    path: str
    speed: float
    params: Mapping[str, Any]


@dataclass(frozen=True)
class RenderSpec:
    """Video defaults (each overridable on the command line)."""

    camera: str = "chase"
    fps: int = 30
    width: int = 640
    height: int = 480


@dataclass(frozen=True)
class Mission:
    """A whole validated mission; ``source`` is the mapping it was read from."""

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
    apf_settings: Mapping[str, Any]
    contacts: bool
    render: RenderSpec
    source: Mapping[str, Any]
    #: the planner's registered name (``planner.type``)
    planner: str = "paper"
    #: force settings of ``physics.forces``, instances of registered force dataclasses
    forces: tuple[Any, ...] = ()

    def to_json(self) -> str:
        """The source mapping as compact, key-sorted JSON (embedded in scenes)."""
        return json.dumps(self.source, sort_keys=True, separators=(",", ":"))


# ---------------------------------------------------------------------- loading
def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission YAML file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such mission file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read mission file ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise ConfigError(f"{p}: invalid YAML{where}: {problem}") from None
    return mission_from_dict(data, origin=str(p))


def mission_from_json(text: str, *, origin: str = "scene") -> Mission:
    """A mission from the JSON a scene embeds."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{origin}: embedded mission is not valid JSON ({exc.msg})") from None
    return mission_from_dict(data, origin=origin)


def mission_from_dict(data: Any, *, origin: str = "mission") -> Mission:
    """Validate a mission mapping (as loaded from YAML or JSON)."""
    try:
        return _parse(data)
    except ConfigError as exc:
        raise ConfigError(f"{origin}: {exc}") from None


def _parse(data: Any) -> Mission:
    root = Section(data, "")
    name = root.string("name")
    if not name or any(c in name for c in "/\\ \t\n"):
        raise ConfigError(f"name: must be a non-empty word without spaces or slashes, got {name!r}")
    description = root.string("description", "")
    seed = root.integer("seed", 0, minimum=0)
    timing = _timing(root.section("timing"))
    arena = _arena(root.section("arena", required=True))
    drones = _drones(root.section("drones", required=True))
    formation = _formation(root.section("formation"), drones)
    leader = _leader(root.section("leader"))
    target = _target(root.section("target"), arena) if root.has("target") else None
    if target is None:
        root.raw("target", None)
    if leader.path == "target" and target is None:
        raise ConfigError("leader.path: 'target' needs a target section")
    obstacles = _obstacles(root.raw("obstacles", []), arena)
    ctrl = root.section("controller")
    controller = ctrl.string("type", "mpc", choices=CONTROLLERS.names())
    controller_settings = {k: v for k, v in ctrl.data.items() if k != "type"}
    ctrl._used.update(controller_settings)
    apf = root.section("apf")
    apf_settings = dict(apf.data)
    apf._used.update(apf_settings)
    if apf_settings.get("field") is False:  # YAML 1.1 reads a bare `off` as false
        apf_settings["field"] = "off"
    physics = root.section("physics")
    contacts = physics.boolean("contacts", True)
    forces = _forces(physics.raw("forces", []))
    physics.done()
    planner_section = root.section("planner")
    planner = planner_section.string("type", "paper", choices=PLANNERS.names())
    planner_section.done()
    render = _render(root.section("render"))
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
        source=_plain(data),
        planner=planner,
        forces=forces,
    )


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


def _drones(s: Section) -> Drones:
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
    s.done()
    return Drones(start=start, start_yaw=np.deg2rad(yaw), leader=leader, names=names)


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
        from mjswarm.planning.formation import SHAPES, Formation

        name = shape.string("name", choices=SHAPES)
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
    gains = s.raw("gains", {})
    if not isinstance(gains, Mapping):
        raise ConfigError("formation.gains: expected a mapping")
    s.done()
    if np.any(offsets[drones.leader] != 0.0):
        raise ConfigError("formation.offsets: the leader's row must be [0, 0, 0]")
    return FormationSpec(offsets=offsets, expected_final=expected, gains=dict(gains))


def _leader(s: Section) -> LeaderSpec:
    path = s.string("path", "target", choices=LEADER_PATHS)
    speed = s.number("speed", 2.0, positive=True)
    params = {k: v for k, v in s.data.items() if k not in ("path", "speed")}
    s._used.update(params)
    return LeaderSpec(path=path, speed=speed, params=params)


def _target(s: Section, arena: Arena) -> Target:
    pos = s.vector("pos", 3)
    radius = s.number("radius", 0.5, positive=True)
    motion = _motion(s.section("motion"), pos, 0.0, arena)
    s.done()
    return Target(pos=pos, motion=motion, radius=radius)


def _obstacles(raw: Any, arena: Arena) -> tuple[Obstacle, ...]:
    if not isinstance(raw, list):
        raise ConfigError("obstacles: expected a list")
    out = []
    for j, item in enumerate(raw):
        s = Section(item, f"obstacles[{j}]")
        name = s.string("name", f"obstacle{j}")
        shape = s.string("shape", "sphere", choices=SHAPES)
        if shape == "sphere":
            size = np.array([s.number("radius", positive=True)])
        elif shape == "box":
            size = s.vector("half_size", 3)
        else:
            size = np.array(
                [s.number("radius", positive=True), s.number("half_height", positive=True)]
            )
        if np.any(size <= 0):
            raise ConfigError(f"obstacles[{j}]: sizes must be > 0, got {size.tolist()}")
        pos = s.vector("pos", 3)
        obstacle = Obstacle(name=name, shape=shape, size=size, pos=pos, motion=Motion())
        motion = _motion(s.section("motion"), pos, obstacle.radius, arena)
        s.done()
        out.append(Obstacle(name=name, shape=shape, size=size, pos=pos, motion=motion))
    names = [o.name for o in out]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise ConfigError(f"obstacles: duplicate name {dup[0]!r}")
    return tuple(out)


def _motion(s: Section, pos: np.ndarray, radius: float, arena: Arena) -> Motion:
    kind = s.string("type", "static", choices=MOTION_TYPES)
    where = s.path
    if kind == "static":
        s.done()
        return Motion()
    if kind == "linear":
        velocity = s.vector("velocity", 3)
        if s.has("speed"):
            speed = s.number("speed", minimum=0.0)
            norm = float(np.linalg.norm(velocity))
            if norm == 0:
                raise ConfigError(f"{where}.velocity: a direction is needed with speed")
            velocity = velocity / norm * speed
        lower = s.vector("lower", 3, arena.lower + radius)
        upper = s.vector("upper", 3, arena.upper - radius)
        s.done()
        if np.any(upper <= lower):
            raise ConfigError(f"{where}: reflection box is empty (upper <= lower)")
        if np.any(pos < lower) or np.any(pos > upper):
            raise ConfigError(f"{where}: start {pos.tolist()} is outside its reflection box")
        return Motion(kind="linear", velocity=velocity, lower=lower, upper=upper)
    if kind == "periodic":
        amplitude = s.vector("amplitude", 3)
        period = s.number("period", positive=True)
        phase = np.deg2rad(s.number("phase_deg", 0.0))
        s.done()
        return Motion(kind="periodic", amplitude=amplitude, period=period, phase=float(phase))
    points = s.array("points", (None, 3))
    speed = s.number("speed", positive=True)
    loop = s.boolean("loop", False)
    s.done()
    points = np.concatenate([pos[None], points], axis=0)
    if points.shape[0] < 2:
        raise ConfigError(f"{where}.points: need at least one waypoint after the start")
    return Motion(kind="waypoints", points=points, speed=speed, loop=loop)


def _render(s: Section) -> RenderSpec:
    r = RenderSpec(
        camera=s.string("camera", RenderSpec.camera),
        fps=s.integer("fps", RenderSpec.fps, minimum=1),
        width=s.integer("width", RenderSpec.width, minimum=16),
        height=s.integer("height", RenderSpec.height, minimum=16),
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
    within ``clearance`` of an obstacle's (bounding-sphere) surface, or two drones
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

    def disc(k: int) -> np.ndarray:
        r = amount * np.sqrt(rng.uniform(0.0, 1.0, k))
        a = rng.uniform(0.0, 2.0 * np.pi, k)
        return np.stack([r * np.cos(a), r * np.sin(a), np.zeros(k)], axis=1)

    radius = np.array([ob.radius for ob in mission.obstacles]).reshape(-1)
    for _ in range(tries):
        start = mission.drones.start + disc(mission.drones.n)
        moved = disc(len(mission.obstacles))
        obs = []
        for j, ob in enumerate(mission.obstacles):
            pos = ob.pos + moved[j]
            if ob.motion.lower is not None and ob.motion.upper is not None:
                pos = np.clip(pos, ob.motion.lower, ob.motion.upper)
            obs.append(pos)
        obs_arr = np.array(obs).reshape(-1, 3)
        gap = np.linalg.norm(start[:, None] - obs_arr[None], axis=-1) - radius[None]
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
