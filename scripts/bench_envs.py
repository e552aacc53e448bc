"""Environment throughput: env steps per second and reset time of mjswarm.envs.

Prints, in one process, for 1, 6 and 100 drones at 50 Hz actions (two 10 ms control
ticks per step, five 2 ms physics steps each):

- ``sim tick``: the baseline, the simulator's own control tick under a fixed hover
  wrench and a do-nothing planner (``Simulation.step``), as env steps/s it could give
  (ticks/s / 2): what any environment over this simulator is bounded by;
- ``single``: ``SwarmEnv`` (the Gymnasium API: action in, observation, reward, flags out),
  every drone flown by the policy with rotor-speed actions at hover (action 0: the same
  flight as the baseline's, so the difference is the environment's own work);
- ``vector``: ``mjswarm.envs.vector_env`` (Gymnasium's SyncVectorEnv, copies stepped in
  this process), total env steps/s over the copies;
- ``reset``: ``reset(seed=...)`` with random starts, headings and obstacles, beside
  rebuilding the scene and the simulation (what a reset cost before);
- ``pybullet`` (with ``--gym-pybullet-drones PATH``, a checkout of that project, with
  PyBullet installed): its HoverAviary and MultiHoverAviary at the same rates (50 Hz
  actions, 10 physics steps of 2 ms each), RPM actions at hover. They have no obstacles
  and no distance query, so they do less per step.

The 1-drone case is ``mjswarm/Hover-v0``'s scene, 6 drones the paper's mission 4
(``scenes/hexagon_dynamic.xml``, 14 moving obstacles), 100 drones the grid of
``scripts/bench.py`` (25 obstacles). Each number is the best of ``--repeat`` runs
(the machine is shared); each run starts from a reset, and 500 steps are 10 s of
flight. Usage: ``python scripts/bench_envs.py [--steps 500] [--cpu]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))


def scenes() -> dict[int, Any]:
    from bench import swarm_mission  # scripts/bench.py

    import mjswarm
    import mjswarm.envs as envs

    return {
        1: envs.hover_scene(),
        6: mjswarm.load_scene(ROOT / "scenes" / "hexagon_dynamic.xml"),
        100: mjswarm.build_scene(mjswarm.mission_from_dict(swarm_mission(100))),
    }


#: the clock of every rate: wall time, or the thread's CPU time with --cpu
CLOCK = time.perf_counter


def best_rate(fn: Any, count: int, repeat: int) -> float:
    """Best of ``repeat`` runs of ``fn(count)``, as calls per second."""
    best = 0.0
    for _ in range(repeat):
        t = CLOCK()
        fn(count)
        best = max(best, count / (CLOCK() - t))
    return best


def sim_tick_rate(scene: Any, ticks: int, repeat: int) -> float:
    import mjswarm
    from mjswarm.state import Reference

    af = mjswarm.Airframe.from_model(scene.model, f"{scene.mission.drones.names[0]}/")
    wrench = np.zeros((scene.n, 4))
    wrench[:, 0] = af.weight

    class Fixed:
        def reset(self, state: Any) -> None: ...
        def compute(self, state: Any, ref: Any) -> np.ndarray:
            return wrench

        def applied(self, w: Any) -> None: ...

    class Hold:
        def reset(self, state: Any, world: Any) -> None:
            self.ref = Reference.hold(state.pos, np.zeros(state.n))

        def plan(self, state: Any, world: Any) -> Any:
            return self.ref

    sim = mjswarm.Simulation(scene, controller=Fixed(), planner=Hold())

    def run(k: int) -> None:
        sim.reset()  # every run from the start: nothing has hit anything yet
        for _ in range(k):
            sim.step()

    return best_rate(run, ticks, repeat)


def task() -> Any:
    import mjswarm.envs as envs

    return dataclasses.replace(
        envs.TASKS["hover"],
        episode_s=1e6,
        start_spread=0.3,
        yaw_spread_deg=20.0,
        obstacle_spread=1.0,
        max_goal_distance=float("inf"),
    )


def single_rate(scene: Any, steps: int, repeat: int) -> float:
    import mjswarm.envs as envs

    env = envs.SwarmEnv(scene, task=task())
    actions = np.zeros((64, *env.action_space.shape), dtype=np.float32)

    def run(k: int) -> None:
        env.reset(seed=0)
        for i in range(k):
            env.step(actions[i % 64])

    return best_rate(run, steps, repeat)


def vector_rate(scene: Any, copies: int, steps: int, repeat: int) -> float:
    import gymnasium

    import mjswarm.envs as envs

    vec = gymnasium.vector.SyncVectorEnv(
        [lambda: envs.SwarmEnv(scene, task=task()) for _ in range(copies)]
    )
    actions = np.zeros((64, *vec.action_space.shape), dtype=np.float32)

    def run(k: int) -> None:
        vec.reset(seed=list(range(copies)))
        for i in range(k):
            vec.step(actions[i % 64])

    return copies * best_rate(run, max(1, steps // copies), repeat)


def reset_times(scene: Any, resets: int) -> tuple[float, float, float]:
    """``(mean, max, rebuild)`` [ms]: env resets, and one rebuild of scene and simulation."""
    import mjswarm
    import mjswarm.envs as envs

    env = envs.SwarmEnv(scene, task=task())
    env.reset(seed=0)
    times = []
    for seed in range(resets):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        t = CLOCK()
        env.reset(seed=seed)
        times.append(CLOCK() - t)
    t = CLOCK()
    mjswarm.Simulation(mjswarm.build_scene(scene.mission))
    rebuild = CLOCK() - t
    return 1e3 * float(np.mean(times)), 1e3 * float(np.max(times)), 1e3 * rebuild


def pybullet_rates(path: str, steps: int, repeat: int) -> dict[int, float]:
    """gym-pybullet-drones' HoverAviary (1 drone) and MultiHoverAviary (6, 100) from a
    checkout at ``path``, at 50 Hz actions over 500 Hz physics (10 PyBullet steps per
    action, as here), RPM actions at hover: env steps/s by drone count."""
    sys.path.insert(0, path)
    from gym_pybullet_drones.envs.HoverAviary import HoverAviary
    from gym_pybullet_drones.envs.MultiHoverAviary import MultiHoverAviary

    out = {}
    for n in (1, 6, 100):
        if n == 1:
            env = HoverAviary(gui=False, ctrl_freq=50, pyb_freq=500)
        else:
            env = MultiHoverAviary(num_drones=n, gui=False, ctrl_freq=50, pyb_freq=500)
        action = np.zeros(env.action_space.shape, dtype=np.float32)

        def run(k: int, env: Any = env, action: np.ndarray = action) -> None:
            env.reset(seed=0)
            for _ in range(k):
                env.step(action)

        out[n] = best_rate(run, max(20, steps // (1 if n < 100 else 10)), repeat)
        env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--steps", type=int, default=500, help="env steps per measurement")
    parser.add_argument("--repeat", type=int, default=3, help="runs per number (best kept)")
    parser.add_argument("--copies", type=int, default=8, help="copies in the vector env")
    parser.add_argument(
        "--cpu", action="store_true", help="thread CPU time instead of wall time (steadier)"
    )
    parser.add_argument(
        "--gym-pybullet-drones",
        metavar="PATH",
        default="",
        help="also measure HoverAviary/MultiHoverAviary from a checkout of gym-pybullet-drones",
    )
    args = parser.parse_args()
    if args.cpu:
        global CLOCK
        CLOCK = time.thread_time
    all_scenes = scenes()
    clock = "thread CPU time" if args.cpu else "wall time"
    print(
        f"env steps/s at 50 Hz actions, {clock} (best of {args.repeat}; "
        f"vector: {args.copies} copies, 2 at 100 drones)"
    )
    theirs: dict[int, float] = {}
    if args.gym_pybullet_drones:
        try:
            theirs = pybullet_rates(args.gym_pybullet_drones, args.steps, args.repeat)
        except ImportError as exc:
            print(f"gym-pybullet-drones not measured: {exc}")
    head = f"{'drones':>6} {'sim tick':>10} {'single':>10} {'vector':>10}"
    print(head + (f" {'pybullet':>10}" if theirs else ""))
    for n, scene in all_scenes.items():
        scale = 1 if n < 100 else 10
        steps = max(20, args.steps // scale)
        base = sim_tick_rate(scene, 2 * steps, args.repeat) / 2.0
        single = single_rate(scene, steps, args.repeat)
        copies = args.copies if n < 100 else 2
        vector = vector_rate(scene, copies, steps, args.repeat)
        row = f"{n:>6} {base:>10.0f} {single:>10.0f} {vector:>10.0f}"
        print(row + (f" {theirs[n]:>10.0f}" if n in theirs else ""))
    mean, worst, rebuild = reset_times(all_scenes[6], 200)
    print(
        f"reset(seed=...) at 6 drones: mean {mean:.2f} ms, max {worst:.2f} ms "
        f"(rebuilding scene and simulation: {rebuild:.0f} ms)"
    )


if __name__ == "__main__":
    main()
