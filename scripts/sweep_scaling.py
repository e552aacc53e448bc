"""Benchmark: how ``mjswarm sweep`` scales with the number of worker processes.

Flies the same scene over the same seeds with K = 1, 2, ... workers (K = 1 is the
in-process serial path) and prints, for each K, the sweep's wall time, runs per
second, speed-up over the first K and efficiency (speed-up / K). Wall times include
starting the pool, as a user of the command sees them. Every K is run
``--repeat`` times, interleaved, and the best and the median are shown: other
processes on the machine only ever make a sweep slower, so the best is the
closest to what the sweep itself costs, and a wide gap to the median says the
machine was busy. With ``--ray`` a local Ray with the largest K is timed too
(its ``ray.init`` apart; the first sweep also starts Ray's workers). It checks
that every K and backend gives the same rows (apart from wall time).

    python scripts/sweep_scaling.py scenes/hexagon_dynamic.xml --seeds 0:8 --duration 20

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # runnable from a checkout, installed or not
    sys.path.insert(0, str(ROOT))

from mjswarm.experiments.sweep import SweepResult, parse_seeds, ray_runtime_env, sweep  # noqa: E402


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _load() -> str:
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:
        return "unknown"


def _rows(result: SweepResult) -> list[dict[str, str]]:
    return [{k: v for k, v in r.cells().items() if k != "wall_time"} for r in result.rows]


class _Table:
    """Collects sweeps per (label, K) and prints best / median rows."""

    def __init__(self) -> None:
        self.results: dict[tuple[str, int], list[SweepResult]] = {}
        self.reference: list[dict[str, str]] | None = None

    def add(self, label: str, k: int, result: SweepResult) -> None:
        rows = _rows(result)
        if self.reference is None:
            self.reference = rows
        elif rows != self.reference:
            print(f"WARNING: {label} with K={k} gave different rows than the first sweep")
        failed = sum(not r.ok for r in result.rows)
        if failed:
            print(f"note: {label} K={k}: {failed} runs failed")
        self.results.setdefault((label, k), []).append(result)

    def print(self) -> None:
        header = (
            f"{'backend':<12} {'K':>2} {'n':>2} {'best [s]':>9} {'median [s]':>11} "
            f"{'runs/s':>7} {'s/run':>6} {'speed-up':>9} {'efficiency':>11}"
        )
        print(header)
        print("-" * len(header))
        base: float | None = None
        for (label, k), results in self.results.items():
            walls = [r.wall_time for r in results]
            best = min(results, key=lambda r: r.wall_time)
            runs = len(best.rows)
            rate = runs / best.wall_time
            per_run = sum(r.wall_time for r in best.rows) / max(runs, 1)
            base = rate if base is None else base
            speed_up = rate / base
            print(
                f"{label:<12} {k:>2} {len(walls):>2} {best.wall_time:>9.2f} "
                f"{statistics.median(walls):>11.2f} {rate:>7.3f} {per_run:>6.2f} "
                f"{speed_up:>8.2f}x {speed_up / k:>10.0%}"
            )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", nargs="?", default=str(ROOT / "scenes/hexagon_dynamic.xml"))
    parser.add_argument("--seeds", default="0:8", help="seeds (A:B or 1,5,9); default 0:8")
    parser.add_argument("--duration", type=float, default=20.0, help="seconds per run")
    parser.add_argument("--perturb", type=float, default=0.5, help="start perturbation [m]")
    parser.add_argument(
        "--workers", default=None, help="comma list of K to time (default: 1 up to the cores)"
    )
    parser.add_argument("--repeat", type=int, default=3, help="sweeps per K (default 3)")
    parser.add_argument("--ray", action="store_true", help="also time a local Ray")
    args = parser.parse_args()

    seeds = parse_seeds(args.seeds)
    ks = [int(k) for k in args.workers.split(",")] if args.workers else [*range(1, _cores() + 1)]
    common = {"duration": args.duration, "perturb": args.perturb}
    print(
        f"scene {args.scene}, {len(seeds)} seeds ({args.seeds}), {args.duration:g} s per run, "
        f"perturb {args.perturb:g} m, {_cores()} cores, load average {_load()} at the start"
    )
    table = _Table()
    for _ in range(args.repeat):
        for k in ks:
            table.add(
                "serial" if k == 1 else "process", k, sweep(args.scene, seeds, workers=k, **common)
            )
    ray_start = None
    if args.ray:
        import ray

        k = max(ks)
        t0 = time.perf_counter()
        ray.init(
            num_cpus=k,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
            runtime_env=ray_runtime_env(),
        )
        ray_start = time.perf_counter() - t0
        try:
            for i in range(args.repeat + 1):  # the first one also starts Ray's workers
                result = sweep(args.scene, seeds, workers=k, use_ray=True, **common)
                table.add("ray (cold)" if i == 0 else "ray", k, result)
        finally:
            ray.shutdown()
    print(f"load average {_load()} at the end")
    table.print()
    if ray_start is not None:
        print(f"ray.init(num_cpus={max(ks)}) took {ray_start:.2f} s (not in the ray rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
