"""Scene builder: a :class:`~mjswarm.scene.mission.Mission` becomes MJCF (via MjSpec).

Layout of every generated model (the simulator relies on it):

- drones first: body ``drone{i}/body`` (body id ``i + 1``) with free joint
  ``drone{i}/root``, so ``qpos[:7N]`` and ``qvel[:6N]`` hold the drones in order;
- then mocap bodies ``obstacle{j}``, turned by the obstacle's orientation, with
  one collision geom ``obstacle{j}/geom`` (a primitive) or one mesh geom
  ``obstacle{j}/part{k}`` per convex part of a ``mesh`` (its points in the mesh
  asset ``obstacle{j}/mesh{k}``); then ``target`` (visual only) and ``swarm``
  (follows the swarm's centroid and carries the ``chase`` and ``top`` cameras);
  a fixed ``overview`` camera looks at the arena;
- the mission itself, as JSON, in the custom text ``mjswarm/mission``, so that
  ``mjswarm sim scene.xml`` needs nothing else; the scene is self-contained
  (no includes, no mesh files: mesh points are inline) and loads in stock MuJoCo.

The mission is the one source of truth: a scene ``.xml`` is compared with a
scene rebuilt from its embedded mission, number by number where physics reads
it (bodies' mass, inertia, pose and centre of mass; joints; geoms' type, size,
pose, mesh points and contact settings, the floor's included; sites; the
physics options; the custom numerics the controllers read), and a difference
is refused with the element, both values and the fix named. Colours,
materials, textures, lights and cameras may be edited freely. A model with a
non-finite number anywhere is refused with the element named. Impossible
starts (a drone outside the arena, below the floor, inside or touching an
obstacle, or overlapping another drone) and a target inside an obstacle are
refused when a scene is built or loaded.

Speed: attaching a drone with ``MjsFrame.attach_body`` rescans the whole spec, so
attaching N drones costs time quadratic in N (15-30 s at 1,000). The drones are written
as MJCF text instead, named and classed as attaching names them, and parsed at once
(:func:`build_spec`) or, for :func:`build_scene`, in parts of 125 attached whole; the
scene's MJCF is written from a stand-in drone repeated. The MJCF is ``to_xml()`` of the
attached build byte for byte and the compiled model the attached one number for number
(``tests/test_fast_build.py``); an airframe the text cannot reproduce is attached.

Collision filtering: drones (contype 1, conaffinity 3) touch each other,
obstacles and the floor; obstacles and the floor (contype 2, conaffinity 1)
do not touch each other.
"""

from __future__ import annotations

import contextlib
import copy
import math
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import mujoco
import numpy as np

from mjswarm import __version__
from mjswarm.errors import ConfigError, SceneError
from mjswarm.rotations import euler_to_quat, quat_to_mat
from mjswarm.scene.catalog import scene_path
from mjswarm.scene.mission import Mission, Obstacle, load_mission, mission_from_json
from mjswarm.vehicle.airframe import AirframeSource

MISSION_TEXT = "mjswarm/mission"
VERSION_TEXT = "mjswarm/version"
CAMERAS = ("chase", "top", "overview")

#: what to do about a scene .xml that disagrees with its mission
FIX = "edit the mission .yaml and run `mjswarm build` (the scene .xml is generated from it)"


def _geom_type(name: str) -> mujoco.mjtGeom:
    value = getattr(mujoco.mjtGeom, f"mjGEOM_{name.upper()}", None)
    if not isinstance(name, str) or value is None:
        raise SceneError(f"unknown MJCF geom type {name!r}")
    return value


def build_spec(
    mission: Mission, *, airframe_xml: Path | None = None, reference: bool = False
) -> mujoco.MjSpec:
    """The MjSpec of a mission's scene (see the module docstring for its layout).

    The drones are written as MJCF text in one piece (the airframe's elements renamed
    with each drone's prefix, as :meth:`mujoco.MjsFrame.attach_body` names them) and
    parsed once, so a build costs time linear in the number of drones. The airframe's
    text is checked once per process against the attached reference (the MJCF and
    every number of the compiled model identical); an airframe the text path cannot
    reproduce is attached drone by drone instead.

    Args:
        mission: the mission.
        airframe_xml: the airframe MJCF of every drone (default: the mission's
            ``drones.airframe``, each drone's own).
        reference: attach every drone with ``attach_body`` (time quadratic in the
            number of drones: the reference the text path is tested against).
    """
    return _build(mission, airframe_xml, reference=reference, chunk=None)


def _build(
    mission: Mission, airframe_xml: Path | None, *, reference: bool, chunk: int | None
) -> mujoco.MjSpec:
    """:func:`build_spec`; with ``chunk``, a spec to compile only (see :meth:`_DroneText.spec`)."""
    quats = [euler_to_quat(np.array([0.0, 0.0, float(yaw)])) for yaw in mission.drones.start_yaw]
    if airframe_xml is None and mission.drones.mixed:
        return _mixed_spec(mission, quats, reference=reference)
    if airframe_xml is None:
        source = mission.drones.groups[0][0]
        airframe_text, airframe_xml = source.text, source.path
    else:
        airframe_text = _read_airframe(airframe_xml)
    radius = _collision_radius(_parse_airframe(airframe_text, airframe_xml))
    _check_starts(mission, radius)
    _check_formation(mission, radius)
    drones = _DroneText.of(airframe_text, airframe_xml) if not reference else None
    return _scene_spec(
        mission,
        mission.drones.names,
        mission.drones.start,
        quats,
        drones,
        airframe_text,
        airframe_xml,
        chunk=chunk,
    )


def _mixed_spec(mission: Mission, quats: list[np.ndarray], *, reference: bool) -> mujoco.MjSpec:
    """:func:`_build` for drones of several airframes (``drones.airframe`` a list or mapping).

    Each drone is its airframe's text (:class:`_DroneText`) in drone order, parsed in one
    piece; where an airframe's text cannot reproduce it (or with ``reference``) every drone
    is attached instead.
    """
    sources = mission.drones.sources
    radii = {
        src.text: _collision_radius(_parse_airframe(src.text, src.path))
        for src, _ in mission.drones.groups
    }
    radius = np.array([radii[src.text] for src in sources])
    _check_starts(mission, radius)
    _check_formation(mission, float(radius.max()))
    texts = [] if reference else [_DroneText.of(src.text, src.path) for src in sources]
    fleet = _FleetText(texts) if texts and all(t is not None for t in texts) else None
    names = mission.drones.names
    first = sources[0]
    return _scene_spec(
        mission, names, mission.drones.start, quats, fleet, first.text, first.path, fleet=sources
    )


class _FleetText:
    """The MJCF text of drones of several airframes: each drone its airframe's text."""

    def __init__(self, texts: list[_DroneText | None]) -> None:
        self.texts = [t for t in texts if t is not None]

    def spec(
        self,
        names: tuple[str, ...],
        start: np.ndarray,
        quats: list[np.ndarray],
        *,
        chunk: int | None = None,
    ) -> mujoco.MjSpec:
        """A spec holding the drones only, parsed in one piece (``chunk`` is not used)."""
        del chunk
        prefixes = [_attr(f"{name}/") for name in names]
        items = list(zip(self.texts, prefixes))
        custom = "".join(t.custom.replace(_MARK, p) for t, p in items)
        default = "".join(t.default.replace(_MARK, p) for t, p in items)
        frames = "".join(
            f'<frame pos="{_exact(start[i])}" quat="{_exact(quats[i])}">'
            f"{t.body.replace(_MARK, p)}</frame>"
            for i, (t, p) in enumerate(items)
        )
        return mujoco.MjSpec.from_string(
            '<mujoco><compiler angle="radian"/>'
            f"<custom>{custom}</custom><default>{default}</default>"
            f"<worldbody>{frames}</worldbody></mujoco>"
        )


