"""The guided planner's deadlock check, compiled (Numba):
:meth:`mjswarm.planning.deadlock.Deadlocks.stuck` in one call.

A 3-vector's norm is ``sqrt((x0^2 + x1^2) + x2^2)`` (``np.linalg.norm``); no ``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _jit


@_jit
def stuck(
    pos: np.ndarray,
    anchor: np.ndarray,
    anchor_t: np.ndarray,
    dest: np.ndarray,
    side_until: np.ndarray,
    time: float,
    progress: float,
    arrived: float,
    stuck_time: float,
) -> np.ndarray:
    """``(N,)`` the drones at ``pos`` ``(N, 3)`` [m] found stuck at ``time`` [s].

    A drone farther than ``progress`` [m] from its ``anchor`` ``(N, 3)`` [m] is anchored
    where it is now (``anchor_t`` ``(N,)`` [s] now); one farther than ``arrived`` [m] from
    ``dest`` ``(N, 3)`` [m] and anchored more than ``stuck_time`` [s] ago is stuck: it
    side-steps until ``side_until`` ``(N,)`` [s] = ``time + stuck_time`` and is anchored
    now. The arrays are updated in place.
    """
    out = np.zeros(pos.shape[0], np.bool_)
    for i in range(pos.shape[0]):
        g0, g1, g2 = pos[i, 0] - anchor[i, 0], pos[i, 1] - anchor[i, 1], pos[i, 2] - anchor[i, 2]
        if math.sqrt((g0 * g0 + g1 * g1) + g2 * g2) > progress:
            anchor[i, 0], anchor[i, 1], anchor[i, 2] = pos[i, 0], pos[i, 1], pos[i, 2]
            anchor_t[i] = time
        d0, d1, d2 = dest[i, 0] - pos[i, 0], dest[i, 1] - pos[i, 1], dest[i, 2] - pos[i, 2]
        far = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2) > arrived
        out[i] = far and time - anchor_t[i] > stuck_time
        if out[i]:
            side_until[i] = time + stuck_time
            anchor_t[i] = time
    return out
