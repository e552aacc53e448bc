"""Fly one scene over many seeds in parallel and tabulate each run's metrics.

Every seed is one independent run of :func:`mjswarm.experiments.runs.run_metrics` (with
``--perturb M`` the seed moves drone and obstacle starts by up to M metres).
Runs go to worker processes (``--workers K``; 1 runs them here, one after the
other) or, with ``--ray``, to Ray tasks. Each run becomes one row of
:data:`COLUMNS`; a run that raises, diverges or whose worker process dies is a
row with ``ok=False`` and its error, never a dead sweep. Rows are written
sorted by seed, and are identical between backends except ``wall_time``
(the simulation is deterministic).

Worker processes are started with the ``spawn`` method: a forked child would
share whatever OpenGL or MuJoCo state the parent holds. Each worker sets
``OMP_NUM_THREADS=1`` (and the OpenBLAS / MKL / BLIS / Accelerate / numexpr
equivalents) unless the caller's environment sets them, before NumPy is first
imported there: K workers with one BLAS thread each use K cores, instead of
K x cores threads fighting over them. Ray sets ``OMP_NUM_THREADS`` to a task's
CPUs (1) itself, and a serial sweep holds this process's OpenBLAS at one thread
while it runs. One thread everywhere is also what keeps the rows identical: the
MPC's linear algebra rounds differently with another thread count.

Ctrl-C stops the sweep: runs not started are cancelled, running ones are
abandoned (their workers are terminated), and :class:`SweepInterrupted` carries
the rows that finished (``mjswarm sweep``, :mod:`mjswarm.cli.sweep`, writes them
and exits with code 130).

What a run does is :func:`run_one` unless ``sweep(run=...)`` says otherwise: any
``(RunSpec, seed) -> RunRow`` that pickles by name (a module-level function, or a
``functools.partial`` of one: the process pool's workers import it).
``sweep(worker_setup=...)`` is called once in each worker process before its first
run (``mjswarm sweep`` routes MuJoCo's warnings to its log there).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import logging
import math
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjswarm.blas import limit_threads as _limit_blas_threads
from mjswarm.errors import ConfigError, MjswarmError
from mjswarm.experiments.overrides import Overrides
from mjswarm.scene.catalog import scene_path

log = logging.getLogger(__name__)

#: Columns of a sweep's CSV, in order.
COLUMNS: tuple[str, ...] = (
    "seed",
    "ok",
    "error",
    "success",
    "collisions",
    "min_clearance",
    "min_inter_agent_distance",
    "leader_to_target_final",
    "final_position_error_max",
    "slot_error_rms",
    "slot_error_max",
    "slot_error_end",
    "time_to_reform",
    "stuck",
    "failure_reasons",
    "wall_time",
)

#: Environment variables that cap the threads of NumPy's BLAS (and friends) in a worker.
THREAD_VARS: tuple[str, ...] = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

MAX_SEEDS = 1_000_000  # runs in one sweep at most

_ERROR_CHARS = 500  # longest error text kept in a row
_WORKER_DIED = "worker process died while running this seed (killed, out of memory or a crash)"


# ------------------------------------------------------------------- values
@dataclass(frozen=True)
class RunSpec:
    """What every run of a sweep shares (sent to each worker, so it must pickle).

    Attributes:
        scene: absolute path of the scene ``.xml`` or mission ``.yaml``.
        duration: seconds to simulate (None: the mission's).
        overrides: every run's overrides (its ``seed`` replaced by each run's).
    """

    scene: str
    duration: float | None = None
    overrides: Overrides = Overrides()


@dataclass(frozen=True)
class RunRow:
    """One run of a sweep: the flattened metrics of :func:`mjswarm.io.metrics.compute_metrics`.

    Metric fields are None when the run failed (``ok`` False, ``error`` says why)
    or when the metric does not apply (e.g. ``min_clearance`` without obstacles).
    Distances in metres, times in seconds.
    """

    seed: int
    ok: bool
    error: str = ""
    success: bool | None = None
    collisions: int | None = None
    min_clearance: float | None = None
    min_inter_agent_distance: float | None = None
    leader_to_target_final: float | None = None
    final_position_error_max: float | None = None
    slot_error_rms: float | None = None
    slot_error_max: float | None = None
    slot_error_end: float | None = None
    time_to_reform: float | None = None
    stuck: bool | None = None
    failure_reasons: str | None = None
    wall_time: float = 0.0

    def cells(self) -> dict[str, str]:
        """The row as CSV text, one entry per :data:`COLUMNS` (floats round-trip exactly)."""
        return {name: _cell(getattr(self, name)) for name in COLUMNS}


@dataclass(frozen=True)
class SweepResult:
    """A finished (or interrupted) sweep.

    Attributes:
        rows: one row per finished run, sorted by seed.
        planned: how many runs the sweep was asked for.
        wall_time: seconds from the first submission to the last row [s].
        workers: parallel runs at most.
        backend: ``"serial"``, ``"batch"``, ``"process"``, ``"ray"`` or ``"ray:ADDRESS"``.
    """

    rows: tuple[RunRow, ...]
    planned: int
    wall_time: float
    workers: int
    backend: str


class SweepError(MjswarmError):
    """The sweep itself cannot run (not one of its runs: those fail as rows)."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; ``result`` holds the rows that had finished."""

    def __init__(self, result: SweepResult) -> None:
        super().__init__(f"{len(result.rows)} of {result.planned} runs finished")
        self.result = result


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _one_line(text: str) -> str:
    line = " ".join(text.split())
    return line if len(line) <= _ERROR_CHARS else line[: _ERROR_CHARS - 3] + "..."


