"""Benchmark: time to the first control tick of ``mjswarm sim``, Numba's cache cold and warm.

Each run is a fresh process of ``mjswarm sim SCENE --duration D`` (default
``scenes/hexagon_dynamic.xml``, 0.1 s); the time to first tick is the wall time from just
before the process is started to the first call of
:meth:`~mjswarm.sim.simulation.Simulation.begin_tick` in it (the child wraps that method and
writes the instant; the command is otherwise the one a user runs). ``whole`` is the command
to its exit.

- ``cold``: every run with an empty Numba cache of its own (``NUMBA_CACHE_DIR`` a fresh
  folder): the kernels are compiled, as in the first run after an install;
- ``warm``: the runs share one cache folder, filled by a run before them: a run after the
  first.

Python's own byte code is cached as for an installed package (``PYTHONPYCACHEPREFIX`` a
temporary folder filled before the timed runs, ``PYTHONDONTWRITEBYTECODE`` unset), so that
neither kind of run compiles the package's sources. Each run's standard error is checked
for the one-line compilation notice: present in every cold run, absent in every warm one
(without ``-q``; with ``-q`` it must be absent in both).

    python scripts/bench_startup.py                    # 5 cold and 5 warm runs
    python scripts/bench_startup.py --runs 3 --scene scenes/square_static.xml
    python scripts/bench_startup.py --tree ../main     # that checkout too, runs alternating

``--tree PATH`` runs the same command on another checkout's package too (its own caches),
the checkouts' runs alternating, so that both see the same load.

This prints numbers; it is not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: the child: the command line's own entry point, with the first tick's instant written out
_CHILD = """
import json, os, sys, time
import mjswarm.cli  # first, as the console script: it sets the BLAS threads before NumPy loads
import mjswarm.sim.simulation as _s
_begin, _finish = _s.Simulation.begin_tick, _s.Simulation.finish_tick
_at = {}
def begin_tick(self):
    _at.setdefault("first", time.time())
    return _begin(self)
def finish_tick(self, *args):
    tick = _finish(self, *args)
    if "done" not in _at:
        _at["done"] = time.time()
        with open(os.environ["BENCH_STARTUP_OUT"], "w") as fh:
            json.dump(_at, fh)
    return tick
_s.Simulation.begin_tick, _s.Simulation.finish_tick = begin_tick, finish_tick
from mjswarm.cli.main import main
sys.argv = ["mjswarm", *sys.argv[1:]]
sys.exit(main())
"""

NOTICE = "mjswarm: compiling the kernels"


def _once(cmd: list[str], env: dict[str, str], cwd: str) -> tuple[float, float, float, str]:
    """(time to the first tick's start, to its end, to the command's exit [s], its standard
    error) of one fresh process."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "first.json"
        env = dict(env, BENCH_STARTUP_OUT=str(out))
        t0 = time.time()
        got = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=cwd)
        whole = time.time() - t0
        if got.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({got.returncode}):\n{got.stderr}")
        at = json.loads(out.read_text())
    return at["first"] - t0, at["done"] - t0, whole, got.stderr


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--scene", default="scenes/hexagon_dynamic.xml")
    p.add_argument("--duration", default="0.1", help="simulated seconds [s]")
    p.add_argument("--runs", type=int, default=5, help="fresh processes of each kind")
    p.add_argument("--quiet", action="store_true", help="pass -q (the notice must not show)")
    p.add_argument("--tree", action="append", default=[], help="also measure this checkout")
    args = p.parse_args()
    cli = ["sim", args.scene, "--duration", args.duration, *(["-q"] if args.quiet else [])]
    cmd = [sys.executable, "-c", _CHILD, *cli]
    trees = [str(ROOT), *(str(Path(t).resolve()) for t in args.tree)]
    clean = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    Row = tuple[float, float, float, bool]
    rows: dict[tuple[str, str], list[Row]] = {
        (tree, kind): [] for tree in trees for kind in ("cold", "warm")
    }
    with tempfile.TemporaryDirectory() as tmp:
        envs = {}
        for k, tree in enumerate(trees):
            env = dict(clean, PYTHONPATH=os.pathsep.join([tree, clean.get("PYTHONPATH", "")]))
            env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / f"pyc{k}")
            env["NUMBA_CACHE_DIR"] = str(Path(tmp) / f"warm{k}")
            _once(cmd, env, tree)  # its byte code and its warm cache filled
            envs[tree] = env
        for _ in range(args.runs):  # alternating, so that every kind sees the same load
            for tree in trees:
                with tempfile.TemporaryDirectory() as cold:
                    env = dict(envs[tree], NUMBA_CACHE_DIR=cold)
                    first, done, whole, err = _once(cmd, env, tree)
                rows[tree, "cold"].append((first, done, whole, NOTICE in err))
                first, done, whole, err = _once(cmd, envs[tree], tree)
                rows[tree, "warm"].append((first, done, whole, NOTICE in err))
    print(f"`mjswarm {' '.join(cli)}`, {args.runs} fresh processes of each kind")
    print("  seconds from the process's start; medians (range)")
    print(
        f"  {'cache':6s} {'first tick starts':>20s} {'first tick done':>20s} {'exit':>6s}  notice"
    )
    for (tree, kind), got in rows.items():
        if kind == "cold" and len(trees) > 1:
            print(f"  {tree}")
        cols = []
        for c in range(3):
            xs = [r[c] for r in got]
            cols.append(f"{statistics.median(xs):.2f} ({min(xs):.2f}-{max(xs):.2f})")
        notes = sum(r[3] for r in got)
        print(
            f"  {kind:6s} {cols[0]:>20s} {cols[1]:>20s} {cols[2].split()[0]:>6s}  "
            f"{notes}/{len(got)} runs"
        )


if __name__ == "__main__":
    main()
