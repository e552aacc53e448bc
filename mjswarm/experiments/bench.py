"""The benchmark: registered planners and controllers flown over named world families and seeds.

A *family* here is a benchmark world: a registered world family
(:data:`~mjswarm.world.families.WORLD_FAMILIES`) in its benchmark mission
(:func:`mjswarm.experiments.worlds.world_mission`: a formation south of the band, the target
north of it), either on its own defaults (the family's name) or as one of the named
variants of :data:`BENCH_FAMILIES` (``forest012``, ``wall15``, ``swarm49``...), which set
the world's and the formation's parameters only: no family carries planner settings of its
own, every method flies every family on its defaults.

A *method* is ``PLANNER[:FIELD][@CONTROLLER]``: a registered planner
(:data:`mjswarm.planning.PLANNERS`), optionally the potential field
(:data:`mjswarm.planning.apf.FIELDS`) and the controller
(:data:`mjswarm.control.CONTROLLERS`); ``paper:classic``, ``guided``, ``none:off@baseline``.
A user's planner or controller registered by an imported module (``mjswarm bench --plugin
MODULE``) is a method like the built-in ones.

Every ``(family, seed, method)`` is one case, flown by :func:`run_case` on the backends of
:mod:`mjswarm.experiments.sweep` (:func:`~mjswarm.experiments.sweep.run_tasks`: this process,
the process pool or Ray). A case's row is its :class:`~mjswarm.experiments.sweep.RunRow`
(the sweep's columns) with the family, the method and its parts; :func:`aggregate` makes
one line per family and method, :func:`report_markdown` and :func:`report_html` the report.
"""

from __future__ import annotations

import base64
import copy
import csv
import dataclasses
import functools
import html
import importlib
import importlib.util
import io
import json
import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from mjswarm.errors import ConfigError
from mjswarm.experiments.overrides import Overrides
from mjswarm.experiments.sweep import COLUMNS, RunRow, RunSpec, _cell, row_from_metrics
from mjswarm.experiments.worlds import BAND_X, BAND_Y

__all__ = [
    "BENCH_COLUMNS",
    "CLOSED",
    "BENCH_FAMILIES",
    "DEFAULT_METHODS",
    "DIFFICULTY_COLUMNS",
    "FAIL_TIME",
    "BenchFamily",
    "Case",
    "Method",
    "aggregate",
    "bench",
    "bench_mission",
    "family_names",
    "final_leader",
    "import_plugins",
    "parse_method",
    "read_rows",
    "report_html",
    "report_markdown",
    "run_case",
    "world_difficulty",
    "write_csv",
]


@dataclass(frozen=True)
class BenchFamily:
    """A named benchmark world: a registered world family and its benchmark-mission options.

    Attributes:
        world: the world family's name (:data:`~mjswarm.world.families.WORLD_FAMILIES`).
        options: :func:`~mjswarm.experiments.worlds.world_mission`'s options: the family's
            parameters and the formation's (``drones``, ``shape``, ``speed``, ``duration``).
        note: what the variant is, one line.
        mission: top-level mission sections set over the benchmark mission (``network``:
            a drone failing mid-flight).
    """

    world: str
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    note: str = ""
    mission: Mapping[str, Any] = dataclasses.field(default_factory=dict)


#: The options every benchmark world of a band is flown with: closed at its sides by walls
#: longer than the arena (:func:`~mjswarm.experiments.worlds.world_mission`), so that a
#: result measures flight through the clutter, not round it.
CLOSED: Mapping[str, Any] = MappingProxyType({"closed": True})

#: When the drone of the failure families fails [s]: the formation is in the band then.
FAIL_TIME = 10.0


def _failing(drone: int) -> Mapping[str, Any]:
    """The ``network`` section in which ``drone`` fails at :data:`FAIL_TIME` and falls."""
    event = {"time": FAIL_TIME, "drone": drone, "kind": "fail", "falls": True}
    return MappingProxyType({"network": {"events": [event]}})


#: [m^2] the benchmark band's area (30 m x 50 m): a forest's trunks are its density times it
BAND_AREA = (BAND_X[1] - BAND_X[0]) * (BAND_Y[1] - BAND_Y[0])


