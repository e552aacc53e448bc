"""List the shipped missions: each name and the mission's own description.

A name stands for its file wherever a scene or mission is taken, from any folder
(``mjswarm sim hexagon_dynamic``); a path to an existing file always wins.
"""

from __future__ import annotations

import argparse

HELP = "list the shipped scenes, one line each"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``mjswarm scenes`` takes no options."""
    parser.epilog = "example: mjswarm scenes; mjswarm sim hexagon_dynamic --video out.mp4"


def run(args: argparse.Namespace) -> int:
    """``mjswarm scenes``: 0 after printing ``NAME  DESCRIPTION`` for every shipped mission."""
    from mjswarm.scene.catalog import shipped_scenes

    scenes = shipped_scenes()
    width = max((len(s.name) for s in scenes), default=0)
    for s in scenes:
        print(f"{s.name:<{width}}  {s.description}".rstrip())
    return 0