def _error_text(exc: BaseException) -> str:
    return _one_line(f"{type(exc).__name__}: {exc}")


# ------------------------------------------------------------------- seeds
def parse_seeds(text: str) -> tuple[int, ...]:
    """Seeds from ``"A:B"`` (half-open, like ``range(A, B)``) or a comma list ``"1,5,9"``.

    Raises:
        ConfigError: bad syntax, a negative seed, an empty range or a repeated seed.
    """
    spec = text.strip()
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 2:
            raise ConfigError(f"--seeds {text!r}: expected A:B (a half-open range) or 1,5,9")
        lo, hi = (_seed_number(p, text) for p in parts)
        if hi <= lo:
            raise ConfigError(f"--seeds {text!r}: empty range ({lo}:{hi} holds no seed)")
        if hi - lo > MAX_SEEDS:
            raise ConfigError(f"--seeds {text!r}: {hi - lo} runs; at most {MAX_SEEDS} a sweep")
        return tuple(range(lo, hi))
    items = [p.strip() for p in spec.split(",")]
    if items == [""]:
        raise ConfigError(f"--seeds {text!r}: no seed given; expected A:B or 1,5,9")
    seeds = tuple(_seed_number(p, text) for p in items)
    seen: set[int] = set()
    for s in seeds:
        if s in seen:
            raise ConfigError(f"--seeds {text!r}: seed {s} is given twice")
        seen.add(s)
    return seeds


def _seed_number(part: str, text: str) -> int:
    p = part.strip()
    if not (p.isascii() and p.isdigit()):
        what = "a negative seed" if p.startswith("-") and p[1:].isdigit() else repr(p)
        raise ConfigError(
            f"--seeds {text!r}: {what} is not a seed (whole numbers >= 0); "
            "expected A:B (half-open range) or 1,5,9"
        )
    return int(p)


# ------------------------------------------------------------------ worker
def run_one(spec: RunSpec, seed: int) -> RunRow:
    """Fly one seed and flatten its metrics into a row; never raises an ``Exception``.

    This is the function every backend runs: in this process, in a pool worker or
    as a Ray task.
    """
    t0 = time.perf_counter()
    try:
        from mjswarm.experiments.runs import (
            run_metrics,  # the first run of a worker pays for MuJoCo
        )

        t0 = time.perf_counter()  # wall_time: the run itself
        metrics = run_metrics(
            spec.scene,
            duration=spec.duration,
            overrides=dataclasses.replace(spec.overrides, seed=seed),
        )
        return row_from_metrics(seed, metrics, time.perf_counter() - t0)
    except Exception as exc:  # any failure of one run is that run's row
        wall = time.perf_counter() - t0
        return RunRow(seed=seed, ok=False, error=_error_text(exc), wall_time=wall)


