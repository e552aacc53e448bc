"""Options shared by several subcommands, each defined once.

:func:`add_video_options` and :func:`add_web_options` (``sim`` and ``replay``) and
:func:`add_override_options` (``sim`` and ``sweep``). The overrides are generated from the fields of
:class:`mjswarm.experiments.overrides.Overrides`, so every subcommand that flies takes the
same ones, and :func:`overrides_from_args` reads them back. The choices of
``--controller``, ``--planner``, ``--apf`` and ``--physics`` are the names in the library's
registries (:data:`mjswarm.control.CONTROLLERS`, :data:`mjswarm.planning.PLANNERS`,
:data:`mjswarm.planning.apf.FIELDS`) when the parser is built, so a registered plug-in is a
valid choice and an unknown name is argparse's one-line ``invalid choice`` (exit code 2).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import TYPE_CHECKING, Any

from mjswarm.cli.argtypes import (
    nonnegative_float,
    port,
    positive_float,
    positive_int,
    probability,
    seed,
)

if TYPE_CHECKING:
    from mjswarm.experiments.overrides import Option, Overrides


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


def add_web_options(parser: argparse.ArgumentParser, *, web_help: str) -> None:
    """``--web``, ``--host`` and ``--port``: the page of :mod:`mjswarm.viz.web`.

    Args:
        parser: the subcommand's parser.
        web_help: what ``--web`` does in this subcommand.
    """
    parser.add_argument("--web", action="store_true", help=web_help)
    parser.add_argument(
        "--host",
        default=None,
        metavar="ADDR",
        help="--web: listen on ADDR (default 127.0.0.1, this machine only; the page has no "
        "authentication, another address shows it to anyone who reaches it)",
    )
    parser.add_argument(
        "--port",
        type=port,
        default=None,
        metavar="N",
        help="--web: listen on port N (default: the first free of 8080-8099; 0: any free)",
    )


def web_host(args: argparse.Namespace, *, what: str) -> str:
    """The address ``--web`` listens on; another than this machine's is warned of on stderr.

    Args:
        args: the parsed options (``--host``).
        what: what the page shows, for the warning ("the replay", "the run").

    Raises:
        ConfigError: ``--host`` does not resolve.
    """
    from mjswarm.viz.web import DEFAULT_HOST, is_loopback

    host = str(args.host or DEFAULT_HOST)
    if not is_loopback(host):
        print(
            f"mjswarm: warning: --host {host}: the page has no authentication; anyone who "
            f"reaches this address and port can watch {what}",
            file=sys.stderr,
            flush=True,
        )
    return host


#: how each :attr:`Option.kind <mjswarm.experiments.overrides.Option.kind>` reads its text
_KINDS: dict[str, dict[str, Any]] = {
    "name": {},
    "text": {},
    "number>=0": {"type": nonnegative_float},
    "number>0": {"type": positive_float},
    "probability": {"type": probability},
    "seed": {"type": seed},
    "on/off": {"choices": ("on", "off")},
}


#: ``--ray`` given alone: a local Ray
LOCAL_RAY = "local"


def add_ray_option(parser: argparse.ArgumentParser) -> None:
    """``--ray [ADDRESS]`` (``sweep`` and ``bench``): the runs as Ray tasks."""
    parser.add_argument(
        "--ray",
        nargs="?",
        const=LOCAL_RAY,
        default=None,
        metavar="ADDRESS",
        help="run on Ray: alone, a local Ray with K CPUs; with ADDRESS (e.g. auto or "
        "ray://host:10001), that cluster. Needs pip install 'mjswarm[ray]'",
    )


def ray_address(args: argparse.Namespace) -> str | None:
    """The cluster ``--ray`` names (None: none, or a local Ray)."""
    return None if args.ray in (None, LOCAL_RAY) else str(args.ray)


def override_fields() -> list[tuple[str, Option]]:
    """The overrides every flying subcommand takes: ``(field name, its Option)``."""
    from mjswarm.experiments.overrides import Overrides

    out = []
    for f in dataclasses.fields(Overrides):
        opt = f.metadata["option"]
        if opt.cli:
            out.append((f.name, opt))
    return out


def add_override_options(parser: argparse.ArgumentParser) -> None:
    """One option per field of :class:`~mjswarm.experiments.overrides.Overrides` (``--controller``,
    ``--planner``, ``--apf``, ``--physics``, ``--turbulence``, ``--safety``, ``--airframe``,
    ``--world``, ``--perturb``): each overrides the mission's choice."""
    for name, opt in override_fields():
        names = opt.choices() if opt.choices is not None else ()
        kwargs: dict[str, Any] = dict(_KINDS[opt.kind])
        if opt.kind == "name":
            kwargs["choices"] = names
        parser.add_argument(
            "--" + name.replace("_", "-"),
            metavar=opt.metavar,
            help=opt.help.format(choices=_names(names)),
            **kwargs,
        )


def overrides_from_args(args: argparse.Namespace) -> Overrides:
    """The :class:`~mjswarm.experiments.overrides.Overrides` of parsed options (``--seed``
    too, where the subcommand has it).

    Raises:
        ConfigError: a ``--world`` that is not ``FAMILY:KEY=VALUE,...``.
    """
    from mjswarm.experiments.overrides import Overrides

    values: dict[str, Any] = {}
    for name, opt in override_fields():
        value = getattr(args, name, None)
        if value is None:
            continue
        values[name] = value == "on" if opt.kind == "on/off" else value
    if getattr(args, "seed", None) is not None:
        values["seed"] = args.seed
    return Overrides(**values)
