"""Recording a run to ``.npz`` and reading it back.

Schema (version 1), sampled at the control rate (or ``record_hz``), SI units,
world frame z up; ``T`` samples, ``N`` drones, ``M`` obstacles:

========================  ==============  =============================================
key                       shape, dtype    meaning
========================  ==============  =============================================
``time``                  (T,) f8         simulation time [s]
``pos``                   (T, N, 3) f8    body-origin position [m]
``quat``                  (T, N, 4) f8    orientation, wxyz
``vel``                   (T, N, 3) f8    linear velocity, world frame [m/s]
``omega``                 (T, N, 3) f8    angular velocity, body frame [rad/s]
``rotor_speed``           (T, N, 4) f8    rotor speeds as applied after limits [rad/s]
``wrench``                (T, N, 4) f8    applied [U1 N, U2, U3, U4 N m]
``ref_pos``               (T, N, 3) f8    position each drone was asked to track [m]
``ref_vel``               (T, N, 3) f8    velocity reference [m/s]
``ref_acc``               (T, N, 3) f8    acceleration feed-forward [m/s^2]
``ref_yaw``               (T, N) f8       yaw reference [rad]
``obstacle_pos``          (T, M, 3) f8    obstacle centres [m]
``obstacle_vel``          (T, M, 3) f8    obstacle velocities [m/s]
``obstacle_radius``       (M,) f8         sphere radius, or bounding sphere's [m]
``target_pos``            (T, 3) f8       target position [m] (NaN without target)
``contact_obstacle``      (T, N) bool     drone touches an obstacle (MuJoCo contact)
``contact_drone``         (T, N) bool     drone touches another drone
``drone_radius``          () f8           airframe collision radius, rotors included [m]
``scene_xml``             () str          the scene MJCF (the run replays from it alone)
``meta``                  () str          JSON, see below
========================  ==============  =============================================

``meta`` holds ``schema_version``, ``mjswarm_version``, ``mujoco_version``,
``scene``, ``mission``, ``seed``, ``dt_physics``, ``dt_control``, ``record_dt``,
``drone_names``, ``leader_index``, ``formation_offsets`` (one [dx, dy, dz] per
drone in the leader's yaw frame), ``obstacle_names``, ``controller``, ``apf``
and, where the mission has them, ``expected_final_pos``.

Sample 0 is the initial state (before the first tick); the references of
sample ``k`` are those computed at that instant's tick (sample 0 repeats
sample 1's).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjswarm import __version__
from mjswarm.errors import RecordingError
from mjswarm.io.atomic import atomic_path

SCHEMA_VERSION = 1

#: keys that are not time series
_CONSTANT = ("obstacle_radius", "drone_radius", "scene_xml", "meta")

#: keys and (dtype kind, number of dimensions) every recording has.
REQUIRED: dict[str, tuple[str, int]] = {
    "time": ("f", 1),
    "pos": ("f", 3),
    "quat": ("f", 3),
    "vel": ("f", 3),
    "omega": ("f", 3),
    "rotor_speed": ("f", 3),
    "wrench": ("f", 3),
    "ref_pos": ("f", 3),
    "ref_vel": ("f", 3),
    "ref_acc": ("f", 3),
    "ref_yaw": ("f", 2),
    "obstacle_pos": ("f", 3),
    "obstacle_vel": ("f", 3),
    "obstacle_radius": ("f", 1),
    "target_pos": ("f", 2),
    "contact_obstacle": ("b", 2),
    "contact_drone": ("b", 2),
    "drone_radius": ("f", 0),
    "scene_xml": ("U", 0),
    "meta": ("U", 0),
}


class Recorder:
    """Hook that stores every ``every``-th tick in preallocated arrays.

    Args:
        duration: the run's length [s] (sizes the buffers; no growth during the run).
        every: keep one sample every ``every`` control ticks (decimation).
        scene_xml: the scene's MJCF, stored so the run replays on its own.
        scene: the scene's name or path, for ``meta``.
    """

    def __init__(
        self, duration: float, *, every: int = 1, scene_xml: str = "", scene: str = ""
    ) -> None:
        self.duration = duration
        self.every = max(1, int(every))
        self.scene_xml = scene_xml
        self.scene = scene
        self.k = 0
        self.arrays: dict[str, np.ndarray] = {}

    # --------------------------------------------------------------- hook API
    def start(self, sim: Any) -> None:
        """Allocate the buffers and store the initial state as sample 0."""
        n, m = sim.n, sim.obstacle_radius.shape[0]
        ticks = int(round(self.duration / sim.dt_control))
        t = ticks // self.every + 1
        z = np.zeros
        self.arrays = {
            "time": z(t),
            "pos": z((t, n, 3)),
            "quat": z((t, n, 4)),
            "vel": z((t, n, 3)),
            "omega": z((t, n, 3)),
            "rotor_speed": z((t, n, 4)),
            "wrench": z((t, n, 4)),
            "ref_pos": z((t, n, 3)),
            "ref_vel": z((t, n, 3)),
            "ref_acc": z((t, n, 3)),
            "ref_yaw": z((t, n)),
            "obstacle_pos": z((t, m, 3)),
            "obstacle_vel": z((t, m, 3)),
            "target_pos": z((t, 3)),
            "contact_obstacle": z((t, n), dtype=bool),
            "contact_drone": z((t, n), dtype=bool),
        }
        for arr in self.arrays.values():
            # write every page now: the first touch of fresh memory (a page fault each 4 KiB)
            # would otherwise land in the samples, tens of microseconds per tick at N = 256
            arr.fill(0)
        self._sim = sim
        self._drone_body = np.zeros(sim.model.nbody, dtype=bool)
        self._drone_body[1 : n + 1] = True
        self._obstacle_body = np.zeros(sim.model.nbody, dtype=bool)
        for name in (o.name for o in sim.mission.obstacles):
            self._obstacle_body[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, name)] = True
        self.k = 0
        self._ticks = 0
        self._sample(sim)

    def after_tick(self, sim: Any) -> None:
        """Store the state reached by this tick and the tick's references."""
        self._ticks += 1
        if self._ticks % self.every == 0:
            self._sample(sim)

    def close(self, sim: Any, ok: bool) -> None:
        """Trim unused rows (a run stopped early)."""
        del sim, ok
        for key, arr in self.arrays.items():
            self.arrays[key] = arr[: self.k]

    # -------------------------------------------------------------- internals
    def _sample(self, sim: Any) -> None:
        k = self.k
        a = self.arrays
        if k >= a["time"].shape[0]:
            return
        d = sim.data
        n = sim.n
        a["time"][k] = d.time
        a["pos"][k] = sim.pos
        a["quat"][k] = sim.quat
        a["vel"][k] = sim.vel
        a["omega"][k] = sim.omega
        a["rotor_speed"][k] = sim.rotor_speed
        tick = sim.last
        world = tick.world if tick is not None else sim.world_state()
        if tick is not None:
            a["wrench"][k] = tick.wrench
            a["ref_pos"][k] = tick.reference.pos
            a["ref_vel"][k] = tick.reference.vel
            a["ref_acc"][k] = tick.reference.acc
            a["ref_yaw"][k] = tick.reference.yaw
            if k == 1:
                a["ref_pos"][0], a["ref_vel"][0] = tick.reference.pos, tick.reference.vel
                a["ref_acc"][0] = tick.reference.acc
                a["ref_yaw"][0] = tick.reference.yaw
        else:
            a["ref_pos"][k] = sim.pos
        # world at the sample's instant
        now = sim.world_state() if tick is not None else world
        a["obstacle_pos"][k] = now.obstacle_pos
        a["obstacle_vel"][k] = now.obstacle_vel
        a["target_pos"][k] = now.target_pos
        ncon = d.ncon
        if ncon:
            geoms = d.contact.geom[:ncon]
            b1 = sim.model.geom_bodyid[geoms[:, 0]]
            b2 = sim.model.geom_bodyid[geoms[:, 1]]
            dr1, dr2 = self._drone_body[b1], self._drone_body[b2]
            ob1, ob2 = self._obstacle_body[b1], self._obstacle_body[b2]
            hit_o = np.zeros(n + 1, dtype=bool)
            hit_o[np.where(dr1 & ob2, b1, 0)] = True
            hit_o[np.where(dr2 & ob1, b2, 0)] = True
            hit_d = np.zeros(n + 1, dtype=bool)
            both = dr1 & dr2
            hit_d[np.where(both, b1, 0)] = True
            hit_d[np.where(both, b2, 0)] = True
            a["contact_obstacle"][k] = hit_o[1:]
            a["contact_drone"][k] = hit_d[1:]
        self.k += 1

    # ------------------------------------------------------------------ output
    def meta(self, sim: Any) -> dict[str, Any]:
        """The ``meta`` mapping of this run."""
        mission = sim.mission
        out: dict[str, Any] = {
            "schema_version": SCHEMA_VERSION,
            "mjswarm_version": __version__,
            "mujoco_version": mujoco.__version__,
            "scene": self.scene,
            "mission": mission.name,
            "seed": int(sim.seed),
            "dt_physics": float(sim.model.opt.timestep),
            "dt_control": float(sim.dt_control),
            "record_dt": float(sim.dt_control * self.every),
            "drone_names": list(mission.drones.names),
            "leader_index": int(mission.drones.leader),
            "formation_offsets": np.asarray(mission.formation.offsets).tolist(),
            "obstacle_names": [o.name for o in mission.obstacles],
            "controller": mission.controller,
            "apf": dict(mission.apf_settings),
        }
        if mission.formation.expected_final is not None:
            out["expected_final_pos"] = np.asarray(mission.formation.expected_final).tolist()
        return out

    def payload(self) -> dict[str, np.ndarray]:
        """Every array of the recording, as saved (time series plus constants)."""
        sim = self._sim
        payload = dict(self.arrays)
        payload["obstacle_radius"] = np.asarray(sim.obstacle_radius, dtype=np.float64)
        payload["drone_radius"] = np.array(sim.airframe.collision_radius, dtype=np.float64)
        payload["scene_xml"] = np.array(self.scene_xml)
        payload["meta"] = np.array(json.dumps(self.meta(sim)))
        return payload

    def save(self, path: str | Path) -> None:
        """Write the recording atomically (temporary file, then rename)."""
        payload = self.payload()
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **payload)  # type: ignore[arg-type]  # numpy's stub types kwargs as bool


