"""Environment throughput: env steps per second and reset time of mjswarm.envs.

Prints, in one process, for 1, 6 and 100 drones at 50 Hz actions (two 10 ms control
ticks per step, five 2 ms physics steps each):

- ``sim tick``: the baseline, the simulator's own control tick under a fixed hover
  wrench and a do-nothing planner (``Simulation.step``), as env steps/s it could give
  (ticks/s / 2): what any environment over this simulator is bounded by;
- ``single``: ``SwarmEnv`` (the Gymnasium API: action in, observation, reward, flags out),
  every drone flown by the policy with rotor-speed actions at hover (action 0: the same
  flight as the baseline's, so the difference is the environment's own work);
- ``vector``: ``mjswarm.envs.SwarmVectorEnv`` (what ``mjswarm.envs.vector_env`` makes: the
  copies stepped as one :class:`~mjswarm.sim.batch.Batch`), total env steps/s over the
  copies; ``sync``: the baseline, Gymnasium's SyncVectorEnv over the same envs (copies
  stepped one after another, what ``vector_env`` was before);
- ``Formation-v0``: ``mjswarm/Formation-v0`` on the paper's mission 4 (six drones, the
  leader flown by the mission's MPC and planner, the five followers by rotor actions at
  hover): one env beside its own simulation's ticks alone and bare ``mj_step`` of the same
  model (medians of ``--rounds``), and the vector env at ``--worlds`` (1, 16, 64) beside
  SyncVectorEnv and beside ``bare``: bare ``mj_step`` of as many copies of the env's
  ``MjData`` (the physics steps of an env step, nothing else), the physics' own bound;
  then ``reset(seed=...)`` of one env (median and worst of 200), beside rebuilding the
  scene and the simulation; ``--profile K``: cProfile's top entries of a K-world vector env;
- ``pybullet`` (with ``--gym-pybullet-drones PATH``, a checkout of that project, with
  PyBullet installed): its HoverAviary and MultiHoverAviary at the same rates (50 Hz
  actions, 10 physics steps of 2 ms each), RPM actions at hover. They have no obstacles
  and no distance query, so they do less per step.

The 1-drone case is ``mjswarm/Hover-v0``'s scene, 6 drones the paper's mission 4
(``scenes/hexagon_dynamic.xml``, 14 moving obstacles), 100 drones the grid of
``scripts/bench.py`` (25 obstacles). Each number is the best of ``--repeat`` runs
(the machine is shared); each run starts from a reset, and 500 steps are 10 s of
flight (at least 20 vector steps). Usage:
``python scripts/bench_envs.py [--steps 500] [--cpu] [--worlds 1 16 64] [--profile 64]
[--only-formation] [--rounds 5]``.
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


def single_rate(make: Any, steps: int, repeat: int) -> float:
    """Env steps/s of one env ``make()`` (rotor actions at hover)."""
    env = make()
    actions = np.zeros((64, *env.action_space.shape), dtype=np.float32)

    def run(k: int) -> None:
        env.reset(seed=0)
        for i in range(k):
            env.step(actions[i % 64])

    return best_rate(run, steps, repeat)


def vector_rate(make: Any, copies: int, steps: int, repeat: int, *, sync: bool = False) -> float:
    """Total env steps/s of ``copies`` worlds made by ``make()``: ``mjswarm.envs``' vector
    env (one batch), or with ``sync`` Gymnasium's SyncVectorEnv over the same envs (the
    baseline: what ``vector_env`` was before)."""
    import gymnasium

    import mjswarm.envs as envs

    vec: Any
    if sync:
        vec = gymnasium.vector.SyncVectorEnv([make for _ in range(copies)])
    else:
        vec = envs.SwarmVectorEnv([make() for _ in range(copies)])
    actions = np.zeros((64, *vec.action_space.shape), dtype=np.float32)

    def run(k: int) -> None:
        vec.reset(seed=list(range(copies)))
        for i in range(k):
            vec.step(actions[i % 64])

    rate = copies * best_rate(run, max(10, steps // copies), repeat)
    vec.close()
    return rate


def bare_rate(make: Any, copies: int, steps: int, repeat: int) -> float:
    """Env steps/s that bare ``mj_step`` gives ``copies`` worlds of the env ``make()``: each
    env step the physics steps of its control ticks (``ticks_per_action`` x ``substeps``) of
    every world's own ``MjData`` (a copy of the env's after a reset), nothing else: the
    physics' own bound on the vector env of the same run."""
    import mujoco

    env = make()
    env.reset(seed=0)
    sim = env.core.sim
    per_step = env.core.ticks_per_action * sim.substeps
    model = sim.model
    datas = [mujoco.MjData(model) for _ in range(copies)]
    start = sim.data

    def run(k: int) -> None:
        for d in datas:
            mujoco.mj_copyData(d, model, start)
        for _ in range(k):
            for d in datas:
                mujoco.mj_step(model, d, nstep=per_step)

    return copies * best_rate(run, max(10, steps // copies), repeat)


def formation_maker(scene: Any) -> Any:
    """``mjswarm/Formation-v0`` on ``scene`` (its own task, rotor actions at hover)."""
    import mjswarm.envs as envs

    return lambda: envs.formation_env(scene)


def profile_top(make: Any, copies: int, steps: int, top: int) -> None:
    """cProfile of ``steps`` vector steps of ``copies`` worlds: the ``top`` entries by own
    time, and the calls per env step."""
    import cProfile
    import pstats

    import mjswarm.envs as envs

    vec: Any = envs.SwarmVectorEnv([make() for _ in range(copies)])
    action = np.zeros(vec.action_space.shape, dtype=np.float32)
    vec.reset(seed=0)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        vec.step(action)
    prof.disable()
    stats = pstats.Stats(prof)
    calls = stats.total_calls  # type: ignore[attr-defined]
    print(
        f"cProfile, vector env of {copies} worlds, {steps} steps: "
        f"{calls / (steps * copies):.0f} calls per env step"
    )
    stats.sort_stats("tottime").print_stats(top)


def formation_rounds(make: Any, steps: int, rounds: int) -> tuple[float, float, float]:
    """Medians over ``rounds`` of ``(env steps/s of one env, the same model's bare mj_step as
    env steps/s, the simulator's tick as env steps/s)``, the three interleaved in each round.

    ``bare``: ``mujoco.mj_step`` of the env's own model on a copy of its data after a reset,
    the rotors' hover wrench held (``substeps`` steps per tick, ``ticks_per_action`` ticks per
    env step); ``tick``: the env's simulation stepped alone (``Simulation.step``, its controller
    and planner as the env flies them), two ticks per env step.
    """
    import mujoco

    env = make()
    core = env.core
    sim = core.sim
    per_step = core.ticks_per_action * sim.substeps
    action = np.zeros(env.action_space.shape, dtype=np.float32)

    def one(k: int) -> None:
        env.reset(seed=0)
        for _ in range(k):
            env.step(action)

    def bare(k: int) -> None:
        env.reset(seed=0)
        data = mujoco.MjData(sim.model)
        mujoco.mj_copyData(data, sim.model, sim.data)
        for _ in range(k * per_step):
            mujoco.mj_step(sim.model, data)

    def tick(k: int) -> None:
        env.reset(seed=0)
        for _ in range(k * core.ticks_per_action):
            sim.step()

    one(20)  # compiled and warm
    rates: list[list[float]] = [[], [], []]
    for _ in range(rounds):
        for out, fn in zip(rates, (one, bare, tick)):
            out.append(best_rate(fn, steps, 1))
    return tuple(float(np.median(r)) for r in rates)  # type: ignore[return-value]


def reset_times(make: Any, resets: int) -> tuple[float, float]:
    """``(median, max)`` [ms] of ``reset(seed=...)`` of the env ``make()`` after a step."""
    env = make()
    env.reset(seed=0)
    times = []
    for seed in range(resets):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        t = CLOCK()
        env.reset(seed=seed)
        times.append(CLOCK() - t)
    return 1e3 * float(np.median(times)), 1e3 * float(np.max(times))


def rebuild_time(scene: Any) -> float:
    """One rebuild of scene and simulation [ms] (what a reset cost before fast restarts)."""
    import mjswarm

    t = CLOCK()
    mjswarm.Simulation(mjswarm.build_scene(scene.mission))
    return 1e3 * (CLOCK() - t)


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
    parser.add_argument("--copies", type=int, default=8, help="copies in the hover vector env")
    parser.add_argument(
        "--worlds",
        type=int,
        nargs="+",
        default=[1, 16, 64],
        help="worlds of the Formation-v0 vector env",
    )
    parser.add_argument(
        "--rounds", type=int, default=5, help="rounds of the Formation-v0 one-env row (medians)"
    )
    parser.add_argument(
        "--profile", type=int, default=0, metavar="K", help="cProfile a vector env of K worlds"
    )
    parser.add_argument(
        "--only-formation", action="store_true", help="skip the hover table (1, 6, 100 drones)"
    )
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
    head = f"{'drones':>6} {'sim tick':>10} {'single':>10} {'vector':>10} {'sync':>10}"
    print(head + (f" {'pybullet':>10}" if theirs else ""))
    for n, scene in () if args.only_formation else all_scenes.items():
        scale = 1 if n < 100 else 10
        steps = max(20, args.steps // scale)
        base = sim_tick_rate(scene, 2 * steps, args.repeat) / 2.0
        copies = args.copies if n < 100 else 2

        def hover(scene: Any = scene) -> Any:
            import mjswarm.envs as envs

            return envs.SwarmEnv(scene, task=task())

        single = single_rate(hover, steps, args.repeat)
        vector = vector_rate(hover, copies, steps, args.repeat)
        sync = vector_rate(hover, copies, steps, args.repeat, sync=True)
        row = f"{n:>6} {base:>10.0f} {single:>10.0f} {vector:>10.0f} {sync:>10.0f}"
        print(row + (f" {theirs[n]:>10.0f}" if n in theirs else ""))
    formation = formation_maker(all_scenes[6])
    print(
        "mjswarm/Formation-v0, hexagon_dynamic (6 drones, the leader flown by the mission), "
        "total env steps/s:"
    )
    single, bare, tick = formation_rounds(formation, args.steps, args.rounds)
    print(
        f"one env (SwarmEnv): {single:.0f}; its simulation's ticks alone {tick:.0f}; bare mj_step "
        f"of the same model {bare:.0f} (medians of {args.rounds} rounds; env/bare "
        f"{single / bare:.3f}, env/ticks {single / tick:.3f})"
    )
    print(f"{'worlds':>6} {'vector':>10} {'sync':>10} {'ratio':>6} {'bare':>10} {'v/bare':>6}")
    for k in args.worlds:
        steps = max(args.steps, 20 * k)
        vector = vector_rate(formation, k, steps, args.repeat)
        sync = vector_rate(formation, k, steps, args.repeat, sync=True)
        bare = bare_rate(formation, k, steps, args.repeat)
        print(
            f"{k:>6} {vector:>10.0f} {sync:>10.0f} {vector / sync:>6.2f} {bare:>10.0f} "
            f"{vector / bare:>6.2f}"
        )
    median, worst = reset_times(formation, 200)
    print(
        f"Formation-v0 reset(seed=...): median {median:.2f} ms, max {worst:.2f} ms "
        f"(rebuilding scene and simulation: {rebuild_time(all_scenes[6]):.0f} ms)"
    )
    if args.profile:
        profile_top(formation, args.profile, 50, 25)


if __name__ == "__main__":
    main()
