"""Cost of the safety filter per control tick, beside the same run without it.

A grid of N drones (1.2 m apart, surface gaps of 0.5 m: every drone has
neighbours within the filter's range) flies to a target through a field of
spheres with the paper planner; the same scene runs twice in this process,
``safety: {enabled: false}`` and ``true``. Printed: wall time per tick of the
whole tick (baseline and with the filter), the filter's share measured by
the simulation's stopwatch (the planner stage includes building the
constraints), the constraints alone, and the projection alone on hard random
commands.

    python scripts/bench_safety.py            # 6 and 100 drones
    python scripts/bench_safety.py 6 25 100 --ticks 200
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mjswarm.control.filter import apply_constraints
from mjswarm.scene.builder import build_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.sim.simulation import Simulation, Stopwatch


def mission(n: int, safety: bool) -> dict:
    side = int(np.ceil(np.sqrt(n)))
    grid = np.array([(i % side, i // side) for i in range(n)], dtype=float) * 1.2
    start = np.column_stack([grid[:, 0], grid[:, 1] - 10.0, np.full(n, 5.0)])
    rng = np.random.default_rng(0)
    spheres = [
        {"radius": 0.8, "pos": [float(rng.uniform(-5, 5 + side)), float(rng.uniform(8, 30)), 5.0]}
        for _ in range(15)
    ]
    return {
        "name": f"bench{n}",
        "timing": {"duration": 10, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [40, 50, 20]},
        "drones": {"start": start.tolist()},
        "formation": {"offsets": (start - start[0]).tolist()},
        "leader": {"path": "target", "speed": 1.5},
        "target": {"pos": [0.0, 40.0, 5.0]},
        "obstacles": spheres,
        "physics": {"contacts": False},
        "safety": {"enabled": safety},
    }


def measure(n: int, ticks: int) -> None:
    rows = {}
    for safety in (False, True):
        sim = Simulation(build_scene(mission_from_dict(mission(n, safety))))
        for _ in range(20):  # warm up
            sim.step()
        sim.stopwatch = Stopwatch(time.thread_time)
        t0 = time.thread_time()
        for _ in range(ticks):
            sim.step()
        rows[safety] = ((time.thread_time() - t0) / ticks, dict(sim.stopwatch.totals), sim)
    base, with_filter = rows[False], rows[True]
    sim = with_filter[2]
    state, world = sim.drone_state(), sim.world_state()
    cons = sim.safety.constraints(state, world)
    t0 = time.thread_time()
    for _ in range(ticks):
        sim.safety.constraints(state, world)
    build = (time.thread_time() - t0) / ticks
    # the projection with this instant's rows and hard random commands (|a| ~ 10 m/s^2,
    # where many drones violate a row); the drones changed are counted
    rng = np.random.default_rng(1)
    acc = rng.normal(size=(n, 3)) * 6.0
    changed = int((np.abs(apply_constraints(acc, cons) - acc).max(axis=1) > 0).sum())
    t0 = time.thread_time()
    for _ in range(ticks):
        apply_constraints(acc, cons)
    project = (time.thread_time() - t0) / ticks
    k = int(np.isfinite(cons.bounds).sum(axis=1).max()) if cons.bounds.size else 0
    us = 1e6
    print(
        f"N={n:4d}  tick: {base[0] * us:8.0f} us without, {with_filter[0] * us:8.0f} us with "
        f"the filter (x{with_filter[0] / base[0]:.2f}); planner stage "
        f"{base[1].get('planner', 0) / ticks * us:.0f} -> "
        f"{with_filter[1].get('planner', 0) / ticks * us:.0f} us, controller "
        f"{base[1].get('controller', 0) / ticks * us:.0f} -> "
        f"{with_filter[1].get('controller', 0) / ticks * us:.0f} us; constraints alone "
        f"{build * us:.0f} us (up to {k} rows/drone), projection of random hard commands "
        f"{project * us:.0f} us ({changed} of {n} drones changed); real-time factor with filter "
        f"{sim.dt_control / with_filter[0]:.1f}x"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("drones", nargs="*", type=int, default=[6, 100])
    p.add_argument("--ticks", type=int, default=100)
    args = p.parse_args()
    for n in args.drones:
        measure(n, args.ticks)


if __name__ == "__main__":
    main()
