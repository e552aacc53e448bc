"""Obstacle shapes: exact distances, insets and outlines, worked out by hand, turned or not.

- capsule and ellipsoid distances at points with closed-form answers; the ellipsoid's
  numeric root also against the optimality conditions of the nearest point and a dense
  sampling of its surface;
- a box given as a mesh against the box's closed form, turned; a random rock against a
  dense sampling of its hull's surface;
- mesh files in every format read, split into their pieces, non-convex pieces refused
  (or hulled with ``hull: true``), bad input refused with one-line messages;
- outlines from above of turned shapes against their known shadows.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from mjswarm.errors import ConfigError
from mjswarm.rotations import euler_to_quat, quat_to_mat
from mjswarm.scene.mission import mission_from_dict
from mjswarm.settings import settings_from_mapping
from mjswarm.world.shapes import (
    SHAPES,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    Mesh,
    Sphere,
    half_width,
)

CUBE = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]


def _rot(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return quat_to_mat(euler_to_quat(np.deg2rad([roll, pitch, yaw])))


# ----------------------------------------------------------------------- capsule
def test_capsule_distance_side_caps_inside() -> None:
    c = Capsule(radius=0.5, half_height=2.0)
    pts = np.array(
        [
            [1.5, 0.0, 0.0],  # 1 m off the side
            [0.0, 0.0, 3.0],  # 0.5 m above the top cap
            [0.6, 0.8, 3.0],  # off the cap, diagonally: |(0.6, 0.8, 1)| - 0.5
            [0.0, 0.3, -1.0],  # inside: 0.2 m from the side
            [0.0, 0.0, 2.3],  # inside the cap: 0.2 m below its top
        ]
    )
    np.testing.assert_allclose(
        c.distance(pts), [1.0, 0.5, math.sqrt(2.0) - 0.5, -0.2, -0.2], atol=1e-12
    )
    assert c.inset == 0.5 and c.bounding_radius == 2.5 and c.geom_size == (0.5, 2.0)


# --------------------------------------------------------------------- ellipsoid
def test_ellipsoid_distance_at_points_with_closed_forms() -> None:
    e = Ellipsoid(radii=[3.0, 2.0, 1.0])
    pts = np.array(
        [
            [4.0, 0.0, 0.0],  # 1 m beyond the end of the long axis
            [0.0, -2.5, 0.0],  # 0.5 m beyond the middle axis
            [0.0, 0.0, 0.0],  # the centre: the nearest surface is the short axis' end
            [0.0, 0.0, 1.0],  # on the surface
            [0.5, 0.0, 0.0],  # inside, on the long axis: nearest point off the axis
        ]
    )
    # from (0.5, 0, 0) the nearest point is (9 * 0.5 / 8, 0, sqrt(1 - (x0 / 3)^2))
    # (the root t = -c^2 of the nearest-point condition, Eberly's degenerate case)
    x0 = 9 * 0.5 / 8
    inner = -math.hypot(x0 - 0.5, math.sqrt(1 - (x0 / 3) ** 2))
    np.testing.assert_allclose(e.distance(pts), [1.0, 0.5, -1.0, 0.0, inner], atol=1e-12)
    # a sphere given as an ellipsoid is the sphere
    rng = np.random.default_rng(0)
    p = rng.uniform(-3, 3, (50, 3))
    np.testing.assert_allclose(
        Ellipsoid(radii=[1.5] * 3).distance(p), Sphere(radius=1.5).distance(p), atol=1e-12
    )


@pytest.mark.parametrize("radii", [(3.0, 2.0, 1.0), (0.5, 4.0, 1.5), (2.0, 2.0, 0.7)])
def test_ellipsoid_nearest_point_is_optimal(radii: tuple[float, float, float]) -> None:
    e = np.asarray(radii)
    shape = Ellipsoid(radii=radii)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.6, 1.6, (300, 3)) * e
    pts[:40, 2] = 0.0  # on the principal planes, where the root needs care
    pts[40:70, 0] = 0.0
    pts[70:80, :2] = 0.0
    d = shape.distance(pts)
    inside = np.sum((pts / e) ** 2, axis=1) < 1
    assert np.array_equal(d < 0, inside)
    # a dense sampling of the surface: no sample is nearer than the distance
    u = rng.normal(size=(200_000, 3))
    surface = u / np.linalg.norm(u, axis=1, keepdims=True) * e
    for p, dist in zip(pts[::10], d[::10]):
        sampled = np.min(np.linalg.norm(surface - p, axis=1))
        assert abs(dist) <= sampled + 1e-9
        assert sampled - abs(dist) < 0.02  # and the sampling comes close to it


def test_ellipsoid_inset_is_the_smallest_osculating_sphere() -> None:
    a, b, c = 3.0, 2.0, 1.0
    e = Ellipsoid(radii=[b, a, c])  # the long axis along y
    r = e.inset
    assert r == pytest.approx(c**2 / a)
    # the sphere of radius r touching the end of the long axis lies inside ...
    u = np.random.default_rng(2).normal(size=(5000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    centre = np.array([0.0, a - r, 0.0])
    assert np.max(e.distance(centre + r * u)) <= 1e-9
    # ... and a slightly larger one there pokes out
    big = 1.05 * r
    assert np.max(e.distance(np.array([0.0, a - big, 0.0]) + big * u)) > 0


# -------------------------------------------------------------------------- mesh
@pytest.mark.parametrize("euler", [(0, 0, 0), (30, -20, 70)])
def test_a_box_given_as_a_mesh_is_the_box(euler: tuple[float, float, float]) -> None:
    half = np.array([1.0, 2.0, 0.5])
    mesh = Mesh(parts=[(np.array(CUBE) * half).tolist()])
    box = Box(half_size=half.tolist())
    rot = _rot(*euler)
    rng = np.random.default_rng(3)
    world = rng.uniform(-4, 4, (400, 3))
    local = world @ rot  # rot^T p: the same points in the shape's frame
    want = box.distance(local)
    got = mesh.distance(local)
    outside = want > 0
    np.testing.assert_allclose(got[outside], want[outside], atol=1e-9)
    np.testing.assert_allclose(got[~outside], want[~outside], atol=1e-9)  # one part: exact
    assert mesh.inset == pytest.approx(box.inset, abs=1e-7)  # its largest inner ball
    assert mesh.bounding_radius == pytest.approx(box.bounding_radius)


def test_a_random_rock_against_its_sampled_surface() -> None:
    rng = np.random.default_rng(4)
    rock = Mesh(parts=[rng.normal(size=(30, 3)).tolist()])
    (part,) = rock.hulls
    tri = part.vertices[part.faces]  # (F, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    face = rng.choice(len(tri), size=100_000, p=area / area.sum())
    w = rng.uniform(size=(100_000, 2))
    w = np.where(w.sum(axis=1, keepdims=True) > 1, 1 - w, w)
    t = tri[face]
    surface = t[:, 0] + w[:, :1] * (t[:, 1] - t[:, 0]) + w[:, 1:] * (t[:, 2] - t[:, 0])
    pts = rng.uniform(-4, 4, (60, 3))
    d = rock.distance(pts)
    for p, dist in zip(pts, d):
        sampled = np.min(np.linalg.norm(surface - p, axis=1))
        if dist > 0:
            assert dist <= sampled + 1e-9 and sampled - dist < 0.05
    inside = np.all(pts @ part.normals.T <= part.offsets, axis=1)
    assert np.array_equal(d < 0, inside)


def test_two_parts_are_their_union() -> None:
    left = (np.array(CUBE) + [-2.0, 0, 0]).tolist()
    right = (np.array(CUBE) + [2.0, 0, 0]).tolist()
    m = Mesh(parts=[left, right])
    assert len(m.hulls) == 2
    np.testing.assert_allclose(
        m.distance(np.array([[0, 0, 0], [4, 0, 0], [-2, 0, 0], [-2, 3, 0]])),
        [1.0, 1.0, -1.0, 2.0],
        atol=1e-9,
    )
    assert m.inset == pytest.approx(1.0, abs=1e-7)
    assert m.bounding_radius == pytest.approx(math.sqrt(9 + 1 + 1))


@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".glb"])
def test_mesh_files_of_every_format_are_read(suffix: str, tmp_path: Path) -> None:
    a = trimesh.creation.box(extents=[2, 2, 2])
    b = trimesh.creation.box(extents=[1, 1, 1])
    b.apply_translation([4, 0, 0])
    path = tmp_path / f"two{suffix}"
    trimesh.util.concatenate([a, b]).export(path)
    m = Mesh(file=str(path), scale=2.0)
    assert len(m.hulls) == 2  # one convex part per connected piece
    np.testing.assert_allclose(
        m.distance(np.array([[0, 0, 0], [8, 0, 0], [4, 0, 0]])), [-2.0, -1.0, 2.0], atol=1e-6
    )
    assert m.inset == pytest.approx(1.0, abs=1e-6)  # the smaller box, scaled
    # the file-free form holds the scaled points: the small box spans x in [7, 9]
    parts = m.inline()["parts"]
    assert len(parts) == 2 and max(p[0] for q in parts for p in q) == pytest.approx(9.0)


def test_a_non_convex_piece_is_refused_or_hulled(tmp_path: Path) -> None:
    ring = trimesh.creation.annulus(r_min=0.5, r_max=1.0, height=1.0)
    path = tmp_path / "ring.stl"
    ring.export(path)
    with pytest.raises(ConfigError, match=r"file: piece 0 of .*ring\.stl'?: is not convex"):
        Mesh(file=str(path))
    hulled = Mesh(file=str(path), hull=True)
    # the hole is filled: its centre is inside the hull, half a metre from the side
    assert hulled.distance(np.zeros((1, 3)))[0] == pytest.approx(-0.5, abs=0.01)


@pytest.mark.parametrize(
    ("keys", "text"),
    [
        ({}, "file: give either file"),
        ({"file": "a.obj", "parts": [CUBE]}, "file: give either file"),
        ({"file": "nowhere.obj"}, "file: no such mesh file 'nowhere.obj'"),
        ({"file": "rock.fbx"}, "file: 'rock.fbx' is not a mesh file this reads"),
        ({"parts": [[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]]}, "parts[0]: its points span"),
        ({"parts": [[[0, 0, 0], [1, 0, 0]]]}, "parts[0]: a convex part needs at least 4"),
        ({"parts": [[[0, 0, "x"]] * 4]}, "parts[0]: expected numbers"),
        ({"parts": [CUBE], "scale": -1}, "scale: must be > 0, got -1"),
        ({"parts": [CUBE], "scale": [1, 0, 1]}, "scale: must be > 0"),
        ({"parts": [CUBE], "hull": "yes"}, "hull: expected true or false"),
    ],
)
def test_bad_mesh_keys_are_one_line_errors(keys: dict, text: str) -> None:
    with pytest.raises(ConfigError) as err:
        settings_from_mapping(Mesh, keys, "obstacles[0]")
    msg = str(err.value)
    assert msg.startswith("obstacles[0].") and text in msg and "\n" not in msg, msg


def test_mesh_files_are_read_from_the_mission_folder_and_embedded(
    tmp_path: Path, tiny_yaml: Path
) -> None:
    import yaml

    folder = tmp_path / "mission"
    folder.mkdir()
    trimesh.creation.box(extents=[1, 1, 1]).export(folder / "block.obj")
    m = yaml.safe_load(tiny_yaml.read_text(encoding="utf-8"))
    m["obstacles"].append({"shape": "mesh", "file": "block.obj", "pos": [9, -9, 5]})
    mission = mission_from_dict(m, base=folder)
    assert mission.obstacles[2].geometry.distance(np.zeros((1, 3)))[0] == pytest.approx(-0.5)
    embedded = mission.source["obstacles"][2]
    assert "file" not in embedded and len(embedded["parts"]) == 1
    again = mission_from_dict(mission.source)  # needs no file
    np.testing.assert_allclose(
        again.obstacles[2].geometry.vertices, mission.obstacles[2].geometry.vertices
    )
    with pytest.raises(ConfigError, match="no such mesh file"):
        mission_from_dict(m, base=tmp_path)


# ----------------------------------------------------------------------- outlines
def _extent(outline: np.ndarray) -> np.ndarray:
    return outline.max(axis=0) - outline.min(axis=0)


def test_outlines_of_turned_shapes_are_their_shadows() -> None:
    box = Box(half_size=[1.0, 2.0, 3.0])
    np.testing.assert_allclose(_extent(box.outline(_rot(0, 0, 90))), [4.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(_extent(box.outline(_rot(0, 90, 0))), [6.0, 4.0], atol=1e-12)
    # a capsule laid along x: a stadium 2 (hh + r) long, 2 r wide
    cap = Capsule(radius=0.5, half_height=2.0)
    np.testing.assert_allclose(_extent(cap.outline(_rot(0, 90, 0))), [5.0, 1.0], atol=1e-9)
    assert half_width(cap.outline(_rot(0, 90, 0))) == pytest.approx(0.5, rel=2e-3)
    # a cylinder on its side: a rectangle
    cyl = Cylinder(radius=0.5, half_height=2.0)
    np.testing.assert_allclose(_extent(cyl.outline(_rot(90, 0, 0))), [1.0, 4.0], atol=1e-9)
    # an ellipsoid turned about z: its shadow's extents are 2 sqrt(a^2 c^2 + b^2 s^2) ...
    ell = Ellipsoid(radii=[3.0, 1.0, 2.0])
    a, b, t = 3.0, 1.0, math.radians(30)
    want = 2 * math.sqrt((a * math.cos(t)) ** 2 + (b * math.sin(t)) ** 2)
    assert _extent(ell.outline(_rot(0, 0, 30)))[0] == pytest.approx(want, rel=1e-3)
    # ... and pitched 90 deg its z semi-axis lies along x
    np.testing.assert_allclose(_extent(ell.outline(_rot(0, 90, 0))), [4.0, 2.0], rtol=1e-3)
    # a mesh: the hull of its turned points' shadow
    cube = Mesh(parts=[CUBE])
    assert _extent(cube.outline(_rot(0, 0, 45)))[0] == pytest.approx(2 * math.sqrt(2))
    # not turned: the shape's own outline
    np.testing.assert_array_equal(box.outline(), [[-1, -2], [1, -2], [1, 2], [-1, 2]])


def test_half_width_is_half_the_smallest_width() -> None:
    assert half_width(np.array([[0, 0], [4, 0], [4, 1], [0, 1]])) == pytest.approx(0.5)
    assert half_width(Sphere(radius=2.0).outline()) == pytest.approx(2.0, rel=1e-3)
    tri = np.array([[0, 0], [2, 0], [1, math.sqrt(3)]])  # equilateral: its height
    assert half_width(tri) == pytest.approx(math.sqrt(3) / 2)


def test_every_registered_shape_is_complete() -> None:
    examples = {
        "sphere": {"radius": 1.0},
        "box": {"half_size": [1, 2, 3]},
        "cylinder": {"radius": 1.0, "half_height": 2.0},
        "capsule": {"radius": 1.0, "half_height": 2.0},
        "ellipsoid": {"radii": [1, 2, 3]},
        "mesh": {"parts": [CUBE]},
    }
    assert set(examples) <= set(SHAPES)
    for name, keys in examples.items():
        shape = settings_from_mapping(SHAPES.get(name), keys, name)
        assert 0 < shape.inset <= shape.bounding_radius
        assert shape.distance(np.zeros((1, 3)))[0] < 0  # the origin is inside each
        far = np.array([[0.0, 0.0, shape.bounding_radius + 1.0]])
        assert shape.distance(far)[0] >= 1.0 - 1e-9
        assert shape.outline(_rot(10, 20, 30)).shape[1] == 2
