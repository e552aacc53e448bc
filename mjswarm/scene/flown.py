"""The scene a run flew, written down: what a recording embeds so that it flies again.

A mission changed in Python (``dataclasses.replace(scene.mission, ...)``, a
:class:`~mjswarm.scene.builder.Scene` put together by hand) carries its old ``source``, and
its scene's MJCF the old mission. :func:`written_mission` writes the fields that differ from
the mission its source describes into that source; :func:`as_flown` makes the MJCF of the
model and mission a simulation holds: the mission's own scene where the model is the one
the mission builds (``model_from: mission``), else the given MJCF with the flown mission in
place of its own where that compiles to the model flown (``model_from: scene_xml``), and
otherwise says what the file cannot hold (:attr:`Flown.missing`).
"""

from __future__ import annotations

import dataclasses
import json
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import numpy as np

from mjswarm.errors import ConfigError, SceneError
from mjswarm.scene.mission import Mission, mission_from_dict, mission_from_json

if TYPE_CHECKING:
    import mujoco

#: the Mission fields written into a section of ``source`` (field -> key of ``source``)
_SECTIONS = {"apf_settings": "apf", "safety": "safety", "crash": "crash"}


def differences(a: Any, b: Any, where: str) -> list[str]:
    """Where two values differ (dataclasses, mappings and sequences field by field, arrays
    element by element, exactly)."""
    if a is b:
        return []
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        same = np.shape(a) == np.shape(b) and np.array_equal(a, b, equal_nan=True)
        return [] if same else [where]
    if dataclasses.is_dataclass(a) and not isinstance(a, type) and type(a) is type(b):
        return [
            d
            for f in dataclasses.fields(a)
            for d in differences(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
        ]
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        if a.keys() != b.keys():
            return [where]
        return [d for k in a for d in differences(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return [where]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    try:
        return [] if bool(a == b) else [where]
    except (TypeError, ValueError):
        return [where]


def written_mission(mission: Mission, parsed: Mission) -> Mission:
    """``mission`` with its ``source`` saying what it holds (``mission`` itself where it does).

    ``parsed`` is the mission ``mission.source`` was read as (``scene.mission`` before the
    overrides, or the mission embedded in a scene's MJCF). The fields that differ from it
    (``seed``, ``controller``, ``planner``, ``network``, ``apf_settings``, ``safety``,
    ``crash``) are written into the source, and the mission read back from it must equal
    ``mission`` in every field.

    Raises:
        ConfigError: a change that the source cannot hold (naming the field).
    """
    source = json.loads(json.dumps(mission.source))
    if mission.seed != parsed.seed:
        source["seed"] = int(mission.seed)
    for name in ("controller", "planner"):
        if getattr(mission, name) != getattr(parsed, name):
            section = source.get(name)
            source[name] = {
                **(section if isinstance(section, dict) else {}),
                "type": getattr(mission, name),
            }
    if mission.network != parsed.network:
        from mjswarm.network.settings import changed_models

        section = source.get("network")
        source["network"] = {
            **(section if isinstance(section, dict) else {}),
            **changed_models(mission.network, parsed.network),
        }
    for name, key in _SECTIONS.items():
        now, was = getattr(mission, name), getattr(parsed, name)
        if now == was:
            continue
        changed = {
            f.name: getattr(now, f.name)
            for f in dataclasses.fields(now)
            if getattr(now, f.name) != getattr(was, f.name)
        }
        section = source.get(key)
        source[key] = json.loads(
            json.dumps({**(section if isinstance(section, dict) else {}), **changed})
        )
    if source == json.loads(mission.to_json()) and mission.source == parsed.source:
        wrong = differences(mission, parsed, "mission")
        if not wrong:
            return mission
    again = mission_from_dict(source, origin=f"{mission.name} (as flown)")
    for f in dataclasses.fields(mission):
        if f.name == "source":
            continue
        wrong = differences(getattr(again, f.name), getattr(mission, f.name), f.name)
        if wrong:
            raise ConfigError(
                f"{mission.name}: the override of {wrong[0]} is not written into the "
                "mission's source (a recording would not say how the run was flown)"
            )
    return again


@dataclass(frozen=True)
class Flown:
    """What a recording embeds of a run: :func:`as_flown`'s answer.

    Attributes:
        xml: the MJCF, its embedded mission the one flown.
        from_xml: the model flown is ``xml`` compiled (``model_from: scene_xml``); False:
            the one its mission builds (``model_from: mission``).
        missing: what flew the run that ``xml`` does not hold (empty: nothing).
    """

    xml: str
    from_xml: bool
    missing: tuple[str, ...] = ()


#: the model fields that the mission's custom text changes (nothing a simulation reads)
_TEXT_FIELDS = {"nbuffer", "ntextdata", "text_adr", "text_size", "text_data"}

#: an opening ``<text ...>`` tag (quoted values may hold ``>``)
_TEXT_TAG = re.compile(r'<text\b(?:[^>"\']|"[^"]*"|\'[^\']*\')*>')


def _mission_element(xml: str) -> tuple[int, int, ET.Element] | None:
    """Where the custom text of the mission is in ``xml``, and the element (None: not once)."""
    found = []
    for tag in _TEXT_TAG.finditer(xml):
        start, end = tag.start(), tag.end()
        if not tag.group(0).endswith("/>"):
            close = xml.find("</text>", end)
            if close < 0:
                return None
            end = close + len("</text>")
        try:
            element = ET.fromstring(xml[start:end])
        except ET.ParseError:
            continue
        if element.get("name") == "mjswarm/mission":
            found.append((start, end, element))
    return found[0] if len(found) == 1 else None


def _with_mission(xml: str, mission: Mission) -> str | None:
    """``xml`` with ``mission`` in place of the mission it carries (None: it carries none)."""
    found = _mission_element(xml)
    if found is None:
        return None
    text = mission.to_json()
    element = (
        f'<text name="mjswarm/mission"><![CDATA[{text}]]></text>'
        if "]]>" not in text
        else f'<text name="mjswarm/mission" data={quoteattr(text)}/>'
    )
    return xml[: found[0]] + element + xml[found[1] :]


def _embedded(xml: str) -> Mission | None:
    found = _mission_element(xml)
    if found is None:
        return None
    raw = found[2].get("data", found[2].text)
    try:
        return None if raw is None else mission_from_json(raw, origin="scene_xml")
    except (ConfigError, SceneError):
        return None


#: the last question and answer of :func:`as_flown` (a run recorded again, an environment's
#: next episode, flies the same objects; held, so that their ids are not reused)
_LAST: list[tuple[Any, Mission, str, bool, Flown]] = []


def as_flown(model: mujoco.MjModel, mission: Mission, xml: str, *, from_xml: bool) -> Flown:
    """The MJCF that flies ``mission`` on ``model`` again, or what it cannot hold.

    Args:
        model: the model flown.
        mission: the mission flown.
        xml: the scene's MJCF as given (its embedded mission may be another).
        from_xml: ``model`` was compiled from ``xml`` (a scene file), not built.
    """
    if _LAST:
        m, mi, x, f, answer = _LAST[0]
        if m is model and mi is mission and f == from_xml and x == xml:
            return answer
    flown = _as_flown(model, mission, xml, from_xml=from_xml)
    _LAST[:] = [(model, mission, xml, from_xml, flown)]
    return flown


def _as_flown(model: mujoco.MjModel, mission: Mission, xml: str, *, from_xml: bool) -> Flown:
    import mujoco

    from mjswarm.scene.builder import build_scene, model_differences

    def same(other: mujoco.MjModel) -> bool:  # the mission's text aside
        return set(model_differences(other, model)) <= _TEXT_FIELDS

    if not xml:
        return Flown(xml, from_xml, ("the scene (the recorder was given no scene_xml)",))
    parsed = _embedded(xml)
    if parsed is None:
        return Flown(xml, from_xml, ("the mission (scene_xml carries no valid one)",))
    try:
        written = written_mission(mission, parsed)
    except ConfigError as exc:
        return Flown(xml, from_xml, (f"the mission ({exc})",))
    text = xml if written is mission else _with_mission(xml, written)
    assert text is not None  # xml carries one (parsed above)

    def compiled() -> Flown | None:
        try:
            match = same(mujoco.MjModel.from_xml_string(text))
        except ValueError:
            return None
        return Flown(text, True) if match else None

    def built() -> Flown | None:
        try:
            scene = build_scene(written)
        except (ConfigError, SceneError):
            return None
        return Flown(scene.xml, False) if same(scene.model) else None

    for attempt in (compiled, built) if from_xml else (built, compiled):
        found = attempt()
        if found is not None:
            return found
    return Flown(
        text,
        from_xml,
        ("the model (changed in Python: neither scene_xml's nor the one its mission builds)",),
    )