def _scene_spec(
    mission: Mission,
    names: tuple[str, ...],
    start: np.ndarray,
    quats: list[np.ndarray],
    drones: _DroneText | _FleetText | None,
    airframe_text: str,
    airframe_xml: Path,
    *,
    chunk: int | None = None,
    fleet: tuple[AirframeSource, ...] | None = None,
) -> mujoco.MjSpec:
    """The scene's spec with the drones ``names`` (text when ``drones`` is given).

    ``fleet``: each drone's airframe, where they differ (attached one by one when
    ``drones`` is None).
    """
    if drones is not None:
        spec = drones.spec(names, start, quats, chunk=chunk)
    else:
        spec = mujoco.MjSpec()
    spec.modelname = mission.name
    spec.compiler.degree = False
    spec.option.timestep = mission.timing.dt_physics
    if not mission.contacts:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1080
    spec.visual.map.zfar = 2000.0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.stat.extent = float(np.linalg.norm(mission.arena.size))
    spec.stat.center = mission.arena.center.tolist()

    _add_world(spec, mission)
    if drones is None and fleet is not None:
        for i, src in enumerate(fleet):
            _attach_drones(spec, names[i : i + 1], start[i : i + 1], quats[i : i + 1], src.text,
                           src.path)  # fmt: skip
    elif drones is None:
        _attach_drones(spec, names, start, quats, airframe_text, airframe_xml)
    for ob in mission.obstacles:
        body = spec.worldbody.add_body(name=ob.name, pos=ob.pos.tolist(), mocap=True)
        if ob.turned:
            body.quat = ob.quat.tolist()
        rgba = [0.85, 0.45, 0.2, 1.0] if ob.moving else [0.55, 0.57, 0.6, 1.0]
        for name, geom in _obstacle_geoms(spec, ob):
            body.add_geom(name=name, rgba=rgba, contype=2, conaffinity=1, **geom)
    if mission.target is not None:
        body = spec.worldbody.add_body(name="target", pos=mission.target.pos.tolist(), mocap=True)
        body.add_geom(
            name="target/marker",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[mission.target.radius, 0, 0],
            rgba=[0.1, 0.85, 0.2, 0.6],
            contype=0,
            conaffinity=0,
            group=1,
        )
    _add_cameras(spec, mission)
    spec.add_text(name=MISSION_TEXT, data=mission.to_json())
    spec.add_text(name=VERSION_TEXT, data=__version__)
    return spec


@dataclass(frozen=True)
class Scene:
    """A compiled scene and the mission it flies: what :class:`mjswarm.Simulation` runs.

    Attributes:
        model: the compiled MuJoCo model (drones first, then obstacles and target).
        mission: its validated mission.
        xml: the scene's MJCF text (a recording stores it so the run replays alone).
        source: where it came from (a file path, or ``"<mission NAME>"``).
        overrides: what :func:`~mjswarm.experiments.runs.prepare` set over the file's own
            mission, as given (a recording's ``meta["overrides"]``); the mission and
            ``xml`` already fly them.
        from_xml: the model was compiled from ``xml`` (a scene file), not built from the
            mission (MuJoCo writes MJCF numbers to 6 digits: the two agree to that, and a
            run flies again bit for bit only on the same one).
        checked: ``xml`` and ``model`` are what the mission makes (set by the functions
            that make scenes; ``dataclasses.replace`` and a Scene made by hand leave it
            False, and a recorder then writes down the mission and model flown itself,
            :func:`mjswarm.scene.flown.as_flown`).
    """

    model: mujoco.MjModel
    mission: Mission
    xml: str
    source: str = ""
    overrides: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    from_xml: bool = False
    checked: bool = field(default=False, init=False, repr=False, compare=False)

    def made(self) -> Scene:
        """This scene, marked :attr:`checked` (for the functions that make scenes)."""
        object.__setattr__(self, "checked", True)
        return self

    @property
    def n(self) -> int:
        """Number of drones."""
        return self.mission.drones.n

    @property
    def seed(self) -> int:
        """The mission's seed (the default seed of a run)."""
        return self.mission.seed


def build_xml(mission: Mission) -> str:
    """The scene as an MJCF string (what ``mjswarm build`` writes)."""
    return build_scene(mission).xml


def build_model(mission: Mission) -> mujoco.MjModel:
    """The compiled scene of a mission."""
    return build_scene(mission).model


def build_scene(mission: Mission, *, source: str = "") -> Scene:
    """Compile a mission into a :class:`Scene`.

    The model is :func:`build_spec`'s compiled, number for number, and the MJCF its
    ``to_xml()`` byte for byte; both are made without the cost that grows with the square
    of the number of drones where the airframe allows (see :meth:`_DroneText.spec` and
    :func:`_scene_xml`).
    """
    spec = _build(mission, None, reference=False, chunk=_CHUNK)
    try:
        model = _compile_quietly(spec)
    except ValueError as exc:
        raise SceneError(f"{mission.name}: scene does not compile: {exc}") from None
    xml = _scene_xml(mission)
    if xml is None:  # MuJoCo writes it all, from the spec of one piece
        in_parts = _drone_text(mission) is not None and mission.drones.n > _CHUNK
        xml = (build_spec(mission) if in_parts else spec).to_xml()
    return Scene(
        model=model,
        mission=mission,
        xml=xml,
        source=source or f"<mission {mission.name}>",
    ).made()


def _drone_text(mission: Mission) -> _DroneText | None:
    """The drones' text of the mission's airframe, or None where it is attached or mixed."""
    if mission.drones.mixed:
        return None
    source = mission.drones.groups[0][0]
    return _DroneText.of(source.text, source.path)


def _scene_xml(mission: Mission) -> str | None:
    """The scene's MJCF as ``spec.to_xml()`` writes it, without writing every drone.

    MuJoCo writes the scene with one stand-in drone and, in a spec of bare frames, the
    drones' frames; the stand-in's lines (its default classes, numerics and body) are
    then repeated once per drone under its name and frame. None where that cannot be
    done exactly (an airframe that is attached, drones of several airframes, a name MJCF
    would escape).
    """
    if mission.drones.mixed:
        return None
    source = mission.drones.groups[0][0]
    airframe_text, airframe_xml = source.text, source.path
    drones = _DroneText.of(airframe_text, airframe_xml)
    names = mission.drones.names
    if drones is None or not all(_PLAIN_NAME.fullmatch(name) for name in names):
        return None
    start = mission.drones.start
    quats = [euler_to_quat(np.array([0.0, 0.0, float(yaw)])) for yaw in mission.drones.start_yaw]
    one = _scene_spec(mission, (_MARK,), start[:1], quats[:1], drones, airframe_text, airframe_xml)
    return _repeat_drone(one.to_xml(), names, _frame_tags(start, quats))


#: drone names written into MJCF as they are
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_.\-]+")


def _frame_tags(start: np.ndarray, quats: list[np.ndarray]) -> list[str]:
    """Each drone's opening ``<frame ...>`` tag as MuJoCo writes it."""
    spec = mujoco.MjSpec()
    for pos, quat in zip(start, quats):
        spec.worldbody.add_frame(pos=pos.tolist(), quat=quat.tolist())
    tags = [
        line.strip() for line in spec.to_xml().splitlines() if line.strip().startswith("<frame")
    ]
    return [tag[:-2].rstrip() + ">" if tag.endswith("/>") else tag for tag in tags]


