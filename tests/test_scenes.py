"""The committed scenes: they load anywhere, fly a second cleanly, and are not stale.

Every ``scenes/*.xml`` is found at collection time, so a new scene is tested
the moment it is committed; every ``scenes/*.yaml`` must have its built
``.xml`` beside it, identical to what ``mjswarm build`` writes today.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjswarm.scene.builder import build_xml, load_scene
from mjswarm.scene.mission import load_mission
from mjswarm.sim.simulation import Simulation

SCENES = Path(__file__).resolve().parent.parent / "scenes"
SCENE_XMLS = sorted(SCENES.glob("*.xml"))
MISSION_YAMLS = sorted(SCENES.glob("*.yaml"))


def _ids(paths: list[Path]) -> list[str]:
    return [p.stem for p in paths]


def test_there_are_scenes() -> None:
    assert (SCENES / "hexagon_dynamic.xml").is_file()
    assert SCENE_XMLS


@pytest.mark.parametrize("path", SCENE_XMLS, ids=_ids(SCENE_XMLS))
def test_loads_in_stock_mujoco(path: Path) -> None:
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nbody > 1
    text = path.read_text(encoding="utf-8")
    # self-contained: no includes, no mesh, texture or heightfield files
    assert "<include" not in text
    assert " file=" not in text


@pytest.mark.parametrize("path", SCENE_XMLS, ids=_ids(SCENE_XMLS))
def test_flies_one_second_without_warnings(path: Path) -> None:
    _scene = load_scene(path)
    model, mission, _ = _scene.model, _scene.mission, _scene.xml
    sim = Simulation(model, mission)
    sim.run(1.0)
    assert sim.time == pytest.approx(1.0)
    warned = {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(sim.data.warning) if w.number
    }
    assert not warned, f"{path.name}: MuJoCo warnings {warned}"
    for field in ("qpos", "qvel", "qacc", "qfrc_applied"):
        assert np.all(np.isfinite(getattr(sim.data, field))), field
    # the drones are still in the air near where they started (no blow-up, no fall)
    start = mission.drones.start
    pos = sim.data.qpos[: 7 * mission.drones.n].reshape(-1, 7)[:, :3]
    assert np.all(np.linalg.norm(pos - start, axis=1) < 10.0)


@pytest.mark.parametrize("path", MISSION_YAMLS, ids=_ids(MISSION_YAMLS))
def test_committed_xml_is_up_to_date(path: Path) -> None:
    xml_path = path.with_suffix(".xml")
    fix = f"run `mjswarm build scenes/{path.name} -o scenes/{xml_path.name}`"
    assert xml_path.is_file(), f"scenes/{xml_path.name} is missing: {fix}"
    rebuilt = build_xml(load_mission(path))
    committed = xml_path.read_text(encoding="utf-8")
    assert rebuilt == committed, f"scenes/{xml_path.name} is stale: {fix}"


@pytest.mark.parametrize("path", SCENE_XMLS, ids=_ids(SCENE_XMLS))
def test_scene_layout(path: Path) -> None:
    _scene = load_scene(path)
    model, mission, _ = _scene.model, _scene.mission, _scene.xml
    cams = {model.camera(i).name for i in range(model.ncam)}
    assert {"chase", "top", "overview"} <= cams
    planes = [i for i in range(model.ngeom) if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE]
    assert planes, "no floor plane"
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert floor in planes
    assert model.geom_bodyid[floor] == 0
    assert model.nlight >= 1
    for ob in mission.obstacles:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ob.name)
        assert bid > 0, ob.name
        assert model.body_mocapid[bid] >= 0, f"{ob.name} is not mocap"
        assert model.body_geomnum[bid] >= 1
    n = mission.drones.n
    assert n >= 1
    for i in range(n):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"drone{i}/body")
        assert bid == i + 1
        jid = model.body_jntadr[bid]
        assert model.body_jntnum[bid] == 1
        assert model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE
        assert model.jnt_qposadr[jid] == 7 * i
        assert model.jnt_dofadr[jid] == 6 * i


@pytest.mark.parametrize("path", MISSION_YAMLS, ids=_ids(MISSION_YAMLS))
def test_the_embedded_mission_reads_as_the_yaml(path: Path) -> None:
    from_yaml = load_mission(path)
    from_xml = load_scene(path.with_suffix(".xml")).mission
    assert from_xml.source == from_yaml.source
    assert dict(from_xml.controller_settings) == dict(from_yaml.controller_settings)
    assert from_xml.apf_settings == from_yaml.apf_settings
    assert from_xml.leader.path == from_yaml.leader.path
    assert from_xml.leader.params.keys() == from_yaml.leader.params.keys()
    assert [o.geometry for o in from_xml.obstacles] == [o.geometry for o in from_yaml.obstacles]
