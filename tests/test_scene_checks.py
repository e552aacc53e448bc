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
