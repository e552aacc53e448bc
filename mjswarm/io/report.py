"""A recorded run's metrics and verdict, as an aligned text table or as JSON text.

The numbers are those of :func:`mjswarm.io.metrics.compute_metrics` on the recording alone
(formation slot errors per follower after the settling time, collisions by distance and by
contact, clearances, final errors, path length, re-forming time, verdict). Distances in metres,
times in seconds. The command that prints them is ``mjswarm report``
(:mod:`mjswarm.cli.report`).
"""

from __future__ import annotations

import math
import shlex
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io.metrics import json_ready, metrics_json

__all__ = [
    "crash_lines",
    "flown_rows",
    "format_json",
    "format_table",
    "json_ready",
    "recording_metrics",
]


def recording_metrics(
    path: str | Path, *, settle_time: float | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(metrics, meta)`` of the recording at ``path``.

    Args:
        path: a recording (``.npz``).
        settle_time: slot-error statistics start this many seconds into the run
            (``None``: :data:`mjswarm.io.metrics.SETTLE_TIME`).

    Raises:
        ConfigError: ``settle_time`` is negative or not finite.
        RecordingError: the file is missing, unreadable, foreign or has no samples.
    """
    from mjswarm.io.metrics import SETTLE_TIME, compute_metrics
    from mjswarm.io.record import load_recording

    settle = SETTLE_TIME if settle_time is None else float(settle_time)
    if not math.isfinite(settle) or settle < 0:
        raise ConfigError(f"settle time must be a finite number >= 0, got {settle_time}")
    rec = load_recording(path)
    if rec["time"].shape[0] == 0:
        raise RecordingError(f"{path}: the recording has no samples")
    return compute_metrics(rec.arrays, rec.meta, settle_time=settle), rec.meta


def format_json(metrics: Mapping[str, Any]) -> str:
    """The metrics as indented, key-sorted strict JSON (non-finite numbers as ``null``).

    The same text :func:`mjswarm.io.metrics.write_metrics` writes.
    """
    return metrics_json(metrics)


def crash_lines(
    names: Iterable[str], times: Iterable[float | None], reasons: Iterable[str]
) -> list[str]:
    """One line per crashed drone, in the order they crashed: ``drone1 crashed at t = ...``.

    Args:
        names: the drones' names.
        times: when each crashed [s] (NaN or None: it did not), e.g. ``SimView.crash_time``.
        reasons: why (``obstacle``, ``drone``, ``floor``, ``tilt``, ``spin``).
    """
    crashed = [
        (float(t), name, str(why))
        for name, t, why in zip(names, times, reasons, strict=True)
        if t is not None and math.isfinite(float(t))
    ]
    return [
        f"{name} crashed at t = {t:.3f} s ({_REASON_TEXT.get(why, why or 'unknown')})"
        for t, name, why in sorted(crashed)
    ]


#: how each crash reason reads in a sentence
_REASON_TEXT = {
    "obstacle": "touched an obstacle",
    "drone": "touched another drone",
    "floor": "touched the floor",
    "tilt": "tipped over",
    "spin": "spun out",
}


def flown_rows(meta: Mapping[str, Any]) -> list[tuple[str, str]]:
    """How a recording was flown, as ``(label, value)`` rows: controller, planner, field,
    safety filter, physics, seed, perturbation, the overrides and the command, versions.

    A file older than schema version 3 holds only some of them: the rest read ``-``.
    """
    rows = [
        ("controller", str(meta.get("controller", "-"))),
        ("planner", str(meta.get("planner", "-"))),
    ]
    apf = meta.get("apf")
    rows.append(("apf", str(apf.get("field", "improved") if isinstance(apf, dict) else apf or "-")))
    safety = meta.get("safety")
    if isinstance(safety, dict):
        on = "on" if safety.get("active") else "off"
        rows.append(("safety", f"{on} (margin {_m(safety.get('margin'))})" if on == "on" else on))
    else:
        rows.append(("safety", "-"))
    physics = meta.get("physics")
    if isinstance(physics, dict):
        text = str(physics.get("preset", "-"))
        turbulence = (physics.get("wind") or {}).get("turbulence") or {}
        sigma = turbulence.get("sigma")
        if isinstance(sigma, list) and sigma:
            text += f", turbulence sigma {' '.join(f'{x:g}' for x in sigma)} m/s"
        rows.append(("physics", text))
    else:
        rows.append(("physics", "-"))
    rows.append(("seed", str(meta.get("seed", "-"))))
    perturb = meta.get("perturb")
    rows.append(("perturb", _m(perturb) if isinstance(perturb, (int, float)) else "-"))
    overrides = meta.get("overrides")
    if isinstance(overrides, dict):
        given = ", ".join(f"{k}={_value(v)}" for k, v in overrides.items())
        rows.append(("overrides", given or "none"))
    else:
        rows.append(("overrides", "- (not recorded before schema 3)"))
    missing = meta.get("not_recorded")
    if isinstance(missing, list) and missing:  # what the file does not hold: no rerun
        rows.append(("not recorded", "; ".join(str(m) for m in missing)))
    command = meta.get("command")
    if isinstance(command, list):
        rows.append(("command", " ".join(shlex.quote(str(a)) for a in command)))
    elif "command" in meta:
        rows.append(("command", "- (flown from Python)"))
    versions = meta.get("versions")
    if isinstance(versions, dict):
        rows.append(("versions", ", ".join(f"{k} {v}" for k, v in versions.items())))
    else:
        rows.append(("versions", f"mjswarm {meta.get('mjswarm_version', '-')}, "
                                 f"mujoco {meta.get('mujoco_version', '-')}"))  # fmt: skip
    return rows


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "on" if v else "off"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _m(x: Any, unit: str = "m", digits: int = 3) -> str:
    """A number with its unit, or a dash when absent."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f} {unit}".rstrip()


def _clearance_text(x: Any, reach: Any, source: Any) -> str:
    """A clearance with its unit; beyond the measured range, ``> range``; unknown, a dash."""
    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x) and x > 0:
        return f"> {reach:.3f} m (nothing nearer)" if isinstance(reach, (int, float)) else "-"
    text = _m(x)
    return f"{text} ({source})" if source and source != "recorded" else text


