"""The drones' MJCF text (the fast build) against attaching each drone (the reference).

The fast path must give the attached build's MJCF byte for byte and its compiled model
number for number, for the committed scenes and for generated worlds with turned
obstacles and meshes; a 1,000-drone scene must build with the right counts. Timings
live in ``scripts/bench_build.py``, not here.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjswarm.errors import SceneError
from mjswarm.experiments.worlds import WORLDS
from mjswarm.scene import builder
from mjswarm.scene.builder import (
    _DroneText,
    build_scene,
    build_spec,
    load_scene,
    model_differences,
    models_equal,
)
from mjswarm.scene.mission import Mission, load_mission, mission_from_dict
from mjswarm.vehicle.airframe import AIRFRAME_XML, AIRFRAMES

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))


def _both(mission: Mission) -> tuple[str, mujoco.MjModel, str, mujoco.MjModel]:
    fast = build_spec(mission)
    ref = build_spec(mission, reference=True)
    return fast.to_xml(), fast.compile(), ref.to_xml(), ref.compile()


def _assert_same_model(got: mujoco.MjModel, want: mujoco.MjModel) -> None:
    for count in ("nbody", "ngeom", "nsite", "njnt", "nmesh", "nnumeric", "ntext", "ncam"):
        assert getattr(got, count) == getattr(want, count), count
    for field in (
        "body_pos",
        "body_quat",
        "body_mass",
        "body_inertia",
        "body_ipos",
        "body_iquat",
        "geom_size",
        "geom_pos",
        "geom_quat",
        "geom_type",
        "site_pos",
        "site_quat",
        "mesh_vert",
        "numeric_data",
    ):
        a, b = getattr(got, field), getattr(want, field)
        assert a.shape == b.shape and np.array_equal(a, b), field
    assert bytes(got.names) == bytes(want.names)
    assert model_differences(got, want) == []


def test_the_fast_path_is_taken_for_the_paper_airframe() -> None:
    assert _DroneText.of(AIRFRAME_XML.read_text(encoding="utf-8"), AIRFRAME_XML) is not None


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_committed_scenes_build_as_attached(path: Path) -> None:
    mission = load_mission(path)
    fast_xml, fast_model, ref_xml, ref_model = _both(mission)
    assert fast_xml == ref_xml
    assert fast_xml == path.with_suffix(".xml").read_text(encoding="utf-8")
    _assert_same_model(fast_model, ref_model)


WORLD_CASES = [
    ("forest", 3, {"trunks": 12, "drones": 4}),
    ("city", 5, {"drones": 5}),
    ("wall", 2, {"drones": 3}),
    ("capsules", 7, {"drones": 4}),  # poles turned every which way
    ("rocks", 11, {"drones": 4}),  # meshes, turned
    ("spheres", 13, {"drones": 6}),
]


@pytest.mark.parametrize("chunk", [2, builder._CHUNK])
@pytest.mark.parametrize(
    ("family", "seed", "options"), WORLD_CASES, ids=[c[0] for c in WORLD_CASES]
)
def test_generated_worlds_build_as_attached(
    family: str, seed: int, options: dict, chunk: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(builder, "_CHUNK", chunk)  # 2: the drones parsed in parts
    data = WORLDS.get(family)(seed, **options)
    rng = np.random.default_rng(seed)
    data["drones"]["start_yaw_deg"] = rng.uniform(
        -180.0, 180.0, len(data["drones"]["start"])
    ).tolist()
    mission = mission_from_dict(data, origin=family)
    fast_xml, fast_model, ref_xml, ref_model = _both(mission)
    assert fast_xml == ref_xml
    _assert_same_model(fast_model, ref_model)
    if family in ("capsules", "rocks"):  # the case is what it claims to be
        turned = [ob for ob in mission.obstacles if ob.turned]
        assert turned
    if family == "rocks":
        assert fast_model.nmesh > 0


@pytest.mark.parametrize("airframe", AIRFRAMES.names())
def test_every_registered_airframe_builds_as_attached(
    airframe: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(builder, "_CHUNK", 2)
    path = AIRFRAMES.get(airframe)
    assert _DroneText.of(path.read_text(encoding="utf-8"), path) is not None  # the fast path
    data = WORLDS.get("spheres")(4, drones=5)
    data["drones"]["airframe"] = airframe
    data["drones"]["start_yaw_deg"] = [10.0, -20.0, 30.0, -40.0, 50.0]
    fast_xml, fast_model, ref_xml, ref_model = _both(mission_from_dict(data, origin=airframe))
    assert fast_xml == ref_xml
    _assert_same_model(fast_model, ref_model)


def test_odd_drone_names_and_starts_build_as_attached() -> None:
    data = WORLDS.get("spheres")(1, drones=3)
    data["drones"]["names"] = ["a&b", 'q"1', "x<y>"]
    start = np.asarray(data["drones"]["start"], dtype=np.float64)
    start[:, 0] += [1.0 / 30.0, -1e-7, math.pi / 100.0]  # numbers MJCF's 6 digits cannot hold
    data["drones"]["start"] = start.tolist()
    data["drones"]["start_yaw_deg"] = [0.1, -179.9, 33.333333333]
    mission = mission_from_dict(data, origin="names")
    fast_xml, fast_model, ref_xml, ref_model = _both(mission)
    assert fast_xml == ref_xml
    _assert_same_model(fast_model, ref_model)
    assert mujoco.mj_name2id(fast_model, mujoco.mjtObj.mjOBJ_BODY, "a&b/body") == 1
    assert fast_model.body_pos[1, 0] == start[0, 0]  # all 17 digits, not MJCF's 6
    assert builder._scene_xml(mission) is None  # names MJCF escapes: MuJoCo writes it all


def test_the_scene_xml_is_repeated_from_one_drone() -> None:
    mission = load_mission(ROOT / "scenes" / "hexagon_dynamic.yaml")
    xml = builder._scene_xml(mission)
    assert xml is not None
    assert xml == build_spec(mission, reference=True).to_xml()


def test_parts_attached_without_prefix_warn_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(builder, "_CHUNK", 2)
    seen: list[str] = []

    def handler(text: str) -> None:
        seen.append(text)

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(handler)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            scene = build_scene(load_mission(ROOT / "scenes" / "hexagon_static.yaml"))
        assert mujoco.get_mju_user_warning() is handler  # put back after the parts
    finally:
        mujoco.set_mju_user_warning(previous)
    assert seen == []
    assert scene.model.nbody > scene.n


def test_the_comparison_sees_a_changed_number() -> None:
    mission = load_mission(ROOT / "scenes" / "hexagon_static.yaml")
    spec = build_spec(mission)
    model = spec.compile()
    other = build_spec(mission).compile()
    assert models_equal(model, other)
    other.body_mass[1] += 1e-12
    assert "body_mass" in model_differences(model, other)


def test_an_airframe_the_text_cannot_write_is_attached(tmp_path: Path) -> None:
    text = AIRFRAME_XML.read_text(encoding="utf-8")
    odd = text.replace(
        "</mujoco>", '<sensor><framepos objtype="site" objname="imu"/></sensor></mujoco>'
    )
    path = tmp_path / "odd.xml"
    path.write_text(odd, encoding="utf-8")
    assert _DroneText.of(odd, path) is None
    mission = load_mission(ROOT / "scenes" / "hexagon_static.yaml")
    spec = build_spec(mission, airframe_xml=path)
    model = spec.compile()
    assert model.nsensor == mission.drones.n
    ref = build_spec(mission, airframe_xml=path, reference=True)
    assert spec.to_xml() == ref.to_xml()
    AIRFRAMES.register("test-odd", path)  # and a mission naming it builds the same way
    try:
        data = WORLDS.get("spheres")(2, drones=3)
        data["drones"]["airframe"] = "test-odd"
        odd_mission = mission_from_dict(data, origin="odd")
        scene = build_scene(odd_mission)
        ref = build_spec(odd_mission, reference=True)
        assert scene.xml == ref.to_xml()
        assert model_differences(scene.model, ref.compile()) == []
        assert scene.model.nsensor == 3
    finally:
        AIRFRAMES.unregister("test-odd")


def test_a_changed_airframe_number_reaches_every_drone(tmp_path: Path) -> None:
    text = AIRFRAME_XML.read_text(encoding="utf-8").replace('mass="3.23"', 'mass="2.5"')
    path = tmp_path / "light.xml"
    path.write_text(text, encoding="utf-8")
    mission = load_mission(ROOT / "scenes" / "hexagon_static.yaml")
    model = build_spec(mission, airframe_xml=path).compile()
    assert np.all(model.body_mass[1 : mission.drones.n + 1] == 2.5)
    assert _DroneText.of(text, path) is not None


def test_the_rebuild_check_still_refuses_an_edit(tmp_path: Path) -> None:
    xml = (ROOT / "scenes" / "hexagon_dynamic.xml").read_text(encoding="utf-8")
    load_scene(ROOT / "scenes" / "hexagon_dynamic.xml")  # as committed: accepted
    edited = xml.replace(
        '<geom name="drone3/collision" class="drone3/collision" size="0.35 0.04"',
        '<geom name="drone3/collision" class="drone3/collision" size="0.30 0.04"',
    )
    assert edited != xml
    path = tmp_path / "edited.xml"
    path.write_text(edited, encoding="utf-8")
    with pytest.raises(SceneError, match="drone3/collision"):
        load_scene(path)


def _grid_mission(n: int, obstacles: int) -> Mission:
    cols = math.ceil(math.sqrt(n))
    start = [[3.0 * (k // cols), 3.0 * (k % cols), 20.0] for k in range(n)]
    offsets = [[s[0] - start[0][0], s[1] - start[0][1], 0.0] for s in start]
    rng = np.random.default_rng(0)
    span = 3.0 * cols
    obs = [
        {
            "radius": 1.0,
            "pos": [span + 10.0 + 3.0 * j, float(rng.uniform(0.0, span)), 20.0],
        }
        for j in range(obstacles)
    ]
    return mission_from_dict(
        {
            "name": f"grid_{n}",
            "timing": {"duration": 1.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20.0, -20.0, 0.0], "upper": [span + 100.0, span + 20.0, 40.0]},
            "drones": {"leader": 0, "start": start},
            "formation": {"offsets": offsets},
            "leader": {"path": "target", "speed": 2.0},
            "target": {"pos": [span + 90.0, 0.0, 20.0]},
            "obstacles": obs,
        },
        origin="grid",
    )


def test_a_thousand_drone_scene_builds() -> None:
    n, m = 1000, 20
    scene = build_scene(_grid_mission(n, m))
    model = scene.model
    assert model.nbody == 1 + n + m + 2  # world, drones, obstacles, target, swarm
    assert model.nq == 7 * n and model.nv == 6 * n
    assert model.nsite == 5 * n
    assert model.ngeom == 1 + 13 * n + m + 1  # floor, drones, obstacles, target marker
    assert model.nnumeric == 8 * n
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "drone999/body") == n
    assert scene.xml.count("<frame ") == n
    assert model.body_pos[n, 2] == 20.0


def test_past_a_hundred_drones_the_text_equals_attaching() -> None:
    # three-digit names (drone100 ...); attaching a thousand would take 6.5 s more than this
    scene = build_scene(_grid_mission(120, 20))
    assert mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, "drone119/body") == 120
    spec = build_spec(scene.mission)  # one piece of text, checked against attaching
    assert scene.xml == spec.to_xml()
    assert model_differences(scene.model, spec.compile()) == []


def test_the_fast_path_check_is_cached() -> None:
    text = AIRFRAME_XML.read_text(encoding="utf-8")
    first = _DroneText.of(text, AIRFRAME_XML)
    assert _DroneText.of(text, AIRFRAME_XML) is first
    assert text in builder._DroneText._cache
