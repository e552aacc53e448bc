"""Replay a recorded run from its .npz alone: in MuJoCo's interactive viewer, or as a video.

The model is rebuilt from the recording's scene; no controller or planner code runs and no
physics step is taken (:mod:`mjswarm.viz.replay`). Without ``--video`` the interactive viewer
opens (it needs a display). With ``--video F`` (``.mp4``, ``.mkv`` or ``.mov``) the run is
re-rendered headless; one ``--camera`` writes ``F`` itself, several write ``F_CAMERA.mp4`` each.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from mjswarm.cli import logs
from mjswarm.cli.argtypes import nonnegative_float, positive_float, positive_int
from mjswarm.cli.options import add_video_options
from mjswarm.cli.outputs import VIDEO_SUFFIXES, distinct, output_file

HELP = "replay a recording in the viewer, or re-render it to video"

KEYS_HELP = """\
keys in the viewer:
  space         play / pause
  right, left   one recorded sample forward / back (when paused)
  up, down      play faster / slower (x2, /2)
  home          back to the start
  L             toggle looping
  , .           scrub 5 s back / forward

examples:
  mjswarm replay run.npz --speed 2 --loop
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
    parser.add_argument("--loop", action="store_true", help="viewer: start over at the end")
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
