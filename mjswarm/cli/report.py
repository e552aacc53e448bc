"""Print a recorded run's metrics and verdict, as an aligned text table or as JSON.

The numbers are those of :func:`mjswarm.io.metrics.compute_metrics` on the recording alone
(see :mod:`mjswarm.io.report`). Distances in metres, times in seconds.
"""

from __future__ import annotations

import argparse
import sys

from mjswarm.cli.argtypes import nonnegative_float

HELP = "print a recording's metrics and verdict as a table or JSON"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm report``."""
    parser.add_argument("recording", help="a run recorded with mjswarm sim --out (.npz)")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    parser.add_argument(
        "--settle-time",
        type=nonnegative_float,
        metavar="S",
        help="slot-error statistics start S seconds into the run (default: metrics' default)",
    )


def run(args: argparse.Namespace) -> int:
    """``mjswarm report``: print the metrics; 0 on success."""
    from mjswarm.io.report import format_json, format_table, recording_metrics

    metrics, meta = recording_metrics(args.recording, settle_time=args.settle_time)
    if args.json:
        sys.stdout.write(format_json(metrics))
    else:
        sys.stdout.write(format_table(metrics, meta, source=str(args.recording)))
    return 0