def _repeat_drone(xml: str, names: tuple[str, ...], frames: list[str]) -> str | None:
    """``xml`` (one stand-in drone named :data:`_MARK`) with its lines once per drone."""
    lines = xml.split("\n")
    mark = f'"{_MARK}/'
    out: list[str] = []
    k = 0
    while k < len(lines):
        line = lines[k]
        opens_frame = line.strip().startswith("<frame") and not line.endswith("/>")
        if opens_frame and k + 1 < len(lines) and mark in lines[k + 1]:
            indent = line[: len(line) - len(line.lstrip())]
            end = lines.index(indent + "</frame>", k)
            if line.strip() != frames[0]:
                return None  # MuJoCo wrote the stand-in's frame otherwise than its own
            body = "\n".join(lines[k + 1 : end + 1])
            for name, frame in zip(names, frames):
                out.append(indent + frame)
                out.append(body.replace(mark, f'"{name}/'))
            k = end + 1
        elif mark in line:
            indent = line[: len(line) - len(line.lstrip())]
            if line.endswith("/>"):  # a run of one-line elements (the numerics)
                end = k
                while end + 1 < len(lines) and mark in lines[end + 1]:
                    end += 1
            else:  # an element and what it holds (the default classes)
                tag = line.strip()[1:].split(" ", 1)[0]
                end = lines.index(f"{indent}</{tag}>", k)
            block = "\n".join(lines[k : end + 1])
            out.extend(block.replace(mark, f'"{name}/') for name in names)
            k = end + 1
        else:
            out.append(line)
            k += 1
    text = "\n".join(out)
    return None if _MARK in text else text


def load_scene(path: str | Path) -> Scene:
    """A scene ``.xml`` (with its embedded mission) or a mission ``.yaml``, compiled.

    Args:
        path: the file, or the name of a shipped mission (``"hexagon_dynamic"``: its scene
            ``.xml``, see :mod:`mjswarm.scene.catalog`); an existing path wins.

    Raises:
        SceneError, ConfigError: the file is missing, unreadable or invalid, or the name is
            no shipped mission (the message names the file and the problem).
    """
    p = scene_path(path)
    if not p.exists():
        raise SceneError(f"{p}: no such file")
    if p.is_dir():
        raise SceneError(f"{p}: is a folder, not a scene file")
    if p.suffix.lower() in (".yaml", ".yml"):
        mission = load_mission(p)
        try:
            return build_scene(mission, source=str(p))
        except ConfigError as exc:
            raise ConfigError(f"{p}: {exc}") from None
    if p.suffix.lower() != ".xml":
        raise SceneError(f"{p}: expected a scene .xml or a mission .yaml")
    try:
        xml = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{p}: cannot read ({exc})") from None
    model, mission = model_from_xml(xml, origin=str(p))
    try:
        _check_starts(mission, _model_collision_radius(model, mission))
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    return Scene(model=model, mission=mission, xml=xml, source=str(p), from_xml=True).made()


def model_from_xml(
    xml: str, *, origin: str, rebuild: bool = True
) -> tuple[mujoco.MjModel, Mission]:
    """Compile scene MJCF text and read the mission it carries.

    Args:
        xml: the MJCF.
        origin: where it came from, for the errors.
        rebuild: compare the model with the scene its mission builds (False: only its
            layout, for a model a recording says was flown as it is, ``model_from:
            scene_xml``).

    Raises:
        SceneError: the text is not MJCF, holds a non-finite number, carries no mission,
            or its bodies disagree with the mission (the message names the body, both
            values and the fix).
    """
    _check_finite_text(xml, origin)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise SceneError(f"{origin}: not a valid MJCF scene: {msg}") from None
    _check_finite_model(model, origin)
    tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, MISSION_TEXT)
    if tid < 0:
        raise SceneError(f"{origin}: not an mjswarm scene (no custom text {MISSION_TEXT!r})")
    adr, size = model.text_adr[tid], model.text_size[tid]
    raw = bytes(model.text_data[adr : adr + size - 1]).decode("utf-8")
    mission = mission_from_json(raw, origin=origin)
    _check_layout(model, mission, origin)
    if rebuild:
        _check_agrees(model, mission, origin)
        _check_rebuild(model, mission, origin)
    return model, mission


