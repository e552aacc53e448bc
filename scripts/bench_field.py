"""Cost of the obstacle field on exact surface distances against the sphere field, per tick.

Six drones in a hexagon in the middle of 60 obstacles of mixed shapes (boxes, cylinders,
spheres), the same scene for both. Per tick:

- ``sphere field``: the paper's field on every obstacle's bounding sphere (what the
  planner evaluated before exact distances): ``apf_velocity`` with centres and radii;
- ``exact field``: the geometry query (MuJoCo's collision pipeline on a copy of the model)
  plus the field on its surface pairs plus ``apf_velocity`` for attraction and drones.

Prints the median of many ticks for each, and their ratio, measured in one process,
interleaved, on CPU time of this thread.

    python scripts/bench_field.py [--repeats 3000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _mission(seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    obstacles = []
    kinds = ("box", "cylinder", "sphere")
    while len(obstacles) < 60:
        x, y = rng.uniform(-14, 14), rng.uniform(-14, 14)
        if np.hypot(x, y) < 6.0:  # leave the formation's space free
            continue
        k = kinds[len(obstacles) % 3]
        if k == "box":
            ob = {"shape": "box", "half_size": [0.5, 1.5, 4.0], "pos": [x, y, 4.0]}
        elif k == "cylinder":
            ob = {"shape": "cylinder", "radius": 0.3, "half_height": 5.0, "pos": [x, y, 5.0]}
        else:
            ob = {"radius": 1.0, "pos": [x, y, 3.0]}
        obstacles.append(ob)
    return {
        "name": "field_bench",
        "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 20]},
        "drones": {
            "start": [[0, 0, 3]]
            + [
                [3 * np.cos(a), 3 * np.sin(a), 3]
                for a in np.linspace(0, 2 * np.pi, 5, endpoint=False)
            ]
        },
        "formation": {"shape": {"name": "hexagon", "spacing": 3.0}},
        "leader": {"path": "hover"},
        "obstacles": obstacles,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3000)
    args = parser.parse_args()
    import mjswarm
    from mjswarm.planning.apf import surface_gradient
    from mjswarm.planning.avoidance import apf_velocity

    scene = mjswarm.build_scene(mjswarm.mission_from_dict(_mission()))
    sim = mjswarm.Simulation(scene)
    planner = sim.planner
    world = sim.world_state()
    state = sim.drone_state()
    settings = planner.settings  # type: ignore[attr-defined]
    r = planner.drone_radius  # type: ignore[attr-defined]
    n = state.n
    goals = state.pos + 1.0
    zeros = np.zeros((n, 3))
    m = world.obstacle_pos.shape[0]
    inset = world.obstacle_inset

    def sphere_field() -> np.ndarray:
        return apf_velocity(
            state.pos, state.vel, goals, zeros, world.obstacle_pos, world.obstacle_vel,
            world.obstacle_radius, drone_radius=r, settings=settings,
        )  # fmt: skip

    def exact_field() -> np.ndarray:
        prox = sim.geometry.query(sim.data)
        surf = prox.surfaces
        solid = surf.other < m
        j = np.where(solid, surf.other, 0)
        grad = surface_gradient(
            state.pos, state.vel, surf.drone, surf.dist, surf.direction, surf.point_other,
            np.where(solid[:, None], world.obstacle_vel[j], 0.0),
            np.where(solid, inset[j], 0.0), drone_radius=r, settings=settings,
        )  # fmt: skip
        return apf_velocity(
            state.pos, state.vel, goals, zeros, np.zeros((0, 3)), np.zeros((0, 3)),
            np.zeros(0), drone_radius=r, settings=settings, surface_gradient=grad,
        )  # fmt: skip

    pairs = len(sim.geometry.query(sim.data).surfaces)
    times: dict[str, list[float]] = {"sphere field": [], "exact field": []}
    fns = {"sphere field": sphere_field, "exact field": exact_field}
    for _ in range(args.repeats):
        for name, fn in fns.items():
            t0 = time.thread_time()
            fn()
            times[name].append(time.thread_time() - t0)
    med = {k: float(np.median(v)) * 1e6 for k, v in times.items()}
    print(f"6 drones, {m} obstacles (boxes, cylinders, spheres), {pairs} surface pairs in range")
    print(f"query range {sim.geometry.range:.1f} m")
    for k, v in med.items():
        print(f"{k:>13}: {v:7.1f} us per tick (median of {args.repeats})")
    print(f"ratio exact / sphere: {med['exact field'] / med['sphere field']:.2f}")


if __name__ == "__main__":
    main()
