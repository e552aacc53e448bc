"""Metrics of a recorded run, computed from the recording alone.

Every number here comes from the arrays of :mod:`mjswarm.io.record` and its
``meta``; nothing is taken from the controller's own belief. Inter-agent distances
are between body origins. Clearances are exact surface distances: from each
drone's collision geometry to the nearest obstacle surface (and to the floor),
negative when they overlap, taken (see :func:`clearances`)

- from the recording's ``clearance`` and ``floor_clearance`` columns, measured
  during the run by MuJoCo's collision pipeline on the exact shapes;
- for a file written before those columns existed: by the bounding-sphere
  formula ``|p - c| - r - drone_radius`` when every obstacle is a sphere (exact for
  a drone taken as the sphere of its collision radius, which encloses the default
  airframe's flat rotor-disc cylinder but for 2.3 mm: at most 2.3 mm above the exact
  clearance, and up to 0.31 m below it for an obstacle straight above or below the
  drone), else recomputed exactly, offline, from the recording's ``scene_xml``
  (:func:`evaluate_clearance`, which is also the independent check of the recorded
  columns).

Crashes are the run's crash monitor's (``crashed`` and ``meta["crash_time"]``,
``meta["crash_reason"]``): every crash, whatever its reason (an obstacle, another
drone, the floor, a tip-over, a spin-out), fails the verdict.

Rows follow the recording's schema (versions 2 and 3): the references of row ``k``
are those computed from the state of row ``k``; the final row has none (NaN),
so the formation's heading holds the previous row's there and the attitude
statistics use the rows that have references.

Non-finite numbers (a clearance farther than the query range, a transient that
never settled) are ``inf`` or ``nan`` in the mapping :func:`compute_metrics`
returns and ``null`` in the JSON :func:`write_metrics` writes (strict JSON: no
``Infinity`` or ``NaN``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mjswarm.io.atomic import atomic_path
from mjswarm.rotations import quat_to_euler, wrap_angle

if TYPE_CHECKING:
    import mujoco

    from mjswarm.io.record import Recording
    from mjswarm.scene.mission import Mission

#: Defaults of the verdict (SI units).
SETTLE_TIME = 10.0  # [s] slot-error statistics start after this
GOAL_TOLERANCE = 1.0  # [m] leader-to-target and follower-to-expected at the end
STUCK_SPEED = 0.1  # [m/s]
STUCK_TIME = 3.0  # [s]
STUCK_DISTANCE = 2.0  # [m]
REFORM_TOLERANCE = 0.5  # [m] slot error that counts as re-formed
ATTITUDE_TOLERANCE_DEG = 2.0  # [deg] attitude error that counts as settled
NEAR_CLEARANCE = 5.0  # [m] an obstacle closer than this is an encounter (re-forming)
#: The formation bound of a path mission: slot error RMS and max after the settle time [m].
FORMATION_RMS = 0.5
FORMATION_MAX = 1.0
#: Leader paths whose verdict includes the formation bound (``meta["leader_path"]``).
FORMATION_PATHS = ("s_path", "spiral")


def feedforward_attitude(
    ref_acc: np.ndarray, ref_yaw: np.ndarray, gravity: float = 9.81
) -> np.ndarray:
    """Roll and pitch that realise the reference acceleration at the reference yaw.

    The same Z-Y-X inversion as the controllers' (without the tilt limit).

    Args:
        ref_acc: ``(..., 3)`` reference accelerations [m/s^2].
        ref_yaw: ``(...)`` reference headings [rad].

    Returns:
        ``(..., 3)`` ``[roll, pitch, yaw]`` [rad].
    """
    c, s = np.cos(ref_yaw), np.sin(ref_yaw)
    fx, fy, fz = ref_acc[..., 0], ref_acc[..., 1], ref_acc[..., 2] + gravity
    bx, by = c * fx + s * fy, -s * fx + c * fy
    pitch = np.arctan2(bx, fz)
    roll = np.arctan2(-by, np.hypot(bx, fz))
    return np.stack([roll, pitch, ref_yaw], axis=-1)


def settling_times(
    time: np.ndarray, error: np.ndarray, tolerance: float, *, hold: float = 10.0
) -> np.ndarray:
    """When the initial transient of ``|error|`` has settled below ``tolerance``, per column.

    Settled at the first sample from which the error stays inside for ``hold``
    seconds (or to the end of the record, if that is sooner), so later
    manoeuvres (a path that ends, an obstacle) do not count as the transient.

    Args:
        time: ``(T,)`` [s], uniformly sampled.
        error: ``(T, ...)`` errors.
        hold: how long the error must stay inside [s].

    Returns:
        ``error.shape[1:]`` settling times [s] since ``time[0]`` (inf: never settled).
    """
    inside = np.abs(error) <= tolerance
    t_count = inside.shape[0]
    dt = float(time[1] - time[0]) if t_count > 1 else 1.0
    window = max(1, int(round(hold / dt)))
    # run[k] = number of consecutive inside samples starting at k
    run = np.zeros(inside.shape, dtype=np.int64)
    acc = np.zeros(inside.shape[1:], dtype=np.int64)
    for k in range(t_count - 1, -1, -1):
        acc = np.where(inside[k], acc + 1, 0)
        run[k] = acc
    to_end = t_count - np.arange(t_count).reshape((-1,) + (1,) * (inside.ndim - 1))
    ok = run >= np.minimum(window, to_end)
    first = np.argmax(ok, axis=0)
    return np.where(ok.any(axis=0), time[first] - time[0], np.inf)


def slot_positions(
    pos: np.ndarray, yaw: np.ndarray, offsets: np.ndarray, leader: int
) -> np.ndarray:
    """World slot of every drone: leader position + R(yaw) offset.

    Args:
        pos: ``(T, N, 3)`` positions [m].
        yaw: ``(T,)`` formation heading [rad].
        offsets: ``(N, 3)`` slots in the leader's yaw frame [m].
        leader: the leader's index.

    Returns:
        ``(T, N, 3)`` slot positions [m].
    """
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    dx, dy = offsets[None, :, 0], offsets[None, :, 1]
    out = np.empty_like(pos)
    out[..., 0] = pos[:, leader, None, 0] + c * dx - s * dy
    out[..., 1] = pos[:, leader, None, 1] + s * dx + c * dy
    out[..., 2] = pos[:, leader, None, 2] + offsets[None, :, 2]
    return out


def formation_yaw(arrays: Mapping[str, np.ndarray], leader: int) -> np.ndarray:
    """``(T,)`` heading of the formation's frame [rad]: the leader's yaw reference.

    Rows without a reference (the final row of a recording, NaN) hold the previous
    row's; a recording with no reference at all uses the leader's attitude yaw.
    """
    ref = np.asarray(arrays["ref_yaw"], dtype=np.float64)
    quat = np.asarray(arrays["quat"], dtype=np.float64)
    if ref.size == 0:
        return quat_to_euler(quat[:, leader])[:, 2]
    yaw = ref[:, leader].copy()
    bad = ~np.isfinite(yaw)
    if bad.all():
        return quat_to_euler(quat[:, leader])[:, 2]
    if bad.any():
        rows = np.arange(yaw.shape[0])
        last_good = np.maximum.accumulate(np.where(bad, -1, rows))
        first = int(np.argmax(~bad))
        yaw = yaw[np.where(last_good < 0, first, last_good)]
    return yaw


def _pairwise_min(pos: np.ndarray) -> np.ndarray:
    """``(T,)`` smallest distance between two drones at each sample (inf for N = 1)."""
    t, n, _ = pos.shape
    if n < 2:
        return np.full(t, np.inf)
    i, j = np.triu_indices(n, 1)
    best = np.full(t, np.inf)
    for start in range(0, i.size, 4096):  # bounded memory for large swarms
        a, b = i[start : start + 4096], j[start : start + 4096]
        d = np.linalg.norm(pos[:, a] - pos[:, b], axis=-1)
        best = np.minimum(best, d.min(axis=1))
    return best


def _runs_longer(mask: np.ndarray, n: int) -> np.ndarray:
    """``(N,)`` whether each column of ``mask`` ``(T, N)`` has a True run of >= n samples."""
    out = np.zeros(mask.shape[1], dtype=bool)
    run = np.zeros(mask.shape[1], dtype=int)
    for row in mask:
        run = np.where(row, run + 1, 0)
        out |= run >= n
    return out


# ------------------------------------------------------------------ clearance
@dataclass(frozen=True)
class Clearances:
    """Exact clearances of a recording, each ``(T, N)`` [m] (negative: overlap).

    Attributes:
        obstacle: distance from each drone to its nearest obstacle surface (None without
            obstacles).
        floor: distance from each drone to the floor (None when not known: a file from
            before the ``floor_clearance`` column whose obstacles are all spheres, or a
            scene without a floor).
        source: ``"recorded"`` (the recording's columns), ``"exact"`` (recomputed from
            ``scene_xml`` by :func:`evaluate_clearance`) or ``"spheres"`` (the
            sphere formula, every obstacle being a sphere).
        range: distances beyond this are not measured and read ``+inf`` [m] (``inf``: all
            are measured).
    """

    obstacle: np.ndarray | None
    floor: np.ndarray | None
    source: str
    range: float


class _SceneOf:
    """The scene a recording carries (``scene_xml``), compiled on first use."""

    def __init__(self, arrays: Mapping[str, np.ndarray]) -> None:
        self.xml = str(arrays["scene_xml"]) if "scene_xml" in arrays else ""
        self._built: tuple[mujoco.MjModel, Mission] | None = None

    @property
    def present(self) -> bool:
        return bool(self.xml.strip())

    def build(self) -> tuple[mujoco.MjModel, Mission]:
        if self._built is None:
            from mjswarm.scene.builder import model_from_xml

            self._built = model_from_xml(self.xml, origin="the recording's scene_xml")
        return self._built


def clearances(
    recording: Recording | Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None
) -> Clearances:
    """The clearances the metrics use: recorded, by the sphere formula, or recomputed.

    Called as ``clearances(recording)`` or ``clearances(arrays, meta)``. A recording
    with the ``clearance`` column gives it (and ``floor_clearance``), within
    ``meta["clearance_range"]``. One without it (written by mjswarm 0.2.0 or earlier):
    when every obstacle of its scene is a sphere, or it carries no scene at all (arrays
    made by hand, whose obstacles are taken as spheres of ``obstacle_radius``),
    ``|p - c| - r - drone_radius`` with no floor clearance; otherwise the exact distances
    recomputed from ``scene_xml`` (:func:`evaluate_clearance`).

    Raises:
        SceneError: the recording's ``scene_xml`` is needed and is not a valid scene.
    """
    arrays, meta = _split(recording, meta)
    return _clearances(arrays, meta, _SceneOf(arrays))


def _clearances(
    arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], scene: _SceneOf
) -> Clearances:
    m = int(np.asarray(arrays["obstacle_pos"]).shape[1])
    if "clearance" in arrays:
        reach = meta.get("clearance_range")
        return Clearances(
            obstacle=np.asarray(arrays["clearance"], dtype=np.float64) if m else None,
            floor=np.asarray(arrays["floor_clearance"], dtype=np.float64),
            source="recorded",
            range=float(reach) if isinstance(reach, (int, float)) else math.inf,
        )
    spheres = not scene.present or all(o.shape == "sphere" for o in scene.build()[1].obstacles)
    if spheres:
        return Clearances(
            obstacle=sphere_clearance(arrays) if m else None,
            floor=None,
            source="spheres",
            range=math.inf,
        )
    return evaluate_clearance(arrays, meta, scene=scene)


def sphere_clearance(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    """``(T, N)`` ``min_j |p_i - c_j| - r_j - drone_radius`` [m]: exact for sphere obstacles.

    (Exact for a drone taken as the sphere of its collision radius. For the default
    airframe's rotor-disc cylinder it is at most 2.3 mm above the exact clearance, and up
    to 0.31 m below it for an obstacle straight above or below the drone.)
    """
    pos = np.asarray(arrays["pos"], dtype=np.float64)
    obs = np.asarray(arrays["obstacle_pos"], dtype=np.float64)
    r = np.asarray(arrays["obstacle_radius"], dtype=np.float64)
    r_drone = float(arrays["drone_radius"])
    out = np.empty(pos.shape[:2])
    for i in range(pos.shape[1]):  # (T, M) per drone keeps memory at T x M
        out[:, i] = (np.linalg.norm(pos[:, i, None] - obs, axis=-1) - r[None]).min(axis=1)
    return out - r_drone


def evaluate_clearance(
    recording: Recording | Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    max_distance: float | None = None,
    scene: _SceneOf | None = None,
) -> Clearances:
    """The exact clearances of every recorded pose, recomputed offline from ``scene_xml``.

    The scene is rebuilt from the recording alone; at each sample the drones are put at
    their recorded positions and attitudes and the obstacles at their recorded centres
    (orientations as built), and one :class:`~mjswarm.world.geometry.GeometryQuery` on
    the rebuilt model measures the distance from each drone's collision geometry to the
    nearest obstacle surface and to the floor (MuJoCo's collision pipeline). Nothing
    from the run's own measurements is used: it checks them.

    Args:
        recording: the recording, or its arrays (then ``meta`` too).
        max_distance: how far to measure [m]; farther reads ``+inf`` (give
            ``meta["clearance_range"]`` to compare with the recorded columns). Default:
            far enough to reach every obstacle and the floor from every recorded pose.

    Raises:
        RecordingError: the recording has no scene.
        SceneError: ``scene_xml`` is not a valid mjswarm scene.
    """
    import mujoco

    from mjswarm.errors import RecordingError
    from mjswarm.world.geometry import GeometryQuery

    arrays, meta = _split(recording, meta)
    scene = _SceneOf(arrays) if scene is None else scene
    if not scene.present:
        raise RecordingError("the recording has no scene_xml: its clearances cannot be measured")
    model, mission = scene.build()
    pos = np.asarray(arrays["pos"], dtype=np.float64)
    quat = np.asarray(arrays["quat"], dtype=np.float64)
    obs = np.asarray(arrays["obstacle_pos"], dtype=np.float64)
    t_count, n, _ = pos.shape
    m = obs.shape[1]
    if mission.drones.n != n or len(mission.obstacles) != m:
        raise RecordingError(
            f"scene_xml has {mission.drones.n} drones and {len(mission.obstacles)} obstacles, "
            f"the recorded arrays {n} and {m}"
        )
    # the scene builder's names: each drone's collision geom, each obstacle's body, the floor
    geom, body = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_BODY
    drone_geoms = [mujoco.mj_name2id(model, geom, f"{d}/collision") for d in mission.drones.names]
    bodies = [mujoco.mj_name2id(model, body, o.name) for o in mission.obstacles]
    obstacle_geoms = [
        tuple(range(int(model.body_geomadr[b]), int(model.body_geomadr[b] + model.body_geomnum[b])))
        for b in bodies
    ]
    floor = int(mujoco.mj_name2id(model, geom, "floor"))
    reach = _reach(model, floor, pos, obs, arrays) if max_distance is None else float(max_distance)
    query = GeometryQuery(
        model,
        drone_geoms=drone_geoms,
        obstacle_geoms=obstacle_geoms,
        floor_geom=floor,
        range=reach,
    )
    data = mujoco.MjData(model)
    mocap = np.array([model.body_mocapid[b] for b in bodies], dtype=np.intp)
    drones = data.qpos[: 7 * n].reshape(n, 7)
    clear = np.full((t_count, n), np.inf)
    floor_clear = np.full((t_count, n), np.inf)
    for k in range(t_count):
        drones[:, 0:3] = pos[k]
        drones[:, 3:7] = quat[k]
        if m:
            data.mocap_pos[mocap] = obs[k]
        data.time = float(arrays["time"][k])
        prox = query.query(data)
        clear[k] = prox.obstacles.nearest(n)
        floor_clear[k] = prox.floor.nearest(n)
    return Clearances(
        obstacle=clear if m else None,
        floor=floor_clear if floor >= 0 else None,
        source="exact",
        range=math.inf if max_distance is None else reach,
    )


def _reach(
    model: mujoco.MjModel,
    floor: int,
    pos: np.ndarray,
    obs: np.ndarray,
    arrays: Mapping[str, np.ndarray],
) -> float:
    """A query range that reaches every obstacle and the floor from every recorded pose [m]."""
    points = [pos.reshape(-1, 3), obs.reshape(-1, 3)]
    if floor >= 0:
        points.append(np.asarray(model.geom_pos[floor], dtype=np.float64)[None])
    allp = np.vstack(points)
    allp = allp[np.isfinite(allp).all(axis=1)]
    extent = float(np.linalg.norm(np.ptp(allp, axis=0))) if allp.size else 0.0
    radius = np.asarray(arrays["obstacle_radius"], dtype=np.float64)
    biggest = float(radius.max()) if radius.size else 0.0
    # any surface is nearer than its centre plus its bounding radius; the drone's own
    # geometry adds its collision radius
    return extent + 2.0 * biggest + 2.0 * float(arrays["drone_radius"]) + 1.0


def _split(
    recording: Recording | Mapping[str, np.ndarray], meta: Mapping[str, Any] | None
) -> tuple[Mapping[str, np.ndarray], Mapping[str, Any]]:
    """``(arrays, meta)`` of ``f(recording)`` or ``f(arrays, meta)``."""
    if meta is None:
        if not hasattr(recording, "arrays") or not hasattr(recording, "meta"):
            raise TypeError("compute_metrics(arrays, meta): meta is missing")
        return recording.arrays, recording.meta
    if hasattr(recording, "arrays"):
        raise TypeError("compute_metrics(recording) takes its meta from the recording")
    return recording, meta  # type: ignore[return-value]


def crashes(
    recording: Recording | Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None
) -> list[dict[str, Any]]:
    """The drones that crashed, in the order they did: ``{"drone", "time", "reason"}`` each.

    From ``meta["crash_time"]`` and ``meta["crash_reason"]``; a drone marked in the
    ``crashed`` column that meta does not name counts from its first marked row, with
    reason ``""``. A recording from before crash detection has neither: no crashes
    (its collisions still count, from contacts and clearances).
    """
    arrays, meta = _split(recording, meta)
    names = list(meta["drone_names"])
    times: list[Any] = list(meta.get("crash_time") or [None] * len(names))
    reasons: list[Any] = list(meta.get("crash_reason") or [""] * len(names))
    if "crashed" in arrays:
        marked = np.asarray(arrays["crashed"], dtype=bool)
        time = np.asarray(arrays["time"], dtype=np.float64)
        for i in np.flatnonzero(marked.any(axis=0)):
            if times[i] is None:
                times[i] = float(time[int(np.argmax(marked[:, i]))])
    out = [
        {"drone": names[i], "time": float(t), "reason": str(reasons[i] or "")}
        for i, t in enumerate(times)
        if t is not None and math.isfinite(float(t))
    ]
    return sorted(out, key=lambda c: c["time"])


def compute_metrics(
    recording: Recording | Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    settle_time: float = SETTLE_TIME,
) -> dict[str, Any]:
    """Formation and mission metrics of a recording, and its verdict.

    Called as ``compute_metrics(recording)`` with a :class:`~mjswarm.io.record.Recording`,
    or as ``compute_metrics(arrays, meta)`` with its arrays and parsed ``meta``.

    Args:
        recording: the recording, or its arrays (see :mod:`mjswarm.io.record`).
        meta: the parsed ``meta`` (only with arrays).
        settle_time: slot-error statistics use samples after this time [s].

    Returns:
        A JSON-ready mapping (non-finite numbers stay floats here; :func:`write_metrics`
        writes them as null); ``success`` is the verdict. Its keys: ``duration`` [s],
        ``drones``; ``slot_error`` (``per_follower`` RMS and max after ``settle_time``,
        ``rms`` and ``max`` of the worst follower, a thinned ``series``);
        ``formation_bound`` (``applies``: the mission flies a path of
        :data:`FORMATION_PATHS` with followers; ``rms`` and ``max``, the bounds
        :data:`FORMATION_RMS` = 0.5 m and :data:`FORMATION_MAX` = 1.0 m; ``ok``: the
        worst follower's RMS and max after ``settle_time`` are within them, None where
        it does not apply or no sample is that late); ``attitude_settling`` (per
        follower, [roll, pitch, yaw] settling times [s] against the attitude the
        reference acceleration asks for); ``min_inter_agent_distance`` [m] (body
        origins; None for one drone); ``drone_radius``; ``clearance`` (``source`` and
        ``range`` of the clearances, see :func:`clearances`); ``min_clearance`` [m]
        (exact, surface to surface; None without obstacles, ``inf`` when none came
        within the range); ``min_floor_clearance`` [m] (None when not known);
        ``collisions`` (events: rising edges, drone-obstacle, drone-drone and
        drone-floor, each by distance and by contact, and ``total``, the larger count
        of each kind summed); ``crashes`` (``{"drone", "time", "reason"}`` per crashed
        drone, see :func:`crashes`); ``leader_to_target_final`` [m];
        ``final_position_error`` and its follower ``_max`` [m]; ``last_obstacle_time``
        (last sample with a clearance under 5 m, :data:`NEAR_CLEARANCE`, or under the
        clearance range if that is shorter) and ``time_to_reform`` [s] (from then until
        every follower stays within 0.5 m of its slot to the end);
        ``path_length_ratio`` (flown over straight-line distance); ``stuck`` and
        ``stuck_drones`` (slower than 0.1 m/s for 3 s or more while over 2 m from its
        goal); ``success`` and ``failure_reasons``: ``collision`` (any collision event,
        the floor included), ``crash`` (any crash, whatever its reason), ``drones too
        close`` (body origins within twice the drone radius), ``leader not at target``
        and ``follower not at expected position`` (over 1 m at the end), ``formation
        bound exceeded`` and ``stuck``.
    """
    arrays, meta = _split(recording, meta)
    scene = _SceneOf(arrays)
    time = np.asarray(arrays["time"])
    pos = np.asarray(arrays["pos"])
    vel = np.asarray(arrays["vel"])
    t_count, n, _ = pos.shape
    leader = int(meta["leader_index"])
    offsets = np.asarray(meta["formation_offsets"], dtype=np.float64)
    r_drone = float(arrays["drone_radius"])
    ref_yaw = np.asarray(arrays["ref_yaw"])
    yaw = formation_yaw(arrays, leader)
    dt = float(np.median(np.diff(time))) if t_count > 1 else 0.0

    out: dict[str, Any] = {"duration": float(time[-1] - time[0]) if t_count else 0.0}
    out["drones"] = n

    # ---- formation
    slots = slot_positions(pos, yaw, offsets, leader)
    slot_err = np.linalg.norm(pos - slots, axis=-1)  # (T, N)
    followers = [i for i in range(n) if i != leader]
    after = time >= time[0] + settle_time
    per = []
    for i in followers:
        e = slot_err[after, i] if after.any() else np.array([np.nan])
        per.append(
            {
                "drone": meta["drone_names"][i],
                "rms": float(np.sqrt(np.mean(e**2))),
                "max": float(np.max(e)),
            }
        )
    out["slot_error"] = {
        "settle_time": settle_time,
        "per_follower": per,
        "rms": max((p["rms"] for p in per), default=0.0),
        "max": max((p["max"] for p in per), default=0.0),
        "series": _series(time, slot_err, followers, meta["drone_names"]),
    }
    path = meta.get("leader_path")
    if path is None and scene.present:
        path = scene.build()[1].leader.path
    applies = path in FORMATION_PATHS and bool(followers)
    bound_ok: bool | None = None
    if applies and after.any():
        worst_rms, worst_max = out["slot_error"]["rms"], out["slot_error"]["max"]
        bound_ok = bool(worst_rms <= FORMATION_RMS and worst_max <= FORMATION_MAX)
    out["formation_bound"] = {
        "applies": applies,
        "rms": FORMATION_RMS,
        "max": FORMATION_MAX,
        "ok": bound_ok,
    }
    # attitude against the attitude the reference acceleration implies, on the rows that
    # have references (not the final row)
    euler = quat_to_euler(np.asarray(arrays["quat"]))
    ff = feedforward_attitude(np.asarray(arrays["ref_acc"]), ref_yaw)
    att_err = np.rad2deg(wrap_angle(euler - ff))  # (T, N, 3)
    has_ref = np.isfinite(att_err).all(axis=(1, 2))
    if has_ref.any():
        settle = settling_times(time[has_ref], att_err[has_ref], ATTITUDE_TOLERANCE_DEG)
    else:
        settle = np.full((n, 3), np.inf)  # (N, 3)
    out["attitude_settling"] = {
        "tolerance_deg": ATTITUDE_TOLERANCE_DEG,
        "per_follower": {meta["drone_names"][i]: [float(x) for x in settle[i]] for i in followers},
        "max": [float(settle[followers, k].max()) if followers else 0.0 for k in range(3)],
    }
    inter = _pairwise_min(pos)
    out["min_inter_agent_distance"] = float(inter.min()) if n > 1 else None
    out["drone_radius"] = r_drone

    # ---- obstacles and the floor
    clear = _clearances(arrays, meta, scene)
    out["clearance"] = {"source": clear.source, "range": clear.range}
    contact_o = np.asarray(arrays["contact_obstacle"])
    contact_d = np.asarray(arrays["contact_drone"])
    contact_f = np.asarray(arrays["contact_floor"]) if "contact_floor" in arrays else None
    if clear.obstacle is not None:
        min_clear = clear.obstacle  # (T, N)
        out["min_clearance"] = float(min_clear.min())
        dist_hits = _count_events(min_clear < 0.0)
        near = (min_clear < min(NEAR_CLEARANCE, clear.range)).any(axis=1)
        last_near = float(time[np.nonzero(near)[0][-1]]) if near.any() else None
    else:
        out["min_clearance"] = None
        dist_hits = 0
        last_near = None
    if clear.floor is not None:
        out["min_floor_clearance"] = float(clear.floor.min())
        floor_hits = _count_events(clear.floor < 0.0)
    else:
        out["min_floor_clearance"] = None
        floor_hits = 0
    drone_hits = _count_events(_pair_close(pos, 2.0 * r_drone))
    col = {
        "drone_obstacle_by_distance": dist_hits,
        "drone_obstacle_by_contact": _count_events(contact_o),
        "drone_drone_by_distance": drone_hits,
        # a contact between two drones marks both of them: two marked rising edges, one event
        "drone_drone_by_contact": (_count_events(contact_d) + 1) // 2,
        "drone_floor_by_distance": floor_hits,
        "drone_floor_by_contact": _count_events(contact_f) if contact_f is not None else 0,
    }
    col["total"] = int(
        max(dist_hits, col["drone_obstacle_by_contact"])
        + max(drone_hits, col["drone_drone_by_contact"])
        + max(floor_hits, col["drone_floor_by_contact"])
    )
    out["collisions"] = col
    out["crashes"] = crashes(arrays, meta)

    # ---- goals
    target = np.asarray(arrays["target_pos"])
    has_target = bool(np.all(np.isfinite(target[-1])))
    out["leader_to_target_final"] = (
        float(np.linalg.norm(pos[-1, leader] - target[-1])) if has_target else None
    )
    expected = meta.get("expected_final_pos")
    if expected is not None:
        exp = np.asarray(expected, dtype=np.float64)
        dev = np.linalg.norm(pos[-1] - exp, axis=1)
        out["final_position_error"] = {meta["drone_names"][i]: float(dev[i]) for i in range(n)}
        out["final_position_error_max"] = (
            float(max(dev[i] for i in followers)) if followers else 0.0
        )
    else:
        out["final_position_error"] = None
        out["final_position_error_max"] = None

    # re-forming after the last obstacle encounter
    if last_near is not None and followers:
        ok = (slot_err[:, followers] < REFORM_TOLERANCE).all(axis=1) & (time >= last_near)
        stays = np.flip(np.logical_and.accumulate(np.flip(ok)))
        idx = np.nonzero(stays)[0]
        out["time_to_reform"] = float(time[idx[0]] - last_near) if idx.size else None
        out["last_obstacle_time"] = last_near
    else:
        out["time_to_reform"] = None
        out["last_obstacle_time"] = last_near

    # path length ratio
    steps = (
        np.linalg.norm(np.diff(pos, axis=0), axis=-1).sum(axis=0) if t_count > 1 else np.zeros(n)
    )
    direct = np.linalg.norm(pos[-1] - pos[0], axis=1)
    ratio = np.where(direct > 1e-6, steps / np.maximum(direct, 1e-6), np.nan)
    out["path_length_ratio"] = {
        "mean": float(np.nanmean(ratio)) if np.isfinite(ratio).any() else None,
        "max": float(np.nanmax(ratio)) if np.isfinite(ratio).any() else None,
    }

    # stuck: slow for more than STUCK_TIME while far from the goal
    goal = slots.copy()
    if has_target:
        goal[:, leader] = target
    far = np.linalg.norm(pos - goal, axis=-1) > STUCK_DISTANCE
    slow = np.linalg.norm(vel, axis=-1) < STUCK_SPEED
    # samples spanning STUCK_TIME (the tolerance keeps 3 s / 0.01 s at 300 intervals)
    need = int(np.ceil(STUCK_TIME / dt - 1e-6)) + 1 if dt > 0 else t_count + 1
    stuck = _runs_longer(slow & far, need)
    out["stuck"] = bool(stuck.any())
    out["stuck_drones"] = [meta["drone_names"][i] for i in np.nonzero(stuck)[0]]

    # verdict
    reasons = []
    if col["total"]:
        reasons.append("collision")
    if out["crashes"]:
        reasons.append("crash")
    if n > 1 and out["min_inter_agent_distance"] <= 2.0 * r_drone:
        reasons.append("drones too close")
    if has_target and out["leader_to_target_final"] > GOAL_TOLERANCE:
        reasons.append("leader not at target")
    if (
        out["final_position_error_max"] is not None
        and out["final_position_error_max"] > GOAL_TOLERANCE
    ):
        reasons.append("follower not at expected position")
    if bound_ok is False:
        reasons.append("formation bound exceeded")
    if out["stuck"]:
        reasons.append("stuck")
    out["success"] = not reasons
    out["failure_reasons"] = reasons
    return out


def _series(
    time: np.ndarray, values: np.ndarray, columns: list[int], names: list[str], hz: float = 10.0
) -> dict[str, list[float]]:
    """Columns of ``values`` ``(T, N)`` over time, thinned to about ``hz`` samples per second."""
    dt = float(np.median(np.diff(time))) if time.size > 1 else 1.0
    every = max(1, int(round(1.0 / (hz * dt))))
    keep = slice(0, None, every)
    out = {"time": [round(float(t), 6) for t in time[keep]]}
    for i in columns:
        out[names[i]] = [round(float(v), 6) for v in values[keep, i]]
    return out


def _count_events(mask: np.ndarray) -> int:
    """Number of rising edges (separate contact events) in a ``(T, ...)`` boolean mask."""
    m = np.asarray(mask, dtype=bool).reshape(mask.shape[0], -1)
    if m.size == 0:
        return 0
    rising = m[1:] & ~m[:-1]
    return int(m[0].sum() + rising.sum())


def _pair_close(pos: np.ndarray, limit: float) -> np.ndarray:
    """``(T, P)`` whether each drone pair is closer than ``limit`` [m]."""
    t, n, _ = pos.shape
    if n < 2:
        return np.zeros((t, 0), dtype=bool)
    i, j = np.triu_indices(n, 1)
    out = np.zeros((t, i.size), dtype=bool)
    for start in range(0, i.size, 4096):
        a, b = i[start : start + 4096], j[start : start + 4096]
        out[:, start : start + 4096] = np.linalg.norm(pos[:, a] - pos[:, b], axis=-1) < limit
    return out


def json_ready(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (strict JSON).

    NumPy scalars become Python numbers; mappings, lists and tuples are walked.
    """
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, Mapping):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    return value


def metrics_json(metrics: Mapping[str, Any]) -> str:
    """The metrics as indented, key-sorted strict JSON: ``null`` for every non-finite number.

    (A clearance beyond the query range, a settling time never reached, a statistic with
    no samples: ``inf`` and ``nan`` in the mapping, ``null`` here; never ``Infinity`` or
    ``NaN``, which are not JSON.)
    """
    return json.dumps(json_ready(metrics), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_metrics(metrics: Mapping[str, Any], path: str | Path) -> None:
    """Write :func:`metrics_json` of ``metrics`` to ``path``, atomically."""
    text = metrics_json(metrics)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
