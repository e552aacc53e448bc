"""Benchmark: the physics of K worlds per control tick, one at a time and in parallel.

K seeds of one scene (default hexagon_dynamic, ideal physics), each flown a little into
its flight, then the physics of one control tick of all K worlds timed, in one process,
the options interleaved block by block (each block restores every world's full physics
state first, so every option steps the same states):

- ``loop``: the simulator's substep loop (``Simulation._physics``: ``mj_step1``, the
  thrust along the fresh body z axis, ``mj_step2``, the crash monitor's contacts), world
  after world, as ``Batch.run`` flies them today;
- ``loop xT``: the same, the worlds split among T Python threads (MuJoCo releases the
  GIL inside its calls; the NumPy between them holds it);
- ``split bare``: ``mj_step1`` + ``mj_step2`` only, ``substeps`` of each per world (the
  floor of the split step, one core);
- ``split bare xT``: the same on T threads;
- ``query bare``: the MuJoCo part of each world's exact-distance query at the tick's end
  (``copy_poses``: the poses and ``mj_kinematics`` of the query's copy, then
  ``mj_collision``), without its read-back; ``query bare xT`` on T threads;
- ``nstep``: ``mj_step(m, d, nstep=substeps)`` per world, the world-frame thrust held
  for the tick (NOT the simulator's physics: the thrust does not turn with the body
  during the tick, and only the last substep's contacts are seen);
- ``nstep xT``: the same on T threads;
- ``rollout xT``: ``mujoco.rollout`` over the K worlds' models and data with T threads
  of its own (persistent pool), ``qfrc_applied`` held for the tick (the physics of
  ``nstep``).

Medians over the blocks of the wall time per tick of all K worlds [ms], each one's
throughput against ``loop``, and the process's CPU time over the wall time (how many
cores it had: near 1 on one core, up to T where T threads ran at once). ``--check``
also verifies that ``loop xT`` leaves every world's state bit for bit where ``loop``
does.

    python scripts/bench_parallel.py                    # K = 64, T = 2, 15 blocks of 20 ticks
    python scripts/bench_parallel.py --worlds 16 --threads 2,4 --check

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # runnable from a checkout, installed or not
    sys.path.insert(0, str(ROOT))


def _worlds(scene: str, k: int, perturb: float, warm: float) -> list[Any]:
    from mjswarm.experiments.runs import prepare
    from mjswarm.sim.simulation import Simulation

    sims = []
    for seed in range(k):
        sim = Simulation(prepare(scene, seed=seed, perturb=perturb))
        sim.run(warm)  # airborne, the rotors' last command held
        sims.append(sim)
    return sims


def _chunks(items: list[Any], t: int) -> list[list[Any]]:
    return [items[i::t] for i in range(t)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "hexagon_dynamic.xml"))
    parser.add_argument("--worlds", type=int, default=64)
    parser.add_argument("--threads", default="2", help="comma list of thread counts")
    parser.add_argument("--blocks", type=int, default=15)
    parser.add_argument("--ticks", type=int, default=20, help="control ticks per block")
    parser.add_argument("--perturb", type=float, default=1.0)
    parser.add_argument("--warm", type=float, default=1.0, help="seconds flown first")
    parser.add_argument("--check", action="store_true", help="threads vs one: bit for bit")
    args = parser.parse_args()

    import mujoco
    import mujoco.rollout
    import numpy as np

    from mjswarm.world.geometry import copy_poses

    sims = _worlds(args.scene, args.worlds, args.perturb, args.warm)
    k, sub = len(sims), sims[0].substeps
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    saved = []
    for s in sims:
        st = np.empty(mujoco.mj_stateSize(s.model, spec))
        mujoco.mj_getState(s.model, s.data, st, spec)
        saved.append(st)

    def restore() -> None:
        for s, st in zip(sims, saved):
            mujoco.mj_setState(s.model, s.data, st, spec)
            s.crash.start_tick()

    def loop(ws: list[Any]) -> None:
        for s in ws:
            s._physics()

    def split_bare(ws: list[Any]) -> None:
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        for s in ws:
            m, d = s.model, s.data
            for _ in range(sub):
                step1(m, d)
                step2(m, d)

    def query_bare(ws: list[Any]) -> None:
        collide = mujoco.mj_collision
        for s in ws:
            g = s.geometry
            copy_poses(g.model, s.data, g.data)
            collide(g.model, g.data)

    def nstep(ws: list[Any]) -> None:
        step = mujoco.mj_step
        for s in ws:
            step(s.model, s.data, nstep=sub)

    threads = [int(x) for x in args.threads.split(",")]
    pools = {t: ThreadPoolExecutor(t) for t in threads}

    def threaded(fn: Callable[[list[Any]], None], t: int) -> Callable[[], None]:
        parts, pool = _chunks(sims, t), pools[t]

        def run() -> None:
            for f in [pool.submit(fn, p) for p in parts]:
                f.result()

        return run

    # rollout: one initial state per world (its own), qfrc_applied held for the tick
    models = [s.model for s in sims]
    qspec = mujoco.mjtState.mjSTATE_QFRC_APPLIED
    rollers = {t: mujoco.rollout.Rollout(nthread=t) for t in threads}
    rdatas = {t: [mujoco.MjData(models[0]) for _ in range(t)] for t in threads}

    def roll(t: int) -> Callable[[], None]:
        def run() -> None:
            init = np.stack(
                [np.empty(mujoco.mj_stateSize(s.model, spec)) for s in sims]
            )  # fmt: skip
            for i, s in enumerate(sims):
                mujoco.mj_getState(s.model, s.data, init[i], spec)
            ctrl = np.stack([s.data.qfrc_applied.copy() for s in sims])[:, None, :]
            state, _ = rollers[t].rollout(
                models, rdatas[t], init, ctrl, control_spec=qspec, nstep=sub
            )
            for i, s in enumerate(sims):
                mujoco.mj_setState(s.model, s.data, state[i, -1], spec)

        return run

    options: dict[str, Callable[[], None]] = {
        "loop": lambda: loop(sims),
        "split bare": lambda: split_bare(sims),
        "query bare": lambda: query_bare(sims),
        "nstep": lambda: nstep(sims),
    }
    for t in threads:
        options[f"loop x{t}"] = threaded(loop, t)
        options[f"split bare x{t}"] = threaded(split_bare, t)
        options[f"query bare x{t}"] = threaded(query_bare, t)
        options[f"nstep x{t}"] = threaded(nstep, t)
        options[f"rollout x{t}"] = roll(t)

    if args.check:
        outs = {}
        for name in ["loop", *[f"loop x{t}" for t in threads]]:
            restore()
            for _ in range(args.ticks):
                options[name]()
            outs[name] = [np.concatenate([s.data.qpos, s.data.qvel]) for s in sims]
        equal = all(
            all(np.array_equal(a, b) for a, b in zip(outs["loop"], v)) for v in outs.values()
        )
        print(f"threads leave every world's state bit for bit where one does: {equal}")

    times: dict[str, list[float]] = {name: [] for name in options}
    cpus: dict[str, list[float]] = {name: [] for name in options}
    for _ in range(args.blocks):
        for name, fn in options.items():
            restore()
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(args.ticks):
                fn()
            times[name].append((time.perf_counter() - t0) / args.ticks)
            cpus[name].append((time.process_time() - c0) / args.ticks)
    for pool in pools.values():
        pool.shutdown()
    for r in rollers.values():
        r.close()

    base = statistics.median(times["loop"])
    load = os.getloadavg()[0]
    print(
        f"{Path(args.scene).name}: {k} worlds, {sub} substeps a tick, {os.cpu_count()} cores, "
        f"load average {load:.1f}; medians of {args.blocks} blocks of {args.ticks} ticks"
    )
    print(f"{'option':>16} {'ms/tick (all K)':>16} {'us/world':>9} {'x loop':>7} "
          f"{'CPU/wall':>8}  physics")  # fmt: skip
    for name, ts in times.items():
        med = statistics.median(ts)
        cpu = statistics.median(cpus[name])
        kind = "simulator's" if name.startswith("loop") else "bare" if "bare" in name else "other"
        print(
            f"{name:>16} {med * 1e3:>16.3f} {med / k * 1e6:>9.1f} {base / med:>7.2f} "
            f"{cpu / med:>8.2f}  {kind}"
        )


if __name__ == "__main__":
    main()