# ----------------------------------------------------------------- internals
def _read_airframe(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read airframe: {exc}") from None


def _parse_airframe(text: str, path: Path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_string(text)
    except ValueError as exc:
        raise SceneError(f"{path}: invalid airframe MJCF: {exc}") from None


def _attach_drones(
    spec: mujoco.MjSpec,
    names: tuple[str, ...],
    start: np.ndarray,
    quats: list[np.ndarray],
    airframe_text: str,
    airframe_xml: Path,
) -> None:
    """The reference: one frame per drone, the airframe attached into it (renamed)."""
    for i, name in enumerate(names):
        frame = spec.worldbody.add_frame(pos=start[i].tolist(), quat=quats[i].tolist())
        # attaching consumes the child spec's body, so each drone gets a fresh parse
        child = _parse_airframe(airframe_text, airframe_xml)
        frame.attach_body(child.body("body"), f"{name}/", "")


#: a stand-in for a drone's prefix in the text of one drone (a private-use character)
_MARK = "\ue000"
#: attributes that name an element of the airframe (renamed with the drone's prefix)
_NAMING = frozenset(
    "name class childclass material texture mesh hfield joint site body target".split()
)
#: what an airframe file may hold for the text path (anything else: attached instead)
_SECTIONS = frozenset("compiler custom default worldbody".split())
_CUSTOM = frozenset(("numeric", "text"))
_BODY_TAGS = frozenset("body inertial joint freejoint geom site camera light".split())


class _DroneText:
    """The MJCF text of the drones of a scene, from one airframe file.

    Holds, per section of the airframe (custom numerics, default classes, the body),
    the text of one drone with every name it gives or refers to prefixed by
    :data:`_MARK`; a scene's drones are that text once per drone with the mark
    replaced by the drone's prefix, the body inside a ``<frame>`` at the drone's start.
    The numbers are the airframe file's own text, the frames' written with all 17
    digits, so the compiled model is the attached one number for number.
    """

    _cache: dict[str, _DroneText | None] = {}

    def __init__(self, custom: str, default: str, body: str) -> None:
        self.custom, self.default, self.body = custom, default, body

    @classmethod
    def of(cls, airframe_text: str, airframe_xml: Path) -> _DroneText | None:
        """The text of an airframe's drones, or None where only attaching reproduces it."""
        if airframe_text not in cls._cache:
            found = cls._from_airframe(airframe_text)
            if found is not None and not found._reproduces(airframe_text, airframe_xml):
                found = None
            cls._cache[airframe_text] = found
        return cls._cache[airframe_text]

    @classmethod
    def _from_airframe(cls, text: str) -> _DroneText | None:
        try:
            root = ET.fromstring(text)
        except ET.ParseError:
            return None
        sections = {child.tag for child in root}
        if root.tag != "mujoco" or not sections <= _SECTIONS:
            return None
        if [child.tag for child in root].count("default") > 1:
            return None
        compiler = root.find("compiler")
        if compiler is not None and dict(compiler.attrib) != {"angle": "radian"}:
            return None
        custom = root.find("custom")
        if custom is not None and any(c.tag not in _CUSTOM for c in custom):
            return None
        world = root.find("worldbody")
        bodies = list(world) if world is not None else []
        if len(bodies) != 1 or bodies[0].tag != "body" or bodies[0].get("name") != "body":
            return None
        body = bodies[0]
        if any(e.tag not in _BODY_TAGS or "file" in e.attrib for e in body.iter()):
            return None
        default = root.find("default")
        if default is not None:
            default = copy.deepcopy(default)
            default.set("class", "main")
        else:
            default = ET.Element("default", {"class": "main"})
        for elem in (custom, default, body):
            if elem is None:
                continue
            for e in elem.iter():
                for key, value in e.attrib.items():
                    if key in _NAMING:
                        e.set(key, _MARK + value)
        if body.get("childclass") is None:
            return None  # attached elements outside a class fall back on the drone's main

        def text_of(elem: ET.Element | None) -> str:
            if elem is None:
                return ""
            elem.tail = None
            return ET.tostring(elem, encoding="unicode")

        numerics = "".join(text_of(c) for c in custom) if custom is not None else ""
        return cls(numerics, text_of(default), text_of(body))

    def text(self, names: tuple[str, ...], start: np.ndarray, quats: list[np.ndarray]) -> str:
        """The MJCF of ``len(names)`` drones (the scene's drones, nothing else)."""
        prefixes = [_attr(f"{name}/") for name in names]
        custom = "".join(self.custom.replace(_MARK, p) for p in prefixes)
        default = "".join(self.default.replace(_MARK, p) for p in prefixes)
        frames = "".join(
            f'<frame pos="{_exact(start[i])}" quat="{_exact(quats[i])}">'
            f"{self.body.replace(_MARK, p)}</frame>"
            for i, p in enumerate(prefixes)
        )
        return (
            '<mujoco><compiler angle="radian"/>'
            f"<custom>{custom}</custom><default>{default}</default>"
            f"<worldbody>{frames}</worldbody></mujoco>"
        )

    def spec(
        self,
        names: tuple[str, ...],
        start: np.ndarray,
        quats: list[np.ndarray],
        *,
        chunk: int | None = None,
    ) -> mujoco.MjSpec:
        """A spec holding the drones only, as attaching them one by one leaves it.

        With ``chunk``, the drones are parsed ``chunk`` at a time and each part attached
        whole (MuJoCo's parser slows as a spec grows: every element it adds rescans the
        tree, so parts of ``chunk`` drones cost less than one of all). The compiled model
        is the same; the spec's MJCF is not (each part sits in a frame of its own), so
        it is only compiled.
        """
        n = len(names)
        if chunk is None or n <= chunk:
            return mujoco.MjSpec.from_string(self.text(names, start, quats))
        spec = mujoco.MjSpec()
        with _quiet_empty_prefix():
            for lo in range(0, n, chunk):
                part = mujoco.MjSpec.from_string(
                    self.text(
                        names[lo : lo + chunk], start[lo : lo + chunk], quats[lo : lo + chunk]
                    )
                )
                spec.attach(part, prefix="", frame=spec.worldbody.add_frame())
        return spec

    def _reproduces(self, airframe_text: str, airframe_xml: Path) -> bool:
        """Two drones (one turned) come out of the text as out of attaching.

        Checked: the MJCF of the text's spec, and that of one stand-in drone repeated
        (:func:`_repeat_drone`), against the attached spec's, byte for byte; the compiled
        models, of two drones in one piece and of three in parts of two, number for number.
        """
        names = ("a", "b")
        start = np.array([[0.0, 0.0, 1.0], [1.0 / 3.0, -2.0, 1.5]])
        quats = [np.array([1.0, 0.0, 0.0, 0.0]), euler_to_quat(np.array([0.0, 0.0, 1.0]))]
        try:
            mine = self.spec(names, start, quats)
        except ValueError:
            return False
        ref = mujoco.MjSpec()
        ref.compiler.degree = False
        _attach_drones(ref, names, start, quats, airframe_text, airframe_xml)
        mine.compiler.degree = False
        three = ("a", "b", "c")
        start3 = np.vstack([start, [[-1.0, 0.25, 2.0]]])
        quats3 = [*quats, euler_to_quat(np.array([0.0, 0.0, -2.5]))]
        ref3 = mujoco.MjSpec()
        ref3.compiler.degree = False
        _attach_drones(ref3, three, start3, quats3, airframe_text, airframe_xml)
        try:
            parts = self.spec(three, start3, quats3, chunk=2)
            parts.compiler.degree = False
            stand_in = self.spec((_MARK,), start[:1], quats[:1])
            stand_in.compiler.degree = False
            ref_xml = ref.to_xml()
            repeated = _repeat_drone(stand_in.to_xml(), names, _frame_tags(start, quats))
            return (
                mine.to_xml() == ref_xml
                and repeated == ref_xml
                and models_equal(mine.compile(), ref.compile())
                and models_equal(_compile_quietly(parts), ref3.compile())
            )
        except ValueError:
            return False


#: drones parsed at a time when a scene is compiled (see :meth:`_DroneText.spec`)
_CHUNK = 125
_EMPTY_PREFIX = "Attaching a spec with an empty prefix"


@contextlib.contextmanager
def _quiet_empty_prefix() -> Iterator[None]:
    """MuJoCo's warning that a spec attached without prefix may not save, silenced.

    Parts of drones attached whole keep the names they were given (no prefix), and such
    a spec is only compiled, never saved. Any other warning goes where it went.
    """
    previous = mujoco.get_mju_user_warning()

    def handler(text: str) -> None:
        if _EMPTY_PREFIX in text:
            return
        if previous is not None:
            previous(text)
        else:
            warnings.warn(f"MuJoCo: {text}", stacklevel=2)

    mujoco.set_mju_user_warning(handler)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=_EMPTY_PREFIX)
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _compile_quietly(spec: mujoco.MjSpec) -> mujoco.MjModel:
    with _quiet_empty_prefix():
        return spec.compile()


def _attr(value: str) -> str:
    """``value`` as it may stand inside a double-quoted XML attribute."""
    return value.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")


def _exact(values: np.ndarray) -> str:
    """Numbers in MJCF text that read back as the same doubles."""
    return " ".join(repr(float(x)) for x in np.asarray(values, dtype=np.float64).ravel())


def models_equal(a: mujoco.MjModel, b: mujoco.MjModel) -> bool:
    """Whether two compiled models hold the same counts, names and numbers, bit for bit."""
    return not model_differences(a, b)


def model_differences(a: mujoco.MjModel, b: mujoco.MjModel) -> list[str]:
    """The model fields (counts, arrays, options, names) in which ``a`` and ``b`` differ."""
    out = []
    for attr in dir(b):
        if attr.startswith("_"):
            continue
        try:
            x, y = getattr(a, attr), getattr(b, attr)
        except Exception:  # noqa: BLE001 - some properties refuse to be read on some models
            continue
        if isinstance(y, np.ndarray):
            if not (x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")):
                out.append(attr)
        elif isinstance(y, (int, float)) and not isinstance(y, bool):
            if x != y:
                out.append(attr)
    for group in ("opt", "stat", "vis"):
        sa, sb = getattr(a, group), getattr(b, group)
        for attr in dir(sb):
            if attr.startswith("_"):
                continue
            y = getattr(sb, attr)
            if isinstance(y, (int, float, np.ndarray)) and not np.array_equal(getattr(sa, attr), y):
                out.append(f"{group}.{attr}")
    return out


def _collision_radius(airframe: mujoco.MjSpec) -> float:
    for num in airframe.numerics:
        if num.name == "airframe/collision_radius":
            return float(num.data[0])
    raise SceneError("airframe has no numeric airframe/collision_radius")


def _model_collision_radius(model: mujoco.MjModel, mission: Mission) -> float | np.ndarray:
    """The drones' collision radius [m]: one number, or ``(N,)`` for mixed airframes."""
    names = mission.drones.names if mission.drones.mixed else mission.drones.names[:1]
    out = []
    for drone in names:
        name = f"{drone}/airframe/collision_radius"
        nid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
        if nid < 0:
            raise SceneError(f"model has no custom numeric {name!r}: not an mjswarm airframe")
        out.append(float(model.numeric_data[model.numeric_adr[nid]]))
    return out[0] if len(out) == 1 else np.array(out)


def _check_starts(mission: Mission, radius: float | np.ndarray) -> None:
    """Refuse starts no drone can fly from, naming the drone, and unreachable targets.

    A drone (a sphere of its airframe's collision ``radius`` [m] about its centre; one
    number, or ``(N,)`` one per drone) must start above the floor (z >= radius), clear of
    every obstacle's exact shape (as turned), and clear of every other drone (centres at
    least the sum of their radii apart). The target's start must be farther than the
    leader's radius from every obstacle's surface, and every drone must start inside the
    arena.
    """
    start = mission.drones.start
    names = mission.drones.names
    each = np.broadcast_to(np.asarray(radius, dtype=np.float64), (start.shape[0],))
    low = np.flatnonzero(start[:, 2] < each)
    if low.size:
        i = int(low[0])
        raise ConfigError(
            f"drones.start: {names[i]} starts at z = {start[i, 2]:g} m, below the floor "
            f"(its centre must be at least its collision radius, {each[i]:g} m, above z = 0)"
        )
    arena = mission.arena
    out = np.flatnonzero(np.any((start < arena.lower) | (start > arena.upper), axis=1))
    if out.size:
        i = int(out[0])
        raise ConfigError(
            f"drones.start: {names[i]} starts at {_vec(start[i])}, outside the arena "
            f"{_vec(arena.lower)} to {_vec(arena.upper)}: move the drone or widen "
            "arena.lower/arena.upper"
        )
    for ob in mission.obstacles:
        gap = ob.distance(start)
        hit = np.flatnonzero(gap <= each)
        if hit.size:
            i = int(hit[np.argmin(gap[hit])])
            where = "inside" if gap[i] < 0 else "touching"
            raise ConfigError(
                f"drones.start: {names[i]} starts {where} obstacle {ob.name!r} (its centre is "
                f"{gap[i]:.3f} m from the {ob.shape}'s surface, within its collision radius "
                f"{each[i]:g} m)"
            )
    target = mission.target
    if target is not None:
        reach = float(each[mission.drones.leader])
        for ob in mission.obstacles:
            clear = float(ob.distance(target.pos)[0])
            if clear <= reach:
                where = "inside" if clear < 0 else "too close to"
                raise ConfigError(
                    f"target.pos: {_vec(target.pos)} is {where} obstacle {ob.name!r} (the point "
                    f"is {clear:.3f} m from the {ob.shape}'s surface, within a drone's collision "
                    f"radius {reach:g} m: the leader cannot reach it); move the target or "
                    "the obstacle"
                )
    if start.shape[0] < 2:
        return
    d = np.linalg.norm(start[:, None] - start[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    if np.ndim(radius) == 0:
        i, j = sorted(int(k) for k in np.unravel_index(np.argmin(d), d.shape))
        if d[i, j] < 2.0 * float(radius):
            raise ConfigError(
                f"drones.start: {names[i]} and {names[j]} overlap: they start {d[i, j]:.3f} m "
                f"apart, closer than twice the collision radius ({2 * float(radius):.2f} m)"
            )
        return
    gap = d - (each[:, None] + each[None, :])
    i, j = sorted(int(k) for k in np.unravel_index(np.argmin(gap), gap.shape))
    if gap[i, j] < 0.0:
        raise ConfigError(
            f"drones.start: {names[i]} and {names[j]} overlap: they start {d[i, j]:.3f} m "
            f"apart, closer than the sum of their collision radii ({each[i] + each[j]:.2f} m)"
        )


def _check_formation(mission: Mission, radius: float) -> None:
    """Slots and consensus gains are checked when the scene is built, not first in flight."""
    from mjswarm.planning.consensus import ConsensusPlanner
    from mjswarm.planning.formation import Formation

    try:
        formation = Formation.from_offsets(
            mission.formation.offsets, leader=mission.drones.leader, drone_radius=radius
        )
    except ConfigError as exc:
        raise ConfigError(f"formation.offsets: {exc}") from None
    try:
        ConsensusPlanner(formation, mission.formation.gains)
    except ConfigError as exc:
        raise ConfigError(f"formation.gains: {exc}") from None


def _obstacle_geoms(spec: mujoco.MjSpec, ob: Obstacle) -> list[tuple[str, dict[str, Any]]]:
    """The geoms of an obstacle: its primitive, or one mesh geom per convex part.

    A mesh part's points go into the spec as a mesh asset, so the scene needs no file.
    """
    geometry = ob.geometry
    if geometry.geom_type != "mesh":
        return [
            (
                f"{ob.name}/geom",
                {"type": _geom_type(geometry.geom_type), "size": _geom_size(geometry.geom_size)},
            )
        ]
    out = []
    for k, part in enumerate(getattr(geometry, "hulls", ())):
        mesh = f"{ob.name}/mesh{k}"
        spec.add_mesh(
            name=mesh,
            uservert=np.asarray(part.vertices, dtype=np.float64).ravel().tolist(),
            userface=np.asarray(part.faces, dtype=np.int64).ravel().tolist(),
        )
        out.append((f"{ob.name}/part{k}", {"type": mujoco.mjtGeom.mjGEOM_MESH, "meshname": mesh}))
    if not out:
        raise SceneError(f"obstacle {ob.name!r}: a mesh shape without convex parts")
    return out


def _geom_size(size: tuple[float, ...]) -> list[float]:
    out = list(size) + [0.0] * (3 - len(size))
    return [float(x) for x in out]


def _add_world(spec: mujoco.MjSpec, mission: Mission) -> None:
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.95, 0.97, 1.0],
        width=256,
        height=256,
    )
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.32, 0.36, 0.3],
        rgb2=[0.4, 0.44, 0.37],
        width=256,
        height=256,
    )
    mat = spec.add_material(name="floor", texrepeat=[1.0, 1.0], reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    mat.texuniform = True
    size = mission.arena.size
    center = mission.arena.center
    floor_half = float(max(size[0], size[1]) * 0.5 + 50.0)
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[floor_half, floor_half, 1.0],
        pos=[float(center[0]), float(center[1]), 0.0],
        material="floor",
        contype=2,
        conaffinity=1,
    )
    spec.worldbody.add_light(
        name="sun",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[float(center[0]), float(center[1]), 100.0],
        dir=[0.3, 0.2, -1.0],
        diffuse=[0.7, 0.7, 0.7],
        castshadow=False,
    )


