"""The shipped missions by name: from any folder, a file path first, unknown names listed."""

from __future__ import annotations

import csv
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from mjswarm.errors import SceneError
from mjswarm.scene.builder import load_scene
from mjswarm.scene.catalog import MISSIONS_DIR, shipped_names
from mjswarm.scene.mission import load_mission

ROOT = Path(__file__).resolve().parent.parent

CliResult = tuple[int, str, str]


def _stems() -> list[str]:
    """The shipped names, read off the folder by hand."""
    return sorted({p.stem for p in MISSIONS_DIR.iterdir() if p.suffix in (".xml", ".yaml")})


def test_the_repository_scenes_folder_is_the_package_folder() -> None:
    assert (ROOT / "scenes").resolve() == MISSIONS_DIR.resolve()
    assert MISSIONS_DIR.resolve().is_relative_to((ROOT / "mjswarm").resolve())
    assert {"square_static", "square_dynamic", "hexagon_static", "hexagon_dynamic"} <= set(
        shipped_names()
    )
    tracked = subprocess.run(
        ["git", "ls-files", "-s", "scenes"], cwd=ROOT, capture_output=True, text=True
    )
    if tracked.returncode != 0 or not tracked.stdout:
        pytest.skip("not a git checkout")
    # one copy of the files: git holds scenes as a link (mode 120000), not a second folder
    assert tracked.stdout.split()[0] == "120000" and len(tracked.stdout.splitlines()) == 1


def test_scenes_lists_every_shipped_mission_with_its_own_description(
    cli: Callable[..., CliResult], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    rc, out, err = cli("scenes")
    assert (rc, err) == (0, "")
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == _stems()
    for line in lines:
        name, description = line.split(None, 1)
        data = yaml.safe_load((MISSIONS_DIR / f"{name}.yaml").read_text(encoding="utf-8"))
        assert description == " ".join(data["description"].split())


def test_a_name_loads_the_shipped_scene_from_any_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    scene = load_scene("square_static")
    assert Path(scene.source) == MISSIONS_DIR / "square_static.xml"
    assert scene.xml == (ROOT / "scenes" / "square_static.xml").read_text(encoding="utf-8")
    mission = load_mission("square_static")  # a mission: the .yaml
    assert mission.to_json() == load_mission(ROOT / "scenes" / "square_static.yaml").to_json()
    from mjswarm.envs.core import as_scene  # the envs' scene=

    assert as_scene("square_static").xml == scene.xml


def test_an_existing_path_wins_over_a_shipped_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("square_static").write_text("not a scene\n", encoding="utf-8")
    with pytest.raises(SceneError, match=r"^square_static: expected a scene \.xml"):
        load_scene("square_static")
    Path("hexagon_static").mkdir()
    with pytest.raises(SceneError, match=r"^hexagon_static: is a folder"):
        load_scene("hexagon_static")


def test_an_unknown_name_is_one_line_listing_the_shipped_names(
    cli: Callable[..., CliResult], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    for command in ("sim", "sweep", "build"):
        extra = {"sim": [], "sweep": ["--seeds", "0:1"], "build": ["-o", "x.xml"]}[command]
        rc, _, err = cli(command, "hexagon_dynamo", *extra)
        assert rc == 2 and len(err.strip().splitlines()) == 1, (command, err)
        assert "hexagon_dynamo: no such file, nor a shipped scene" in err
        assert all(name in err for name in _stems()), err
    assert list(tmp_path.iterdir()) == []
    # a path with a folder is a missing file, not a name
    rc, _, err = cli("sim", "scenes/square_static.xml")
    assert rc == 2 and err.strip() == "mjswarm: error: scenes/square_static.xml: no such file"


def test_sweep_and_build_take_a_name(
    cli: Callable[..., CliResult], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    rc, _, err = cli(
        "sweep", "step_response", "--seeds", "0:1", "--duration", "0.1", "--workers", "1",
        "-o", "rows.csv",
    )  # fmt: skip
    assert rc == 0, err
    with open("rows.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    assert (row["seed"], row["ok"], row["error"]) == ("0", "True", "")
    rc, _, err = cli("build", "step_response", "-o", "step.xml")
    assert rc == 0, err
    shipped = (MISSIONS_DIR / "step_response.xml").read_text(encoding="utf-8")
    assert Path("step.xml").read_text(encoding="utf-8") == shipped


def test_a_shipped_scene_without_its_mission_file_lists_its_embedded_description(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mjswarm.scene import catalog

    (tmp_path / "steps.xml").write_bytes((MISSIONS_DIR / "step_response.xml").read_bytes())
    (tmp_path / "notes.txt").write_text("not a mission\n", encoding="utf-8")
    monkeypatch.setattr(catalog, "MISSIONS_DIR", tmp_path)
    (only,) = catalog.shipped_scenes()
    data = yaml.safe_load((MISSIONS_DIR / "step_response.yaml").read_text(encoding="utf-8"))
    assert (only.name, only.files) == ("steps", (tmp_path / "steps.xml",))
    assert only.description == data["description"]
    assert catalog.scene_path("steps") == tmp_path / "steps.xml"
    with pytest.raises(
        SceneError, match=r"^steps: no such file, nor a shipped scene \(shipped: steps\)$"
    ):
        catalog.scene_path("steps", suffixes=(".yaml",))
