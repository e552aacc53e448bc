"""The shipped missions, found by name.

The package carries its missions in ``mjswarm/scene/missions/`` (the repository's
``scenes/`` is a link to that folder): each a mission ``NAME.yaml`` and the scene
``NAME.xml`` built from it. Wherever a scene or mission file is taken (:func:`mjswarm.load_scene`,
:func:`mjswarm.load_mission`, ``mjswarm sim``, ``mjswarm sweep``, the envs' ``scene=``), a
shipped name stands for its file; a path to an existing file always wins.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from mjswarm.errors import SceneError

#: the folder of the shipped missions
MISSIONS_DIR = Path(str(resources.files("mjswarm.scene") / "missions"))

#: the suffixes a shipped mission's files have, in the order a name picks them
SHIPPED_SUFFIXES = (".xml", ".yaml")


@dataclass(frozen=True)
class ShippedScene:
    """One shipped mission.

    Attributes:
        name: the file name without its suffix (``"hexagon_dynamic"``).
        files: its files, a scene ``.xml`` before a mission ``.yaml``.
        description: the mission's own ``description`` (one line; ``""`` if it has none).
    """

    name: str
    files: tuple[Path, ...]
    description: str


def shipped_names() -> tuple[str, ...]:
    """The names of the shipped missions, sorted."""
    return tuple(sorted({p.stem for p in _files()}))


def shipped_scenes() -> tuple[ShippedScene, ...]:
    """Every shipped mission with its files and description, sorted by name."""
    files = _files()
    out = []
    for name in shipped_names():
        mine = tuple(p for suffix in SHIPPED_SUFFIXES for p in files if p.name == name + suffix)
        out.append(ShippedScene(name=name, files=mine, description=_description(mine)))
    return tuple(out)


def scene_path(scene: str | Path, *, suffixes: tuple[str, ...] = SHIPPED_SUFFIXES) -> Path:
    """The file ``scene`` names: an existing path as given, else a shipped mission's file.

    Args:
        scene: a path, or the name of a shipped mission (``"hexagon_dynamic"``, no folder
            and no suffix).
        suffixes: the kinds of file the caller reads, in order of preference: a name picks
            its first shipped file with one of them.

    Returns:
        ``Path(scene)`` when that exists (a folder too: the caller says what is wrong with
        it) or when it is not a bare name (the caller reports the missing file); the
        shipped file otherwise.

    Raises:
        SceneError: ``scene`` is a bare name that is no shipped mission (the message lists
            the shipped names).
    """
    p = Path(scene)
    if p.exists() or not _bare(scene):
        return p
    for suffix in suffixes:
        shipped = MISSIONS_DIR / f"{p.name}{suffix}"
        if shipped.is_file():
            return shipped
    names = ", ".join(shipped_names())
    raise SceneError(f"{scene}: no such file, nor a shipped scene (shipped: {names})")


def _bare(scene: str | Path) -> bool:
    """A name with no folder and no suffix (``hexagon_dynamic``, not ``./x`` or ``x.xml``)."""
    text = str(scene)
    p = Path(text)
    return bool(text) and p.name == text and not p.suffix and text not in (".", "..")


def _files() -> list[Path]:
    if not MISSIONS_DIR.is_dir():
        return []
    return sorted(p for p in MISSIONS_DIR.iterdir() if p.suffix in SHIPPED_SUFFIXES and p.is_file())


def _description(files: tuple[Path, ...]) -> str:
    """The mission's ``description``: from its ``.yaml``, else from the scene's embedded JSON."""
    data: object = None
    for p in sorted(files, key=lambda p: p.suffix != ".yaml"):
        if p.suffix == ".yaml":
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        else:
            from mjswarm.scene.builder import MISSION_TEXT

            node = ET.parse(p).getroot().find(f"./custom/text[@name='{MISSION_TEXT}']")
            if node is not None:
                data = json.loads(node.get("data") or node.text or "null")
        if isinstance(data, dict):
            return " ".join(str(data.get("description", "")).split())
    return ""
