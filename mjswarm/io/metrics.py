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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mjswarm.io.atomic import atomic_path
from mjswarm.io.measures import (
    algebraic_connectivity,
    bottleneck_range,
    components,
    count_stops,
    hausdorff_formation,
    jerk_integral,
    laplacian_distance,
    order,
    path_length,
    procrustes_disparity,
    rotor_energy,
    sample_interval,
    snap_integral,
    time_below,
    time_to_goal,
)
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
END_WINDOW = 5.0  # [s] the run's last seconds, over which the slot error at the end is taken
ATTITUDE_TOLERANCE_DEG = 2.0  # [deg] attitude error that counts as settled
NEAR_CLEARANCE = 5.0  # [m] an obstacle closer than this is an encounter (re-forming)
#: The formation bound of a path mission: slot error RMS and max after the settle time [m].
FORMATION_RMS = 0.5
FORMATION_MAX = 1.0
#: Leader paths whose verdict includes the formation bound (``meta["leader_path"]``).
FORMATION_PATHS = ("s_path", "spiral")
#: Defaults of the standard measures (:mod:`mjswarm.io.measures`, docs/metrics.md).
#: [m] surface to surface: nearer counts as time in danger (EGO-Swarm's swarm clearance)
DANGER_DISTANCE = 0.5
STOP_SPEED = STUCK_SPEED  # [m/s] a moving drone slower than this has stopped
MOVE_SPEED = 0.2  # [m/s] a stopped drone this fast moves again; slower drones have no heading
#: [Hz] the shape and graph measures are taken on rows this far apart (and the last row)
GRAPH_HZ = 10.0
#: the default link range over the shortest that connects the designed formation [1]
LINK_SLACK = 1.2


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


def _pair_scan(pos: np.ndarray, within: float) -> tuple[np.ndarray, ...]:
    """Centre distances of every drone pair, scanned in bounded memory.

    Returns:
        ``(best, sample, first, second, dist)``: ``best`` ``(T,)`` the smallest centre
        distance at each sample (inf for N = 1) [m]; the other four ``(K,)`` list every
        sample and pair (``first < second``) whose centres are closer than ``within``, with
        that distance [m].
    """
    t, n, _ = pos.shape
    best = np.full(t, np.inf)
    found: list[tuple[np.ndarray, ...]] = []
    if n < 2:
        empty = np.zeros(0, dtype=np.intp)
        return best, empty, empty, empty, np.zeros(0)
    i, j = np.triu_indices(n, 1)
    chunk = max(1, min(4096, 2**22 // (3 * max(t, 1))))  # pairs per pass
    for start in range(0, i.size, chunk):
        a, b = i[start : start + chunk], j[start : start + chunk]
        d = np.linalg.norm(pos[:, a] - pos[:, b], axis=-1)  # (T, chunk)
        best = np.minimum(best, d.min(axis=1))
        k, p = np.nonzero(d < within)
        found.append((k, a[p], b[p], d[k, p]))
    sample, first, second, dist = (np.concatenate(c) for c in zip(*found, strict=True))
    return best, sample, first, second, dist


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


# ---------------------------------------------------------- drone-drone pairs
@dataclass(frozen=True)
class DronePairs:
    """Surface distances between drones that came near each other (a sparse list).

    Attributes:
        sample: ``(K,)`` the row of each entry.
        first, second: ``(K,)`` the two drones (``first < second``).
        dist: ``(K,)`` signed distance between their collision geometries [m]
            (negative: they overlap).
        reach: pairs farther apart than this are not listed [m].
        source: ``"exact"`` (MuJoCo's ``mj_geomDistance`` on the recording's scene, the
            shapes the crash monitor watches) or ``"spheres"`` (``|p_i - p_j| - 2 r``, a
            file without a scene: each drone the sphere of its collision radius).
    """

    sample: np.ndarray
    first: np.ndarray
    second: np.ndarray
    dist: np.ndarray
    reach: float
    source: str

    def nearest(self, t_count: int, n: int) -> np.ndarray:
        """``(T, N)`` each drone's distance to its nearest other drone (inf beyond reach) [m]."""
        out = np.full((t_count, n), np.inf)
        np.minimum.at(out, (self.sample, self.first), self.dist)
        np.minimum.at(out, (self.sample, self.second), self.dist)
        return out

    def overlap_events(self) -> int:
        """Separate overlaps: runs of consecutive rows in which one pair overlaps, summed."""
        hit = self.dist < 0.0
        if not hit.any():
            return 0
        pair = self.first[hit] * (int(self.second.max()) + 1) + self.second[hit]
        row = self.sample[hit]
        by = np.lexsort((row, pair))
        pair, row = pair[by], row[by]
        starts = np.ones(pair.shape[0], dtype=bool)
        starts[1:] = (pair[1:] != pair[:-1]) | (row[1:] != row[:-1] + 1)
        return int(starts.sum())


def drone_pairs(
    recording: Recording | Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    reach: float = DANGER_DISTANCE,
) -> DronePairs:
    """Distances between the drones' collision geometries wherever two came within ``reach``.

    With a scene (``scene_xml``): the recorded poses are put into the rebuilt model and
    MuJoCo measures each pair whose bounding spheres come within ``reach`` of each other
    (``mj_geomDistance``, exact on the rotor-disc cylinders: what the crash monitor's
    contacts and end-of-tick overlaps see). Without one (arrays made by hand): each drone
    is the sphere of ``drone_radius``.

    Raises:
        SceneError: the recording's ``scene_xml`` is not a valid scene.
        RecordingError: its drones are not the recorded ones.
    """
    arrays, meta = _split(recording, meta)
    return _drone_pairs(arrays, _SceneOf(arrays), reach)[0]


def _drone_pairs(
    arrays: Mapping[str, np.ndarray], scene: _SceneOf, reach: float
) -> tuple[DronePairs, np.ndarray]:
    """The pairs, and ``(T,)`` the least centre distance at each sample [m] (one scan)."""
    import mujoco

    pos = np.asarray(arrays["pos"], dtype=np.float64)
    n = pos.shape[1]
    r_drone = float(arrays["drone_radius"])
    if not scene.present or n < 2:
        best, k, i, j, d = _pair_scan(pos, 2.0 * r_drone + reach)
        return DronePairs(k, i, j, d - 2.0 * r_drone, reach, "spheres"), best
    model, mission = scene.build()
    if mission.drones.n != n:
        from mjswarm.errors import RecordingError

        raise RecordingError(f"scene_xml has {mission.drones.n} drones, the recorded arrays {n}")
    geom = mujoco.mjtObj.mjOBJ_GEOM
    names = mission.drones.names
    geoms = np.array([mujoco.mj_name2id(model, geom, f"{d}/collision") for d in names])
    bound = np.asarray(model.geom_rbound[geoms], dtype=np.float64)  # bounding spheres [m]
    best, k, i, j, d = _pair_scan(pos, 2.0 * float(bound.max()) + reach)
    near = np.flatnonzero(d < bound[i] + bound[j] + reach)
    near = near[np.argsort(k[near], kind="stable")]  # by row: one pose per row
    k, i, j = k[near], i[near], j[near]
    quat = np.asarray(arrays["quat"], dtype=np.float64)
    data = mujoco.MjData(model)
    drones = data.qpos[: 7 * n].reshape(n, 7)
    dist = np.empty(k.shape[0])
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]]) if k.size else np.zeros(0, int)
    stops = np.r_[starts[1:], k.size].astype(int) if k.size else starts
    for start, stop in zip(starts, stops, strict=True):  # the pairs of one row at a time
        drones[:, 0:3] = pos[k[start]]
        drones[:, 3:7] = quat[k[start]]
        mujoco.mj_kinematics(model, data)
        for e in range(start, stop):
            dist[e] = mujoco.mj_geomDistance(model, data, geoms[i[e]], geoms[j[e]], reach, None)
    keep = dist < reach
    return DronePairs(k[keep], i[keep], j[keep], dist[keep], reach, "exact"), best