def run_batch(spec: RunSpec, seeds: Sequence[int]) -> list[RunRow]:
    """Fly ``seeds`` as one :class:`~mjswarm.sim.batch.Batch` of worlds; a row each.

    Each row is the row :func:`run_one` makes of that seed (the worlds' runs are their
    single runs) but ``wall_time``, which is the batch's wall time divided among its
    worlds. A seed whose set-up fails is that seed's row; worlds that cannot share a
    batch (:func:`~mjswarm.sim.batch.batchable`) are flown one by one instead.
    """
    from mjswarm.experiments.runs import prepare
    from mjswarm.io.metrics import compute_metrics
    from mjswarm.io.record import Recorder
    from mjswarm.scene.builder import load_scene
    from mjswarm.sim.batch import Batch, batchable
    from mjswarm.sim.simulation import Simulation

    t0 = time.perf_counter()
    rows: dict[int, RunRow] = {}
    flying: list[tuple[int, Any, Any, Any, int]] = []  # seed, sim, recorder, dt, ticks
    # the scene file read and compiled once for all seeds (each seed's overrides build its
    # own scene from it); the worlds' own controllers are never flown in a batch of
    # several (the batch's is; worlds of other shapes are flown by run_one), so they share
    # the first one
    try:
        base: Any = load_scene(spec.scene)
    except Exception:  # every seed's row says why, as in run_one
        base = spec.scene
    shared = None
    for seed in seeds:
        try:
            prep = prepare(base, overrides=dataclasses.replace(spec.overrides, seed=seed))
            length = spec.duration or prep.mission.timing.duration
            try:
                sim = Simulation(prep, controller=shared)
            except Exception:  # another shape than the first world's: its own
                sim = Simulation(prep)
            shared = shared or sim.controller
            rec = Recorder.for_scene(prep, duration=length)
            flying.append((seed, sim, rec, length, int(round(length / sim.dt_control))))
        except Exception as exc:  # that seed's row, as in run_one
            rows[seed] = RunRow(seed=seed, ok=False, error=_error_text(exc))
    if flying and batchable([f[1] for f in flying]) is not None:
        for seed, *_ in flying:  # worlds of different shapes: one at a time
            rows[seed] = run_one(spec, seed)
        return [rows[s] for s in seeds]
    if flying:
        sims = [f[1] for f in flying]
        ticks = [f[4] for f in flying]
        try:
            batch = Batch(sims)
            batch.run(
                max(f[3] for f in flying),
                [[f[2]] for f in flying],
                stop=lambda k, view: sims[k].tick_count >= ticks[k],
            )
            errors: list[BaseException | None] = list(batch.errors)
        except Exception as exc:  # a failure of the batch itself: every world's row
            errors = [exc] * len(flying)
        wall = (time.perf_counter() - t0) / len(flying)
        for (seed, _sim, rec, _length, _ticks), err in zip(flying, errors):
            if err is not None:
                rows[seed] = RunRow(seed=seed, ok=False, error=_error_text(err), wall_time=wall)
                continue
            try:
                rows[seed] = row_from_metrics(seed, compute_metrics(rec.recording()), wall)
            except Exception as exc:
                rows[seed] = RunRow(seed=seed, ok=False, error=_error_text(exc), wall_time=wall)
    return [rows[s] for s in seeds]


def row_from_metrics(seed: int, m: dict[str, Any], wall: float) -> RunRow:
    slot = m.get("slot_error") or {}
    collisions = (m.get("collisions") or {}).get("total")
    return RunRow(
        seed=seed,
        ok=True,
        success=_opt(bool, m.get("success")),
        collisions=_opt(int, collisions),
        min_clearance=_opt(float, m.get("min_clearance")),
        min_inter_agent_distance=_opt(float, m.get("min_inter_agent_distance")),
        leader_to_target_final=_opt(float, m.get("leader_to_target_final")),
        final_position_error_max=_opt(float, m.get("final_position_error_max")),
        slot_error_rms=_opt(float, slot.get("rms")),
        slot_error_max=_opt(float, slot.get("max")),
        slot_error_end=_opt(float, slot.get("end")),
        time_to_reform=_opt(float, m.get("time_to_reform")),
        stuck=_opt(bool, m.get("stuck")),
        failure_reasons=";".join(m.get("failure_reasons") or ()),
        wall_time=wall,
    )


