"""Benchmark: cost of one control tick against the physics alone, from 1 to 1000 drones.

For each swarm size N it builds a mission programmatically (a grid formation with 3 m
spacing, the leader at the front, a static target 100 m ahead, M = max(4, N // 4)
spheres in the swarm's corridor, two thirds of them moving; contacts on), compiles it
with :func:`mjswarm.scene.builder.build_model` and measures, in one process and on the same
model and data:

- ``physics``: the physics alone per control period, the simulator's own ``_physics``
  (``substeps`` times ``mj_step1`` / thrust / ``mj_step2``, moving obstacles advanced)
  under fixed hover rotor speeds; ``physics_nocon`` the same with MuJoCo's contacts
  disabled on the same model (the broadphase and narrowphase cost is the difference);
- ``tick``: the full control tick with a :class:`~mjswarm.io.record.Recorder` attached,
  broken down by the simulator's :class:`~mjswarm.sim.simulation.Stopwatch` stages, the planner
  split further into the consensus law and the potential field where it calls them apart
  (from 71 drones, or 16 followers, on; below, its tick is one compiled call, all in
  ``plan+``);
- the real-time factor (control period / tick) and the ratio physics / tick.

Medians over repeats. It also measures the video hook against a bare
``mujoco.Renderer`` + ``FrameEncoder`` loop, the peak memory (max RSS, each in a fresh
subprocess) of a recorded 60 s run at N = 6 and N = 256, and the log-log slope of the
tick cost from N = 100 to 1000. See docs/performance.md for the columns and numbers.

    python scripts/bench.py                  # everything (several minutes)
    python scripts/bench.py --quick          # smoke run, well under a minute
    python scripts/bench.py --sizes 6,100 --no-video --no-memory --json out.json

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # runnable from a checkout, installed or not
    sys.path.insert(0, str(ROOT))

SPACING = 3.0  # [m] grid slot spacing
ALTITUDE = 20.0  # [m]
TARGET_AHEAD = 100.0  # [m]
STAGES = (
    "state view",
    "world",
    "planner",
    "controller",
    "mixer",
    "actuation + physics",
    "hooks",
)


# ----------------------------------------------------------------------------- missions
def grid_offsets(n: int, spacing: float = SPACING) -> list[list[float]]:
    """Yaw-frame slots of a grid of ``n`` drones, the leader (row 0) at the front.

    Rows go backwards (-x), columns sideways (y) around the leader's column; the
    leader is drone 0, the others follow in row-major order.
    """
    cols = math.ceil(math.sqrt(n))
    lead_col = (cols - 1) // 2
    cells = [
        [-spacing * r, spacing * (c - lead_col), 0.0]
        for r in range(math.ceil(n / cols))
        for c in range(cols)
    ][:n]
    lead = cells.pop(lead_col if lead_col < len(cells) else 0)
    return [[0.0, 0.0, 0.0]] + [[x - lead[0], y - lead[1], z] for x, y, z in cells]


def swarm_mission(n: int, *, duration: float = 60.0, seed: int = 0) -> dict[str, Any]:
    """The benchmark's mission mapping for ``n`` drones (see the module docstring)."""
    import numpy as np

    offsets = np.array(grid_offsets(n))
    start = offsets + [0.0, 0.0, ALTITUDE]
    ymin, ymax = float(offsets[:, 1].min()), float(offsets[:, 1].max())
    xmin = float(offsets[:, 0].min())
    lower = [xmin - 20.0, ymin - 30.0, 0.0]
    upper = [TARGET_AHEAD + 20.0, ymax + 30.0, 2.0 * ALTITUDE]
    rng = np.random.default_rng(seed)
    m = max(4, n // 4)
    obstacles = []
    for j in range(m):
        radius = float(rng.uniform(0.8, 1.5))
        pos = [
            float(rng.uniform(10.0, TARGET_AHEAD - 5.0)),
            float(rng.uniform(ymin - 5.0, ymax + 5.0)),
            float(ALTITUDE + rng.uniform(-1.0, 1.0)),
        ]
        kind = j % 6
        if kind in (0, 3):
            motion: dict[str, Any] = {"type": "static"}
        elif kind in (1, 4):
            motion = {
                "type": "periodic",
                "amplitude": [0.0, 3.0, 0.0],
                "period": 20.0,
                "phase_deg": float(rng.uniform(0.0, 360.0)),
            }
        elif kind == 2:
            motion = {"type": "linear", "velocity": [0.0, float(rng.choice([-0.5, 0.5])), 0.0]}
        else:
            motion = {
                "type": "waypoints",
                "points": [[pos[0], pos[1] + 4.0, pos[2]], [pos[0] + 2.0, pos[1], pos[2]]],
                "speed": 0.5,
                "loop": True,
            }
        obstacles.append({"radius": radius, "pos": pos, "motion": motion})
    return {
        "name": f"bench_{n}",
        "description": f"benchmark: {n} drones in a grid, {m} obstacles",
        "seed": seed,
        "timing": {"duration": duration, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": lower, "upper": upper},
        "drones": {"leader": 0, "start": start.tolist()},
        "formation": {"offsets": offsets.tolist()},
        "leader": {"path": "target", "speed": 2.0},
        "target": {"pos": [TARGET_AHEAD, 0.0, ALTITUDE]},
        "obstacles": obstacles,
        "controller": {"type": "mpc"},
        "apf": {"field": "improved"},
        "physics": {"contacts": True},
    }


def build(n: int, *, duration: float = 60.0) -> tuple[Any, Any, float]:
    """``(model, mission, seconds)`` of the benchmark scene for ``n`` drones."""
    from mjswarm.scene.builder import build_model
    from mjswarm.scene.mission import mission_from_dict

    t0 = time.perf_counter()
    mission = mission_from_dict(swarm_mission(n, duration=duration), origin=f"bench_{n}")
    model = build_model(mission)
    return model, mission, time.perf_counter() - t0


# ----------------------------------------------------------------------------- timing
#: the clock of every measurement: wall time, or with --cpu the thread's CPU time
CLOCK = time.perf_counter


class _Timed:
    """Wraps a callable and accumulates its time on :data:`CLOCK`."""

    def __init__(self, fn: Any) -> None:
        self.fn, self.total = fn, 0.0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t0 = CLOCK()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.total += CLOCK() - t0


def _physics_only(sim: Any, ticks: int, *, contacts: bool = True) -> float:
    """Seconds per control period of the physics alone under hover rotor speeds."""
    import mujoco
    import numpy as np

    m = sim.model
    saved = m.opt.disableflags
    if not contacts:
        m.opt.disableflags = saved | mujoco.mjtDisableBit.mjDSBL_CONTACT
    try:
        sim.reset()
        af = sim.airframe
        sim.rotor_speed = np.full((sim.n, 4), af.hover_rotor_speed)
        sim._applied = np.zeros((sim.n, 4))
        sim._applied[:, 0] = af.weight
        sim._physics()  # warm
        t0 = CLOCK()
        for _ in range(ticks):
            sim._physics()
        return (CLOCK() - t0) / ticks
    finally:
        m.opt.disableflags = saved


def _full_loop(sim: Any, ticks: int) -> dict[str, float]:
    """Seconds per tick of each stage (and ``tick``) of ``ticks`` ticks with a Recorder."""
    import mjswarm.planning.planner as planner_mod
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Stopwatch

    sim.reset()
    planner = sim.planner
    consensus = _Timed(planner.consensus.step)
    apf = _Timed(planner_mod.apf_velocity)
    planner.consensus.step = consensus
    planner_mod.apf_velocity = apf
    try:
        sim.stopwatch = Stopwatch(clock=CLOCK)
    except TypeError:  # an older Stopwatch: wall time only
        sim.stopwatch = Stopwatch()
    rec = Recorder(ticks * sim.dt_control)
    try:
        t0 = CLOCK()
        sim.run(ticks * sim.dt_control, [rec])
        wall = CLOCK() - t0
    finally:
        del planner.consensus.step  # back to the class's method
        planner_mod.apf_velocity = apf.fn
    done = max(sim.tick_count, 1)
    out = {k: v / done for k, v in sim.stopwatch.totals.items()}
    out["consensus"] = consensus.total / done
    out["apf"] = apf.total / done
    out["planner other"] = out.get("planner", 0.0) - out["consensus"] - out["apf"]
    out["tick"] = wall / done
    from mjswarm.sim.simulation import _NoStopwatch

    sim.stopwatch = _NoStopwatch()
    return out


def bench_size(
    n: int,
    *,
    sim_seconds: float,
    repeats: int,
    scene: str | None = None,
) -> list[dict[str, Any]]:
    """All per-N numbers (medians over ``repeats``); ``scene``: a scene file instead."""
    from mjswarm.sim.simulation import Simulation

    if scene is None:
        model, mission, t_build = build(n)
    else:
        from mjswarm.scene.builder import load_scene

        t0 = time.perf_counter()
        _scene = load_scene(scene)
        model, mission, _ = _scene.model, _scene.mission, _scene.xml
        t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim = Simulation(model, mission)
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.step()  # first tick: caches (transition matrices, ...)
    t_first = time.perf_counter() - t0
    ticks = max(1, int(round(sim_seconds / sim.dt_control)))
    phys, phys_nocon = [], []
    loops: list[dict[str, float]] = []
    for _ in range(repeats):
        phys.append(_physics_only(sim, ticks))
        sim.reset()
        sim.step()
        loops.append(_full_loop(sim, ticks))
        phys_nocon.append(_physics_only(sim, ticks, contacts=False))
    return [
        _row(sim, mission, scene, n, t_build, t_sim, t_first, ticks, repeats, phys, phys_nocon,
             loops)
    ]  # fmt: skip


def _row(
    sim: Any,
    mission: Any,
    scene: str | None,
    n: int,
    t_build: float,
    t_sim: float,
    t_first: float,
    ticks: int,
    repeats: int,
    phys: list[float],
    phys_nocon: list[float],
    loops: list[dict[str, float]],
) -> dict[str, Any]:
    med = {k: statistics.median(d[k] for d in loops) for k in loops[0]}
    row: dict[str, Any] = {
        "n": mission.drones.n,
        "scene": scene or f"bench_{n}",
        "m": len(mission.obstacles),
        "build_s": t_build,
        "setup_s": t_sim,
        "first_tick_s": t_first,
        "ticks": ticks,
        "repeats": repeats,
        "physics_us": 1e6 * statistics.median(phys),
        "physics_nocon_us": 1e6 * statistics.median(phys_nocon),
        "tick_us": 1e6 * med["tick"],
        "stages_us": {k: 1e6 * med.get(k, 0.0) for k in STAGES},
        "consensus_us": 1e6 * med["consensus"],
        "apf_us": 1e6 * med["apf"],
    }
    row["planner_other_us"] = 1e6 * med["planner other"]
    row["realtime"] = sim.dt_control / med["tick"]
    row["ratio"] = statistics.median(phys) / med["tick"]
    return row


def fit_slope(rows: list[dict[str, Any]], lo: int = 100, hi: int = 1000) -> dict[str, Any]:
    """Log-log slope of the tick cost over ``lo <= N <= hi`` and that of N log N."""
    import numpy as np

    rows = [r for r in rows if r.get("scene", "").startswith("bench_")]
    pts = [(r["n"], r["tick_us"]) for r in rows if lo <= r["n"] <= hi]
    if len(pts) < 2:
        return {}
    n = np.array([p[0] for p in pts], float)
    t = np.array([p[1] for p in pts], float)
    slope = float(np.polyfit(np.log(n), np.log(t), 1)[0])
    nlogn = float(np.polyfit(np.log(n), np.log(n * np.log(n)), 1)[0])
    phys = np.array([r["physics_us"] for r in rows if lo <= r["n"] <= hi], float)
    return {
        "sizes": [int(x) for x in n],
        "slope_tick": slope,
        "slope_nlogn": nlogn,
        "slope_physics": float(np.polyfit(np.log(n), np.log(phys), 1)[0]),
    }


# ----------------------------------------------------------------------------- video
def bench_video(scene: str, *, width: int, height: int, frames: int, camera: str) -> dict[str, Any]:
    """Frames/s of the VideoHook against a bare Renderer + FrameEncoder loop."""
    import mujoco

    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation
    from mjswarm.viz.video import FrameEncoder, VideoHook

    _scene = load_scene(scene)

    model, mission, _ = _scene.model, _scene.mission, _scene.xml
    sim = Simulation(model, mission)
    out: dict[str, Any] = {"scene": scene, "width": width, "height": height, "frames": frames}
    # the first context of a process pays for loading the GL driver: not either's cost
    warm = mujoco.Renderer(model, height, width)
    warm.update_scene(sim.data, camera=camera)
    warm.render()
    warm.close()
    with tempfile.TemporaryDirectory() as tmp:
        # the hook, at one frame per control tick, timed over its own calls only
        hook = VideoHook(Path(tmp) / "hook.mp4", width=width, height=height, fps=100, camera=camera)
        t_hook = 0.0
        t0 = time.perf_counter()
        hook.start(sim)
        t_hook += time.perf_counter() - t0
        while hook.frames < frames:
            sim.step()
            t0 = time.perf_counter()
            hook.after_tick(sim)
            t_hook += time.perf_counter() - t0
        t0 = time.perf_counter()
        hook.close(sim, True)
        t_hook += time.perf_counter() - t0
        out["hook_fps"] = frames / t_hook
        # bare loop on the same model and data
        t0 = time.perf_counter()
        renderer = mujoco.Renderer(model, height, width)
        enc = FrameEncoder(Path(tmp) / "bare.mp4", width, height, 30)
        for _ in range(frames):
            renderer.update_scene(sim.data, camera=camera)
            enc.write(renderer.render())
        enc.close()
        renderer.close()
        out["bare_fps"] = frames / (time.perf_counter() - t0)
        # render only (no encoder), for reference
        renderer = mujoco.Renderer(model, height, width)
        t0 = time.perf_counter()
        for _ in range(frames):
            renderer.update_scene(sim.data, camera=camera)
            renderer.render()
        out["render_only_fps"] = frames / (time.perf_counter() - t0)
        renderer.close()
    out["ratio"] = out["hook_fps"] / out["bare_fps"]
    return out


# ----------------------------------------------------------------------------- memory
def _memory_child(n: int, duration: float, every: int) -> None:
    """In a fresh process: a recorded run saved to .npz; prints JSON with max RSS."""
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    def rss_mb() -> float:
        # the peak RSS of this process image: Linux keeps ru_maxrss across fork + exec (it
        # would report the parent's peak), VmHWM starts afresh with the new image
        try:
            for line in Path("/proc/self/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0  # kB
        except OSError:
            pass
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux

    model, mission, _ = build(n, duration=duration)
    rss_built = rss_mb()
    sim = Simulation(model, mission)
    rec = Recorder(duration, every=every)
    t0 = time.perf_counter()
    sim.run(duration, [rec])
    wall = time.perf_counter() - t0
    rss_run = rss_mb()
    payload_mb = sum(a.nbytes for a in rec.arrays.values()) / 2**20
    with tempfile.TemporaryDirectory() as tmp:
        rec.save(Path(tmp) / "run.npz")
        file_mb = (Path(tmp) / "run.npz").stat().st_size / 2**20
    print(
        json.dumps(
            {
                "n": n,
                "duration_s": duration,
                "every": every,
                "wall_s": wall,
                "realtime": duration / wall,
                "maxrss_mb": rss_mb(),
                "maxrss_after_build_mb": rss_built,
                "maxrss_after_run_mb": rss_run,
                "recording_mb": payload_mb,
                "file_mb": file_mb,
            }
        )
    )


def bench_memory(n: int, duration: float, every: int = 1) -> dict[str, Any]:
    """Run :func:`_memory_child` in a fresh interpreter and parse its line."""
    proc = subprocess.run(
        [sys.executable, __file__, "--memory-child", str(n), str(duration), str(every)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        return {"n": n, "error": proc.stderr.strip().splitlines()[-1:]}
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


# ----------------------------------------------------------------------------- output
def print_table(rows: list[dict[str, Any]]) -> None:
    head = (
        f"{'N':>5} {'M':>4} | {'state':>6} {'world':>6} {'cons.':>7} {'apf':>7} {'plan+':>6} "
        f"{'ctrl':>6} {'mixer':>6} {'phys':>7} {'hooks':>6} | {'tick':>8} {'phys0':>7} "
        f"{'nocon':>7} | {'RT x':>7} {'ratio':>5} | {'setup s':>7}"
    )
    print("per control tick, microseconds (medians)")
    print(head)
    print("-" * len(head))
    for r in rows:
        s = r["stages_us"]
        mark = "" if r.get("scene", "bench_").startswith("bench_") else "*"
        print(
            f"{mark}{r['n']:>{5 - len(mark)}} {r['m']:>4} | "
            f"{s['state view']:6.1f} {s['world']:6.1f} "
            f"{r['consensus_us']:7.1f} {r['apf_us']:7.1f} {r['planner_other_us']:6.1f} "
            f"{s['controller']:6.1f} {s['mixer']:6.1f} {s['actuation + physics']:7.1f} "
            f"{s['hooks']:6.1f} | {r['tick_us']:8.1f} {r['physics_us']:7.1f} "
            f"{r['physics_nocon_us']:7.1f} | {r['realtime']:7.2f} {r['ratio']:5.2f} | "
            f"{r['setup_s'] + r['first_tick_s']:7.2f}"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--sizes", default=None, help="comma list of N (default 1,6,25,100,256,1000; none)"
    )
    parser.add_argument("--seconds", type=float, default=None, help="simulated s per repeat")
    parser.add_argument("--repeats", type=int, default=None, help="repeats per N (default 5)")
    parser.add_argument("--quick", action="store_true", help="a fast smoke run")
    parser.add_argument(
        "--scene",
        action="append",
        default=[],
        metavar="F",
        help="also measure this scene file (repeatable; its row is marked *)",
    )
    parser.add_argument("--no-video", action="store_true", help="skip the video benchmark")
    parser.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs")
    parser.add_argument("--memory-sizes", default="6,256", help="N of the memory runs")
    parser.add_argument("--memory-seconds", type=float, default=60.0, help="length of those")
    parser.add_argument("--video-scene", default=str(ROOT / "scenes/hexagon_dynamic.xml"))
    parser.add_argument("--video-frames", type=int, default=None)
    parser.add_argument(
        "--cpu",
        action="store_true",
        help="time the simulating thread's CPU time instead of wall time (shared machines)",
    )
    parser.add_argument("--json", metavar="F", help="write every number to F as JSON")
    parser.add_argument(
        "--memory-every",
        type=int,
        default=10,
        help="also measure the largest memory run recording every K-th tick (--record-hz)",
    )
    parser.add_argument("--memory-child", nargs=3, metavar=("N", "S", "K"), help=argparse.SUPPRESS)
    args = parser.parse_args()

    if args.memory_child:
        n, seconds, every = args.memory_child
        _memory_child(int(n), float(seconds), int(every))
        return 0
    global CLOCK
    if args.cpu:
        CLOCK = time.thread_time
    if not args.no_video:
        from mjswarm.viz.video import select_gl_backend

        select_gl_backend()  # before MuJoCo is imported
    import mujoco
    import numpy as np

    if args.quick:
        sizes = [1, 6, 25, 100]
        seconds, repeats = 0.3, 1
        mem_sizes, mem_seconds = [6], 5.0
        frames = args.video_frames or 30
    else:
        sizes = [1, 6, 25, 100, 256, 1000]
        seconds, repeats = 1.5, 5
        mem_sizes = [int(x) for x in args.memory_sizes.split(",") if x]
        mem_seconds = args.memory_seconds
        frames = args.video_frames or 150
    if args.sizes:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip() not in ("", "none")]
    if args.seconds:
        seconds = args.seconds
    if args.repeats:
        repeats = args.repeats

    info = {
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "cpus": len(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else os.cpu_count(),
        "machine": platform.machine(),
        "clock": "thread CPU time" if args.cpu else "wall time",
    }
    print(
        f"mujoco {info['mujoco']}, numpy {info['numpy']}, python {info['python']}, "
        f"{info['cpus']} cores; {seconds:g} s simulated x {repeats} repeats per N "
        "(N >= 1000: fewer)",
        flush=True,
    )
    rows = []
    for n in sizes:
        big = n >= 1000
        for r in bench_size(
            n,
            sim_seconds=min(seconds, 0.5) if big else seconds,
            repeats=min(repeats, 3) if big else repeats,
        ):
            rows.append(r)
            print(
                f"  N={n}: tick {r['tick_us']:.0f} us, physics "
                f"{r['physics_us']:.0f} us, {r['realtime']:.2f}x real time, ratio "
                f"{r['ratio']:.2f}",
                flush=True,
            )
    for scene in args.scene:
        for r in bench_size(0, sim_seconds=seconds, repeats=repeats, scene=scene):
            rows.append(r)
            print(
                f"  {scene}: tick {r['tick_us']:.0f} us, {r['realtime']:.2f}x real time",
                flush=True,
            )
    if rows:
        print()
        print_table(rows)
    result: dict[str, Any] = {"info": info, "sizes": rows}
    slope = fit_slope(rows)
    if slope:
        result["slope"] = slope
        print(
            f"\ncost per tick vs N over {slope['sizes']}: log-log slope {slope['slope_tick']:.2f}"
            f" (N log N: {slope['slope_nlogn']:.2f}; physics alone: "
            f"{slope['slope_physics']:.2f})"
        )
    if not args.no_video:
        v = bench_video(args.video_scene, width=640, height=480, frames=frames, camera="chase")
        result["video"] = v
        print(
            f"\nvideo {v['width']}x{v['height']}, {v['frames']} frames: hook "
            f"{v['hook_fps']:.1f} frames/s, bare renderer + encoder {v['bare_fps']:.1f} "
            f"frames/s (ratio {v['ratio']:.2f}); render alone {v['render_only_fps']:.1f} frames/s"
        )
    if not args.no_memory:
        result["memory"] = []
        runs = [(n, 1) for n in mem_sizes]
        if args.memory_every > 1 and mem_sizes:
            runs.append((max(mem_sizes), args.memory_every))
        print()
        for n, every in runs:
            mm = bench_memory(n, mem_seconds, every)
            result["memory"].append(mm)
            if "error" in mm:
                print(f"memory N={n}: failed: {mm['error']}")
                continue
            print(
                f"memory N={n}, {mem_seconds:g} s recorded every {every} tick(s): max RSS "
                f"{mm['maxrss_mb']:.0f} MB (after build {mm['maxrss_after_build_mb']:.0f} MB, "
                f"after the run {mm['maxrss_after_run_mb']:.0f} MB; recording "
                f"{mm['recording_mb']:.0f} MB, file {mm['file_mb']:.0f} MB); the whole run "
                f"at {mm['realtime']:.2f}x real time",
                flush=True,
            )
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