def _g(x: Any, unit: str = "") -> str:
    """A number to four significant digits with its unit, or a dash when absent."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.4g} {unit}".rstrip()


def _pair(summary: Any, unit: str, fmt: Any = _m) -> str:
    """``mean / max unit`` of a ``{"mean", "max"}`` summary, or a dash."""
    if not summary:
        return "-"
    return f"{fmt(summary['mean'], '')} / {fmt(summary['max'], unit)}"


def _standard_rows(metrics: Mapping[str, Any], row: Any, section: Any) -> None:
    """The field's standard measures (docs/metrics.md), a line each; pairs are mean / max."""
    section("standard measures (mean / max)")
    row("  jerk integral", _pair(metrics["jerk_integral"], "m^2/s^5", _g))
    row("  snap integral", _pair(metrics["snap_integral"], "m^2/s^7", _g))
    energy = metrics.get("rotor_energy")
    text = f"{_pair(energy, 'J', _g)} ({energy['speeds']} speeds)" if energy else "- (no scene)"
    row("  rotor energy", text)
    row("  rotor power", _pair(metrics.get("rotor_power"), "W", _g))
    row("  stops", str(metrics["stops"]["total"]))
    row("  path length", _pair(metrics["path_length"], "m"))
    row("  time to goal (all)", _m(metrics["time_to_goal"]["all"], "s", 2))
    danger = metrics["danger_time"]
    for kind in ("obstacle", "drone"):
        if danger[kind]:
            times = danger[kind]
            row(f"  time within {danger['distance']:g} m, {kind}",
                f"{_m(times['mean'], '', 2)} / {_m(times['max'], 's', 2)}")  # fmt: skip
    near = metrics.get("min_drone_clearance")
    if near:
        value = near["value"]
        text = f"> {near['range']:.3f} m" if value is None or math.isinf(value) else _m(value)
        row("  min drone clearance", f"{text} ({near['source']})")
    shape = metrics.get("formation_shape")
    if shape:
        after = f"after {shape['settle_time']:g} s"
        row(f"  procrustes disparity {after}", _pair(shape["procrustes"], "", _g))
        row(f"  laplacian distance {after}", _pair(shape["laplacian"], "", _g))
        row(f"  hausdorff to slots {after}", _pair(shape["hausdorff"], "m"))
    swarm = metrics["swarm"]
    lam = swarm["connectivity"]
    row(
        f"  swarm, links {swarm['link_range']:.2f} m",
        f"order {_g(swarm['order']['mean'])}, union max {swarm['union']['max']} "
        f"(final {swarm['union']['final']}), lambda_2 min {_g(lam and lam['min'])}",
    )
    row("  planning time per tick", "- (not recorded)")


