"""Benchmark: the full control loop beside bare ``mj_step`` of the same model, and calls per tick.

For one scene (default ``scenes/hexagon_dynamic.xml``, its paper planner, ideal physics,
headless with a :class:`~mjswarm.io.record.Recorder` as ``mjswarm sim --headless`` runs it)
it measures, in one process:

- ``full``: :meth:`Simulation.run` over a block of control ticks, per tick [us] (the
  simulating thread's CPU time, steadier than wall time on a shared machine; ``--clock
  wall`` for wall time);
- ``bare``: ``mujoco.mj_step`` of the same model, ``substeps`` times per tick, on a copy of
  the run's data taken at the block's start (the rotors' last wrench held in
  ``qfrc_applied``), per tick [us];
- ``ratio``: bare / full of each block (1.0: the loop costs nothing beyond MuJoCo's step),
  and the real-time factors; medians over the blocks, full and bare blocks interleaved;
- ``calls/tick``: cProfile's count of function calls per control tick (every call it sees:
  Python functions and built-ins), the difference of a run of ``2 T`` and of ``T`` ticks
  over ``T`` (so that the run's set-up cancels), the same count by stage (state view,
  world, planner, controller, mixer, physics, crash checks, recorder, the loop), and the
  top entries by count.

``--tree PATH`` measures another checkout too (for example ``--tree ../main``): this
script runs on each checkout's package in its own process, the checkouts alternating over
``--rounds`` rounds, and a summary prints the medians side by side; each process's ratio
is against its own bare step.

    python scripts/bench_tick.py                         # 5 blocks of 200 ticks
    python scripts/bench_tick.py --tree ../main --rounds 5   # against main, alternating

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # runnable from a checkout, installed or not
    sys.path.insert(0, str(ROOT))


def _sim(scene: str, physics: str, planner: str) -> tuple[Any, Any]:
    from mjswarm.experiments.runs import prepare
    from mjswarm.sim.simulation import Simulation

    prep = prepare(scene, physics=physics, planner=planner)
    return prep, Simulation(prep)


#: the clock of the timed blocks (``--clock``)
CLOCKS = {"cpu": time.thread_time, "wall": time.perf_counter}
clock = time.thread_time


def _run(prep: Any, sim: Any, ticks: int) -> float:
    """Time of ``ticks`` control ticks with a recorder attached [s]."""
    from mjswarm.io.record import Recorder

    rec = Recorder.for_scene(prep, duration=ticks * sim.dt_control)
    t0 = clock()
    sim.run(ticks * sim.dt_control, [rec])
    return clock() - t0


def _bare(sim: Any, ticks: int) -> float:
    """Time of ``ticks * substeps`` bare ``mj_step`` from a copy of the run's data [s]."""
    import mujoco

    m = sim.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, sim.data)
    steps = ticks * sim.substeps
    step = mujoco.mj_step
    t0 = clock()
    for _ in range(steps):
        step(m, d)
    return clock() - t0


def _calls(prep: Any, sim: Any, ticks: int) -> tuple[float, float, list[tuple[int, str]]]:
    """cProfile's calls per tick (all; Python-level only) and the top entries of a 2T run."""

    def count(t: int) -> tuple[int, int, pstats.Stats]:
        sim.reset()
        prof = cProfile.Profile()
        prof.enable()
        _run(prep, sim, t)
        prof.disable()
        st = pstats.Stats(prof)
        raw = st.stats  # type: ignore[attr-defined]
        total = sum(v[1] for v in raw.values())
        python = sum(v[1] for k, v in raw.items() if k[0] != "~")
        return total, python, st

    one, one_py, _ = count(ticks)
    two, two_py, st = count(2 * ticks)
    raw = st.stats  # type: ignore[attr-defined]
    top = sorted(raw.items(), key=lambda kv: -kv[1][1])[:15]
    rows = [
        (v[1], f"{Path(k[0]).name if k[0] != '~' else ''}:{k[1]}({k[2]})" if k[0] != "~" else k[2])
        for k, v in top
    ]
    return (two - one) / ticks, (two_py - one_py) / ticks, rows


