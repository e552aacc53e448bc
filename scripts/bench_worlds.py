"""What a world costs: making each family's world, and flying the square through a forest.

For each family (``world:`` on ``scenes/square_static.yaml``, its own obstacles kept) the
median wall time of reading the mission (the family fills its band, every obstacle parsed
and checked against the starts and the goal) and of building the scene; then the square
flown for ``--seconds`` bare and through the forest of ``--density``, side by side in this
process (medians of ``--repeats``; the ratio is what to read on a shared machine)::

    python scripts/bench_worlds.py --seconds 3 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _median_time(fn: Any, repeats: int) -> float:
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--density", type=float, default=0.12, help="the forest's trunks/m^2")
    args = parser.parse_args()

    import mjswarm
    from mjswarm.experiments.overrides import Overrides, apply_overrides
    from mjswarm.world.families import WORLD_FAMILIES

    square = mjswarm.load_scene(ROOT / "scenes" / "square_static.yaml")
    print(f"square_static, medians of {args.repeats}")
    print(f"{'family':>10} {'obstacles':>10} {'read [s]':>10} {'build [s]':>10}")
    for family in WORLD_FAMILIES.names():
        world = {"family": family, "seed": 0}
        if family == "forest":
            world["density"] = args.density
        source = {**square.mission.source, "world": world}
        mission = mjswarm.mission_from_dict(source)
        read = _median_time(lambda s=source: mjswarm.mission_from_dict(s), args.repeats)
        build = _median_time(lambda m=mission: mjswarm.build_scene(m), args.repeats)
        print(f"{family:>10} {len(mission.obstacles):>10} {read:>10.3f} {build:>10.3f}")

    forest = apply_overrides(square, Overrides(world={"family": "forest", "density": args.density}))

    def fly(scene: Any) -> None:
        mjswarm.Simulation(scene).run(args.seconds)

    bare = _median_time(lambda: fly(square), args.repeats)
    dense = _median_time(lambda: fly(forest), args.repeats)
    n = len(forest.mission.obstacles)
    own = len(square.mission.obstacles)
    print(f"flight of {args.seconds:g} s: bare ({own} obstacles) {bare:.2f} s wall "
          f"({args.seconds / bare:.1f}x real time), forest ({n} obstacles) {dense:.2f} s "
          f"({args.seconds / dense:.1f}x), {dense / bare:.2f}x the bare cost")  # fmt: skip


if __name__ == "__main__":
    main()