def _network_rows(net: Mapping[str, Any], row: Any, section: Any) -> None:
    """What happened on the network (docs/network.md, "The record")."""
    window = net.get("window")
    section("network" + (f" (window {window:g} s)" if isinstance(window, (int, float)) else ""))
    worst = net.get("worst_link")
    ratio = net.get("delivery_ratio")
    row("  delivery ratio", "-" if ratio is None else f"{ratio:.3f}")
    if worst:
        row("  worst link",
            f"{worst['receiver']} <- {worst['sender']}: {worst['ratio']:.3f} "
            f"of {worst['attempts']} messages")  # fmt: skip
    age = net["age"]
    row("  message age median / 95th",
        f"{_m(age['median'], '', 3)} / {_m(age['p95'], 's', 3)}")  # fmt: skip
    row("  message age max", _m(age["max"], "s", 3))
    lam = net["lambda2"]
    row("  lambda_2 min / median", f"{_g(lam['min'])} / {_g(lam['median'])}")


def format_table(metrics: Mapping[str, Any], meta: Mapping[str, Any], *, source: str = "") -> str:
    """The metrics as a plain-text table, one ``label  value`` row per line.

    Numbers carry three decimals (the same rounding as ``f"{x:.3f}"``) and their unit.
    """
    rows: list[tuple[str, str]] = []

    def row(label: str, value: str) -> None:
        rows.append((label, value))

    def section(title: str) -> None:
        rows.append(("", ""))
        rows.append((title, ""))

    if source:
        row("recording", source)
    if meta.get("truncated"):
        row("truncated", "yes: the run was interrupted, these numbers cover its start only")
    row("mission", str(meta.get("mission", "-")))
    for label, value in flown_rows(meta):
        row(label, value)
    row("drones", str(metrics["drones"]))
    row("duration", _m(metrics["duration"], "s", 2))

    slot = metrics["slot_error"]
    section(f"slot error after {slot['settle_time']:g} s")
    row("  follower", "rms / max")
    for p in slot["per_follower"]:
        row(f"  {p['drone']}", f"{_m(p['rms'])} / {_m(p['max'])}")
    row("  worst follower", f"{_m(slot['rms'])} / {_m(slot['max'])}")

    bound = metrics.get("formation_bound") or {}
    if bound.get("applies"):
        ok = bound.get("ok")
        state = "within" if ok else ("exceeded" if ok is False else "- (no samples)")
        row("  formation bound", f"rms <= {bound['rms']:g} m, max <= {bound['max']:g} m: {state}")

    section("safety")
    row("  min inter-agent distance", _m(metrics["min_inter_agent_distance"]))
    row("  2 x drone radius", _m(2.0 * metrics["drone_radius"]))
    how = (metrics.get("clearance") or {}).get("source")
    reach = (metrics.get("clearance") or {}).get("range")
    row("  min obstacle clearance", _clearance_text(metrics["min_clearance"], reach, how))
    row("  min floor clearance", _clearance_text(metrics.get("min_floor_clearance"), reach, how))
    col = metrics["collisions"]
    for kind, label in (("obstacle", "drone-obstacle"), ("drone", "drone-drone"),
                        ("floor", "drone-floor")):  # fmt: skip
        if f"drone_{kind}_by_distance" in col:
            row(
                f"  collisions {label}",
                f"{col[f'drone_{kind}_by_distance']} by distance, "
                f"{col[f'drone_{kind}_by_contact']} by contact",
            )
    row("  collisions total", str(col["total"]))
    crashed = metrics.get("crashes") or []
    row("  crashes", str(len(crashed)) if crashed else "none")
    for c in crashed:
        row(f"  {c['drone']} crashed", f"t = {c['time']:.3f} s ({c['reason'] or 'unknown'})")

    section("goals")
    row("  leader to target (final)", _m(metrics["leader_to_target_final"]))
    final = metrics.get("final_position_error")
    if final:
        for name, err in final.items():
            row(f"  {name} to expected (final)", _m(err))
        row("  worst follower to expected", _m(metrics["final_position_error_max"]))
    else:
        row("  final position error", "- (no expected positions)")
    ratio = metrics["path_length_ratio"]
    row("  path length ratio mean / max", f"{_m(ratio['mean'], '')} / {_m(ratio['max'], '')}")
    row("  last obstacle encounter", _m(metrics["last_obstacle_time"], "s", 2))
    row("  time to re-form", _m(metrics["time_to_reform"], "s", 2))
    stuck = metrics["stuck_drones"]
    row("  stuck", ", ".join(stuck) if stuck else "no")

    if metrics.get("network"):
        _network_rows(metrics["network"], row, section)

    if "jerk_integral" in metrics:
        _standard_rows(metrics, row, section)

    rows.append(("", ""))
    verdict = "SUCCESS" if metrics["success"] else "FAILURE"
    reasons = metrics.get("failure_reasons") or []
    row("verdict", verdict + (f" ({', '.join(reasons)})" if reasons else ""))

    width = max(len(label) for label, _ in rows) + 2
    lines = [f"{label:<{width}}{value}".rstrip() if label else "" for label, value in rows]
    return "\n".join(lines) + "\n"