def _forest(density: float, drones: int, shape: str, speed: float) -> BenchFamily:
    """A rung of the forest ladder: ``density`` [1/m^2] full-height trunks, closed, 120 s."""
    options = {**CLOSED, "trunks": round(density * BAND_AREA), "drones": drones,
               "shape": shape, "speed": speed, "duration": 120.0}  # fmt: skip
    who = f"{drones}-drone {shape}" if shape == "hexagon" else f"{drones} drones"
    return BenchFamily("forest", options, f"{density:.2f} trunks/m^2, {who} at {speed:g} m/s")


#: The named variants (the targets of the guided planner's benchmark); every registered
#: world family's own name is a benchmark family too, on its defaults, closed. The swaps
#: cross no band and are not closed.
BENCH_FAMILIES: dict[str, BenchFamily] = {
    "forest012": _forest(0.12, 7, "hexagon", 1.5),
    "forest015": _forest(0.15, 10, "square", 2.0),
    "forest020": _forest(0.20, 7, "hexagon", 1.5),
    "forest020_10": _forest(0.20, 10, "square", 2.0),
    "spheres20": BenchFamily("spheres", {**CLOSED, "count": 20}, "20 static spheres"),
    "spheres40": BenchFamily("spheres", {**CLOSED, "count": 40}, "40 static spheres"),
    "spheres60": BenchFamily("spheres", {**CLOSED, "count": 60}, "60 static spheres"),
    "moving20": BenchFamily("spheres", {**CLOSED, "count": 20, "moving": True},
                            "20 moving spheres"),
    "moving40": BenchFamily("spheres", {**CLOSED, "count": 40, "moving": True},
                            "40 moving spheres"),
    "city": BenchFamily("city", {**CLOSED}, "box buildings on a grid of streets"),
    "wall15": BenchFamily("wall", {**CLOSED, "gap": 1.5}, "a wall with one 1.5 m gap"),
    "wall15_hex": BenchFamily("wall", {**CLOSED, "gap": 1.5, "drones": 7, "shape": "hexagon"},
                              "the wall of wall15, a 7-drone hexagon"),
    "spheres20_fail": BenchFamily("spheres", {**CLOSED, "count": 20},
                                  "spheres20, follower 1 failing at 10 s (it falls)",
                                  _failing(1)),
    "spheres20_leader_fail": BenchFamily("spheres", {**CLOSED, "count": 20},
                                         "spheres20, the leader failing at 10 s (it falls)",
                                         _failing(0)),
    "swarm25": BenchFamily("spheres", {**CLOSED, "count": 20, "drones": 25, "shape": "square"},
                           "25 drones through 20 spheres"),
    "swarm49": BenchFamily("spheres", {**CLOSED, "count": 20, "drones": 49, "shape": "square"},
                           "49 drones through 20 spheres"),
    "swarm100": BenchFamily("spheres", {**CLOSED, "count": 20, "drones": 100,
                                        "shape": "square", "duration": 120.0},
                            "100 drones through 20 spheres"),
    "doorway": BenchFamily("doorway", {**CLOSED}, "a closed wall with one 2 m x 6 m door"),
    "swap8": BenchFamily("swap", {"drones": 8, "static": 0},
                         "antipodal swap of 8 drones on a 10 m circle, bare"),
    "swap10": BenchFamily("swap", {"drones": 10, "static": 0}, "antipodal swap of 10 drones, bare"),
    "swap32": BenchFamily("swap", {"drones": 32, "static": 0}, "antipodal swap of 32 drones, bare"),
    "swap32_cluttered": BenchFamily("swap", {"drones": 32, "static": 25, "moving": 25},
                                    "32 drones swap among 25 static and 25 moving spheres"),
}  # fmt: skip

#: The methods flown when none are named: the paper's two fields, the guided planner and
#: the counterfactual without avoidance.
DEFAULT_METHODS: tuple[str, ...] = ("paper:classic", "paper:improved", "guided", "none:off")

#: The world's difficulty in a row (:func:`world_difficulty`; None where not measured).
DIFFICULTY_COLUMNS: tuple[str, ...] = (
    "bottleneck",
    "need",
    "passable",
    "mean_distance",
    "tortuosity",
)

