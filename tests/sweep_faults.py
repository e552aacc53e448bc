"""Run functions for sweeps that must fail on purpose (``sweep(run=...)`` in tests/test_sweep.py).

They live in a module of their own, not in a test file, because the process pool's workers
import them by name: importing this module costs them nothing but mjswarm. Each flies the
real run (:func:`mjswarm.experiments.sweep.run_one`) for every seed not named.
"""

from __future__ import annotations

import os
from collections.abc import Collection

from mjswarm.experiments.sweep import RunRow, RunSpec, run_one


def raise_on(seeds: Collection[int], spec: RunSpec, seed: int) -> RunRow:
    """The run of each seed in ``seeds`` raises RuntimeError (bind ``seeds`` with partial)."""
    if seed in seeds:
        raise RuntimeError(f"seed {seed} asked to fail")
    return run_one(spec, seed)


def die_on(seeds: Collection[int], spec: RunSpec, seed: int) -> RunRow:
    """The worker process running a seed in ``seeds`` exits at once, without a word."""
    if seed in seeds:
        os._exit(70)
    return run_one(spec, seed)