def _opt(kind: Callable[[Any], Any], value: Any) -> Any:
    return None if value is None else kind(value)


def _init_worker(setup: Callable[[], None] | None = None) -> None:
    """Pool worker start-up: one BLAS thread, Ctrl-C is the parent's business, then ``setup``."""
    for var in THREAD_VARS:  # read when NumPy / SciPy load their BLAS
        os.environ.setdefault(var, "1")
    with contextlib.suppress(ValueError):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(Exception):  # while the pool starts, not in a run's wall time
        _load_blas()
    if os.environ.get("OMP_NUM_THREADS") == "1":  # not when the caller asked for more
        # a main module that imported NumPy before this ran (the worker re-imports it)
        # loaded a threaded BLAS already: set it to one thread directly
        _limit_blas_threads(1)
    if setup is not None:
        setup()


def _load_blas() -> None:
    """Import what a run imports, NumPy's and SciPy's BLAS among it."""
    import scipy.linalg  # noqa: F401  (the MPC's; SciPy ships a BLAS of its own)

    import mjswarm.experiments.runs  # noqa: F401


# ----------------------------------------------------------------- backends
OnRow = Callable[[RunRow], None]
#: What a run does: ``(spec, seed) -> row``; :func:`run_one` unless a sweep is given another.
RunFn = Callable[[RunSpec, int], RunRow]


def sweep(
    scene: str | Path,
    seeds: Sequence[int],
    *,
    workers: int = 1,
    perturb: float = 0.0,
    duration: float | None = None,
    controller: str | None = None,
    planner: str | None = None,
    apf: str | None = None,
    overrides: Overrides | None = None,
    ray_address: str | None = None,
    use_ray: bool = False,
    on_row: OnRow | None = None,
    run: RunFn | None = None,
    worker_setup: Callable[[], None] | None = None,
    batch: int = 1,
) -> SweepResult:
    """Run ``scene`` once per seed and return the rows.

    Args:
        scene: scene ``.xml`` or mission ``.yaml``.
        seeds: distinct seeds, one run each.
        workers: parallel runs (1 without Ray: in this process, one after another).
        perturb: largest start displacement [m] drawn from each seed.
        duration: seconds to simulate (None: the mission's).
        controller: controller override (``"mpc"``, ``"baseline"``) or None.
        planner: planner override (``"paper"``, ``"none"``) or None.
        apf: potential-field override (``"improved"``, ``"classic"``, ``"off"``) or None.
        overrides: every override (:class:`~mjswarm.experiments.overrides.Overrides`; its
            seed is each run's); ``perturb``, ``controller``, ``planner`` and ``apf``, when
            given, win over its fields.
        use_ray: run the seeds as Ray tasks.
        ray_address: with ``use_ray``, the cluster to join (None: start a local Ray
            with ``workers`` CPUs).
        on_row: called in this process with each row as it finishes.
        run: what each run does (default :func:`run_one`): ``(RunSpec, seed) -> RunRow``,
            a module-level function or a ``functools.partial`` of one (sent to the workers
            by name). An exception it raises is that seed's row (``ok=False``), on every
            backend alike.
        worker_setup: called once in each worker process (pool or Ray) before its first
            run; a module-level function too. A serial sweep has no worker: not called.
        batch: worlds flown together in this process (:func:`run_batch`, seeds taken
            ``batch`` at a time, in order); 1: one run at a time. Needs ``workers`` 1, no
            Ray and the default ``run``.

    Raises:
        SweepInterrupted: on Ctrl-C, carrying the rows finished so far.
        ConfigError: a bad argument, or Ray is wanted but not installed.
        SweepError: the worker processes cannot start.
    """
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if batch < 1:
        raise ConfigError(f"--batch must be >= 1, got {batch}")
    if batch > 1 and (workers > 1 or use_ray or run is not None):
        raise ConfigError(
            "--batch flies its worlds in this process: it takes --workers 1, no --ray "
            "and the default run"
        )
    if len(set(seeds)) != len(seeds):
        raise ConfigError("every seed of a sweep must be distinct")
    spec = RunSpec(
        scene=str(scene_path(scene).resolve()),
        duration=duration,
        overrides=(overrides or Overrides()).merged(
            perturb=float(perturb), controller=controller, planner=planner, apf=apf
        ),
    )
    return run_tasks(
        spec,
        seeds,
        run=run_one if run is None else run,
        workers=workers,
        use_ray=use_ray,
        ray_address=ray_address,
        on_row=on_row,
        worker_setup=worker_setup,
        batch=batch,
    )