def _add_cameras(spec: mujoco.MjSpec, mission: Mission) -> None:
    start = mission.drones.start
    centroid = start.mean(axis=0)
    offsets = mission.formation.offsets
    spread = max(
        float(np.max(np.linalg.norm(start - centroid, axis=1))),
        float(np.max(np.linalg.norm(offsets - offsets.mean(axis=0), axis=1))),
        1.0,
    )
    fovy = 45.0
    dist = 1.5 * spread / np.tan(np.deg2rad(fovy / 2.0)) + 3.0
    swarm = spec.worldbody.add_body(name="swarm", pos=centroid.tolist(), mocap=True)
    elev = np.deg2rad(35.0)
    back = np.array([-np.cos(elev), -0.3 * np.cos(elev), np.sin(elev)])
    back /= np.linalg.norm(back)
    pos = back * dist
    fwd = -back
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    swarm.add_camera(
        name="chase", pos=pos.tolist(), xyaxes=[*right.tolist(), *up.tolist()], fovy=fovy
    )
    swarm.add_camera(name="top", pos=[0.0, 0.0, dist], xyaxes=[1, 0, 0, 0, 1, 0], fovy=fovy)
    arena = mission.arena
    half = 0.5 * float(max(arena.size[0], arena.size[1]))
    height = 1.15 * half / np.tan(np.deg2rad(fovy / 2.0))
    spec.worldbody.add_camera(
        name="overview",
        pos=[float(arena.center[0]), float(arena.center[1]), float(height)],
        xyaxes=[1, 0, 0, 0, 1, 0],
        fovy=fovy,
    )


def _check_layout(model: mujoco.MjModel, mission: Mission, origin: str) -> None:
    n = mission.drones.n
    for i, name in enumerate(mission.drones.names):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{name}/body")
        if bid != i + 1:
            found = "none" if bid < 0 else f"body {bid}"
            raise SceneError(
                f"{origin}: body {name}/body must be body {i + 1} (drone {i} of the embedded "
                f"mission), found {found}; {FIX}"
            )
    if model.nq != 7 * n or model.nv != 6 * n:
        raise SceneError(
            f"{origin}: the model has {model.nv // 6} free bodies, its embedded mission {n} "
            f"drones; {FIX}"
        )
    for ob in mission.obstacles:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ob.name)
        if bid < 0 or model.body_mocapid[bid] < 0:
            raise SceneError(f"{origin}: obstacle {ob.name!r} is not a mocap body of the scene")


