"""The command line's log output: one line on stderr per record, MuJoCo's warnings included.

The library logs with :mod:`logging` (the ``mjswarm`` loggers) and never prints; MuJoCo prints
its warnings itself (``WARNING: ...`` on stdout or stderr, and a ``MUJOCO_LOG.TXT`` in the
current folder). While a command runs, :func:`route_mujoco_warnings` replaces MuJoCo's handler
with one that makes each warning a record of the ``mujoco`` logger, and :func:`setup` prints
the records of both loggers as ``mjswarm: warning: ...`` lines. So nothing lands in the user's
folder, and a run that diverges says so in the one line of its
:class:`~mjswarm.sim.simulation.DivergedError`: the instability warning that comes with it
(:data:`DIVERGENCE_WARNING`) is logged at DEBUG level, below what the command prints.

MuJoCo reads ``MUJOCO_GL`` when it is first imported, so :func:`route_mujoco_warnings` (which
imports it) is called by each subcommand once the OpenGL backend is settled;
:func:`restore_mujoco_warnings` puts MuJoCo's own handler back when the command ends.
"""

from __future__ import annotations

import logging
import sys
from typing import Any

#: The start of MuJoCo's warning of an unstable simulation (``mjWARN_BADQACC``), which the
#: simulation reports as a DivergedError: logged at DEBUG level, not printed a second time.
DIVERGENCE_WARNING = "Nan, Inf or huge value in QACC"

#: The loggers whose records the command line prints.
LOGGERS: tuple[str, ...] = ("mjswarm", "mujoco")

mujoco_log = logging.getLogger("mujoco")


class _StderrHandler(logging.Handler):
    """Writes each record as one line to whatever ``sys.stderr`` is at the time."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            print(self.format(record), file=sys.stderr, flush=True)
        except Exception:  # logging must never take the command down
            self.handleError(record)


class _Formatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return f"mjswarm: {record.levelname.lower()}: {' '.join(record.getMessage().split())}"


HANDLER = _StderrHandler()
HANDLER.setFormatter(_Formatter())


def setup(quiet: bool = False) -> None:
    """Print the records of :data:`LOGGERS` on stderr: warnings and worse (``quiet``: errors)."""
    for name in LOGGERS:
        logger = logging.getLogger(name)
        if HANDLER not in logger.handlers:
            logger.addHandler(HANDLER)
        logger.propagate = False
        logger.setLevel(logging.ERROR if quiet else logging.WARNING)


def mujoco_warning(text: str) -> None:
    """MuJoCo's warning handler while a command runs: a record of the ``mujoco`` logger."""
    message = " ".join(str(text).split())
    level = logging.DEBUG if message.startswith(DIVERGENCE_WARNING) else logging.WARNING
    mujoco_log.log(level, "%s", message)


_saved: list[Any] = []  # MuJoCo's handler before ours (None: its default), while ours is set


def route_mujoco_warnings() -> None:
    """From now until :func:`restore_mujoco_warnings`, MuJoCo's warnings are log records.

    Imports MuJoCo: call it once the OpenGL backend is chosen. Calling it again is harmless.
    """
    import mujoco

    current = mujoco.get_mju_user_warning()
    if current is mujoco_warning:
        return
    _saved[:] = [current]
    mujoco.set_mju_user_warning(mujoco_warning)


def restore_mujoco_warnings() -> None:
    """Put back the handler :func:`route_mujoco_warnings` replaced (no-op if it did not)."""
    if not _saved:
        return
    mujoco = sys.modules.get("mujoco")
    previous = _saved.pop()
    if mujoco is not None and mujoco.get_mju_user_warning() is mujoco_warning:
        mujoco.set_mju_user_warning(previous)


def worker_setup() -> None:
    """The same in a worker process of ``mjswarm sweep`` (it writes to the sweep's stderr)."""
    setup()
    route_mujoco_warnings()


#: What the command line says while Numba compiles the kernels (a cold cache).
COMPILING = "mjswarm: compiling the kernels (once after an install or an upgrade)..."


def tell_compiling(on: bool = True) -> None:
    """Say :data:`COMPILING` on stderr if and when Numba compiles a kernel during this
    command (a kernel its cache already holds is loaded silently; see
    :func:`mjswarm.kernels.on_compile`); ``on`` False: not (``-q``, and when a command ends,
    so that a later command in the same process says it only if it asks)."""
    from mjswarm.kernels import on_compile

    on_compile((lambda: print(COMPILING, file=sys.stderr, flush=True)) if on else None)
