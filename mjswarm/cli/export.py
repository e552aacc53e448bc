"""Write a recording as MCAP, for Foxglove and other MCAP tools.

Drone poses and frames, references, rotor speeds, contacts, the obstacles' exact shapes and
the target, timed by the recording's own clock; topics and schemas in
:mod:`mjswarm.io.mcap_export` and ``docs/export.md``. The file is written whole or not at all.
"""

from __future__ import annotations

import argparse
import sys

HELP = "write a recording (.npz) as MCAP (.mcap) for Foxglove and other MCAP tools"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm export``."""
    parser.add_argument("recording", help="a run recorded with mjswarm sim --out (.npz)")
    parser.add_argument("output", help="the MCAP file to write (.mcap)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    parser.epilog = "example: mjswarm export run.npz run.mcap (open it in Foxglove)"


def run(args: argparse.Namespace) -> int:
    """``mjswarm export``: 0 when the MCAP file is written."""
    from mjswarm.cli.outputs import output_file
    from mjswarm.io.mcap_export import MCAP_SUFFIX, export_mcap

    out = output_file(args.output, "output", "an MCAP file", (MCAP_SUFFIX,))
    counts = export_mcap(args.recording, out)
    if not args.quiet:
        total = sum(counts.values())
        print(f"wrote {out}: {total} messages on {len(counts)} topics", file=sys.stderr)
    return 0
