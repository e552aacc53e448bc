"""Cost per control tick of the planners, side by side in one process.

For each scene and planner (``paper``; ``guided`` with its safety filter, as by default;
``guided`` without it; the baselines ``orca`` and ``flocking``), the same mission is stepped
for a while and the thread CPU time of whole ticks is taken; the planners alternate in
blocks so that a load on the machine falls on all of them alike, after a first block of
each that is not timed (what a process pays once is no tick's cost). Prints the median and the
mean tick [us] (the mean holds the guide's re-plans, a few per second), the worst tick
[ms] (a stall: a re-plan, or something done once in flight), the mean's ratio to
``paper`` (with ``--planners``, to the first one listed) and how fast the run goes against
real time on the mean. ``--network DELAY_MS,LOSS`` adds each planner over that network (a
constant delay, independent loss) beside it, with the ratio of its mean to the same
planner's over the ideal network. ``--sight`` adds each network again with
``line_of_sight`` on (the obstacles' rays between the drones), with the ratio of its mean
to the same network's without.

    python scripts/bench_planners.py                      # hexagon_dynamic and 100 drones
    python scripts/bench_planners.py --scenes scenes/forest_guided.xml --seconds 5
    python scripts/bench_planners.py --scenes scenes/hexagon_dynamic.xml --network 100,0.1
    python scripts/bench_planners.py --planners paper --network 100,0.1   # the paper's only
    python scripts/bench_planners.py --scenes bench100 --planners paper --network 100,0.1
    python scripts/bench_planners.py --scenes scenes/hexagon_static.xml --planners paper \
        --network 0,0.1 --sight

``spheres100`` is 100 drones through 20 spheres (``experiments.worlds``' ``spheres``);
``benchN`` the mission of ``scripts/bench.py`` for N drones.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

VARIANTS = (
    ("paper", None),
    ("guided", True),
    ("guided", False),
    ("orca", None),
    ("flocking", None),
)


def _hundred() -> dict:
    from mjswarm.experiments.worlds import WORLDS

    return WORLDS.get("spheres")(0, count=20, drones=100, shape="square")


def _bench(n: int) -> dict:
    """The mission of ``scripts/bench.py`` for ``n`` drones (its grid and obstacles)."""
    from bench import swarm_mission  # this folder's: the script's own path

    return swarm_mission(n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", default="scenes/hexagon_dynamic.xml,spheres100")
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated per block")
    parser.add_argument("--blocks", type=int, default=3)
    parser.add_argument("--network", default=None, help="DELAY_MS,LOSS: each planner over it too")
    parser.add_argument(
        "--sight", action="store_true", help="each network again with line_of_sight on"
    )
    parser.add_argument(
        "--planners", default=None, help="comma-separated: only these (default: every one)"
    )
    args = parser.parse_args()
    variants: tuple[tuple[str, bool | None], ...] = VARIANTS
    if args.planners:
        names = args.planners.split(",")
        variants = tuple(v for v in VARIANTS if v[0] in names)
        if not variants:
            parser.error(f"--planners: none of {names} in {sorted({v[0] for v in VARIANTS})}")
    import mjswarm

    nets: list[tuple[str, dict | None]] = [("", None)]
    if args.network:
        delay_ms, loss = (float(x) for x in args.network.split(","))
        lossy: dict = {
            "delay": {"type": "constant", "delay": delay_ms / 1000.0},
            "loss": {"type": "bernoulli", "probability": loss},
        }
        nets.append((f"net {args.network}", lossy))
    if args.sight:  # each again, its links cut by the obstacles between the drones
        nets += [
            ((f"{label}, " if label else "") + "sight", {**(net or {}), "line_of_sight": True})
            for label, net in list(nets)
        ]
    for name in args.scenes.split(","):
        sims = {}
        for (planner, safety), (label, net) in ((v, m) for v in variants for m in nets):
            if name == "spheres100":
                mission = _hundred()
            elif name.startswith("bench") and name[5:].isdigit():
                mission = _bench(int(name[5:]))
            else:
                mission = dict(mjswarm.load_scene(name).mission.source)
            mission["planner"] = {**mission.get("planner", {}), "type": planner}
            if safety is not None:
                mission["safety"] = {**mission.get("safety", {}), "enabled": safety}
            if net is not None:
                mission["network"] = net
            scene = mjswarm.build_scene(mjswarm.mission_from_dict(mission))
            sims[(planner, safety, label)] = mjswarm.Simulation(scene)
        first = (*variants[0], "")
        times: dict[tuple, list[float]] = {k: [] for k in sims}
        ticks = int(round(args.seconds * sims[first].mission.timing.control_hz))
        # one block of each untimed first: what a process pays once (the kernels read
        # from their cache, SciPy's modules imported at first use) falls on whichever
        # planner flies first, and is no tick's cost
        for sim in sims.values():
            for _ in range(ticks):
                sim.step()
        for _ in range(args.blocks):
            for key, sim in sims.items():
                for _ in range(ticks):
                    t0 = time.thread_time()
                    sim.step()
                    times[key].append(time.thread_time() - t0)
        n = sims[first].n
        base = float(np.mean(times[first]))
        dt = 1.0 / sims[first].mission.timing.control_hz
        print(f"{name}: {n} drones, {args.blocks} x {ticks} ticks each")
        for key, ts in times.items():
            med, mean, worst = float(np.median(ts)), float(np.mean(ts)), float(np.max(ts))
            label = key[0] if key[1] is None else f"{key[0]}, safety {'on' if key[1] else 'off'}"
            label += f", {key[2]}" if key[2] else ""
            over = ""
            if key[2]:  # against the ideal network, or the same network without sight
                sight = key[2].endswith("sight")
                without = key[2].removesuffix("sight").removesuffix(", ") if sight else ""
                ref = times[(key[0], key[1], without)]
                by_med, by_mean = med / float(np.median(ref)), mean / float(np.mean(ref))
                over = (
                    f", x{by_med:4.2f} (median) x{by_mean:4.2f} (mean) of "
                    f"{'no sight' if sight else 'ideal'}"
                )
            print(
                f"  {label:>40}: median {med * 1e6:7.0f} us, mean {mean * 1e6:7.0f} us per "
                f"tick, worst {worst * 1e3:6.1f} ms, x{mean / base:4.2f} of {first[0]}, "
                f"{dt / mean:5.1f}x real time{over}"
            )


if __name__ == "__main__":
    main()
