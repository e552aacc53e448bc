"""Replay a recorded run from its .npz alone: in MuJoCo's viewer, in a web browser, as a video.

The model is rebuilt from the recording's scene; no controller or planner code runs and no
physics step is taken (:mod:`mjswarm.viz.replay`). Without ``--video`` or ``--web`` the
interactive viewer opens (it needs a display). With ``--web`` a web server shows the replay
in a browser (:mod:`mjswarm.viz.web`; no display or OpenGL on this machine): the page's address
is printed, Ctrl-C stops it. With ``--video F`` (``.mp4``, ``.mkv`` or ``.mov``) the run is
re-rendered headless; one ``--camera`` writes ``F`` itself, several write ``F_CAMERA.mp4`` each.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from mjswarm.cli import logs
from mjswarm.cli.argtypes import nonnegative_float, positive_float, positive_int
from mjswarm.cli.options import add_video_options, add_web_options, web_host
from mjswarm.cli.outputs import VIDEO_SUFFIXES, distinct, output_file
from mjswarm.cli.signals import GracefulStop
from mjswarm.errors import ConfigError

HELP = "replay a recording in the viewer or a web browser, or re-render it to video"

KEYS_HELP = """\
keys in the viewer:
  space         play / pause
  right, left   one recorded sample forward / back (when paused)
  up, down      play faster / slower (x2, /2)
  home          back to the start
  L             toggle looping
  , .           scrub 5 s back / forward

in the browser (--web): the timeline's slider scrubs the whole recording; space plays and
pauses; left / right step one recorded sample (when paused); the speed field sets the speed

examples:
  mjswarm replay run.npz --speed 2 --loop
  mjswarm replay run.npz --web                # then open the printed http://127.0.0.1:8080/
  mjswarm replay run.npz --video out.mp4 --camera top --camera chase   # out_top.mp4, out_chase.mp4
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm replay``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = KEYS_HELP
    parser.add_argument("recording", help="a run recorded with mjswarm sim --out (.npz)")
    add_video_options(
        parser,
        video_help="render headless to F (.mp4, .mkv or .mov) instead of viewing",
        fps_help="video frames per second",
    )
    parser.add_argument(
        "--inset",
        choices=("follow", "none"),
        help="video: follow puts the follow camera's view of the leader in the bottom-right "
        "corner of each video not filmed by it; none: no inset (default: the recording's "
        "render.inset, follow)",
    )
    parser.add_argument(
        "--speed",
        type=positive_float,
        default=1.0,
        metavar="X",
        help="playback speed, recorded seconds per wall (or video) second (default 1)",
    )
    add_web_options(
        parser,
        web_help="serve the replay to a web browser instead (no display needed here); prints "
        "the page's address, Ctrl-C stops",
    )
    parser.add_argument(
        "--loop", action="store_true", help="viewer and --web: start over at the end"
    )
    parser.add_argument(
        "--start",
        type=nonnegative_float,
        default=0.0,
        metavar="S",
        help="start S seconds into the recording (default 0)",
    )
    parser.add_argument(
        "--max-frames",
        type=positive_int,
        metavar="N",
        help="stop after N rendered frames (viewer: then close; for tests and previews)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")


def run(args: argparse.Namespace) -> int:
    """``mjswarm replay``: view or re-render a recording; 0 on success."""
    if args.web:
        return _run_web(args)
    if args.host is not None or args.port is not None:
        raise ConfigError("--host and --port apply to --web")
    if args.video:
        return _run_video(args)
    return _run_viewer(args)


def _overlay(rep: Any, args: argparse.Namespace) -> Any:
    from mjswarm.viz.replay import make_overlay

    return make_overlay(
        rep,
        trails=args.trails,
        markers=args.markers,
        ellipsoids=args.ellipsoids,
        text=args.overlay,
    )


def _run_video(args: argparse.Namespace) -> int:
    out = output_file(args.video, "--video", "a video", VIDEO_SUFFIXES)
    from mjswarm.viz.video import check_video_size, select_gl_backend

    select_gl_backend()  # before MuJoCo is imported
    logs.route_mujoco_warnings()
    from mjswarm.viz.replay import (
        check_cameras,
        check_start,
        frame_samples,
        load_replay,
        render_video,
        video_paths,
    )

    rep = load_replay(args.recording)
    render = rep.mission.render
    cameras = list(args.camera or [render.camera])
    width, height = args.width or render.width, args.height or render.height
    fps = args.fps or render.fps
    check_video_size(width, height)
    check_cameras(rep.model, cameras)
    check_start(rep, args.start)
    paths = video_paths(out, cameras)
    distinct([*paths], "--video")
    samples = frame_samples(rep.times, fps=fps, start=args.start, speed=args.speed)
    if args.max_frames:
        samples = samples[: args.max_frames]
    overlay = _overlay(rep, args)
    wall = time.perf_counter()
    quality = args.quality or render.quality
    frames = render_video(
        rep,
        paths,
        cameras,
        samples,
        width=width,
        height=height,
        fps=fps,
        overlay=overlay,
        quality=quality,
        inset=args.inset or render.inset,
    )
    wall = time.perf_counter() - wall
    if not args.quiet:
        rate = frames / wall if wall > 0 else float("inf")
        names = ", ".join(str(p) for p in paths)
        print(
            f"replayed {len(samples)} frames x {len(cameras)} camera(s) in {wall:.2f} s "
            f"({rate:.1f} frames/s, quality {quality}) -> {names}",
            file=sys.stderr,
        )
    return 0


def _run_viewer(args: argparse.Namespace) -> int:
    logs.route_mujoco_warnings()
    from mjswarm.viz.replay import check_cameras, check_start, load_replay, view, viewer_module

    rep = load_replay(args.recording)
    viewer = viewer_module()
    cameras = list(args.camera or [])
    check_cameras(rep.model, cameras)
    check_start(rep, args.start)
    shown = view(
        rep,
        viewer=viewer,
        overlay=_overlay(rep, args),
        camera=cameras[0] if cameras else None,
        start=args.start,
        speed=args.speed,
        loop=args.loop,
        max_frames=args.max_frames,
    )
    if not args.quiet:
        print(f"viewer showed {shown.frames} frames, up to t = {shown.t:.2f} s", file=sys.stderr)
    return 0


def _run_web(args: argparse.Namespace) -> int:
    if args.video:
        raise ConfigError("--web and --video are exclusive (a browser view or a video file)")
    if args.max_frames:
        raise ConfigError("--max-frames applies to the viewer and --video, not --web")
    cameras = list(args.camera or [])
    if len(cameras) > 1:
        raise ConfigError("--web starts on one --camera (the page switches between them)")
    logs.route_mujoco_warnings()
    from mjswarm.viz.replay import check_cameras, check_start, load_replay
    from mjswarm.viz.web import WebReplay

    rep = load_replay(args.recording)
    check_cameras(rep.model, cameras)
    check_start(rep, args.start)
    host = web_host(args, what="the replay")
    web = WebReplay(
        rep,
        host=host,
        port=args.port,
        camera=cameras[0] if cameras else None,
        overlay=_overlay(rep, args),
        start=args.start,
        speed=args.speed,
        loop=args.loop,
    )
    # Ctrl-C only asks the loop to stop, wherever it lands: a signal taken while the URL is
    # printed, or while the server shuts down, stops the replay as cleanly as one while it serves
    with GracefulStop() as stop, web:
        print(f"replay of {rep.mission.name} at {web.url} (Ctrl-C stops)", flush=True)
        web.serve(stop=stop)
    if not args.quiet:
        print(f"web replay stopped at sample {web.sample}", file=sys.stderr)
    return 0
