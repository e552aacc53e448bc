"""Options shared by several subcommands, each defined once.

:func:`add_video_options` (``sim`` and ``replay``) and :func:`add_override_options` (``sim``
and ``sweep``). The choices of ``--controller``, ``--planner`` and ``--apf`` are the names in
the library's registries (:data:`mjswarm.control.CONTROLLERS`,
:data:`mjswarm.planning.PLANNERS`, :data:`mjswarm.planning.apf.FIELDS`) when the parser is
built, so a registered plug-in is a valid choice and an unknown name is argparse's one-line
``invalid choice`` (exit code 2).
"""

from __future__ import annotations

import argparse

from mjswarm.cli.argtypes import nonnegative_float, positive_float, positive_int, probability


def _names(names: tuple[str, ...]) -> str:
    return ", ".join(names)


def add_video_options(parser: argparse.ArgumentParser, *, video_help: str, fps_help: str) -> None:
    """``--video``, ``--camera``, ``--fps``, ``--width``, ``--height`` and the decorations.

    Args:
        parser: the subcommand's parser.
        video_help: what ``--video F`` does in this subcommand.
        fps_help: what ``--fps N`` means in this subcommand.
    """
    parser.add_argument("--video", metavar="F", help=video_help)
    parser.add_argument(
        "--camera",
        action="append",
        metavar="NAME",
        help="video camera: chase, top, overview, follow (close, behind the leader); repeat "
        "for one video per camera, F_CAMERA.mp4 each (default: the mission's)",
    )
    parser.add_argument("--fps", type=positive_int, metavar="N", help=fps_help)
    parser.add_argument(
        "--quality",
        choices=("draft", "normal", "high"),
        help="render preset: draft (fastest), normal (default), high; see docs/performance.md "
        "(default: the mission's render.quality)",
    )
    parser.add_argument("--width", type=positive_int, metavar="W", help="video width [px]")
    parser.add_argument("--height", type=positive_int, metavar="H", help="video height [px]")
    parser.add_argument(
        "--trails",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="a fading trail of each drone's last 15 s (default on)",
    )
    parser.add_argument(
        "--markers",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="a marker on each drone, sized to stay visible from afar, and the target ring "
        "(default on)",
    )
    parser.add_argument(
        "--overlay",
        action="store_true",
        help="a caption with time, slot error and clearance (a video: top left; the viewer: "
        "bottom left)",
    )
    parser.add_argument(
        "--ellipsoids", action="store_true", help="draw each drone's APF repulsion ellipsoid"
    )


def add_override_options(parser: argparse.ArgumentParser) -> None:
    """``--controller``, ``--planner``, ``--apf``, ``--delay``, ``--loss``, ``--comm-range``:
    override the mission's choices."""
    from mjswarm.control import CONTROLLERS
    from mjswarm.planning import PLANNERS
    from mjswarm.planning.apf import FIELDS

    controllers, planners = CONTROLLERS.names(), PLANNERS.names()
    parser.add_argument(
        "--controller",
        choices=controllers,
        metavar="NAME",
        help=f"override the mission's controller: {_names(controllers)} "
        "(those registered in mjswarm.control.CONTROLLERS)",
    )
    parser.add_argument(
        "--planner",
        choices=planners,
        metavar="NAME",
        help=f"override the mission's planner: {_names(planners)} "
        "(those registered in mjswarm.planning.PLANNERS; none: no avoidance at all)",
    )
    parser.add_argument(
        "--apf",
        choices=FIELDS,
        metavar="FIELD",
        help=f"override the potential field: {_names(FIELDS)}",
    )
    # the network (mission's network: section): mjswarm.network.settings.with_overrides
    parser.add_argument(
        "--delay",
        type=nonnegative_float,
        metavar="MS",
        help="every link's delay [ms], constant (over the mission's network)",
    )
    parser.add_argument(
        "--loss",
        type=probability,
        metavar="P",
        help="independent loss of each message, 0-1 (over the mission's network)",
    )
    parser.add_argument(
        "--comm-range",
        type=positive_float,
        metavar="M",
        help="radio range [m]: no message farther (over the mission's network)",
    )
