"""Benchmark: the cost of the ``realistic`` physics preset against the ideal, per tick.

For each swarm size N it builds the grid mission of ``scripts/bench.py`` (N drones, 3 m
spacing, M = max(4, N // 4) obstacles, 100 Hz control, five 2 ms physics steps) twice in
one process, once with ``physics.preset: ideal`` and once ``realistic`` (motor lag, body
and rotor drag, translational lift, ground effect, downwash, the preset's Dryden
turbulence of 1 m/s, or ``--sigma``: 0 for still air), and measures, interleaved over the
repeats, the medians of:

- ``tick``: the whole control tick (planner, controller, mixer, physics), stopwatch on;
- ``physics``: the simulator's "actuation + physics" stage (where the effects run).

    python scripts/bench_physics.py                   # N = 100, 2 s of flight, 5 repeats
    python scripts/bench_physics.py --sizes 6,100,256 --sigma 0 --seconds 1 --repeats 3

It prints numbers and the ratio realistic / ideal; it is not a test.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
for path in (ROOT, ROOT / "scripts"):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))


def _sim(n: int, preset: str, sigma: float | None) -> Any:
    from bench import swarm_mission

    from mjswarm.scene.builder import build_model
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.sim.simulation import Simulation

    raw = copy.deepcopy(swarm_mission(n))
    raw["physics"]["preset"] = preset
    if preset == "realistic" and sigma is not None:  # None: the preset's turbulence
        raw["physics"]["wind"] = {"turbulence": {"sigma": sigma}}
    mission = mission_from_dict(raw, origin=f"bench_{n}_{preset}")
    return Simulation(build_model(mission), mission)


def _measure(sim: Any, seconds: float) -> dict[str, float]:
    from mjswarm.sim.simulation import Stopwatch, _NoStopwatch

    sim.reset()
    sim.step()  # warm
    sim.stopwatch = Stopwatch(clock=time.thread_time)
    ticks = max(1, int(round(seconds / sim.dt_control)))
    t0 = time.thread_time()
    for _ in range(ticks):
        sim.step()
    wall = time.thread_time() - t0
    totals = sim.stopwatch.totals
    sim.stopwatch = _NoStopwatch()
    return {"tick": wall / ticks, "physics": totals.get("actuation + physics", 0.0) / ticks}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--sizes", default="100", help="comma-separated swarm sizes")
    parser.add_argument("--seconds", type=float, default=2.0, help="flight per repeat [s]")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--sigma",
        type=float,
        default=None,
        help="turbulence sigma [m/s] of the realistic runs (default: the preset's, 1; 0: calm)",
    )
    args = parser.parse_args()
    print(f"{'N':>5} {'ideal tick us':>14} {'realistic tick us':>18} {'ratio':>6} "
          f"{'ideal phys us':>14} {'real phys us':>13}")  # fmt: skip
    for n in (int(s) for s in args.sizes.split(",")):
        sims = {p: _sim(n, p, args.sigma) for p in ("ideal", "realistic")}
        runs: dict[str, list[dict[str, float]]] = {p: [] for p in sims}
        for _ in range(args.repeats):
            for preset, sim in sims.items():  # interleaved: the same machine load for both
                runs[preset].append(_measure(sim, args.seconds))
        med = {
            p: {k: statistics.median(r[k] for r in rs) for k in ("tick", "physics")}
            for p, rs in runs.items()
        }
        i, r = med["ideal"], med["realistic"]
        print(
            f"{n:>5} {i['tick'] * 1e6:>14.0f} {r['tick'] * 1e6:>18.0f} "
            f"{r['tick'] / i['tick']:>6.2f} {i['physics'] * 1e6:>14.0f} {r['physics'] * 1e6:>13.0f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
