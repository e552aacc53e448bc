"""The ``mjswarm`` command line: the only place that parses arguments or prints.

One module per subcommand; :func:`main` dispatches. Exit codes: 0 the command
ran; 1 the run itself failed (diverged, or ``--assert-success`` and the
mission failed); 2 bad input; 130 interrupted.
"""

from mjswarm.cli.main import main

__all__ = ["main"]
