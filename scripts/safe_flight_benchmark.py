"""Safe flight in any world: the paper's fields over seeded forests, city blocks and walls.

For each world family (``mjswarm.experiments.worlds``) and seed, a formation flies the
world with the classic and the improved field, the same layout made of spheres at the
flight altitude beside it, and the world with ``planner: none`` (no avoidance at all) as
the counterfactual. Everything below is measured from the recordings:

- success: the mission's verdict (crashes, collisions, goal reached);
- crashed: any drone marked crashed (touch, floor, tip-over, spin-out);
- unflagged: impacts the crash marks missed, found independently in the recording (an
  exact clearance or floor clearance below zero, a tilt past 90 degrees or a spin above
  the crash rate, at a sample where the drone is not yet marked crashed);
- ref below floor: the lowest reference altitude against ``apf.min_altitude``;
- too fast: the highest drone speed against ``apf.max_speed`` + 10 %; ``flying``: the
  highest speed of any drone before it is marked crashed (a fall is not flown);
- clearance: the least exact clearance to any obstacle surface.

    python scripts/safe_flight_benchmark.py --seeds 20 --workers 2 --json rows.json
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

FAMILIES = ("forest", "city", "wall", "capsules", "rocks")
FIELDS = ("classic", "improved")


def _mission(family: str, seed: int, layout: str, field: str, planner: str) -> dict[str, Any]:
    from mjswarm.experiments.worlds import WORLDS, as_spheres

    m = WORLDS.get(family)(seed)
    if layout == "spheres":
        m = as_spheres(m)
    m["apf"] = {**m.get("apf", {}), "field": field}
    m["planner"] = {"type": planner}
    return m


def run_case(case: tuple[str, int, str, str, str]) -> dict[str, Any]:
    """One flight; a world that cannot be built or flown is a row with its error."""
    family, seed, layout, field, planner = case
    import mjswarm
    from mjswarm.errors import MjswarmError
    from mjswarm.rotations import quat_to_mat

    row: dict[str, Any] = {
        "family": family,
        "seed": seed,
        "layout": layout,
        "field": field,
        "planner": planner,
    }
    try:
        mission = mjswarm.mission_from_dict(_mission(family, seed, layout, field, planner))
        scene = mjswarm.build_scene(mission)
    except MjswarmError as exc:
        return {**row, "ok": False, "error": str(exc)}
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    t0 = time.perf_counter()
    try:
        sim.run(mission.timing.duration, [rec])
    except MjswarmError as exc:
        return {**row, "ok": False, "error": str(exc)}
    wall = time.perf_counter() - t0
    recording = rec.recording()
    metrics = mjswarm.compute_metrics(recording)
    a = recording.arrays
    apf = mission.apf_settings
    speed = np.linalg.norm(a["vel"], axis=-1)
    ref_z = a["ref_pos"][..., 2]
    crashed = a["crashed"] if "crashed" in a else np.zeros(speed.shape, dtype=bool)
    # independent impact search: exact clearances, attitude and rates of the recording
    impact = np.zeros(speed.shape, dtype=bool)
    for key in ("clearance", "floor_clearance"):
        if key in a:
            impact |= np.asarray(a[key]) < 0.0
    up = quat_to_mat(a["quat"].reshape(-1, 4))[:, 2, 2].reshape(speed.shape)
    impact |= up < np.cos(np.deg2rad(mission.crash.max_tilt_deg))
    impact |= np.linalg.norm(a["omega"], axis=-1) > mission.crash.max_rate
    for key in ("contact_obstacle", "contact_drone", "contact_floor"):
        if key in a:
            impact |= np.asarray(a[key], dtype=bool)
    unflagged = int((impact & ~crashed).sum())
    clearance = np.asarray(a["clearance"]) if "clearance" in a else np.full(speed.shape, np.nan)
    return {
        **row,
        "ok": True,
        "success": bool(metrics["success"]),
        "crashed": bool(crashed.any()),
        "unflagged": unflagged,
        "min_ref_z": float(np.nanmin(ref_z)),
        "ref_below_floor": bool(np.nanmin(ref_z) < apf.min_altitude - 1e-9),
        "max_speed": float(np.nanmax(speed)),
        "too_fast": bool(np.nanmax(speed) > 1.1 * apf.max_speed),
        # the same before each drone's crash: what the controller flew, not a fall
        "max_speed_flying": float(np.nanmax(np.where(np.cumsum(crashed, axis=0) > 0, 0.0, speed))),
        "min_clearance": float(np.nanmin(clearance)) if np.isfinite(clearance).any() else None,
        "wall": wall,
        "sim_time": float(a["time"][-1]),
    }


def _rate(rows: list[dict[str, Any]], key: str) -> float:
    return sum(bool(r[key]) for r in rows) / len(rows) if rows else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds per family")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write every row to this file")
    parser.add_argument("--fields", default=",".join(FIELDS), help="the paper planner's fields")
    parser.add_argument("--layouts", default="world,spheres")
    parser.add_argument("--no-none", action="store_true", help="leave out the counterfactual")
    args = parser.parse_args()
    families = args.families.split(",")
    fields_, layouts = args.fields.split(","), args.layouts.split(",")
    cases = [
        (fam, seed, layout, field, "paper")
        for fam in families
        for seed in range(args.seeds)
        for layout in layouts
        for field in fields_
    ]
    if not args.no_none:
        cases += [
            (fam, s, "world", "improved", "none") for fam in families for s in range(args.seeds)
        ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases))
    print(
        f"{'family':>7} {'layout':>8} {'planner':>8} {'field':>9} {'runs':>5} {'success':>8} "
        f"{'crashed':>8} {'unflagged':>9} {'ref<floor':>9} {'too fast':>8} "
        f"{'min clear [m]':>13} {'max v [m/s]':>11} {'flying':>7}"
    )
    groups = [(layout, "paper", field) for layout in layouts for field in fields_]
    if not args.no_none:
        groups.append(("world", "none", "improved"))
    for fam in families:
        for layout, planner, field in groups:
            sel = [
                r
                for r in rows
                if r["family"] == fam
                and r["layout"] == layout
                and r["planner"] == planner
                and r["field"] == field
            ]
            ok = [r for r in sel if r["ok"]]
            clear = [r["min_clearance"] for r in ok if r["min_clearance"] is not None]
            print(
                f"{fam:>7} {layout:>8} {planner:>8} {field:>9} {len(ok):>5} "
                f"{_rate(ok, 'success'):>8.2f} {_rate(ok, 'crashed'):>8.2f} "
                f"{sum(r['unflagged'] for r in ok):>9} {_rate(ok, 'ref_below_floor'):>9.2f} "
                f"{_rate(ok, 'too_fast'):>8.2f} "
                f"{(min(clear) if clear else float('nan')):>13.2f} "
                f"{(max(r['max_speed'] for r in ok) if ok else float('nan')):>11.2f} "
                f"{(max(r['max_speed_flying'] for r in ok) if ok else float('nan')):>7.2f}"
            )
    skipped = [r for r in rows if not r["ok"]]
    if skipped:
        print(f"{len(skipped)} runs not flown, e.g. {skipped[0]['error']}")
    sim_time = sum(r.get("sim_time", 0.0) for r in rows)
    wall = sum(r.get("wall", 0.0) for r in rows)
    print(f"{len(rows)} runs, {sim_time:.0f} s simulated in {wall:.0f} s of worker time")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
