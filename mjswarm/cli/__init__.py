"""The ``mjswarm`` command line: the only place that parses arguments or prints.

One module per subcommand (:mod:`~mjswarm.cli.sim`, :mod:`~mjswarm.cli.build`,
:mod:`~mjswarm.cli.replay`, :mod:`~mjswarm.cli.plot`, :mod:`~mjswarm.cli.report`,
:mod:`~mjswarm.cli.sweep`); :func:`main` (:mod:`~mjswarm.cli.main`) builds the parser and
dispatches. Exit codes: 0 the command ran; 1 the run itself failed (diverged, or
``--assert-success`` and the mission failed) or an internal error; 2 bad input; 130
interrupted by SIGINT; 143 terminated by SIGTERM (see :mod:`mjswarm.cli.main`).
"""

from mjswarm.cli.main import main

__all__ = ["main"]
