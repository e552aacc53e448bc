"""``mjswarm sweep``: seeds, backends that agree row for row, failures as rows, Ctrl-C.

Every sweep here flies ``tests/data/tiny.yaml`` for one second or less, over a
handful of seeds with ``--perturb`` so that the seeds really differ.
"""

from __future__ import annotations

import csv
import functools
import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import sweep_faults

from mjswarm.errors import ConfigError
from mjswarm.experiments.sweep import (
    COLUMNS,
    RunRow,
    SweepResult,
    parse_seeds,
    summarize,
    sweep,
)

CliResult = tuple[int, str, str]
RUN = ("--duration", "1", "--perturb", "0.5")
#: The MPC's linear algebra: its last digits depend on the BLAS thread count, which
#: every backend must therefore hold at one.
MPC = ("--controller", "mpc")


def _read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames or ()) == COLUMNS
        return list(reader)


def _sans_wall(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def _cells(result: SweepResult) -> list[dict[str, str]]:
    return _sans_wall([r.cells() for r in result.rows])


# ------------------------------------------------------------------- seeds
@pytest.mark.parametrize(
    ("text", "seeds"),
    [
        ("0:4", (0, 1, 2, 3)),
        (" 7:9 ", (7, 8)),
        ("1,5,9", (1, 5, 9)),
        ("9, 1 ,5", (9, 1, 5)),
        ("3", (3,)),
        ("0:1", (0,)),
    ],
)
def test_parse_seeds_accepts_ranges_and_lists(text: str, seeds: tuple[int, ...]) -> None:
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("5:5", "empty range"),
        ("6:2", "empty range"),
        ("", "no seed"),
        ("a:3", "'a' is not a seed"),
        ("1:2:3", "expected A:B"),
        ("1,,2", "'' is not a seed"),
        ("-1:3", "negative seed"),
        ("1.5", "'1.5' is not a seed"),
        ("4,4", "seed 4 is given twice"),
        (":5", "'' is not a seed"),
        ("\u00b2", "is not a seed"),
        ("0:10000000", "at most 1000000"),
    ],
)
def test_parse_seeds_rejects_bad_syntax(text: str, why: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(why)):
        parse_seeds(text)


def test_bad_seeds_are_a_one_line_error(cli: Callable[..., CliResult], tiny_yaml: Path) -> None:
    rc, out, err = cli("sweep", tiny_yaml, "--seeds", "4:2")
    assert rc == 2
    assert err.strip().count("\n") == 0
    assert "empty range" in err and "Traceback" not in err


# --------------------------------------------------------------- backends
def test_pool_rows_match_serial_rows_sorted_by_seed(
    cli: Callable[..., CliResult], tiny_yaml: Path, tmp_path: Path
) -> None:
    serial, pool = tmp_path / "serial.csv", tmp_path / "pool.csv"
    summary = tmp_path / "summary.json"
    rc, _, _ = cli(
        "sweep", tiny_yaml, "--seeds", "0:3", *RUN, *MPC, "--workers", "1", "-o", serial
    )  # fmt: skip
    assert rc == 0
    rc, out, err = cli(
        "sweep", tiny_yaml, "--seeds", "2,0,1", *RUN, *MPC, "--workers", "2", "-o", pool,
        "--summary", summary,
    )  # fmt: skip
    assert rc == 0, err
    a, b = _read(serial), _read(pool)
    assert [r["seed"] for r in b] == ["0", "1", "2"]  # sorted, whatever finished first
    assert all(r["ok"] == "True" for r in a)
    assert _sans_wall(a) == _sans_wall(b)
    assert len({r["min_clearance"] for r in a}) == 3  # the seeds do fly different runs
    assert all(float(r["wall_time"]) > 0 for r in a + b)
    data = json.loads(summary.read_text())
    assert (data["runs"], data["ok"], data["workers"], data["backend"]) == (3, 3, 2, "process")
    assert "backend    process, 2 workers" in out
    assert "swept tiny (seeds 2,0,1): 3 runs" in err
    assert "\r" not in err  # no progress bar when stderr is not a terminal


#: Seed 2's run raises; the others fly.
RAISE_ON_2 = functools.partial(sweep_faults.raise_on, {2})


def _raising_sweep(tiny_yaml: Path, workers: int) -> SweepResult:
    """Seeds 0-3, seed 2's run raising; the MPC, as the Ray comparison below flies."""
    return sweep(
        tiny_yaml, [0, 1, 2, 3], workers=workers, duration=1.0, perturb=0.5, controller="mpc",
        run=RAISE_ON_2,
    )  # fmt: skip


