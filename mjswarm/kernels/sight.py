"""Which drone-to-drone segments can an obstacle cut, compiled (Numba): the rays' candidates.

:meth:`mjswarm.network.sight.LineOfSight.blocked` casts MuJoCo's rays only for the
segments that enter the world-aligned bounds of an obstacle geom (no other can be cut);
:func:`segments_meet_boxes` finds them in one call, whatever the number of links and
geoms. Compilation is cached on disk, as :mod:`mjswarm.kernels.bus`'s.
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels.field import _jit


# fmt: off
@_jit
def segments_meet_boxes(pos: np.ndarray, sender: np.ndarray, receiver: np.ndarray,
                        lo: np.ndarray, hi: np.ndarray, out: np.ndarray) -> None:
    # fmt: on
    """``out[m]``: the segment ``pos[sender[m]]`` -> ``pos[receiver[m]]``, of non-zero
    length, enters one of the boxes ``[lo[k], hi[k]]``.

    Args:
        pos: (N, 3) [m] the drones' antennas.
        sender, receiver: (M,) drone indices.
        lo, hi: (K, 3) [m] the boxes' corners (infinite: unbounded that way).
        out: (M,) bool, written.

    The boxes that do not meet the drones' own bounds are left out first (every segment
    lies within those); then, per segment and box, the slab test: the parameters x in
    [0, 1] of ``p + x (q - p)`` within the box along each axis, intersected.
    """
    n, k_all = pos.shape[0], lo.shape[0]
    pmin = np.full(3, np.inf)
    pmax = np.full(3, -np.inf)
    for i in range(n):
        for j in range(3):
            pmin[j] = min(pmin[j], pos[i, j])
            pmax[j] = max(pmax[j], pos[i, j])
    near = np.empty(k_all, dtype=np.int64)
    kn = 0
    for k in range(k_all):
        inside = True
        for j in range(3):
            if hi[k, j] < pmin[j] or lo[k, j] > pmax[j]:
                inside = False
        if inside:
            near[kn] = k
            kn += 1
    for m in range(sender.size):
        s, r = sender[m], receiver[m]
        v0, v1, v2 = pos[r, 0] - pos[s, 0], pos[r, 1] - pos[s, 1], pos[r, 2] - pos[s, 2]
        hit = False
        if v0 != 0.0 or v1 != 0.0 or v2 != 0.0:
            for q in range(kn):
                k = near[q]
                enter, leave = 0.0, 1.0
                for j in range(3):
                    a = pos[s, j]
                    v = v0 if j == 0 else (v1 if j == 1 else v2)
                    if v == 0.0:  # parallel to the box's faces on this axis
                        if a < lo[k, j] or a > hi[k, j]:
                            enter = 2.0
                            break
                        continue
                    ta, tb = (lo[k, j] - a) / v, (hi[k, j] - a) / v
                    if ta > tb:
                        ta, tb = tb, ta
                    enter = max(enter, ta)
                    leave = min(leave, tb)
                    if enter > leave:
                        break
                if enter <= leave:
                    hit = True
                    break
        out[m] = hit
