"""Fly registered planners and controllers over named world families and seeds; rows and a report.

Every ``(family, seed, method)`` is one run (:mod:`mjswarm.experiments.bench`), in this process
(``--workers 1``), in worker processes or, with ``--ray``, as Ray tasks. Each run's row is
appended to ``OUT/rows.jsonl`` as it ends; ``--resume`` keeps those rows and flies only the
missing runs. At the end ``OUT/rows.csv``, ``OUT/report.md`` and ``OUT/report.html`` (with
plots of the success rate and clearance per family and method) are written, and the
Markdown report goes to stdout. A planner or controller of one's own is registered by a
module imported with ``--plugin``.

Exit codes: 0 every run has a row (some may have failed); 1 every run failed; 2 bad input
before anything runs (an unknown family, method or plug-in, a row file without
``--resume``); 130 on Ctrl-C (the rows finished are kept, the report is written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjswarm.cli import logs
from mjswarm.cli.argtypes import positive_float, positive_int
from mjswarm.cli.options import (
    add_override_options,
    add_ray_option,
    overrides_from_args,
    ray_address,
)
from mjswarm.cli.signals import EXIT_SIGINT

HELP = "fly planners over world families and seeds; rows and a report beside the baselines"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``bench`` subcommand's options."""
    from mjswarm.experiments.bench import DEFAULT_METHODS, family_names

    parser.add_argument(
        "--families",
        default="spheres20,moving20,city,wall15,forest012",
        metavar="F,F,...",
        help=f"benchmark families: {', '.join(family_names())} (default %(default)s)",
    )
    parser.add_argument(
        "--methods",
        default=",".join(DEFAULT_METHODS),
        metavar="M,M,...",
        help="methods, each PLANNER[:FIELD][@CONTROLLER] of the registered names, a "
        "--plugin's included (default %(default)s)",
    )
    parser.add_argument(
        "--seeds",
        default="0:20",
        metavar="A:B|S,S,...",
        help="the worlds' seeds: a half-open range A:B or a comma list (default %(default)s)",
    )
    parser.add_argument(
        "-o", "--out", required=True, metavar="DIR", help="folder of the rows and the report"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the rows of DIR/rows.jsonl and fly only the runs it lacks",
    )
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import this module (a name or a .py file) first, here and in every worker: "
        "what it registers is a method like the built-in ones (repeatable)",
    )
    parser.add_argument("--duration", type=positive_float, metavar="S", help="seconds per run")
    parser.add_argument(
        "--workers", type=positive_int, default=1, metavar="K", help="parallel runs (default 1)"
    )
    add_ray_option(parser)
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="one line on stderr per finished run"
    )
    add_override_options(parser)
    parser.epilog = (
        "example: mjswarm bench --families wall15,forest012 --seeds 0:20 "
        "--methods paper:improved,guided --workers 2 -o bench/"
    )


def run(args: argparse.Namespace) -> int:
    """``mjswarm bench``: 0 when every run has a row, 1 when every run failed, 130 on Ctrl-C."""
    from mjswarm.errors import ConfigError
    from mjswarm.experiments.bench import (
        bench,
        read_rows,
        report_html,
        report_markdown,
        write_csv,
        write_text,
    )
    from mjswarm.experiments.sweep import SweepInterrupted, parse_seeds, require_ray

    seeds = parse_seeds(args.seeds)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: not a folder")
    if args.ray is not None:
        require_ray()
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not families or not methods:
        raise ConfigError("bench: --families and --methods name at least one each")
    logs.route_mujoco_warnings()
    rows_path = out / "rows.jsonl"

    def progress(row: dict[str, object]) -> None:
        if args.verbose:
            verdict = "success" if row["success"] else "failure"
            if not row["ok"]:
                verdict = f"FAILED: {row['error']}"
            print(f"bench: {row['family']} seed {row['seed']} {row['method']}: {verdict}",
                  file=sys.stderr, flush=True)  # fmt: skip

    code = 0
    try:
        rows = bench(
            families,
            seeds,
            methods,
            rows_path=rows_path,
            resume=args.resume,
            overrides=overrides_from_args(args),
            duration=args.duration,
            workers=args.workers,
            use_ray=args.ray is not None,
            ray_address=ray_address(args),
            plugins=args.plugin,
            on_row=progress,
            worker_setup=logs.worker_setup,
        )
    except SweepInterrupted:
        rows = read_rows(rows_path)
        print(f"mjswarm: interrupted: {len(rows)} rows kept in {rows_path}", file=sys.stderr)
        code = EXIT_SIGINT
    wanted = {(f, s, m) for f in families for s in seeds for m in methods}
    rows = [r for r in rows if (r["family"], r["seed"], r["method"]) in wanted]
    write_csv(rows, out / "rows.csv")
    write_text(report_markdown(rows), out / "report.md")
    write_text(report_html(rows), out / "report.html")
    if code:
        return code
    print(report_markdown(rows))
    if rows and not any(r["ok"] for r in rows):
        first = rows[0]
        print(f"mjswarm: error: every run failed; {first['family']} seed {first['seed']} "
              f"{first['method']}: {first['error']}", file=sys.stderr)  # fmt: skip
        return 1
    return 0