# ------------------------------------------------------- one source of truth
def _vec(value: Any) -> str:
    return "[" + ", ".join(f"{x:g}" for x in np.asarray(value, dtype=np.float64).ravel()) + "]"


def _fmt(value: Any) -> str:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    text = ", ".join(f"{x:g}" for x in arr)
    return f"[{text}]" if arr.size > 1 else text


#: MJCF text holds 6 significant digits (a relative rounding of up to 5e-6), and what is
#: derived from sizes compounds it: a sphere's mass goes as r^3, its inertia as r^5, so a
#: generated scene agrees with its rebuild to about 2.5e-5. This tolerance leaves room and
#: still refuses a real edit (a size changed by 0.1 % moves its mass by 3e-3).
_REL = 1e-4


def _same(xml_value: Any, mission_value: Any) -> bool:
    a = np.asarray(xml_value, dtype=np.float64)
    b = np.asarray(mission_value, dtype=np.float64)
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=_REL, atol=1e-6))


def _disagree(origin: str, body: str, what: str, xml_value: Any, mission_value: Any) -> SceneError:
    return SceneError(
        f"{origin}: body {body!r}: {what} is {_fmt(xml_value)} in the XML but "
        f"{_fmt(mission_value)} in its embedded mission; {FIX}"
    )


def _same_quat(a: Any, b: Any) -> bool:
    qa, qb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return bool(min(np.abs(qa - qb).max(), np.abs(qa + qb).max()) <= 1e-5)


def _type_name(value: Any) -> str:
    return mujoco.mjtGeom(int(value)).name.removeprefix("mjGEOM_").lower()


def _check_agrees(model: mujoco.MjModel, mission: Mission, origin: str) -> None:
    """The model's drones, obstacles, target and physics step are the mission's."""
    from mjswarm.rotations import euler_to_quat

    body = mujoco.mjtObj.mjOBJ_BODY
    if not _same(model.opt.timestep, mission.timing.dt_physics):
        raise SceneError(
            f"{origin}: option timestep is {model.opt.timestep:g} s in the XML but "
            f"timing.dt_physics {mission.timing.dt_physics:g} s in its embedded mission; {FIX}"
        )
    contacts = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    if bool(contacts) != mission.contacts:
        raise SceneError(
            f"{origin}: contacts are {'on' if contacts else 'off'} in the XML but "
            f"physics.contacts is {str(mission.contacts).lower()} in its embedded mission; {FIX}"
        )
    n = mission.drones.n  # drone i is body i + 1: checked by _check_layout
    start = mission.drones.start
    yaw = np.zeros((n, 3))
    yaw[:, 2] = mission.drones.start_yaw
    quats = euler_to_quat(yaw)
    pos_bad = ~np.isclose(model.body_pos[1 : n + 1], start, rtol=_REL, atol=1e-6).all(axis=1)
    dots = np.abs(np.einsum("ij,ij->i", model.body_quat[1 : n + 1], quats))
    quat_bad = np.abs(dots - 1.0) > 1e-5
    bad = np.flatnonzero(pos_bad | quat_bad)
    if bad.size:  # the first drone that disagrees, its position checked first
        i = int(bad[0])
        label = f"{mission.drones.names[i]}/body"
        if pos_bad[i]:
            raise _disagree(origin, label, "start", model.body_pos[i + 1], start[i])
        raise _disagree(origin, label, "start orientation (wxyz)", model.body_quat[i + 1], quats[i])
    known = {ob.name for ob in mission.obstacles} | {"swarm"}
    if mission.target is not None:
        known.add("target")
    for bid in range(model.nbody):
        if model.body_mocapid[bid] >= 0:
            name = mujoco.mj_id2name(model, body, bid) or f"#{bid}"
            if name not in known:
                raise SceneError(
                    f"{origin}: body {name!r} is in the XML but not in its embedded mission; {FIX}"
                )
    for ob in mission.obstacles:
        bid = mujoco.mj_name2id(model, body, ob.name)
        if not _same(model.body_pos[bid], ob.pos):
            raise _disagree(origin, ob.name, "pos", model.body_pos[bid], ob.pos)
        if not _same_quat(model.body_quat[bid], ob.quat):
            raise _disagree(origin, ob.name, "orientation (wxyz)", model.body_quat[bid], ob.quat)
        mesh = ob.geometry.geom_type == "mesh"
        want = len(getattr(ob.geometry, "hulls", ())) if mesh else 1
        if model.body_geomnum[bid] != want:
            what = f"{want} convex parts of a mesh" if mesh else f"one {ob.shape}"
            raise SceneError(
                f"{origin}: body {ob.name!r} has {model.body_geomnum[bid]} geoms in the XML but "
                f"{what} in its embedded mission; {FIX}"
            )
        gid = int(model.body_geomadr[bid])
        want_type = _geom_type(ob.geometry.geom_type)
        for g in range(gid, gid + want):
            if int(model.geom_type[g]) != int(want_type):
                got = _type_name(model.geom_type[g])
                raise SceneError(
                    f"{origin}: body {ob.name!r}: geom type is {got} in the XML but "
                    f"{ob.geometry.geom_type} in its embedded mission; {FIX}"
                )
        if mesh:
            continue  # MuJoCo places a mesh geom at its mesh's centroid: see _check_rebuild
        want_size = _geom_size(ob.geometry.geom_size)
        if not _same(model.geom_size[gid], want_size):
            raise _disagree(origin, ob.name, "geom size", model.geom_size[gid], want_size)
        if not _same(model.geom_pos[gid], np.zeros(3)) or not _same(
            np.abs(model.geom_quat[gid]), [1.0, 0.0, 0.0, 0.0]
        ):
            raise SceneError(
                f"{origin}: body {ob.name!r}: its geom is moved or turned in the XML (pos "
                f"{_fmt(model.geom_pos[gid])}, quat {_fmt(model.geom_quat[gid])}), not in its "
                f"embedded mission; {FIX}"
            )
    tgt = mission.target
    if tgt is not None:
        bid = mujoco.mj_name2id(model, body, "target")
        if bid < 0 or model.body_mocapid[bid] < 0:
            raise SceneError(
                f"{origin}: body 'target' is in its embedded mission but not a mocap body of "
                f"the XML; {FIX}"
            )
        if not _same(model.body_pos[bid], tgt.pos):
            raise _disagree(origin, "target", "pos", model.body_pos[bid], tgt.pos)


REBUILT = "in the scene its embedded mission builds"