#: Columns of a benchmark row, in order: the case, the sweep's (``seed`` the world's), the
#: world's difficulty.
BENCH_COLUMNS: tuple[str, ...] = (
    "family",
    "method",
    "planner",
    "apf",
    "controller",
    *COLUMNS,
    *DIFFICULTY_COLUMNS,
)


def family_names() -> tuple[str, ...]:
    """Every benchmark family: the named variants, then each registered world family."""
    from mjswarm.world.families import WORLD_FAMILIES

    return (*BENCH_FAMILIES, *(n for n in WORLD_FAMILIES.names() if n not in BENCH_FAMILIES))


def bench_family(name: str) -> BenchFamily:
    """The family ``name``: a variant of :data:`BENCH_FAMILIES` or a world family's defaults.

    Raises:
        ConfigError: no such family (the message lists them).
    """
    from mjswarm.world.families import WORLD_FAMILIES

    if name in BENCH_FAMILIES:
        return BENCH_FAMILIES[name]
    if name in WORLD_FAMILIES:
        return BenchFamily(name, dict(CLOSED), "the world family on its defaults, closed")
    raise ConfigError(f"unknown bench family {name!r}; valid: {', '.join(family_names())}")


def bench_mission(family: str, seed: int) -> dict[str, Any]:
    """The mission mapping of ``family`` drawn from ``seed`` (same seed, same world)."""
    from mjswarm.experiments.worlds import world_mission

    fam = bench_family(family)
    mission = world_mission(fam.world, seed, **dict(fam.options))
    mission.update(copy.deepcopy(dict(fam.mission)))
    return mission


@dataclass(frozen=True)
class Method:
    """A planner, optionally with its field and controller (None: the mission's)."""

    planner: str
    apf: str | None = None
    controller: str | None = None

    @property
    def label(self) -> str:
        """``PLANNER[:FIELD][@CONTROLLER]``."""
        return (
            self.planner
            + (f":{self.apf}" if self.apf else "")
            + (f"@{self.controller}" if self.controller else "")
        )


def parse_method(text: str) -> Method:
    """A :class:`Method` from ``PLANNER[:FIELD][@CONTROLLER]``, its names checked against the
    registries (import plug-ins first).

    Raises:
        ConfigError: bad syntax or a name that is not registered (listing the valid ones).
    """
    from mjswarm.control import CONTROLLERS
    from mjswarm.planning import PLANNERS
    from mjswarm.planning.apf import FIELDS

    head, _, controller = text.strip().partition("@")
    planner, _, apf = head.partition(":")
    if not planner or ":" in apf or "@" in controller:
        raise ConfigError(f"method {text!r}: expected PLANNER[:FIELD][@CONTROLLER]")
    if planner not in PLANNERS:
        raise ConfigError(
            f"method {text!r}: unknown planner {planner!r}; valid: {', '.join(PLANNERS.names())}"
        )
    if apf and apf not in FIELDS:
        raise ConfigError(f"method {text!r}: unknown field {apf!r}; valid: {', '.join(FIELDS)}")
    if controller and controller not in CONTROLLERS:
        raise ConfigError(
            f"method {text!r}: unknown controller {controller!r}; valid: "
            f"{', '.join(CONTROLLERS.names())}"
        )
    return Method(planner, apf or None, controller or None)


# ----------------------------------------------------------------- plug-ins
def import_plugins(modules: Sequence[str]) -> None:
    """Import each plug-in (a module name, or a ``.py`` file), which registers its parts.

    A file is imported once per process (again: nothing happens), under the name
    ``mjswarm_plugin_<stem>``; pool and Ray workers call this before their first case.

    Raises:
        ConfigError: a module that cannot be found or fails to import (one line).
    """
    for name in modules:
        path = Path(name)
        try:
            if path.suffix == ".py" or path.exists():
                if not path.is_file():
                    raise ConfigError(f"--plugin {name}: no such file")
                _import_file(path.resolve())
            else:
                importlib.import_module(name)
        except ConfigError as exc:
            if str(exc).startswith("--plugin"):
                raise
            raise ConfigError(f"--plugin {name}: {exc}") from None
        except ModuleNotFoundError as exc:
            raise ConfigError(f"--plugin {name}: no such module ({exc})") from None
        except Exception as exc:
            raise ConfigError(
                f"--plugin {name}: import failed: {type(exc).__name__}: {exc}"
            ) from None


