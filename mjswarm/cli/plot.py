"""Plot a recorded run to PNG files: paths, attitude, slot errors, clearances and rotor speeds.

Writes ``top_view.png``, ``paths_3d.png``, ``position.png``, ``attitude.png``,
``slot_error.png``, ``clearance.png``, ``inter_agent.png`` and ``rotor_speed.png`` (those that
apply) into the output folder, and prints their paths, one a line (see :mod:`mjswarm.viz.plot`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mjswarm.cli.argtypes import dpi, figure_size
from mjswarm.cli.outputs import output_folder

HELP = "plot a recording's paths, errors and clearances to PNG files"

DEFAULT_SIZE = (1200, 800)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm plot``."""
    parser.add_argument("recording", help="a run recorded with mjswarm sim --out (.npz)")
    parser.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        help="folder for the PNG files (created if missing; default: RECORDING's name + '_plots')",
    )
    parser.add_argument(
        "--dpi", type=dpi, default=100, metavar="N", help="dots per inch (default 100)"
    )
    parser.add_argument(
        "--size",
        type=figure_size,
        default=DEFAULT_SIZE,
        metavar="WxH",
        help="figure size in pixels (default 1200x800)",
    )
    parser.epilog = "example: mjswarm plot run.npz -o figs/ --size 1600x900"


def default_folder(recording: str | Path) -> Path:
    """``run.npz`` -> ``run_plots`` beside it."""
    p = Path(recording)
    return p.with_name(f"{p.stem}_plots")


def run(args: argparse.Namespace) -> int:
    """``mjswarm plot``: write the figures and print their paths; 0 on success."""
    from mjswarm.viz.plot import plot_recording

    out = output_folder(args.output, "-o") if args.output else default_folder(args.recording)
    for path in plot_recording(args.recording, out, size=args.size, dpi=args.dpi):
        print(path)
    return 0
