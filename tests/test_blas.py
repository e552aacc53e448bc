"""The MPC's gains do not depend on how many threads this process's BLAS has.

OpenBLAS rounds a factorisation split among two threads differently from one: a run flown
from Python (NumPy's default thread count) and its rerun by ``mjswarm`` (one thread) would
part in the last digits. The gains are solved under :func:`mjswarm.blas.one_thread`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mjswarm import blas
from mjswarm.control.mpc import MPCController
from mjswarm.scene.builder import load_scene
from mjswarm.sim.simulation import Simulation, controller_settings

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "scenes" / "square_static.xml"


def _threads() -> list[int]:
    return [int(get()) for get, _ in blas._libraries()]


def test_limit_threads_sets_every_openblas_and_gives_back_what_it_was() -> None:
    before = _threads()
    if not before:
        pytest.skip("no OpenBLAS found in /proc/self/maps (another BLAS or platform)")
    with blas.one_thread():
        assert _threads() == [1] * len(before)
    assert _threads() == before
    restore = blas.limit_threads(2)
    try:
        assert _threads() == [2] * len(before)
    finally:
        for put, old in restore:
            put(old)
    assert _threads() == before


def gains(threads: int) -> dict[str, np.ndarray]:
    """The square's MPC gains, solved while this process's BLAS has ``threads`` threads."""
    sim = Simulation(load_scene(SQUARE))
    restore = blas.limit_threads(threads)
    try:
        settings = controller_settings(sim.mission, sim.airframe)
        mpc = MPCController(sim.airframe, settings, dt=sim.dt_control)
    finally:
        for put, old in restore:
            put(old)
    return {
        f"{name}.{key}": np.array(getattr(getattr(mpc, name), key))
        for name in ("pos_gpc", "tilt_gpc", "yaw_gpc")
        for key in ("K_w", "K_x")
    }


def test_the_gains_are_the_same_bits_under_one_and_two_blas_threads() -> None:
    if not blas._libraries():
        pytest.skip("no OpenBLAS found in /proc/self/maps (another BLAS or platform)")
    one, two = gains(1), gains(2)
    for key in one:
        np.testing.assert_array_equal(two[key], one[key], err_msg=key)
