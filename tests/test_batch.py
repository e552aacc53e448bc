"""Batched worlds (:mod:`mjswarm.sim.batch`, ``mjswarm sweep --batch K``).

Each world of a batch must fly its single run: the recordings are compared array for
array, bit for bit, against the same worlds flown alone. Flights are short (1-2 s).
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from mjswarm.control.filter import apply_constraints
from mjswarm.errors import ConfigError
from mjswarm.experiments.overrides import Overrides
from mjswarm.experiments.runs import prepare
from mjswarm.experiments.sweep import RunSpec, run_batch, run_one
from mjswarm.io.record import Recorder
from mjswarm.scene.builder import Scene
from mjswarm.sim.batch import Batch, _stack_refs, batchable
from mjswarm.sim.simulation import DivergedError, Simulation
from mjswarm.state import AccelerationConstraints, Reference
from mjswarm.vehicle.forces import ForceContext, SubstepState

REPO = Path(__file__).resolve().parent.parent
HEXAGON = REPO / "scenes" / "hexagon_dynamic.xml"


def _single(prep: Scene, seconds: float, forces: tuple[object, ...] = ()) -> dict[str, np.ndarray]:
    sim = Simulation(prep, forces=forces)  # type: ignore[arg-type]
    rec = Recorder.for_scene(prep, duration=seconds)
    sim.run(seconds, [rec])
    return rec.recording().arrays


def _assert_same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if key == "meta":
            continue
        x, y = np.asarray(a[key]), np.asarray(b[key])
        assert x.shape == y.shape, key
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), key
        else:
            assert np.array_equal(x, y), key


def test_batched_worlds_record_their_single_runs_bit_for_bit() -> None:
    seconds = 1.5
    preps = [prepare(HEXAGON, seed=s, perturb=0.5) for s in range(3)]
    alone = [_single(p, seconds) for p in preps]
    sims = [Simulation(p) for p in preps]
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    batch = Batch(sims)
    assert batch._joint is not None  # the three paper planners in one compiled call
    batch.run(seconds, [[r] for r in recs])
    for one, rec in zip(alone, recs, strict=True):
        _assert_same(one, rec.recording().arrays)
    # the worlds really differ (else the comparison would prove little)
    assert not np.array_equal(alone[0]["pos"], alone[1]["pos"])


def test_worlds_on_a_path_plan_in_one_call_as_alone() -> None:
    """The leader on a path (its heading turning: the slots' offsets change), three seeds
    of other perturbations, stepped then run: each world's arrays are its single run's."""
    scene = REPO / "scenes" / "formation_s_path.xml"
    seconds = 1.0
    preps = [prepare(scene, seed=s, perturb=p) for s, p in ((0, 0.3), (4, 0.8), (9, 1.2))]
    alone = []
    for prep in preps:
        sim = Simulation(prep)
        for _ in range(3):
            sim.step()
        rec = Recorder.for_scene(prep, duration=seconds)
        sim.run(seconds, [rec])
        alone.append((rec.recording().arrays, sim.planner.ref_pos.copy()))
    sims = [Simulation(p) for p in preps]
    batch = Batch(sims)
    assert batch._joint is not None
    for _ in range(3):
        batch.step()
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    batch.run(seconds, [[r] for r in recs])
    for (one, ref_pos), rec, sim in zip(alone, recs, sims, strict=True):
        _assert_same(one, rec.recording().arrays)
        # each planner's own memory is its row of the joint arrays, where the run left it
        np.testing.assert_array_equal(sim.planner.ref_pos, ref_pos)
    assert not np.array_equal(alone[0][0]["pos"], alone[2][0]["pos"])


def test_guided_worlds_with_the_safety_filter_batch_bit_for_bit(tiny_yaml: Path) -> None:
    seconds = 1.0
    preps = [
        prepare(tiny_yaml, seed=s, perturb=1.0, planner="guided", controller="mpc")
        for s in range(2)
    ]
    assert all(p.mission.safety.active(p.mission.planner) for p in preps)
    alone = [_single(p, seconds) for p in preps]
    sims = [Simulation(p) for p in preps]
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    Batch(sims).run(seconds, [[r] for r in recs])
    for one, rec in zip(alone, recs, strict=True):
        _assert_same(one, rec.recording().arrays)


def test_worlds_with_rotor_dynamics_aero_and_sensors_batch_bit_for_bit() -> None:
    """Motors, the aerodynamic forces and the sensors' estimate fly the same in a batch."""
    from mjswarm.vehicle.physics import physics_settings

    seconds = 0.6
    physics = physics_settings("realistic", sensors={"enabled": True})
    preps = []
    for s in range(2):
        prep = prepare(HEXAGON, seed=s, perturb=0.5)
        preps.append(
            dataclasses.replace(prep, mission=dataclasses.replace(prep.mission, physics=physics))
        )
    sims = [Simulation(p) for p in preps]
    assert all(s.motors is not None and s.onboard is not None and s.forces for s in sims)
    alone = [_single(p, seconds) for p in preps]
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    Batch(sims).run(seconds, [[r] for r in recs])
    for one, rec in zip(alone, recs, strict=True):
        arrays = rec.recording().arrays
        assert "rotor_speed_actual" in arrays and "est_pos" in arrays
        _assert_same(one, arrays)
    assert not np.array_equal(alone[0]["est_pos"], alone[1]["est_pos"])


def test_worlds_in_realistic_physics_batch_bit_for_bit() -> None:
    """Without sensors the aerodynamics run inside the compiled substeps: the same there."""
    seconds = 0.6
    preps = [prepare(HEXAGON, seed=s, perturb=0.5, physics="realistic") for s in range(2)]
    sims = [Simulation(p) for p in preps]
    assert all(s._air is not None and s.onboard is None and s._compiled for s in sims)
    alone = [_single(p, seconds) for p in preps]
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    Batch(sims).run(seconds, [[r] for r in recs])
    for one, rec in zip(alone, recs, strict=True):
        _assert_same(one, rec.recording().arrays)
    assert not np.array_equal(alone[0]["pos"], alone[1]["pos"])


def test_padded_constraints_act_as_each_worlds_own() -> None:
    """The stacked constraints of worlds with different widths (and none) change nothing."""
    rng = np.random.default_rng(3)
    n = 4

    def cons(width: int) -> AccelerationConstraints:
        normals = rng.normal(size=(n, width, 3))
        normals /= np.linalg.norm(normals, axis=2, keepdims=True)
        bounds = rng.uniform(-2.0, 2.0, size=(n, width))
        bounds[:, -1] = -np.inf  # a padding row of the world's own
        return AccelerationConstraints(normals=normals, bounds=bounds, limit=np.full(n, 8.0))

    per_world = [cons(2), None, cons(5)]
    refs = [
        dataclasses.replace(Reference.hold(np.zeros((n, 3)), np.zeros(n)), constraints=c)
        for c in per_world
    ]
    acc = rng.normal(scale=4.0, size=(3 * n, 3))
    stacked = _stack_refs(refs, n).constraints
    assert stacked is not None
    together = apply_constraints(acc, stacked)
    for k, c in enumerate(per_world):
        rows = slice(k * n, (k + 1) * n)
        alone = acc[rows] if c is None else apply_constraints(acc[rows], c)
        assert np.array_equal(together[rows], alone)
    # the constraints did act on the constrained worlds
    assert not np.array_equal(together[:n], acc[:n])


@dataclasses.dataclass
class _BlowUp:
    """A force that turns NaN at ``after`` seconds: the world diverges."""

    after: float
    _n: int = 0

    def reset(self, context: ForceContext) -> None:
        self._n = context.n

    def __call__(self, state: SubstepState) -> tuple[np.ndarray, np.ndarray]:
        value = np.nan if state.time >= self.after else 0.0
        return np.full((self._n, 3), value), np.zeros((self._n, 3))


def test_a_diverging_world_leaves_the_batch_and_the_others_fly_on() -> None:
    seconds = 1.0
    preps = [prepare(HEXAGON, seed=s, perturb=0.5) for s in range(3)]
    alone = [_single(preps[0], seconds), _single(preps[2], seconds)]
    sims = [Simulation(preps[0]), Simulation(preps[1], forces=[_BlowUp(0.3)]), Simulation(preps[2])]
    recs = [Recorder.for_scene(p, duration=seconds) for p in preps]
    batch = Batch(sims)
    batch.run(seconds, [[r] for r in recs])
    assert isinstance(batch.errors[1], DivergedError)
    assert batch.errors[0] is None and batch.errors[2] is None
    assert sims[1].time < 0.5 * seconds  # it stopped where it diverged
    _assert_same(alone[0], recs[0].recording().arrays)
    _assert_same(alone[1], recs[2].recording().arrays)


def test_each_world_stops_on_its_own() -> None:
    preps = [prepare(HEXAGON, seed=s, perturb=0.5) for s in range(2)]
    alone = _single(preps[1], 1.0)
    sims = [Simulation(p) for p in preps]
    recs = [Recorder.for_scene(p, duration=1.0) for p in preps]
    Batch(sims).run(1.0, [[r] for r in recs], stop=lambda k, view: k == 0 and view.time >= 0.25)
    assert sims[0].tick_count == 25 and sims[1].tick_count == 100
    _assert_same(alone, recs[1].recording().arrays)


def test_worlds_of_different_shapes_are_refused(tiny_yaml: Path) -> None:
    hexagon, tiny = prepare(HEXAGON), prepare(tiny_yaml, controller="mpc")
    why = batchable([Simulation(hexagon), Simulation(tiny)])
    assert why is not None and "drones" in why
    baseline = prepare(HEXAGON, controller="baseline")
    with pytest.raises(ConfigError, match="controller settings"):
        Batch([Simulation(hexagon), Simulation(baseline)])
    with pytest.raises(ConfigError, match="at least one world"):
        Batch([])


def test_a_single_run_is_a_batch_of_one() -> None:
    """``Batch([sim])`` flies the world's own controller and mixer: its run is the single run."""
    prep = prepare(HEXAGON, seed=1, perturb=0.5)
    alone = _single(prep, 0.5)
    sim = Simulation(prep)
    batch = Batch([sim])
    assert batch.controller is sim.controller and batch.mixer is sim.mixer
    rec = Recorder.for_scene(prep, duration=0.5)
    batch.run(0.5, [[rec]])
    _assert_same(alone, rec.recording().arrays)


def test_a_run_goes_on_from_the_ticks_stepped_before_it() -> None:
    """``step()`` then ``run()`` flies on where the world stands (no controller reset)."""
    prep = prepare(HEXAGON, seed=2, perturb=0.5)
    straight = Simulation(prep)
    straight.run(0.6)
    split = Simulation(prep)
    for _ in range(23):
        split.step()
    split.run(0.37)
    assert split.tick_count == straight.tick_count == 60
    for key in ("pos", "quat", "vel", "omega"):
        a, b = getattr(straight.drone_state(), key), getattr(split.drone_state(), key)
        assert np.array_equal(a, b), key
    assert np.array_equal(straight.rotor_speed, split.rotor_speed)


@dataclasses.dataclass
class _Closes:
    """A hook that notes its ticks and how it was closed."""

    ticks: int = 0
    ok: bool | None = None

    def start(self, view: object) -> None:
        del view

    def after_tick(self, view: object) -> None:
        del view
        self.ticks += 1

    def close(self, view: object, ok: bool) -> None:
        del view
        self.ok = ok


def test_a_diverging_single_run_raises_after_closing_its_hooks() -> None:
    prep = prepare(HEXAGON)
    sim = Simulation(prep, forces=[_BlowUp(0.3)])  # type: ignore[list-item]
    hook = _Closes()
    with pytest.raises(DivergedError, match="diverged in the tick starting at t = 0.3"):
        sim.run(1.0, [hook])  # type: ignore[list-item]
    assert hook.ok is False and 29 <= hook.ticks <= 31
    done = _Closes()
    Simulation(prep).run(0.2, [done], stop=lambda view: view.time >= 0.1)  # type: ignore[list-item]
    assert done.ok is True and done.ticks == 10


def _mixed_scene(motors: bool) -> Scene:
    from mjswarm.scene.builder import build_scene
    from mjswarm.scene.mission import mission_from_dict

    start = [[0.0, 0.0, 5.0], [-2.0, 2.0, 5.0], [-2.0, -2.0, 5.0]]
    return build_scene(
        mission_from_dict(
            {
                "name": "mixed",
                "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
                "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 15]},
                "drones": {"start": start, "airframe": ["paper", "cf2", "x2"]},
                "formation": {"offsets": [[0, 0, 0], [-2, 2, 0], [-2, -2, 0]]},
                "leader": {"path": "hover"},
                "apf": {"field": "off"},
                "physics": {"motors": {"enabled": motors}},
            }
        )
    )


@pytest.mark.parametrize("motors", [False, True], ids=["ideal", "motors"])
def test_a_world_of_several_airframes_flies_as_a_batch_of_one(motors: bool) -> None:
    scene = _mixed_scene(motors)
    alone = _single(scene, 0.5)
    sim = Simulation(scene)
    assert sim.fleet is not None
    rec = Recorder.for_scene(scene, duration=0.5)
    Batch([sim]).run(0.5, [[rec]])
    _assert_same(alone, rec.recording().arrays)
    why = batchable([Simulation(scene), Simulation(scene)])
    assert why is not None and "several airframes" in why


def test_run_batch_rows_equal_run_one_rows(tiny_yaml: Path) -> None:
    spec = RunSpec(
        scene=str(tiny_yaml), duration=1.0, overrides=Overrides(perturb=0.5, controller="mpc")
    )
    seeds = [0, 1, 2]
    one = [run_one(spec, s).cells() for s in seeds]
    many = [r.cells() for r in run_batch(spec, seeds)]
    for a, b in zip(one, many, strict=True):
        a.pop("wall_time"), b.pop("wall_time")
        assert a == b
    assert all(r["ok"] == "True" for r in one)


def test_sweep_batch_cli_rows_match_one_at_a_time(
    cli: Callable[..., tuple[int, str, str]], tiny_yaml: Path, tmp_path: Path
) -> None:
    args = ("sweep", tiny_yaml, "--seeds", "0:3", "--duration", "1", "--perturb", "0.5")
    rc1, _, _ = cli(*args, "--workers", "1", "-o", tmp_path / "one.csv")
    rc2, _, err = cli(*args, "--batch", "2", "-o", tmp_path / "batch.csv")
    assert (rc1, rc2) == (0, 0)
    assert "batch" in err

    def rows(name: str) -> list[dict[str, str]]:
        with open(tmp_path / name, newline="", encoding="utf-8") as fh:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(fh)]

    assert rows("one.csv") == rows("batch.csv")