def run_tasks(
    spec: RunSpec,
    seeds: Sequence[int],
    *,
    run: RunFn,
    workers: int = 1,
    use_ray: bool = False,
    ray_address: str | None = None,
    on_row: OnRow | None = None,
    worker_setup: Callable[[], None] | None = None,
    batch: int = 1,
) -> SweepResult:
    """``run(spec, seed)`` for every seed on the backend :func:`sweep` picks (its arguments).

    A seed is whatever whole number ``run`` reads it as (:mod:`mjswarm.experiments.bench`
    numbers its cases). What :func:`sweep` does once the scene is resolved.
    """
    task = run
    rows: dict[int, RunRow] = {}

    def collect(row: RunRow) -> None:
        rows[row.seed] = row
        if on_row is not None:
            on_row(row)

    if use_ray:
        runner: _Runner = _RayRunner(ray_address, workers, task, worker_setup)
    elif batch > 1:
        runner = _BatchRunner(task, batch=batch)
    elif workers == 1:
        runner = _SerialRunner(task)
    else:
        runner = _PoolRunner(min(workers, max(1, len(seeds))), task, worker_setup)
    t0 = time.perf_counter()
    try:
        runner.run(spec, list(seeds), collect)
    except KeyboardInterrupt:
        result = _result(rows, seeds, t0, runner)
        raise SweepInterrupted(result) from None
    return _result(rows, seeds, t0, runner)


def _result(
    rows: dict[int, RunRow], seeds: Sequence[int], t0: float, runner: _Runner
) -> SweepResult:
    return SweepResult(
        rows=tuple(rows[s] for s in sorted(rows)),
        planned=len(seeds),
        wall_time=time.perf_counter() - t0,
        workers=runner.workers,
        backend=runner.backend,
    )


class _Runner:
    workers: int = 1
    backend: str = "serial"

    def __init__(self, task: RunFn, setup: Callable[[], None] | None = None) -> None:
        self.task = task
        self.setup = setup

    def run(self, spec: RunSpec, seeds: list[int], collect: OnRow) -> None:
        raise NotImplementedError


class _SerialRunner(_Runner):
    """Runs here, one after another (``--workers 1``): no pool, no start-up cost.

    NumPy's and SciPy's BLAS are held at one thread meanwhile (and set back after),
    as in a worker: a different thread count changes the last digits of the MPC's
    linear algebra, and the rows would differ from the other backends'.
    """

    def run(self, spec: RunSpec, seeds: list[int], collect: OnRow) -> None:
        _load_blas()
        restore = _limit_blas_threads(1)
        try:
            for seed in seeds:
                collect(_guarded(self.task, spec, seed))
        finally:
            for set_threads, old in restore:
                set_threads(old)


class _BatchRunner(_SerialRunner):
    """Runs here, ``batch`` seeds at a time as one batch of worlds (:func:`run_batch`)."""

    backend = "batch"

    def __init__(self, task: RunFn, *, batch: int) -> None:
        super().__init__(task)
        self.batch = batch

    def run(self, spec: RunSpec, seeds: list[int], collect: OnRow) -> None:
        _load_blas()
        restore = _limit_blas_threads(1)
        try:
            for i in range(0, len(seeds), self.batch):
                for row in run_batch(spec, seeds[i : i + self.batch]):
                    collect(row)
        finally:
            for set_threads, old in restore:
                set_threads(old)


