"""Through clutter: the guided planner beside the paper's fields, over seeded world families.

Each case (``mjswarm.experiments.worlds``, seeded) is flown by ``paper`` with the classic
and the improved field, by ``guided`` (its safety filter on, as by default), and by
``none`` (no avoidance: the counterfactual that must collide). Measured from each
recording:

- success: the mission's verdict (goal reached, no crash, no collision);
- contact: any drone touched anything (obstacle, drone, floor) or was marked crashed;
- stuck: the verdict's stuck flag (no progress at the end);
- t goal: when the leader reached its target [s] (successful runs);
- path ratio: the leader's path length over the straight line (successful runs);
- clearance: the least exact clearance to any obstacle surface [m];
- tick: wall time per control tick [ms] (the machine's load included: compare methods
  within one run of this script, not across runs).

    python scripts/guided_benchmark.py --seeds 20 --workers 2 --json rows.jsonl
    python scripts/guided_benchmark.py --seeds 20 --json rows.jsonl --resume   # after a stop
    python scripts/guided_benchmark.py --families forest012,wall15 --seeds 3
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

#: family name -> (world family, its options); the issue's list of targets
FAMILIES: dict[str, tuple[str, dict[str, Any]]] = {
    # 0.12 trunks per m^2 (Swarm-Formation's density), 7-drone hexagon at 1.5 m/s
    "forest012": ("forest", {"trunks": 180, "drones": 7, "shape": "hexagon", "speed": 1.5,
                             "duration": 120.0}),
    # the densest the 1.2 m spacing rule allows here, 10 drones at 2 m/s
    "forest015": ("forest", {"trunks": 225, "drones": 10, "shape": "square", "speed": 2.0,
                             "duration": 120.0}),
    "spheres20": ("spheres", {"count": 20}),
    "spheres40": ("spheres", {"count": 40}),
    "spheres60": ("spheres", {"count": 60}),
    "moving20": ("spheres", {"count": 20, "moving": True}),
    "moving40": ("spheres", {"count": 40, "moving": True}),
    "city": ("city", {}),
    "wall15": ("wall", {"gap": 1.5}),
    "swarm25": ("spheres", {"count": 20, "drones": 25, "shape": "square"}),
    "swarm49": ("spheres", {"count": 20, "drones": 49, "shape": "square"}),
    "swarm100": ("spheres", {"count": 20, "drones": 100, "shape": "square", "duration": 120.0}),
}  # fmt: skip
METHODS = (("paper", "classic"), ("paper", "improved"), ("guided", "improved"), ("none", "off"))


def _mission(family: str, seed: int, planner: str, field: str) -> dict[str, Any]:
    from mjswarm.experiments.worlds import WORLDS

    kind, options = FAMILIES[family]
    m = WORLDS.get(kind)(seed, **options)
    m["apf"] = {**m.get("apf", {}), "field": field}
    m["planner"] = {"type": planner}
    if family == "wall15":
        # the 1.5 m gap leaves 0.8 m for the drone's 0.7 m: the guide needs a fine grid
        m["planner"]["guided"] = {"resolution": 0.2, "clearance": 0.15}
    return m


def run_case(case: tuple[str, int, str, str]) -> dict[str, Any]:
    """One flight; a world that cannot be built or flown is a row with its error."""
    family, seed, planner, field = case
    import mjswarm
    from mjswarm.errors import MjswarmError

    row: dict[str, Any] = {"family": family, "seed": seed, "planner": planner, "field": field}
    try:
        mission = mjswarm.mission_from_dict(_mission(family, seed, planner, field))
        scene = mjswarm.build_scene(mission)
        sim = mjswarm.Simulation(scene)
        rec = mjswarm.Recorder.for_scene(scene)
        t0 = time.perf_counter()
        sim.run(mission.timing.duration, [rec])
        wall = time.perf_counter() - t0
    except MjswarmError as exc:
        return {**row, "ok": False, "error": str(exc)}
    recording = rec.recording()
    metrics = mjswarm.compute_metrics(recording)
    a = recording.arrays
    contact = np.zeros(a["pos"].shape[:2], dtype=bool)
    for key in ("contact_obstacle", "contact_drone", "contact_floor", "crashed"):
        if key in a:
            contact |= np.asarray(a[key], dtype=bool)
    target = mission.target.pos if mission.target is not None else a["pos"][-1, 0]
    near = np.linalg.norm(a["pos"][:, 0] - target, axis=1) < 0.5
    t_goal = float(a["time"][np.argmax(near)]) if near.any() else None
    clearance = np.asarray(a["clearance"]) if "clearance" in a else np.full(1, np.nan)
    ticks = max(1, sim.tick_count)
    return {
        **row,
        "ok": True,
        "drones": int(a["pos"].shape[1]),
        "success": bool(metrics["success"]),
        "contact": bool(contact.any()),
        "stuck": bool(metrics.get("stuck", False)),
        "t_goal": t_goal,
        "path_ratio": float(metrics["path_length_ratio"]["mean"]),
        "min_clearance": float(np.nanmin(clearance)) if np.isfinite(clearance).any() else None,
        "tick_ms": 1e3 * wall / ticks,
        "realtime": float(a["time"][-1]) / wall,
    }


def _mean(rows: list[dict[str, Any]], key: str) -> float:
    vals = [r[key] for r in rows if r.get(key) is not None]
    return float(np.mean(vals)) if vals else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds per family")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--methods", default=",".join(f"{p}:{f}" for p, f in METHODS),
                        help="planner:field pairs")  # fmt: skip
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--json",
        help="write every row to this file, one JSON object per line, as each run ends "
        "(an interrupted benchmark keeps the runs it finished)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="with --json: keep its rows and fly only the rest"
    )
    args = parser.parse_args()
    families = args.families.split(",")
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error(f"unknown families {', '.join(unknown)}; valid: {', '.join(FAMILIES)}")
    methods = [tuple(m.split(":")) for m in args.methods.split(",")]
    cases = [
        (fam, seed, p, f) for fam in families for seed in range(args.seeds) for p, f in methods
    ]
    rows: list[dict[str, Any]] = []
    if args.resume and args.json and os.path.exists(args.json):
        with open(args.json, encoding="utf-8") as fh:
            rows = [json.loads(line) for line in fh if line.strip()]
        done = {(r["family"], r["seed"], r["planner"], r["field"]) for r in rows}
        cases = [c for c in cases if c not in done]
    elif args.json:
        open(args.json, "w", encoding="utf-8").close()
    with ProcessPoolExecutor(args.workers) as pool:
        for future in as_completed([pool.submit(run_case, c) for c in cases]):
            row = future.result()
            rows.append(row)
            if args.json:
                with open(args.json, "a", encoding="utf-8") as fh:
                    fh.write(json.dumps(row) + "\n")
    head = (
        f"{'family':>10} {'planner':>7} {'field':>8} {'runs':>4} {'success':>7} {'contact':>7} "
        f"{'stuck':>5} {'t goal':>7} {'path':>5} {'min clear':>9} {'tick ms':>7} {'x real':>6}"
    )
    print(head)
    for fam in families:
        for p, f in methods:
            sel = [r for r in rows if r["family"] == fam and r["planner"] == p and r["field"] == f]
            ok = [r for r in sel if r["ok"]]
            won = [r for r in ok if r["success"]]
            clear = [r["min_clearance"] for r in ok if r["min_clearance"] is not None]
            n = max(1, len(ok))
            won_rate = sum(r["success"] for r in ok) / n
            print(
                f"{fam:>10} {p:>7} {f:>8} {len(ok):>4} "
                f"{won_rate:>7.2f} {sum(r['contact'] for r in ok) / n:>7.2f} "
                f"{sum(r['stuck'] for r in ok) / n:>5.2f} {_mean(won, 't_goal'):>7.1f} "
                f"{_mean(won, 'path_ratio'):>5.2f} {(min(clear) if clear else float('nan')):>9.2f} "
                f"{_mean(ok, 'tick_ms'):>7.2f} {_mean(ok, 'realtime'):>6.1f}"
            )
    skipped = [r for r in rows if not r["ok"]]
    if skipped:
        print(f"{len(skipped)} runs not flown, e.g. {skipped[0]['error']}")


if __name__ == "__main__":
    main()
