"""Named, pluggable parts: one registry per kind, a name added in one place.

Every kind of part a mission or the command line can name (controllers,
planners, leader paths, obstacle motions and shapes, airframes, forces) lives
in a :class:`Registry` next to the code that implements it::

    from mjswarm.control import CONTROLLERS

    @CONTROLLERS.register("hold")
    def _hold(...): ...

After that, ``controller: {type: hold}`` in a mission, ``--controller hold``
on the command line and ``CONTROLLERS.get("hold")`` in Python all find it.
Unknown names are a :class:`~mjswarm.errors.ConfigError` that lists the valid
ones.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar, overload

from mjswarm.errors import ConfigError

T = TypeVar("T")


class Registry(Generic[T]):
    """Names to parts of one kind.

    Args:
        kind: what the parts are, for messages (``"controller"``).
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}

    @overload
    def register(self, name: str) -> Callable[[T], T]: ...

    @overload
    def register(self, name: str, item: T, *, replace: bool = False) -> T: ...

    def register(
        self, name: str, item: T | None = None, *, replace: bool = False
    ) -> T | Callable[[T], T]:
        """Add ``item`` under ``name``; without ``item``, a decorator that adds its argument.

        Raises:
            ConfigError: ``name`` is not a word, or is taken and ``replace`` is False.
        """
        if not isinstance(name, str) or not name or any(c.isspace() or c in "/\\" for c in name):
            raise ConfigError(f"{self.kind} name must be a word without spaces, got {name!r}")

        def add(obj: T) -> T:
            if name in self._items and not replace:
                raise ConfigError(
                    f"{self.kind} {name!r} is already registered (pass replace=True to override)"
                )
            self._items[name] = obj
            return obj

        return add if item is None else add(item)

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for tests and plug-ins that clean up after themselves)."""
        self.get(name)
        del self._items[name]

    def get(self, name: str) -> T:
        """The part named ``name``; a ConfigError listing the valid names otherwise."""
        try:
            return self._items[name]
        except (KeyError, TypeError):
            raise ConfigError(
                f"unknown {self.kind} {name!r}; valid: {', '.join(self.names())}"
            ) from None

    def names(self) -> tuple[str, ...]:
        """The registered names, in registration order."""
        return tuple(self._items)

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self._items)})"
