"""Cost of the potential field per call, and of its compilation at start-up.

Per call (one process, interleaved, medians of thread CPU time over batches of 20 calls),
at each swarm size:

- ``apf_velocity``: the paper planner's call (no sphere obstacles, the surface term given,
  all drone pairs below 1,024 pairs, a k-d tree's candidates from there on);
- ``surface_gradient``: three surface pairs per drone (two touching spheres, a plane);
- ``np.multiply``: one NumPy call on two (N, 3) arrays, the baseline: what one NumPy
  call costs on this machine now;
- ``empty kernel``: a compiled function of six arrays that returns at once (Numba's
  dispatch floor; what any compiled call costs);
- ``jax.jit floor`` (with ``--jax``, where JAX imports): a jitted ``x * y`` on two (N, 3)
  arrays on the CPU, ``block_until_ready`` included (JAX's dispatch floor).

``--plan SCENE`` times the paper planner's whole tick (``MissionPlanner.plan``, which calls
the field, the surface field and the speed limits) after 5 s of SCENE, beside the same
``np.multiply``.

``--startup`` times fresh processes instead: ``import`` of the field and its first call,
with an empty compilation cache (``NUMBA_CACHE_DIR`` a new folder) and again with that
cache filled by the first.

    python scripts/bench_apf.py [--sizes 6,100] [--repeats 3000] [--jax]
    python scripts/bench_apf.py --plan scenes/hexagon_dynamic.xml
    python scripts/bench_apf.py --startup
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

#: calls per timed sample (thread CPU time has a coarse tick)
BATCH = 20

FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.avoidance import apf_velocity
t1 = time.perf_counter()
p = np.zeros((6, 3)) + np.arange(6)[:, None]
apf_velocity(p, p, p + 1.0, p, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
             drone_radius=0.3, settings=APFSettings(), surface_gradient=p)
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def _case(n: int, seed: int = 0) -> tuple[Any, ...]:
    rng = np.random.default_rng(seed)
    side = 3.0 * n ** (1.0 / 3.0) * 1.5  # about one drone per 3.4 m^3: neighbours in reach
    p = rng.uniform(0.0, side, (n, 3))
    v = rng.normal(size=(n, 3))
    k = 3 * n
    drone = np.repeat(np.arange(n), 3)
    direction = rng.normal(size=(k, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    dist = rng.uniform(0.1, 4.0, k)
    point = p[drone] + direction * (dist + 0.3)[:, None]
    inset = np.tile([1.5, 0.8, 0.0], n)
    return p, v, drone, dist, direction, point, np.zeros((k, 3)), inset


def _per_call(sizes: list[int], repeats: int, with_jax: bool) -> None:
    from numba import njit

    from mjswarm.planning.apf import APFSettings, surface_gradient
    from mjswarm.planning.avoidance import apf_velocity

    @njit(cache=False)
    def empty(a: Any, b: Any, c: Any, d: Any, e: Any, f: Any) -> float:
        return 0.0

    jit_mul: Any = None
    if with_jax:
        try:
            import jax

            jax.config.update("jax_platforms", "cpu")
            jit_mul = jax.jit(lambda x, y: x * y)
        except ImportError:
            print("jax does not import here: no jax row")
    settings = APFSettings()
    print(f"median thread CPU time per call [us], {repeats} interleaved batches of {BATCH}")
    print(f"{'N':>5} {'apf_velocity':>13} {'surface_grad':>13} {'np.multiply':>12} "
          f"{'empty kernel':>13}{'  jax.jit floor' if jit_mul is not None else ''}")  # fmt: skip
    for n in sizes:
        med = _measure(n, repeats, settings, surface_gradient, apf_velocity, empty, jit_mul)
        row = f"{n:>5} {med['apf']:>13.2f} {med['surf']:>13.2f} {med['mul']:>12.2f} "
        row += f"{med['empty']:>13.2f}"
        if "jax" in med:
            row += f" {med['jax']:>14.2f}"
        print(row + f"   (apf / np.multiply {med['apf'] / med['mul']:.1f})")


def _measure(
    n: int,
    repeats: int,
    settings: Any,
    surface_gradient: Any,
    apf_velocity: Any,
    empty: Any,
    jit_mul: Any,
) -> dict[str, float]:
    """Median time per call [us] of each function at ``n`` drones (batches of BATCH)."""
    none3, none1 = np.zeros((0, 3)), np.zeros(0)
    p, v, drone, dist, direction, point, svel, inset = _case(n)
    goal = p + 1.0
    surf = surface_gradient(
        p, v, drone, dist, direction, point, svel, inset, drone_radius=0.3, settings=settings
    )
    fns: dict[str, Callable[[], Any]] = {
        "apf": lambda: apf_velocity(
            p, v, goal, v, none3, none3, none1, drone_radius=0.3, settings=settings,
            surface_gradient=surf,
        ),
        "surf": lambda: surface_gradient(
            p, v, drone, dist, direction, point, svel, inset, drone_radius=0.3,
            settings=settings, measured_at=p,
        ),
        "mul": lambda: np.multiply(p, v),
        "empty": lambda: empty(p, v, goal, p, v, goal),
    }  # fmt: skip
    if jit_mul is not None:
        xj, yj = jit_mul(p, v), jit_mul(v, p)
        fns["jax"] = lambda: jit_mul(xj, yj).block_until_ready()
    for fn in fns.values():
        fn()  # compile, warm
    return _medians_us(fns, repeats)


def _medians_us(fns: dict[str, Callable[[], Any]], repeats: int) -> dict[str, float]:
    """Each function's median time per call [us] over ``repeats`` rounds of ``BATCH`` calls,
    the functions alternating within a round (thread CPU time)."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.thread_time_ns()
            for _ in range(BATCH):
                fn()
            times[k].append((time.thread_time_ns() - t0) / BATCH)
    return {k: float(np.median(t)) / 1e3 for k, t in times.items()}