def _check_rebuild(model: mujoco.MjModel, mission: Mission, origin: str) -> None:
    """Every physics-relevant number of ``model`` is that of a rebuild from ``mission``.

    Compared (elements matched by name; unnamed ones by their body and rank in it):
    bodies' parent, pos, quat, centre of mass, mass, inertia tensor, mocap flag and
    gravity compensation; joints' type, body, pos, axis, range, stiffness and their
    dofs' damping, armature and friction loss; geoms' type, body, size, pos, quat (for
    a mesh geom: its points in the body's frame instead), contact filter, condim,
    margin, gap, friction, solref, solimp, solmix (where MuJoCo has it) and priority;
    sites' body, pos and quat; the custom numerics; every physics option; and the number of
    actuators, tendons, equality constraints, contact pairs and exclusions. Colours, materials,
    textures, lights, cameras, the visual options and geoms that collide with nothing
    (the drawings) are not compared.
    """
    try:
        ref = _compile_quietly(_build(mission, None, reference=False, chunk=_CHUNK))
    except ConfigError as exc:
        raise ConfigError(f"{origin}: {exc}") from None
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise SceneError(f"{origin}: its embedded mission does not compile: {msg}") from None
    for group in _COUNTED:
        count, ref_count = int(getattr(model, group)), int(getattr(ref, group))
        if count != ref_count:
            raise SceneError(
                f"{origin}: the XML has {count} {_COUNTED[group]} but the scene its embedded "
                f"mission builds {ref_count}; {FIX}"
            )
    _compare_opt(model, ref, origin)
    for kind in ("geom", "body", "joint", "site", "numeric"):  # geoms first: an edited geom
        mine, theirs = _elements(model, kind), _elements(ref, kind)  # changes its body too
        for key in mine:
            if key not in theirs:
                raise SceneError(f"{origin}: {kind} {key!r} is in the XML but not {REBUILT}; {FIX}")
        for key in theirs:
            if key not in mine:
                raise SceneError(f"{origin}: {kind} {key!r} is {REBUILT} but not in the XML; {FIX}")
        keys = list(mine)
        a = np.array([mine[k] for k in keys], dtype=np.intp)
        b = np.array([theirs[k] for k in keys], dtype=np.intp)
        for what, get, how in _FIELDS[kind]:
            got, want = get(model, a), get(ref, b)
            bad = _disagreeing(got, want, how)
            if bad >= 0:
                raise SceneError(
                    f"{origin}: {kind} {keys[bad]!r}: {what} is {_show(got[bad])} in the XML but "
                    f"{_show(want[bad])} {REBUILT}; {FIX}"
                )
        if kind == "geom":  # mesh points, in the body's frame (MuJoCo picks the mesh's frame)
            for k in np.flatnonzero(model.geom_type[a] == mujoco.mjtGeom.mjGEOM_MESH):
                got, want = _mesh_points(model, int(a[k])), _mesh_points(ref, int(b[k]))
                if got.shape != want.shape:
                    raise SceneError(
                        f"{origin}: geom {keys[k]!r}: its mesh has {len(got)} points in the XML "
                        f"but {len(want)} {REBUILT}; {FIX}"
                    )
                if _disagreeing(got[None], want[None], "points") >= 0:
                    v = int(np.argmax(np.abs(got - want).max(axis=1)))
                    raise SceneError(
                        f"{origin}: geom {keys[k]!r}: mesh point {v} (body frame) is "
                        f"{_fmt(got[v])} in the XML but {_fmt(want[v])} {REBUILT}; {FIX}"
                    )


#: counts of elements compared as counts
_COUNTED = {
    "nu": "actuators",
    "ntendon": "tendons",
    "neq": "equality constraints",
    "npair": "contact pairs",
    "nexclude": "contact exclusions",
    "nflex": "flexes",
}

_KINDS = {
    "body": (mujoco.mjtObj.mjOBJ_BODY, "nbody", None),
    "joint": (mujoco.mjtObj.mjOBJ_JOINT, "njnt", "jnt_bodyid"),
    "geom": (mujoco.mjtObj.mjOBJ_GEOM, "ngeom", "geom_bodyid"),
    "site": (mujoco.mjtObj.mjOBJ_SITE, "nsite", "site_bodyid"),
    "numeric": (mujoco.mjtObj.mjOBJ_NUMERIC, "nnumeric", None),
}


def _elements(model: mujoco.MjModel, kind: str) -> dict[str, int]:
    """Element key -> id: its name, or ``#k of body 'B'`` (its rank among its body's).

    Geoms that collide with nothing (contype and conaffinity 0: drawings) are left out:
    what they look like is not physics (their bodies' mass and inertia are compared).
    """
    obj, count, owner = _KINDS[kind]
    out: dict[str, int] = {}
    rank: dict[int, int] = {}
    for i in range(int(getattr(model, count))):
        if kind == "geom" and not (model.geom_contype[i] or model.geom_conaffinity[i]):
            continue
        name = mujoco.mj_id2name(model, obj, i)
        if not name:
            parent = int(getattr(model, owner)[i]) if owner else 0
            k = rank.get(parent, 0)
            rank[parent] = k + 1
            body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, parent) or f"#{parent}"
            name = f"#{k} of body {body!r}" if owner else f"#{i}"
        out[name] = i
    return out


def _body_names(m: mujoco.MjModel, ids: np.ndarray) -> np.ndarray:
    return np.array(
        [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(i)) or f"#{i}" for i in ids],
        dtype=object,
    )


def _inertia_tensor(m: mujoco.MjModel, ids: np.ndarray) -> np.ndarray:
    """``(K, 3, 3)`` each body's inertia tensor in its frame (whatever principal axes)."""
    rot = quat_to_mat(m.body_iquat[ids])
    return (rot * m.body_inertia[ids][:, None, :]) @ np.swapaxes(rot, 1, 2)


