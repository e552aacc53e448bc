"""Airframes as data: ``drones.airframe: FILE`` and per-drone airframes (lists, mappings).

Hand numbers (g = 9.81 m/s^2; hover: four rotors carry the weight, 4 c_T w_h^2 = m g):

- cf2 with its mass changed to 0.030 kg (c_T = 2.8816e-8 N s^2): w_h = sqrt(0.030 g /
  (4 c_T)) = sqrt(0.2943 / 1.15264e-7) = sqrt(2553269) = 1597.90 rad/s (cf2's own 0.027 kg:
  1515.90 rad/s).
- paper (3.23 kg, c_T = 3.13e-5 N s^2): w_h = sqrt(31.6863 / 1.252e-4) = 503.08 rad/s.
- x2 (1.325 kg, c_T = 1.5598e-5 N s^2): w_h = sqrt(12.998 / 6.2392e-5) = 456.43 rad/s.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
import yaml

from mjswarm.cli.main import main
from mjswarm.errors import ConfigError, SceneError
from mjswarm.io.record import Recorder
from mjswarm.scene.builder import (
    build_scene,
    build_spec,
    load_scene,
    model_differences,
    models_equal,
)
from mjswarm.scene.mission import load_mission, mission_from_dict, perturbed
from mjswarm.sim.simulation import Simulation
from mjswarm.vehicle.airframe import AIRFRAMES

ROOT = Path(__file__).resolve().parent.parent
CF2 = AIRFRAMES.get("cf2").read_text(encoding="utf-8")
HEAVY_CF2_HOVER = 1597.90  # rad/s, by hand above
CF2_HOVER, PAPER_HOVER, X2_HOVER = 1515.90, 503.08, 456.43
#: the model fields that differ when only the embedded mission's text does
TEXT_ONLY = {"text_data", "ntextdata", "text_adr", "text_size", "nbuffer"}


def _heavy_cf2(folder: Path, name: str = "heavy_cf2.xml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    text = CF2.replace('mass="0.027"', 'mass="0.030"')
    assert text != CF2
    path.write_text(text, encoding="utf-8")
    return path


def _hover_mission(airframe: Any, start: list[list[float]], **drones: Any) -> dict[str, Any]:
    n = len(start)
    s = np.asarray(start, dtype=float)
    return {
        "name": "hover_airframes",
        "timing": {"duration": 3.0, "dt_physics": 0.002, "control_hz": 100},
        "arena": {"lower": [-10, -10, 0], "upper": [10, 10, 15]},
        "drones": {"start": start, "airframe": airframe, **drones},
        "formation": {"offsets": (s - s[0]).tolist() if n > 1 else [[0, 0, 0]]},
        "leader": {"path": "hover"},
        "apf": {"field": "off"},
    }


def _same_physics(a: mujoco.MjModel, b: mujoco.MjModel) -> None:
    """Masses, inertias and the airframes' numerics equal (the text keeps what they hold)."""
    np.testing.assert_array_equal(a.body_mass, b.body_mass)
    np.testing.assert_array_equal(a.body_inertia, b.body_inertia)
    np.testing.assert_array_equal(a.numeric_data, b.numeric_data)
    np.testing.assert_array_equal(a.site_pos, b.site_pos)