class _PoolRunner(_Runner):
    """A ``ProcessPoolExecutor`` (spawn) with at most ``workers`` runs in flight.

    Keeping the window at ``workers`` means that when a worker process dies, the
    pool breaks with only those runs in flight; each of them is then run again on
    its own in a fresh one-worker pool, which tells the culprit (a row with
    ``ok=False``) from the bystanders (their real rows).
    """

    backend = "process"

    def __init__(self, workers: int, task: RunFn, setup: Callable[[], None] | None = None) -> None:
        super().__init__(task, setup)
        self.workers = workers

    def run(self, spec: RunSpec, seeds: list[int], collect: OnRow) -> None:
        pending = deque(seeds)
        while pending:
            suspects = self._run_until_broken(spec, pending, collect, self.workers)
            for seed in suspects:  # the pool broke: find who broke it
                self._run_until_broken(spec, deque([seed]), collect, 1, isolated=True)

    def _run_until_broken(
        self,
        spec: RunSpec,
        pending: deque[int],
        collect: OnRow,
        workers: int,
        *,
        isolated: bool = False,
    ) -> list[int]:
        """Run seeds off ``pending``; the seeds in flight when the pool broke, if it did."""
        import multiprocessing
        from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
        from concurrent.futures.process import BrokenProcessPool

        pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(self.setup,),
        )
        in_flight: dict[Future[RunRow], int] = {}
        broken: list[int] = []
        clean = False
        try:
            _start_workers(pool, workers)
            while (pending or in_flight) and not broken:
                while pending and len(in_flight) < workers:
                    seed = pending.popleft()
                    in_flight[pool.submit(_guarded, self.task, spec, seed)] = seed
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                    wait(in_flight)  # a broken pool fails every future left, promptly
                    done = set(in_flight)
                for fut in sorted(done, key=in_flight.__getitem__):
                    seed = in_flight.pop(fut)
                    exc = fut.exception()
                    if isinstance(exc, BrokenProcessPool):
                        broken.append(seed)
                    elif exc is not None:  # e.g. a row that cannot be unpickled
                        collect(RunRow(seed=seed, ok=False, error=_error_text(exc)))
                    else:
                        collect(fut.result())
            clean = True
        finally:
            if clean:
                pool.shutdown(wait=True)
            else:  # Ctrl-C (or a bug): drop what is queued, stop what runs
                _terminate(pool)
        if isolated and broken:
            for seed in broken:
                collect(RunRow(seed=seed, ok=False, error=_WORKER_DIED))
            return []
        if len(broken) == 1:  # alone in flight: no doubt who it was
            collect(RunRow(seed=broken[0], ok=False, error=_WORKER_DIED))
            return []
        return broken


def _ping() -> int:
    return os.getpid()


def _start_workers(pool: Any, workers: int) -> None:
    """Start the ``workers`` processes of ``pool`` and wait for their first answers.

    The processes are started with SIGINT ignored, so they are born ignoring it:
    Ctrl-C is the sweep's to handle, even while a worker is still importing. A pool
    whose workers die before running anything is no run's fault: :class:`SweepError`
    (not a row per seed).
    """
    from concurrent.futures import wait
    from concurrent.futures.process import BrokenProcessPool

    with _sigint_ignored():
        pings = [pool.submit(_ping) for _ in range(workers)]
    wait(pings)
    for ping in pings:
        if isinstance(ping.exception(), BrokenProcessPool):
            raise SweepError(
                "the sweep's worker processes exit before running anything; a script "
                "that calls mjswarm.experiments.sweep.sweep must keep its top-level code under "
                "if __name__ == '__main__': (they re-import it)"
            )


