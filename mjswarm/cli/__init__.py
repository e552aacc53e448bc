"""The ``mjswarm`` command line: the only place that parses arguments or prints.

One module per subcommand (:mod:`~mjswarm.cli.sim`, :mod:`~mjswarm.cli.build`,
:mod:`~mjswarm.cli.replay`, :mod:`~mjswarm.cli.plot`, :mod:`~mjswarm.cli.report`,
:mod:`~mjswarm.cli.sweep`); :func:`main` (:mod:`~mjswarm.cli.main`) builds the parser and
dispatches. Exit codes: 0 the command ran; 1 the run itself failed (diverged, or
``--assert-success`` and the mission failed) or an internal error; 2 bad input; 130
interrupted by SIGINT; 143 terminated by SIGTERM (see :mod:`mjswarm.cli.main`).
"""

import os

# One BLAS thread unless the user asks for more, set before NumPy loads its BLAS: every
# matrix of a control tick is small, and on a busy machine BLAS threads waiting for
# cores cost more than they save (a factorisation at start-up took 0.43 s instead of
# 0.03 s under load). Sweep workers do the same (mjswarm.experiments.sweep).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from mjswarm.cli.main import main  # noqa: E402

__all__ = ["main"]