@pytest.fixture(scope="module")
def raising_pool(tiny_yaml: Path) -> SweepResult:
    """Seeds 0-3 in two worker processes, seed 2's run raising (shared: a pool's start-up is
    most of its cost)."""
    return _raising_sweep(tiny_yaml, 2)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_that_raises_is_a_row(
    tiny_yaml: Path, workers: int, request: pytest.FixtureRequest
) -> None:
    pooled = workers == 2
    result = request.getfixturevalue("raising_pool") if pooled else _raising_sweep(tiny_yaml, 1)
    rows = {r.seed: r for r in result.rows}
    assert sorted(rows) == [0, 1, 2, 3]
    assert not rows[2].ok
    assert rows[2].error == "RuntimeError: seed 2 asked to fail"
    assert rows[2].success is None and rows[2].min_clearance is None
    assert all(rows[s].ok and rows[s].error == "" for s in (0, 1, 3))


def test_a_real_error_inside_the_worker_is_a_row(
    cli: Callable[..., CliResult], tiny_yaml: Path, tmp_path: Path
) -> None:
    """A mission the loader rejects: the library sweep gives error rows, the CLI one line."""
    bad = tmp_path / "bad.yaml"
    text = tiny_yaml.read_text(encoding="utf-8")
    assert "control_hz: 100}" in text
    bad.write_text(text.replace("control_hz: 100}", "control_hz: 100, bogus_key: 1}"))
    result = sweep(bad, [2, 0, 1], workers=2, duration=0.5)
    assert [r.seed for r in result.rows] == [0, 1, 2]
    for row in result.rows:
        assert not row.ok and row.error.startswith("ConfigError: ") and "bogus_key" in row.error
        assert "\n" not in row.error and row.success is None
    rc, _, err = cli("sweep", bad, "--seeds", "0:3")  # the command checks the scene first
    assert rc == 2 and "bogus_key" in err and err.strip().count("\n") == 0


def test_a_dying_worker_process_is_a_row(tiny_yaml: Path) -> None:
    """Seed 1's worker process exits abruptly: its row says so, the bystanders' rows are real."""
    serial = sweep(tiny_yaml, [0, 2, 3], workers=1, duration=1.0, perturb=0.5)
    die = functools.partial(sweep_faults.die_on, {1})
    result = sweep(tiny_yaml, [0, 1, 2, 3], workers=2, duration=1.0, perturb=0.5, run=die)
    rows = {r.seed: r for r in result.rows}
    assert sorted(rows) == [0, 1, 2, 3]
    assert not rows[1].ok and "worker process died" in rows[1].error
    survivors = SweepResult(tuple(rows[s] for s in (0, 2, 3)), 3, 0.0, 2, "process")
    assert _cells(survivors) == _cells(serial)


def test_workers_that_cannot_start_are_one_error_not_a_row_each(
    tmp_path: Path, repo_root: Path, tiny_yaml: Path
) -> None:
    """A script without a main guard: spawned workers re-run it and die at start-up."""
    script = tmp_path / "unguarded.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(repo_root)!r})\n"
        "from mjswarm.experiments.sweep import sweep\n"
        f"sweep({str(tiny_yaml)!r}, [0, 1, 2], workers=2, duration=0.5)\n",
        encoding="utf-8",
    )
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode != 0
    assert "SweepError: the sweep's worker processes exit before running anything" in proc.stderr


# ------------------------------------------------------------------ summary
def test_summary_rates_and_percentiles() -> None:
    clear = [0.5, -0.1, 2.0, 1.0]
    rows = [
        RunRow(seed=i, ok=True, success=i == 0, collisions=int(c < 0), min_clearance=c,
               stuck=i == 3, wall_time=1.0)
        for i, c in enumerate(clear)
    ] + [RunRow(seed=9, ok=False, error="RuntimeError: boom", wall_time=3.0)]  # fmt: skip
    s = summarize(SweepResult(tuple(rows), 5, 2.0, 2, "process"))
    assert (s["runs"], s["ok"], s["failed"]) == (5, 4, 1)
    assert s["success_rate"] == 0.25 and s["collision_rate"] == 0.25 and s["stuck_rate"] == 0.25
    for key, q in (("p5", 5), ("p50", 50), ("p95", 95)):
        assert s["min_clearance"][key] == pytest.approx(np.percentile(clear, q), abs=1e-12)
    assert s["min_clearance"]["min"] == -0.1
    assert s["mean_wall_time_per_run"] == pytest.approx(7.0 / 5)
    assert s["runs_per_second"] == pytest.approx(2.5)
    json.dumps(s, allow_nan=False)
    empty = summarize(SweepResult((), 3, 0.0, 1, "serial"))
    assert empty["success_rate"] is None and empty["min_clearance"]["p50"] is None