@dataclass(frozen=True)
class Recording:
    """A loaded recording: its arrays and parsed ``meta``."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]


def load_recording(path: str | Path) -> Recording:
    """Read and validate a recording; RecordingError names what is wrong."""
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such recording")
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise RecordingError(f"{p}: not a readable .npz recording ({exc})") from None
    missing = [k for k in REQUIRED if k not in arrays]
    if "meta" in missing:
        raise RecordingError(f"{p}: not an mjswarm recording (no 'meta')")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise RecordingError(f"{p}: 'meta' is not valid JSON") from None
    version = meta.get("schema_version")
    if not isinstance(version, int):
        raise RecordingError(f"{p}: meta has no integer schema_version")
    if version > SCHEMA_VERSION:
        raise RecordingError(
            f"{p}: schema version {version} is newer than this mjswarm reads ({SCHEMA_VERSION})"
        )
    if missing:
        raise RecordingError(f"{p}: missing key {missing[0]!r}")
    for key, (kind, ndim) in REQUIRED.items():
        arr = arrays[key]
        wrong_float = kind == "f" and arr.dtype != np.float64
        if arr.dtype.kind != kind or wrong_float or arr.ndim != ndim:
            raise RecordingError(
                f"{p}: key {key!r} has dtype {arr.dtype} and {arr.ndim} dims, "
                f"expected kind {kind!r} with {ndim}"
            )
    t = arrays["time"].shape[0]
    series = [k for k, (_, ndim) in REQUIRED.items() if ndim >= 1 and k not in _CONSTANT]
    for key in series:
        if arrays[key].shape[0] != t:
            raise RecordingError(
                f"{p}: key {key!r} has {arrays[key].shape[0]} samples, time has {t}"
            )
    return Recording(arrays=arrays, meta=meta)
