"""The formation over a real network: the paper's four missions and the guided forest under
link delay and message loss, 20 seeds per cell.

Every run is ``mjswarm sim MISSION --delay D --loss L --perturb P --seed S``: a constant
delay of D ms on every link, each message lost independently with probability L, the drone
and obstacle starts moved by up to P metres (drawn from the seed, so that each seed is
another world and the ideal network's cell has seeds of its own). The rows go to
``OUT/rows.jsonl`` as they finish; a second call flies only the runs it lacks. The Markdown
tables (one per mission, one row per cell) go to stdout or ``--markdown FILE``.

    python scripts/network_table.py --out runs/network [--workers 2] [--markdown table.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ("forest_guided", "square_static", "square_dynamic", "hexagon_static", "hexagon_dynamic")
DELAYS_MS = (0, 25, 50, 100, 200, 300)
LOSSES = (0.0, 0.1, 0.3)
SEEDS = 20
PERTURB = 0.1  # [m]
GUIDED_BAR = (100, 0.1)  # [ms], [1]: the guided planner flies without contact up to here

Job = tuple[str, int, float, int]  # mission, delay [ms], loss, seed


def fly(job: Job) -> dict[str, Any]:
    """One run of a cell: its sweep row, with the cell's coordinates."""
    from mjswarm.experiments.overrides import Overrides
    from mjswarm.experiments.sweep import RunSpec, run_one

    mission, delay, loss, seed = job
    spec = RunSpec(
        scene=str(ROOT / "scenes" / f"{mission}.yaml"),
        overrides=Overrides(delay=float(delay), loss=float(loss), perturb=PERTURB),
    )
    row = dataclasses.asdict(run_one(spec, seed))
    return {"mission": mission, "delay_ms": delay, "loss": loss, **row}


def _key(row: dict[str, Any]) -> Job:
    return (row["mission"], int(row["delay_ms"]), float(row["loss"]), int(row["seed"]))


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows flown so far (none without the file; a torn last line, from a stop, is
    dropped)."""
    from mjswarm.experiments.bench import read_rows as read_jsonl

    return read_jsonl(path, keys=("mission", "delay_ms", "loss", "seed")) if path.exists() else []


def _init() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def run(jobs: list[Job], out: Path, workers: int) -> list[dict[str, Any]]:
    """Fly the jobs that ``out/rows.jsonl`` lacks, appending each row as it finishes."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "rows.jsonl"
    rows = read_rows(path)
    done = {_key(r) for r in rows}
    todo = [j for j in jobs if j not in done]
    print(
        f"{len(jobs) - len(todo)} of {len(jobs)} runs on record, {len(todo)} to fly",
        file=sys.stderr,
    )
    if todo:
        with (
            open(path, "a", encoding="utf-8") as fh,
            ProcessPoolExecutor(workers, initializer=_init) as pool,
        ):
            futures = [pool.submit(fly, j) for j in todo]
            for k, fut in enumerate(as_completed(futures), 1):
                row = fut.result()
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                rows.append(row)
                print(
                    f"[{k}/{len(todo)}] {row['mission']} {row['delay_ms']} ms {row['loss']:.0%} "
                    f"seed {row['seed']}: {'ok' if row['success'] else 'FAIL'} "
                    f"({row['wall_time']:.1f} s)",
                    file=sys.stderr,
                )
    wanted = set(jobs)
    return [r for r in rows if _key(r) in wanted]


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _num(value: float | None, fmt: str = ".2f") -> str:
    return "-" if value is None else format(value, fmt)


def _mm(value: float | None) -> str:
    """A length [m] in millimetres, three significant figures."""
    return "-" if value is None else f"{value * 1000:.3g}"


def _ratio(value: float | None, ideal: float | None) -> str:
    return "-" if value is None or not ideal else f"{value / ideal:.2f}"


def cell_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """A cell's numbers from its runs' rows."""
    flown = [r for r in rows if r["ok"]]
    reform = [r["time_to_reform"] for r in flown if r["time_to_reform"] is not None]
    reasons: Counter[str] = Counter()
    for r in rows:
        for reason in (r["failure_reasons"] or "").split(";") if r["ok"] else ["error"]:
            if reason:
                reasons[reason] += 1
    return {
        "runs": len(rows),
        "success": sum(bool(r["success"]) for r in flown),
        "contact_runs": sum((r["collisions"] or 0) > 0 for r in flown),
        "contacts": sum(r["collisions"] or 0 for r in flown),
        "slot_rms": _median(
            [r["slot_error_rms"] for r in flown if r["slot_error_rms"] is not None]
        ),
        "slot_end": _median(
            [r["slot_error_end"] for r in flown if r["slot_error_end"] is not None]
        ),
        "reform": _median(reform),
        "reformed": len(reform),
        "reasons": reasons,
    }


def markdown(
    rows: list[dict[str, Any]],
    missions: list[str],
    delays: list[int],
    losses: list[float],
    seeds: int = SEEDS,
) -> str:
    """One table per mission: a row per cell, the ideal network's first; a cell with fewer
    than ``seeds`` runs on record says so instead of its numbers."""
    out: list[str] = []
    for mission in missions:
        mine = [r for r in rows if r["mission"] == mission]
        ideal = cell_summary([r for r in mine if r["delay_ms"] == 0 and r["loss"] == 0.0])
        out += [
            f"**{mission}**",
            "",
            "| delay | loss | success | runs with contact (contacts) | slot error in flight "
            "[m] (x ideal) | slot error at the end [mm] (x ideal) | time to re-form [s] "
            "(runs re-formed) | failures |",
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for delay in delays:
            for loss in losses:
                c = cell_summary([r for r in mine if r["delay_ms"] == delay and r["loss"] == loss])
                head = f"| {delay} ms | {loss:.0%} |"
                if c["runs"] < seeds:
                    out.append(f"{head} {c['runs']} of {seeds} runs flown so far | | | | | |")
                    continue
                reasons = ", ".join(f"{k} {v}" for k, v in c["reasons"].most_common())
                out.append(
                    f"{head} {c['success']}/{c['runs']} | {c['contact_runs']} ({c['contacts']}) | "
                    f"{_num(c['slot_rms'])} ({_ratio(c['slot_rms'], ideal['slot_rms'])}) | "
                    f"{_mm(c['slot_end'])} ({_ratio(c['slot_end'], ideal['slot_end'])}) | "
                    f"{_num(c['reform'], '.1f')} ({c['reformed']}) | {reasons or '-'} |"
                )
        out.append("")
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of rows.jsonl")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=SEEDS)
    parser.add_argument("--missions", default=",".join(MISSIONS))
    parser.add_argument("--delays", default=",".join(map(str, DELAYS_MS)), help="ms")
    parser.add_argument("--losses", default=",".join(map(str, LOSSES)))
    parser.add_argument("--markdown", type=Path, help="write the tables here (default stdout)")
    parser.add_argument(
        "--tables-only", action="store_true", help="fly nothing: tabulate the rows on record"
    )
    args = parser.parse_args()
    missions = args.missions.split(",")
    delays = [int(x) for x in args.delays.split(",")]
    losses = [float(x) for x in args.losses.split(",")]
    jobs = [
        (m, d, p, s) for m in missions for d in delays for p in losses for s in range(args.seeds)
    ]
    if args.tables_only:
        wanted = set(jobs)
        rows = [r for r in read_rows(args.out / "rows.jsonl") if _key(r) in wanted]
    else:
        rows = run(jobs, args.out, args.workers)
    text = markdown(rows, missions, delays, losses, args.seeds)
    if args.markdown is None:
        print(text)
    else:
        args.markdown.write_text(text + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