# ------------------------------------------------------------------ metrics
def compute_metrics(
    recording: Recording | Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    settle_time: float = SETTLE_TIME,
    link_range: float | None = None,
) -> dict[str, Any]:
    """Formation and mission metrics of a recording, and its verdict.

    Called as ``compute_metrics(recording)`` with a :class:`~mjswarm.io.record.Recording`,
    or as ``compute_metrics(arrays, meta)`` with its arrays and parsed ``meta``.

    Args:
        recording: the recording, or its arrays (see :mod:`mjswarm.io.record`).
        meta: the parsed ``meta`` (only with arrays).
        settle_time: slot-error statistics use samples after this time [s].
        link_range: the reach of a link of the swarm's proximity graph (``swarm``) [m];
            None: the shortest at which the formation as designed is connected
            (:func:`~mjswarm.io.measures.bottleneck_range` of its offsets), times
            :data:`LINK_SLACK`.

    Returns:
        A JSON-ready mapping (non-finite numbers stay floats here; :func:`write_metrics`
        writes them as null); ``success`` is the verdict. Its keys: ``duration`` [s],
        ``drones``; ``slot_error`` (``per_follower`` RMS and max after ``settle_time``,
        ``rms`` and ``max`` of the worst follower; ``end``, the worst follower's RMS over
        the run's last ``end_window`` seconds, :data:`END_WINDOW` = 5 s, the formation as
        the run leaves it; a thinned ``series``);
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
        of each kind summed; drone-drone by distance from :func:`drone_pairs`, the
        exact shapes); ``collided`` (each drone in any of those events, by name: the
        time of its first [s]); ``crashes`` (``{"drone", "time", "reason"}`` per crashed
        drone, see :func:`crashes`); ``leader_to_target_final`` [m];
        ``final_position_error`` and its follower ``_max`` [m] (from the mission's
        expected end positions; without them, where the planner flies the followers to
        their slots, ``meta["followers_to_slots"]``, from each drone's slot at the end,
        the one it took where the followers took each other's, ``meta["slot_assignments"]``;
        else None); ``last_obstacle_time``
        (last sample with a clearance under 5 m, :data:`NEAR_CLEARANCE`, or under the
        clearance range if that is shorter) and ``time_to_reform`` [s] (from then until
        every follower stays within 0.5 m of its slot to the end);
        ``path_length_ratio`` (flown over straight-line distance); ``stuck`` and
        ``stuck_drones`` (slower than 0.1 m/s for 3 s or more while over 2 m from its
        goal); ``success`` and ``failure_reasons``: ``collision`` (any collision event,
        the floor included), ``crash`` (any crash, whatever its reason), ``drones too
        close`` (body origins within twice the drone radius), ``leader not at target``
        and ``follower not at expected position`` (over 1 m at the end), ``formation
        bound exceeded`` and ``stuck``. The field's standard measures (docs/metrics.md,
        :mod:`mjswarm.io.measures`): ``jerk_integral``, ``snap_integral``,
        ``rotor_energy``, ``rotor_power``, ``stops``, ``path_length``, ``time_to_goal``,
        ``danger_time``, ``min_drone_clearance``, ``formation_shape`` and ``swarm``.
        Where the recording holds the network's record (``net_*``): ``network``, see
        :func:`network_summary`.

        Failures and elections (the recording's mission's ``network.events`` and
        ``leader_loss``, :class:`Leadership`): a drone that failed leaves the formation's
        measures from its failure on (slot errors, final errors, re-forming, stuck, time to
        goal, shape and graph measures), its crashes and collisions still count; under
        ``elect`` the elected drone leads from the failure of the leader before it: the
        leader to the target is its distance, the others' slots are about it (the
        offsets less its own), and every expected end moves by the mission leader's minus
        its own. A file without its scene is judged about the mission's leader.
    """
    arrays, meta = _split(recording, meta)
    scene = _SceneOf(arrays)
    leads = Leadership.of(scene.build()[1]) if scene.present else None
    run = _Run.of(arrays, meta, leads)
    out: dict[str, Any] = {"duration": float(run.time[-1] - run.time[0]) if run.t_count else 0.0}
    out["drones"] = run.n

    out["slot_error"] = _slot_error(run, settle_time)
    path = meta.get("leader_path")
    if path is None and scene.present:
        path = scene.build()[1].leader.path
    out["formation_bound"] = _formation_bound(run, out["slot_error"], path, settle_time)
    out["attitude_settling"] = _attitude_settling(run, arrays)
    pairs, inter = _drone_pairs(arrays, scene, DANGER_DISTANCE)
    out["min_inter_agent_distance"] = float(inter.min()) if run.n > 1 else None
    out["drone_radius"] = run.r_drone

    clear = _clearances(arrays, meta, scene)
    out["clearance"] = {"source": clear.source, "range": clear.range}
    out["min_clearance"] = None if clear.obstacle is None else float(clear.obstacle.min())
    out["min_floor_clearance"] = None if clear.floor is None else float(clear.floor.min())
    out["collisions"] = _collisions(arrays, clear, pairs)
    out["collided"] = _collided(arrays, run, clear, pairs)
    out["crashes"] = crashes(arrays, meta)

    target = np.asarray(arrays["target_pos"], dtype=np.float64)
    has_target = bool(np.all(np.isfinite(target[-1])))
    out["leader_to_target_final"] = (
        float(np.linalg.norm(run.pos[-1, run.leader] - target[-1])) if has_target else None
    )
    out["final_position_error"], out["final_position_error_max"] = _final_errors(run, meta)
    last_near = _last_encounter(run.time, clear)
    out["time_to_reform"] = _time_to_reform(run, last_near)
    out["last_obstacle_time"] = last_near
    out["path_length_ratio"] = _path_length_ratio(run.pos)
    stuck = _stuck(run, target if has_target else None)
    out["stuck"] = bool(stuck.any())
    out["stuck_drones"] = [run.names[i] for i in np.flatnonzero(stuck)]

    out.update(_standard(run, arrays, meta, scene, clear, pairs, settle_time, link_range))
    if "net_time" in arrays:
        out["network"] = network_summary(arrays, run.names, window=meta.get("network_window"))
    out["failure_reasons"] = verdict(out, has_target=has_target)
    out["success"] = not out["failure_reasons"]
    return out


