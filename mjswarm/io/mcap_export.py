"""A recording as MCAP, for Foxglove and other MCAP tools (``mjswarm export run.npz out.mcap``).

Every message is JSON with a JSON Schema (:data:`SCHEMAS`); the ``foxglove.*`` schemas carry
Foxglove's names and field layout. Times are the recording's ``time`` [s] in nanoseconds,
quaternions ``x, y, z, w``, positions [m] in the ``world`` frame. One message per sample on
``/tf`` (the drones' frames and the moving obstacles'), ``/<drone>/pose``, ``/contacts`` and
``/target``; one per commanded sample on ``/references`` and ``/rotor_speeds``; the
obstacles' exact shapes once on ``/obstacles``. Topics and fields: ``docs/export.md``.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm import __version__
from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io.atomic import atomic_path
from mjswarm.io.record import Recording, load_recording
from mjswarm.rotations import quat_to_mat

log = logging.getLogger(__name__)

#: the frame every position is given in
WORLD = "world"

#: how an MCAP file's name ends
MCAP_SUFFIX = ".mcap"


# ------------------------------------------------------------------ schemas
def _number() -> dict[str, Any]:
    return {"type": "number"}


def _object(title: str, fields: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": fields}


def _array(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": item}


_TIME = _object(
    "time", {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}
)
_VECTOR = _object("foxglove.Vector3", {k: _number() for k in "xyz"})
_QUATERNION = _object("foxglove.Quaternion", {k: _number() for k in "xyzw"})
_POSE = _object("foxglove.Pose", {"position": _VECTOR, "orientation": _QUATERNION})
_COLOR = _object("foxglove.Color", {k: _number() for k in "rgba"})
_TRANSFORM = _object(
    "foxglove.FrameTransform",
    {
        "timestamp": _TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _VECTOR,
        "rotation": _QUATERNION,
    },
)
_SHAPE = {"pose": _POSE, "size": _VECTOR, "color": _COLOR}
_ENTITY = _object(
    "foxglove.SceneEntity",
    {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": _TIME,
        "frame_locked": {"type": "boolean"},
        "metadata": _array(_object("foxglove.KeyValuePair", {"key": {}, "value": {}})),
        "cubes": _array(_object("foxglove.CubePrimitive", _SHAPE)),
        "spheres": _array(_object("foxglove.SpherePrimitive", _SHAPE)),
        "cylinders": _array(
            _object(
                "foxglove.CylinderPrimitive",
                {**_SHAPE, "bottom_scale": _number(), "top_scale": _number()},
            )
        ),
        "triangles": _array(
            _object(
                "foxglove.TriangleListPrimitive",
                {
                    "pose": _POSE,
                    "points": _array(_object("foxglove.Point3", {k: _number() for k in "xyz"})),
                    "color": _COLOR,
                    "colors": _array(_COLOR),
                    "indices": _array({"type": "integer", "minimum": 0}),
                },
            )
        ),
    },
)
_DRONE = {"name": {"type": "string"}}

#: field of ``/contacts`` -> the recording's key (those a recording holds are written)
CONTACTS = {
    "obstacle": "contact_obstacle",
    "drone": "contact_drone",
    "floor": "contact_floor",
    "crashed": "crashed",
}
_CONTACT_KINDS = tuple(CONTACTS)

#: schema name -> JSON Schema of its messages
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransforms": _object(
        "foxglove.FrameTransforms", {"transforms": _array(_TRANSFORM)}
    ),
    "foxglove.PoseInFrame": _object(
        "foxglove.PoseInFrame", {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE}
    ),
    "foxglove.PosesInFrame": _object(
        "foxglove.PosesInFrame",
        {"timestamp": _TIME, "frame_id": {"type": "string"}, "poses": _array(_POSE)},
    ),
    "foxglove.SceneUpdate": _object(
        "foxglove.SceneUpdate",
        {"deletions": _array({"type": "object"}), "entities": _array(_ENTITY)},
    ),
    "mjswarm.RotorSpeeds": _object(
        "mjswarm.RotorSpeeds",
        {
            "timestamp": _TIME,
            "drones": _array(
                _object(
                    "mjswarm.DroneCommand",
                    {
                        **_DRONE,
                        "commanded": _array(_number()),
                        "actual": _array(_number()),
                        "thrust": _number(),
                        "torque": _array(_number()),
                    },
                )
            ),
        },
    ),
    "mjswarm.Contacts": _object(
        "mjswarm.Contacts",
        {
            "timestamp": _TIME,
            "drones": _array(
                _object(
                    "mjswarm.DroneContacts",
                    {**_DRONE, **{k: {"type": "boolean"} for k in _CONTACT_KINDS}},
                )
            ),
        },
    ),
}


# ------------------------------------------------------------------ values
def stamp(ns: int) -> dict[str, int]:
    """``{sec, nsec}`` of a time in nanoseconds (>= 0)."""
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _vec(v: np.ndarray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(wxyz: np.ndarray) -> dict[str, float]:
    """A wxyz quaternion as Foxglove's ``{x, y, z, w}``."""
    return {"x": float(wxyz[1]), "y": float(wxyz[2]), "z": float(wxyz[3]), "w": float(wxyz[0])}


