"""Batched worlds: K seeds of one scene flown as one batch against one at a time.

For each K, in one process and on one BLAS thread (one core): the K runs of
``mjswarm sweep SCENE --seeds 0:K --perturb P --duration S`` one after another
(``mjswarm.experiments.sweep.run_one``, what ``--workers 1`` does) and as one batch
(``run_batch``, what ``--batch K`` does), each run from its scene build to its metrics
row. The two alternate ``--repeats`` times; the medians are printed with their ratio
(throughput of the batch over one at a time). Every batched row is checked equal to
its single run's (but the wall time).

With ``--stages`` it also prints where a batched tick's time goes (thread CPU time,
microseconds per world and tick): the stages each world still runs alone (state view,
world scripts and exact distances, planner, actuation + physics and the tick's end,
hooks: the recorder) and the batch's shared calls (the controller, the mixer, the paper
planner's joint tick), beside the same
stages of a single run.

    python scripts/bench_batch.py                          # K = 1, 4, 16, 64; 5 s runs
    python scripts/bench_batch.py --sizes 64 --seconds 10 --repeats 3 --stages

With ``--steady R`` it also flies, R times alternating, one world alone and K worlds as one
batch with no stopwatch (after a warm-up), and prints their ticks' thread CPU time per
world and tick.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent.parent


def _rows_equal(a: list, b: list) -> bool:
    """Equal rows but the wall time (as their CSV text: a NaN equals a NaN there)."""
    import dataclasses

    return all(
        dataclasses.replace(x, wall_time=0.0).cells()
        == dataclasses.replace(y, wall_time=0.0).cells()
        for x, y in zip(a, b, strict=True)
    )


def _stages(scene: str, k: int, seconds: float, perturb: float) -> None:
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.record import Recorder
    from mjswarm.sim.batch import Batch
    from mjswarm.sim.simulation import Simulation, Stopwatch

    preps = [prepare(scene, seed=s, perturb=perturb) for s in range(k)]
    single = Simulation(preps[0])
    single.stopwatch = Stopwatch(time.thread_time)
    single.run(seconds, [Recorder.for_scene(preps[0], duration=seconds)])
    sims = [Simulation(p) for p in preps]
    for sim in sims:
        sim.stopwatch = Stopwatch(time.thread_time)
    batch = Batch(sims)
    batch.stopwatch = Stopwatch(time.thread_time)
    batch.run(seconds, [[Recorder.for_scene(p, duration=seconds)] for p in preps])
    ticks = single.tick_count
    names = ["state view", "world", "planner", "controller", "mixer", "actuation + physics",
             "hooks"]  # fmt: skip
    print(f"\nstages, us per world and tick (thread CPU), K = {k}, {ticks} ticks:")
    print(f"{'stage':>22} {'single':>9} {'batched':>9}")
    for name in names:
        one = single.stopwatch.totals.get(name, 0.0) / ticks * 1e6
        # the shared stages on the batch's stopwatch (the planner too where it is one call)
        shared = batch.stopwatch.totals.get(name, 0.0)
        own = sum(s.stopwatch.totals.get(name, 0.0) for s in sims)
        many = (shared + own) / ticks / k * 1e6
        print(f"{name:>22} {one:>9.1f} {many:>9.1f}")
    tot1 = sum(single.stopwatch.totals.values()) / ticks * 1e6
    totk = (
        (sum(sum(s.stopwatch.totals.values()) for s in sims) + sum(batch.stopwatch.totals.values()))
        / ticks
        / k
        * 1e6
    )
    print(f"{'tick':>22} {tot1:>9.1f} {totk:>9.1f}")


def _steady(scene: str, k: int, seconds: float, perturb: float, rounds: int) -> None:
    """The ticks alone, no stopwatch: ``seconds`` of K worlds as one batch and of one world
    alone (each from a fresh simulation, after a warm-up), thread CPU time per world and
    tick, ``rounds`` times alternating."""
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.record import Recorder
    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.batch import Batch
    from mjswarm.sim.simulation import Simulation

    base = load_scene(scene)

    def flight(count: int) -> float:
        preps = [prepare(base, seed=s, perturb=perturb) for s in range(count)]
        sims = [Simulation(p) for p in preps]
        hooks = [[Recorder.for_scene(p, duration=seconds)] for p in preps]
        t = time.thread_time()
        if count == 1:
            sims[0].run(seconds, hooks[0])
        else:
            Batch(sims).run(seconds, hooks)
        return (time.thread_time() - t) / (count * sims[0].tick_count) * 1e6

    flight(2)
    flight(1)
    print(f"\nticks alone (no stopwatch), us per world and tick (thread CPU), {seconds:g} s:")
    for _ in range(rounds):
        one, many = flight(1), flight(k)
        print(f"  one world {one:7.1f}   each of {k} batched {many:7.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "hexagon_dynamic.xml"))
    parser.add_argument("--sizes", default="1,4,16,64", help="comma list of K")
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    parser.add_argument("--perturb", type=float, default=0.5)
    parser.add_argument("--repeats", type=int, default=3, help="0: only --stages/--steady")
    parser.add_argument("--stages", action="store_true", help="also the per-stage breakdown")
    parser.add_argument(
        "--steady", type=int, default=0, metavar="R", help="also R rounds of the ticks alone"
    )
    args = parser.parse_args()

    from mjswarm.experiments.overrides import Overrides
    from mjswarm.experiments.sweep import RunSpec, run_batch, run_one

    spec = RunSpec(scene=str(Path(args.scene).resolve()), duration=args.seconds,
                   overrides=Overrides(perturb=args.perturb))  # fmt: skip
    run_one(spec, 0)  # imports and first-call costs out of the measurement
    print(f"{Path(args.scene).name}, {args.seconds:g} s per run, perturb {args.perturb:g} m, "
          f"medians of {args.repeats} (wall s, CPU s of this thread)")  # fmt: skip
    print(f"{'K':>4} {'one at a time':>18} {'batched':>18} {'throughput x':>12} {'rows':>6}")
    for k in [int(x) for x in args.sizes.split(",")] if args.repeats > 0 else []:
        seeds = list(range(k))
        walls1, walls_b, cpus1, cpus_b = [], [], [], []
        same = True
        for _ in range(args.repeats):
            w0, c0 = time.perf_counter(), time.thread_time()
            ones = [run_one(spec, s) for s in seeds]
            w1, c1 = time.perf_counter(), time.thread_time()
            many = run_batch(spec, seeds)
            w2, c2 = time.perf_counter(), time.thread_time()
            walls1.append(w1 - w0)
            cpus1.append(c1 - c0)
            walls_b.append(w2 - w1)
            cpus_b.append(c2 - c1)
            same = same and _rows_equal(ones, many) and all(r.ok for r in many)
        m1, mb = statistics.median(walls1), statistics.median(walls_b)
        c1m, cbm = statistics.median(cpus1), statistics.median(cpus_b)
        print(
            f"{k:>4} {m1:>8.2f} {c1m:>8.2f}s {mb:>8.2f} {cbm:>8.2f}s "
            f"{m1 / mb:>6.2f} ({c1m / cbm:.2f}) {'same' if same else 'DIFFER':>6}"
        )
    top = max(int(x) for x in args.sizes.split(","))
    if args.stages:
        _stages(spec.scene, top, args.seconds, args.perturb)
    if args.steady:
        _steady(spec.scene, top, args.seconds, args.perturb, args.steady)


if __name__ == "__main__":
    main()