def _terminate(pool: Any) -> None:
    """Shut ``pool`` down now: cancel queued runs, terminate its workers, reap them."""
    stop = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    if stop is not None:
        with contextlib.suppress(Exception):
            stop()
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5.0)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT for a moment (only possible in the main thread; else a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


class _RayRunner(_Runner):
    """Ray tasks running the sweep's run function, at most ``workers`` in flight.

    Without an address a local Ray is started with ``num_cpus=workers`` and shut down
    at the end; with one, the sweep joins that cluster and uses ``workers`` of its CPUs.
    Tasks are not retried (``max_retries=0``): a task whose worker dies is a row.
    """

    def __init__(
        self,
        address: str | None,
        workers: int,
        task: RunFn,
        setup: Callable[[], None] | None = None,
    ) -> None:
        super().__init__(task, setup)
        self.address = address
        self.workers = workers
        self.backend = "ray" if address is None else f"ray:{address}"

    def run(self, spec: RunSpec, seeds: list[int], collect: OnRow) -> None:
        ray = require_ray()
        started = not ray.is_initialized()
        if started:
            quiet = {"log_to_driver": False, "logging_level": logging.WARNING}
            try:
                if self.address is None:
                    ray.init(
                        num_cpus=self.workers,
                        include_dashboard=False,
                        runtime_env=ray_runtime_env(),
                        **quiet,
                    )
                else:
                    ray.init(address=self.address, **quiet)
            except Exception as exc:  # e.g. no cluster at that address
                where = "a local Ray" if self.address is None else f"Ray at {self.address!r}"
                raise SweepError(f"cannot start {where}: {_error_text(exc)}") from None
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
        spec_ref = ray.put(spec)
        pending = deque(seeds)
        in_flight: dict[Any, int] = {}
        try:
            while pending or in_flight:
                while pending and len(in_flight) < self.workers:
                    seed = pending.popleft()
                    in_flight[remote.remote(self.task, self.setup, spec_ref, seed)] = seed
                done, _ = ray.wait(list(in_flight), num_returns=1)
                for ref in done:
                    seed = in_flight.pop(ref)
                    try:
                        row = ray.get(ref)
                    except Exception as exc:  # the task's worker died, or Ray failed it
                        row = RunRow(seed=seed, ok=False, error=_ray_error(exc))
                    collect(row)
        finally:
            for ref in in_flight:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if started:
                with contextlib.suppress(Exception):
                    ray.shutdown()


_SET_UP: set[Any] = set()  # worker_setup functions a Ray worker process has called


def _ray_task(task: RunFn, setup: Callable[[], None] | None, spec: RunSpec, seed: int) -> RunRow:
    """One Ray task: the worker's setup on its first task, then the run."""
    if setup is not None and setup not in _SET_UP:
        setup()
        _SET_UP.add(setup)
    return _guarded(task, spec, seed)


def _guarded(task: RunFn, spec: RunSpec, seed: int) -> RunRow:
    """``task(spec, seed)``, an exception it raises made that seed's row."""
    try:
        return task(spec, seed)
    except Exception as exc:
        return RunRow(seed=seed, ok=False, error=_error_text(exc))


def require_ray() -> Any:
    """The ``ray`` module; ConfigError saying how to install it when it is missing."""
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "--ray needs Ray, which is not installed: pip install 'mjswarm[ray]'"
        ) from None
    return ray


def _ray_error(exc: BaseException) -> str:
    name = type(exc).__name__
    if "WorkerCrashed" in name or "OutOfMemory" in name:  # same text as a dead pool worker
        return _WORKER_DIED
    return _error_text(exc)


def ray_runtime_env() -> dict[str, Any]:
    """The ``runtime_env`` a local Ray needs for mjswarm's tasks (often none).

    Ray workers start in the driver's working folder and import from there and from
    the installed packages; a checkout used from elsewhere without being installed
    is put on their ``PYTHONPATH``. (A ``runtime_env`` costs about a second at the
    first task, so none is passed when it is not needed.) BLAS threads need nothing:
    Ray sets ``OMP_NUM_THREADS`` to a task's CPUs (1), which OpenBLAS and MKL honour.
    """
    root = Path(__file__).resolve().parents[2]  # the folder that holds the package
    if _installed() or Path.cwd().resolve() == root:
        return {}
    path = os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH")) if p)
    return {"env_vars": {"PYTHONPATH": path}}


