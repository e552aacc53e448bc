"""A recording says how it was flown, and ``mjswarm sim --rerun`` flies it again bit for bit.

The flown mission (every override applied) is the one embedded in ``scene_xml``; ``meta``
holds the overrides as given, the command line, the planner, safety and physics settings,
the duration asked and the versions. A rerun reads the file alone: the scene it came from
may be gone.
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

import mjswarm
from mjswarm.errors import RecordingError
from mjswarm.experiments.runs import prepare
from mjswarm.io.record import load_recording, rerun_scene
from mjswarm.scene.builder import MISSION_TEXT, build_model, load_scene
from mjswarm.scene.mission import mission_from_json

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.xml"
SCHEMA_2 = ROOT / "tests" / "data" / "schema2_tiny.npz"

#: a short run far from the mission file's own choices
FLIGHT = ("--planner", "guided", "--perturb", "0.5", "--seed", "3", "--physics", "realistic",
          "--duration", "1.5", "--record-hz", "50")  # fmt: skip


def embedded(xml: str) -> dict:
    """The mission a scene's MJCF carries, as its source mapping."""
    node = ET.fromstring(xml).find(f".//text[@name='{MISSION_TEXT}']")
    assert node is not None
    return json.loads(node.attrib.get("data") or node.text or "")


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory, cli_rc) -> tuple[Path, Path]:
    """A guided, perturbed, realistic run of a copy of the square, and its rerun (the copy
    deleted in between: the rerun has the recording alone)."""
    tmp = tmp_path_factory.mktemp("prov")
    scene = tmp / "square.xml"
    shutil.copy(SQUARE, scene)
    first, again = tmp / "first.npz", tmp / "again.npz"
    assert cli_rc("sim", scene, *FLIGHT, "--out", first, "-q") == 0
    scene.unlink()
    assert cli_rc("sim", "--rerun", first, "--out", again, "-q") == 0
    return first, again


def test_a_rerun_records_the_same_arrays_bit_for_bit(flown: tuple[Path, Path]) -> None:
    first, again = (load_recording(p) for p in flown)
    assert set(first.arrays) == set(again.arrays)
    assert "rotor_speed_actual" in first.arrays  # the realistic preset's motors were flown
    for key in first.arrays:
        if key != "meta":
            np.testing.assert_array_equal(again[key], first[key], err_msg=key)
    # meta too, but for the command line that asked for it
    assert first.meta["command"] != again.meta["command"]
    assert {k: v for k, v in again.meta.items() if k != "command"} == {
        k: v for k, v in first.meta.items() if k != "command"
    }


def test_the_recording_says_how_it_was_flown(flown: tuple[Path, Path]) -> None:
    rec = load_recording(flown[0])
    meta = rec.meta
    assert meta["schema_version"] == 4
    assert meta["planner"] == "guided" and meta["controller"] == "mpc"
    assert meta["safety"]["active"] is True  # on by default for the guided planner
    assert meta["physics"]["preset"] == "realistic"
    assert meta["seed"] == 3 and meta["perturb"] == 0.5 and meta["duration"] == 1.5
    assert meta["record_every"] == 2 and rec["time"].shape == (76,)  # 50 Hz of 100 Hz control
    assert meta["overrides"] == {
        "seed": 3, "perturb": 0.5, "planner": "guided", "physics": "realistic"
    }  # fmt: skip
    assert meta["command"][:2] == ["mjswarm", "sim"]
    assert meta["command"][3:-3] == list(FLIGHT)
    assert meta["model_from"] == "mission"  # rebuilt from the mission the overrides made
    # the embedded mission is the one flown: its starts are the recording's row 0
    source = embedded(str(rec["scene_xml"]))
    assert source["planner"]["type"] == "guided"
    assert source["physics"]["preset"] == "realistic" and source["seed"] == 3
    mission = mission_from_json(json.dumps(source))
    np.testing.assert_array_equal(rec["pos"][0], mission.drones.start)


def test_overrides_are_written_into_the_embedded_mission() -> None:
    scene = prepare(SQUARE, controller="baseline", apf="classic", safety=False, turbulence=0.0)
    source = embedded(scene.xml)
    assert source["controller"]["type"] == "baseline"
    assert source["apf"]["field"] == "classic"
    assert source["safety"] == {"enabled": False}
    assert source["physics"]["wind"]["turbulence"]["sigma"] == 0.0
    again = mission_from_json(json.dumps(source))
    assert again.controller == "baseline" and again.apf_settings.field == "classic"
    assert again.safety.enabled is False
    assert dict(scene.overrides) == {
        "controller": "baseline", "apf": "classic", "safety": False, "turbulence": 0.0
    }  # fmt: skip


def test_a_plain_run_keeps_the_scene_file_as_it_is() -> None:
    """No override: the scene file's own MJCF and model fly (the paper's runs unchanged)."""
    scene = prepare(SQUARE)
    assert scene.xml == SQUARE.read_text(encoding="utf-8")
    assert scene.from_xml and dict(scene.overrides) == {}
    assert scene.mission.seed == load_scene(SQUARE).mission.seed


