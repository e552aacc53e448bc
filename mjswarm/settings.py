"""Typed settings from user mappings: a frozen dataclass filled strictly from a dict.

Every tunable part (a controller, a planner's field, a force) keeps its
settings in a frozen dataclass whose ``__post_init__`` checks the values;
:func:`settings_from_mapping` fills one from a mission file's mapping, so that
an unknown key or a wrong value is an error naming the file's section and key
when the mission is loaded, not when the run starts.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from mjswarm.errors import ConfigError, MjswarmError

T = TypeVar("T")

__all__ = ["settings_from_mapping"]


def _plain(value: Any) -> Any:
    """YAML/JSON lists as tuples (hashable, like the dataclasses' defaults)."""
    if isinstance(value, list):
        return tuple(_plain(v) for v in value)
    return value


def settings_from_mapping(cls: type[T], data: Any, where: str) -> T:
    """An instance of the settings dataclass ``cls`` from ``data`` (a mapping or None).

    Missing keys keep their defaults. Raises a ConfigError naming ``where``
    (``"controller.mpc"``) and the key for an unknown key (listing the valid
    ones) or a value the dataclass rejects.
    """
    if isinstance(data, cls):
        return data
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
    valid = [f.name for f in dataclasses.fields(cls) if f.init]  # type: ignore[arg-type]
    for key in data:
        if key not in valid:
            raise ConfigError(f"{where}.{key}: unknown key; valid keys here: {', '.join(valid)}")
    try:
        return cls(**{k: _plain(v) for k, v in data.items()})
    except MjswarmError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {' '.join(str(exc).split())}") from None