def _installed() -> bool:
    from importlib import metadata

    try:
        metadata.distribution("mjswarm")
    except metadata.PackageNotFoundError:
        return False
    return True


# ------------------------------------------------------------------ summary
def summarize(result: SweepResult) -> dict[str, Any]:
    """Aggregate a sweep's rows (JSON-ready; no NaN).

    Rates are fractions of the runs that finished (``ok``): a failed run has no
    metrics. ``collision_rate`` counts runs with at least one collision. The
    clearance percentiles are over the ok runs' ``min_clearance`` [m].
    """
    rows = result.rows
    good = [r for r in rows if r.ok]

    def rate(pred: Callable[[RunRow], bool]) -> float | None:
        return sum(1 for r in good if pred(r)) / len(good) if good else None

    clear = sorted(
        r.min_clearance
        for r in good
        if r.min_clearance is not None and math.isfinite(r.min_clearance)
    )
    walls = [r.wall_time for r in rows]
    return {
        "runs": len(rows),
        "planned": result.planned,
        "ok": len(good),
        "failed": len(rows) - len(good),
        "success_rate": rate(lambda r: bool(r.success)),
        "collision_rate": rate(lambda r: (r.collisions or 0) >= 1),
        "stuck_rate": rate(lambda r: bool(r.stuck)),
        "min_clearance": {
            "min": clear[0] if clear else None,
            "p5": _percentile(clear, 5.0),
            "p50": _percentile(clear, 50.0),
            "p95": _percentile(clear, 95.0),
        },
        "mean_wall_time_per_run": sum(walls) / len(walls) if walls else None,
        "total_wall_time": result.wall_time,
        "runs_per_second": len(rows) / result.wall_time if result.wall_time > 0 else None,
        "workers": result.workers,
        "backend": result.backend,
    }


def _percentile(ordered: Sequence[float], q: float) -> float | None:
    """Linear-interpolation percentile (NumPy's default) of sorted values."""
    if not ordered:
        return None
    pos = (len(ordered) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (pos - lo)


def summary_table(summary: dict[str, Any]) -> str:
    """The summary as a few aligned lines of text."""

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100.0 * v:.1f} %"

    def num(v: float | None, unit: str = "") -> str:
        return "-" if v is None else f"{v:.3g}{unit}"

    c = summary["min_clearance"]
    lines = [
        ("runs", f"{summary['runs']} ({summary['ok']} ok, {summary['failed']} failed)"),
        ("success", pct(summary["success_rate"])),
        ("collision", pct(summary["collision_rate"]) + " of runs with >= 1"),
        ("stuck", pct(summary["stuck_rate"])),
        (
            "clearance",
            f"min {num(c['min'])}  p5 {num(c['p5'])}  p50 {num(c['p50'])}  p95 {num(c['p95'])} m",
        ),
        (
            "wall time",
            f"{num(summary['mean_wall_time_per_run'], ' s')}/run, "
            f"{summary['total_wall_time']:.2f} s total, "
            f"{num(summary['runs_per_second'])} runs/s",
        ),
        ("backend", f"{summary['backend']}, {_plural(summary['workers'], 'worker')}"),
    ]
    return "\n".join(f"{k:<10} {v}" for k, v in lines)


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def write_rows(rows: Sequence[RunRow], path: str | Path) -> None:
    """Write rows as CSV (header :data:`COLUMNS`, sorted by seed), atomically."""
    from mjswarm.io.atomic import atomic_path

    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(COLUMNS))
            writer.writeheader()
            for row in sorted(rows, key=lambda r: r.seed):
                writer.writerow(row.cells())


def write_summary(summary: dict[str, Any], path: str | Path) -> None:
    """Write the summary as indented JSON, atomically."""
    from mjswarm.io.atomic import atomic_path

    text = json.dumps(summary, indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


__all__ = [
    "COLUMNS",
    "RunRow",
    "RunSpec",
    "SweepError",
    "SweepInterrupted",
    "SweepResult",
    "parse_seeds",
    "require_ray",
    "row_from_metrics",
    "run_one",
    "run_tasks",
    "summarize",
    "sweep",
    "write_rows",
]
