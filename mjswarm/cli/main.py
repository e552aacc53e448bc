"""The ``mjswarm`` command line.

Exit codes: 0 the command ran; 1 the run itself failed (diverged, or
``--assert-success`` and the mission failed); 2 bad input (one line on
stderr, no traceback, no partial output file); 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import time
from collections.abc import Sequence
from typing import Any, NoReturn

from mjswarm import __version__
from mjswarm.cli.argtypes import nonnegative_float, positive_float, positive_int, seed
from mjswarm.errors import ConfigError, MjswarmError

log = logging.getLogger("mjswarm")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(
        prog="mjswarm",
        description="Multi-quadrotor formation flight in MuJoCo: MPC + improved APF.",
    )
    parser.add_argument("--version", action="version", version=f"mjswarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    sim = sub.add_parser(
        "sim",
        help="simulate a scene, optionally recording, rendering and measuring it",
        description="Simulate SCENE (a scene .xml or a mission .yaml, built on the fly).",
        epilog="example: mjswarm sim scenes/hexagon_dynamic.xml --video out.mp4",
    )
    sim.add_argument("scene", help="scene .xml (from mjswarm build) or mission .yaml")
    sim.add_argument("--video", metavar="F", help="render an mp4 video to F")
    sim.add_argument("--out", metavar="F", help="record the trajectory to F (.npz)")
    sim.add_argument("--metrics", metavar="F", help="write the run's metrics to F (.json)")
    sim.add_argument("--duration", type=positive_float, metavar="S", help="seconds to simulate")
    sim.add_argument("--seed", type=seed, metavar="N", help="random seed (default: mission's)")
    sim.add_argument("--camera", metavar="NAME", help="video camera: chase, top, overview")
    sim.add_argument("--fps", type=positive_int, metavar="N", help="video frames per second")
    sim.add_argument("--width", type=positive_int, metavar="W", help="video width [px]")
    sim.add_argument("--height", type=positive_int, metavar="H", help="video height [px]")
    sim.add_argument(
        "--trails",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="video: fading trails and markers on the drones (default on)",
    )
    sim.add_argument(
        "--overlay", action="store_true", help="video: caption with time, slot error, clearance"
    )
    sim.add_argument(
        "--ellipsoids", action="store_true", help="video: draw each drone's repulsion ellipsoid"
    )
    sim.add_argument(
        "--controller", choices=("mpc", "baseline"), help="override the mission's controller"
    )
    sim.add_argument(
        "--apf", choices=("improved", "classic", "off"), help="override the potential field"
    )
    sim.add_argument(
        "--record-hz",
        type=positive_float,
        metavar="HZ",
        help="recording rate (default: control rate)",
    )
    sim.add_argument(
        "--perturb",
        type=nonnegative_float,
        metavar="M",
        help="move drone and obstacle starts by up to M metres (random, from --seed)",
    )
    sim.add_argument(
        "--assert-success", action="store_true", help="exit 1 when the mission's verdict is failure"
    )
    sim.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")

    build = sub.add_parser(
        "build",
        help="build a scene .xml from a mission .yaml",
        description="Turn a mission file into a self-contained MJCF scene.",
    )
    build.add_argument("mission", help="mission .yaml")
    build.add_argument("-o", "--output", required=True, metavar="SCENE", help="scene .xml to write")

    for name, (module, summary) in PLUGINS.items():
        mod = importlib.import_module(module)
        mod.add_arguments(
            sub.add_parser(name, help=summary, description=(mod.__doc__ or "").split("\n\n")[0])
        )
    return parser


#: Subcommands that live in their own module: name -> (module, one-line help). Each module
#: provides ``add_arguments(parser)`` and ``run(args) -> int`` and imports heavy
#: dependencies lazily, inside ``run``.
PLUGINS: dict[str, tuple[str, str]] = {
    "replay": ("mjswarm.viz.replay", "replay a recording in the viewer, or re-render it to video"),
    "plot": ("mjswarm.viz.plot", "plot a recording's paths, errors and clearances to PNG files"),
    "report": ("mjswarm.io.report", "print a recording's metrics and verdict as a table or JSON"),
    "sweep": (
        "mjswarm.experiments.sweep",
        "fly a scene over many seeds in parallel, one metrics row each",
    ),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mjswarm`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    if args.command is None:
        parser.print_help()
        return 2
    try:
        if args.command == "sim":
            return _cmd_sim(args)
        if args.command == "build":
            return _cmd_build(args)
        if args.command in PLUGINS:
            return int(importlib.import_module(PLUGINS[args.command][0]).run(args))
    except KeyboardInterrupt:
        print("mjswarm: interrupted", file=sys.stderr)
        return 130
    except MjswarmError as exc:
        code = 1 if type(exc).__name__ == "DivergedError" else 2
        print(f"mjswarm: error: {_one_line(exc)}", file=sys.stderr)
        return code
    parser.error(f"unknown command {args.command!r}")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


# --------------------------------------------------------------------- build
def _cmd_build(args: argparse.Namespace) -> int:
    from mjswarm.io.atomic import atomic_path, check_writable
    from mjswarm.scene.builder import build_xml
    from mjswarm.scene.mission import load_mission

    out = check_writable(args.output)
    if out.suffix.lower() != ".xml":
        raise ConfigError(f"{out}: a scene file must end in .xml")
    try:
        xml = build_xml(load_mission(args.mission))
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(
            msg if msg.startswith(str(args.mission)) else f"{args.mission}: {msg}"
        ) from None
    with atomic_path(out) as tmp:
        tmp.write_text(xml, encoding="utf-8")
    return 0


# ----------------------------------------------------------------------- sim
def _cmd_sim(args: argparse.Namespace) -> int:
    from mjswarm.io.atomic import check_writable

    outputs = {k: getattr(args, k) for k in ("video", "out", "metrics") if getattr(args, k)}
    for value in outputs.values():
        check_writable(value)
    if len(set(map(str, outputs.values()))) < len(outputs):
        raise ConfigError("--video, --out and --metrics must name different files")
    if args.video:
        from mjswarm.viz.video import check_video_size, select_gl_backend

        select_gl_backend()  # before MuJoCo is imported
    import contextlib

    from mjswarm.experiments.runs import prepare
    from mjswarm.io.atomic import atomic_path
    from mjswarm.io.record import Recorder
    from mjswarm.sim.simulation import Simulation

    prep = prepare(
        args.scene,
        seed=args.seed,
        perturb=args.perturb or 0.0,
        controller=args.controller,
        apf=args.apf,
    )
    mission, xml = prep.mission, prep.xml
    duration = args.duration or mission.timing.duration
    sim = Simulation(prep.model, mission, seed=prep.seed)
    hooks: list[Any] = []
    recorder = None
    if args.out or args.metrics:
        every = 1
        if args.record_hz:
            every = max(1, int(round(1.0 / (args.record_hz * sim.dt_control))))
        recorder = Recorder(duration, every=every, scene_xml=xml, scene=str(args.scene))
        hooks.append(recorder)
    render = mission.render
    width = args.width or render.width
    height = args.height or render.height
    fps = args.fps or render.fps
    camera = args.camera or render.camera
    with contextlib.ExitStack() as stack:
        video = None
        if args.video:
            from mjswarm.viz.video import VideoHook

            check_video_size(width, height)
            tmp = stack.enter_context(atomic_path(args.video))
            from mjswarm.viz.overlay import Overlay

            overlay = Overlay.for_simulation(
                sim, trails=args.trails, text=args.overlay, ellipsoids=args.ellipsoids
            )
            video = VideoHook(
                tmp,
                width=width,
                height=height,
                fps=fps,
                camera=camera,
                decorate=overlay.decorate,
                annotate=overlay.annotate if args.overlay else None,
            )
            hooks.append(video)
        if not args.quiet and sys.stderr.isatty():
            hooks.append(_Progress(duration))
        wall = time.perf_counter()
        sim.run(duration, hooks)
        wall = time.perf_counter() - wall
        if recorder is not None and args.out:
            recorder.save(args.out)
    verdict_ok = True
    if args.metrics or args.assert_success:
        verdict_ok = _write_metrics(args, recorder, sim)
    if not args.quiet:
        msg = f"simulated {sim.time:.2f} s of {mission.name} ({sim.n} drones) in {wall:.2f} s"
        msg += f", {sim.time / wall:.1f}x real time"
        if video is not None:
            msg += f", {video.frames} frames ({video.frames / wall:.1f} frames/s wall)"
        print(msg, file=sys.stderr)
    if args.assert_success and not verdict_ok:
        print("mjswarm: mission verdict: failure", file=sys.stderr)
        return 1
    return 0


def _write_metrics(args: argparse.Namespace, recorder: Any, sim: Any) -> bool:
    from mjswarm.io.metrics import compute_metrics, write_metrics

    assert recorder is not None
    metrics = compute_metrics(recorder.payload(), recorder.meta(sim))
    if args.metrics:
        write_metrics(metrics, args.metrics)
    return bool(metrics.get("success", True))


class _Progress:
    """A one-line progress bar on stderr (the CLI owns the terminal)."""

    def __init__(self, duration: float) -> None:
        self.duration = duration
        self._last = 0.0
        self._t0 = 0.0

    def start(self, sim: Any) -> None:
        self._t0 = time.perf_counter()

    def after_tick(self, sim: Any) -> None:
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        frac = min(1.0, sim.time / self.duration)
        bar = "#" * int(frac * 30)
        rate = sim.time / max(now - self._t0, 1e-9)
        sys.stderr.write(f"\r[{bar:<30}] {sim.time:6.1f}/{self.duration:.1f} s  {rate:6.1f}x ")
        sys.stderr.flush()

    def close(self, sim: Any, ok: bool) -> None:
        sys.stderr.write("\r" + " " * 60 + "\r")
        sys.stderr.flush()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