# ------------------------------------------------------------------- Ctrl-C
@pytest.mark.parametrize(("workers", "started_ignoring"), [("1", False), ("2", False), ("2", True)])
def test_ctrl_c_writes_the_finished_rows_and_exits_130(
    tiny_yaml: Path, tmp_path: Path, repo_root: Path, workers: str, started_ignoring: bool
) -> None:
    # started_ignoring: the process inherits SIGINT ignored (a background job of a script
    # does, and so does a test suite run that way): the sweep must still take the signal
    out = tmp_path / "rows.csv"
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(repo_root), os.environ.get("PYTHONPATH", "")])
    )
    # far more runs than the interrupt needs (0.2 s each): a loaded machine may be slow
    # to read the first row and send the signal, and the sweep must still be running
    cmd = [
        sys.executable, "-m", "mjswarm.cli", "sweep", str(tiny_yaml), "--seeds", "0:400",
        "--duration", "2", "--perturb", "0.5", "--workers", workers, "-v", "-o", str(out),
    ]  # fmt: skip
    disposition = signal.SIG_IGN if started_ignoring else signal.SIG_DFL
    proc = subprocess.Popen(
        cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, disposition),
    )  # fmt: skip
    try:
        assert proc.stderr is not None
        seen = []
        for line in proc.stderr:  # -v: one line per finished run
            seen.append(line)
            if line.startswith("sweep: seed "):
                break
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = "".join(seen) + err
    assert proc.returncode == 130, err
    match = re.search(r"interrupted: (\d+) of 400 runs finished; rows written to", err)
    assert match, err
    finished = int(match.group(1))
    assert 1 <= finished < 400
    rows = _read(out)
    assert len(rows) == finished
    seeds = [int(r["seed"]) for r in rows]
    assert seeds == sorted(seeds) and set(seeds) <= set(range(400))
    assert all(r["ok"] == "True" for r in rows)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.csv"]  # no temporary left
    assert "Traceback" not in err


# ---------------------------------------------------------------------- Ray
def test_missing_ray_is_a_one_line_error(
    cli: Callable[..., CliResult], tiny_yaml: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    rc, _, err = cli("sweep", tiny_yaml, "--seeds", "0:2", "--ray")
    assert rc == 2
    assert err.strip().count("\n") == 0
    assert "pip install 'mjswarm[ray]'" in err


def test_ray_rows_match_the_process_pool(
    cli: Callable[..., CliResult],
    tiny_yaml: Path,
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    raising_pool: SweepResult,
) -> None:
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        ray.shutdown()
    import mjswarm.experiments.sweep as sweep_module

    pool = raising_pool  # seeds 0-3, seed 2 raising, the MPC, as the command below
    # the command line's sweep runs run_one: the same failing seed there, sent to Ray's
    # workers by value (they cannot import the tests' modules)
    monkeypatch.setattr(sweep_module, "run_one", RAISE_ON_2)
    ray.cloudpickle.register_pickle_by_value(sweep_faults)
    out, summary = tmp_path / "ray.csv", tmp_path / "ray.json"
    try:
        rc, _, err = cli(
            "sweep", tiny_yaml, "--seeds", "0:4", *RUN, *MPC, "--workers", "2", "-o", out,
            "--summary", summary, "--ray",
        )  # fmt: skip
    finally:
        ray.cloudpickle.unregister_pickle_by_value(sweep_faults)
    assert rc == 0, err
    rows = _read(out)
    assert _sans_wall(rows) == _cells(pool)
    assert rows[2]["ok"] == "False" and rows[2]["error"] == "RuntimeError: seed 2 asked to fail"
    assert all(r["ok"] == "True" for i, r in enumerate(rows) if i != 2)
    data = json.loads(summary.read_text())
    assert (data["backend"], data["workers"], data["runs"], data["ok"]) == ("ray", 2, 4, 3)
    assert not ray.is_initialized()  # the sweep shut down the Ray it started
