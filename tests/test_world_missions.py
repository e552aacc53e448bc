"""World families in missions (``world:``) and on the command line (``--world``)."""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from mjswarm.errors import ConfigError
from mjswarm.experiments.overrides import Overrides
from mjswarm.experiments.runs import prepare
from mjswarm.scene.builder import load_scene
from mjswarm.scene.mission import Mission, mission_from_dict
from mjswarm.world.families import WORLD_FAMILIES, Band, Filled, WorldFamily

REPO = Path(__file__).resolve().parents[1]
SQUARE = REPO / "scenes" / "square_static.yaml"
PAPER_RADIUS = 0.35  # the paper airframe's collision radius [m]


def _square(world: dict[str, Any] | None, **changes: Any) -> dict[str, Any]:
    data = yaml.safe_load(SQUARE.read_text(encoding="utf-8"))
    data["obstacles"] = []
    if world is not None:
        data["world"] = world
    data.update(changes)
    return data


def _westward() -> dict[str, Any]:
    """Four drones flying towards -x: the band's frame turned by 90 deg."""
    return {
        "name": "west",
        "arena": {"lower": [-60, -20, 0], "upper": [20, 20, 20]},
        "drones": {"start": [[10, 0, 5], [13, 0, 5], [10, 3, 5], [13, 3, 5]]},
        "formation": {"offsets": [[0, 0, 0], [3, 0, 0], [0, 3, 0], [3, 3, 0]]},
        "leader": {"path": "target"},
        "target": {"pos": [-45, 2, 5]},
    }


def _slots(m: Mission) -> np.ndarray:
    """``(P, 3)`` the starts and the formation's slots about the target in 36 headings."""
    assert m.target is not None
    turns = np.deg2rad(np.arange(0, 360, 10))
    c, s = np.cos(turns)[:, None], np.sin(turns)[:, None]
    off = m.formation.offsets
    ring = np.stack([c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1]], axis=-1)
    slots = m.target.pos[:2] + ring.reshape(-1, 2)  # (36 N, 2), heading by heading
    z = m.target.pos[2] + np.tile(off[:, 2], len(turns))
    return np.concatenate([m.drones.start, np.column_stack([slots, z])])


def _hand_distance(ob: dict[str, Any], p: np.ndarray) -> np.ndarray:
    """Distance [m] from points ``p`` (P, 3) to a sphere, an upright cylinder or an
    axis-aligned box, written out here."""
    c = np.asarray(ob["pos"], float)
    shape = ob.get("shape", "sphere")
    if shape == "sphere":
        return np.linalg.norm(p - c, axis=1) - ob["radius"]
    if shape == "cylinder":
        radial = np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) - ob["radius"]
        axial = np.abs(p[:, 2] - c[2]) - ob["half_height"]
        outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
        return np.where((radial <= 0) & (axial <= 0), np.maximum(radial, axial), outside)
    assert shape == "box" and "euler_deg" not in ob
    gap = np.maximum(np.abs(p - c) - np.asarray(ob["half_size"]), 0.0)
    return np.linalg.norm(gap, axis=1)


CASES: list[tuple[str, dict[str, Any]]] = [
    ("forest", {"density": 0.12}),
    ("spheres", {"density": 0.05, "radius": [0.5, 1.5]}),
    ("city", {"street": [3.0, 5.0]}),
    ("wall", {"gap": 2.0}),
]


@pytest.mark.parametrize("where", ["square", "west"])
@pytest.mark.parametrize(("family", "params"), CASES, ids=[c[0] for c in CASES])
def test_no_obstacle_comes_within_a_drone_of_the_starts_or_the_goal(
    family: str, params: dict[str, Any], where: str
) -> None:
    world = {"family": family, "seed": 5, "clear": 0.0, **params}
    data = _square(world) if where == "square" else {**_westward(), "world": world}
    m = mission_from_dict(data)
    assert m.world is not None
    placed = m.world.obstacles
    assert len(placed) >= (2 if family == "wall" else 10)
    points = _slots(m)
    for ob in placed:
        assert _hand_distance(dict(ob), points).min() >= PAPER_RADIUS - 1e-9, ob
    # and the world lies between the starts and the goal along the flight
    axis = 1 if where == "square" else 0
    assert m.target is not None
    ahead = np.sign(m.target.pos[axis] - m.drones.start[m.drones.leader, axis])
    starts = ahead * m.drones.start[:, axis]
    for ob in placed:
        at = ahead * ob["pos"][axis]
        assert starts.max() < at < ahead * m.target.pos[axis]


