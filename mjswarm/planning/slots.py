"""Slot assignment of the guided planner: which slot each follower takes, where it is.

A follower's slot is its formation offset turned into the leader's heading and scaled
about the leader's reference (:func:`slot_positions`); in a file along the leader's track
the followers keep the order of :func:`filing_ranks`, or take the places nearest them
(:func:`assigned_ranks`); as the formation forms again after a file they may take each
other's slots (:func:`assigned_slots`). Pure NumPy and SciPy; shapes drone axis first, SI
units.
"""

from __future__ import annotations

import numpy as np

# at import, not at the first assignment: SciPy's optimize package takes about 0.1 s to
# import, which at the first file or re-forming would stall one tick of a flight
from scipy.optimize import linear_sum_assignment

__all__ = [
    "assigned_ranks",
    "assigned_slots",
    "filing_ranks",
    "min_spacing",
    "slot_positions",
    "turned_offsets",
]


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


def assigned_ranks(pos: np.ndarray, places: np.ndarray, followers: np.ndarray) -> np.ndarray:
    """The file's order by where the followers are: each follower takes the place of the
    file that the assignment of least total distance gives it (an assignment problem,
    :func:`scipy.optimize.linear_sum_assignment`).

    A formation squeezed in front of a narrow place starts to file with followers beside
    the leader and ahead of it as well as behind, not where the formation's own order
    (:func:`filing_ranks`) would have them: a follower at the leader's side may be ranked
    behind followers far back, flies back past them to its place and waits at the
    narrow place's mouth while they file in ahead of it. Taking the places by distance,
    no follower flies further than the file needs.

    Args:
        pos: ``(N, 3)`` the drones' positions [m].
        places: ``(F, 3)`` the file's places [m], first the one nearest the leader.
        followers: ``(F,)`` the followers' indices.

    Returns:
        ``(N,)`` float: 0 for the leader (and any drone not in ``followers``), 1 .. F for
        the followers in file order (place ``k`` has rank ``k + 1``).
    """
    cost = np.linalg.norm(pos[followers][:, None, :] - places[None, :, :], axis=-1)
    rows, cols = linear_sum_assignment(cost)
    rank = np.zeros(len(pos))
    rank[followers[rows]] = cols + 1.0
    return rank


def assigned_slots(cost: np.ndarray) -> np.ndarray:
    """Which slot each follower takes as the formation forms again: the assignment of
    least total squared way length (:func:`scipy.optimize.linear_sum_assignment`).

    Squared lengths, not lengths: where the followers come out of one narrow place,
    every way is the way to the narrow place plus the way on from it, and the plain
    sum is the same for every assignment. The squared sum is least where the follower
    furthest back takes the slot nearest the narrow place and the first through the
    slot furthest from it (the rearrangement inequality), so that no follower parks on
    the way of those still to come. In the open, the squared sum is the assignment
    whose straight ways do not cross (Turpin, Michael and Kumar's CAPT, 2014).

    Args:
        cost: ``(F, F)`` the way's length [m] from follower ``f`` to slot ``s``; ``inf``
            where there is none (taken only where no assignment avoids it).

    Returns:
        ``(F,)`` int: the slot of each follower.
    """
    sq = np.square(np.asarray(cost, dtype=np.float64))
    finite = np.isfinite(sq)
    # no way: dearer than every assignment of ways (the problem stays feasible)
    sq[~finite] = (sq[finite].sum() + 1.0) * max(len(sq), 1)
    rows, cols = linear_sum_assignment(sq)
    out = np.empty(len(sq), dtype=np.intp)
    out[rows] = cols
    return out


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
