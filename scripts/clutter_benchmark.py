"""Random-clutter benchmark: does the ellipsoidal field remove local minima?

A square formation of four drones flies from (0, 0) to a target 80 m north through a band
of random spherical obstacles (radius 1-2 m, at the flight altitude), at several
densities, static and moving (constant velocity, reflected inside the band), with the
classic (Khatib) field and with the improved (ellipsoidal) field. Same seeds, same
fields, side by side. For each case it prints the success rate, collision rate, stuck
rate (slow for over 3 s while more than 2 m from the goal) and the median time for the
leader to come within 1 m of the target.

    python scripts/clutter_benchmark.py --seeds 10 --workers 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

ALTITUDE = 10.0
BAND = (15.0, 65.0)  # y range of the obstacle field [m]
WIDTH = 30.0  # x range of the field, centred on the path [m]


def clutter_mission(*, density: int, moving: bool, seed: int) -> dict[str, Any]:
    """A mission mapping: four drones through ``density`` random obstacles."""
    rng = np.random.default_rng(seed)
    offsets = [[0, 0, 0], [-5, 0, 0], [0, -5, 0], [-5, -5, 0]]
    start = [[2.5 + dx, 2.5 + dy - 8.0, ALTITUDE] for dx, dy, _ in offsets]
    target = [2.5, 80.0, ALTITUDE]
    obstacles = []
    for _ in range(density):
        r = float(rng.uniform(1.0, 2.0))
        pos = [float(rng.uniform(-WIDTH / 2, WIDTH / 2)), float(rng.uniform(*BAND)), ALTITUDE]
        ob: dict[str, Any] = {"radius": r, "pos": pos}
        if moving:
            speed = float(rng.uniform(0.5, 1.5))
            heading = float(rng.uniform(0.0, 2.0 * np.pi))
            ob["motion"] = {
                "type": "linear",
                "velocity": [speed * np.cos(heading), speed * np.sin(heading), 0.0],
                "lower": [-WIDTH / 2, BAND[0], ALTITUDE - 0.5],
                "upper": [WIDTH / 2, BAND[1], ALTITUDE + 0.5],
            }
        obstacles.append(ob)
    return {
        "name": f"clutter_{density}_{'moving' if moving else 'static'}_{seed}",
        "seed": seed,
        "timing": {"duration": 90.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-40, -20, 0], "upper": [40, 100, 30]},
        "drones": {"start": start, "leader": 0},
        "formation": {"offsets": offsets},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": target},
        "obstacles": obstacles,
        "controller": {"type": "mpc"},
        "apf": {"field": "improved"},
    }


def run_case(args: tuple[int, bool, int, str, float]) -> dict[str, Any]:
    """One run; failures to build or fly are rows too."""
    density, moving, seed, field, tangential = args
    from mjswarm.errors import ConfigError, MjswarmError
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.scene.builder import build_model
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.sim.simulation import Simulation

    data = clutter_mission(density=density, moving=moving, seed=seed)
    data["apf"]["field"] = field
    data["apf"]["tangential"] = tangential
    row: dict[str, Any] = {"density": density, "moving": moving, "seed": seed, "field": field}
    try:
        mission = mission_from_dict(data)
        model = build_model(mission)
    except ConfigError as exc:
        return {**row, "ok": False, "error": str(exc)}
    sim = Simulation(model, mission)
    rec = Recorder(mission.timing.duration)
    t0 = time.perf_counter()
    try:
        sim.run(mission.timing.duration, [rec])
    except MjswarmError as exc:
        return {**row, "ok": False, "error": str(exc)}
    m = compute_metrics(rec.payload(), rec.meta(sim))
    arr = rec.arrays
    d = np.linalg.norm(arr["pos"][:, 0] - arr["target_pos"], axis=1)
    reached = np.nonzero(d < 1.0)[0]
    return {
        **row,
        "ok": True,
        "success": m["success"],
        "collided": m["collisions"]["total"] > 0,
        "stuck": m["stuck"],
        "time_to_goal": float(arr["time"][reached[0]]) if reached.size else None,
        "wall": time.perf_counter() - t0,
    }


def _rate(rows: list[dict[str, Any]], key: str) -> float:
    """Fraction of ``rows`` whose ``key`` is true (NaN for none)."""
    return sum(bool(r[key]) for r in rows) / len(rows) if rows else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per case")
    parser.add_argument("--densities", default="10,20,40", help="obstacles per field")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--tangential", type=float, default=0.0, help="vortex gain of both fields (0: off)"
    )
    parser.add_argument("--static-only", action="store_true", help="skip the moving fields")
    parser.add_argument("--json", help="write all rows to this file")
    args = parser.parse_args()
    densities = [int(x) for x in args.densities.split(",")]
    motions = (False,) if args.static_only else (False, True)
    cases = [
        (dens, moving, seed, field, args.tangential)
        for dens in densities
        for moving in motions
        for seed in range(args.seeds)
        for field in ("classic", "improved")
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases))
    print(
        f"{'obstacles':>9} {'motion':>7} {'field':>9} {'runs':>5} {'success':>8} "
        f"{'collide':>8} {'stuck':>6} {'t_goal p50 [s]':>15}"
    )
    for dens in densities:
        for moving in motions:
            for field in ("classic", "improved"):
                sel = [
                    r
                    for r in rows
                    if r["density"] == dens and r["moving"] == moving and r["field"] == field
                ]
                ok = [r for r in sel if r["ok"]]
                times = [r["time_to_goal"] for r in ok if r["time_to_goal"] is not None]
                med = float(np.median(times)) if times else float("nan")
                print(
                    f"{dens:>9} {'moving' if moving else 'static':>7} {field:>9} {len(sel):>5} "
                    f"{_rate(ok, 'success'):>8.2f} {_rate(ok, 'collided'):>8.2f} "
                    f"{_rate(ok, 'stuck'):>6.2f} "
                    f"{med:>15.1f}"
                )
    skipped = [r for r in rows if not r["ok"]]
    if skipped:
        print(f"{len(skipped)} runs not flown (e.g. {skipped[0]['error']})")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
