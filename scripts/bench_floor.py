"""Benchmark: the physics floor under two of the speed targets, side by side in one process.

Two numbers of docs/performance.md's targets meet here: one world of hexagon_dynamic
headless at least 0.35 of bare ``mj_step`` (full/bare), and 64 worlds at least 8x the
throughput of the same 64 runs one at a time on one worker, on the 2-core machine. A
batch cannot step a world's physics for less than bare MuJoCo does, so the 64 worlds
together run at most at the bare physics' throughput on every core. This script measures
the three figures that bound them, interleaved block by block, thread CPU and wall time:

- ``full``: a whole control tick of one world (``Simulation.run``: planner, MPC, mixer,
  substeps, the tick's end), the paper planner, ideal physics, no recorder;
- ``bare``: the same world's physics alone, ``mj_step1`` + ``mj_step2`` per substep;
- ``bare 64``: 64 worlds (64 seeds, starts perturbed) of bare physics per tick, one
  thread; and ``bare 64 xT`` on T threads (MuJoCo releases the GIL inside its calls).

It prints the measured full/bare, the most that 64 worlds can do together (their bare
throughput, on T threads, or T times the one-thread figure where the machine's other
jobs leave the threads no second core), and what 8x of 64 single runs needs when the
single run meets 0.35: 8 x 0.35 = 2.8 times one world's bare throughput, more than two
cores give.

    python scripts/bench_floor.py                 # 7 blocks of 50 ticks
    python scripts/bench_floor.py --blocks 11 --threads 2

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # runnable from a checkout, installed or not
    sys.path.insert(0, str(ROOT))

#: the single-world target (full/bare) and the 64-world one (x the single runs)
SINGLE_TARGET = 0.35
BATCH_TARGET = 8.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "hexagon_dynamic.xml"))
    parser.add_argument("--worlds", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--blocks", type=int, default=7)
    parser.add_argument("--ticks", type=int, default=50, help="control ticks per block")
    parser.add_argument("--warm", type=float, default=1.0, help="seconds flown first")
    args = parser.parse_args()

    import mujoco

    from mjswarm.experiments.runs import prepare
    from mjswarm.sim.simulation import Simulation

    one = Simulation(prepare(args.scene))
    one.run(args.warm)
    sims = []
    for seed in range(args.worlds):
        sim = Simulation(prepare(args.scene, seed=seed, perturb=1.0))
        sim.run(args.warm)  # airborne, the rotors' last command held
        sims.append(sim)
    sub, dt = one.substeps, one.dt_control
    step1, step2 = mujoco.mj_step1, mujoco.mj_step2

    def bare(ws: list[Any]) -> None:
        for s in ws:
            m, d = s.model, s.data
            for _ in range(sub):
                step1(m, d)
                step2(m, d)

    pool = ThreadPoolExecutor(args.threads)
    parts = [sims[i :: args.threads] for i in range(args.threads)]

    def bare_threads() -> None:
        for f in [pool.submit(bare, p) for p in parts]:
            f.result()

    options = {
        "full": lambda: one.run(dt),
        "bare": lambda: bare([one]),
        f"bare {args.worlds}": lambda: bare(sims),
        f"bare {args.worlds} x{args.threads}": bare_threads,
    }
    wall: dict[str, list[float]] = {k: [] for k in options}
    cpu: dict[str, list[float]] = {k: [] for k in options}
    for _ in range(args.blocks):
        for name, fn in options.items():
            t0, c0 = time.perf_counter(), time.thread_time()
            p0 = time.process_time()
            for _ in range(args.ticks):
                fn()
            wall[name].append((time.perf_counter() - t0) / args.ticks)
            # the threads' CPU is the process's; the others run on this thread
            used = time.process_time() - p0 if "x" in name.split()[-1] else time.thread_time() - c0
            cpu[name].append(used / args.ticks)
    pool.shutdown()

    med = {k: statistics.median(v) * 1e6 for k, v in wall.items()}
    medc = {k: statistics.median(v) * 1e6 for k, v in cpu.items()}
    print(f"{args.scene}, {args.worlds} worlds, {args.threads} threads, {args.blocks} blocks "
          f"of {args.ticks} ticks; load average {os.getloadavg()[0]:.1f}")  # fmt: skip
    print(f"{'':>16} {'wall us/tick':>13} {'CPU us/tick':>12} {'x real time (wall)':>19}")
    for k in options:
        worlds = 1 if k in ("full", "bare") else args.worlds  # simulated seconds, all worlds
        print(f"{k:>16} {med[k]:13.1f} {medc[k]:12.1f} {worlds * dt * 1e6 / med[k]:19.1f}")
    ratio = medc["bare"] / medc["full"]
    per_world = medc[f"bare {args.worlds}"] / args.worlds
    many = med[f"bare {args.worlds} x{args.threads}"]
    one_bare = dt * 1e6 / medc["bare"]  # one world's bare throughput [x real time]
    ceiling = args.worlds * dt * 1e6 / many
    ideal = args.threads * args.worlds * dt * 1e6 / medc[f"bare {args.worlds}"]
    print(f"full/bare (CPU): {ratio:.3f} (target {SINGLE_TARGET})")
    print(f"bare per world among {args.worlds}: {per_world:.1f} us against {medc['bare']:.1f} "
          f"alone (x{per_world / medc['bare']:.2f})")  # fmt: skip
    print(f"{args.worlds} worlds' bare physics together: {ceiling:.0f}x real time measured on "
          f"{args.threads} threads, {ideal:.0f}x if they split perfectly")  # fmt: skip
    need = BATCH_TARGET * SINGLE_TARGET * one_bare
    print(f"8x of single runs at full/bare {SINGLE_TARGET}: {BATCH_TARGET:g} x "
          f"{SINGLE_TARGET} x {one_bare:.0f}x = {need:.0f}x real time; the ceiling is "
          f"{ideal / need:.2f} of it")  # fmt: skip


if __name__ == "__main__":
    main()