def _pose(pos: np.ndarray, wxyz: np.ndarray) -> dict[str, Any]:
    return {"position": _vec(pos), "orientation": _quat(wxyz)}


def _yaw_quat(yaw: float) -> np.ndarray:
    """The wxyz rotation by ``yaw`` [rad] about z."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _color(rgba: np.ndarray) -> dict[str, float]:
    return {k: float(v) for k, v in zip("rgba", rgba)}


_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


# ------------------------------------------------------------------ obstacles
@dataclass(frozen=True)
class ObstacleFrames:
    """The obstacles as Foxglove scene entities, each in its own frame.

    Attributes:
        names: ``(M,)`` the obstacles' frame names (``meta["obstacle_names"]``).
        quat: ``(M, 4)`` wxyz orientation of each obstacle's frame in the world (fixed).
        entities: one ``foxglove.SceneEntity`` mapping per obstacle, without timestamp.
    """

    names: tuple[str, ...]
    quat: np.ndarray
    entities: tuple[dict[str, Any], ...]


def obstacle_frames(rec: Recording, origin: str) -> ObstacleFrames | None:
    """The obstacles' shapes read from the recording's scene, exactly (None: no scene).

    Raises:
        SceneError: ``scene_xml`` is not a valid mjswarm scene.
        RecordingError: it lacks a body the recording names.
    """
    import mujoco

    from mjswarm.scene.builder import model_from_xml

    xml = str(rec["scene_xml"])
    names = tuple(str(n) for n in rec.meta.get("obstacle_names") or ())
    if len(names) != rec["obstacle_pos"].shape[1]:
        raise RecordingError(
            f"{origin}: meta names {len(names)} obstacles, 'obstacle_pos' holds "
            f"{rec['obstacle_pos'].shape[1]}"
        )
    if not xml.strip():
        log.warning("%s: the recording holds no scene: no /obstacles topic", origin)
        return None
    model, _ = model_from_xml(xml, origin=f"{origin} (scene_xml)")
    quats, entities = [], []
    for name in names:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0:
            raise RecordingError(f"{origin}: scene_xml has no body {name!r} for obstacle {name!r}")
        quats.append(np.array(model.body_quat[body], dtype=np.float64))
        entity: dict[str, Any] = {
            "frame_id": name,
            "id": name,
            "lifetime": stamp(0),
            "frame_locked": True,
            "metadata": [],
            "cubes": [],
            "spheres": [],
            "cylinders": [],
            "triangles": [],
        }
        first, count = model.body_geomadr[body], model.body_geomnum[body]
        for g in range(first, first + count):
            _add_geom(entity, model, g, name)
        entities.append(entity)
    quat = np.array(quats, dtype=np.float64).reshape(len(names), 4)
    return ObstacleFrames(names=names, quat=quat, entities=tuple(entities))


def _add_geom(entity: dict[str, Any], model: Any, g: int, name: str) -> None:
    """Geom ``g``'s exact shape as primitives of ``entity`` (in its body's frame)."""
    import mujoco

    kind = mujoco.mjtGeom
    pos, quat = model.geom_pos[g], model.geom_quat[g]
    size, color = model.geom_size[g], _color(model.geom_rgba[g])
    t = int(model.geom_type[g])
    if t in (kind.mjGEOM_SPHERE, kind.mjGEOM_ELLIPSOID):
        radii = np.full(3, size[0]) if t == kind.mjGEOM_SPHERE else size
        entity["spheres"].append(
            {"pose": _pose(pos, quat), "size": _vec(2 * radii), "color": color}
        )
    elif t == kind.mjGEOM_BOX:
        entity["cubes"].append({"pose": _pose(pos, quat), "size": _vec(2 * size), "color": color})
    elif t in (kind.mjGEOM_CYLINDER, kind.mjGEOM_CAPSULE):
        r, half = size[0], size[1]
        entity["cylinders"].append(
            {
                "pose": _pose(pos, quat),
                "size": _vec(np.array([2 * r, 2 * r, 2 * half])),
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": color,
            }
        )
        if t == kind.mjGEOM_CAPSULE:  # the two caps: spheres at the ends of the axis
            axis = quat_to_mat(np.asarray(quat, dtype=np.float64))[:, 2]
            for end in (pos + half * axis, pos - half * axis):
                entity["spheres"].append(
                    {"pose": _pose(end, quat), "size": _vec(np.full(3, 2 * r)), "color": color}
                )
    elif t == kind.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        verts = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float64)
        faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.int64)
        entity["triangles"].append(
            {
                "pose": _pose(pos, quat),
                "points": [_vec(v) for v in verts],
                "color": color,
                "colors": [],
                "indices": [int(i) for i in faces.reshape(-1)],
            }
        )
    else:
        log.warning("%s: geom type %d has no Foxglove primitive: left out", name, t)


# ------------------------------------------------------------------ writing
def export_mcap(recording: str | Path, out: str | Path) -> dict[str, int]:
    """Write the recording ``recording`` (``.npz``) to ``out`` (``.mcap``), atomically.

    Returns:
        topic -> number of messages written.

    Raises:
        RecordingError: the recording is missing, unreadable or inconsistent.
        ConfigError: ``out`` does not end in ``.mcap`` or cannot be written there, or the
            ``mcap`` package is not installed.
    """
    src, dst = Path(recording), Path(out)
    if dst.suffix.lower() != MCAP_SUFFIX:
        got = f"ends in {dst.suffix!r}" if dst.suffix else "has no suffix"
        raise ConfigError(f"{dst}: an MCAP file must end in {MCAP_SUFFIX} (the name {got})")
    try:
        from mcap.writer import Writer
    except ImportError:
        raise ConfigError(
            "mjswarm export needs the mcap package: pip install 'mjswarm[export]'"
        ) from None
    rec = load_recording(src)
    obstacles = obstacle_frames(rec, str(src))
    with atomic_path(dst) as tmp, open(tmp, "wb") as f:
        counts = _write(Writer(f), rec, obstacles)
    return counts


def _write(writer: Any, rec: Recording, obstacles: ObstacleFrames | None) -> dict[str, int]:
    writer.start(profile="", library=f"mjswarm {__version__}")
    schema_ids = {
        name: writer.register_schema(
            name=name, encoding="jsonschema", data=json.dumps(schema).encode()
        )
        for name, schema in SCHEMAS.items()
    }
    counts: dict[str, int] = {}
    channels: dict[str, int] = {}

    def emit(topic: str, schema: str, ns: int, message: dict[str, Any]) -> None:
        if topic not in channels:
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_ids[schema]
            )
            counts[topic] = 0
        data = json.dumps(message, allow_nan=False, separators=(",", ":")).encode()
        writer.add_message(
            channel_id=channels[topic], log_time=ns, data=data, publish_time=ns,
            sequence=counts[topic],
        )  # fmt: skip
        counts[topic] += 1

    writer.add_metadata("mjswarm", {"meta": str(rec["meta"])})
    time = np.asarray(rec["time"], dtype=np.float64)
    if time.size and (not np.all(np.isfinite(time)) or time[0] < 0):
        raise RecordingError("the recording's time is not finite and >= 0")
    nanos = np.rint(time * 1e9).astype(np.int64)
    scene_xml = str(rec["scene_xml"]).encode()
    if scene_xml.strip():
        t0 = int(nanos[0]) if nanos.size else 0
        writer.add_attachment(t0, t0, "scene.xml", "application/xml", scene_xml)
    names = [str(n) for n in rec.meta.get("drone_names") or ()]
    if len(names) != rec["pos"].shape[1]:
        raise RecordingError(f"meta names {len(names)} drones, 'pos' holds {rec['pos'].shape[1]}")
    o_pos = rec["obstacle_pos"]
    moving = np.any(o_pos != o_pos[:1], axis=(0, 2)) if len(o_pos) else np.zeros(0, bool)
    contacts = [(kind, key) for kind, key in CONTACTS.items() if key in rec.arrays]
    for k, ns in enumerate(nanos.tolist()):
        for topic, schema, message in _row(rec, k, ns, names, obstacles, moving, contacts):
            emit(topic, schema, ns, message)
    writer.finish()
    return counts


_Row = list[tuple[str, str, dict[str, Any]]]


def _row(
    rec: Recording,
    k: int,
    ns: int,
    names: list[str],
    obstacles: ObstacleFrames | None,
    moving: np.ndarray,
    contact_keys: list[tuple[str, str]],
) -> _Row:
    """The messages of sample ``k`` (at ``ns`` nanoseconds).

    Args:
        names: the drones' names.
        obstacles: their frames and shapes (None: no obstacle topic).
        moving: ``(M,)`` whether each obstacle ever moves (a still one's frame is sent once).
        contact_keys: ``(field, recording key)`` of the contact flags to write.
    """
    ts = stamp(ns)
    pos, quat = rec["pos"][k], rec["quat"][k]
    out: _Row = []
    tf = [_transform(ts, name, pos[i], quat[i]) for i, name in enumerate(names)]
    if obstacles is not None:
        o_pos = rec["obstacle_pos"]
        for j, name in enumerate(obstacles.names):
            if k == 0 or moving[j]:
                tf.append(_transform(ts, name, o_pos[k, j], obstacles.quat[j]))
    out.append(("/tf", "foxglove.FrameTransforms", {"transforms": tf}))
    for i, name in enumerate(names):
        out.append(
            (
                f"/{name}/pose",
                "foxglove.PoseInFrame",
                {"timestamp": ts, "frame_id": WORLD, "pose": _pose(pos[i], quat[i])},
            )
        )
    ref_pos, ref_yaw = rec["ref_pos"][k], rec["ref_yaw"][k]
    if np.all(np.isfinite(ref_pos)) and np.all(np.isfinite(ref_yaw)):
        poses = [_pose(ref_pos[i], _yaw_quat(float(ref_yaw[i]))) for i in range(len(names))]
        out.append(
            (
                "/references",
                "foxglove.PosesInFrame",
                {"timestamp": ts, "frame_id": WORLD, "poses": poses},
            )
        )
    speed, wrench = rec["rotor_speed"][k], rec["wrench"][k]
    if np.all(np.isfinite(speed)) and np.all(np.isfinite(wrench)):
        actual = rec.arrays.get("rotor_speed_actual")
        drones = []
        for i, name in enumerate(names):
            d: dict[str, Any] = {"name": name, "commanded": [float(w) for w in speed[i]]}
            if actual is not None:
                d["actual"] = [float(w) for w in actual[k, i]]
            d["thrust"] = float(wrench[i, 0])
            d["torque"] = [float(u) for u in wrench[i, 1:]]
            drones.append(d)
        out.append(("/rotor_speeds", "mjswarm.RotorSpeeds", {"timestamp": ts, "drones": drones}))
    contacts = [
        {"name": name, **{kind: bool(rec[key][k, i]) for kind, key in contact_keys}}
        for i, name in enumerate(names)
    ]
    out.append(("/contacts", "mjswarm.Contacts", {"timestamp": ts, "drones": contacts}))
    if k == 0 and obstacles is not None:
        entities = [{"timestamp": ts, **e} for e in obstacles.entities]
        out.append(("/obstacles", "foxglove.SceneUpdate", {"deletions": [], "entities": entities}))
    target = rec["target_pos"][k]
    if np.all(np.isfinite(target)):
        message = {"timestamp": ts, "frame_id": WORLD, "pose": _pose(target, _IDENTITY)}
        out.append(("/target", "foxglove.PoseInFrame", message))
    return out


def _transform(ts: dict[str, int], child: str, pos: np.ndarray, wxyz: np.ndarray) -> dict[str, Any]:
    return {
        "timestamp": ts,
        "parent_frame_id": WORLD,
        "child_frame_id": child,
        "translation": _vec(pos),
        "rotation": _quat(wxyz),
    }
