"""Strict reading of user-written mappings (mission files, settings).

A :class:`Section` wraps one mapping and a dotted path for messages. Each
``get_*`` call consumes a key; :meth:`Section.done` then rejects any key that
nobody asked for, naming it and listing the valid ones. Every failure raises
:class:`~mjswarm.errors.ConfigError` with a one-line message that names the
offending entry.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.settings import check_array, check_number

__all__ = ["Section", "check_array", "check_number"]

_MISSING = object()


class Section:
    """One mapping of a user file, read key by key.

    Args:
        data: the mapping (``None`` reads as empty).
        path: where it sits in the file, e.g. ``"obstacles[2].motion"``.
    """

    def __init__(self, data: Any, path: str) -> None:
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            where = path or "top level"
            raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
        for key in data:
            if not isinstance(key, str):
                raise ConfigError(f"{path}: keys must be strings, got {key!r}")
        self.data: Mapping[str, Any] = data
        self.path = path
        self._used: set[str] = set()

    def _where(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        """Whether ``key`` is present (does not consume it)."""
        return key in self.data

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The value of ``key`` as written, or ``default``; error when required and absent."""
        self._used.add(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise ConfigError(f"{self._where(key)}: required key is missing")
        return default

    def section(self, key: str, *, required: bool = False) -> Section:
        """The sub-mapping under ``key`` (empty when absent and not required)."""
        value = self.raw(key) if required else self.raw(key, None)
        return Section(value, self._where(key))

    def number(
        self,
        key: str,
        default: Any = _MISSING,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        """A finite real number, optionally bounded."""
        return check_number(
            self.raw(key, default),
            self._where(key),
            minimum=minimum,
            maximum=maximum,
            positive=positive,
        )

    def integer(self, key: str, default: Any = _MISSING, *, minimum: int | None = None) -> int:
        """An integer (bools rejected), optionally bounded below."""
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ConfigError(f"{self._where(key)}: expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise ConfigError(f"{self._where(key)}: must be >= {minimum}, got {value}")
        return int(value)

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        """A true/false value."""
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise ConfigError(f"{self._where(key)}: expected true or false, got {value!r}")
        return value

    def string(self, key: str, default: Any = _MISSING, *, choices: Iterable[str] = ()) -> str:
        """A string, optionally one of ``choices``."""
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise ConfigError(f"{self._where(key)}: expected a string, got {value!r}")
        valid = tuple(choices)
        if valid and value not in valid:
            raise ConfigError(
                f"{self._where(key)}: unknown value {value!r}; valid: {', '.join(valid)}"
            )
        return value

    def vector(self, key: str, length: int, default: Any = _MISSING) -> np.ndarray:
        """A list of ``length`` finite numbers, as a float array."""
        return check_array(self.raw(key, default), self._where(key), (length,))

    def array(self, key: str, shape: tuple[int | None, ...], default: Any = _MISSING) -> np.ndarray:
        """A nested list of finite numbers with ``shape`` (``None`` = any length)."""
        return check_array(self.raw(key, default), self._where(key), shape)

    def done(self) -> None:
        """Reject keys that were never read."""
        unknown = [k for k in self.data if k not in self._used]
        if unknown:
            valid = ", ".join(sorted(self._used)) or "(none)"
            raise ConfigError(f"{self._where(unknown[0])}: unknown key; valid keys here: {valid}")
