"""Scenes that cannot be flown as written are refused when they are built or loaded.

- impossible starts: a drone below the floor, inside or touching an obstacle (its exact
  shape), or overlapping another drone; the message names the drone;
- one source of truth: a committed scene copied to tmp_path and edited by hand (a body
  moved, a geom resized or retyped, the physics step changed, a body added) is refused with
  the body, both values and the fix named;
- non-finite numbers anywhere in the model are refused with the element named.

The shapes' distances are checked against values worked out by hand.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
import yaml

from mjswarm.errors import ConfigError, SceneError
from mjswarm.scene.builder import _check_finite_model, build_xml, load_scene
from mjswarm.scene.mission import mission_from_dict
from mjswarm.world.shapes import Box, Cylinder, Sphere

SCENES = Path(__file__).resolve().parent.parent / "scenes"
RADIUS = 0.35  # the paper airframe's collision radius [m]


def _tiny(tiny_yaml: Path) -> dict[str, Any]:
    return yaml.safe_load(tiny_yaml.read_text(encoding="utf-8"))


def _build(m: dict[str, Any]) -> str:
    return build_xml(mission_from_dict(copy.deepcopy(m)))


# ---------------------------------------------------------------- shape distances
def test_sphere_distance() -> None:
    s = Sphere(radius=2.0)
    d = s.distance(np.array([[0, 0, 0], [3, 0, 0], [0, 1, 0], [1, 1, 1]]))
    np.testing.assert_allclose(d, [-2.0, 1.0, -1.0, math.sqrt(3) - 2.0])
    assert s.bounding_radius == 2.0 and s.geom_size == (2.0,)


def test_box_distance_faces_edges_corners_inside() -> None:
    b = Box(half_size=[1.0, 2.0, 3.0])
    pts = np.array(
        [
            [2.0, 0.0, 0.0],  # 1 m off the +x face
            [0.0, -2.5, 0.0],  # 0.5 m off the -y face
            [2.0, 3.0, 0.0],  # off the (+x, +y) edge: hypot(1, 1)
            [2.0, 3.0, 5.0],  # off a corner: sqrt(1 + 1 + 4)
            [0.5, 0.0, 0.0],  # inside: 0.5 m from the +x face
            [0.0, 0.0, 0.0],  # the centre: 1 m from the nearest (x) faces
        ]
    )
    np.testing.assert_allclose(
        b.distance(pts), [1.0, 0.5, math.sqrt(2), math.sqrt(6), -0.5, -1.0], atol=1e-12
    )
    assert b.bounding_radius == pytest.approx(math.sqrt(14))
    np.testing.assert_array_equal(b.outline(), [[-1, -2], [1, -2], [1, 2], [-1, 2]])


def test_cylinder_distance_side_cap_rim_inside() -> None:
    c = Cylinder(radius=1.0, half_height=2.0)
    pts = np.array(
        [
            [3.0, 0.0, 0.0],  # 2 m off the side
            [0.0, 0.0, 2.5],  # 0.5 m above the top cap
            [0.0, 2.0, 3.0],  # off the rim: hypot(1, 1)
            [0.6, 0.8, -2.0],  # on the bottom rim
            [0.0, 0.5, 0.0],  # inside: 0.5 m from the side
            [0.0, 0.0, 1.8],  # inside: 0.2 m from the top
        ]
    )
    np.testing.assert_allclose(
        c.distance(pts), [2.0, 0.5, math.sqrt(2), 0.0, -0.5, -0.2], atol=1e-12
    )
    assert c.bounding_radius == pytest.approx(math.sqrt(5))


# ----------------------------------------------------------------- impossible starts
def _start(i: int, pos: list[float]) -> Callable[[dict[str, Any]], None]:
    def edit(m: dict[str, Any]) -> None:
        m["drones"]["start"][i] = pos

    return edit


def _add_obstacle(ob: dict[str, Any], drone: int, pos: list[float]) -> Callable:
    def edit(m: dict[str, Any]) -> None:
        m["obstacles"].append(ob)
        m["drones"]["start"][drone] = pos

    return edit


IMPOSSIBLE: dict[str, tuple[Callable[[dict[str, Any]], None], str]] = {
    "far_below_floor": (_start(1, [-3, 0, -3]), "drone1 starts at z = -3 m, below the floor"),
    "on_the_floor": (_start(0, [0, 0, 0.2]), "drone0 starts at z = 0.2 m, below the floor"),
    "inside_sphere": (_start(2, [4, 4.5, 5]), "drone2 starts inside obstacle 'obstacle0'"),
    "touching_sphere": (_start(2, [4, 5.3, 5]), "drone2 starts touching obstacle 'obstacle0'"),
    # the box obstacle1 has half-sizes 0.5 at (-6, 6, 5)
    "inside_box": (_start(1, [-6.2, 6.1, 4.7]), "drone1 starts inside obstacle 'obstacle1'"),
    "touching_box_corner": (
        _start(1, [-6.65, 6.65, 5.65]),  # 0.26 m from the corner
        "drone1 starts touching obstacle 'obstacle1'",
    ),
    "inside_cylinder": (
        _add_obstacle(
            {
                "name": "trunk",
                "shape": "cylinder",
                "radius": 1,
                "half_height": 10,
                "pos": [9, 0, 10],
            },
            2,
            [9.5, 0, 14],
        ),
        "drone2 starts inside obstacle 'trunk'",
    ),
    "overlapping_drones": (
        _start(2, [-2.6, 0.3, 5]),  # 0.5 m from drone1
        "drone1 and drone2 overlap",
    ),
}


@pytest.mark.parametrize("name", list(IMPOSSIBLE))
def test_impossible_start_is_refused_naming_the_drone(name: str, tiny_yaml: Path) -> None:
    edit, text = IMPOSSIBLE[name]
    m = _tiny(tiny_yaml)
    edit(m)
    with pytest.raises(ConfigError) as err:
        _build(m)
    assert text in str(err.value)
    assert "\n" not in str(err.value)


def test_named_drones_are_named(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["drones"]["names"] = ["lead", "left", "right"]
    m["drones"]["start"][1] = [-3, 0, -3]
    with pytest.raises(ConfigError, match="left starts at z = -3 m"):
        _build(m)


def test_the_exact_shape_allows_a_start_its_bounding_sphere_would_not(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    # 0.4 m off the box's +x face: outside the drone's 0.35 m, but 0.03 m from the box's
    # bounding sphere (radius 0.866 m)
    m["drones"]["start"][1] = [-6 + 0.5 + 0.4, 6, 5]
    assert "drone1/body" in _build(m)
    # a tall cylinder: 0.5 m off its side, 8 m below its top
    m["obstacles"].append(
        {"name": "trunk", "shape": "cylinder", "radius": 1, "half_height": 10, "pos": [9, 0, 10]}
    )
    m["drones"]["start"][2] = [10.5, 0, 2]
    assert "trunk" in _build(m)


def test_a_start_below_the_floor_is_refused_by_the_cli(tiny_yaml, tmp_path, cli) -> None:
    m = _tiny(tiny_yaml)
    m["drones"]["start"][0] = [0, 0, -3]
    src = tmp_path / "low.yaml"
    src.write_text(yaml.safe_dump(m), encoding="utf-8")
    for argv in (("build", src, "-o", tmp_path / "low.xml"), ("sim", src, "--duration", "0.1")):
        rc, _, err = cli(*argv)
        assert rc == 2 and len(err.strip().splitlines()) == 1, err
        assert "drone0 starts at z = -3 m, below the floor" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["low.yaml"]


# --------------------------------------------------------- one source of truth
def _edited(tmp_path: Path, scene: str, old: str, new: str) -> Path:
    text = (SCENES / scene).read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    out = tmp_path / scene
    out.write_text(text.replace(old, new), encoding="utf-8")
    return out


OBSTACLE0 = '<body name="obstacle0" pos="-10 -40 15" mocap="true">'
GEOM0 = '<geom name="obstacle0/geom" size="2"'

HAND_EDITS: dict[str, tuple[str, str, list[str]]] = {
    "obstacle_moved": (
        OBSTACLE0,
        OBSTACLE0.replace("-10 -40 15", "-10 -38 15"),
        ["body 'obstacle0'", "pos is [-10, -38, 15] in the XML", "[-10, -40, 15] in its embedded"],
    ),
    "radius_changed": (
        GEOM0,
        GEOM0.replace('size="2"', 'size="3"'),
        ["body 'obstacle0'", "geom size is [3, 0, 0] in the XML", "[2, 0, 0] in its embedded"],
    ),
    "shape_changed": (
        GEOM0,
        GEOM0.replace('size="2"', 'type="box" size="2 2 2"'),
        ["body 'obstacle0'", "geom type is box in the XML but sphere"],
    ),
    "geom_offset": (
        GEOM0,
        GEOM0.replace('size="2"', 'pos="0 0 3" size="2"'),
        ["body 'obstacle0'", "moved or turned"],
    ),
    "drone_moved": (
        '<frame pos="-3 -43 15">',
        '<frame pos="-3 -43 18">',
        ["body 'drone0/body'", "start is [-3, -43, 18] in the XML", "[-3, -43, 15]"],
    ),
    "drone_renamed": (
        '<body name="drone1/body"',
        '<body name="drone9/body"',
        ["drone1/body must be body 2", "found none"],
    ),
    "target_moved": (
        '<body name="target" pos="7 20 15"',
        '<body name="target" pos="7 25 15"',
        ["body 'target'", "pos is [7, 25, 15] in the XML", "[7, 20, 15]"],
    ),
    "timestep_changed": (
        '<compiler angle="radian"/>',
        '<compiler angle="radian"/>\n  <option timestep="0.005"/>',
        ["timestep is 0.005 s in the XML", "timing.dt_physics 0.002 s"],
    ),
    "obstacle_added": (
        '<body name="target"',
        '<body name="rock" pos="0 0 5" mocap="true"><geom size="1"/></body>\n'
        '    <body name="target"',
        ["body 'rock' is in the XML but not in its embedded mission"],
    ),
    "obstacle_turned": (
        OBSTACLE0,
        OBSTACLE0.replace('mocap="true"', 'quat="0.9 0.1 0 0" mocap="true"'),
        ["body 'obstacle0'", "orientation (wxyz) is [0.993884, 0.110432, 0, 0] in the XML"],
    ),
    # the review's three: each was accepted and flown as edited
    "floor_moved": (
        '<geom name="floor" size="102.5 102.5 1" pos="0 -7.5 0"',
        '<geom name="floor" size="102.5 102.5 1" pos="0 -7.5 20"',
        ["geom 'floor'", "pos is [0, -7.5, 20] in the XML but [0, -7.5, 0] in the scene its"],
    ),
    "drone1_mass": (
        '<body name="drone1/body" childclass="drone1/quadrotor">\n'
        '        <inertial pos="0 0 0" mass="3.23"',
        '<body name="drone1/body" childclass="drone1/quadrotor">\n'
        '        <inertial pos="0 0 0" mass="4.5"',
        ["body 'drone1/body'", "mass is 4.5 in the XML but 3.23 in the scene its embedded"],
    ),
    "drone0_collision_size": (
        '<geom name="drone0/collision" class="drone0/collision" size="0.35 0.04"',
        '<geom name="drone0/collision" class="drone0/collision" size="0.5 0.04"',
        ["geom 'drone0/collision'", "size is [0.5, 0.04, 0] in the XML but [0.35, 0.04, 0]"],
    ),
    "drone0_collision_margin": (
        '<geom name="drone0/collision" class="drone0/collision" size="0.35 0.04"',
        '<geom name="drone0/collision" class="drone0/collision" size="0.35 0.04" margin="0.1"',
        ["geom 'drone0/collision'", "margin is 0.1 in the XML but 0 in the scene"],
    ),
    "gravity_changed": (
        '<compiler angle="radian"/>',
        '<compiler angle="radian"/>\n  <option gravity="0 0 -5"/>',
        ["option gravity is [0, 0, -5] in the XML but [0, 0, -9.81]"],
    ),
    "integrator_changed": (
        '<compiler angle="radian"/>',
        '<compiler angle="radian"/>\n  <option integrator="RK4"/>',
        ["option integrator is 1 in the XML but 0 in the scene"],
    ),
    "thrust_coefficient_changed": (
        '<numeric name="drone1/airframe/c_T" size="1" data="3.13e-05"/>',
        '<numeric name="drone1/airframe/c_T" size="1" data="4e-05"/>',
        ["numeric 'drone1/airframe/c_T': data is 4e-05 in the XML but 3.13e-05"],
    ),
    "rotor_moved": (
        '<site name="drone0/rotor1" size="0.01" pos="0.23 0 0"/>',
        '<site name="drone0/rotor1" size="0.01" pos="0.3 0 0"/>',
        ["site 'drone0/rotor1': pos is [0.3, 0, 0] in the XML but [0.23, 0, 0]"],
    ),
}


@pytest.mark.parametrize("name", list(HAND_EDITS))
def test_a_hand_edited_scene_is_refused(name: str, tmp_path: Path) -> None:
    old, new, texts = HAND_EDITS[name]
    path = _edited(tmp_path, "square_static.xml", old, new)
    with pytest.raises((SceneError, ConfigError)) as err:
        load_scene(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: ") and "\n" not in msg
    for text in texts:
        assert text in msg, msg
    assert "edit the mission .yaml and run `mjswarm build`" in msg


def test_the_cli_refuses_a_hand_edited_scene(tmp_path: Path, cli) -> None:
    path = _edited(tmp_path, "square_static.xml", GEOM0, GEOM0.replace('size="2"', 'size="2.5"'))
    rc, _, err = cli("sim", path, "--duration", "0.1", "--out", tmp_path / "run.npz")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "obstacle0" in err and "2.5" in err and "mjswarm build" in err
    assert not (tmp_path / "run.npz").exists()


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (GEOM0, GEOM0.replace('rgba="0.55 0.57 0.6 1"', 'rgba="1 0 0 1"')),  # colour
        ('castshadow="false"', 'castshadow="true" diffuse="1 1 0.8"'),  # the light
        ('<camera name="top" pos="0 0 28.6066"/>', '<camera name="top" pos="0 0 40" fovy="60"/>'),
        (  # a drawing: it collides with nothing
            '<geom name="drone0/hub" class="drone0/visual" size="0.07 0.03"',
            '<geom name="drone0/hub" class="drone0/visual" size="0.1 0.05"',
        ),
        ('<material name="floor" texture="grid"', '<material name="floor" rgba="0.5 0.5 0.5 1"'),
    ],
)
def test_cosmetic_edits_are_honoured(old: str, new: str, tmp_path: Path) -> None:
    path = _edited(tmp_path, "square_static.xml", old, new)
    scene = load_scene(path)
    assert scene.xml == path.read_text(encoding="utf-8") and new in scene.xml


def test_an_unedited_copy_loads(tmp_path: Path) -> None:
    copy_ = tmp_path / "square_static.xml"
    copy_.write_text((SCENES / "square_static.xml").read_text(encoding="utf-8"), encoding="utf-8")
    scene = load_scene(copy_)
    assert scene.mission.obstacles[0].radius == 2.0


# ------------------------------------------------------------------ finite numbers
@pytest.mark.parametrize(
    ("old", "new", "element"),
    [
        (
            GEOM0,
            GEOM0.replace('size="2"', 'pos="nan 0 0" size="2"'),
            "<geom name='obstacle0/geom'>",
        ),
        (OBSTACLE0, OBSTACLE0.replace("-10 -40 15", "-10 inf 15"), "<body name='obstacle0'>"),
        ('<frame pos="-3 -43 15">', '<frame pos="-3 -43 1e999">', "<body name='drone0/body'>"),
        ('diaginertia="0.11 0.19 0.3"', 'diaginertia="0.11 -NaN 0.3"', "<inertial>"),
    ],
)
def test_a_non_finite_number_is_refused_naming_the_element(
    old: str, new: str, element: str, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    text = (SCENES / "square_static.xml").read_text(encoding="utf-8")
    path = tmp_path / "nan.xml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert element in str(err.value) and "non-finite" in str(err.value)
    assert "XML contains" not in capfd.readouterr().err  # refused before MuJoCo reads it


def test_a_non_finite_compiled_value_is_named() -> None:
    model = load_scene(SCENES / "square_static.xml").model
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle3/geom")
    model.geom_size[gid, 0] = np.nan
    with pytest.raises(SceneError, match=r"x\.xml: geom 'obstacle3/geom': geom_size is not finite"):
        _check_finite_model(model, "x.xml")
    model.geom_size[gid, 0] = 2.0
    model.opt.timestep = np.inf
    with pytest.raises(SceneError, match=r"opt\.timestep is not finite"):
        _check_finite_model(model, "x.xml")


# ------------------------------------------------------------ the arena, the target
def test_a_start_outside_the_arena_is_refused_naming_the_drone(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["drones"]["start"][2] = [500, 0, 5]  # the arena is +-20 m
    with pytest.raises(ConfigError) as err:
        _build(m)
    msg = str(err.value)
    assert "drone2 starts at [500, 0, 5], outside the arena [-20, -20, 0] to [20, 20, 20]" in msg
    m["drones"]["start"][2] = [0, -3, 25]  # above the arena's top
    with pytest.raises(ConfigError, match="drone2 starts at .0, -3, 25., outside the arena"):
        _build(m)


@pytest.mark.parametrize(
    ("pos", "text"),
    [
        ([-6, 6, 5], "target.pos: [-6, 6, 5] is inside obstacle 'obstacle1'"),  # the box
        ([-6, 6.7, 5], "target.pos: [-6, 6.7, 5] is too close to obstacle 'obstacle1'"),
    ],
)
def test_a_target_inside_an_obstacle_is_refused_naming_it(
    pos: list[float], text: str, tiny_yaml: Path
) -> None:
    m = _tiny(tiny_yaml)
    m["target"]["pos"] = pos
    with pytest.raises(ConfigError) as err:
        _build(m)
    assert text in str(err.value) and "\n" not in str(err.value)
    m["target"]["pos"] = [-6, 6.9, 5]  # 0.4 m off the box's face: reachable
    assert "target" in _build(m)


# ------------------------------------------------------------------ orientation
def _turned_box(m: dict[str, Any], **orientation: Any) -> None:
    # a long thin wall, 4 m along x, 0.2 m thick, at (10, 0, 5)
    m["obstacles"].append(
        {"name": "slab", "shape": "box", "half_size": [2, 0.1, 2], "pos": [10, 0, 5]} | orientation
    )


def test_orientation_is_written_to_the_mocap_body_and_checked(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    _turned_box(m, euler_deg=[0, 0, 90])
    mission = mission_from_dict(copy.deepcopy(m))
    slab = mission.obstacles[2]
    np.testing.assert_allclose(slab.quat, [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    xml = _build(m)
    model, _ = _from_xml(xml)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "slab")
    np.testing.assert_allclose(model.body_quat[bid], slab.quat, atol=1e-6)
    # the same orientation as a quaternion reads the same; both at once do not
    q = dict(quat=[2 * float(x) for x in slab.quat])  # normalised when read
    m2 = _tiny(tiny_yaml)
    _turned_box(m2, **q)
    np.testing.assert_allclose(mission_from_dict(m2).obstacles[2].quat, slab.quat, atol=1e-12)
    m3 = _tiny(tiny_yaml)
    _turned_box(m3, euler_deg=[0, 0, 90], quat=[1, 0, 0, 0])
    with pytest.raises(ConfigError, match=r"obstacles\[2\]: give euler_deg or quat, not both"):
        mission_from_dict(m3)
    m3["obstacles"][2].pop("euler_deg")
    m3["obstacles"][2]["quat"] = [0, 0, 0, 0]
    with pytest.raises(ConfigError, match=r"obstacles\[2\]\.quat: must not be zero"):
        mission_from_dict(m3)


def _from_xml(xml: str) -> tuple[mujoco.MjModel, Any]:
    from mjswarm.scene.builder import model_from_xml

    return model_from_xml(xml, origin="x.xml")


def test_start_checks_honour_the_orientation(tiny_yaml: Path) -> None:
    m = _tiny(tiny_yaml)
    m["drones"]["start"][2] = [10, 1.5, 5]  # 1.4 m off the slab's face as not turned
    _turned_box(m)
    assert "slab" in _build(m)
    m = _tiny(tiny_yaml)
    m["drones"]["start"][2] = [10, 1.5, 5]  # turned 90 deg: the slab reaches y = 2
    _turned_box(m, euler_deg=[0, 0, 90])
    with pytest.raises(ConfigError, match="drone2 starts inside obstacle 'slab'"):
        _build(m)


def test_a_moving_turned_obstacle_keeps_its_orientation(tiny_yaml: Path) -> None:
    from mjswarm.scene.builder import build_scene
    from mjswarm.sim.simulation import Simulation

    m = _tiny(tiny_yaml)
    _turned_box(m, euler_deg=[10, 20, 30])
    m["obstacles"][2]["motion"] = {"type": "linear", "velocity": [0, 1, 0]}
    sim = Simulation(build_scene(mission_from_dict(m)))
    slab = sim.mission.obstacles[2]
    mocap = int(sim.model.body_mocapid[mujoco.mj_name2id(sim.model, 1, "slab")])
    sim.run(0.5)
    assert sim.data.mocap_pos[mocap][1] == pytest.approx(0.5, abs=0.02)  # it moved ...
    np.testing.assert_allclose(sim.data.mocap_quat[mocap], slab.quat, atol=1e-12)  # not turned


def test_a_turned_scene_round_trips_and_a_turn_edited_by_hand_is_refused(
    tiny_yaml: Path,
) -> None:
    m = _tiny(tiny_yaml)
    _turned_box(m, euler_deg=[0, 0, 90])
    xml = _build(m)
    _, mission = _from_xml(xml)
    np.testing.assert_allclose(mission.obstacles[2].outline().max(axis=0), [0.1, 2.0], atol=1e-9)
    line = next(x for x in xml.splitlines() if 'name="slab"' in x and "<body" in x)
    turned = line.replace('quat="0.707107 0 0 0.707107"', 'quat="1 0 0 0"')
    assert turned != line
    with pytest.raises(SceneError, match="body 'slab': orientation .wxyz. is .1, 0, 0, 0. in the"):
        _from_xml(xml.replace(line, turned))


# ----------------------------------------------------------------------- meshes
def test_a_mesh_scene_is_self_contained_and_its_points_are_checked(
    tiny_yaml: Path, tmp_path: Path
) -> None:
    import trimesh

    from mjswarm.sim.simulation import scene_geoms

    folder = tmp_path / "mission"
    folder.mkdir()
    a = trimesh.creation.box(extents=[1, 1, 2])
    b = trimesh.creation.icosphere(subdivisions=1, radius=0.8)
    b.apply_translation([3, 0, 0])
    trimesh.util.concatenate([a, b]).export(folder / "pair.stl")
    m = _tiny(tiny_yaml)
    m["obstacles"].append(
        {
            "name": "pair",
            "shape": "mesh",
            "file": "pair.stl",
            "pos": [9, -9, 5],
            "euler_deg": [0, 0, 30],
        }
    )
    src = folder / "m.yaml"
    src.write_text(yaml.safe_dump(m), encoding="utf-8")
    scene = load_scene(src)
    model = scene.model
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "pair")
    assert model.body_geomnum[bid] == 2  # one mesh geom per piece
    assert {
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
        for g in range(model.body_geomadr[bid], model.body_geomadr[bid] + 2)
    } == {"pair/part0", "pair/part1"}
    # the scene loads with no mesh file anywhere near it
    out = tmp_path / "elsewhere" / "scene.xml"
    out.parent.mkdir()
    out.write_text(scene.xml, encoding="utf-8")
    (folder / "pair.stl").unlink()
    loaded = load_scene(out)
    np.testing.assert_allclose(
        loaded.mission.obstacles[2].geometry.vertices,
        scene.mission.obstacles[2].geometry.vertices,
    )
    # the simulation takes both parts as the obstacle's geoms
    geoms = scene_geoms(loaded.model, loaded.mission)
    assert len(geoms.obstacles[2]) == 2
    # a point of a mesh edited by hand is refused
    text = out.read_text(encoding="utf-8")
    mesh_line = next(x for x in text.splitlines() if '<mesh name="pair/mesh0"' in x)
    first = mesh_line.split('vertex="', 1)[1].split(" ", 1)[0]
    edited = mesh_line.replace(f'vertex="{first} ', f'vertex="{float(first) + 0.3:g} ', 1)
    out.write_text(text.replace(mesh_line, edited), encoding="utf-8")
    with pytest.raises(
        SceneError, match=r"geom 'pair/part0': mesh point 0 \(body frame\) is \[-0\.2, "
    ):
        load_scene(out)


def test_a_generated_scene_with_long_numbers_loads_back(tmp_path: Path) -> None:
    # sizes with more digits than MJCF text keeps (6): the masses derived from them (r^3)
    # differ by about 1.5e-5 between the XML and the rebuilt scene, which is no edit
    data = yaml.safe_load((SCENES / "square_static.yaml").read_text(encoding="utf-8"))
    for k, ob in enumerate(data["obstacles"]):
        ob["radius"] = 1.2345678 + 0.1111117 * k
    path = tmp_path / "long.xml"
    path.write_text(build_xml(mission_from_dict(data)), encoding="utf-8")
    scene = load_scene(path)
    assert scene.mission.obstacles[0].radius == pytest.approx(1.2345678)
    # a real edit of one of those sizes is still refused
    text = path.read_text(encoding="utf-8")
    first = scene.mission.obstacles[0]
    shown = f'size="{first.radius:.6g}"'
    assert shown in text
    edited = tmp_path / "edited.xml"
    edited.write_text(text.replace(shown, f'size="{first.radius * 1.001:.6g}"', 1), "utf-8")
    with pytest.raises(SceneError, match="obstacle0"):
        load_scene(edited)
