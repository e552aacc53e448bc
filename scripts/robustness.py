"""Robustness of the paper's four missions to perturbed starts.

Each mission is flown for 20 seeds with drone and obstacle starts moved by up to 1 m
(``mjswarm sim --perturb 1 --seed K``); prints successes per mission and the worst
clearance, final errors and failure reasons.

    python scripts/robustness.py [--seeds 20] [--perturb 1.0] [--workers 2]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ("square_static", "square_dynamic", "hexagon_static", "hexagon_dynamic")


def fly(job: tuple[str, int, float]) -> dict[str, Any]:
    """One perturbed run; an error is a row too."""
    from mjswarm.errors import MjswarmError
    from mjswarm.experiments.runs import run_metrics

    name, seed, perturb = job
    try:
        m = run_metrics(ROOT / "scenes" / f"{name}.xml", seed=seed, perturb=perturb)
    except MjswarmError as exc:
        return {"mission": name, "seed": seed, "success": False, "error": str(exc)}
    return {
        "mission": name,
        "seed": seed,
        "success": m["success"],
        "reasons": m["failure_reasons"],
        "clearance": m["min_clearance"],
        "leader": m["leader_to_target_final"],
        "followers": m["final_position_error_max"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--perturb", type=float, default=1.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    jobs = [(m, s, args.perturb) for m in MISSIONS for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(fly, jobs))
    print(f"{'mission':<16} {'success':>9} {'min clearance':>14} {'leader':>8} {'followers':>10}")
    for name in MISSIONS:
        sel = [r for r in rows if r["mission"] == name]
        ok = [r for r in sel if "error" not in r]
        wins = sum(r["success"] for r in sel)
        clear = min((r["clearance"] for r in ok), default=float("nan"))
        lead = max((r["leader"] for r in ok), default=float("nan"))
        fol = max((r["followers"] for r in ok), default=float("nan"))
        print(f"{name:<16} {wins:>4}/{len(sel):<4} {clear:>14.2f} {lead:>8.3f} {fol:>10.3f}")
        for r in sel:
            if not r["success"]:
                print(f"    seed {r['seed']}: {r.get('error') or ', '.join(r['reasons'])}")


if __name__ == "__main__":
    main()