def _write(path: Path, mission: dict[str, Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(mission), encoding="utf-8")
    return path


# ------------------------------------------------------------------- FILE
def test_file_airframe_hovers_at_its_mass_hover_speed(tmp_path: Path) -> None:
    """A copy of cf2.xml at 0.030 kg, named relative to the mission's folder."""
    _heavy_cf2(tmp_path / "airframes")
    mission = _write(
        tmp_path / "missions" / "hover.yaml",
        _hover_mission("../airframes/heavy_cf2.xml", [[0, 0, 5]]),
    )
    sim = Simulation(load_scene(mission))
    assert sim.airframe.mass == 0.030
    assert sim.airframe.hover_rotor_speed == pytest.approx(HEAVY_CF2_HOVER, abs=0.01)
    sim.run(3.0)
    np.testing.assert_allclose(sim.rotor_speed, HEAVY_CF2_HOVER, atol=0.01)
    # the thrust is the weight: 4 c_T w^2 = m g
    thrust = 4 * 2.8816e-8 * sim.rotor_speed[0, 0] ** 2
    assert thrust == pytest.approx(0.030 * 9.81, rel=1e-5)
    np.testing.assert_allclose(sim.drone_state().pos, [[0, 0, 5]], atol=1e-6)
    assert abs(HEAVY_CF2_HOVER - CF2_HOVER) > 80  # not the registered cf2's


def test_scene_xml_reloads_without_the_airframe_file(tmp_path: Path) -> None:
    airframe = _heavy_cf2(tmp_path)
    mission = _write(tmp_path / "hover.yaml", _hover_mission("heavy_cf2.xml", [[0, 0, 5]]))
    scene_xml = tmp_path / "hover.xml"
    assert main(["build", str(mission), "-o", str(scene_xml)]) == 0
    built = load_scene(mission)
    airframe.unlink()  # the scene carries the airframe's text in its embedded mission
    scene = load_scene(scene_xml)
    _same_physics(scene.model, built.model)
    embedded = json.loads(scene.mission.to_json())["drones"]["airframe"]
    assert embedded["file"] == "heavy_cf2.xml" and 'mass="0.030"' in embedded["mjcf"]
    assert scene.mission.drones.airframe == "heavy_cf2.xml"
    sim = Simulation(scene)
    sim.run(1.0)
    np.testing.assert_allclose(sim.rotor_speed, HEAVY_CF2_HOVER, atol=0.05)
    # a mission rebuilt from the scene's copy (as perturbations do) needs no file either
    again = perturbed(scene.mission, seed=1, amount=0.1)
    assert again.drones.sources[0].text == embedded["mjcf"]


def test_edited_embedded_airframe_is_refused(tmp_path: Path) -> None:
    """The scene's drones must be the embedded airframe's: a changed mass is named."""
    _heavy_cf2(tmp_path)
    mission = _write(tmp_path / "hover.yaml", _hover_mission("heavy_cf2.xml", [[0, 0, 5]]))
    xml = build_scene(load_mission(mission)).xml
    edited = tmp_path / "edited.xml"
    edited.write_text(xml.replace('mass="0.03"', 'mass="0.04"', 1), encoding="utf-8")
    assert edited.read_text() != xml
    with pytest.raises(SceneError, match="body 'drone0/body': mass is 0.04 in the XML but 0.03"):
        load_scene(edited)


def _edit(old: str, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return edit


#: (case, edit of cf2.xml's text, words the message holds)
BAD_FILES: list[tuple[str, Callable[[str], str], str]] = [
    ("malformed", lambda t: t.replace("</mujoco>", ""), "not valid XML"),
    ("not_mjcf", lambda t: t.replace("<mujoco", "<robot").replace("</mujoco>", "</robot>"),
     "not MJCF"),
    ("no_c_T", _edit('<numeric name="airframe/c_T" data="2.8816e-8"/>', ""), "airframe/c_T"),
    ("negative_mass", _edit('mass="0.027"', 'mass="-0.027"'), "mass must be > 0"),
    ("zero_inertia", _edit('diaginertia="2.3951e-5', 'diaginertia="0'),
     "principal inertia must be > 0"),
    ("negative_c_T", _edit('data="2.8816e-8"', 'data="-2.8816e-8"'), "airframe/c_T [N s^2] must"),
    ("bad_spin", _edit('data="-1 1 -1 1"', 'data="1 1 -1 1"'), "rotor_spin"),
    ("too_weak", _edit('name="airframe/w_max" data="2273.9"', 'name="airframe/w_max" data="1500"'),
     "cannot hover"),
    ("no_rotor_site", _edit('<site name="rotor4"', '<site name="rotorX"'), "rotor4"),
    ("no_collision_geom", _edit('name="collision" class="collision"', 'name="c" class="collision"'),
     "collision"),
    ("reads_a_file", _edit("<custom>", '<asset><mesh name="m" file="arm.stl"/></asset><custom>'),
     "reads another file"),
    ("two_bodies", _edit('<site name="imu"', '<body name="extra"><geom size="0.01" mass="0.001"/>'
     '</body><site name="imu"'), "one body"),
    ("no_free_joint", _edit('<freejoint name="root"/>', ""), "free joint"),
    ("does_not_compile", _edit('type="box" size="0.015 0.015 0.002"', 'type="box" size="x"'),
     "MuJoCo cannot compile it"),
]  # fmt: skip


@pytest.mark.parametrize(("case", "edit", "words"), BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_airframe_file_is_one_line_naming_file_and_problem(
    tmp_path: Path, case: str, edit: Callable[[str], str], words: str
) -> None:
    bad = tmp_path / f"{case}.xml"
    bad.write_text(edit(CF2), encoding="utf-8")
    mission = _write(tmp_path / "m.yaml", _hover_mission(bad.name, [[0, 0, 5]]))
    with pytest.raises(ConfigError) as exc:
        load_mission(mission)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(f"{mission}: drones.airframe: {bad}: "), msg
    assert words in msg, msg


def test_missing_airframe_file_and_unknown_name(tmp_path: Path) -> None:
    mission = _write(tmp_path / "m.yaml", _hover_mission("nowhere/af.xml", [[0, 0, 5]]))
    with pytest.raises(ConfigError, match=re.escape(f"{tmp_path / 'nowhere/af.xml'}: no such")):
        load_mission(mission)
    mission = _write(tmp_path / "m.yaml", _hover_mission("cf3", [[0, 0, 5]]))
    with pytest.raises(ConfigError, match="drones.airframe: unknown value 'cf3'.*path"):
        load_mission(mission)


def test_cli_exit_2_for_a_bad_airframe_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text(CF2.replace('mass="0.027"', 'mass="-1"'), encoding="utf-8")
    mission = _write(tmp_path / "m.yaml", _hover_mission("bad.xml", [[0, 0, 5]]))
    out = tmp_path / "scene.xml"
    assert main(["build", str(mission), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(bad) in err and "mass must be > 0" in err
    assert not out.exists()
    assert main(["sim", str(mission), "--duration", "0.1", "--out", str(tmp_path / "r.npz")]) == 2
    assert "mass must be > 0" in capsys.readouterr().err


# ------------------------------------------------------------ per drone
MIXED_START = [[0, 0, 5], [-2, 2, 5], [-2, -2, 5]]


#: (drones.airframe, each drone's mass [kg], hover rotor speed by hand [rad/s])
MIXED = {
    "list": (["paper", "cf2", "x2"], [3.23, 0.027, 1.325], [PAPER_HOVER, CF2_HOVER, X2_HOVER]),
    "index": ({"default": "cf2", 0: "paper"}, [3.23, 0.027, 0.027], [PAPER_HOVER, CF2_HOVER,
              CF2_HOVER]),
    "name": ({"drone0": "paper", "default": "cf2"}, [3.23, 0.027, 0.027], [PAPER_HOVER,
             CF2_HOVER, CF2_HOVER]),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(MIXED))
@pytest.mark.parametrize("motors", [False, True], ids=["ideal", "motors"])
def test_mixed_swarm_hovers_each_at_its_own_rotor_speed(case: str, motors: bool) -> None:
    airframe, masses, hover = MIXED[case]
    raw = _hover_mission(airframe, MIXED_START)
    if motors:
        raw["physics"] = {"motors": {"enabled": True}}
    scene = build_scene(mission_from_dict(raw))
    assert scene.mission.drones.mixed
    assert scene.mission.drones.airframe == "paper"  # the leader's
    sim = Simulation(scene)
    np.testing.assert_array_equal([a.mass for a in sim.airframes], masses)
    assert sim.airframe.collision_radius == max(a.collision_radius for a in sim.airframes)
    sim.run(6.0 if motors else 3.0)  # with rotor dynamics the rotors start at rest
    want = np.repeat(np.array(hover)[:, None], 4, axis=1)
    np.testing.assert_allclose(sim.rotor_speed, want, atol=0.01)
    if motors:
        np.testing.assert_allclose(sim.rotor_speed_actual, sim.rotor_speed, atol=0.01)
    np.testing.assert_allclose(sim.drone_state().pos, MIXED_START, atol=1e-4)
    # each drone's mass in the model is its airframe's
    np.testing.assert_array_equal(scene.model.body_mass[1:4], masses)


@pytest.mark.parametrize("motors", [False, True], ids=["ideal", "motors"])
def test_each_group_flies_as_a_swarm_of_its_airframe_alone(motors: bool) -> None:
    """Hover: the paper leader and the cf2 followers of a mixed swarm follow the
    same trajectories as in swarms of one airframe (each group's own controller, mixer,
    motors and physics)."""

    def run(airframe: Any) -> Recorder:
        raw = _hover_mission(airframe, MIXED_START)
        raw["physics"] = {"motors": {"enabled": motors}}
        sim = Simulation(build_scene(mission_from_dict(raw)))
        rec = Recorder(2.0)
        sim.run(2.0, [rec])
        return rec

    mixed, paper, cf2 = run(["paper", "cf2", "cf2"]), run("paper"), run("cf2")
    for key in ("pos", "rotor_speed", *(("rotor_speed_actual",) if motors else ())):
        np.testing.assert_allclose(mixed.arrays[key][:, :1], paper.arrays[key][:, :1], rtol=1e-9,
                                   atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(mixed.arrays[key][:, 1:], cf2.arrays[key][:, 1:], rtol=1e-9,
                                   atol=1e-9)  # fmt: skip
    if motors:  # and the two differ: each airframe's rotors start at its own hover speed
        a = "rotor_speed_actual"
        assert not np.allclose(paper.arrays[a][:, 1:], cf2.arrays[a][:, 1:], rtol=0.1)


def test_one_airframe_per_drone_list_is_the_single_path() -> None:
    same = build_scene(mission_from_dict(_hover_mission(["cf2", "cf2"], MIXED_START[:2])))
    one = build_scene(mission_from_dict(_hover_mission("cf2", MIXED_START[:2])))
    assert not same.mission.drones.mixed and same.mission.drones.airframes == ()
    # the same model but for the embedded mission's text (the list as written)
    assert set(model_differences(same.model, one.model)) <= TEXT_ONLY
    assert Simulation(same).fleet is None


def test_mixed_text_build_is_the_attached_one(tmp_path: Path) -> None:
    heavy = _heavy_cf2(tmp_path)
    raw = _hover_mission(["x2", str(heavy), "cf2", "x2"], [*MIXED_START, [-4, 0, 5]])
    mission = mission_from_dict(raw)
    assert len(mission.drones.groups) == 3
    fast, ref = build_spec(mission).compile(), build_spec(mission, reference=True).compile()
    assert models_equal(fast, ref)
    scene_xml = tmp_path / "mixed.xml"
    scene_xml.write_text(build_scene(mission).xml, encoding="utf-8")
    heavy.unlink()
    _same_physics(load_scene(scene_xml).model, fast)


def _pair(start: list[list[float]]) -> None:
    raw = _hover_mission(["paper", "cf2"], start)
    raw["formation"] = {"offsets": [[0, 0, 0], [0, 2, 0]]}
    build_scene(mission_from_dict(raw))


def test_mixed_starts_use_each_drones_radius() -> None:
    """paper (0.35 m) and cf2 (0.07 m) 0.5 m apart: clear (0.42 m); 0.4 m apart: overlap."""
    _pair([[0, 0, 5], [0, 0.5, 5]])
    with pytest.raises(ConfigError, match=r"sum of their collision radii \(0.42 m\)"):
        _pair([[0, 0, 5], [0, 0.4, 5]])
    # a cf2 may start 0.1 m above the floor, a paper drone may not
    _pair([[0, 0, 5], [0, 2, 0.1]])
    with pytest.raises(ConfigError, match="drone0 starts at z = 0.1 m"):
        _pair([[0, 0, 0.1], [0, 2, 5]])


def test_mixed_formation_slots_are_spaced_for_the_largest_airframe() -> None:
    """The planner keeps slots 2 r apart with the largest radius (0.35 m): 0.5 m is refused."""
    raw = _hover_mission(["paper", "cf2"], [[0, 0, 5], [0, 2, 5]])
    raw["formation"] = {"offsets": [[0, 0, 0], [0, 0.5, 0]]}
    with pytest.raises(ConfigError, match=r"formation.offsets: .* 2 \* drone_radius = 0.7 m"):
        build_scene(mission_from_dict(raw))


@pytest.mark.parametrize(
    ("airframe", "words"),
    [
        (["cf2"], r"one airframe per drone \(3\), got 1"),
        ({"drone7": "cf2"}, "drones.airframe.drone7: not a drone"),
        ({3: "cf2"}, "drones.airframe.3: not a drone"),
        ({0: "cf2", "drone0": "x2"}, "drone drone0 is given twice"),
        ({"default": "cf9"}, "drones.airframe.default: unknown value 'cf9'"),
        (["paper", 5, "cf2"], r"drones.airframe\[1\]: expected an airframe name"),
        ({"mjcf": "<mujoco/>"}, "an airframe is one body"),
    ],
)
def test_per_drone_airframe_errors(airframe: Any, words: str) -> None:
    with pytest.raises(ConfigError, match=words):
        mission_from_dict(_hover_mission(airframe, MIXED_START))


def test_mixed_apf_defaults_are_the_largest() -> None:
    """cf2 alone: its 0.06 / 0.3 m; with the paper airframe (none given): the field's own."""
    alone = mission_from_dict(_hover_mission(["cf2", "cf2", "cf2"], MIXED_START))
    assert (alone.apf_settings.margin, alone.apf_settings.agent_influence) == (0.06, 0.3)
    mixed = mission_from_dict(_hover_mission(["cf2", "paper", "cf2"], MIXED_START))
    assert (mixed.apf_settings.margin, mixed.apf_settings.agent_influence) == (0.3, 1.5)
    paper = mission_from_dict(_hover_mission("paper", MIXED_START))
    assert mixed.apf_settings == paper.apf_settings


def test_mixed_airframes_refuse_the_aerodynamic_model() -> None:
    raw = _hover_mission(["paper", "cf2", "cf2"], MIXED_START)
    raw["physics"] = {"preset": "realistic"}
    with pytest.raises(ConfigError, match="physics.aero: .* several"):
        Simulation(build_scene(mission_from_dict(raw)))


def test_mixed_formation_flies_the_s_path(tmp_path: Path) -> None:
    """A paper leader and cf2 and x2 followers keep their slots on the S path at 2 m/s."""
    data = yaml.safe_load((ROOT / "scenes" / "formation_s_path.yaml").read_text())
    data["drones"] = {
        "leader": 0,
        "start": [[0, 0, 10], [-4.5, 3, 10], [-4, -4.5, 10], [-8, 1, 10]],
        "airframe": ["paper", "cf2", "x2", "cf2"],
    }
    data["formation"] = {"offsets": [[0, 0, 0], [-4, 4, 0], [-4, -4, 0], [-8, 0, 0]]}
    path = _write(tmp_path / "mixed_s.yaml", data)
    out = tmp_path / "m.json"
    assert main(["sim", str(path), "--duration", "20", "--metrics", str(out), "-q"]) == 0
    m = json.loads(out.read_text())
    assert m["collisions"]["total"] == 0
    assert m["crashes"] == [] and m["failure_reasons"] == []
    for row in m["slot_error"]["per_follower"]:
        assert row["rms"] <= 0.05, row
        assert row["max"] <= 0.1, row


@pytest.mark.parametrize("name", ["paper", "cf2", "x2"])
def test_shipped_airframes_pass_the_file_checks(name: str, tmp_path: Path) -> None:
    """Each registered file, given as a FILE, is the registered airframe number for number."""
    copy = tmp_path / f"{name}_copy.xml"
    copy.write_text(AIRFRAMES.get(name).read_text(encoding="utf-8"), encoding="utf-8")
    by_file = build_scene(mission_from_dict(_hover_mission(str(copy), [[0, 0, 5]])))
    by_name = build_scene(mission_from_dict(_hover_mission(name, [[0, 0, 5]])))
    assert set(model_differences(by_file.model, by_name.model)) <= TEXT_ONLY
    assert by_file.mission.apf_settings == by_name.mission.apf_settings
