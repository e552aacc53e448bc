"""Simulate SCENE (a scene .xml or a mission .yaml, built on the fly).

Outputs, each checked before anything is simulated (a wrong name is exit code 2 and costs
nothing): ``--out F.npz`` the recording, ``--video F.mp4`` (or ``.mkv``, ``.mov``) a video per
``--camera`` (one camera writes ``F`` itself, several write ``F_CAMERA.mp4`` each, as ``mjswarm
replay`` does), ``--metrics F.json`` the run's metrics. Files are written atomically: a hidden
temporary sibling renamed when complete.

``--record-hz HZ`` records exactly HZ or refuses: the control rate must be a whole multiple of
it (100 Hz control: 100, 50, 33.33333, 25, 20, 10... Hz; a rate within a millionth of one
records at exactly that one, so a refusal's list of valid rates can be typed as printed).
``--assert-success`` measures the run in memory when neither ``--out`` nor ``--metrics`` asks
for a file. A run too long to record in memory is
refused before it starts.

``--rerun REC`` flies a recording (schema 3) again from the file alone: the mission embedded in
its ``scene_xml`` (every override of the first run written in), its seed, duration and
recording interval; an environment's episode (schema 4) by its recorded actions, reset
draws and environment options (:class:`~mjswarm.envs.core.EpisodeRerun`); the arrays it
records are the first run's, bit for bit. SCENE and the options that change the flight
(:data:`FLIGHT_OPTIONS`) are refused beside it; the outputs are any run's.

``--web`` serves the run to a web browser as it is flown (:class:`~mjswarm.viz.web.LiveView`;
no display or OpenGL here): the page's address is printed on stdout when the run starts, the
run is held to ``--speed`` simulated seconds per wall second (default 1; ``max``: not held),
and when it ends ``--out`` is written, a second line says so and the page shows the finished
run until Ctrl-C, after which ``--metrics``, the summary and the verdict come as without
``--web``. ``--video`` is refused beside it.

Interruptions: SIGINT (Ctrl-C) or SIGTERM during the run stops it at the end of the current
control tick. ``--out`` is then saved with the samples recorded so far and marked
``"truncated": true`` in its meta; each video is closed and kept, a valid, shorter file up to the
last rendered frame; ``--metrics`` is not written (metrics and verdict describe whole runs:
``mjswarm report`` measures the truncated recording); ``--assert-success`` is not judged. One
line on stderr says what was kept, and the exit code is 130 for SIGINT, 143 for SIGTERM. A
second signal while stopping aborts at once: nothing more is written and no temporary file is
left. A signal before the run starts (while loading) writes nothing, with the same exit codes.
With ``--web``, a signal after the run has ended only stops the page.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjswarm.cli import logs
from mjswarm.cli.argtypes import positive_float, seed
from mjswarm.cli.options import (
    add_override_options,
    add_video_options,
    add_web_options,
    override_fields,
    overrides_from_args,
    web_host,
)
from mjswarm.cli.outputs import (
    JSON_SUFFIXES,
    RECORDING_SUFFIXES,
    VIDEO_SUFFIXES,
    distinct,
    output_file,
)
from mjswarm.cli.signals import GracefulStop, exit_code, signal_name
from mjswarm.errors import ConfigError, MjswarmError

HELP = "simulate a scene, optionally recording, rendering and measuring it"

#: Relative tolerance of "a whole multiple" between the control and recording rates: a rate
#: within it of the control rate / a whole number records at exactly that rate.
RATE_TOLERANCE = 1e-6
#: Significant digits of the valid rates a refusal lists: rounded to them, a rate is still
#: within :data:`RATE_TOLERANCE`, so any rate listed is accepted as typed.
RATE_DIGITS = 7


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm sim``."""
    parser.epilog = (
        "examples: mjswarm sim scenes/hexagon_dynamic.xml --video out.mp4; "
        "mjswarm sim scenes/square_static.yaml --out run.npz --metrics m.json --assert-success"
    )
    parser.add_argument(
        "scene",
        nargs="?",
        help="scene .xml (from mjswarm build), mission .yaml or a shipped name (mjswarm scenes)",
    )
    parser.add_argument(
        "--rerun",
        metavar="REC",
        help="fly the recording REC (.npz, schema 3; an environment's episode: 4) again as "
        "it was flown, from the file alone: its mission, seed, overrides, duration and "
        "recording rate, an episode's actions (no SCENE, and none of the options that "
        "change the flight)",
    )
    add_video_options(
        parser,
        video_help="render a video to F (.mp4, .mkv or .mov); several --camera: F_CAMERA.mp4 each",
        fps_help="video frames per second of simulated time (at most the control rate)",
    )
    parser.add_argument(
        "--inset",
        choices=("follow", "none"),
        help="follow: the follow camera's view of the leader in the bottom-right corner of "
        "each video not filmed by it; none: no inset (default: the mission's render.inset, "
        "follow)",
    )
    parser.add_argument("--out", metavar="F", help="record the trajectory to F (.npz)")
    parser.add_argument("--metrics", metavar="F", help="write the run's metrics to F (.json)")
    parser.add_argument("--duration", type=positive_float, metavar="S", help="seconds to simulate")
    parser.add_argument("--seed", type=seed, metavar="N", help="random seed (default: mission's)")
    add_override_options(parser)
    parser.add_argument(
        "--record-hz",
        type=positive_float,
        metavar="HZ",
        help="recording rate; the control rate must be a whole multiple of it "
        "(default: the control rate)",
    )
    parser.add_argument(
        "--assert-success", action="store_true", help="exit 1 when the mission's verdict is failure"
    )
    add_web_options(
        parser,
        web_help="watch the run in a web browser as it is flown (no display needed here): "
        "prints the page's address; when the run ends the page shows it until Ctrl-C",
    )
    parser.add_argument(
        "--speed",
        type=_watch_speed,
        default=None,
        metavar="X",
        help="--web: simulated seconds per wall second (default 1, real time); max: as fast "
        "as it can, the page showing the newest state",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")


# ----------------------------------------------------------------- checks
def record_interval(record_hz: float | None, dt_control: float) -> int:
    """Control ticks per recorded sample for ``record_hz`` (None: every tick).

    ``record_hz`` within :data:`RATE_TOLERANCE` (relative) of ``control rate / k`` records
    every ``k`` ticks.

    Raises:
        ConfigError: the rate is above the control rate, or the control rate is not a whole
            multiple of it; the message lists the valid rates near it (to
            :data:`RATE_DIGITS` digits, each of them accepted as printed).
    """
    if record_hz is None:
        return 1
    control_hz = 1.0 / dt_control
    ratio = control_hz / record_hz
    every = round(ratio)
    if every >= 1 and abs(ratio - every) <= RATE_TOLERANCE * ratio:
        return int(every)
    if record_hz > control_hz:
        raise ConfigError(
            f"--record-hz {record_hz:g}: above the control rate ({control_hz:g} Hz); "
            f"at most {control_hz:g} Hz"
        )
    low = max(1, math.floor(ratio) - 1)
    near = ", ".join(f"{control_hz / k:.{RATE_DIGITS}g}" for k in range(low, low + 4))
    raise ConfigError(
        f"--record-hz {record_hz:g}: the control rate ({control_hz:g} Hz) is not a whole "
        f"multiple of it; valid rates near it: {near} Hz (the control rate / a whole number)"
    )


def _check_fps(fps: int, dt_control: float, given: bool) -> None:
    control_hz = 1.0 / dt_control
    if fps > control_hz * (1.0 + RATE_TOLERANCE):
        what = f"--fps {fps}" if given else f"the mission's render.fps ({fps})"
        raise ConfigError(
            f"{what}: above the control rate ({control_hz:g} Hz); frames are taken at control "
            "ticks, so at most one per tick"
        )


#: the options beside the overrides (:func:`~mjswarm.cli.options.override_fields`) that
#: change how a run is flown: a rerun takes them from its recording
FLIGHT_OPTIONS = ("scene", "seed", "duration", "record_hz")


def _rerun(args: argparse.Namespace) -> tuple[Any, Any]:
    """``--rerun``: the recording's :class:`~mjswarm.io.record.Rerun` and what flies it (a
    Simulation, or an :class:`~mjswarm.envs.core.EpisodeRerun` for an environment's
    episode); no flight option."""
    flight = [*FLIGHT_OPTIONS, *(name for name, _ in override_fields())]
    given = [k for k in flight if getattr(args, k, None) is not None]
    if given:
        name = given[0] if given[0] == "scene" else "--" + given[0].replace("_", "-")
        what = "SCENE" if name == "scene" else name
        raise ConfigError(
            f"--rerun flies the recording as it was flown: {what} cannot be given with it"
        )
    from mjswarm.io.record import load_recording, rerun_scene
    from mjswarm.sim.simulation import Simulation

    again = rerun_scene(load_recording(args.rerun), origin=str(args.rerun))
    if again.episode is None:
        return again, Simulation(again.scene, seed=again.seed)
    try:
        from mjswarm.envs.core import EpisodeRerun
    except ImportError as exc:  # the rl extra is not installed
        raise ConfigError(f"{args.rerun}: an environment's episode: {exc}") from None
    return again, EpisodeRerun(again, origin=str(args.rerun))


def _command_line(args: argparse.Namespace) -> list[str] | None:
    """``mjswarm`` and the arguments it was given (None where not run from the command line)."""
    argv = getattr(args, "argv", None)
    return None if argv is None else ["mjswarm", *argv]


# ------------------------------------------------------------------- hooks
class HookGroup:
    """Several hooks as one: a hook that fails to start has the started ones closed first."""

    def __init__(self, hooks: Sequence[Any]) -> None:
        self.hooks = list(hooks)
        self._started: list[Any] = []

    def start(self, sim: Any) -> None:
        for h in self.hooks:
            try:
                h.start(sim)
            except BaseException:
                self.close(sim, False)
                raise
            self._started.append(h)

    def after_tick(self, sim: Any) -> None:
        for h in self.hooks:
            h.after_tick(sim)

    def close(self, sim: Any, ok: bool) -> None:
        started, self._started = self._started, []
        error: BaseException | None = None
        for h in started:
            try:
                h.close(sim, ok)
            except BaseException as exc:  # close them all, then raise the first failure
                error = error or exc
        if error is not None:
            raise error


class RenderGuard:
    """A video hook whose OpenGL or encoder failures become one-line :class:`RenderError`.

    MuJoCo reports a missing display or OpenGL library as ``mujoco.FatalError`` or
    ``RuntimeError`` when the renderer is made; ffmpeg failures surface as ``OSError`` or
    ``RuntimeError``. The wrapped hook is rendering code only, so any such error is the
    renderer's.
    """

    def __init__(self, hook: Any, label: str) -> None:
        self.hook = hook
        self.label = label

    def _guarded(self, call: Any, *args: Any) -> None:
        try:
            call(*args)
        except MjswarmError:
            raise
        except Exception as exc:
            from mjswarm.viz.video import render_error

            raise render_error(exc, self.label) from None

    def start(self, sim: Any) -> None:
        self._guarded(self.hook.start, sim)

    def after_tick(self, sim: Any) -> None:
        self._guarded(self.hook.after_tick, sim)

    def close(self, sim: Any, ok: bool) -> None:
        self._guarded(self.hook.close, sim, ok)

    @property
    def frames(self) -> int:
        return int(self.hook.frames)


class Progress:
    """A one-line progress bar on stderr (shown when stderr is a terminal)."""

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


# --------------------------------------------------------------------- run
def run(args: argparse.Namespace) -> int:
    """``mjswarm sim``: 0 ok, 1 diverged or failed ``--assert-success``, 130/143 interrupted."""
    _check_web(args)
    out = output_file(args.out, "--out", "a recording", RECORDING_SUFFIXES) if args.out else None
    metrics_path = (
        output_file(args.metrics, "--metrics", "a metrics file", JSON_SUFFIXES)
        if args.metrics
        else None
    )
    video = output_file(args.video, "--video", "a video", VIDEO_SUFFIXES) if args.video else None
    if video is not None:
        from mjswarm.viz.video import select_gl_backend

        select_gl_backend()  # before MuJoCo is imported
    logs.route_mujoco_warnings()

    from mjswarm.sim.simulation import Simulation

    if args.rerun is not None:
        again, sim = _rerun(args)
        scene, duration, every = again.scene, again.duration, again.every
    else:
        if args.scene is None:
            raise ConfigError("a SCENE to fly, or --rerun REC")
        from mjswarm.experiments.runs import prepare

        scene = prepare(args.scene, overrides=overrides_from_args(args))
        duration = args.duration or scene.mission.timing.duration
        sim = Simulation(scene)
        every = record_interval(args.record_hz, sim.dt_control)
    mission = scene.mission

    render = mission.render
    cameras = list(args.camera or [render.camera])
    width, height = args.width or render.width, args.height or render.height
    fps = args.fps or render.fps
    quality = args.quality or render.quality
    inset = args.inset or render.inset
    videos: list[Path] = []
    if video is not None:
        from mjswarm.viz.replay import check_cameras, video_paths
        from mjswarm.viz.video import check_video_size

        check_cameras(scene.model, cameras)
        check_video_size(width, height)
        _check_fps(fps, sim.dt_control, args.fps is not None)
        videos = video_paths(video, cameras)
    distinct(
        [p for p in (out, metrics_path, *videos) if p is not None],
        "--video, --out and --metrics",
    )

    recorder = None
    if out is not None or metrics_path is not None or args.assert_success or args.web:
        from mjswarm.io.record import Recorder

        # a run too long to record in memory is refused here, before anything runs
        recorder = Recorder.for_scene(
            scene,
            every=every,
            duration=duration,
            command=_command_line(args),
            episode=getattr(sim, "episode", None),  # an environment's, flown again
        )

    with contextlib.ExitStack() as stack:
        from mjswarm.io.atomic import atomic_path

        hooks: list[Any] = [] if recorder is None else [recorder]
        video_hooks = _video_hooks(
            args, sim, cameras, [stack.enter_context(atomic_path(p)) for p in videos],
            width=width, height=height, fps=fps, quality=quality, inset=inset,
        )  # fmt: skip
        hooks += video_hooks
        live = _live_view(args, stack, recorder, scene) if args.web else None
        if live is not None:
            hooks.append(live[0])
        if not args.quiet and sys.stderr.isatty():
            hooks.append(Progress(duration))
        wall = time.perf_counter()
        with GracefulStop() as stop:
            sim.run(duration, [HookGroup(hooks)], stop=stop)
        wall = time.perf_counter() - wall
        if stop.signum is not None:
            return _interrupted(stop.signum, sim.time, duration, recorder, out, videos)
        if recorder is not None and out is not None:
            recorder.save(out)
        if live is not None:
            _watch_finished(*live, mission.name, sim.time)

    verdict_ok = True
    if recorder is not None and (metrics_path is not None or args.assert_success):
        from mjswarm.io.metrics import compute_metrics, write_metrics

        metrics = compute_metrics(recorder.recording())
        if metrics_path is not None:
            write_metrics(metrics, metrics_path)
        verdict_ok = bool(metrics.get("success", True))
    if not args.quiet:
        msg = f"simulated {sim.time:.2f} s of {mission.name} ({sim.n} drones) in {wall:.2f} s"
        msg += f", {sim.time / wall:.1f}x real time"
        if video_hooks:
            frames = sum(v.frames for v in video_hooks)
            msg += f", {frames} frames ({frames / wall:.1f} frames/s wall, quality {quality})"
        print(msg, file=sys.stderr)
        from mjswarm.io.report import crash_lines

        for line in crash_lines(sim.names, sim.view.crash_time, sim.view.crash_reason):
            print(f"mjswarm: {line}", file=sys.stderr)
    if args.assert_success and not verdict_ok:
        print("mjswarm: mission verdict: failure", file=sys.stderr)
        return 1
    return 0


# -------------------------------------------------------------------- --web
def _watch_speed(text: str) -> float:
    """``--speed``: a positive number, or ``max`` (infinity: not held to the wall clock)."""
    return math.inf if text == "max" else positive_float(text)


def _check_web(args: argparse.Namespace) -> None:
    """``--host``, ``--port`` and ``--speed`` only with ``--web``, which films nothing (else
    ConfigError)."""
    if args.web and args.video:
        raise ConfigError(
            "--web and --video are exclusive (watch the run or film it; mjswarm replay "
            "--video films a recording)"
        )
    if not args.web:
        given = [f"--{k}" for k in ("host", "port", "speed") if getattr(args, k) is not None]
        if given:
            verb = "applies" if len(given) == 1 else "apply"
            raise ConfigError(f"{' and '.join(given)} {verb} only to --web")


def _live_view(
    args: argparse.Namespace, stack: contextlib.ExitStack, recorder: Any, scene: Any
) -> tuple[Any, GracefulStop]:
    """``--web``: the hook serving the run, and the Ctrl-C that ends the serving after it.

    Both are held by ``stack``; the server stops first and a signal while it stops, or
    after the run at any moment, only ends the serving (exit as without ``--web``).
    """
    from mjswarm.viz.replay import check_cameras
    from mjswarm.viz.web import LiveView

    cameras = list(args.camera or [])
    if len(cameras) > 1:
        raise ConfigError("--web starts on one --camera (the page switches between them)")
    check_cameras(scene.model, cameras)
    host = web_host(args, what="the run")
    name = scene.mission.name
    speed = 1.0 if args.speed is None else args.speed

    def announce(url: str) -> None:
        print(f"run of {name} at {url} (Ctrl-C stops)", flush=True)

    serving = stack.enter_context(GracefulStop())
    live = LiveView(
        recorder,
        host=host,
        port=args.port,
        camera=cameras[0] if cameras else None,
        overlay=dict(trails=args.trails, markers=args.markers, ellipsoids=args.ellipsoids),
        speed=None if math.isinf(speed) else speed,
        on_start=announce,
    )
    return stack.enter_context(live), serving


def _watch_finished(live: Any, serving: GracefulStop, name: str, t: float) -> None:
    """After the run: the page shows it until Ctrl-C (or the viewer closes)."""
    print(f"run of {name} ended at t = {t:.2f} s; {live.url} shows it (Ctrl-C stops)", flush=True)
    live.wait(serving)


def _video_hooks(
    args: argparse.Namespace,
    sim: Any,
    cameras: Sequence[str],
    paths: Sequence[Path],
    *,
    width: int,
    height: int,
    fps: int,
    quality: str,
    inset: str = "none",
) -> list[RenderGuard]:
    """One guarded :class:`~mjswarm.viz.video.VideoHook` per camera, sharing one overlay."""
    if not paths:
        return []
    from mjswarm.viz.overlay import drone_colors
    from mjswarm.viz.video import FOLLOW_CAMERA, VideoHook

    decorate = annotate = caption = None
    colors = drone_colors(sim.n, sim.mission.drones.leader)
    if args.trails or args.markers or args.overlay or args.ellipsoids:
        from mjswarm.viz.overlay import Overlay

        overlay = Overlay.for_simulation(
            sim,
            trails=args.trails,
            markers=args.markers,
            target=args.markers,
            text=args.overlay,
            ellipsoids=args.ellipsoids,
            frame_height=height,
        )
        decorate = overlay.decorate
        colors = overlay.colors
        if args.overlay:
            annotate = overlay.annotate

            def caption(_sim: Any, ov: Any = overlay) -> list[str]:
                return list(ov.caption())

    hooks = []
    for camera, path in zip(cameras, paths):
        hook = VideoHook(
            path,
            width=width,
            height=height,
            fps=fps,
            camera=camera,
            decorate=_follow_decorate(decorate, sim) if camera == FOLLOW_CAMERA else decorate,
            annotate=annotate,
            caption=caption,
            quality=quality,
            colors=colors,
            inset=inset,
        )
        hooks.append(RenderGuard(hook, f"the {camera!r} video"))
    return hooks


def _follow_decorate(decorate: Any, sim: Any) -> Any:
    """The overlay's callback for the follow camera: the leader without its marker, which
    would hide the drone that camera films from close by."""
    if decorate is None:
        return None
    import functools

    return functools.partial(decorate, hide_markers=(int(sim.mission.drones.leader),))


def _interrupted(
    signum: int,
    t: float,
    duration: float,
    recorder: Any,
    out: Path | None,
    videos: Sequence[Path],
) -> int:
    """Save what was simulated (inside the caller's atomic video paths); the exit code."""
    kept = []
    if recorder is not None and out is not None:
        recorder.save(out, truncated=True)
        kept.append(f"{out} (truncated)")
    kept += [str(p) for p in videos]
    what = f"kept {', '.join(kept)}" if kept else "nothing to keep"
    print(
        f"mjswarm: interrupted by {signal_name(signum)} at t = {t:.2f} s of {duration:g} s; {what}",
        file=sys.stderr,
    )
    return exit_code(signum)