def _import_file(path: Path) -> None:
    module_name = f"mjswarm_plugin_{path.stem}"
    loaded = sys.modules.get(module_name)
    if loaded is not None and getattr(loaded, "__file__", None) == str(path):
        return
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise ConfigError(f"--plugin {path}: not a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[module_name]
        raise


# -------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """One flight: a family's world drawn from ``seed``, flown by ``method``."""

    family: str
    seed: int
    method: Method

    @property
    def key(self) -> tuple[str, int, str]:
        """What identifies the case in a row file: ``(family, seed, method label)``."""
        return (self.family, self.seed, self.method.label)


def run_case(spec: RunSpec, index: int, *, cases: Sequence[Case]) -> RunRow:
    """Fly ``cases[index]`` with ``spec``'s overrides and duration; its row's seed is ``index``.

    The function every backend runs (a ``functools.partial`` of it, by name); an exception
    is the case's row (``ok=False``), as for any sweep.
    """
    import time

    from mjswarm.experiments.overrides import apply_overrides
    from mjswarm.experiments.runs import fly_metrics
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict

    case = cases[index]
    mission = mission_from_dict(bench_mission(case.family, case.seed), origin=case.family)
    scene = apply_overrides(
        build_scene(mission),
        spec.overrides.merged(
            seed=case.seed,
            planner=case.method.planner,
            apf=case.method.apf,
            controller=case.method.controller,
        ),
    )
    t0 = time.perf_counter()
    metrics = fly_metrics(scene, duration=spec.duration)
    flown = spec.duration or scene.mission.timing.duration
    failed = _failures(scene.mission, flown)
    if failed:
        from mjswarm.io.metrics import survivors_verdict

        leader = final_leader(scene.mission, flown)
        metrics["failure_reasons"] = survivors_verdict(metrics, failed, leader=leader)
        metrics["success"] = not metrics["failure_reasons"]
    return row_from_metrics(index, metrics, time.perf_counter() - t0)


def final_leader(mission: Any, duration: float) -> str:
    """The name of the drone that leads at ``duration`` [s]: the mission's leader, or the
    one elected in its place (``leader_loss.policy: elect``,
    :class:`~mjswarm.io.metrics.Leadership`) once the followers noticed the failure
    (``leader_loss.timeout`` after it), whose target the verdict then judges."""
    from mjswarm.io.metrics import Leadership

    lead = Leadership.of(mission)
    leader = lead.leader
    for failed_at, new in lead.elections:  # elected once the followers noticed, timeout on
        if duration >= failed_at + mission.network.leader_loss.timeout:
            leader = new
    return str(mission.drones.names[leader])


def _failures(mission: Any, duration: float) -> dict[str, float]:
    """The drones that fail in flight (``network.events``, ``kind: fail``) within
    ``duration`` [s]: name -> time [s]."""
    names = mission.drones.names
    return {
        names[e.drone]: float(e.time)
        for e in mission.network.events
        if e.kind == "fail" and e.time <= duration
    }


@functools.lru_cache(maxsize=256)
def world_difficulty(family: str, seed: int) -> dict[str, Any]:
    """The difficulty columns of ``family``'s world of ``seed``
    (:func:`mjswarm.world.difficulty.mission_difficulty` in the band's strip, for the
    family's own airframe and safety margin; each None where the world is not measured:
    a swap, moving obstacles, a shape without an exact section)."""
    from mjswarm.scene.mission import mission_from_dict
    from mjswarm.world.difficulty import mission_difficulty

    none = dict.fromkeys(DIFFICULTY_COLUMNS)
    if bench_family(family).world == "swap":
        return none
    mission = mission_from_dict(bench_mission(family, seed), origin=family)
    try:
        d = mission_difficulty(mission, BAND_X)
    except ConfigError:
        return none
    return {
        "bottleneck": d.bottleneck,
        "need": d.need,
        "passable": d.passable,
        "mean_distance": d.mean_clearance,
        "tortuosity": _finite(d.tortuosity),
    }


def _case_row(case: Case, row: RunRow) -> dict[str, Any]:
    values = dataclasses.asdict(row)
    values["seed"] = case.seed
    return {
        "family": case.family,
        "method": case.method.label,
        "planner": case.method.planner,
        "apf": case.method.apf,
        "controller": case.method.controller,
        **{k: _finite(values[k]) for k in COLUMNS},
        **world_difficulty(case.family, case.seed),
    }


def _finite(value: Any) -> Any:
    """``value``, a float that is not finite as None (JSON has no NaN)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def read_rows(
    path: str | Path, *, keys: tuple[str, ...] = ("family", "seed", "method")
) -> list[dict[str, Any]]:
    """The rows of a benchmark's JSON-lines file (a torn last line, from a stop, is dropped).

    ``keys``: what every row must hold (a benchmark row's by default).

    Raises:
        ConfigError: a line that is not such a row.
    """
    rows = []
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):  # the run was stopped while writing it
                break
            raise ConfigError(f"{path}:{n}: not a JSON line") from None
        if not isinstance(row, dict) or not set(keys) <= row.keys():
            raise ConfigError(f"{path}:{n}: not a benchmark row ({', '.join(keys)})")
        rows.append(row)
    return rows


def bench(
    families: Sequence[str],
    seeds: Sequence[int],
    methods: Sequence[str],
    *,
    rows_path: str | Path,
    resume: bool = False,
    overrides: Overrides | None = None,
    duration: float | None = None,
    workers: int = 1,
    use_ray: bool = False,
    ray_address: str | None = None,
    plugins: Sequence[str] = (),
    on_row: Callable[[dict[str, Any]], None] | None = None,
    worker_setup: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """Fly every ``(family, seed, method)`` not yet in ``rows_path`` and return all its rows.

    Each row is appended to ``rows_path`` (one JSON object a line) as its run ends, so an
    interrupted benchmark keeps what it finished and ``resume`` flies only the rest.

    Args:
        families: benchmark family names (:func:`family_names`).
        seeds: the worlds' seeds, the same for every family.
        methods: ``PLANNER[:FIELD][@CONTROLLER]`` texts (:func:`parse_method`).
        rows_path: the JSON-lines file of rows.
        resume: keep the rows already in ``rows_path`` and fly only the missing cases
            (else the file must not hold rows yet).
        overrides: every case's overrides (the method's planner, field and controller
            win); its ``world`` is refused (the families are the worlds).
        duration: seconds per flight (None: the family's mission's).
        workers, use_ray, ray_address: the backend (:func:`~mjswarm.experiments.sweep.sweep`).
        plugins: modules or ``.py`` files to import here and in every worker first.
        on_row: called with each new row.
        worker_setup: called once in each worker before the plug-ins are imported.

    Raises:
        ConfigError: an unknown family, method or plug-in, a ``world`` override, or a row
            file that holds rows without ``resume``.
        SweepInterrupted: on Ctrl-C (the rows finished are in ``rows_path``).
    """
    from mjswarm.experiments.sweep import run_tasks

    import_plugins(plugins)
    ov = overrides or Overrides()
    if ov.world is not None:
        raise ConfigError("bench: --world is not taken: the families are the worlds")
    for name in families:
        bench_family(name)
    parsed = [parse_method(m) for m in methods]
    if len({m.label for m in parsed}) != len(parsed):
        raise ConfigError("bench: a method is named twice")
    if len(set(families)) != len(families):
        raise ConfigError("bench: a family is named twice")
    path = Path(rows_path)
    old: list[dict[str, Any]] = []
    if path.exists() and path.stat().st_size:
        if not resume:
            raise ConfigError(f"{path} holds rows already: --resume to go on, or remove it")
        old = read_rows(path)
    done = {(r["family"], int(r["seed"]), r["method"]) for r in old}
    cases = tuple(
        c
        for c in (Case(f, int(s), m) for f in families for s in seeds for m in parsed)
        if c.key not in done
    )
    new: list[dict[str, Any]] = []
    path.parent.mkdir(parents=True, exist_ok=True)
    path.touch()

    def collect(row: RunRow) -> None:
        out = _case_row(cases[row.seed], row)
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(out, allow_nan=False) + "\n")
        new.append(out)
        if on_row is not None:
            on_row(out)

    setup = worker_setup
    if plugins:
        setup = functools.partial(_worker_setup, worker_setup, tuple(plugins))
    if cases:
        run_tasks(
            RunSpec(scene="", duration=duration, overrides=ov),
            range(len(cases)),
            run=functools.partial(run_case, cases=cases),
            workers=workers,
            use_ray=use_ray,
            ray_address=ray_address,
            on_row=collect,
            worker_setup=setup,
        )
    return [*old, *new]


def _worker_setup(setup: Callable[[], None] | None, plugins: tuple[str, ...]) -> None:
    if setup is not None:
        setup()
    import_plugins(plugins)


# ------------------------------------------------------------------- report
@dataclass(frozen=True)
class Line:
    """One family and method over its seeds.

    Attributes:
        runs: rows; ``ok``: of them flown to the end (the rest failed to build or fly).
        success: runs the mission's verdict calls a success.
        collided: runs with at least one collision.
        stuck: runs that made no progress at the end.
        clearance_min, clearance_median: of the ok runs' least clearance [m] (None: none).
        wall_time: mean wall time of a run [s].
        bottleneck_min, bottleneck_median: of the runs' worlds' bottleneck [m] (None:
            none measured).
        measured, passable: runs whose world was measured, and of them those with a way
            the drone fits through.
        tortuosity_median: of the measured worlds with a way (None: none).
    """

    family: str
    method: str
    runs: int
    ok: int
    success: int
    collided: int
    stuck: int
    clearance_min: float | None
    clearance_median: float | None
    wall_time: float
    bottleneck_min: float | None = None
    bottleneck_median: float | None = None
    measured: int = 0
    passable: int = 0
    tortuosity_median: float | None = None


def aggregate(rows: Iterable[Mapping[str, Any]]) -> list[Line]:
    """One :class:`Line` per family and method, in the order they first appear."""
    import numpy as np

    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["family"], r["method"]), []).append(r)
    lines = []
    for (family, method), sel in groups.items():
        ok = [r for r in sel if r["ok"]]
        clear = [
            float(r["min_clearance"])
            for r in ok
            if r.get("min_clearance") is not None and math.isfinite(r["min_clearance"])
        ]
        measured = [r for r in sel if r.get("bottleneck") is not None]
        neck = [float(r["bottleneck"]) for r in measured]
        tort = [float(r["tortuosity"]) for r in measured if r.get("tortuosity") is not None]
        lines.append(
            Line(
                family=family,
                method=method,
                runs=len(sel),
                ok=len(ok),
                success=sum(bool(r["success"]) for r in ok),
                collided=sum((r.get("collisions") or 0) >= 1 for r in ok),
                stuck=sum(bool(r.get("stuck")) for r in ok),
                clearance_min=min(clear) if clear else None,
                clearance_median=float(np.median(clear)) if clear else None,
                wall_time=float(np.mean([r["wall_time"] for r in sel])),
                bottleneck_min=min(neck) if neck else None,
                bottleneck_median=float(np.median(neck)) if neck else None,
                measured=len(measured),
                passable=sum(bool(r["passable"]) for r in measured),
                tortuosity_median=float(np.median(tort)) if tort else None,
            )
        )
    return lines


_HEAD = ("method", "runs", "failed", "success", "collided", "stuck", "min clear [m]",
         "median clear [m]", "wall [s]", "bottleneck min / median [m]", "passable",
         "tortuosity")  # fmt: skip


def _cells(line: Line) -> tuple[str, ...]:
    def metres(v: float | None) -> str:
        return "-" if v is None else f"{v:.3f}"

    return (
        line.method,
        str(line.runs),
        str(line.runs - line.ok),
        f"{line.success}/{line.ok}",
        f"{line.collided}/{line.ok}",
        f"{line.stuck}/{line.ok}",
        metres(line.clearance_min),
        metres(line.clearance_median),
        f"{line.wall_time:.2f}",
        "-"
        if line.bottleneck_min is None
        else f"{line.bottleneck_min:.2f} / {line.bottleneck_median:.2f}",
        f"{line.passable}/{line.measured}" if line.measured else "-",
        "-" if line.tortuosity_median is None else f"{line.tortuosity_median:.3f}",
    )


def _by_family(lines: Sequence[Line]) -> dict[str, list[Line]]:
    out: dict[str, list[Line]] = {}
    for line in lines:
        out.setdefault(line.family, []).append(line)
    return out


def _family_note(name: str) -> str:
    try:
        return bench_family(name).note
    except ConfigError:
        return ""


def report_markdown(rows: Sequence[Mapping[str, Any]], *, title: str = "Benchmark") -> str:
    """The report: per family, one table line per method (success, collided and stuck as
    runs out of the runs flown; clearance over them)."""
    lines = aggregate(rows)
    out = [f"# {title}", "", f"{len(rows)} runs.", ""]
    for family, sel in _by_family(lines).items():
        note = _family_note(family)
        out += [f"## {family}", ""] + ([note, ""] if note else [])
        out.append("| " + " | ".join(_HEAD) + " |")
        out.append("|" + "|".join("---" for _ in _HEAD) + "|")
        out += ["| " + " | ".join(_cells(line)) + " |" for line in sel]
        out.append("")
    return "\n".join(out)


def _figure(lines: Sequence[Line], value: Callable[[Line], float | None], ylabel: str) -> str:
    """A bar chart of ``value`` per family (groups) and method (bars), as base64 PNG."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    families = list(_by_family(lines))
    methods = list(dict.fromkeys(line.method for line in lines))
    fig = Figure(figsize=(max(4.0, 1.2 * len(families) * max(1, len(methods)) / 2), 3.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    width = 0.8 / max(1, len(methods))
    at = {(ln.family, ln.method): ln for ln in lines}
    for k, method in enumerate(methods):
        ys = []
        for fam in families:
            ln = at.get((fam, method))
            v = value(ln) if ln is not None else None
            ys.append(np.nan if v is None else v)
        ax.bar(np.arange(len(families)) + (k - (len(methods) - 1) / 2) * width, ys, width,
               label=method)  # fmt: skip
    ax.set_xticks(np.arange(len(families)), families)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize="small")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def report_html(rows: Sequence[Mapping[str, Any]], *, title: str = "Benchmark") -> str:
    """The report as one HTML page: the tables of :func:`report_markdown` and two plots
    (success rate and median least clearance per family and method)."""
    lines = aggregate(rows)
    success = _figure(lines, lambda ln: ln.success / ln.ok if ln.ok else None, "success rate")
    clear = _figure(lines, lambda ln: ln.clearance_median, "median least clearance [m]")
    esc = html.escape
    parts = [
        "<!DOCTYPE html>",
        f"<html><head><meta charset='utf-8'><title>{esc(title)}</title>",
        "<style>table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}"
        "</style></head><body>",
        f"<h1>{esc(title)}</h1><p>{len(rows)} runs.</p>",
        f"<img alt='success rate' src='data:image/png;base64,{success}'>",
        f"<img alt='clearance' src='data:image/png;base64,{clear}'>",
    ]
    for family, sel in _by_family(lines).items():
        parts.append(f"<h2>{esc(family)}</h2><p>{esc(_family_note(family))}</p><table>")
        parts.append("<tr>" + "".join(f"<th>{esc(h)}</th>" for h in _HEAD) + "</tr>")
        for line in sel:
            parts.append("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in _cells(line)) + "</tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_csv(rows: Sequence[Mapping[str, Any]], path: str | Path) -> None:
    """Write rows as CSV (header :data:`BENCH_COLUMNS`), atomically."""
    from mjswarm.io.atomic import atomic_path

    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(BENCH_COLUMNS), extrasaction="ignore")
            writer.writeheader()
            for row in rows:
                writer.writerow({k: _cell(row.get(k)) for k in BENCH_COLUMNS})


def write_text(text: str, path: str | Path) -> None:
    """Write ``text`` to ``path`` atomically."""
    from mjswarm.io.atomic import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
