"""SIGINT and SIGTERM for the command line: stop cleanly, exit 130 or 143.

Two ways of taking a signal, each installed only while it is needed and set back after:

- :func:`signals_raise`, around every command: SIGTERM raises :class:`Terminated` (as Ctrl-C
  raises ``KeyboardInterrupt``), so that ``finally`` blocks run and a half-written output's
  temporary file is removed (:func:`mjswarm.io.atomic.atomic_path`); the command exits 143.
- :class:`GracefulStop`, around a simulation: the first SIGINT or SIGTERM only asks the run to
  stop at the end of the current control tick (it is the ``stop`` callback of
  :meth:`mjswarm.sim.simulation.Simulation.run`), so what was simulated can be saved; a second
  signal raises at once, as above.

Exit codes follow the shell's convention, 128 + the signal's number: 130 for SIGINT, 143 for
SIGTERM.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

EXIT_SIGINT = 128 + int(signal.SIGINT)  # 130
EXIT_SIGTERM = 128 + int(signal.SIGTERM)  # 143


class Terminated(BaseException):
    """SIGTERM arrived (a ``BaseException``, like ``KeyboardInterrupt``: not an error)."""


def exit_code(signum: int) -> int:
    """The exit code after signal ``signum``: 128 + its number."""
    return 128 + int(signum)


def signal_name(signum: int) -> str:
    """``"SIGINT"``, ``"SIGTERM"``..."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def signals_raise() -> Iterator[None]:
    """While inside, SIGTERM raises :class:`Terminated` and SIGINT ``KeyboardInterrupt``.

    SIGINT too: a process started with SIGINT ignored (a background job of a script
    inherits that) would otherwise never see the Ctrl-C the exit code 130 promises.
    Main thread only; else a no-op.
    """
    if not _in_main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        del frame
        _raise_for(signum)

    old_term = signal.signal(signal.SIGTERM, handler)
    old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term if old_term is not None else signal.SIG_DFL)
        signal.signal(signal.SIGINT, old_int if old_int is not None else signal.SIG_DFL)


class GracefulStop:
    """Context manager: the first SIGINT/SIGTERM inside sets :attr:`signum`; a second raises.

    Call the instance (with any arguments) to ask whether a stop was requested: it serves as
    :meth:`~mjswarm.sim.simulation.Simulation.run`'s ``stop`` callback, checked after every
    control tick. Outside the main thread it installs nothing and never stops.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __call__(self, *args: Any) -> bool:
        return self.signum is not None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        del frame
        if self.signum is not None:  # the second signal: stop now
            _raise_for(signum)
        self.signum = signum

    def __enter__(self) -> GracefulStop:
        if _in_main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old if old is not None else signal.SIG_DFL)
        self._old.clear()
