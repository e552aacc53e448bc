"""The ``mjswarm`` command line: builds the parser and dispatches to one module per subcommand.

Every subcommand lives in its own module of :mod:`mjswarm.cli` (listed in :data:`SUBCOMMANDS`),
which provides ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``, and
imports MuJoCo and the rest of the library only inside ``run``.

Exit codes (the same for every subcommand):

===  =====================================================================================
0    the command ran
1    the run itself failed: the simulation diverged, the planner found no passage to the
     goal that the drones fit through, ``sim --assert-success`` and the mission's verdict
     is failure; also an internal error (a bug, see below)
2    bad input or an unusable environment: a malformed mission or scene, a wrong option
     or output name, a missing, unreadable or corrupt file, a run too long to record, no
     working OpenGL for a video. One line on stderr names the problem; no output file is
     left behind
130  interrupted by SIGINT (Ctrl-C)
143  terminated by SIGTERM
===  =====================================================================================

Log records of the library and MuJoCo's warnings are printed as one line each on stderr
(:mod:`mjswarm.cli.logs`; MuJoCo writes no ``MUJOCO_LOG.TXT`` while a command runs). No
user-caused problem prints a traceback. An exception that is not one of mjswarm's own
(:class:`~mjswarm.errors.MjswarmError`) is a bug: it is reported in one line, ``mjswarm:
internal error: ...``, with exit code 1; set ``MJSWARM_TRACEBACK=1`` to see the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from mjswarm import __version__
from mjswarm.cli import logs
from mjswarm.cli.signals import EXIT_SIGINT, EXIT_SIGTERM, Terminated, signals_raise
from mjswarm.errors import FlightError, MjswarmError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2

#: Subcommand name -> the module that implements it.
SUBCOMMANDS: dict[str, str] = {
    "sim": "mjswarm.cli.sim",
    "build": "mjswarm.cli.build",
    "replay": "mjswarm.cli.replay",
    "plot": "mjswarm.cli.plot",
    "report": "mjswarm.cli.report",
    "sweep": "mjswarm.cli.sweep",
    "scenes": "mjswarm.cli.scenes",
    "export": "mjswarm.cli.export",
    "bench": "mjswarm.cli.bench",
}

TRACEBACK_VAR = "MJSWARM_TRACEBACK"


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {' '.join(message.split())}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(
        prog="mjswarm",
        description="Multi-quadrotor formation flight in MuJoCo: MPC + improved APF.",
        epilog="exit codes: 0 ok, 1 the run failed, 2 bad input, 130 SIGINT, 143 SIGTERM",
    )
    parser.add_argument("--version", action="version", version=f"mjswarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in SUBCOMMANDS.items():
        mod = importlib.import_module(module)
        doc = (mod.__doc__ or "").split("\n\n")[0].strip()
        mod.add_arguments(sub.add_parser(name, help=mod.HELP, description=doc))
    return parser


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _fail(message: str, code: int) -> int:
    print(f"mjswarm: {message}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mjswarm`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # what was given, as given (a recording keeps it: mjswarm.io.record, meta "command")
    args.argv = [str(a) for a in (sys.argv[1:] if argv is None else argv)]
    logs.setup(bool(getattr(args, "quiet", False)))
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        module = importlib.import_module(SUBCOMMANDS[args.command])
        with signals_raise(), warnings.catch_warnings():
            # GLFW warns on stderr before MuJoCo raises (no display): the error says it all
            warnings.filterwarnings("ignore", module=r"glfw(\.|$)")
            return int(module.run(args))
    except KeyboardInterrupt:
        return _fail("interrupted (SIGINT); nothing written", EXIT_SIGINT)
    except Terminated:
        return _fail("terminated (SIGTERM); nothing written", EXIT_SIGTERM)
    except MjswarmError as exc:
        code = EXIT_FAILED if isinstance(exc, FlightError) else EXIT_BAD_INPUT
        return _fail(f"error: {_one_line(exc)}", code)
    except MemoryError:
        return _fail("error: out of memory (a shorter --duration or fewer drones?)", EXIT_BAD_INPUT)
    except OSError as exc:  # a file that cannot be read or written, a full disk
        where = f"{exc.filename}: " if exc.filename else ""
        what = exc.strerror or _one_line(exc)
        return _fail(f"error: {where}{what}", EXIT_BAD_INPUT)
    except Exception as exc:
        text = _one_line(exc)
        if "MUJOCO_GL" in text:  # MuJoCo refuses the OpenGL backend named in the environment
            return _fail(f"error: {text} (use egl, osmesa or glfw, or unset it)", EXIT_BAD_INPUT)
        if os.environ.get(TRACEBACK_VAR) == "1":
            raise
        return _fail(
            f"internal error: {type(exc).__name__}: {text} "
            f"(a bug; {TRACEBACK_VAR}=1 shows the traceback)",
            EXIT_FAILED,
        )
    finally:
        logs.restore_mujoco_warnings()
        if "mjswarm.kernels" in sys.modules:  # a command that flew: its notice ends with it
            logs.tell_compiling(False)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