def _plan(scene_path: str, repeats: int) -> None:
    import mjswarm

    sim = mjswarm.Simulation(mjswarm.load_scene(scene_path))
    sim.run(5.0)
    planner = sim.planner
    state, world = sim.drone_state(), sim.world_state()
    a = np.zeros((state.n, 3))
    fns: dict[str, Callable[[], Any]] = {
        "plan": lambda: planner.plan(state, world),  # moves the planner's references on
        "mul": lambda: np.multiply(a, a),
    }
    med = _medians_us(fns, repeats)
    print(
        f"{scene_path}: plan {med['plan']:.1f} us, np.multiply {med['mul']:.2f} us "
        f"(plan / np.multiply {med['plan'] / med['mul']:.0f}), medians of {repeats} batches"
    )


def _startup(runs: int) -> None:
    import mjswarm

    # the children import the mjswarm this process imports, whatever their folder
    root = str(Path(mjswarm.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")])
    print(f"fresh process: import of the field, its first call [s] ({root})")
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        for k in range(runs):
            out = subprocess.run(
                [sys.executable, "-c", FIRST_CALL],
                env=env,
                capture_output=True,
                text=True,
                cwd=cache,
            )
            if out.returncode != 0:
                raise SystemExit(out.stderr)
            imp, first = out.stdout.split()
            label = "cold cache" if k == 0 else "warm cache"
            print(f"{label}: import {imp} s, first call {first} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="6,100", help="swarm sizes, comma-separated")
    parser.add_argument("--repeats", type=int, default=3000)
    parser.add_argument("--jax", action="store_true", help="add JAX's dispatch floor")
    parser.add_argument("--startup", action="store_true", help="time fresh processes instead")
    parser.add_argument("--plan", metavar="SCENE", help="time the planner's tick in SCENE instead")
    parser.add_argument("--runs", type=int, default=4, help="--startup: processes (first cold)")
    args = parser.parse_args()
    if args.startup:
        _startup(args.runs)
    elif args.plan:
        _plan(args.plan, args.repeats)
    else:
        _per_call([int(s) for s in args.sizes.split(",")], args.repeats, args.jax)


if __name__ == "__main__":
    main()
