"""Slot assignment of the guided planner: which slot each follower takes, where it is.

A follower's slot is its formation offset turned into the leader's heading and scaled
about the leader's reference (:func:`slot_positions`); in a file along the leader's track
the followers keep the order of :func:`filing_ranks`. Pure NumPy; shapes drone axis first,
SI units.
"""

from __future__ import annotations

import numpy as np

__all__ = ["filing_ranks", "min_spacing", "slot_positions", "turned_offsets"]


def filing_ranks(offsets: np.ndarray, leader: int) -> np.ndarray:
    """Each drone's place in the file behind the leader.

    The most forward slot (largest yaw-frame x) files first, then the nearest to the
    formation's axis (smallest ``|y|``), then the lowest index: a follower keeps its side
    of the formation's front-to-back order, so the file forms without crossings.

    Args:
        offsets: ``(N, 3)`` the formation's offsets in the leader's yaw frame [m].
        leader: the leader's index.

    Returns:
        ``(N,)`` float: 0 for the leader, 1 .. N - 1 for the followers in file order.
    """
    n = len(offsets)
    followers = [i for i in range(n) if i != leader]
    followers.sort(key=lambda i: (-offsets[i, 0], abs(offsets[i, 1]), i))
    rank = np.zeros(n)
    for k, i in enumerate(followers):
        rank[i] = k + 1
    return rank


def turned_offsets(offsets: np.ndarray, yaw: float) -> np.ndarray:
    """The offsets ``(N, 3)`` [m] of the leader's yaw frame turned by ``yaw`` [rad] about z
    into the world frame ``(N, 3)`` [m]."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out: np.ndarray = offsets @ rot.T
    return out


def slot_positions(centre: np.ndarray, turned: np.ndarray, scale: float) -> np.ndarray:
    """Every drone's slot ``(N, 3)`` [m]: ``centre`` ``(3,)`` [m] (the leader's reference)
    plus the turned offsets ``(N, 3)`` [m] at ``scale`` (1: the formation's full size)."""
    out: np.ndarray = centre + scale * turned
    return out


def min_spacing(offsets: np.ndarray) -> float:
    """The least distance between two slots of ``offsets`` ``(N, 3)`` [m] (0 with fewer
    than two)."""
    if len(offsets) < 2:
        return 0.0
    d = np.linalg.norm(offsets[:, None] - offsets[None], axis=-1)
    d[np.diag_indices(len(offsets))] = np.inf
    return float(d.min())