def _dofs(m: mujoco.MjModel, ids: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``(K, 6)`` a per-dof value of each joint, zero-padded (a free joint has 6 dofs)."""
    out = np.zeros((ids.size, 6))
    for k, j in enumerate(ids):
        n = {0: 6, 1: 3}.get(int(m.jnt_type[j]), 1)
        adr = int(m.jnt_dofadr[j])
        out[k, :n] = values[adr : adr + n]
    return out


def _shape_part(m: mujoco.MjModel, ids: np.ndarray, values: np.ndarray) -> np.ndarray:
    """A geom's size or pose, zero for mesh geoms (their points are compared instead)."""
    out = np.array(values[ids], dtype=np.float64)
    out[m.geom_type[ids] == mujoco.mjtGeom.mjGEOM_MESH] = 0.0
    return out


def _numeric_data(m: mujoco.MjModel, ids: np.ndarray) -> np.ndarray:
    return np.array(
        [m.numeric_data[m.numeric_adr[i] : m.numeric_adr[i] + m.numeric_size[i]] for i in ids],
        dtype=object,
    )


_Getter = Callable[[mujoco.MjModel, np.ndarray], np.ndarray]

#: per kind: (what, values of the elements ``ids``, how to compare)
_FIELDS: dict[str, list[tuple[str, _Getter, str]]] = {
    "geom": [
        ("type", lambda m, i: np.array([_type_name(t) for t in m.geom_type[i]]), "exact"),
        ("body", lambda m, i: _body_names(m, m.geom_bodyid[i]), "exact"),
        ("size", lambda m, i: _shape_part(m, i, m.geom_size), "num"),
        ("pos", lambda m, i: _shape_part(m, i, m.geom_pos), "num"),
        (
            "quat",
            lambda m, i: np.where(
                (m.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH)[:, None],
                [1.0, 0, 0, 0],
                m.geom_quat[i],
            ),
            "quat",
        ),
        ("contype", lambda m, i: m.geom_contype[i], "exact"),
        ("conaffinity", lambda m, i: m.geom_conaffinity[i], "exact"),
        ("condim", lambda m, i: m.geom_condim[i], "exact"),
        ("margin", lambda m, i: m.geom_margin[i], "num"),
        ("gap", lambda m, i: m.geom_gap[i], "num"),
        ("friction", lambda m, i: m.geom_friction[i], "num"),
        ("solref", lambda m, i: m.geom_solref[i], "num"),
        ("solimp", lambda m, i: m.geom_solimp[i], "num"),
        # MuJoCo 4.2 has no solmix (contacts mix by priority alone): compared where it exists
        *(
            [("solmix", lambda m, i: m.geom_solmix[i], "num")]
            if hasattr(mujoco.MjModel, "geom_solmix")
            else []
        ),
        ("priority", lambda m, i: m.geom_priority[i], "exact"),
    ],
    "body": [
        ("parent", lambda m, i: _body_names(m, m.body_parentid[i]), "exact"),
        ("pos", lambda m, i: m.body_pos[i], "num"),
        ("quat", lambda m, i: m.body_quat[i], "quat"),
        ("mocap", lambda m, i: m.body_mocapid[i] >= 0, "exact"),
        ("centre of mass (ipos)", lambda m, i: m.body_ipos[i], "num"),
        ("mass", lambda m, i: m.body_mass[i], "num"),
        ("inertia tensor", _inertia_tensor, "tensor"),
        ("gravcomp", lambda m, i: m.body_gravcomp[i], "num"),
    ],
    "joint": [
        ("type", lambda m, i: m.jnt_type[i], "exact"),
        ("body", lambda m, i: _body_names(m, m.jnt_bodyid[i]), "exact"),
        ("pos", lambda m, i: m.jnt_pos[i], "num"),
        ("axis", lambda m, i: m.jnt_axis[i], "num"),
        ("range", lambda m, i: m.jnt_range[i] * m.jnt_limited[i][:, None], "num"),
        ("stiffness", lambda m, i: m.jnt_stiffness[i], "num"),
        ("damping", lambda m, i: _dofs(m, i, m.dof_damping), "num"),
        ("armature", lambda m, i: _dofs(m, i, m.dof_armature), "num"),
        ("frictionloss", lambda m, i: _dofs(m, i, m.dof_frictionloss), "num"),
    ],
    "site": [
        ("body", lambda m, i: _body_names(m, m.site_bodyid[i]), "exact"),
        ("pos", lambda m, i: m.site_pos[i], "num"),
        ("quat", lambda m, i: m.site_quat[i], "quat"),
    ],
    "numeric": [("data", _numeric_data, "ragged")],
}


def _mesh_points(m: mujoco.MjModel, gid: int) -> np.ndarray:
    """``(V, 3)`` the points of a mesh geom in its body's frame (whatever frame MuJoCo chose)."""
    mid = int(m.geom_dataid[gid])
    adr, num = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
    return m.mesh_vert[adr : adr + num] @ quat_to_mat(m.geom_quat[gid]).T + m.geom_pos[gid]


def _disagreeing(a: np.ndarray, b: np.ndarray, how: str) -> int:
    """The first row where ``a`` and ``b`` disagree (to MJCF's 6 digits), or -1."""
    if len(a) != len(b):
        return 0
    if how == "exact":
        bad = np.asarray(a != b).reshape(len(a), -1).any(axis=1)
    elif how == "ragged":
        bad = np.array([x.shape != y.shape or not _same(x, y) for x, y in zip(a, b)], dtype=bool)
    else:
        x = np.asarray(a, dtype=np.float64).reshape(len(a), -1)
        y = np.asarray(b, dtype=np.float64).reshape(len(b), -1)
        if x.shape != y.shape:
            return 0
        if how == "quat":
            err = np.minimum(np.abs(x - y).max(axis=1), np.abs(x + y).max(axis=1))
            bad = err > 1e-5
        elif how in ("tensor", "points"):
            scale = np.maximum(np.abs(x).max(axis=1), np.abs(y).max(axis=1))
            bad = (np.abs(x - y) > 1e-6 + _REL * scale[:, None]).any(axis=1)
        else:
            bad = (np.abs(x - y) > 1e-6 + _REL * np.abs(y)).any(axis=1)
    rows = np.flatnonzero(bad)
    return int(rows[0]) if rows.size else -1


def _show(value: Any) -> str:
    if isinstance(value, (str, bool, int, np.bool_, np.integer)):
        return str(bool(value)).lower() if isinstance(value, (bool, np.bool_)) else str(value)
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 2 and arr.shape[0] > 3:
        return f"({arr.shape[0]} points, first {_fmt(arr[0])})"
    return _fmt(arr.ravel())


def _compare_opt(model: mujoco.MjModel, ref: mujoco.MjModel, origin: str) -> None:
    """Every number of ``model.opt`` (time step, gravity, integrator, flags, ...)."""
    for attr in dir(ref.opt):
        if attr.startswith("_"):
            continue
        b = getattr(ref.opt, attr)
        if callable(b) or not isinstance(b, (int, float, np.ndarray, np.number)):
            continue
        a = getattr(model.opt, attr)
        if not _same(a, b):
            raise SceneError(
                f"{origin}: option {attr} is {_fmt(a)} in the XML but {_fmt(b)} {REBUILT}; {FIX}"
            )


# ---------------------------------------------------------- finite numbers
#: attributes that hold names or words, not numbers
_WORD_ATTRIBUTES = frozenset(
    "name class childclass material texture mesh hfield body body1 body2 joint joint1 joint2 "
    "site target tendon geom geom1 geom2 objname refname file prefix content_type model "
    "modelname plugin instance actuator sensor".split()
)


def _check_finite_text(xml: str, origin: str) -> None:
    """Every number in the MJCF text is finite (before MuJoCo reads it)."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return  # MuJoCo's own parser names the syntax error

    def visit(elem: ET.Element, owner: str) -> None:
        name = elem.get("name")
        child = next((c for c in elem if c.get("name")), None)
        if name:
            here = f"<{elem.tag} name={name!r}>"
        elif child is not None:
            here = f"<{elem.tag}> of <{child.tag} name={child.get('name')!r}>"
        else:
            here = f"<{elem.tag}> in {owner}"
        if elem.tag != "text":
            for key, value in elem.attrib.items():
                if key in _WORD_ATTRIBUTES:
                    continue
                for token in value.split():
                    try:
                        number = float(token)
                    except ValueError:
                        continue
                    if not math.isfinite(number):
                        raise SceneError(
                            f"{origin}: {here}: {key}={value!r} holds a non-finite number "
                            f"({token}); every number in a scene must be finite"
                        )
        for child in elem:
            visit(child, f"<{elem.tag} name={name!r}>" if name else owner)

    visit(root, "<mujoco>")


#: model array prefix -> the kind of element its rows belong to
_OBJECTS = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "jnt": mujoco.mjtObj.mjOBJ_JOINT,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "cam": mujoco.mjtObj.mjOBJ_CAMERA,
    "light": mujoco.mjtObj.mjOBJ_LIGHT,
    "mat": mujoco.mjtObj.mjOBJ_MATERIAL,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
    "tendon": mujoco.mjtObj.mjOBJ_TENDON,
    "eq": mujoco.mjtObj.mjOBJ_EQUALITY,
    "pair": mujoco.mjtObj.mjOBJ_PAIR,
}
_COUNTS = {
    "body": "nbody",
    "jnt": "njnt",
    "geom": "ngeom",
    "site": "nsite",
    "cam": "ncam",
    "light": "nlight",
    "mat": "nmat",
    "actuator": "nu",
    "sensor": "nsensor",
    "tendon": "ntendon",
    "eq": "neq",
    "pair": "npair",
}


def _check_finite_model(model: mujoco.MjModel, origin: str) -> None:
    """Every real number of the compiled model is finite, or the element is named."""
    for attr in dir(model):
        if attr.startswith("_"):
            continue
        try:
            value = getattr(model, attr)
        except Exception:  # noqa: BLE001 - some properties refuse to be read on some models
            continue
        if not isinstance(value, np.ndarray) or value.dtype.kind != "f" or value.size == 0:
            continue
        bad = ~np.isfinite(value)
        if not bad.any():
            continue
        row = int(np.argwhere(bad)[0][0]) if value.ndim else 0
        prefix = attr.split("_", 1)[0]
        kind = _OBJECTS.get(prefix)
        if kind is not None and value.shape[0] == getattr(model, _COUNTS[prefix]):
            name = mujoco.mj_id2name(model, kind, row) or f"#{row}"
            element = f"{prefix} {name!r}"
        else:
            element = f"entry {row}"
        raise SceneError(
            f"{origin}: {element}: {attr} is not finite; every number in a scene must be finite"
        )
    for group in ("opt", "stat"):
        struct = getattr(model, group)
        for attr in dir(struct):
            if attr.startswith("_"):
                continue
            value = getattr(struct, attr)
            if isinstance(value, (float, np.ndarray)) and not np.all(
                np.isfinite(np.asarray(value, dtype=np.float64))
            ):
                raise SceneError(
                    f"{origin}: {group}.{attr} is not finite; every number in a scene must be "
                    "finite"
                )
