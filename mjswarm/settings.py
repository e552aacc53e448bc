"""Typed settings from user mappings: a frozen dataclass filled strictly from a dict.

Every tunable part (a controller, a planner's field, a force) keeps its
settings in a frozen dataclass whose ``__post_init__`` checks the values;
:func:`settings_from_mapping` fills one from a mission file's mapping, so that
an unknown key or a wrong value is an error naming the file's section and key
when the mission is loaded, not when the run starts.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np

from mjswarm.errors import ConfigError, MjswarmError

T = TypeVar("T")

__all__ = ["check_array", "check_boolean", "check_number", "settings_from_mapping"]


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
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if f.init and required and f.name not in data:
            raise ConfigError(f"{where}.{f.name}: required key is missing")
    try:
        return cls(**{k: _plain(v) for k, v in data.items()})
    except MjswarmError as exc:
        # a message that starts with the field's name ("radius: must be > 0") names the key
        msg = str(exc)
        sep = "." if msg.split(":", 1)[0].split("[", 1)[0] in valid else ": "
        raise ConfigError(f"{where}{sep}{msg}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {' '.join(str(exc).split())}") from None


# ------------------------------------------------------------ value checks
# For settings dataclasses' ``__post_init__``: pass the field's name as ``where``
# and the message names the key (``"radius: must be > 0, got -1"``), which
# :func:`settings_from_mapping` turns into ``"obstacles[0].radius: ..."``.


def check_number(
    value: Any,
    where: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
) -> float:
    """``value`` as a finite float, or a ConfigError naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ConfigError(f"{where}: must be finite, got {out}")
    if positive and out <= 0:
        raise ConfigError(f"{where}: must be > 0, got {out:g}")
    if minimum is not None and out < minimum:
        raise ConfigError(f"{where}: must be >= {minimum:g}, got {out:g}")
    if maximum is not None and out > maximum:
        raise ConfigError(f"{where}: must be <= {maximum:g}, got {out:g}")
    return out


def check_boolean(value: Any, where: str) -> bool:
    """``value`` if it is true or false, or a ConfigError naming ``where``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    return bool(value)


def check_array(value: Any, where: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``None``: any length), entries finite."""
    try:
        out = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(
            f"{where}: expected numbers of shape {_shape(shape)}, got {value!r}"
        ) from None
    if (
        isinstance(value, (str, bytes, bool))
        or out.ndim != len(shape)
        or any(want is not None and got != want for got, want in zip(out.shape, shape))
    ):
        raise ConfigError(f"{where}: expected shape {_shape(shape)}, got {value!r}")
    if not np.all(np.isfinite(out)):
        raise ConfigError(f"{where}: entries must be finite, got {value!r}")
    return out


def _shape(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