def test_the_margin_is_the_drones_radius_and_clear(tiny_yaml: Path) -> None:
    # a 1-D check by hand: trunks start beyond x = 1.35 (0 + 0.35 + 1) and end before
    # x = 8 - 3 (the formation's reach) - 1.35 = 3.65 on the tiny mission (flight along x)
    data = yaml.safe_load(tiny_yaml.read_text(encoding="utf-8"))
    data["obstacles"] = []
    data["world"] = {"family": "forest", "density": 0.3, "radius": [0.1, 0.1], "min_gap": 0.2}
    m = mission_from_dict(data)
    assert m.world is not None
    assert m.world.band.along == (pytest.approx(1.35), pytest.approx(3.65))
    assert m.world.band.across == (-20.0, 20.0)
    xs = np.array([ob["pos"][0] for ob in m.world.obstacles])
    assert len(xs) > 10 and xs.min() >= 1.35 and xs.max() <= 3.65


def test_the_same_seed_gives_the_same_world() -> None:
    more: list[tuple[str, dict[str, Any]]] = [("capsules", {}), ("rocks", {"count": 6})]
    for family, params in CASES + more:
        a = mission_from_dict(_square({"family": family, "seed": 3, **params}))
        b = mission_from_dict(_square({"family": family, "seed": 3, **params}))
        c = mission_from_dict(_square({"family": family, "seed": 4, **params}))
        assert a.world is not None and b.world is not None and c.world is not None
        assert a.world.obstacles == b.world.obstacles
        assert len(a.obstacles) == len(b.obstacles)
        for x, y in zip(a.obstacles, b.obstacles):
            np.testing.assert_array_equal(x.pos, y.pos)
            np.testing.assert_array_equal(x.size, y.size)
            np.testing.assert_array_equal(x.quat, y.quat)
        assert a.world.obstacles != c.world.obstacles, family


def test_a_world_without_a_seed_follows_the_runs(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(_square({"family": "spheres", "count": 5})), encoding="utf-8")
    one, two = prepare(path, seed=1).mission, prepare(path, seed=2).mission
    assert one.world is not None and two.world is not None
    assert (one.world.seed, two.world.seed) == (1, 2)
    assert one.world.obstacles != two.world.obstacles
    again = prepare(path, seed=1).mission
    assert again.world is not None and again.world.obstacles == one.world.obstacles
    fixed = prepare(path, seed=2, overrides=None).mission
    assert fixed.world is not None and fixed.world.obstacles == two.world.obstacles


def test_a_world_is_added_to_the_missions_own_obstacles() -> None:
    data = _square({"family": "spheres", "count": 4, "seed": 1})
    data["obstacles"] = [{"radius": 1.0, "pos": [30, 0, 15]}]
    m = mission_from_dict(data)
    assert [o.name for o in m.obstacles] == [f"obstacle{j}" for j in range(5)]
    np.testing.assert_array_equal(m.obstacles[0].pos, [30, 0, 15])
    assert "world" in m.source and len(m.source["obstacles"]) == 1  # written as given


def test_a_mission_with_a_world_builds_flies_and_reloads(tmp_path: Path, cli: Any) -> None:
    path = tmp_path / "forest.yaml"
    data = _square({"family": "forest", "density": 0.05, "seed": 2})
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    rc, _, err = cli("sim", path, "--duration", "1", "--out", tmp_path / "r.npz", "-q")
    assert rc == 0, err
    rc, _, err = cli("build", path, "-o", tmp_path / "forest.xml")
    assert rc == 0, err
    built, again = load_scene(path), load_scene(tmp_path / "forest.xml")
    assert len(built.mission.obstacles) == len(again.mission.obstacles) > 50
    for x, y in zip(built.mission.obstacles, again.mission.obstacles):
        np.testing.assert_array_equal(x.pos, y.pos)
    # a perturbed run moves the world's obstacles like the mission's own
    path.write_text(yaml.safe_dump(_square({"family": "spheres", "count": 8})), encoding="utf-8")
    plain, moved = prepare(path, seed=1).mission, prepare(path, perturb=0.5, seed=1).mission
    assert moved.world is None and len(moved.obstacles) == len(plain.obstacles) == 8
    shift = [np.linalg.norm(a.pos - b.pos) for a, b in zip(plain.obstacles, moved.obstacles)]
    assert 0 < max(shift) <= 0.5 + 1e-12


def test_the_command_line_world_flies_the_square_through_a_forest(tmp_path: Path, cli: Any) -> None:
    out = tmp_path / "m.json"
    argv = ("--world", "forest:density=0.12,seed=3", "--duration", "0.5", "--metrics", out)
    rc, _, err = cli("sim", SQUARE, *argv, "-q")
    assert rc == 0, err
    scene = prepare(SQUARE, overrides=Overrides(world="forest:density=0.12,seed=3"))
    trunks = [o for o in scene.mission.obstacles if o.shape == "cylinder"]
    assert len(trunks) > 300  # 0.12 per m^2 of an 80 m x 46 m band