def test_sweep_batch_with_workers_is_a_one_line_error(
    cli: Callable[..., tuple[int, str, str]], tiny_yaml: Path
) -> None:
    rc, _, err = cli("sweep", tiny_yaml, "--seeds", "0:2", "--batch", "2", "--workers", "2")
    assert rc == 2
    assert "--batch" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) <= 2  # the warning about --perturb, the error


def test_moving_obstacles_step_their_mocap_rows_in_place_as_through_their_ids() -> None:
    """The substep loop moves consecutive obstacle rows through one view of ``mocap_pos``:
    after a tick's substeps each row is the script's position plus ``substeps`` steps of
    ``vel * dt`` (added one at a time), as the index-array path leaves it, bit for bit."""
    prep = prepare(HEXAGON, seed=1, perturb=0.5)
    fast, indexed = Simulation(prep), Simulation(prep)
    assert fast._obstacle_rows is not None  # the builder's obstacles are consecutive
    indexed._obstacle_rows = None
    ids = fast._obstacle_mocap
    for sim in (fast, indexed):
        world = sim.world_state()
        assert np.any(world.obstacle_vel != 0.0)
        expected = np.array(world.obstacle_pos)
        for _ in range(sim.substeps):
            expected = expected + world.obstacle_vel * sim._dt_physics
        sim._physics()  # the substeps alone (the tick's end puts the scripts' next poses)
        np.testing.assert_array_equal(sim.data.mocap_pos[ids], expected)
        sim.reset()
    for _ in range(50):
        fast.step()
        indexed.step()
    np.testing.assert_array_equal(fast.data.mocap_pos, indexed.data.mocap_pos)
    np.testing.assert_array_equal(fast.data.qpos, indexed.data.qpos)
    np.testing.assert_array_equal(fast.data.qvel, indexed.data.qvel)
