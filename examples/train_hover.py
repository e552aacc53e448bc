"""Train a hover policy with Stable-Baselines3's PPO on ``mjswarm/Hover-v0``, then fly it.

The drone starts up to 0.5 m from its hover point and must hold it for 5 s; the policy
commands collective thrust and body rates through the project's attitude loop
(``action="rates"``). Each rollout's mean episode return goes to ``--curve`` (CSV), and
the trained policy flies one recorded episode, ``--flight`` (an ``.npz`` in the
project's schema):

    pip install -e '.[rl]' && pip install torch==2.13.0 stable-baselines3
    python examples/train_hover.py --timesteps 150000 --curve curve.csv --flight hover.npz
    mjswarm replay hover.npz        # or: mjswarm plot hover.npz -o figs/

Not run by the tests (it trains for minutes and needs torch and stable-baselines3, which
are not in the test extra); the environment it trains on is tested in tests/test_envs.py.
"""

from __future__ import annotations

import argparse
import csv
import time
from typing import Any

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description="PPO on mjswarm/Hover-v0")
    parser.add_argument("--timesteps", type=int, default=150_000, help="environment steps")
    parser.add_argument("--envs", type=int, default=4, help="copies stepped in this process")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--curve", default="hover_curve.csv", help="learning curve (CSV)")
    parser.add_argument("--flight", default="hover_flight.npz", help="recorded flight (.npz)")
    parser.add_argument("--model", default="", help="save the policy here (.zip)")
    args = parser.parse_args()

    import gymnasium
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    from mjswarm.envs import SwarmEnv  # importing mjswarm.envs registers mjswarm/Hover-v0

    torch.set_num_threads(1)  # small networks: one thread is fastest on a shared CPU

    class Curve(BaseCallback):
        """Mean return and length of the episodes finished in each rollout, to CSV."""

        def __init__(self) -> None:
            super().__init__()
            self.rows: list[tuple[int, float, float, float]] = []
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            eps = self.model.ep_info_buffer
            if eps:
                ret = float(np.mean([e["r"] for e in eps]))
                length = float(np.mean([e["l"] for e in eps]))
                wall = time.perf_counter() - self.t0
                self.rows.append((self.num_timesteps, ret, length, wall))
                print(f"{self.num_timesteps:>8} steps  return {ret:7.1f}  length {length:5.1f}")

    options: dict[str, Any] = {"action": "rates"}
    venv = make_vec_env("mjswarm/Hover-v0", n_envs=args.envs, seed=args.seed, env_kwargs=options)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=512,
        batch_size=256,
        learning_rate=3e-4,
        gamma=0.98,
        ent_coef=0.0,
        policy_kwargs={"net_arch": [64, 64]},
        seed=args.seed,
        verbose=0,
    )
    curve = Curve()
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=curve)
    print(f"trained {args.timesteps} steps in {time.perf_counter() - start:.0f} s")
    with open(args.curve, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "mean_return", "mean_length", "wall_s"])
        w.writerows(curve.rows)
    if args.model:
        model.save(args.model)

    env = gymnasium.make("mjswarm/Hover-v0", record=True, **options)
    obs, _ = env.reset(seed=12345)
    total, done, steps = 0.0, False, 0
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, term, trunc, _ = env.step(action)
        total += float(reward)
        steps += 1
        done = term or trunc
    assert isinstance(env.unwrapped, SwarmEnv)
    core = env.unwrapped.core
    error = np.linalg.norm(core.sim.drone_state().pos[0] - core.planner.goal_pos[0])
    print(f"flight: return {total:.1f} over {steps} steps, final error {error:.3f} m")
    core.save_recording(args.flight)
    print(f"wrote {args.curve} and {args.flight}")


if __name__ == "__main__":
    main()
