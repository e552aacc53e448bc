"""Benchmark: how long a scene takes to build, from 6 to 1,000 drones.

For each swarm size N it builds the mission of ``scripts/bench.py`` (a grid formation,
3 m spacing) with 20 spheres and times, in one process, medians over the repeats:

- ``new``: :func:`mjswarm.scene.builder.build_scene`, what every run uses (the start
  and formation checks, the drones' MJCF text parsed in parts of 125 drones, compile,
  the MJCF written from one stand-in drone); ``checks`` the start and formation checks
  alone (part of ``new``);
- ``1-piece``: :func:`build_spec` (the drones' text parsed in one piece, the spec
  :func:`build_spec` returns) compiled and written with ``to_xml``;
- ``old``: the same with ``build_spec(..., reference=True)``, every drone attached with
  ``MjSpec.attach_body`` (the reference the fast path is tested against; one repeat above
  ``--old-max`` drones, skipped with ``--no-old``);
- ``floor``: ``mujoco.MjModel.from_xml_string`` of the scene's own MJCF, MuJoCo's
  parse-and-compile of the same text, the least any MJCF build can cost.

    python scripts/bench_build.py                     # 6, 100, 256, 1000 drones
    python scripts/bench_build.py --sizes 6,100 --repeats 5 --no-old
    python scripts/bench_build.py --startup scenes/hexagon_dynamic.xml --sizes none

``--startup SCENE`` also times ``mjswarm sim SCENE --duration 0.01`` as a whole (fresh
processes, median) and, in a fresh process, its parts: the interpreter alone, the imports
a run needs (``mjswarm.cli``, ``mujoco``, ``mjswarm.experiments.runs``,
``mjswarm.sim.simulation``), loading the scene (:func:`mjswarm.experiments.runs.prepare`:
parse, compile, the rebuild check), ``Simulation(scene)`` and the first tick.

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
for p in (ROOT, ROOT / "scripts"):
    if str(p) not in sys.path:  # runnable from a checkout, installed or not
        sys.path.insert(0, str(p))


def mission(n: int, obstacles: int) -> Any:
    """The benchmark's mission for ``n`` drones with its first ``obstacles`` spheres."""
    from bench import swarm_mission

    from mjswarm.scene.mission import mission_from_dict

    data = swarm_mission(n)
    data["obstacles"] = data["obstacles"][:obstacles]
    while len(data["obstacles"]) < obstacles:  # small swarms: more spheres down the corridor
        k = len(data["obstacles"])
        data["obstacles"].append({"radius": 1.0, "pos": [20.0 + 3.0 * k, 0.0, 20.0]})
    data["description"] = f"build benchmark: {n} drones, {obstacles} obstacles"
    return mission_from_dict(data, origin=f"bench_{n}")


def time_new(m: Any) -> dict[str, float]:
    """``build_scene`` (what every run uses), and its checks alone."""
    from mjswarm.scene.builder import _check_formation, _check_starts, build_scene

    t0 = time.perf_counter()
    build_scene(m)
    t1 = time.perf_counter()
    _check_starts(m, 0.35)
    _check_formation(m, 0.35)
    t2 = time.perf_counter()
    return {"new": t1 - t0, "checks": t2 - t1}


def time_one_piece(m: Any) -> float:
    """``build_spec`` (the drones' text parsed in one piece), compiled and written."""
    from mjswarm.scene.builder import build_spec

    t0 = time.perf_counter()
    spec = build_spec(m)
    spec.compile()
    spec.to_xml()
    return time.perf_counter() - t0


def time_old(m: Any) -> float:
    from mjswarm.scene.builder import build_spec

    t0 = time.perf_counter()
    spec = build_spec(m, reference=True)
    spec.compile()
    spec.to_xml()
    return time.perf_counter() - t0


def time_floor(xml: str) -> float:
    import mujoco

    t0 = time.perf_counter()
    mujoco.MjModel.from_xml_string(xml)
    return time.perf_counter() - t0


_STARTUP_CHILD = """
import sys, time, json
t0 = time.perf_counter()
import mjswarm.cli, mjswarm.cli.sim, mujoco
from mjswarm.experiments.runs import prepare
from mjswarm.sim.simulation import Simulation
t1 = time.perf_counter()
scene = prepare(sys.argv[1])
t2 = time.perf_counter()
sim = Simulation(scene)
t3 = time.perf_counter()
sim.step()
t4 = time.perf_counter()
times = {"import": t1 - t0, "load": t2 - t1, "Simulation()": t3 - t2, "first tick": t4 - t3}
print(json.dumps(times))
"""


def startup(scene: str, repeats: int) -> None:
    """Print the start-up of ``mjswarm sim SCENE`` and its parts (fresh processes)."""
    import json
    import subprocess

    def wall(cmd: list[str]) -> float:
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        return time.perf_counter() - t0

    exe = sys.executable
    whole = [exe, "-m", "mjswarm", "sim", scene, "--duration", "0.01"]
    total = statistics.median(wall(whole) for _ in range(repeats))
    bare = statistics.median(wall([exe, "-c", "pass"]) for _ in range(repeats))
    parts = []
    for _ in range(repeats):
        out = subprocess.run(
            [exe, "-c", _STARTUP_CHILD, scene], check=True, capture_output=True, text=True, cwd=ROOT
        ).stdout
        parts.append(json.loads(out.strip().splitlines()[-1]))
    print(f"start-up of `mjswarm sim {scene} --duration 0.01`, medians of {repeats}:")
    print(f"  {'whole command':<16} {total:6.3f} s")
    print(f"  {'interpreter':<16} {bare:6.3f} s")
    for key in parts[0]:
        print(f"  {key:<16} {statistics.median(p[key] for p in parts):6.3f} s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="6,100,256,1000", help="comma list of N")
    ap.add_argument("--obstacles", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--old-max", type=int, default=256, help="one old repeat above this N")
    ap.add_argument("--no-old", action="store_true", help="skip the attach_body reference")
    ap.add_argument("--startup", metavar="SCENE", help="also time `mjswarm sim SCENE` start-up")
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(",") if x.strip() and x != "none"]
    if args.startup:
        startup(args.startup, args.repeats)
    if not sizes:
        return 0

    from mjswarm.scene.builder import build_scene

    build_scene(mission(2, 1))  # imports and the airframe's one-off check out of the timings
    header = f"{'N':>5} {'new s':>7} {'checks':>7} {'1-piece':>8} {'floor s':>8}"
    header += f" {'new/floor':>9} {'old s':>7} {'old/new':>8}"
    print(header)
    for n in sizes:
        m = mission(n, args.obstacles)
        xml = build_scene(m).xml
        new = [time_new(m) for _ in range(args.repeats)]
        med = {k: statistics.median(r[k] for r in new) for k in new[0]}
        piece = statistics.median(time_one_piece(m) for _ in range(args.repeats))
        floor = statistics.median(time_floor(xml) for _ in range(args.repeats))
        old = float("nan")
        if not args.no_old:
            reps = args.repeats if n <= args.old_max else 1
            old = statistics.median(time_old(m) for _ in range(reps))
        print(
            f"{n:>5} {med['new']:>7.3f} {med['checks']:>7.3f} {piece:>8.3f} {floor:>8.3f} "
            f"{med['new'] / floor:>9.2f} {old:>7.2f} {old / med['new']:>8.1f}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
