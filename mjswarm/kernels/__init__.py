"""Compiled kernels (Numba) of the control tick, each the one implementation of its maths.

* :mod:`mjswarm.kernels.field`: the potential field (imported by
  :mod:`mjswarm.planning.apf` and :mod:`mjswarm.planning.avoidance`);
* :mod:`mjswarm.kernels.planner`: the paper planner's tick (the dense consensus step, the
  surface field's inputs, the reference update; :mod:`mjswarm.planning.planner`,
  :mod:`mjswarm.planning.consensus`);
* :mod:`mjswarm.kernels.guide`: the guided planner's guide (the cost-to-go on its grid, the
  walk down it, the clearance lookups and line-of-sight checks, the carrot;
  :mod:`mjswarm.planning.guide`);
* :mod:`mjswarm.kernels.deadlock`: the guided planner's deadlock check
  (:mod:`mjswarm.planning.deadlock`);
* :mod:`mjswarm.kernels.filing`: the file's nearest track points and the followers'
  drawing-to (:mod:`mjswarm.planning.filing`, :mod:`mjswarm.planning.guided`);
* :mod:`mjswarm.kernels.safety`: the safety filter's rows, its projection's common case and
  its candidates (:mod:`mjswarm.planning.safety`, :mod:`mjswarm.control.filter`);
* :mod:`mjswarm.kernels.mpc`: the MPC cascade's tick and its speed governor
  (:mod:`mjswarm.control.mpc`, :mod:`mjswarm.control.base`);
* :mod:`mjswarm.kernels.networked`: the followers' consensus over the network (each
  follower's law from its inbox, the predictor; :mod:`mjswarm.planning.networked`);
* :mod:`mjswarm.kernels.bus`: the network's message bus, links' counters and log per
  exchange (:mod:`mjswarm.network.bus`, :mod:`mjswarm.network.exchange`,
  :mod:`mjswarm.network.log`);
* :mod:`mjswarm.kernels.sight`: the segments between drones that can meet an obstacle, the
  only ones line of sight casts rays for (:mod:`mjswarm.network.sight`);
* :mod:`mjswarm.kernels.mixer`: the mixer (:class:`mjswarm.vehicle.mixer.Mixer`);
* :mod:`mjswarm.kernels.tick`: the tick's end (the geometry query's read-back and its
  split into drone and surface pairs, the crash checks' common case, the recorder's
  sample; :mod:`mjswarm.sim.simulation`, :mod:`mjswarm.world.geometry`,
  :mod:`mjswarm.io.record`);
* :mod:`mjswarm.kernels.substeps`: the tick's physics substeps, MuJoCo's ``mj_step1`` and
  ``mj_step2`` called from compiled code, the rotors' wrench and lag between them
  (:meth:`Simulation._physics <mjswarm.sim.simulation.Simulation._physics>`,
  :class:`mjswarm.vehicle.motors.Motors`), and the aerodynamics;
* :mod:`mjswarm.kernels.aero`: the aerodynamics of a substep, the wind's step and the
  downwash (:mod:`mjswarm.vehicle.aero`, :mod:`mjswarm.vehicle.wind`,
  :mod:`mjswarm.vehicle.downwash`).

Numba is a dependency; where it cannot be imported, the first kernel called raises a
one-line :class:`~mjswarm.errors.ConfigError` naming it (:mod:`mjswarm.kernels._jit`).
Compilation is cached by Numba next to this package (or, where that is not writable, in
Numba's per-user cache folder; ``NUMBA_CACHE_DIR`` moves it); a cold cache costs some
seconds once, a warm one a few tenths of a second at the first tick
(``scripts/bench_startup.py`` measures both); :func:`on_compile` tells when it happens.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["available", "on_compile"]


def available() -> bool:
    """Whether Numba imports here (the kernels can run)."""
    try:
        importlib.import_module("numba")
    except Exception:  # missing, or unusable on this platform
        return False
    return True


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
