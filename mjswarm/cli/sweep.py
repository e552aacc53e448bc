"""Fly one scene over many seeds in parallel and tabulate each run's metrics.

Every seed is one run (with ``--perturb M`` the seed moves drone and obstacle starts by up to M
metres), in worker processes (``--workers K``; 1 runs them in this process) or, with ``--ray``,
as Ray tasks (see :mod:`mjswarm.experiments.sweep`). A run that fails is a row with ``ok=False``,
never a dead sweep. ``-o`` writes one CSV row per run, ``--summary`` the aggregate as JSON; the
summary table goes to stdout. Ctrl-C stops the sweep: the rows that finished are written and
the exit code is 130.

Exit codes: 0 every run has a row (some may have failed: ``failed`` in the summary); 1 every
run failed (the rows and summary are still written; one line names the first error); 2 bad
input, found before anything runs: the scene, the options, or a run too long to record in
memory (the check each run would fail).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any

from mjswarm.cli import logs
from mjswarm.cli.argtypes import positive_float, positive_int
from mjswarm.cli.options import (
    add_override_options,
    add_ray_option,
    overrides_from_args,
    ray_address,
)
from mjswarm.cli.outputs import CSV_SUFFIXES, JSON_SUFFIXES, distinct, output_file
from mjswarm.cli.signals import EXIT_SIGINT

HELP = "fly a scene over many seeds in parallel, one metrics row each"


def cpu_count() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``sweep`` subcommand's options."""
    parser.add_argument(
        "scene",
        help="scene .xml (from mjswarm build), mission .yaml or a shipped name (mjswarm scenes)",
    )
    parser.add_argument(
        "--seeds",
        required=True,
        metavar="A:B|S,S,...",
        help="seeds: a half-open range A:B (0:100 is 0..99) or a comma list (1,5,9)",
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="K",
        help=f"parallel runs (default: the usable cores, here {cpu_count()}); "
        "1 runs them in this process",
    )
    parser.add_argument(
        "--batch",
        type=positive_int,
        default=1,
        metavar="K",
        help="fly K seeds at a time in this process as one batch of worlds, their "
        "controllers and mixers in one call (needs --workers 1, the default with --batch; "
        "rows as the single runs', but wall_time)",
    )
    parser.add_argument("--duration", type=positive_float, metavar="S", help="seconds per run")
    add_override_options(parser)
    parser.add_argument("-o", "--output", metavar="CSV", help="write one row per run to CSV")
    parser.add_argument("--summary", metavar="JSON", help="write the aggregate to JSON")
    add_ray_option(parser)
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="one line on stderr per finished run"
    )
    parser.epilog = (
        "example: mjswarm sweep scenes/hexagon_dynamic.xml --seeds 0:100 --perturb 0.5 "
        "--workers 2 -o rows.csv --summary summary.json"
    )


