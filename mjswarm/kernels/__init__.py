"""Compiled kernels (Numba) of the control tick.

:mod:`mjswarm.kernels.field` is the potential field's one implementation,
:mod:`mjswarm.kernels.mpc` the MPC cascade's tick and its speed governor, and
:mod:`mjswarm.kernels.tick` the tick's end (the geometry query's read-back, the crash
checks' common case, the recorder's sample): always compiled, imported by
:mod:`mjswarm.planning.apf`, :mod:`mjswarm.control.mpc`, :mod:`mjswarm.control.base`,
:mod:`mjswarm.sim.simulation`, :mod:`mjswarm.world.geometry` and :mod:`mjswarm.io.record`
(Numba is a dependency).

The mixer (:class:`mjswarm.vehicle.mixer.Mixer`) and the dense consensus step still have
a NumPy reference beside their compiled version (:mod:`mjswarm.kernels._numba`), which
repeats its arithmetic in the same order: the results are equal to floating-point
tolerance (``tests/test_kernels.py``; on the project's x86-64 machines bit for bit).
For those two, the switch, read at the first use:

* ``MJSWARM_COMPILED=1``: compiled; a :class:`~mjswarm.errors.ConfigError` if Numba cannot
  be imported.
* ``MJSWARM_COMPILED=0``: the NumPy reference.
* unset or empty: compiled when Numba imports, the reference otherwise.

:func:`use_compiled` overrides the variable within the process (tests, benchmarks).
Compilation is cached by Numba next to this package (or, where that is not writable, in
Numba's per-user cache folder; ``NUMBA_CACHE_DIR`` moves it); a cold cache costs a few
seconds once, a warm one a few tenths of a second at the first tick
(``scripts/bench_startup.py`` measures both). :func:`on_compile` tells when a cold cache
makes Numba compile (the command line's one-line notice).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from types import ModuleType
from typing import Any

from mjswarm.errors import ConfigError

__all__ = ["ENV_VAR", "active", "available", "enabled", "on_compile", "use_compiled"]

#: The environment variable of the switch.
ENV_VAR = "MJSWARM_COMPILED"

_UNSET = object()
_override: bool | None = None
_module: object = _UNSET  # the compiled module, None for the reference, _UNSET: not decided


def _import() -> ModuleType | None:
    try:
        return importlib.import_module("mjswarm.kernels._numba")
    except Exception:  # numba missing or unusable on this platform: the reference
        return None


def _wanted() -> bool | None:
    """True / False as asked, None for "when available"."""
    if _override is not None:
        return _override
    raw = os.environ.get(ENV_VAR, "").strip()
    if raw == "":
        return None
    if raw in ("0", "1"):
        return raw == "1"
    raise ConfigError(f"{ENV_VAR} must be 0 or 1 (or unset); got {raw!r}")


def active() -> ModuleType | None:
    """The compiled kernels' module, or None where the NumPy reference runs."""
    global _module
    if _module is _UNSET:
        want = _wanted()
        mod = None if want is False else _import()
        if want is True and mod is None:
            raise ConfigError(f"{ENV_VAR}=1 but numba cannot be imported (pip install numba)")
        _module = mod
    return _module  # type: ignore[return-value]


def enabled() -> bool:
    """Whether the compiled kernels run (decided at the first call)."""
    return active() is not None


def available() -> bool:
    """Whether Numba imports here (the compiled kernels could run)."""
    return _import() is not None


def use_compiled(flag: bool | None) -> None:
    """Force the compiled path (True), the reference (False), or follow the variable (None).

    ``use_compiled(True)`` without Numba raises :class:`~mjswarm.errors.ConfigError` at
    the next :func:`active`.
    """
    global _override, _module
    _override = flag
    _module = _UNSET


def on_compile(callback: Callable[[], None] | None) -> None:
    """Call ``callback()`` once, when Numba next compiles a kernel in this process (None:
    cancel a callback set before).

    Numba compiles only what its cache lacks (the first run after an install, an upgrade
    of Numba or Python, or an edit of a kernel's source); a kernel loaded from the cache
    is no compilation. One listener of Numba's ``numba:compile`` event serves every call.
    Nothing happens where Numba cannot be imported.
    """
    global _listener
    if _listener is None:
        if callback is None:
            return  # nothing set, nothing to cancel (and Numba not imported for it)
        try:
            from numba.core import event
        except ImportError:
            return

        class _Once(event.Listener):  # type: ignore[misc]
            def __init__(self) -> None:
                self.callback: Callable[[], None] | None = None

            def on_start(self, ev: Any) -> None:
                del ev
                call, self.callback = self.callback, None
                if call is not None:
                    call()

            def on_end(self, ev: Any) -> None:
                del ev

        _listener = _Once()
        event.register("numba:compile", _listener)
    _listener.callback = callback


_listener: Any = None  # the one listener of Numba's compile event, once set
