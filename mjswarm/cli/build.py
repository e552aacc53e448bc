"""Turn a mission file into a self-contained MJCF scene.

The scene carries its mission (so ``mjswarm sim SCENE`` needs nothing else) and loads in stock
MuJoCo. The mission is checked in full first: an unknown or wrong key is an error naming the
file, the section and the key, and no scene is written.
"""

from __future__ import annotations

import argparse

from mjswarm.cli import logs
from mjswarm.cli.outputs import SCENE_SUFFIXES, output_file
from mjswarm.errors import ConfigError

HELP = "build a scene .xml from a mission .yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm build``."""
    parser.add_argument("mission", help="mission .yaml or a shipped name (mjswarm scenes)")
    parser.add_argument(
        "-o", "--output", required=True, metavar="SCENE", help="scene .xml to write"
    )
    parser.epilog = "example: mjswarm build scenes/hexagon_dynamic.yaml -o hexagon.xml"


def run(args: argparse.Namespace) -> int:
    """``mjswarm build``: 0 when the scene is written."""
    from mjswarm.io.atomic import atomic_path
    from mjswarm.scene.builder import build_xml
    from mjswarm.scene.mission import load_mission

    out = output_file(args.output, "-o", "a scene file", SCENE_SUFFIXES)
    logs.route_mujoco_warnings()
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