@pytest.mark.parametrize(
    ("world", "text", "message"),
    [
        ({"family": "jungle"}, "jungle",
         r"world\.family: unknown value 'jungle'; valid: forest, city"),
        ({"family": "forest", "densty": 1}, "forest:densty=1",
         r"world\.densty: unknown key .*valid keys here: family, seed, clear, closed, density, "
         r"trunks"),
        ({"family": "forest", "radius": [0.5, 0.1]}, "forest:radius=0.5:0.1",
         r"world\.radius: low must be <= high"),
        ({"family": "wall", "gap": -1}, "wall:gap=-1", r"world\.gap: must be > 0"),
        ({"family": "spheres", "clear": 30}, "spheres:clear=30",
         r"world: the starts and the target leave no room"),
    ],
)  # fmt: skip
def test_a_bad_world_is_one_line_and_exit_2(
    world: dict[str, Any], text: str, message: str, tmp_path: Path, cli: Any
) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(_square(world)), encoding="utf-8")
    rc, out, err = cli("sim", path, "--duration", "0.1", "-q")
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert re.search(message, err), err
    # the same on the command line, over a mission without a world
    rc, out, err = cli("sim", SQUARE, "--world", text, "--duration", "0.1", "-q")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and re.search(message, err), err


@dataclass(frozen=True)
class PostsParams:
    """A test family: ``count`` posts on the band's centre line."""

    count: int = 3
    radius: float = 0.5


def _posts(rng: np.random.Generator, band: Band, p: PostsParams) -> Filled:
    del rng
    u = 0.5 * (band.across[0] + band.across[1])
    step = (band.along[1] - band.along[0]) / (p.count + 1)
    out = []
    for k in range(1, p.count + 1):
        x, y = band.xy(u, band.along[0] + k * step)
        ob = {"shape": "cylinder", "radius": p.radius, "half_height": 5.0, "pos": [x, y, 5.0]}
        if band.keeps(ob):
            out.append(ob)
    return Filled(out)


def test_a_users_family_registers_like_any_other(tmp_path: Path, cli: Any) -> None:
    WORLD_FAMILIES.register("posts", WorldFamily(PostsParams, _posts))
    try:
        m = mission_from_dict(_square({"family": "posts", "count": 4}))
        assert m.world is not None and len(m.obstacles) == 4
        # on the command line and in the benchmark worlds too
        rc, _, err = cli("sim", SQUARE, "--world", "posts:count=2", "--duration", "0.2", "-q")
        assert rc == 0, err
        from mjswarm.experiments.worlds import WORLDS

        assert "posts" in WORLDS.names()
        assert len(WORLDS.get("posts")(0, count=5)["obstacles"]) == 5
        with pytest.raises(ConfigError, match="unknown key"):
            mission_from_dict(_square({"family": "posts", "height": 4}))
    finally:
        WORLD_FAMILIES.unregister("posts")
    with pytest.raises(ConfigError, match="unknown value 'posts'"):
        mission_from_dict(_square({"family": "posts"}))


def test_a_world_needs_a_target() -> None:
    data = _square({"family": "forest"})
    data = copy.deepcopy(data)
    del data["target"]
    data["leader"] = {"path": "hover"}
    with pytest.raises(ConfigError, match="give a target"):
        mission_from_dict(data)


def test_a_perturbed_forest_keeps_its_starts_clear_of_the_trunks(tmp_path: Path) -> None:
    # full-height trunks: their bounding spheres (20 m) would cover every start; the
    # perturbation keeps 1 m from their exact surfaces instead, checked here by hand
    path = tmp_path / "m.yaml"
    data = _square({"family": "forest", "density": 0.1, "clear": 0.0})
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    for seed in range(3):
        m = prepare(path, perturb=1.0, seed=seed).mission
        trunks = [o for o in m.obstacles if o.shape == "cylinder"]
        assert len(trunks) > 100
        for ob in trunks:
            r = ob.size[0]  # a cylinder's [radius, half-height]
            gap = np.hypot(*(m.drones.start[:, :2] - ob.pos[:2]).T) - r
            assert gap.min() >= 1.0


def test_a_missions_world_closed_puts_walls_on_the_arenas_sides() -> None:
    # four drones flying towards -x (the band turned by 90 deg) in an arena x -60..20,
    # y -20..20, z 0..20: by hand, walls 0.5 m thick whose inner faces are the arena's
    # sides y = +-20, over x -60.5..20.5 (0.5 m beyond each end), floor to top
    mission = _westward()
    world = {"family": "forest", "trunks": 20, "seed": 2}
    open_ = mission_from_dict({**mission, "world": world}).world
    closed = mission_from_dict({**mission, "world": {**world, "closed": True}}).world
    assert open_ is not None and closed is not None and closed.closed and not open_.closed
    assert closed.obstacles[:-2] == open_.obstacles
    walls = sorted(closed.obstacles[-2:], key=lambda o: o["pos"][1])
    for wall, y in zip(walls, (-20.25, 20.25), strict=True):
        assert wall["shape"] == "box"
        np.testing.assert_allclose(wall["pos"], [-20.0, y, 10.0])
        np.testing.assert_allclose(wall["half_size"], [40.5, 0.25, 10.0])
    assert len(closed.shapes) == len(closed.obstacles)
    with pytest.raises(ConfigError, match="world.closed"):
        mission_from_dict({**mission, "world": {**world, "closed": "yes"}})
