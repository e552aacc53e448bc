"""Rendering benchmark: the render presets beside MuJoCo's bare renderer, in one process.

For one scene, camera and frame size it measures, frames per second (median of ``--repeats``):

- ``bare``: ``mujoco.Renderer`` on the scene's model at MuJoCo's default visual settings
  (``numslices`` 28, ``numstacks`` 16, ``offsamples`` 4), ``update_scene`` + ``render`` only:
  no overlay, no encoding, no simulation; the baseline every ratio divides by;
- each preset (``draft``, ``normal``, ``high``): :class:`mjswarm.viz.video.FramePipeline`
  filling the scene, drawing the overlay (trails and markers, as ``sim --video`` does by
  default), rendering and encoding to an mp4, the file closed.

The repeats interleave bare and presets, so a machine whose load changes affects all alike.
With ``--e2e`` it also times the command line end to end (subprocesses, wall clock):
``mjswarm sim SCENE --out`` (simulation only), ``mjswarm sim SCENE --video`` and
``mjswarm replay REC --video`` per preset, and reports frames/s and the ratio to ``bare``.

Examples::

    MUJOCO_GL=egl python scripts/bench_render.py scenes/hexagon_dynamic.xml
    MUJOCO_GL=egl python scripts/bench_render.py scenes/hexagon_dynamic.xml --e2e --seconds 60
    MUJOCO_GL=egl python scripts/bench_render.py --drones 256 --e2e --seconds 10

``--drones N`` films the grid scene of ``scripts/bench.py`` with N drones instead of a file.
``--breakdown`` prints the CPU milliseconds of each stage of one ``normal`` frame (simulation,
scene filling, drawing with and without trails and markers, writing the overlay)::

    MUJOCO_GL=egl python scripts/bench_render.py swarm100.yaml --breakdown --settle 15 --frames 9
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

PRESETS = ("draft", "normal", "high")


def _scene_file(args: argparse.Namespace, tmp: Path) -> Path:
    if args.drones:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench import swarm_mission  # type: ignore[import-not-found]

        mission = swarm_mission(args.drones, duration=max(args.seconds, 1.0))
        path = tmp / f"bench_{args.drones}.yaml"
        path.write_text(json.dumps(mission))  # JSON is YAML
        return path
    return Path(args.scene)


def bench_frames(scene_path: Path, args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    """In-process frames/s of bare and of each preset (see the module docstring)."""
    import mujoco
    import numpy as np

    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation
    from mjswarm.viz.overlay import Overlay
    from mjswarm.viz.video import FramePipeline

    scene = load_scene(scene_path)
    sim = Simulation(scene)
    ticks = int(round(args.settle / sim.dt_control))
    ov = Overlay.for_simulation(sim)
    for k in range(ticks):
        sim.step()
        if k % 3 == 0:
            ov.update(sim.time, np.asarray(sim.view.pos))
    w, h, cam, n = args.width, args.height, args.camera, args.frames
    bare_model = scene.model  # the scene as compiled: MuJoCo's default visual settings
    out: dict[str, list[float]] = {"bare": [], **{p: [] for p in PRESETS}}
    info: dict[str, Any] = {}
    for _ in range(args.repeats):
        r = mujoco.Renderer(bare_model, h, w)
        r.update_scene(sim.data, camera=cam)
        r.render()  # warm
        t0 = time.perf_counter()
        for _ in range(n):
            r.update_scene(sim.data, camera=cam)
            r.render()
        out["bare"].append(n / (time.perf_counter() - t0))
        info["bare_ngeom"] = int(r.scene.ngeom)
        r.close()
        for preset in PRESETS:
            pipe = FramePipeline(
                scene.model,
                [tmp / f"{preset}.mp4"],
                width=w,
                height=h,
                fps=30,
                quality=preset,
                n_drones=sim.n,
                leader=int(sim.mission.drones.leader),
                span=2.0 * float(sim.airframe.collision_radius),
                colors=ov.colors,
            )
            t0 = time.perf_counter()  # the context's creation is paid once per video
            for _ in range(n):
                scn = pipe.scene(sim.data, cam, drone_pos=np.asarray(sim.view.pos))
                if not args.no_overlay:
                    ov.draw(scn, frame_height=h)
                info[f"{preset}_ngeom"] = int(scn.ngeom)
                info[f"{preset}_culled"] = int(pipe.culled)
                pipe.submit()
            pipe.close()
            out[preset].append(n / (time.perf_counter() - t0))
            info["renderer"] = pipe.renderer_name
    fps = {k: statistics.median(v) for k, v in out.items()}
    return {"fps": fps, "runs": out, **info}


def breakdown(scene_path: Path, args: argparse.Namespace, tmp: Path) -> list[tuple[str, float]]:
    """CPU milliseconds per frame of each stage of one ``normal`` frame (process CPU time).

    ``time.process_time`` counts every thread of the process (llvmpipe's too), so the numbers
    hold while other jobs share the machine; medians of ``--frames`` repeats.
    """
    import mujoco
    import numpy as np

    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation
    from mjswarm.viz.overlay import Overlay
    from mjswarm.viz.video import FramePipeline

    scene = load_scene(scene_path)
    sim = Simulation(scene)
    ov = Overlay.for_simulation(sim)
    t0 = time.process_time()
    ticks = int(round(args.settle / sim.dt_control))
    for k in range(ticks):
        sim.step()
        if k % 3 == 0:
            ov.update(sim.time, np.asarray(sim.view.pos))
    rows = [("simulation, per 1/30 s of flight", (time.process_time() - t0) / (args.settle * 30))]
    w, h = args.width, args.height
    pipe = FramePipeline(
        scene.model, [tmp / "b.mp4"], width=w, height=h, fps=30, quality="normal",
        n_drones=sim.n, leader=int(sim.mission.drones.leader),
        span=2.0 * float(sim.airframe.collision_radius), colors=ov.colors,
    )  # fmt: skip
    gl = mujoco.GLContext(w, h)
    gl.make_current()
    ctx = mujoco.MjrContext(pipe.model, mujoco.mjtFontScale.mjFONTSCALE_100)
    mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, ctx)
    rect, buf = mujoco.MjrRect(0, 0, w, h), np.empty((h, w, 3), np.uint8)
    pos = np.asarray(sim.view.pos)

    def med(f: Any) -> float:
        ts = []
        for _ in range(args.frames):
            t = time.process_time()
            f()
            ts.append(time.process_time() - t)
        return statistics.median(ts)

    def render() -> None:
        mujoco.mjr_render(rect, scn, ctx)
        mujoco.mjr_readPixels(buf, None, rect, ctx)

    def fill() -> Any:  # a scene filled but not submitted: its slot goes back at once
        s = pipe.scene(sim.data, args.camera, drone_pos=pos)
        pipe._free.put(pipe._slot)  # noqa: SLF001 - a benchmark reusing one slot
        pipe._slot = -1  # noqa: SLF001
        return s

    rows.append(("fill the scene (mjv_updateScene, LOD, culling)", med(fill)))
    scn = fill()
    base = int(scn.ngeom)
    rows.append((f"draw: the scene alone, {base} geoms", med(render)))
    for label, trails, markers in (
        ("trails and markers", True, True),
        ("trails only", True, False),
        ("markers only", False, True),
    ):
        ov.trails, ov.markers = trails, markers
        rows.append((f"write the overlay: {label}", med(lambda: _redraw(ov, scn, base, h))))
        _redraw(ov, scn, base, h)
        rows.append((f"draw: scene + {label}, {int(scn.ngeom)} geoms", med(render)))
    pipe.close()
    ctx.free()
    gl.free()
    return rows


def _redraw(ov: Any, scn: Any, base: int, height: int) -> None:
    scn.ngeom = base
    ov.draw(scn, frame_height=height)


def pictures(scene_path: Path, args: argparse.Namespace, tmp: Path, out_dir: Path) -> list[Path]:
    """One PNG per preset and camera (``chase`` and ``follow``, with the default overlay)."""
    import numpy as np
    from PIL import Image

    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.simulation import Simulation
    from mjswarm.viz.overlay import Overlay
    from mjswarm.viz.video import FramePipeline

    scene = load_scene(scene_path)
    sim = Simulation(scene)
    ov = Overlay.for_simulation(sim)
    for k in range(int(round(args.settle / sim.dt_control))):
        sim.step()
        if k % 3 == 0:
            ov.update(sim.time, np.asarray(sim.view.pos))
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for preset in PRESETS:
        for cam in ("chase", "follow"):
            got: list[np.ndarray] = []

            def grab(frame: np.ndarray, _cap: Any, got: list[np.ndarray] = got) -> np.ndarray:
                got.append(frame.copy())
                return frame

            pipe = FramePipeline(
                scene.model,
                [tmp / "pic.mp4"],
                width=args.width,
                height=args.height,
                fps=30,
                quality=preset,
                n_drones=sim.n,
                leader=int(sim.mission.drones.leader),
                span=2.0 * float(sim.airframe.collision_radius),
                colors=ov.colors,
                annotate=grab,
            )
            scn = pipe.scene(sim.data, cam, drone_pos=np.asarray(sim.view.pos))
            # as sim --video draws them: the follow camera's drone without its marker
            hide = (int(sim.mission.drones.leader),) if cam == "follow" else ()
            ov.draw(scn, frame_height=args.height, hide_markers=hide)
            pipe.submit()
            pipe.close()
            img = Image.fromarray(got[0]).quantize(colors=96, method=Image.Quantize.FASTOCTREE)
            path = out_dir / f"render_{preset}_{cam}.png"
            img.save(path, optimize=True)
            written.append(path)
    return written


def _timed(cmd: list[str]) -> tuple[float | str, float]:
    """``(wall seconds or the error line when it fails, CPU seconds)`` of ``cmd``.

    The CPU seconds (user + system, the command and its children: render threads, ffmpeg)
    say what the run costs apart from other jobs sharing the machine.
    """
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        return f"failed: {proc.stderr.strip()[-300:]}", cpu
    return wall, cpu


def bench_e2e(
    scene_path: Path, args: argparse.Namespace, tmp: Path, bare_fps: float
) -> list[dict[str, Any]]:
    """Wall time of ``sim --out``, ``sim --video`` and ``replay --video`` per preset."""
    exe = [sys.executable, "-m", "mjswarm.cli"]
    dur = ["--duration", str(args.seconds)]
    size = ["--width", str(args.width), "--height", str(args.height), "--camera", args.camera]
    rec = tmp / "rec.npz"
    frames = int(args.seconds * 30) + 1
    runs: list[tuple[str, list[str]]] = [
        ("sim --out (no video)", [*exe, "sim", str(scene_path), "--out", str(rec), *dur])
    ]
    for preset in args.e2e_presets:
        q = ["--quality", preset]
        vid = str(tmp / f"e2e_{preset}.mp4")
        sim = [*exe, "sim", str(scene_path), "--video", vid, *dur, *size, *q]
        runs.append((f"sim --video {preset}", sim))
        replay = [*exe, "replay", str(rec), "--video", vid, *size, *q]
        runs.append((f"replay --video {preset}", replay))
    rows: list[dict[str, Any]] = []
    for what, cmd in runs:
        wall, cpu = _timed([*cmd, "-q"])
        row: dict[str, Any] = {"what": what, "wall_s": wall, "cpu_s": cpu}
        if isinstance(wall, float) and "--video" in cmd:
            row["fps"] = frames / wall
            row["ratio_to_bare"] = row["fps"] / bare_fps
        rows.append(row)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", nargs="?", default="scenes/hexagon_dynamic.xml")
    ap.add_argument("--drones", type=int, default=0, help="film scripts/bench.py's N-drone grid")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--camera", default="chase")
    ap.add_argument("--frames", type=int, default=30, help="frames per measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--settle", type=float, default=10.0, help="simulated seconds before filming")
    ap.add_argument("--e2e", action="store_true", help="also time the command line end to end")
    ap.add_argument("--seconds", type=float, default=60.0, help="--e2e: simulated seconds")
    ap.add_argument("--e2e-presets", nargs="+", default=["normal"], choices=PRESETS)
    ap.add_argument("--no-overlay", action="store_true", help="presets without trails/markers")
    ap.add_argument("--pictures", metavar="DIR", help="write one PNG per preset and camera")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--breakdown", action="store_true", help="CPU ms per stage of one normal frame")
    args = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        scene_path = _scene_file(args, tmp)
        if args.breakdown:
            for what, sec in breakdown(scene_path, args, tmp):
                print(f"{what:58s} {1e3 * sec:7.1f} ms CPU")
            return 0
        if args.pictures:
            for p in pictures(scene_path, args, tmp, Path(args.pictures)):
                print(f"{p} {p.stat().st_size // 1024} KB")
            return 0
        res = bench_frames(scene_path, args, tmp)
        if args.e2e:
            res["e2e"] = bench_e2e(scene_path, args, tmp, res["fps"]["bare"])
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    fps = res["fps"]
    print(
        f"{scene_path.name} {args.width}x{args.height} camera {args.camera}, "
        f"renderer {res.get('renderer') or '?'}, median of {args.repeats} x {args.frames} frames"
    )
    print(f"{'':8s} {'frames/s':>9s} {'x bare':>7s} {'geoms':>6s}")
    for k in ("bare", *PRESETS):
        print(f"{k:8s} {fps[k]:9.1f} {fps[k] / fps['bare']:7.2f} {res.get(k + '_ngeom', 0):6d}")
    for row in res.get("e2e", []):
        if isinstance(row["wall_s"], str):
            print(f"{row['what']:26s} {row['wall_s']}")
            continue
        extra = (
            f" {row['fps']:6.1f} frames/s, {row['ratio_to_bare']:.2f} x bare"
            if "fps" in row
            else ""
        )
        print(f"{row['what']:26s} {row['wall_s']:7.1f} s ({row['cpu_s']:6.1f} s CPU){extra}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
