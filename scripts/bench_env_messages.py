"""What observing the other drones through the network costs an environment step.

``mjswarm/Formation-v0`` on a mission whose network is not ideal (a constant ``--delay``
and an independent ``--loss``): the same env with the observations from the messages
(``messages="auto"``: its own network exchanged after every control tick, docs/rl.md,
"Over the network") beside one with ``messages="off"`` (the states as they are), in the same
process, the rounds interleaved. Both fly the same flight (the followers' rotor actions at
hover; the leader's planner runs over the mission's network in both), so the difference is
the observations' network. Prints env steps per thread-CPU second, the medians of
``--rounds`` rounds of ``--steps`` steps each, and their ratio. Usage:
``python scripts/bench_env_messages.py [--scene scenes/square_static.xml] [--delay 50]
[--loss 0.1] [--steps 200] [--rounds 5]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

import numpy as np


def rate(env: Any, steps: int) -> float:
    """Env steps per thread-CPU second over ``steps`` steps from a seeded reset."""
    env.reset(seed=1)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    t0 = time.thread_time()
    for _ in range(steps):
        env.step(action)
    return steps / (time.thread_time() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="scenes/square_static.xml")
    parser.add_argument("--delay", type=float, default=50.0, help="every link's delay [ms]")
    parser.add_argument("--loss", type=float, default=0.1, help="each message's loss (0-1)")
    parser.add_argument("--steps", type=int, default=200, help="env steps per round")
    parser.add_argument("--rounds", type=int, default=5, help="rounds (medians kept)")
    args = parser.parse_args()

    import mjswarm
    import mjswarm.envs as envs
    from mjswarm.network.settings import with_overrides

    scene = mjswarm.load_scene(args.scene)
    network = with_overrides(scene.mission.network, delay_ms=args.delay, loss=args.loss)
    scene = dataclasses.replace(scene, mission=dataclasses.replace(scene.mission, network=network))
    off = envs.formation_env(scene, messages="off")
    on = envs.formation_env(scene, messages="auto")
    assert off.core.received is None and on.core.received is not None
    rate(off, 10), rate(on, 10)  # compiled, warm
    base, messages = [], []
    for _ in range(args.rounds):
        base.append(rate(off, args.steps))
        messages.append(rate(on, args.steps))
    b, m = float(np.median(base)), float(np.median(messages))
    n = scene.mission.drones.n
    print(f"{args.scene}, {n} drones, delay {args.delay:g} ms, loss {args.loss:g}")
    print(f"  messages off: {b:8.0f} env steps/s")
    print(f"  messages on:  {m:8.0f} env steps/s   ratio {m / b:.3f}")


if __name__ == "__main__":
    main()
