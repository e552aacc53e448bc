"""Compiled kernels (Numba) of the control tick, each the one implementation of its maths.

* :mod:`mjswarm.kernels.field`: the potential field (imported by
  :mod:`mjswarm.planning.apf` and :mod:`mjswarm.planning.avoidance`);
* :mod:`mjswarm.kernels.planner`: the paper planner's tick (the dense consensus step, the
  surface field's inputs, the reference update; :mod:`mjswarm.planning.planner`,
  :mod:`mjswarm.planning.consensus`);
* :mod:`mjswarm.kernels.mpc`: the MPC cascade's tick and its speed governor
  (:mod:`mjswarm.control.mpc`, :mod:`mjswarm.control.base`);
* :mod:`mjswarm.kernels.mixer`: the mixer (:class:`mjswarm.vehicle.mixer.Mixer`).

Numba is a dependency; where it cannot be imported, the first kernel called raises a
one-line :class:`~mjswarm.errors.ConfigError` naming it (:mod:`mjswarm.kernels._jit`).
Compilation is cached by Numba next to this package (or, where that is not writable, in
Numba's per-user cache folder; ``NUMBA_CACHE_DIR`` moves it); a cold cache costs some
seconds once, a warm one a few tenths of a second at the first tick
(``scripts/bench_apf.py --startup`` measures both).
"""

from __future__ import annotations

import importlib

__all__ = ["available"]


def available() -> bool:
    """Whether Numba imports here (the kernels can run)."""
    try:
        importlib.import_module("numba")
    except Exception:  # missing, or unusable on this platform
        return False
    return True
