"""Typed mission settings, checked when the mission is loaded, and the registries behind them.

Every section becomes a typed value (controller settings, field settings, consensus gains,
leader-path settings, shapes, motions, forces, airframe); ``mjswarm build`` rejects every
unknown or wrong key with the file, the section and the key named. Each registry is tested
by registering a new entry (a ``figure8`` path, a ``ring`` motion, a ``capsule`` shape, an
airframe) and flying or evaluating it.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np
import pytest
import yaml

from mjswarm.control.baseline import BaselineGains
from mjswarm.control.mpc import MPCSettings
from mjswarm.errors import ConfigError
from mjswarm.planning.apf import APFSettings
from mjswarm.planning.consensus import ConsensusGains
from mjswarm.planning.paths import (
    LEADER_PATHS,
    PathContext,
    PathSample,
    PathType,
    SPathSettings,
    StepSettings,
    WaypointSettings,
)
from mjswarm.planning.paths import Path as LeaderPath
from mjswarm.scene.builder import build_scene, build_xml, model_from_xml
from mjswarm.scene.mission import load_mission, mission_from_dict
from mjswarm.settings import check_number
from mjswarm.sim.simulation import Simulation, make_controller
from mjswarm.vehicle.airframe import AIRFRAME_XML, AIRFRAMES, Airframe
from mjswarm.vehicle.forces import ConstantForce
from mjswarm.world.motions import MOTIONS, MotionSet, MotionType, PeriodicMotion
from mjswarm.world.shapes import SHAPES

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "missions.md"


def _tiny(tiny_yaml: Path) -> dict[str, Any]:
    return yaml.safe_load(tiny_yaml.read_text(encoding="utf-8"))


def _load(m: dict[str, Any]) -> Any:
    return mission_from_dict(copy.deepcopy(m), origin="m.yaml")


# ---------------------------------------------------------------- typed values
def test_every_section_is_typed(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["controller"] = {
        "type": "baseline",
        "baseline": {"kp_pos": 3.0, "kp_att": [50, 50, 10]},
        "mpc": {"pos_horizon": 2.0, "pos_wy": [1, 1, 2]},
    }
    m["apf"] = {"field": "classic", "k_v": 0.9}
    m["formation"]["gains"] = {"beta": [81, 108, 54, 12], "gamma": [9, 6]}
    mission = _load(m)
    base = mission.controller_settings["baseline"]
    assert isinstance(base, BaselineGains)
    assert base.kp_pos == 3.0 and base.kp_att == (50.0, 50.0, 10.0) and base.kd_pos == 2.8
    mpc = mission.controller_settings["mpc"]
    assert isinstance(mpc, MPCSettings) and mpc.pos_horizon == 2.0
    assert mission.apf_settings == APFSettings(field="classic", k_v=0.9)
    gains = mission.formation.gains
    assert isinstance(gains, ConsensusGains)
    np.testing.assert_array_equal(gains.beta, [81, 108, 54, 12])
    # the embedded JSON stays the mapping as written
    assert mission.source["apf"] == {"field": "classic", "k_v": 0.9}
    assert mission.source["controller"]["baseline"] == {"kp_pos": 3.0, "kp_att": [50, 50, 10]}


def test_controllers_without_settings_get_their_defaults(tiny_yaml: Path) -> None:
    mission = _load(_tiny(tiny_yaml))
    assert mission.controller_settings["mpc"] == MPCSettings()
    assert mission.controller_settings["baseline"] == BaselineGains()
    assert mission.apf_settings == APFSettings()


def test_bare_off_in_yaml_is_the_field_name(tiny_yaml: Path, tmp_path: Path) -> None:
    text = tiny_yaml.read_text(encoding="utf-8") + "apf: {field: off}\n"
    (tmp_path / "m.yaml").write_text(text, encoding="utf-8")
    assert load_mission(tmp_path / "m.yaml").apf_settings.field == "off"


def test_make_controller_takes_the_typed_settings(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["controller"] = {"type": "baseline", "baseline": {"kp_pos": 5.0}}
    scene = build_scene(_load(m))
    airframe = Airframe.from_model(scene.model)
    ctrl = make_controller(scene.mission, airframe, 0.01)
    assert ctrl.gains.kp_pos == 5.0  # type: ignore[attr-defined]
    switched = dataclasses.replace(scene.mission, controller="mpc")
    mpc = make_controller(switched, airframe, 0.01)
    assert type(mpc).__name__ == "MPCController"


def test_apf_override_keeps_the_other_field_settings(tiny_yaml: Path, tmp_path: Path) -> None:
    from mjswarm.experiments.runs import prepare

    m = _tiny(tiny_yaml)
    m["apf"] = {"k_att": 0.7}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(m), encoding="utf-8")
    prep = prepare(tmp_path / "m.yaml", apf="classic")
    assert prep.mission.apf_settings == APFSettings(field="classic", k_att=0.7)


def test_none_planner_turns_the_field_off_and_keeps_the_rest(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["apf"] = {"k_att": 0.7}
    m["planner"] = {"type": "none"}
    sim = Simulation(build_scene(_load(m)))
    assert sim.planner.settings == APFSettings(field="off", k_att=0.7)  # type: ignore[attr-defined]


def test_leader_path_settings_are_typed_per_path(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["leader"] = {"path": "s_path", "speed": 1.5, "length": 40, "amplitude": 3, "wavelength": 40}
    leader = _load(m).leader
    assert leader.settings == SPathSettings(length=40.0, amplitude=3.0, wavelength=40.0)
    assert leader.yaw == "heading" and leader.speed == 1.5
    m["leader"] = {"path": "waypoints", "points": [[5, 0, 5], [5, 5, 5]], "loop": True}
    wp = _load(m).leader.settings
    assert isinstance(wp, WaypointSettings) and wp.loop is True and wp.max_accel == 3.0
    m["leader"] = {"path": "steps", "steps": [[1, 1, 0, 0, 0], [3, 1, 1, 0, 45]]}
    steps = _load(m).leader
    assert isinstance(steps.settings, StepSettings)
    np.testing.assert_array_equal(steps.params["steps"][:, 4], [0.0, 45.0])
    assert _tiny(tiny_yaml)["leader"]["path"] == "target"
    assert _load(_tiny(tiny_yaml)).leader.yaw == "fixed"


def test_forces_and_airframe_are_typed(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["physics"] = {"forces": [{"type": "constant", "force": [0, 0, 1]}]}
    m["drones"]["airframe"] = "paper"
    mission = _load(m)
    assert mission.forces == (ConstantForce(force=(0.0, 0.0, 1.0)),)
    assert mission.drones.airframe == "paper"


# ------------------------------------------------------------- rejected keys
def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        *head, last = path.split(".")
        node = m
        for key in head:
            node = node.setdefault(key, {})
        node[last] = value

    return edit


def _obstacle(**values: Any) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        m["obstacles"][0].update(values)

    return edit


def _leader(**values: Any) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        m["leader"] = values

    return edit


S_PATH = {"path": "s_path", "length": 10, "amplitude": 1, "wavelength": 10}

#: edit -> the text the one-line error must contain (after the file name)
BAD: dict[str, tuple[Callable[[dict[str, Any]], None], str]] = {
    "baseline_typo": (
        _set("controller.baseline", {"kp_poss": 1}),
        "controller.baseline.kp_poss: unknown key; valid keys here: kp_pos, kd_pos",
    ),
    "baseline_word": (_set("controller.baseline", {"kp_pos": "x"}), "controller.baseline.kp_pos"),
    "baseline_scalar": (_set("controller.baseline", {"kd_att": 3}), "controller.baseline.kd_att"),
    "mpc_typo": (_set("controller.mpc", {"horizon": 1}), "controller.mpc.horizon: unknown key"),
    "mpc_value": (_set("controller.mpc", {"max_tilt_deg": 95}), "controller.mpc: max_tilt_deg"),
    "unknown_controller_section": (
        _set("controller.pid", {"kp": 1}),
        "controller.pid: unknown key; valid keys here: baseline, mpc, type",
    ),
    "apf_typo": (_set("apf", {"k_vv": 1}), "apf.k_vv: unknown key; valid keys here: field"),
    "apf_value": (_set("apf", {"k_v": -1.0}), "apf.k_v: must be >= 0, got -1"),
    "apf_rep": (_set("apf", {"k_rep": -1}), "apf.k_rep: must be >= 0, got -1"),
    "apf_field": (_set("apf", {"field": "strong"}), "apf.field: must be one of 'improved'"),
    "apf_word": (_set("apf", {"k_att": "x"}), "apf.k_att: expected a number, got 'x'"),
    "apf_epsilon": (_set("apf", {"influence": 0.01}), "apf.influence: must be > epsilon (0.05)"),
    "gains_typo": (_set("formation.gains", {"betta": [1, 2, 3, 4]}), "formation.gains.betta"),
    "gains_shape": (_set("formation.gains", {"gamma": [1, 2, 3]}), "formation.gains: "),
    "gains_unstable": (_set("formation.gains", {"gamma": [4, -3]}), "formation.gains: "),
    "leader_typo": (
        _leader(**S_PATH, wavelenght=3),
        "leader.wavelenght: unknown key for path 's_path'; valid keys here: path, speed, yaw",
    ),
    "leader_missing": (_leader(path="spiral"), "leader.radius: required key is missing"),
    "leader_wrong_type": (_leader(**S_PATH, heading="north"), "leader.heading: expected a number"),
    "leader_loop_word": (
        _leader(path="waypoints", points=[[5, 5, 5]], loop="yes"),
        "leader.loop: expected true or false",
    ),
    "leader_u_turn": (
        _leader(path="waypoints", points=[[5, 0, 5], [1, 0, 5]]),
        "leader: path 'waypoints': waypoint 1 reverses",
    ),
    "leader_steps_rows": (_leader(path="steps", steps=[[1, 0, 0, 0]]), "leader.steps"),
    "leader_yaw": (_leader(path="hover", yaw="north"), "leader.yaw: unknown value 'north'"),
    "leader_path": (_leader(path="loop"), "leader.path: unknown value 'loop'"),
    "shape_key": (_obstacle(half_size=[1, 1, 1]), "obstacles[0].half_size: unknown key"),
    "shape_name": (_obstacle(shape="cone"), "obstacles[0].shape: unknown value 'cone'"),
    "box_size": (
        lambda m: m["obstacles"][1].update(half_size=[0.5, 0, 0.5]),
        "obstacles[1].half_size: sizes must be > 0",
    ),
    "motion_typo": (
        _obstacle(motion={"type": "linear", "velocty": [1, 0, 0]}),
        "obstacles[0].motion.velocty: unknown key",
    ),
    "motion_missing": (
        _obstacle(motion={"type": "periodic", "amplitude": [0, 1, 0]}),
        "obstacles[0].motion.period: required key is missing",
    ),
    "motion_value": (
        _obstacle(motion={"type": "waypoints", "points": [[1, 1, 5]], "speed": -1}),
        "obstacles[0].motion.speed: must be > 0",
    ),
    "motion_type": (_obstacle(motion={"type": "ring"}), "obstacles[0].motion.type"),
    "motion_box": (
        _obstacle(motion={"type": "linear", "velocity": [1, 0, 0], "lower": [5, -9, 1]}),
        "obstacles[0].motion: start [4.0, 4.0, 5.0] is outside its reflection box",
    ),
    "force_typo": (
        _set("physics.forces", [{"type": "constant", "forse": [0, 0, 1]}]),
        "physics.forces[0].forse: unknown key",
    ),
    "airframe": (_set("drones.airframe", "x500"), "drones.airframe: unknown value 'x500'"),
    "planner": (_set("planner.type", "astar"), "planner.type: unknown value 'astar'"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_build_rejects_the_key_naming_file_section_and_key(
    name: str, tiny_yaml: Path, tmp_path: Path, cli: Callable[..., Any]
) -> None:
    edit, text = BAD[name]
    m = _tiny(tiny_yaml)
    edit(m)
    src = tmp_path / "x.yaml"
    src.write_text(yaml.safe_dump(m), encoding="utf-8")
    rc, _, err = cli("build", src, "-o", tmp_path / "x.xml")
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"{src}: {text}" in lines[0]
    assert not (tmp_path / "x.xml").exists()


def test_there_is_no_raw_type_error_left(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["controller"] = {"type": "baseline", "baseline": {"kp_poss": 1}}
    with pytest.raises(ConfigError) as err:
        _load(m)
    assert "__init__" not in str(err.value) and "keyword argument" not in str(err.value)


# ------------------------------------------------------------------ registries
@pytest.fixture
def registered() -> Iterator[Callable[[Any, str, Any], None]]:
    """Register an entry for the test only: ``registered(REGISTRY, name, entry)``."""
    added: list[tuple[Any, str]] = []

    def add(registry: Any, name: str, entry: Any) -> None:
        registry.register(name, entry)
        added.append((registry, name))

    yield add
    for registry, name in reversed(added):
        registry.unregister(name)


@dataclasses.dataclass(frozen=True, eq=False)
class _Figure8(LeaderPath):
    """A lemniscate of half-width ``size`` [m] about the start, one lap per ``period`` [s]."""

    start: np.ndarray
    size: float
    period: float

    @property
    def duration(self) -> float:
        return math.inf

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = np.asarray(t, dtype=np.float64)
        w = 2.0 * math.pi / self.period
        th = w * tt
        zero = np.zeros(tt.shape)
        pos = self.start + self.size * np.stack([np.sin(th), np.sin(2 * th) / 2, zero], axis=-1)
        vel = self.size * w * np.stack([np.cos(th), np.cos(2 * th), zero], axis=-1)
        acc = self.size * w**2 * np.stack([-np.sin(th), -2 * np.sin(2 * th), zero], axis=-1)
        return PathSample(tt, pos, vel, acc, np.zeros(tt.shape + (3,)), zero, zero, zero)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Figure8Settings:
    size: float
    period: float = 20.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", check_number(self.size, "size", positive=True))


def _build_figure8(s: _Figure8Settings, ctx: PathContext) -> LeaderPath:
    return _Figure8(np.asarray(ctx.start), s.size, s.period)


def test_a_registered_leader_path_flies(registered, tiny_yaml: Path) -> None:
    registered(LEADER_PATHS, "figure8", PathType(_Figure8Settings, _build_figure8))
    m = _tiny(tiny_yaml)
    m["leader"] = {"path": "figure8", "size": 4.0, "period": 12.0, "yaw": "fixed"}
    m["obstacles"] = []
    mission = _load(m)
    assert mission.leader.settings == _Figure8Settings(size=4.0, period=12.0)
    sim = Simulation(build_scene(mission))
    trace = []
    for _ in range(300):  # 3 s: a quarter lap, out along +x and back to y = 0 through +y
        sim.step()
        trace.append(sim.drone_state().pos[0].copy())
    xy = np.array(trace)[:, :2] - mission.drones.start[0, :2]
    assert xy[-1, 0] > 2.5 and xy[:, 1].max() > 0.5 and xy[:, 1].min() > -0.5
    # a lemniscate, not the target (8, 8): the leader has not headed for it
    assert np.linalg.norm(xy[-1] - [8.0, 8.0]) > 8.0
    m["leader"]["sise"] = 1.0
    with pytest.raises(ConfigError, match=r"leader\.sise: unknown key for path 'figure8'"):
        _load(m)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Ring:
    radius: float
    period: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))
        object.__setattr__(self, "period", check_number(self.period, "period", positive=True))


class _RingGroup:
    """Circles of ``radius`` about the start in the xy-plane (the body starts on +x)."""

    def __init__(self, rows: np.ndarray, starts: np.ndarray, motions: list[_Ring]) -> None:
        self.rows = rows
        self.r = np.array([[mo.radius] for mo in motions])
        self.w = np.array([[2 * math.pi / mo.period] for mo in motions])
        self.centre = starts - self.r * np.array([1.0, 0.0, 0.0])

    def fill(self, t: float, pos: np.ndarray, vel: np.ndarray) -> None:
        a = self.w * t
        zero = np.zeros_like(a)
        pos[self.rows] = self.centre + self.r * np.hstack([np.cos(a), np.sin(a), zero])
        vel[self.rows] = self.r * self.w * np.hstack([-np.sin(a), np.cos(a), zero])


def test_a_registered_motion_is_evaluated_and_flown(registered, tiny_yaml: Path) -> None:
    registered(MOTIONS, "ring", MotionType(_Ring, _RingGroup))
    starts = np.array([[1.0, 0.0, 5.0], [0.0, 0.0, 3.0], [0.0, 9.0, 5.0]])
    motions = [_Ring(radius=1.0, period=4.0), PeriodicMotion(amplitude=[0, 0, 1], period=4.0)]
    motions.append(_Ring(radius=2.0, period=8.0))
    world = MotionSet(starts, motions)
    assert world.moving
    pos, vel = world.at(1.0)  # a quarter lap for the first, an eighth for the third
    np.testing.assert_allclose(pos[0], [0.0, 1.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(vel[0], [-math.pi / 2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pos[1], [0.0, 0.0, 4.0], atol=1e-12)
    np.testing.assert_allclose(pos[2], [-2 + 2 / math.sqrt(2), 9 + 2 / math.sqrt(2), 5], atol=1e-12)

    m = _tiny(tiny_yaml)
    m["obstacles"][0]["motion"] = {"type": "ring", "radius": 1.5, "period": 6.0}
    mission = _load(m)
    assert mission.obstacles[0].motion == _Ring(radius=1.5, period=6.0)
    sim = Simulation(build_scene(mission))
    sim.run(1.5)  # a quarter lap
    np.testing.assert_allclose(sim.world_state().obstacle_pos[0], [2.5, 5.5, 5.0], atol=1e-9)
    m["obstacles"][0]["motion"]["radus"] = 1.0
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.motion\.radus: unknown key"):
        _load(m)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Pill:
    """A plug-in shape (a capsule under another name), defined outside the package."""

    radius: float
    half_height: float
    geom_type: ClassVar[str] = "capsule"

    @property
    def geom_size(self) -> tuple[float, ...]:
        return (self.radius, self.half_height)

    @property
    def bounding_radius(self) -> float:
        return self.radius + self.half_height

    @property
    def inset(self) -> float:
        return self.radius

    def distance(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        axis = np.clip(p[:, 2], -self.half_height, self.half_height)
        return (
            np.linalg.norm(p - np.stack([0 * axis, 0 * axis, axis], axis=1), axis=1) - self.radius
        )

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        a = np.linspace(0, 2 * math.pi, 32, endpoint=False)
        return self.radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def test_a_registered_shape_builds_checks_starts_and_round_trips(registered, tiny_yaml) -> None:
    registered(SHAPES, "pill", _Pill)
    m = _tiny(tiny_yaml)
    m["obstacles"][1] = {"shape": "pill", "radius": 0.5, "half_height": 2.0, "pos": [-6, 6, 5]}
    scene = build_scene(_load(m))
    gid = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle1/geom")
    assert scene.model.geom_type[gid] == mujoco.mjtGeom.mjGEOM_CAPSULE
    np.testing.assert_allclose(scene.model.geom_size[gid], [0.5, 2.0, 0.0])
    assert scene.mission.obstacles[1].radius == 2.5
    sim = Simulation(scene)
    assert sim.obstacle_radius[1] == 2.5
    # the scene's own XML agrees with its mission; a start on the capsule's axis does not
    model, mission = model_from_xml(scene.xml, origin="capsule.xml")
    assert mission.obstacles[1].shape == "pill"
    m["drones"]["start"][2] = [-6.0, 6.7, 6.9]  # 0.2 m from the side, within 0.35 m
    with pytest.raises(ConfigError, match=r"drone2 starts touching obstacle 'obstacle1'"):
        build_xml(_load(m))
    m["drones"]["start"][2] = [-6.0, 6.0, 7.9]  # 0.4 m above the top cap: clear
    build_xml(_load(m))


def test_a_registered_airframe_is_used_by_the_builder(registered, tiny_yaml, tmp_path) -> None:
    heavy = tmp_path / "heavy.xml"
    text = AIRFRAME_XML.read_text(encoding="utf-8")
    assert 'mass="3.23"' in text
    heavy.write_text(text.replace('mass="3.23"', 'mass="4.5"'), encoding="utf-8")
    registered(AIRFRAMES, "heavy", heavy)
    m = _tiny(tiny_yaml)
    m["drones"]["airframe"] = "heavy"
    scene = build_scene(_load(m))
    assert Airframe.from_model(scene.model, "drone1/").mass == pytest.approx(4.5)
    m["drones"]["airframe"] = "paper"
    paper = build_scene(_load(m))
    assert Airframe.from_model(paper.model, "drone1/").mass == pytest.approx(3.23)


# ------------------------------------------------------------------------ docs
def _keys_the_parser_reads(monkeypatch: pytest.MonkeyPatch, tiny_yaml: Path) -> set[str]:
    """Every key read through a Section while parsing missions that use every branch."""
    from mjswarm.scene import schema

    seen: set[str] = set()
    original = schema.Section.raw

    def spy(self: schema.Section, key: str, *args: Any) -> Any:
        seen.add(key)
        return original(self, key, *args)

    monkeypatch.setattr(schema.Section, "raw", spy)
    missions = [yaml.safe_load(p.read_text(encoding="utf-8")) for p in ROOT.glob("scenes/*.yaml")]
    m = _tiny(tiny_yaml)
    m["drones"].update(names=["a", "b", "c"], start_yaw_deg=[0, 10, 20], airframe="paper")
    m["formation"] = {"polar": [[3, 180, 0], [3, 270, 0]], "gains": {}}
    m["target"]["motion"] = {"type": "waypoints", "points": [[9, 9, 5]], "speed": 1.0}
    m["obstacles"].append({"shape": "cylinder", "radius": 1, "half_height": 2, "pos": [9, -9, 5]})
    m["obstacles"].append(
        {
            "shape": "capsule",
            "radius": 1,
            "half_height": 2,
            "pos": [9, 9, 15],
            "euler_deg": [0, 0, 9],
        }
    )
    m["obstacles"].append(
        {"shape": "ellipsoid", "radii": [1, 2, 1], "pos": [-9, -9, 15], "quat": [1, 0, 0, 0]}
    )
    cube = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    m["obstacles"].append(
        {"shape": "mesh", "parts": [cube], "scale": 2, "hull": False, "pos": [-9, 9, 15]}
    )
    m["physics"] = {"contacts": True, "forces": []}
    m["planner"] = {"type": "paper"}
    m["render"] = {"camera": "top", "fps": 10, "width": 64, "height": 48}
    m.update(seed=1, description="all branches")
    missions.append(m)
    shaped = _tiny(tiny_yaml)
    shaped["formation"] = {"shape": {"name": "line", "spacing": 3.0}, "expected_final": None}
    del shaped["formation"]["expected_final"]
    missions.append(shaped)
    for mission in missions:
        mission_from_dict(mission)
    return seen


def test_every_key_the_parser_accepts_is_documented(monkeypatch, tiny_yaml) -> None:
    from mjswarm.control import CONTROLLERS
    from mjswarm.vehicle.forces import FORCES

    keys = _keys_the_parser_reads(monkeypatch, tiny_yaml)
    classes: list[type] = [APFSettings, ConsensusGains]
    classes += [CONTROLLERS.get(n).settings for n in CONTROLLERS]
    classes += [LEADER_PATHS.get(n).settings for n in LEADER_PATHS]
    classes += [MOTIONS.get(n).settings for n in MOTIONS]
    classes += [SHAPES.get(n) for n in SHAPES]
    classes += [FORCES.get(n) for n in FORCES]
    from mjswarm.planning import PLANNERS

    classes += [k.settings for n in PLANNERS if (k := PLANNERS.get(n)).settings is not None]
    for cls in classes:
        keys |= {f.name for f in dataclasses.fields(cls) if f.init}
    names = set(CONTROLLERS) | set(LEADER_PATHS) | set(MOTIONS) | set(SHAPES) | set(FORCES)
    names |= set(PLANNERS)
    assert {"steps", "spiral", "s_path", "pos_horizon", "k_agent", "beta"} <= keys | names
    docs = DOCS.read_text(encoding="utf-8")
    missing = sorted(
        k for k in keys | names if not re.search(rf"(?<![\w.]){re.escape(k)}(?=:|`|\s\|)", docs)
    )
    assert not missing, f"docs/missions.md does not list: {', '.join(missing)}"