def network_summary(
    arrays: Mapping[str, np.ndarray], names: Sequence[str], *, window: float | None = None
) -> dict[str, Any]:
    """What happened on the network, from a recording's ``net_*`` columns.

    Returns:
        ``delivery_ratio`` (delivered over sent, every link together; None where nothing
        was sent); ``worst_link`` (``receiver``, ``sender``, ``ratio``, ``attempts`` of the
        link with the lowest ratio among those that carried messages; None if none);
        ``age`` (``median`` and ``p95`` [s] of the message ages of the samples on the links
        in force, :func:`~mjswarm.network.log.age_quantiles`; ``max`` [s], the largest
        over every exchange); ``lambda2`` (``min``, ``median``, ``final`` of the delivering
        graph's algebraic connectivity over the samples); ``samples``; ``window`` [s].
    """
    from mjswarm.network.log import age_quantiles, delivery_ratio

    overall, per_link = delivery_ratio(arrays["net_attempts"], arrays["net_delivered"])
    attempts = np.asarray(arrays["net_attempts"])
    worst = None
    if np.isfinite(per_link).any():
        i, j = np.unravel_index(np.nanargmin(per_link), per_link.shape)
        worst = {
            "receiver": names[int(i)],
            "sender": names[int(j)],
            "ratio": float(per_link[i, j]),
            "attempts": int(attempts[i, j]),
        }
    median, p95 = age_quantiles(arrays["net_age"])
    top = np.asarray(arrays["net_age_max"], dtype=np.float64)
    lam = np.asarray(arrays["net_lambda2"], dtype=np.float64)

    def number(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    return {
        "delivery_ratio": number(overall),
        "worst_link": worst,
        "age": {
            "median": number(median),
            "p95": number(p95),
            "max": float(np.nanmax(top)) if np.isfinite(top).any() else None,
        },
        "lambda2": {
            "min": float(lam.min()) if lam.size else None,
            "median": float(np.median(lam)) if lam.size else None,
            "final": float(lam[-1]) if lam.size else None,
        },
        "samples": int(lam.size),
        "window": None if window is None else float(window),
    }


@dataclass(frozen=True)
class _Run:
    """The parts of a recording every metric reads, parsed once (SI units)."""

    time: np.ndarray  # (T,) [s]
    pos: np.ndarray  # (T, N, 3) [m]
    vel: np.ndarray  # (T, N, 3) [m/s]
    names: list[str]
    leader: int
    followers: list[int]
    offsets: np.ndarray  # (N, 3) slots in the leader's yaw frame [m]
    slots: np.ndarray  # (T, N, 3) [m]
    slot_err: np.ndarray  # (T, N) [m]
    r_drone: float  # [m]
    dt: float  # [s]
    leaders: np.ndarray  # (T,) the leader of each row (another after an election)
    failed: np.ndarray  # (T, N) bool: the drone had failed (a network ``fail`` event)

    @property
    def judged(self) -> np.ndarray:
        """``(T, N)`` bool: the drone is a follower of that row (not its leader, not failed)."""
        return ~self.failed & (np.arange(self.n)[None, :] != self.leaders[:, None])

    @property
    def t_count(self) -> int:
        return int(self.time.shape[0])

    @property
    def n(self) -> int:
        return int(self.pos.shape[1])

    @classmethod
    def of(
        cls,
        arrays: Mapping[str, np.ndarray],
        meta: Mapping[str, Any],
        leads: Leadership | None = None,
    ) -> _Run:
        """The run of ``arrays`` and ``meta``; ``leads`` who led and who failed when (None:
        the mission's leader throughout, nothing failed)."""
        time = np.asarray(arrays["time"])
        pos = np.asarray(arrays["pos"])
        n = pos.shape[1]
        first = int(meta["leader_index"])
        offsets = np.asarray(meta["formation_offsets"], dtype=np.float64)
        if leads is None:
            leaders = np.full(time.shape, first, dtype=np.intp)
            failed = np.zeros((time.size, n), dtype=bool)
        else:
            leaders, failed = leads.rows(time, n)
        slots = np.empty_like(pos)
        for lead, rows in _segments(leaders):
            # an elected leader's slots: the formation's offsets less its own
            off = offsets if lead == first else offsets - offsets[lead]
            yaw = formation_yaw(arrays, lead)[rows]
            slots[rows] = slot_positions(pos[rows], yaw, off, lead)
        own = slots.copy() if meta.get("slot_assignments") else slots
        for since, slot_of in meta.get("slot_assignments") or ():
            # from ``since`` on, drone i flies to drone slot_of[i]'s slot (each change
            # overwrites the rows from its time on)
            rows = time >= since
            slots[rows] = own[rows][:, np.asarray(slot_of, dtype=np.intp)]
        slot_err = np.linalg.norm(pos - slots, axis=-1)
        ever = ~failed & (np.arange(n)[None, :] != leaders[:, None])
        last = int(leaders[-1]) if leaders.size else first
        return cls(
            time=time,
            pos=pos,
            vel=np.asarray(arrays["vel"]),
            names=list(meta["drone_names"]),
            leader=last,
            followers=[i for i in range(n) if ever[:, i].any() or not time.size and i != first],
            offsets=offsets,
            slots=slots,
            slot_err=slot_err,
            r_drone=float(arrays["drone_radius"]),
            dt=sample_interval(time),
            leaders=leaders,
            failed=failed,
        )


def _segments(leaders: np.ndarray) -> list[tuple[int, slice]]:
    """``(leader, rows)`` of each run of rows with one leader, in order."""
    if not leaders.size:
        return []
    cuts = np.flatnonzero(np.diff(leaders)) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, leaders.size]
    return [(int(leaders[a]), slice(int(a), int(b))) for a, b in zip(starts, ends, strict=True)]


