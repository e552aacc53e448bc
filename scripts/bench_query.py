"""Cost of the exact-distance query (:class:`mjswarm.world.geometry.GeometryQuery`), beside
the layout of gaps it replaced, in one process on the same poses.

The query reports every drone-surface and drone-drone pair within its range. It gives the
drone, obstacle and floor geoms half the range of gap each (a pair's gap is the sum); the
layout before gave the drones the whole range and the rest none, which reached obstacles as
far but drone pairs to twice the range (all computed by MuJoCo, then dropped). For each
scene the script flies a second, then times both layouts on that state, alternating, and
checks they list the same pairs at the same distances. A third query reads the contact list
as MuJoCo gives it, without recomputing by ``mj_geomDistance`` the pairs that have no closed
form (the query before that fix): the script times it too and prints how far its distances
were off. A fourth makes the recomputing calls of ``mj_geomDistance`` one by one from Python
(where the compiled kernel cannot call the function itself,
:mod:`mjswarm.kernels.mujoco_c`): the script times it and checks it gives the same bits.

    python scripts/bench_query.py                       # six drones and 100 drones
    python scripts/bench_query.py --scenes scenes/forest_guided.xml --repeats 200
    python scripts/bench_query.py --scenes bench1000 --repeats 20   # scripts/bench.py's scene

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def _scene(name: str):  # noqa: ANN202 - a Scene
    import mjswarm
    from mjswarm.experiments.worlds import WORLDS

    if name.startswith("bench") and name[5:].isdigit():  # scripts/bench.py's N-drone scene
        import sys
        from pathlib import Path

        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import bench

        _, mission, _ = bench.build(int(name[5:]), duration=5.0)
        return mjswarm.build_scene(mission)
    if name == "spheres100":
        raw = WORLDS.get("spheres")(0, count=20, drones=100, shape="square")
        raw.setdefault("planner", {})["type"] = "guided"
        return mjswarm.build_scene(mjswarm.mission_from_dict(raw))
    return mjswarm.load_scene(name)


def _old_layout(query, geoms) -> None:  # noqa: ANN001
    """The layout before: the whole range on the drones, no gap on the surfaces."""
    m = query.model
    surfaces = [g for gs in geoms.obstacles for g in gs]
    if geoms.floor >= 0:
        surfaces.append(geoms.floor)
    m.geom_gap[np.asarray(surfaces, dtype=np.intp)] = 0.0
    m.geom_gap[np.asarray(geoms.drones, dtype=np.intp)] = query.range


def _contacts_only(query) -> None:  # noqa: ANN001
    """The reading before the exact recompute: every pair's distance from the contact list."""
    query._recompute = np.zeros_like(query._recompute)


def _pairs(prox) -> np.ndarray:  # noqa: ANN001
    p = prox.pairs
    rows = np.c_[p.drone, p.other, p.dist]
    return rows[np.lexsort((rows[:, 1], rows[:, 0]))]


def main() -> None:
    import mjswarm
    from mjswarm.sim.simulation import scene_geoms
    from mjswarm.world.geometry import GeometryQuery

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", default="scenes/hexagon_dynamic.xml,spheres100")
    parser.add_argument("--repeats", type=int, default=100, help="timed queries per layout")
    args = parser.parse_args()
    for name in args.scenes.split(","):
        scene = _scene(name)
        sim = mjswarm.Simulation(scene)
        sim.run(1.0)
        geoms = scene_geoms(scene.model, scene.mission)
        kw = {
            "drone_geoms": geoms.drones,
            "obstacle_geoms": geoms.obstacles,
            "floor_geom": geoms.floor,
            "range": sim.geometry.range,
        }
        new, old = GeometryQuery(scene.model, **kw), GeometryQuery(scene.model, **kw)
        raw = GeometryQuery(scene.model, **kw)
        calls = GeometryQuery(scene.model, **kw)
        calls._geom_distance = 0  # mj_geomDistance called from Python, pair by pair
        _old_layout(old, geoms)
        _contacts_only(raw)
        a, b = _pairs(new.query(sim.data)), _pairs(old.query(sim.data))
        same = a.shape == b.shape and np.array_equal(a[:, :2], b[:, :2])
        err = float(np.abs(a[:, 2] - b[:, 2]).max()) if same and a.size else 0.0
        c = _pairs(raw.query(sim.data))
        # pairs listed by both (a pair the contact list misread past the range is not)
        ka, kc = a[:, 0] * 1e6 + a[:, 1], c[:, 0] * 1e6 + c[:, 1]
        both_a, both_c = np.isin(ka, kc), np.isin(kc, ka)
        off = np.abs(a[both_a, 2] - c[both_c, 2])
        fast, slow = new.query(sim.data).pairs, calls.query(sim.data).pairs
        bits = all(
            np.array_equal(getattr(fast, k), getattr(slow, k))
            for k in ("drone", "other", "dist", "point_drone", "point_other", "direction")
        )
        times: dict[str, list[float]] = {
            "now": [], "before": [], "contacts only": [], "python calls": []
        }  # fmt: skip
        queries = (("now", new), ("before", old), ("contacts only", raw), ("python calls", calls))
        for _ in range(args.repeats):
            for key, q in queries:
                t0 = time.thread_time()
                q.query(sim.data)
                times[key].append(time.thread_time() - t0)
        med = {k: statistics.median(v) * 1e6 for k, v in times.items()}
        print(
            f"{name}: {sim.n} drones, range {sim.geometry.range:.1f} m, {len(a)} pairs in range"
            f" (same pairs: {same}, largest distance difference {err:.1e} m)"
        )
        for key, q in (("before", old), ("contacts only", raw), ("python calls", calls),
                       ("now", new)):  # fmt: skip
            print(f"  {key:>13}: {med[key]:8.0f} us per query, {q.data.ncon:5d} contacts computed")
        ratio = med["python calls"] / med["now"]
        print(f"  ratio python calls / now: {ratio:.2f} (same bits: {bits})")
        print(f"  ratio before / now: {med['before'] / med['now']:.2f}")
        print(
            f"  ratio contacts only / now: {med['contacts only'] / med['now']:.2f};"
            f" contacts only misread {int((off > 1e-6).sum())} of {len(off)} pairs,"
            f" by up to {float(off.max()) if off.size else 0.0:.1e} m"
        )


if __name__ == "__main__":
    main()
