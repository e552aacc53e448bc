"""``mjswarm bench``: rows and a report that agree, resuming, plug-ins, bad names.

The benchmark here is tiny: 2 families x 2 seeds x 2 methods, one-second flights.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from mjswarm.experiments.bench import BENCH_COLUMNS, BENCH_FAMILIES, bench_mission

CliResult = tuple[int, str, str]
TINY = ("--families", "spheres20,wall15", "--seeds", "0:2",
        "--methods", "paper:improved,none:off", "--duration", "1")  # fmt: skip


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _key(row: dict) -> tuple:
    return (row["family"], row["seed"], row["method"])


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from conftest import call_cli

    out = tmp_path_factory.mktemp("bench") / "out"
    assert call_cli("bench", *TINY, "-o", out) == 0
    return out


def test_rows_one_per_case(tiny: Path) -> None:
    rows = _rows(tiny / "rows.jsonl")
    assert sorted(map(_key, rows)) == sorted(
        (f, s, m)
        for f in ("spheres20", "wall15")
        for s in (0, 1)
        for m in ("paper:improved", "none:off")
    )
    assert all(r["ok"] for r in rows), [r["error"] for r in rows]
    assert all(tuple(r) == BENCH_COLUMNS for r in rows)
    csv_lines = (tiny / "rows.csv").read_text().splitlines()
    assert csv_lines[0] == ",".join(BENCH_COLUMNS)
    assert len(csv_lines) == 1 + len(rows)
    # the two seeds are two worlds
    assert bench_mission("spheres20", 0)["obstacles"] != bench_mission("spheres20", 1)["obstacles"]


def _tables(markdown: str) -> dict[tuple[str, str], list[str]]:
    """``(family, method) -> the cells of its table line``."""
    out: dict[tuple[str, str], list[str]] = {}
    family = ""
    for line in markdown.splitlines():
        if line.startswith("## "):
            family = line[3:].strip()
        elif line.startswith("| ") and not line.startswith("| method"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            out[(family, cells[0])] = cells
    return out


def test_report_table_matches_rows(tiny: Path) -> None:
    rows = _rows(tiny / "rows.jsonl")
    tables = _tables((tiny / "report.md").read_text())
    assert len(tables) == 4
    for (family, method), cells in tables.items():
        sel = [r for r in rows if r["family"] == family and r["method"] == method]
        assert cells[1] == str(len(sel))
        assert cells[2] == "0"  # none failed
        assert cells[3] == f"{sum(bool(r['success']) for r in sel)}/{len(sel)}"
        assert cells[4] == f"{sum((r['collisions'] or 0) > 0 for r in sel)}/{len(sel)}"
        clear = [r["min_clearance"] for r in sel if r["min_clearance"] is not None]
        assert cells[6] == (f"{min(clear):.3f}" if clear else "-")
    page = (tiny / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 2
    assert page.count("<table>") == 2


def test_resume_flies_only_the_missing(tiny: Path, tmp_path: Path, cli: Callable) -> None:
    out = tmp_path / "out"
    shutil.copytree(tiny, out)
    lines = (out / "rows.jsonl").read_text().splitlines(keepends=True)
    kept, dropped = lines[:5], [json.loads(x) for x in lines[5:]]
    (out / "rows.jsonl").write_text("".join(kept))
    rc, _, err = cli("bench", *TINY, "-o", out)  # without --resume: refused
    assert rc == 2 and "--resume" in err and len(err.strip().splitlines()) == 1
    rc, _, _ = cli("bench", *TINY, "-o", out, "--resume")
    assert rc == 0
    now = (out / "rows.jsonl").read_text().splitlines(keepends=True)
    assert now[:5] == kept
    again = [json.loads(x) for x in now[5:]]
    assert sorted(map(_key, again)) == sorted(map(_key, dropped))
    # flown again, they are the same runs (MuJoCo is deterministic), wall time aside
    by_key = {_key(r): r for r in dropped}
    for r in again:
        assert {k: v for k, v in r.items() if k != "wall_time"} == {
            k: v for k, v in by_key[_key(r)].items() if k != "wall_time"
        }
    rc, _, _ = cli("bench", *TINY, "-o", out, "--resume")  # nothing left: nothing flown
    assert rc == 0 and (out / "rows.jsonl").read_text().splitlines(keepends=True) == now


@pytest.mark.parametrize(
    ("option", "value", "says"),
    [
        ("--families", "spheres20,nowhere", "unknown bench family 'nowhere'"),
        ("--methods", "paper,warp", "unknown planner 'warp'"),
        ("--methods", "paper:loud", "unknown field 'loud'"),
        ("--methods", "paper@fly", "unknown controller 'fly'"),
        ("--plugin", "no_such_module_here", "--plugin no_such_module_here: no such module"),
        ("--plugin", "missing_file.py", "no such file"),
    ],
)
def test_unknown_names(option: str, value: str, says: str, tmp_path: Path, cli: Callable) -> None:
    out = tmp_path / "out"
    rc, _, err = cli("bench", "--seeds", "0", "--duration", "1", option, value, "-o", out)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and says in err
    assert not out.exists()


PLUGIN = """
from mjswarm.planning import PLANNERS, PlannerType

def build(mission, airframe, dt):
    return PLANNERS.get("none").build(mission, airframe, dt)

PLANNERS.register("plugged", PlannerType(build))
"""


@pytest.mark.parametrize("workers", ["1", "2"])
def test_plugin_planner(workers: str, tmp_path: Path, cli: Callable) -> None:
    from mjswarm.planning import PLANNERS

    module = tmp_path / "myplanner.py"
    module.write_text(PLUGIN)
    out = tmp_path / "out"
    try:
        rc, _, err = cli("bench", "--plugin", module, "--methods", "plugged,none",
                         "--families", "spheres20", "--seeds", "0", "--duration", "0.5",
                         "--workers", workers, "-o", out)  # fmt: skip
        assert rc == 0, err
        rows = {r["method"]: r for r in _rows(out / "rows.jsonl")}
        assert rows["plugged"]["ok"], rows["plugged"]["error"]
        assert rows["plugged"]["planner"] == "plugged"

        # the plug-in flies what "none" flies: the same row, but its name and wall time
        def flown(row: dict) -> dict:
            return {k: v for k, v in row.items() if k not in ("wall_time", "method", "planner")}

        assert flown(rows["plugged"]) == flown(rows["none"])
    finally:
        if "plugged" in PLANNERS:
            PLANNERS.unregister("plugged")


def test_families_carry_no_planner_settings() -> None:
    for name in ("wall15", "spheres20", "city"):
        mission = bench_mission(name, 0)
        assert "planner" not in mission, name
    assert all("guided" not in f.options and "planner" not in f.options
               for f in BENCH_FAMILIES.values())  # fmt: skip


def test_world_override_refused(tmp_path: Path, cli: Callable) -> None:
    rc, _, err = cli("bench", "--seeds", "0", "--world", "forest", "-o", tmp_path / "o")
    assert rc == 2 and "--world" in err


def test_swap_families_bare_and_cluttered() -> None:
    bare, busy = bench_mission("swap32", 0), bench_mission("swap32_cluttered", 0)
    assert bare["obstacles"] == [] and len(bare["drones"]["start"]) == 32
    assert len(busy["obstacles"]) == 50
    assert sum("motion" in o for o in busy["obstacles"]) == 25
