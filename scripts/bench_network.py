"""Cost of one network exchange (:meth:`mjswarm.network.Network.exchange`) per control tick,
beside the ideal network's in the same process.

For each swarm size and graph, the drones sit on a 2 m grid; every exchange sends each
drone's 6-number state.  Link models timed: ``ideal`` (the defaults: everything at once),
``delay`` (constant 50 ms), ``bursty`` (exponential delay, 5 ms + mean 50 ms; Gilbert-
Elliott loss, 5 % good -> bad, 30 % bad -> good; log-distance range, exponent 2.7).  Each is
warmed up for 200 exchanges (so messages are in flight), then timed over repeats of
``--ticks`` exchanges, alternating models; thread CPU time, medians.  A second table times
a batch of ``--worlds`` worlds in one network beside as many networks called one by one; a
third, the network's record (:mod:`mjswarm.network.log`): each exchange with it beside the
same network with the record's per-exchange step a no-op.

    python scripts/bench_network.py
    python scripts/bench_network.py --drones 6,100 --graphs chain,complete --repeats 9

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time
from functools import partial
from typing import Any

import numpy as np

from mjswarm.network import GraphSettings, Network, NetworkSettings
from mjswarm.network.links import (
    ConstantDelay,
    ExponentialDelay,
    GilbertElliottLoss,
    LogDistanceRange,
)

MODELS: dict[str, dict[str, Any]] = {
    "ideal": {},
    "delay": {"delay": ConstantDelay(delay=0.05)},
    "bursty": {
        "delay": ExponentialDelay(minimum=0.005, mean=0.05),
        "loss": GilbertElliottLoss(p_good_bad=0.05, p_bad_good=0.3),
        "range": LogDistanceRange(exponent=2.7),
    },
}


def _grid(n: int) -> np.ndarray:
    side = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    return np.stack([2.0 * (k % side), 2.0 * (k // side), np.full(n, 1.5)], axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--drones", default="6,25,100")
    parser.add_argument("--graphs", default="chain,range,complete")
    parser.add_argument("--radius", type=float, default=5.0, help="range graph radius [m]")
    parser.add_argument("--ticks", type=int, default=200, help="exchanges per repeat")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--worlds", type=int, default=16, help="worlds in the batch table")
    args = parser.parse_args()
    dt = 0.01
    print("us per exchange (thread CPU, median); ratio to ideal in brackets")
    print(f"{'N':>5} {'graph':>9} {'links':>6} " + " ".join(f"{m:>16}" for m in MODELS))
    for n in (int(v) for v in args.drones.split(",")):
        pos = _grid(n)
        states = np.zeros((n, 6))
        for graph in args.graphs.split(","):
            nets = {}
            for name, extra in MODELS.items():
                g = GraphSettings(type=graph, radius=args.radius)
                nets[name] = Network(NetworkSettings(graph=g, **extra), n, dim=6, seed=0)
            clock = {name: 0 for name in nets}
            for name, net in nets.items():
                for _ in range(200):
                    net.exchange(clock[name] * dt, states, pos)
                    clock[name] += 1
            times: dict[str, list[float]] = {name: [] for name in nets}
            for _ in range(args.repeats):
                for name, net in nets.items():
                    t0 = time.thread_time()
                    for _ in range(args.ticks):
                        net.exchange(clock[name] * dt, states, pos)
                        clock[name] += 1
                    times[name].append((time.thread_time() - t0) / args.ticks * 1e6)
            med = {name: statistics.median(v) for name, v in times.items()}
            links = int((nets["ideal"].adjacency > 0).sum())
            cells = " ".join(f"{med[m]:>8.0f} ({med[m] / med['ideal']:>4.1f}x)" for m in MODELS)
            print(f"{n:>5} {graph:>9} {links:>6} {cells}")
    _batch(args, dt)
    _record(args, dt)


def _no_record(*_: Any) -> None:
    return None


def _record(args: argparse.Namespace, dt: float) -> None:
    print("\nthe record: us per exchange with it / without it (its step a no-op)")
    for n in (int(v) for v in args.drones.split(",")):
        pos = _grid(n)
        states = np.zeros((n, 6))
        for graph in ("chain", "complete"):
            row = []
            for name, extra in MODELS.items():
                settings = NetworkSettings(graph=GraphSettings(type=graph), **extra)
                kept, bare = (Network(settings, n, dim=6, seed=0) for _ in range(2))
                setattr(bare.log, "exchange", _no_record)  # noqa: B010 (a no-op step)
                calls = ([partial(_call, kept, states, pos)], [partial(_call, bare, states, pos)])
                clocks = [[0], [0]]
                _timed(calls[0], 200, clocks[0], dt)
                _timed(calls[1], 200, clocks[1], dt)
                a, b = [], []
                for _ in range(args.repeats):
                    a.append(_timed(calls[0], args.ticks, clocks[0], dt))
                    b.append(_timed(calls[1], args.ticks, clocks[1], dt))
                ma, mb = statistics.median(a), statistics.median(b)
                row.append(f"{name} {ma:.0f} / {mb:.0f} ({ma / mb:.2f}x)")
            print(f"{n:>5} {graph:>9}  " + "   ".join(row))


def _timed(calls: list[Any], ticks: int, clock: list[int], dt: float) -> float:
    """Thread CPU time of ``ticks`` rounds of ``calls`` (each ``call(time)``), us per round."""
    t0 = time.thread_time()
    for _ in range(ticks):
        for call in calls:
            call(clock[0] * dt)
        clock[0] += 1
    return (time.thread_time() - t0) / ticks * 1e6


def _call(net: Network, states: np.ndarray, pos: np.ndarray, t: float) -> None:
    net.exchange(t, states, pos)


def _batch(args: argparse.Namespace, dt: float) -> None:
    w = args.worlds
    print(f"\n{w} worlds, chain: us per tick, one batched network / {w} networks one by one")
    for n in (int(v) for v in args.drones.split(",")):
        pos = np.broadcast_to(_grid(n), (w, n, 3))
        states = np.zeros((w, n, 6))
        row = []
        for name, extra in MODELS.items():
            settings = NetworkSettings(**extra)
            batch = Network(settings, n, dim=6, worlds=w)
            alone = [Network(settings, n, dim=6, seed=i) for i in range(w)]
            one = [partial(_call, batch, states, pos)]
            many = [partial(_call, net, states[i], pos[i]) for i, net in enumerate(alone)]
            clocks = [[0], [0]]
            _timed(one, 100, clocks[0], dt)
            _timed(many, 100, clocks[1], dt)
            a, b = [], []
            for _ in range(args.repeats):
                a.append(_timed(one, args.ticks, clocks[0], dt))
                b.append(_timed(many, args.ticks, clocks[1], dt))
            ma, mb = statistics.median(a), statistics.median(b)
            row.append(f"{name} {ma:.0f} / {mb:.0f} ({mb / ma:.1f}x)")
        print(f"{n:>5}  " + "   ".join(row))


if __name__ == "__main__":
    main()
