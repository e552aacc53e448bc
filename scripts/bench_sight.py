"""Cost of one line-of-sight call, beside rays cast for every link, in one process.

Each scene is flown with ``network.line_of_sight`` on (the paper's chain); at every tick
the drones' positions are kept. Then, on those positions, the thread CPU time of
:meth:`LineOfSight.blocked <mjswarm.network.sight.LineOfSight.blocked>` over the chain's
links (its rays only for the segments that meet an obstacle's bounds) and of the plain
cast (one ``mj_multiRay`` per sender over all its links), alternating tick by tick;
prints the median and the mean [us] of each and their ratio, and checks that both give
the same answers.

    python scripts/bench_sight.py
    python scripts/bench_sight.py --scenes scenes/forest_guided.xml --ticks 2000
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np


def _every_ray(
    sight: object, pos: np.ndarray, sender: np.ndarray, receiver: np.ndarray
) -> np.ndarray:
    """The plain cast: every link's ray, one ``mj_multiRay`` per sender."""
    out = np.zeros(sender.size, dtype=bool)
    for s in np.unique(sender):
        rows = np.flatnonzero(sender == s)
        vec = pos[receiver[rows]] - pos[s]
        geomid = np.zeros(rows.size, dtype=np.int32)
        dist = np.zeros(rows.size)
        length = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        mujoco.mj_multiRay(
            sight.model, sight.data, pos[s].copy(), vec.reshape(-1), sight._groups, 1, -1,  # type: ignore[attr-defined]
            geomid, dist, None, rows.size, float(length.max()) + 1.0,
        )  # fmt: skip
        out[rows] = (geomid >= 0) & (dist >= 0.0) & (dist < 1.0) & (length > 0)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", default="scenes/hexagon_static.xml,scenes/forest_guided.xml")
    parser.add_argument("--ticks", type=int, default=1500)
    args = parser.parse_args()
    import mjswarm
    from mjswarm.planning.consensus import default_adjacency

    for name in args.scenes.split(","):
        mission = dict(mjswarm.load_scene(name).mission.source)
        mission["network"] = {"line_of_sight": True}
        sim = mjswarm.Simulation(mjswarm.build_scene(mjswarm.mission_from_dict(mission)))
        sight = sim.sight
        assert sight is not None
        poses = []
        for _ in range(args.ticks):
            sim.step()
            poses.append(sim.drone_state().pos.copy())
        adj = default_adjacency(sim.n, leader=int(sim.mission.drones.leader))
        receiver, sender = np.nonzero(adj)
        fast, plain = [], []
        sight.blocked(poses[0], sender, receiver)  # compiled before the clock runs
        for pos in poses:
            t0 = time.thread_time()
            got = sight.blocked(pos, sender, receiver)
            t1 = time.thread_time()
            want = _every_ray(sight, pos, sender, receiver)
            t2 = time.thread_time()
            fast.append(t1 - t0)
            plain.append(t2 - t1)
            if not np.array_equal(got, want):
                raise SystemExit(f"{name}: the answers differ at one tick")
        geoms = sight.geoms.size
        print(f"{name}: {sim.n} drones, {sender.size} links, {geoms} obstacle geoms, "
              f"{len(poses)} ticks (same answers)")  # fmt: skip
        for label, ts in (("bounds, then rays", fast), ("every link's ray", plain)):
            print(f"  {label:>18}: median {np.median(ts) * 1e6:6.1f} us, mean "
                  f"{np.mean(ts) * 1e6:6.1f} us")  # fmt: skip
        print(f"  {'ratio':>18}: median x{np.median(fast) / np.median(plain):4.2f}, mean "
              f"x{np.mean(fast) / np.mean(plain):4.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
