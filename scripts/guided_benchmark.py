"""Through clutter: the guided planner beside the paper's fields, over seeded world families.

The benchmark of :mod:`mjswarm.experiments.bench` (what ``mjswarm bench`` runs), on its
named families (``forest012``, ``wall15``, ``swarm49``...) and its default methods:
``paper`` with the classic and the improved field, ``guided`` (its safety filter on, as
by default) and ``none`` (no avoidance: the counterfactual that must collide). Every
method flies every family on its defaults: no family has planner settings of its own.
Rows go to ``OUT/rows.jsonl`` as each run ends (``--resume`` flies only the rest), the
per-family tables to ``OUT/report.md`` and stdout.

    python scripts/guided_benchmark.py --seeds 20 --workers 2 --out bench/
    python scripts/guided_benchmark.py --seeds 20 --out bench/ --resume   # after a stop
    python scripts/guided_benchmark.py --families forest012,wall15 --seeds 3 --out bench/
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> None:
    from mjswarm.experiments.bench import (
        BENCH_FAMILIES,
        DEFAULT_METHODS,
        bench,
        report_markdown,
        write_text,
    )

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds per family")
    parser.add_argument("--families", default=",".join(BENCH_FAMILIES))
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True, help="folder of rows.jsonl and report.md")
    parser.add_argument("--resume", action="store_true", help="fly only the runs not in OUT")
    args = parser.parse_args()
    out = Path(args.out)
    rows = bench(
        args.families.split(","),
        range(args.seeds),
        args.methods.split(","),
        rows_path=out / "rows.jsonl",
        resume=args.resume,
        workers=args.workers,
    )
    text = report_markdown(rows, title="Through clutter")
    write_text(text, out / "report.md")
    print(text)


if __name__ == "__main__":
    main()