@dataclass(frozen=True)
class Leadership:
    """Who leads the formation when, and which drones failed when (a mission's network
    ``fail`` events and its ``leader_loss`` policy; docs/network.md, "Leader loss").

    Attributes:
        leader: the mission's leader.
        failures: ``((time [s], drone), ...)`` each ``fail`` event.
        elections: ``((time [s], new leader), ...)``: from each failure of the leader in
            force under ``leader_loss.policy: elect``, the drone elected (the lowest-index
            other drone still in the swarm when the followers notice, ``timeout`` later).
    """

    leader: int
    failures: tuple[tuple[float, int], ...] = ()
    elections: tuple[tuple[float, int], ...] = ()

    @classmethod
    def of(cls, mission: Mission) -> Leadership:
        """The leadership of ``mission`` as its network says."""
        from mjswarm.network.graphs import Membership

        net = mission.network
        n = mission.drones.n
        lead = int(mission.drones.leader)
        fails = sorted((float(e.time), int(e.drone)) for e in net.events if e.kind == "fail")
        elections: list[tuple[float, int]] = []
        if net.leader_loss.policy == "elect":
            members = Membership(n, net.events)
            for t, drone in fails:
                if drone != lead:
                    continue
                noticed = t + net.leader_loss.timeout
                live = members.active(noticed)
                live[lead] = False
                if not live.any():
                    break
                lead = int(np.flatnonzero(live)[0])
                elections.append((t, lead))
        return cls(leader=int(mission.drones.leader), failures=tuple(fails),
                   elections=tuple(elections))  # fmt: skip

    def rows(self, time: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(T,)`` the leader of each row at ``time`` ``(T,)`` [s] (an elected one from the
        failure it follows on) and ``(T, N)`` bool the drones failed by then."""
        leaders = np.full(time.shape, self.leader, dtype=np.intp)
        for t, new in self.elections:
            leaders[time >= t] = new
        failed = np.zeros((time.size, n), dtype=bool)
        for t, drone in self.failures:
            failed[time >= t, drone] = True
        return leaders, failed


def _slot_error(run: _Run, settle_time: float) -> dict[str, Any]:
    """Each follower's slot-error RMS and max after ``settle_time`` [m], the worst, a series."""
    after = run.time >= run.time[0] + settle_time
    judged = run.judged
    per: list[dict[str, Any]] = []
    for i in run.followers:
        e = run.slot_err[after & judged[:, i], i] if after.any() else np.array([np.nan])
        if not e.size:  # a follower only before the settle time (elected, or failed, since)
            continue
        per.append(
            {"drone": run.names[i], "rms": float(np.sqrt(np.mean(e**2))), "max": float(np.max(e))}
        )
    # the formation as the run leaves it: each follower's RMS over the last END_WINDOW
    last = run.time >= run.time[-1] - END_WINDOW if run.t_count else after
    ends = (run.slot_err[last & judged[:, i], i] for i in run.followers)
    end = [float(np.sqrt(np.mean(e**2))) for e in ends if e.size]
    return {
        "settle_time": settle_time,
        "per_follower": per,
        "rms": max((p["rms"] for p in per), default=0.0),
        "max": max((p["max"] for p in per), default=0.0),
        "end_window": END_WINDOW,
        "end": max(end, default=0.0),
        "series": _series(
            run.time, np.where(judged, run.slot_err, np.nan), run.followers, run.names
        ),
    }


def _formation_bound(
    run: _Run, slot: Mapping[str, Any], path: Any, settle_time: float
) -> dict[str, Any]:
    """Whether the worst follower kept within the formation bound (path missions only)."""
    applies = path in FORMATION_PATHS and bool(run.followers)
    ok: bool | None = None
    if applies and (run.time >= run.time[0] + settle_time).any():
        ok = bool(slot["rms"] <= FORMATION_RMS and slot["max"] <= FORMATION_MAX)
    return {"applies": applies, "rms": FORMATION_RMS, "max": FORMATION_MAX, "ok": ok}


def _attitude_settling(run: _Run, arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Per follower, [roll, pitch, yaw] settling times [s] against the feed-forward attitude.

    On the rows that have references (not the final row).
    """
    euler = quat_to_euler(np.asarray(arrays["quat"]))
    ff = feedforward_attitude(np.asarray(arrays["ref_acc"]), np.asarray(arrays["ref_yaw"]))
    att_err = np.rad2deg(wrap_angle(euler - ff))  # (T, N, 3)
    has_ref = np.isfinite(att_err).all(axis=(1, 2))
    if has_ref.any():
        settle = settling_times(run.time[has_ref], att_err[has_ref], ATTITUDE_TOLERANCE_DEG)
    else:
        settle = np.full((run.n, 3), np.inf)  # (N, 3)
    f = run.followers
    return {
        "tolerance_deg": ATTITUDE_TOLERANCE_DEG,
        "per_follower": {run.names[i]: [float(x) for x in settle[i]] for i in f},
        "max": [float(settle[f, k].max()) if f else 0.0 for k in range(3)],
    }


def _collisions(
    arrays: Mapping[str, np.ndarray], clear: Clearances, pairs: DronePairs
) -> dict[str, int]:
    """Collision events of each kind, by distance and by contact, and their ``total``."""
    by_obstacle = _count_events(clear.obstacle < 0.0) if clear.obstacle is not None else 0
    by_floor = _count_events(clear.floor < 0.0) if clear.floor is not None else 0
    contact_f = arrays.get("contact_floor")
    col = {
        "drone_obstacle_by_distance": by_obstacle,
        "drone_obstacle_by_contact": _count_events(np.asarray(arrays["contact_obstacle"])),
        "drone_drone_by_distance": pairs.overlap_events(),
        # a contact between two drones marks both of them: two marked rising edges, one event
        "drone_drone_by_contact": (_count_events(np.asarray(arrays["contact_drone"])) + 1) // 2,
        "drone_floor_by_distance": by_floor,
        "drone_floor_by_contact": _count_events(np.asarray(contact_f))
        if contact_f is not None
        else 0,
    }
    col["total"] = int(
        max(by_obstacle, col["drone_obstacle_by_contact"])
        + max(col["drone_drone_by_distance"], col["drone_drone_by_contact"])
        + max(by_floor, col["drone_floor_by_contact"])
    )
    return col


def _collided(
    arrays: Mapping[str, np.ndarray], run: _Run, clear: Clearances, pairs: DronePairs
) -> dict[str, float]:
    """Each drone in a collision event of any kind (what :func:`_collisions` counts), by
    name: the time of its first one [s]."""
    hit = np.asarray(arrays["contact_obstacle"], dtype=bool) | np.asarray(
        arrays["contact_drone"], dtype=bool
    )
    if "contact_floor" in arrays:
        hit = hit | np.asarray(arrays["contact_floor"], dtype=bool)
    for part in (clear.obstacle, clear.floor):
        if part is not None:
            hit = hit | (part < 0.0)
    over = pairs.dist < 0.0
    hit[pairs.sample[over], pairs.first[over]] = True
    hit[pairs.sample[over], pairs.second[over]] = True
    return {
        run.names[i]: float(run.time[int(np.argmax(hit[:, i]))])
        for i in range(run.n)
        if hit[:, i].any()
    }


def _last_encounter(time: np.ndarray, clear: Clearances) -> float | None:
    """Last sample with an obstacle nearer than :data:`NEAR_CLEARANCE` (or the range) [s]."""
    if clear.obstacle is None:
        return None
    near = (clear.obstacle < min(NEAR_CLEARANCE, clear.range)).any(axis=1)
    return float(time[np.flatnonzero(near)[-1]]) if near.any() else None


def _final_errors(
    run: _Run, meta: Mapping[str, Any]
) -> tuple[dict[str, float] | None, float | None]:
    """Each drone's final distance to its expected position, and the worst follower's [m]."""
    expected = _expected_final(run, meta)
    if expected is None:
        return None, None
    dev = np.linalg.norm(run.pos[-1] - expected, axis=1)
    last = run.judged[-1]
    fol = [i for i in run.followers if last[i]]
    worst = float(max(dev[i] for i in fol)) if fol else 0.0
    return {run.names[i]: float(dev[i]) for i in range(run.n)}, worst


def _expected_final(run: _Run, meta: Mapping[str, Any]) -> np.ndarray | None:
    """``(N, 3)`` where each drone should end [m] (None: the mission does not say, and its
    planner flies no slots).

    The mission's ``expected_final_pos``; without them, where the planner flies the
    followers to their slots (``meta["followers_to_slots"]``), each drone's slot about
    the leader as the run ends (the leader's own is where it is; its target is judged
    apart). After an election the formation's shape is kept about the elected leader,
    which ends where the mission's leader was to: every expected end moves by the mission
    leader's minus the elected one's (the slots already are about the elected leader).
    """
    expected = meta.get("expected_final_pos")
    if expected is None:
        if meta.get("followers_to_slots") and run.t_count:
            slots: np.ndarray = run.slots[-1].copy()
            return slots
        return None
    out = np.array(expected, dtype=np.float64)
    first = int(meta["leader_index"])
    if run.t_count and run.leader != first:
        out = out + (out[first] - out[run.leader])
    return out


def _time_to_reform(run: _Run, last_near: float | None) -> float | None:
    """From the last encounter until every follower stays within :data:`REFORM_TOLERANCE` [s]."""
    if last_near is None or not run.followers:
        return None
    f = run.followers
    near = (run.slot_err[:, f] < REFORM_TOLERANCE) | ~run.judged[:, f]
    ok = near.all(axis=1) & (run.time >= last_near)
    idx = np.flatnonzero(np.flip(np.logical_and.accumulate(np.flip(ok))))
    return float(run.time[idx[0]] - last_near) if idx.size else None


def _path_length_ratio(pos: np.ndarray) -> dict[str, float | None]:
    """Mean and max over the drones of flown path over straight-line distance [1]."""
    direct = np.linalg.norm(pos[-1] - pos[0], axis=1)
    ratio = np.where(direct > 1e-6, path_length(pos) / np.maximum(direct, 1e-6), np.nan)
    some = bool(np.isfinite(ratio).any())
    return {
        "mean": float(np.nanmean(ratio)) if some else None,
        "max": float(np.nanmax(ratio)) if some else None,
    }


def _goals(run: _Run, target: np.ndarray | None) -> np.ndarray:
    """``(T, N, 3)`` where each drone is going: its slot, the leader the target (if any) [m]."""
    goal = run.slots.copy()
    if target is not None:
        rows = np.arange(run.t_count)
        goal[rows, run.leaders] = target
    return goal


def _stuck(run: _Run, target: np.ndarray | None) -> np.ndarray:
    """``(N,)`` slower than :data:`STUCK_SPEED` for :data:`STUCK_TIME` while far from its goal."""
    # a failed drone is out of the mission: it hovers or lies where it fell
    far = (np.linalg.norm(run.pos - _goals(run, target), axis=-1) > STUCK_DISTANCE) & ~run.failed
    slow = np.linalg.norm(run.vel, axis=-1) < STUCK_SPEED
    # samples spanning STUCK_TIME (the tolerance keeps 3 s / 0.01 s at 300 intervals)
    need = int(np.ceil(STUCK_TIME / run.dt - 1e-6)) + 1 if run.dt > 0 else run.t_count + 1
    return _runs_longer(slow & far, need)


def verdict(metrics: Mapping[str, Any], *, has_target: bool) -> list[str]:
    """Why a run failed (empty: it succeeded), from its metrics.

    Any collision event, any crash (whatever its reason), two body origins within twice
    the drone radius, the leader or a follower over :data:`GOAL_TOLERANCE` from where it
    should end, the formation bound exceeded, a drone stuck.
    """
    reasons = []
    if metrics["collisions"]["total"]:
        reasons.append("collision")
    if metrics["crashes"]:
        reasons.append("crash")
    inter = metrics["min_inter_agent_distance"]
    if inter is not None and inter <= 2.0 * metrics["drone_radius"]:
        reasons.append("drones too close")
    if has_target and metrics["leader_to_target_final"] > GOAL_TOLERANCE:
        reasons.append("leader not at target")
    worst = metrics["final_position_error_max"]
    if worst is not None and worst > GOAL_TOLERANCE:
        reasons.append("follower not at expected position")
    if metrics["formation_bound"]["ok"] is False:
        reasons.append("formation bound exceeded")
    if metrics["stuck"]:
        reasons.append("stuck")
    return reasons


def survivors_verdict(
    metrics: Mapping[str, Any], failed: Mapping[str, float], *, leader: str
) -> list[str]:
    """Why a run in which drones fail (a network ``fail`` event, docs/network.md) failed,
    judged on the drones that fly on (empty: it succeeded).

    A failed drone's own crash and collisions from its failure on (a ``falls: true`` drone
    drops to the floor) are expected; before it they count. The others are judged as
    :func:`verdict` judges every drone: any collision, any crash, two body origins within
    twice the drone radius; and, while the leader flies, the leader and the surviving
    followers over :data:`GOAL_TOLERANCE` from where they should end, or stuck. With the
    leader failed its target is no one's (the followers dead-reckon it and fly on, or do
    what ``leader_loss`` says): only the safety of the others is judged.

    Args:
        metrics: :func:`compute_metrics` of the run.
        failed: the failed drones' names and their failure times [s].
        leader: the name of the leader at the end: the mission's, or the drone elected in
            its place (``leader_loss.policy: elect``), whose target is then judged.
    """

    def expected(name: str, at: float) -> bool:
        return name in failed and at >= failed[name]

    reasons = []
    if any(not expected(name, t) for name, t in metrics["collided"].items()):
        reasons.append("collision")
    if any(not expected(c["drone"], c["time"]) for c in metrics["crashes"]):
        reasons.append("crash")
    inter = metrics["min_inter_agent_distance"]
    if inter is not None and inter <= 2.0 * metrics["drone_radius"]:
        reasons.append("drones too close")
    if leader in failed:
        return reasons
    to_target = metrics["leader_to_target_final"]
    if to_target is not None and to_target > GOAL_TOLERANCE:
        reasons.append("leader not at target")
    errors = metrics["final_position_error"] or {}
    if any(e > GOAL_TOLERANCE for n, e in errors.items() if n != leader and n not in failed):
        reasons.append("follower not at expected position")
    if any(n not in failed for n in metrics["stuck_drones"]):
        reasons.append("stuck")
    return reasons


# ------------------------------------------------------- the field's measures
def _summary(values: np.ndarray, names: list[str]) -> dict[str, Any]:
    """``{"per_drone": {name: value}, "mean", "max"}`` of ``(N,)`` values (NaN left out)."""
    some = bool(np.isfinite(values).any()) or bool(np.isinf(values).any())
    return {
        "per_drone": {name: float(v) for name, v in zip(names, values, strict=True)},
        "mean": float(np.nanmean(values)) if some else None,
        "max": float(np.nanmax(values)) if some else None,
    }


def _over_time(values: np.ndarray) -> dict[str, float | None]:
    """Mean, min and max of a ``(T,)`` series over its finite samples."""
    v = values[np.isfinite(values)]
    if not v.size:
        return {"mean": None, "min": None, "max": None}
    return {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}


def _rotor_energy(
    run: _Run, arrays: Mapping[str, np.ndarray], scene: _SceneOf
) -> tuple[np.ndarray | None, str]:
    """``(N,)`` rotor energy [J] (airframes' ``c_d`` from the scene; None without one).

    Also which speeds it used: the rotors' actual ones where recorded, else the commanded.
    """
    if not scene.present:
        return None, ""
    from mjswarm.vehicle.airframe import Airframe

    model, mission = scene.build()
    c_d = np.array([Airframe.from_model(model, f"{d}/").drag_coeff for d in mission.drones.names])
    source = "actual" if "rotor_speed_actual" in arrays else "commanded"
    speed = np.asarray(arrays["rotor_speed_actual" if source == "actual" else "rotor_speed"])
    return rotor_energy(run.time, speed, c_d), source


def _time_goals(run: _Run, meta: Mapping[str, Any], target: np.ndarray) -> np.ndarray:
    """``(T, N, 3)`` the goals of time to goal [m]: the leader's the target, the others'
    their expected final positions (NaN where there is none)."""
    goal = np.full(run.pos.shape, np.nan)
    exp = _expected_final(run, meta)
    if exp is not None:
        goal[:] = exp
    goal[np.arange(run.t_count), run.leaders] = target
    goal[run.failed] = np.nan  # a failed drone has no goal left
    return goal


def _standard(
    run: _Run,
    arrays: Mapping[str, np.ndarray],
    meta: Mapping[str, Any],
    scene: _SceneOf,
    clear: Clearances,
    pairs: DronePairs,
    settle_time: float,
    link_range: float | None,
) -> dict[str, Any]:
    """The field's standard measures (:mod:`mjswarm.io.measures`), as JSON-ready values."""
    names, time = run.names, run.time
    out: dict[str, Any] = {
        "jerk_integral": _summary(jerk_integral(time, run.vel), names),
        "snap_integral": _summary(snap_integral(time, run.vel), names),
    }
    energy, source = _rotor_energy(run, arrays, scene)
    duration = float(time[-1] - time[0]) if run.t_count > 1 else 0.0
    out["rotor_energy"] = None if energy is None else {**_summary(energy, names), "speeds": source}
    out["rotor_power"] = (
        None if energy is None or duration <= 0 else _summary(energy / duration, names)
    )
    speed = np.linalg.norm(run.vel, axis=-1)
    stops = count_stops(speed, stop_speed=STOP_SPEED, move_speed=MOVE_SPEED)
    out["stops"] = {
        "per_drone": {name: int(s) for name, s in zip(names, stops, strict=True)},
        "total": int(stops.sum()),
    }
    out["path_length"] = _summary(path_length(run.pos), names)
    target = np.asarray(arrays["target_pos"], dtype=np.float64)
    arrive = time_to_goal(time, run.pos, _time_goals(run, meta, target), tolerance=GOAL_TOLERANCE)
    has_goal = ~np.isnan(arrive)
    out["time_to_goal"] = {
        "per_drone": {n: (float(a) if g else None) for n, a, g in zip(names, arrive, has_goal)},
        "all": float(arrive[has_goal].max()) if has_goal.any() else None,
    }
    near_drone = pairs.nearest(run.t_count, run.n)
    out["danger_time"] = {
        "distance": DANGER_DISTANCE,
        "obstacle": None
        if clear.obstacle is None
        else _summary(time_below(time, clear.obstacle, DANGER_DISTANCE), names),
        "drone": None
        if run.n < 2
        else _summary(time_below(time, near_drone, DANGER_DISTANCE), names),
    }
    out["min_drone_clearance"] = (
        None
        if run.n < 2
        else {"value": float(near_drone.min()), "source": pairs.source, "range": pairs.reach}
    )
    out["formation_shape"] = _formation_shape(run, settle_time)
    out["swarm"] = _swarm(run, link_range)
    return out


def _thinned(run: _Run, hz: float = GRAPH_HZ) -> np.ndarray:
    """Row indices about ``1 / hz`` seconds apart."""
    every = max(1, int(round(1.0 / (hz * run.dt)))) if run.dt > 0 else 1
    rows = np.arange(0, run.t_count, every)
    return rows if rows[-1] == run.t_count - 1 else np.r_[rows, run.t_count - 1]


def _formation_shape(run: _Run, settle_time: float) -> dict[str, Any] | None:
    """Shape measures after ``settle_time`` on the :data:`GRAPH_HZ` rows (None for one drone)."""
    if run.n < 2:
        return None
    rows = _thinned(run)
    rows = rows[run.time[rows] >= run.time[0] + settle_time]

    def measure(fn: Callable[[np.ndarray, np.ndarray], np.ndarray], slots: bool) -> np.ndarray:
        def part(r: np.ndarray, live: np.ndarray) -> np.ndarray:
            pos = run.pos[r][:, live]
            # the designed shape (these two measures do not depend on where it is about)
            return fn(pos, run.slots[r][:, live] if slots else run.offsets[live])

        return _by_members(run, rows, part)

    return {
        "settle_time": settle_time,
        "procrustes": _over_time(measure(procrustes_disparity, False)),
        "laplacian": _over_time(measure(laplacian_distance, False)),
        "hausdorff": _over_time(measure(hausdorff_formation, True)),
    }


def _by_members(
    run: _Run, rows: np.ndarray, part: Callable[[np.ndarray, np.ndarray], np.ndarray]
) -> np.ndarray:
    """``(R,)`` ``part(rows, live)`` over the ``rows`` ``(R,)``, taken in runs of rows with
    the same drones not failed (``live`` ``(N,)`` bool): a failed drone leaves the measures
    of the formation."""
    if not rows.size:
        return np.zeros(0)
    live = ~run.failed[rows]
    cut = np.flatnonzero((live[1:] != live[:-1]).any(axis=1)) + 1
    edges = np.r_[0, cut, rows.size]
    out = [part(rows[a:b], live[a]) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    return np.concatenate(out)


def _swarm(run: _Run, link_range: float | None) -> dict[str, Any]:
    """Order, union and connectivity on the :data:`GRAPH_HZ` rows."""
    reach = bottleneck_range(run.offsets) * LINK_SLACK if link_range is None else link_range
    rows = _thinned(run)
    union = _by_members(run, rows, lambda r, live: components(run.pos[r][:, live], reach))
    moving = _by_members(
        run, rows, lambda r, live: order(run.vel[r][:, live], min_speed=MOVE_SPEED)
    )
    linked = _by_members(
        run, rows, lambda r, live: algebraic_connectivity(run.pos[r][:, live], reach)
    )
    return {
        "link_range": float(reach),
        "order": _over_time(moving),
        "union": {"max": int(union.max()), "final": int(union[-1])},
        "connectivity": _over_time(linked) if run.n > 1 else None,
    }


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
