"""Scene builder: a :class:`~mjswarm.scene.mission.Mission` becomes MJCF (via MjSpec).

Layout of every generated model (the simulator relies on it):

- drones first: body ``drone{i}/body`` (body id ``i + 1``) with free joint
  ``drone{i}/root``, so ``qpos[:7N]`` and ``qvel[:6N]`` hold the drones in order;
- then mocap bodies ``obstacle{j}`` (one collision geom each), ``target``
  (visual only) and ``swarm`` (follows the swarm's centroid and carries the
  ``chase`` and ``top`` cameras); a fixed ``overview`` camera looks at the arena;
- the mission itself, as JSON, in the custom text ``mjswarm/mission``, so that
  ``mjswarm sim scene.xml`` needs nothing else; the scene is self-contained
  (no includes, no mesh files) and loads in stock MuJoCo.

Collision filtering: drones (contype 1, conaffinity 3) touch each other,
obstacles and the floor; obstacles and the floor (contype 2, conaffinity 1)
do not touch each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from mjswarm import __version__
from mjswarm.errors import ConfigError, SceneError
from mjswarm.rotations import euler_to_quat
from mjswarm.scene.mission import Mission, load_mission, mission_from_json
from mjswarm.vehicle.airframe import AIRFRAME_XML

MISSION_TEXT = "mjswarm/mission"
VERSION_TEXT = "mjswarm/version"
CAMERAS = ("chase", "top", "overview")

_SHAPE = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}


def build_spec(mission: Mission, *, airframe_xml: Path = AIRFRAME_XML) -> mujoco.MjSpec:
    """The MjSpec of a mission's scene (see the module docstring for its layout)."""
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
    airframe_text = _read_airframe(airframe_xml)
    radius = _collision_radius(_parse_airframe(airframe_text, airframe_xml))
    _check_starts(mission, radius)
    _check_formation(mission, radius)
    for i, name in enumerate(mission.drones.names):
        yaw = float(mission.drones.start_yaw[i])
        frame = spec.worldbody.add_frame(
            pos=mission.drones.start[i].tolist(),
            quat=euler_to_quat(np.array([0.0, 0.0, yaw])).tolist(),
        )
        # attaching consumes the child spec's body, so each drone gets a fresh parse
        child = _parse_airframe(airframe_text, airframe_xml)
        frame.attach_body(child.body("body"), f"{name}/", "")
    for ob in mission.obstacles:
        body = spec.worldbody.add_body(name=ob.name, pos=ob.pos.tolist(), mocap=True)
        body.add_geom(
            name=f"{ob.name}/geom",
            type=_SHAPE[ob.shape],
            size=_geom_size(ob.shape, ob.size),
            rgba=[0.55, 0.57, 0.6, 1.0] if ob.motion.kind == "static" else [0.85, 0.45, 0.2, 1.0],
            contype=2,
            conaffinity=1,
        )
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
    """

    model: mujoco.MjModel
    mission: Mission
    xml: str
    source: str = ""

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
    """Compile a mission into a :class:`Scene` (model and MJCF from one spec)."""
    spec = build_spec(mission)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise SceneError(f"{mission.name}: scene does not compile: {exc}") from None
    return Scene(
        model=model,
        mission=mission,
        xml=spec.to_xml(),
        source=source or f"<mission {mission.name}>",
    )


def load_scene(path: str | Path) -> Scene:
    """A scene ``.xml`` (with its embedded mission) or a mission ``.yaml``, compiled.

    Raises:
        SceneError, ConfigError: the file is missing, unreadable or invalid (the
            message names the file and the problem).
    """
    p = Path(path)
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
    return Scene(model=model, mission=mission, xml=xml, source=str(p))


def model_from_xml(xml: str, *, origin: str) -> tuple[mujoco.MjModel, Mission]:
    """Compile scene MJCF text and read the mission it carries."""
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise SceneError(f"{origin}: not a valid MJCF scene: {msg}") from None
    tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, MISSION_TEXT)
    if tid < 0:
        raise SceneError(f"{origin}: not an mjswarm scene (no custom text {MISSION_TEXT!r})")
    adr, size = model.text_adr[tid], model.text_size[tid]
    raw = bytes(model.text_data[adr : adr + size - 1]).decode("utf-8")
    mission = mission_from_json(raw, origin=origin)
    _check_layout(model, mission, origin)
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


def _collision_radius(airframe: mujoco.MjSpec) -> float:
    for num in airframe.numerics:
        if num.name == "airframe/collision_radius":
            return float(num.data[0])
    raise SceneError("airframe has no numeric airframe/collision_radius")


def _check_starts(mission: Mission, radius: float) -> None:
    start = mission.drones.start
    if start.shape[0] < 2:
        return
    d = np.linalg.norm(start[:, None] - start[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    if d[i, j] < 2.0 * radius:
        raise ConfigError(
            f"drones.start: drones {min(i, j)} and {max(i, j)} start {d[i, j]:.3f} m apart, "
            f"closer than twice the collision radius ({2 * radius:.2f} m)"
        )


def _check_formation(mission: Mission, radius: float) -> None:
    """Slots and consensus gains are checked when the scene is built, not first in flight."""
    from mjswarm.planning.consensus import ConsensusPlanner
    from mjswarm.planning.formation import Formation
    from mjswarm.planning.planner import consensus_gains

    formation = Formation.from_offsets(
        mission.formation.offsets, leader=mission.drones.leader, drone_radius=radius
    )
    ConsensusPlanner(formation, consensus_gains(mission.formation.gains))


def _geom_size(shape: str, size: np.ndarray) -> list[float]:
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
            raise SceneError(f"{origin}: body {name}/body must be body {i + 1}, found {bid}")
    if model.nq < 7 * n or model.nv < 6 * n:
        raise SceneError(f"{origin}: drones must carry the first {n} free joints")
    for ob in mission.obstacles:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ob.name)
        if bid < 0 or model.body_mocapid[bid] < 0:
            raise SceneError(f"{origin}: obstacle {ob.name!r} is not a mocap body of the scene")
