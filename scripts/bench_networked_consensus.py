"""Cost of one step of the followers' consensus: the central exact law
(:class:`~mjswarm.planning.consensus.ConsensusPlanner`) beside each follower's own law over
the network (:class:`~mjswarm.planning.networked.NetworkedConsensus`, its exchange
included), in the same process.

For each swarm size, the paper's chain on a line of slots 2 m apart, the leader at 1 m/s;
laws timed: ``central``; ``ideal`` (networked, the ideal network); ``lossy`` (networked,
100 ms constant delay, 30 % independent loss).  Each is warmed up for 100 steps, then timed
over repeats of ``--ticks`` steps, alternating laws; thread CPU time per step, medians.

    python scripts/bench_networked_consensus.py
    python scripts/bench_networked_consensus.py --drones 6,100 --repeats 9

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

from mjswarm.network import Network, network_settings
from mjswarm.planning.consensus import ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.planning.networked import MESSAGE_DIM, NetworkedConsensus

DT = 0.01
LAWS = ("central", "ideal", "lossy")
LOSSY = {
    "delay": {"type": "constant", "delay": 0.1},
    "loss": {"type": "bernoulli", "probability": 0.3},
}


def _law(kind: str, n: int) -> tuple[Any, bool]:
    offsets = np.zeros((n, 3))
    offsets[:, 0] = -2.0 * np.arange(n)
    form = Formation.from_offsets(offsets, leader=0, drone_radius=0.2)
    if kind == "central":
        law: Any = ConsensusPlanner(form)
        law.reset(offsets + 0.5, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0)
        return law, False
    net = Network(network_settings(LOSSY if kind == "lossy" else {}), n, dim=MESSAGE_DIM)
    law = NetworkedConsensus(form, network=net)
    law.reset(offsets + 0.5, leader_pos=np.zeros(3), leader_vel=np.zeros(3), leader_yaw=0.0, dt=DT)
    return law, True


def _steps(law: Any, networked: bool, start: int, count: int) -> int:
    zero, vel = np.zeros(3), np.array([1.0, 0.0, 0.0])
    for k in range(start, start + count):
        t = k * DT
        extra = {"time": t} if networked else {}
        law.step(np.array([t, 0.0, 0.0]), vel, leader_acc=zero, leader_jerk=zero,
                 leader_yaw=0.0, leader_yaw_rate=0.0, dt=DT, **extra)  # fmt: skip
    return start + count


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--drones", default="6,25,100")
    parser.add_argument("--ticks", type=int, default=200, help="steps per repeat")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    print(f"{'drones':>6}  " + "  ".join(f"{k + ' [us]':>12}" for k in LAWS) + "  ratios")
    for n in (int(x) for x in args.drones.split(",")):
        laws = {k: _law(k, n) for k in LAWS}
        clock = dict.fromkeys(LAWS, 1)
        for k, (law, networked) in laws.items():
            clock[k] = _steps(law, networked, clock[k], 100)
        times: dict[str, list[float]] = {k: [] for k in LAWS}
        for _ in range(args.repeats):
            for k, (law, networked) in laws.items():
                t0 = time.thread_time()
                clock[k] = _steps(law, networked, clock[k], args.ticks)
                times[k].append((time.thread_time() - t0) / args.ticks * 1e6)
        med = {k: statistics.median(v) for k, v in times.items()}
        ratios = ", ".join(f"{k} {med[k] / med['central']:.1f}x" for k in LAWS[1:])
        print(f"{n:>6}  " + "  ".join(f"{med[k]:>12.1f}" for k in LAWS) + f"  {ratios}")


if __name__ == "__main__":
    main()