def run(args: argparse.Namespace) -> int:
    """``mjswarm sweep``: 0 when every planned run has a row, 1 when every run failed, 130 on
    Ctrl-C; 2 (before anything runs) for a bad scene or a run too long to record."""
    from mjswarm.experiments.sweep import (
        SweepInterrupted,
        parse_seeds,
        require_ray,
        summary_table,
        sweep,
    )

    seeds = parse_seeds(args.seeds)
    outputs = []
    if args.output:
        outputs.append(output_file(args.output, "-o", "the rows", CSV_SUFFIXES))
    if args.summary:
        outputs.append(output_file(args.summary, "--summary", "the summary", JSON_SUFFIXES))
    distinct(outputs, "-o and --summary")
    if args.ray is not None:
        require_ray()  # a missing Ray is a one-line error before anything runs
    workers = args.workers or (1 if args.batch > 1 else cpu_count())

    overrides = overrides_from_args(args)
    logs.route_mujoco_warnings()
    logs.tell_compiling()  # where this process flies the runs (one worker, or batched)
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.record import Recorder

    # fail fast, once: a bad scene or override, or a run too long to record, is one error,
    # not a row each (the perturbation is drawn per seed: a seed that cannot be perturbed
    # is that seed's row)
    scene = prepare(args.scene, overrides=dataclasses.replace(overrides, perturb=0.0))
    Recorder.for_scene(scene, duration=args.duration)
    world = scene.mission.source.get("world")
    follows = isinstance(world, dict) and "seed" not in world  # a world drawn from each seed
    if not overrides.perturb and not follows and len(seeds) > 1:
        print("mjswarm: warning: without --perturb every seed flies the same run", file=sys.stderr)
    address = ray_address(args)
    progress = _Progress(len(seeds), bar=sys.stderr.isatty(), verbose=args.verbose)
    label = f"{scene.mission.name} (seeds {args.seeds.strip()})"
    try:
        result = sweep(
            args.scene,
            seeds,
            workers=workers,
            duration=args.duration,
            overrides=overrides,
            use_ray=args.ray is not None,
            ray_address=address,
            on_row=progress.update,
            worker_setup=logs.worker_setup,
            batch=args.batch,
        )
    except SweepInterrupted as stop:
        progress.close()
        _write_outputs(args, overrides, stop.result, interrupted=True)
        where = f"; rows written to {args.output}" if args.output else ""
        print(
            f"mjswarm: interrupted: {len(stop.result.rows)} of {len(seeds)} runs finished{where}",
            file=sys.stderr,
        )
        return EXIT_SIGINT
    finally:
        progress.close()
    summary = _write_outputs(args, overrides, result, interrupted=False)
    failed = summary["failed"]
    if result.rows and failed == len(result.rows):
        first = result.rows[0]
        where = f"; rows written to {args.output}" if args.output else ""
        print(
            f"mjswarm: error: every run failed ({_plural(failed, 'run')}{where}); "
            f"seed {first.seed}: {first.error}",
            file=sys.stderr,
        )
        return 1
    print(summary_table(summary))
    rate = summary["success_rate"]
    print(
        f"swept {label}: {len(result.rows)} runs in {result.wall_time:.1f} s "
        f"({result.backend}, {_plural(result.workers, 'worker')}), {failed} failed"
        + ("" if rate is None else f", success {100 * rate:.0f} %"),
        file=sys.stderr,
    )
    return 0


def _write_outputs(
    args: argparse.Namespace, overrides: Any, result: Any, *, interrupted: bool
) -> Any:
    from mjswarm.experiments.sweep import summarize, write_rows, write_summary

    summary = {
        "scene": str(args.scene),
        "seeds": args.seeds.strip(),
        "perturb": overrides.perturb,
        "duration": args.duration,
        "controller": overrides.controller,
        "planner": overrides.planner,
        "apf": overrides.apf,
        "overrides": overrides.given(),
        "interrupted": interrupted,
        **summarize(result),
    }
    if args.output:
        write_rows(result.rows, Path(args.output))
    if args.summary:
        write_summary(summary, Path(args.summary))
    return summary


class _Progress:
    """Progress on stderr: a bar when it is a terminal, and/or a line per run (``-v``)."""

    def __init__(self, total: int, *, bar: bool, verbose: bool) -> None:
        self.total = total
        self.bar = bar
        self.verbose = verbose
        self.done = 0
        self.failed = 0
        self._t0 = time.perf_counter()
        self._drawn = False
        if bar:
            self._draw()

    def update(self, row: Any) -> None:
        self.done += 1
        self.failed += not row.ok
        if self.verbose:
            if row.ok:
                verdict = "success" if row.success else f"failure ({row.failure_reasons})"
                text = f"seed {row.seed}: {verdict}, {row.wall_time:.2f} s"
            else:
                text = f"seed {row.seed}: FAILED: {row.error}"
            self._clear()
            print(f"sweep: {text}", file=sys.stderr, flush=True)
        if self.bar:
            self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self._t0
        frac = self.done / self.total if self.total else 1.0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        bar = "#" * int(frac * 30)
        sys.stderr.write(
            f"\r[{bar:<30}] {self.done}/{self.total} runs  {self.failed} failed  "
            f"{rate:5.2f} runs/s  eta {eta:5.0f} s "
        )
        sys.stderr.flush()
        self._drawn = True

    def _clear(self) -> None:
        if self._drawn:
            sys.stderr.write("\r" + " " * 79 + "\r")
            sys.stderr.flush()
            self._drawn = False

    def close(self) -> None:
        self._clear()