def test_a_schema_2_file_still_loads_but_cannot_be_rerun(tmp_path: Path, cli) -> None:
    rec = load_recording(SCHEMA_2)
    assert rec.meta["schema_version"] == 2 and "overrides" not in rec.meta
    assert rec["pos"].shape == (11, 3, 3)  # 0.5 s at 20 Hz, three drones
    with pytest.raises(RecordingError, match="schema version 2 does not hold how"):
        rerun_scene(rec)
    out = tmp_path / "again.npz"
    rc, _, err = cli("sim", "--rerun", SCHEMA_2, "--out", out, "-q")
    assert rc == 2 and "cannot be flown again" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    rc, text, _ = cli("report", SCHEMA_2)
    assert rc == 0 and "tiny" in text


@pytest.mark.parametrize(
    "extra, named",
    [(("--planner", "paper"), "--planner"), (("--duration", "1"), "--duration"),
     (("--record-hz", "10"), "--record-hz"), ((str(SQUARE),), "SCENE")],
)  # fmt: skip
def test_a_rerun_takes_no_flight_option(
    flown: tuple[Path, Path], tmp_path: Path, cli, extra: tuple[str, ...], named: str
) -> None:
    out = tmp_path / "again.npz"
    rc, _, err = cli("sim", "--rerun", flown[0], *extra, "--out", out, "-q")
    assert rc == 2 and f"{named} cannot be given with it" in err
    assert not out.exists()


def test_sim_needs_a_scene_or_a_rerun(cli) -> None:
    rc, _, err = cli("sim", "-q")
    assert rc == 2 and "a SCENE to fly, or --rerun REC" in err


def test_a_rerun_of_a_missing_file_is_one_line(tmp_path: Path, cli) -> None:
    rc, _, err = cli("sim", "--rerun", tmp_path / "none.npz", "-q")
    assert rc == 2 and "no such recording" in err and len(err.strip().splitlines()) == 1


def rows(text: str) -> dict[str, str]:
    """``label  value`` rows of ``mjswarm report``'s table (the first of each label)."""
    out: dict[str, str] = {}
    for line in text.splitlines():
        label, _, value = line.partition("  ")
        if label and value.strip():
            out.setdefault(label, value.strip())
    return out


def test_report_says_how_it_was_flown(flown: tuple[Path, Path], cli) -> None:
    rc, text, _ = cli("report", flown[0])
    assert rc == 0
    got = rows(text)
    assert got["controller"] == "mpc" and got["planner"] == "guided"
    assert got["apf"] == "improved"
    assert got["safety"] == "on (margin 0.300 m)"
    assert got["physics"] == "realistic, turbulence sigma 1 1 1 m/s"
    assert got["seed"] == "3" and got["perturb"] == "0.500 m"
    assert got["overrides"] == "planner=guided, physics=realistic, perturb=0.5, seed=3"
    assert got["command"].startswith("mjswarm sim ") and "--planner guided" in got["command"]
    assert got["versions"].startswith(f"mjswarm {mjswarm.__version__}, mujoco ")
    assert f"numpy {np.__version__}" in got["versions"]


def test_report_of_a_schema_2_file_marks_what_it_lacks(cli) -> None:
    rc, text, _ = cli("report", SCHEMA_2)
    assert rc == 0
    got = rows(text)
    assert got["controller"] == "baseline"  # tiny.yaml's, recorded in schema 2 already
    assert got["planner"] == "-" and got["safety"] == "-" and got["perturb"] == "-"
    assert got["overrides"] == "- (not recorded before schema 3)"
    assert "command" not in got


def test_a_scene_file_flown_as_it_is_reruns_on_its_own_mjcf(tmp_path: Path, cli_rc) -> None:
    """No override: the model compiled from the file's MJCF flew, and flies the rerun."""
    first, again = tmp_path / "first.npz", tmp_path / "again.npz"
    assert cli_rc("sim", SQUARE, "--duration", "0.5", "--out", first, "-q") == 0
    assert cli_rc("sim", "--rerun", first, "--out", again, "-q") == 0
    a, b = load_recording(first), load_recording(again)
    assert a.meta["model_from"] == "scene_xml" and a.meta["overrides"] == {}
    assert str(a["scene_xml"]) == SQUARE.read_text(encoding="utf-8")
    for key in a.arrays:
        if key != "meta":
            np.testing.assert_array_equal(b[key], a[key], err_msg=key)


def test_an_override_that_the_source_cannot_hold_is_refused() -> None:
    """A mission changed outside its source (here its arena) would record another flight."""
    import dataclasses

    from mjswarm.errors import ConfigError
    from mjswarm.experiments.runs import flown_scene

    scene = load_scene(SQUARE)
    arena = dataclasses.replace(scene.mission.arena, upper=scene.mission.arena.upper + 1.0)
    moved = dataclasses.replace(scene.mission, arena=arena, planner="guided")
    with pytest.raises(ConfigError, match=r"override of arena\.upper is not written"):
        flown_scene(scene, moved)


