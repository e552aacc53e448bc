"""The geometry query against hand-derived distances.

A "drone" here is a small sphere probe of radius ``RP``, so the distance from it to a
shape is the distance from its centre to the shape's surface minus ``RP``; those
point-to-surface distances and nearest points have closed forms for spheres, boxes,
capsules and cylinders, which the tests evaluate in the shape's own frame after a random
rotation. A mesh is checked against trimesh's closest-point query on the same mesh.
"""

from __future__ import annotations

import sys

import mujoco
import numpy as np
import pytest

from mjswarm.rotations import quat_to_mat
from mjswarm.world.geometry import GeometryQuery, Proximity

RP = 0.2  # probe radius [m]
RANGE = 6.0


def _random_quat(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _closest_local(kind: str, size: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, float]:
    """Nearest surface point and signed distance of point ``p``, in the shape's frame."""
    if kind == "sphere":
        r = np.linalg.norm(p)
        return p / r * size[0], r - size[0]
    if kind == "box":
        h = size[:3]
        q = np.clip(p, -h, h)
        if np.any(np.abs(p) > h):
            return q, float(np.linalg.norm(p - q))
        raise AssertionError("probe inside the box: not generated")
    if kind == "capsule":
        r, half = size[0], size[1]
        c = np.array([0.0, 0.0, np.clip(p[2], -half, half)])
        d = np.linalg.norm(p - c)
        return c + (p - c) / d * r, d - r
    if kind == "cylinder":
        r, half = size[0], size[1]
        rho = np.hypot(p[0], p[1])
        radial = p[:2] / rho if rho > 0 else np.array([1.0, 0.0])
        q = np.array([*(radial * min(rho, r)), np.clip(p[2], -half, half)])
        if rho > r or abs(p[2]) > half:
            return q, float(np.linalg.norm(p - q))
        raise AssertionError("probe inside the cylinder: not generated")
    raise AssertionError(kind)


SHAPES = {
    "sphere": np.array([1.3, 0.0, 0.0]),
    "box": np.array([0.6, 1.4, 3.0]),
    "capsule": np.array([0.4, 2.0, 0.0]),
    "cylinder": np.array([0.5, 6.0, 0.0]),
}


def _scene(kind: str, size: np.ndarray, quat: np.ndarray, probes: np.ndarray) -> mujoco.MjModel:
    s = " ".join(f"{v:g}" for v in size[: {"sphere": 1, "box": 3}.get(kind, 2)])
    q = " ".join(f"{v:.17g}" for v in quat)
    bodies = "".join(
        f'<body name="p{i}" pos="{x:.17g} {y:.17g} {z:.17g}"><freejoint/>'
        f'<geom name="probe{i}" type="sphere" size="{RP}" contype="1" conaffinity="3"/></body>'
        for i, (x, y, z) in enumerate(probes)
    )
    return mujoco.MjModel.from_xml_string(
        "<mujoco><option gravity='0 0 0'/><worldbody>"
        '<geom name="floor" type="plane" size="50 50 1" pos="0 0 -20" contype="2" conaffinity="1"/>'
        f"{bodies}"
        f'<body name="obstacle" mocap="true" quat="{q}">'
        f'<geom name="shape" type="{kind}" size="{s}" contype="1" conaffinity="1"/></body>'
        "</worldbody></mujoco>"
    )


def _query(model: mujoco.MjModel, n: int) -> tuple[GeometryQuery, mujoco.MjData]:
    gid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)  # noqa: E731
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    query = GeometryQuery(
        model,
        drone_geoms=[gid(f"probe{i}") for i in range(n)],
        obstacle_geoms=[[gid("shape")]],
        floor_geom=gid("floor"),
        range=RANGE,
    )
    return query, data