def _stage_calls(prep: Any, sim: Any, ticks: int) -> dict[str, float]:
    """Calls per tick by stage: each call (Python or built-in) is charged to the innermost
    stage function running (``sys.setprofile``, the events cProfile counts), else the loop."""
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    def code(f: Any) -> Any:
        return getattr(f, "__code__", None)

    stages = {
        code(Simulation.drone_state): "state view",
        code(Simulation.world_state): "world (scripts, geometry query)",
        code(type(sim.planner).plan): "planner",
        code(type(sim.controller).compute): "controller",
        code(type(sim.controller).applied): "controller",
        code(type(sim.mixer).__call__): "mixer",
        code(Simulation._physics): "actuation + physics",
        code(Simulation._end_tick): "crash checks",
        code(Recorder.after_tick): "recorder",
    }
    if sim.safety is not None:
        stages[code(type(sim.safety).apply)] = "safety filter"
    stages.pop(None, None)
    counts: dict[str, int] = {}
    stack: list[str | None] = []

    def owner() -> str:
        for name in reversed(stack):
            if name is not None:
                return name
        return "loop (run, tick parts, divergence)"

    def prof(frame: Any, event: str, arg: Any) -> None:
        del arg
        if event == "call":
            who = owner()
            counts[who] = counts.get(who, 0) + 1
            stack.append(stages.get(frame.f_code))
        elif event == "c_call":
            who = owner()
            counts[who] = counts.get(who, 0) + 1
        elif event == "return" and stack:
            stack.pop()

    def count(t: int) -> dict[str, int]:
        counts.clear()
        stack.clear()
        sim.reset()
        rec = Recorder.for_scene(prep, duration=t * sim.dt_control)
        run = sim.run
        sys.setprofile(prof)
        try:
            run(t * sim.dt_control, [rec])
        finally:
            sys.setprofile(None)
        return dict(counts)

    one, two = count(ticks), count(2 * ticks)
    per = {k: (two.get(k, 0) - one.get(k, 0)) / ticks for k in two}
    return dict(sorted(per.items(), key=lambda kv: -kv[1]))


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Time the blocks and count the calls; print them; the figures as a dict."""
    prep, sim = _sim(args.scene, args.physics, args.planner)
    dt = sim.dt_control
    _run(prep, sim, 20)  # warm: caches, compiled kernels
    full, bare, ratio = [], [], []
    for _ in range(args.blocks):
        sim.reset()
        _run(prep, sim, args.ticks // 4)  # into the flight, so the bare copy is airborne
        b = _bare(sim, args.ticks)
        f = _run(prep, sim, args.ticks)
        full.append(f / args.ticks)
        bare.append(b / args.ticks)
        ratio.append(b / f)
    per_tick, per_tick_py, top = _calls(prep, sim, args.calls_ticks)
    by_stage = _stage_calls(prep, sim, args.calls_ticks)
    med_f, med_b = statistics.median(full), statistics.median(bare)
    print(f"tree      {ROOT}")
    print(
        f"scene     {Path(args.scene).name}  planner {args.planner}  physics {args.physics}  "
        f"{args.blocks} blocks x {args.ticks} ticks, {args.clock} time"
    )
    print(
        f"full      {med_f * 1e6:8.1f} us/tick  {dt / med_f:7.1f}x real time  "
        f"(blocks {min(full) * 1e6:.0f}-{max(full) * 1e6:.0f} us)"
    )
    print(f"bare      {med_b * 1e6:8.1f} us/tick  {dt / med_b:7.1f}x real time  (mj_step only)")
    print(
        f"ratio     {statistics.median(ratio):8.3f}  bare/full, median of blocks "
        f"({min(ratio):.3f}-{max(ratio):.3f})"
    )
    print(f"calls     {per_tick:8.1f} per tick (cProfile, all)  {per_tick_py:.1f} Python-level")
    print("calls per tick by stage (each charged to the innermost stage running):")
    for name, n in by_stage.items():
        if n >= 0.05:
            print(f"  {n:7.1f}  {name}")
    if args.top:
        print("top calls per tick:")
        for n, name in top:
            print(f"  {n / (2 * args.calls_ticks):7.2f}  {name}")
    return {
        "tree": str(ROOT),
        "full_us": med_f * 1e6,
        "bare_us": med_b * 1e6,
        "ratio": statistics.median(ratio),
        "calls": per_tick,
        "calls_python": per_tick_py,
        "stages": by_stage,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--scene", default=str(ROOT / "scenes" / "hexagon_dynamic.xml"))
    p.add_argument("--physics", default="ideal")
    p.add_argument("--planner", default="paper")
    p.add_argument("--blocks", type=int, default=5)
    p.add_argument("--ticks", type=int, default=200, help="control ticks per timed block")
    p.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="cpu: this thread's CPU time (steadier on a shared machine); wall: wall time",
    )
    p.add_argument("--calls-ticks", type=int, default=50, help="ticks of the profiled runs")
    p.add_argument("--no-top", dest="top", action="store_false", help="omit the top calls")
    p.add_argument("--tree", action="append", default=[], help="also measure this checkout")
    p.add_argument("--rounds", type=int, default=3, help="with --tree: alternating rounds")
    p.add_argument("--result", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    global clock
    clock = CLOCKS[args.clock]
    if not args.tree:
        got = measure(args)
        if args.result:
            print("RESULT " + json.dumps(got))
        return
    # each checkout in its own process, this script on its package, in alternating rounds
    trees = [*(str(Path(t).resolve()) for t in args.tree), str(ROOT)]
    rest = [
        f"--{k.replace('_', '-')}={v}"
        for k, v in vars(args).items()
        if k in ("scene", "physics", "planner", "blocks", "ticks", "clock", "calls_ticks")
    ]
    results: dict[str, list[dict[str, Any]]] = {t: [] for t in trees}
    for r in range(args.rounds):
        for tree in trees:
            cmd = [sys.executable, __file__, "--as-tree", tree, *rest, "--result"]
            if not (args.top and r == args.rounds - 1):
                cmd.append("--no-top")
            env = dict(os.environ, PYTHONPATH=tree)
            out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
            for line in out.stdout.splitlines():
                if line.startswith("RESULT "):
                    results[tree].append(json.loads(line[7:]))
                else:
                    print(line)
            print()
    print(f"summary: medians of {args.rounds} alternating rounds ({args.clock} time)")
    print(
        f"  {'tree':32s} {'full us':>9s} {'bare us':>9s} {'ratio':>7s} {'calls':>7s} {'python':>7s}"
    )
    for tree, rows in results.items():
        med = {
            k: statistics.median(row[k] for row in rows)
            for k, v in rows[0].items()
            if isinstance(v, float)
        }
        print(
            f"  {tree[-32:]:32s} {med['full_us']:9.1f} {med['bare_us']:9.1f} "
            f"{med['ratio']:7.3f} {med['calls']:7.1f} {med['calls_python']:7.1f}"
        )


if __name__ == "__main__":
    if "--as-tree" in sys.argv:  # this script on another checkout's package
        i = sys.argv.index("--as-tree")
        ROOT = Path(sys.argv[i + 1])
        sys.path.insert(0, str(ROOT))
        del sys.argv[i : i + 2]
    main()
