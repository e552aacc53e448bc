"""Metrics of a recorded run, computed from the recording alone (pure NumPy).

Every number here comes from the arrays of :mod:`mjswarm.io.record` and its
``meta``; nothing is taken from the controller's own belief. Distances are
between body origins; clearances subtract the obstacle's (bounding-sphere)
radius and the drone's collision radius, so a clearance below zero means
the collision cylinder and the obstacle's sphere overlap.

Rows follow the recording's schema (version 2): the references of row ``k``
are those computed from the state of row ``k``; the final row has none (NaN),
so the formation's heading holds the previous row's there and the attitude
statistics use the rows that have references.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mjswarm.io.atomic import atomic_path
from mjswarm.rotations import quat_to_euler, wrap_angle

if TYPE_CHECKING:
    from mjswarm.io.record import Recording

#: Defaults of the verdict (SI units).
SETTLE_TIME = 10.0  # [s] slot-error statistics start after this
GOAL_TOLERANCE = 1.0  # [m] leader-to-target and follower-to-expected at the end
STUCK_SPEED = 0.1  # [m/s]
STUCK_TIME = 3.0  # [s]
STUCK_DISTANCE = 2.0  # [m]
REFORM_TOLERANCE = 0.5  # [m] slot error that counts as re-formed
ATTITUDE_TOLERANCE_DEG = 2.0  # [deg] attitude error that counts as settled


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


def compute_metrics(
    recording: Recording | Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    settle_time: float = SETTLE_TIME,
) -> dict[str, Any]:
    """Formation and mission metrics of a recording.

    Called as ``compute_metrics(recording)`` with a :class:`~mjswarm.io.record.Recording`,
    or as ``compute_metrics(arrays, meta)`` with its arrays and parsed ``meta``.

    Args:
        recording: the recording, or its arrays (see :mod:`mjswarm.io.record`).
        meta: the parsed ``meta`` (only with arrays).
        settle_time: slot-error statistics use samples after this time [s].

    Returns:
        A JSON-ready mapping; ``success`` is the verdict. Its keys: ``duration`` [s],
        ``drones``; ``slot_error`` (``per_follower`` RMS and max after ``settle_time``,
        ``rms`` and ``max`` of the worst follower, a thinned ``series``);
        ``attitude_settling`` (per follower, [roll, pitch, yaw] settling times [s]
        against the attitude the reference acceleration asks for);
        ``min_inter_agent_distance`` [m] (body origins; None for one drone);
        ``drone_radius``; ``min_clearance`` [m] (surface to surface; None without
        obstacles); ``collisions`` (events: rising edges, by distance and by MuJoCo
        contact, and ``total``); ``leader_to_target_final`` [m];
        ``final_position_error`` and its follower ``_max`` [m]; ``last_obstacle_time``
        (last sample with a clearance under 5 m) and ``time_to_reform`` [s] (from then
        until every follower stays within 0.5 m of its slot to the end);
        ``path_length_ratio`` (flown over straight-line distance); ``stuck`` and
        ``stuck_drones`` (slower than 0.1 m/s for 3 s or more while over 2 m from its
        goal); ``success`` and ``failure_reasons``.
    """
    if meta is None:
        if not hasattr(recording, "arrays") or not hasattr(recording, "meta"):
            raise TypeError("compute_metrics(arrays, meta): meta is missing")
        arrays: Mapping[str, np.ndarray] = recording.arrays
        meta = recording.meta
    else:
        if hasattr(recording, "arrays"):
            raise TypeError("compute_metrics(recording) takes its meta from the recording")
        arrays = recording  # type: ignore[assignment]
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

    # ---- obstacles
    obs = np.asarray(arrays["obstacle_pos"])
    r_obs = np.asarray(arrays["obstacle_radius"])
    contact_o = np.asarray(arrays["contact_obstacle"])
    contact_d = np.asarray(arrays["contact_drone"])
    if obs.shape[1]:
        centre = np.linalg.norm(pos[:, :, None, :] - obs[:, None, :, :], axis=-1)  # (T,N,M)
        clearance = centre - r_obs[None, None, :] - r_drone
        min_clear = clearance.min(axis=2)  # (T, N)
        out["min_clearance"] = float(min_clear.min())
        dist_hits = _count_events(min_clear < 0.0)
        near = (clearance < 5.0).any(axis=(1, 2))
        last_near = float(time[np.nonzero(near)[0][-1]]) if near.any() else None
    else:
        out["min_clearance"] = None
        dist_hits = 0
        last_near = None
    drone_hits = _count_events(_pair_close(pos, 2.0 * r_drone))
    out["collisions"] = {
        "drone_obstacle_by_distance": dist_hits,
        "drone_obstacle_by_contact": _count_events(contact_o),
        "drone_drone_by_distance": drone_hits,
        # a contact between two drones marks both of them: two marked rising edges, one event
        "drone_drone_by_contact": (_count_events(contact_d) + 1) // 2,
    }
    out["collisions"]["total"] = int(
        max(dist_hits, out["collisions"]["drone_obstacle_by_contact"])
        + max(drone_hits, out["collisions"]["drone_drone_by_contact"])
    )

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
    if out["collisions"]["total"]:
        reasons.append("collision")
    if n > 1 and out["min_inter_agent_distance"] <= 2.0 * r_drone:
        reasons.append("drones too close")
    if has_target and out["leader_to_target_final"] > GOAL_TOLERANCE:
        reasons.append("leader not at target")
    if (
        out["final_position_error_max"] is not None
        and out["final_position_error_max"] > GOAL_TOLERANCE
    ):
        reasons.append("follower not at expected position")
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


def write_metrics(metrics: Mapping[str, Any], path: str | Path) -> None:
    """Write metrics as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n", encoding="utf-8")