def changed_in_python(tmp_path: Path, how: str) -> mjswarm.Scene:
    """The square changed in Python after loading: its mission replaced, a Scene put
    together by hand, or a model edited by hand that its mission does not build."""
    import dataclasses

    scene = load_scene(SQUARE)
    if how == "replaced":  # the scene file's MJCF still carries the mpc mission
        return dataclasses.replace(
            scene, mission=dataclasses.replace(scene.mission, controller="baseline", seed=7)
        )
    source = json.loads(scene.mission.to_json())
    if how == "by hand":  # another start, its model built; the stale MJCF of the file
        source["drones"]["start"][1][2] += 0.5
        mission = mjswarm.mission_from_dict(source)
        return mjswarm.Scene(model=build_model(mission), mission=mission, xml=scene.xml)
    # "edited": the first drone 0.1 kg heavier in the MJCF, which load_scene would refuse
    xml = scene.xml.replace('mass="3.23"', 'mass="3.33"', 1)
    assert xml != scene.xml
    model = mujoco.MjModel.from_xml_string(xml)
    return mjswarm.Scene(model=model, mission=scene.mission, xml=xml, from_xml=True)


@pytest.mark.parametrize(
    ("how", "model_from"),
    [("replaced", "scene_xml"), ("by hand", "mission"), ("edited", "scene_xml")],
)
def test_a_scene_changed_in_python_records_what_flew_and_reruns_bit_for_bit(
    tmp_path: Path, how: str, model_from: str
) -> None:
    import subprocess
    import sys

    scene = changed_in_python(tmp_path, how)
    first, again = tmp_path / "f.npz", tmp_path / "g.npz"
    rec = mjswarm.Recorder.for_scene(scene, duration=0.3)
    mjswarm.Simulation(scene).run(0.3, [rec])
    rec.save(first)
    a = load_recording(first)
    assert a.meta["model_from"] == model_from and a.meta["not_recorded"] == []
    assert embedded(str(a["scene_xml"])) == json.loads(rerun_scene(a).scene.mission.to_json())
    if how == "replaced":  # the mission flown, not the file's
        assert embedded(str(a["scene_xml"]))["controller"]["type"] == "baseline"
        assert a.meta["seed"] == 7
    run = subprocess.run(
        [sys.executable, "-m", "mjswarm.cli", "sim", "--rerun", first, "--out", again, "-q"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    b = load_recording(again)
    for key in a.arrays:
        if key != "meta":
            np.testing.assert_array_equal(b[key], a[key], err_msg=key)


def test_a_planner_given_in_python_is_not_flown_again(tmp_path: Path, cli) -> None:
    """The file cannot say what a planner object does: the rerun refuses, in one line."""
    import dataclasses

    from mjswarm.sim.simulation import make_planner
    from mjswarm.vehicle.airframe import Airframe

    scene = load_scene(SQUARE)
    hold = dataclasses.replace(scene.mission, planner="none")
    airframe = Airframe.from_model(scene.model, prefix=f"{hold.drones.names[0]}/")
    sim = mjswarm.Simulation(scene, planner=make_planner(hold, airframe, hold.timing.dt_control))
    rec = mjswarm.Recorder.for_scene(scene, duration=0.1)
    sim.run(0.1, [rec])
    path, out = tmp_path / "f.npz", tmp_path / "g.npz"
    rec.save(path)
    assert load_recording(path).meta["not_recorded"] == [
        "the planner (a MissionPlanner given in Python, not the mission's 'paper')"
    ]
    rc, _, err = cli("sim", "--rerun", path, "--out", out, "-q")
    assert rc == 2 and "cannot be flown again" in err and "the planner" in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    rc, text, _ = cli("report", path)
    assert rc == 0 and rows(text)["not recorded"].startswith("the planner (a MissionPlanner")


def test_a_model_that_neither_its_mjcf_nor_its_mission_makes_is_not_flown_again() -> None:
    """A Scene made by hand of an edited model and the file's own MJCF: no rerun."""
    scene = load_scene(SQUARE)
    heavier = mujoco.MjModel.from_xml_string(scene.xml.replace('mass="3.23"', 'mass="3.33"', 1))
    odd = mjswarm.Scene(model=heavier, mission=scene.mission, xml=scene.xml, from_xml=True)
    rec = mjswarm.Recorder.for_scene(odd, duration=0.05)
    mjswarm.Simulation(odd).run(0.05, [rec])
    run = rec.recording()
    assert run.meta["not_recorded"] == [
        "the model (changed in Python: neither scene_xml's nor the one its mission builds)"
    ]
    with pytest.raises(RecordingError, match=r"cannot be flown again: .*the model \(changed"):
        rerun_scene(run)
