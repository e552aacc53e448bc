"""Many runs in a loop: one mission, its starts perturbed per seed, metrics of each run.

Each seed moves the drone and obstacle starts by up to ``--perturb`` metres
(:func:`mjswarm.perturbed`; the same seed always gives the same run), flies the
mission, records it in memory and computes its metrics. The rows go to a CSV file.
For hundreds of runs in parallel processes use ``mjswarm sweep`` instead.

    python examples/many_runs.py scenes/hexagon_dynamic.xml --seeds 5 --duration 20 -o runs.csv
"""

from __future__ import annotations

import argparse
import csv

import mjswarm


def one_run(mission: mjswarm.Mission, seed: int, perturb: float, duration: float) -> dict:
    """Fly ``mission`` perturbed by ``seed`` for ``duration`` s; a row of its metrics."""
    if perturb > 0:
        mission = mjswarm.perturbed(mission, seed=seed, amount=perturb)
    scene = mjswarm.build_scene(mission)
    sim = mjswarm.Simulation(scene, seed=seed)
    rec = mjswarm.Recorder.for_scene(scene, duration=duration)
    sim.run(duration, hooks=[rec])
    m = mjswarm.compute_metrics(rec.recording())
    return {
        "seed": seed,
        "min_clearance_m": m["min_clearance"],  # obstacle surface to drone [m]
        "min_inter_agent_m": m["min_inter_agent_distance"],  # body origins [m]
        "collisions": m["collisions"]["total"],
        "success": m["success"],
    }


def _metres(value: float | None) -> str:
    """A distance for printing (None: the mission has no obstacles, or one drone)."""
    return "none" if value is None else f"{value:.3f} m"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", help="scene .xml or mission .yaml")
    parser.add_argument("--seeds", type=int, default=5, help="runs, seeds 0 .. N-1")
    parser.add_argument("--perturb", type=float, default=1.0, help="largest start shift [m]")
    parser.add_argument("--duration", type=float, default=20.0, help="seconds per run")
    parser.add_argument("-o", "--out", default="runs.csv", help="CSV file of the rows")
    args = parser.parse_args()

    mission = mjswarm.load_scene(args.scene).mission
    rows = [one_run(mission, s, args.perturb, args.duration) for s in range(args.seeds)]
    with open(args.out, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for r in rows:
        print(
            f"seed {r['seed']}: min clearance {_metres(r['min_clearance_m'])}, "
            f"min inter-agent {_metres(r['min_inter_agent_m'])}, collisions {r['collisions']}"
        )
    print(f"{sum(r['success'] for r in rows)} of {len(rows)} runs succeeded; rows in {args.out}")


if __name__ == "__main__":
    main()