def _outside_probes(kind: str, size: np.ndarray, rng: np.random.Generator, k: int) -> np.ndarray:
    """Local probe centres between RP + 0.05 and RANGE - 0.5 from the surface."""
    out = []
    while len(out) < k:
        p = rng.uniform(-8.0, 8.0, size=3)
        try:
            _, d = _closest_local(kind, size, p)
        except AssertionError:
            continue
        if RP + 0.05 < d < RANGE - 0.5:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("kind", sorted(SHAPES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_distance_and_direction_match_the_closed_form(kind: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    size = SHAPES[kind]
    quat = _random_quat(rng)
    rot = quat_to_mat(quat)  # world_R_shape
    local = _outside_probes(kind, size, rng, 5)
    # keep the probes apart from each other, so that only the shape is in range
    local = local[np.argsort(local[:, 0])]
    world = local @ rot.T
    pairs_apart = np.linalg.norm(world[:, None] - world[None], axis=-1) + np.eye(len(world)) * 99
    model = _scene(kind, size, quat, world)
    query, data = _query(model, len(world))
    prox = query.query(data)
    obs = prox.obstacles
    assert sorted(obs.drone.tolist()) == list(range(len(world)))
    for k in range(len(obs)):
        i = int(obs.drone[k])
        q_local, d_point = _closest_local(kind, size, local[i])
        assert obs.dist[k] == pytest.approx(d_point - RP, abs=1e-6)
        q_world = rot @ q_local
        np.testing.assert_allclose(obs.point_other[k], q_world, atol=1e-5)
        expected_dir = (q_world - world[i]) / np.linalg.norm(q_world - world[i])
        np.testing.assert_allclose(obs.direction[k], expected_dir, atol=1e-5)
        np.testing.assert_allclose(obs.point_drone[k], world[i] + RP * expected_dir, atol=1e-5)
    # drone-drone pairs: sphere probes, so centre distance minus two radii
    drones = prox.drones
    for k in range(len(drones)):
        i, j = int(drones.drone[k]), int(drones.other[k])
        assert i < j
        assert drones.dist[k] == pytest.approx(pairs_apart[i, j] - 2 * RP, abs=1e-9)
    within = (pairs_apart - 2 * RP < RANGE) & np.triu(np.ones_like(pairs_apart, bool), 1)
    assert len(drones) == int(within.sum())


def test_overlap_gives_a_negative_distance_and_the_floor_is_a_surface() -> None:
    size = np.array([1.0, 0.0, 0.0])
    probes = np.array([[0.5, 0.0, 0.0], [0.0, 30.0, -16.0]])
    model = _scene("sphere", size, np.array([1.0, 0, 0, 0]), probes)
    query, data = _query(model, 2)
    prox = query.query(data)
    assert prox.obstacles.drone.tolist() == [0]
    assert prox.obstacles.dist[0] == pytest.approx(0.5 - 1.0 - RP, abs=1e-9)  # penetration
    np.testing.assert_allclose(prox.obstacles.direction[0], [-1.0, 0.0, 0.0], atol=1e-9)
    # probe 1 hovers 4 m above the floor at z = -20
    assert prox.floor.drone.tolist() == [1]
    assert prox.floor.dist[0] == pytest.approx(4.0 - RP, abs=1e-9)
    np.testing.assert_allclose(prox.floor.direction[0], [0.0, 0.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(prox.floor.point_other[0], [0.0, 30.0, -20.0], atol=1e-9)
    surfaces = prox.surfaces
    assert sorted(zip(surfaces.drone.tolist(), surfaces.other.tolist())) == [(0, 0), (1, 1)]
    np.testing.assert_array_equal(prox.obstacles.nearest(2), [prox.obstacles.dist[0], np.inf])


def test_pairs_beyond_the_range_are_not_listed_and_the_simulation_is_not_touched() -> None:
    size = np.array([1.0, 0.0, 0.0])
    probes = np.array([[1.0 + RP + RANGE + 0.1, 0.0, 0.0]])
    model = _scene("sphere", size, np.array([1.0, 0, 0, 0]), probes)
    query, data = _query(model, 1)
    before = data.qpos.copy()
    prox = query.query(data)
    assert len(prox.pairs) == 0
    assert data.ncon == 0  # the simulation's own data has no query contacts
    np.testing.assert_array_equal(data.qpos, before)
    assert model.geom_gap.max() == 0.0  # the model passed in is not changed


def test_a_mesh_matches_trimesh_closest_point() -> None:
    trimesh = pytest.importorskip("trimesh")
    rng = np.random.default_rng(4)
    # a lopsided convex solid: MuJoCo moves such a mesh to its inertial frame and puts the
    # geom where the surface stays in place, so the world surface is the mesh as written
    mesh = trimesh.convex.convex_hull(rng.normal(size=(40, 3)) * [1.0, 0.6, 2.0] + [0.5, 0, 0])
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.add_mesh(
        name="rock", uservert=mesh.vertices.ravel().tolist(), userface=mesh.faces.ravel().tolist()
    )
    body = spec.worldbody.add_body(name="obstacle", mocap=True)
    body.add_geom(name="shape", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="rock")
    probes = np.array([[4.0, 0.5, 0.2], [-0.4, 3.5, 1.0], [0.3, -0.2, 6.0]])
    probes += rng.normal(scale=0.1, size=probes.shape)
    for i, p in enumerate(probes):
        b = spec.worldbody.add_body(name=f"p{i}", pos=p.tolist())
        b.add_freejoint()
        b.add_geom(name=f"probe{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RP, 0, 0])
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50, 50, 1], pos=[0, 0, -20]
    )
    model = spec.compile()
    query, data = _query(model, len(probes))
    prox = query.query(data)
    shape = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "shape")
    assert np.linalg.norm(data.geom_xpos[shape]) > 0.1  # recentred: the test means something
    local = probes
    tris = mesh.triangles  # (F, 3, 3)
    closest = np.empty_like(local)
    for i, p in enumerate(local):  # trimesh's closest point on every triangle, then the nearest
        on_tri = trimesh.triangles.closest_point(tris, np.tile(p, (len(tris), 1)))
        closest[i] = on_tri[np.argmin(np.linalg.norm(on_tri - p, axis=1))]
    distance = np.linalg.norm(closest - local, axis=1)
    order = np.argsort(prox.obstacles.drone)
    assert prox.obstacles.drone[order].tolist() == [0, 1, 2]
    np.testing.assert_allclose(prox.obstacles.dist[order], distance - RP, atol=1e-6)
    np.testing.assert_allclose(prox.obstacles.point_other[order], closest, atol=1e-5)


# The drone's own shape, a flat disc: these pairs go through MuJoCo's general convex
# narrow phase, whose depth estimate on gap-inflated shapes was wrong by up to metres.
DISC_R, DISC_H = 0.2, 0.03  # disc radius and half thickness [m]
RANGES = [0.5, 2.0, 5.0, 8.0, 10.0, 20.0]


def _disc_scene(other: str, *, pos: list[float], euler_deg: list[float]) -> mujoco.MjModel:
    """A disc ``d0`` at the origin (axis up, pitched by ``euler_deg``) and ``other`` fixed."""
    e = " ".join(f"{v:.17g}" for v in euler_deg)
    p = " ".join(f"{v:.17g}" for v in pos)
    return mujoco.MjModel.from_xml_string(
        "<mujoco><compiler angle='degree'/><worldbody>"
        f"<body name='d0' euler='{e}'><freejoint/>"
        f"<geom name='disc0' type='cylinder' size='{DISC_R} {DISC_H}'/></body>"
        f"<body name='o' pos='{p}'>{other}</body>"
        "</worldbody></mujoco>"
    )


def _disc_query(model: mujoco.MjModel, range_: float, *, drones: int) -> Proximity:
    gid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)  # noqa: E731
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    if drones == 2:
        q = GeometryQuery(
            model, drone_geoms=[gid("disc0"), gid("disc1")], obstacle_geoms=[], range=range_
        )
    else:
        q = GeometryQuery(
            model, drone_geoms=[gid("disc0")], obstacle_geoms=[[gid("shape")]], range=range_
        )
    return q.query(data)


@pytest.mark.parametrize("range_", RANGES)
@pytest.mark.parametrize("gap", [-0.01, 0.0005, 0.3])
def test_two_discs_read_their_overlap_or_gap_at_any_range(range_: float, gap: float) -> None:
    # the second disc stands upright (axis along x) beside the first's rim: its near face
    # is at x = 0.22 - DISC_H + ..., so the surfaces are ``gap`` apart along x
    x = DISC_R + DISC_H + gap
    other = (
        f"<freejoint/><geom name='disc1' type='cylinder' size='{DISC_R} {DISC_H}' euler='0 90 0'/>"
    )
    model = _disc_scene(other, pos=[x, 0.0, 0.0], euler_deg=[0.0, 0.0, 0.0])
    prox = _disc_query(model, range_, drones=2)
    pairs = prox.drones
    assert pairs.drone.tolist() == [0] and pairs.other.tolist() == [1]
    assert pairs.dist[0] == pytest.approx(gap, abs=1e-6)
    np.testing.assert_allclose(pairs.direction[0], [1.0, 0.0, 0.0], atol=1e-6)
    assert pairs.point_drone[0][0] == pytest.approx(DISC_R, abs=1e-6)
    assert pairs.point_other[0][0] == pytest.approx(DISC_R + gap, abs=1e-6)


@pytest.mark.parametrize("range_", RANGES)
@pytest.mark.parametrize("gap", [-0.004, 0.3, 1.5])
def test_a_tilted_disc_against_a_wall_reads_its_distance_at_any_range(
    range_: float, gap: float
) -> None:
    # the disc pitched 25 deg about y reaches r cos + h sin along x; the wall's face is
    # the plane x = reach + gap
    tilt = np.radians(25.0)
    reach = DISC_R * np.cos(tilt) + DISC_H * np.sin(tilt)
    wall = "<geom name='shape' type='box' size='0.5 3 3'/>"
    model = _disc_scene(wall, pos=[reach + gap + 0.5, 0.0, 0.0], euler_deg=[0.0, 25.0, 0.0])
    prox = _disc_query(model, range_, drones=1)
    obs = prox.obstacles
    if gap >= range_:
        assert len(obs) == 0
        return
    assert obs.drone.tolist() == [0] and obs.other.tolist() == [0]
    assert obs.dist[0] == pytest.approx(gap, abs=1e-6)
    np.testing.assert_allclose(obs.direction[0], [1.0, 0.0, 0.0], atol=1e-6)
    assert obs.point_other[0][0] == pytest.approx(reach + gap, abs=1e-6)


@pytest.mark.parametrize("range_", RANGES)
@pytest.mark.parametrize("gap", [0.1, 0.3, 2.0])
def test_a_tilted_disc_beside_a_bar_reads_its_distance_at_any_range(
    range_: float, gap: float
) -> None:
    # a horizontal capsule (radius 0.3, along y through x = x0, z = 0) is the set within
    # 0.3 of its axis; the disc (pitched 60 deg about y) spans y = +-0.2, inside the bar's
    # length, so the distance is the xz-plane distance from (x0, 0) to the disc's
    # rectangular section (half sides DISC_R along x' = (cos, -sin), DISC_H along
    # z' = (sin, cos)), minus 0.3
    tilt = np.radians(60.0)
    x0 = DISC_R * np.cos(tilt) + DISC_H * np.sin(tilt) + gap + 0.3
    u, w = x0 * np.cos(tilt), x0 * np.sin(tilt)
    expected = float(np.hypot(max(abs(u) - DISC_R, 0.0), max(abs(w) - DISC_H, 0.0))) - 0.3
    bar = "<geom name='shape' type='capsule' size='0.3 2' euler='90 0 0'/>"
    model = _disc_scene(bar, pos=[x0, 0.0, 0.0], euler_deg=[0.0, 60.0, 0.0])
    obs = _disc_query(model, range_, drones=1).obstacles
    if expected >= range_:
        assert len(obs) == 0
        return
    assert obs.dist[0] == pytest.approx(expected, abs=1e-6)
    # the nearest point on the bar lies on the line from the axis towards the disc
    to_axis = np.array([x0, 0.0, 0.0]) - obs.point_other[0]
    assert np.linalg.norm(to_axis) == pytest.approx(0.3, abs=1e-6)
    np.testing.assert_allclose(obs.direction[0], to_axis / 0.3, atol=1e-5)


def test_what_a_hook_keeps_stays_as_it_was(monkeypatch: pytest.MonkeyPatch) -> None:
    """The state copies, the instants' obstacles and targets and the query's pairs are rows
    of arrays made many instants at a time: a kept one is never written again, however far
    the run goes (the rows made 16 instants and 64 contacts at a time here, so that the run
    crosses many), and each equals what the simulation held at its instant."""
    from mjswarm.experiments.runs import prepare
    from mjswarm.sim import simulation
    from mjswarm.world import geometry

    monkeypatch.setattr(simulation, "_WORLD_BYTES", 1)  # 16 rows at a time
    monkeypatch.setattr(geometry, "_ROWS", 1)
    sim = simulation.Simulation(prepare("scenes/hexagon_dynamic.xml"))
    kept = []
    for tick in range(120):
        sim.step()
        state, world = sim.drone_state(), sim.world_state()
        pairs = world.proximity.pairs
        assert len(pairs) > 0
        np.testing.assert_array_equal(state.pos, sim.data.qpos[: 7 * sim.n].reshape(-1, 7)[:, :3])
        mocap = sim.data.mocap_pos[sim._obstacle_mocap]
        np.testing.assert_array_equal(world.obstacle_pos, mocap)
        arrays: tuple[np.ndarray, ...] = (state.pos, state.quat, state.vel, state.omega)
        arrays += (world.obstacle_pos,)
        arrays += (world.obstacle_vel, world.target_pos, pairs.dist, pairs.point_drone)
        if tick % 7 == 0:
            kept.append((arrays, tuple(a.copy() for a in arrays)))
    assert sim._world_used < 16 and len(kept) > 16  # the run crossed several sets of rows
    for arrays, copies in kept:
        for a, c in zip(arrays, copies, strict=True):
            np.testing.assert_array_equal(a, c)


def test_the_compiled_call_of_mj_geom_distance_gives_the_python_calls_bits() -> None:
    # 24 discs tilted at random in a 6 m cube, some overlapping, with boxes and cylinders
    # among them: every drone-drone pair and the drone-box and drone-cylinder pairs are
    # recomputed; the kernel's calls through the function's address
    # (mjswarm.kernels.mujoco_c) and the binding's one by one give the same rows
    from mjswarm.kernels.mujoco_c import geom_distance_address

    if sys.platform.startswith("linux"):  # where the project's CI runs: the fast path is used
        assert geom_distance_address() != 0
    rng = np.random.default_rng(7)
    bodies = []
    for i in range(24):
        p = " ".join(f"{v:.17g}" for v in rng.uniform(-3.0, 3.0, 3))
        q = " ".join(f"{v:.17g}" for v in _random_quat(rng))
        disc = f"<geom name='d{i}' type='cylinder' size='{DISC_R} {DISC_H}'/>"
        bodies.append(f"<body pos='{p}' quat='{q}'><freejoint/>{disc}</body>")
    for j in range(6):
        p = " ".join(f"{v:.17g}" for v in rng.uniform(-3.0, 3.0, 3))
        shape = "box' size='0.4 0.3 0.8" if j % 2 else "cylinder' size='0.3 1.0"
        bodies.append(f"<body pos='{p}'><geom name='o{j}' type='{shape}'/></body>")
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody>" + "".join(bodies) + "</worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    gid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)  # noqa: E731
    q = GeometryQuery(
        model, drone_geoms=[gid(f"d{i}") for i in range(24)],
        obstacle_geoms=[[gid(f"o{j}")] for j in range(6)], range=4.0,
    )  # fmt: skip
    fast = q.query(data).pairs
    assert q._geom_distance != 0 or not sys.platform.startswith("linux")
    q._geom_distance = 0  # the binding, pair by pair
    slow = q.query(data).pairs
    assert len(fast) > 100 and (fast.dist < 0).any()  # many pairs, overlaps among them
    for name in ("drone", "other", "dist", "point_drone", "point_other", "direction"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
