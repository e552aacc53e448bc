"""The file along the leader's track: where the guided planner's followers fly when their
slots do not fit, or when they cannot fly straight to them.

:class:`LeaderTrack` keeps the positions the leader flew (which the safety filter let it
reach), a point every quarter ``file_spacing``. A follower of rank ``k`` (its place in the
file, :func:`~mjswarm.planning.slots.filing_ranks`) is drawn to the track point nearest
the leader that it sees, but at least ``k file_spacing`` of track behind the leader; one
that sees none (pushed aside, behind an obstacle) or only the point where it is takes a guide
path of its own back to the track. NumPy, the nearest track points compiled
(:mod:`mjswarm.kernels.filing`); positions [m], times [s].
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from mjswarm.kernels import filing as kernels

__all__ = ["HERE", "SIGHT", "TRAIL_POINTS_PER_DRONE", "TRAIL_SPACINGS", "TRAIL_STEP", "LeaderTrack"]

#: how far [m] a follower looks for the leader's track before it plans its own way back
SIGHT = 12.0
#: a track point is recorded every this many file spacings of the leader's flight: a
#: follower between two points is placed on the segment between them
TRAIL_STEP = 0.25
#: the trail keeps ``TRAIL_SPACINGS / file_spacing`` points [m / m] (at a point every
#: quarter spacing, the last 100 m of the track) ...
TRAIL_SPACINGS = 400.0
#: ... and this many more per drone, so that a long file still finds its places on it
TRAIL_POINTS_PER_DRONE = 4
#: a track point within this many file spacings of a follower is where the follower is
HERE = 0.5
#: guards a division by a segment of zero length [m]
_TINY = 1e-9

#: ``own_way(i, pos (3,), goal (3,), time) -> (3,)``: the goal [m] of follower ``i`` at
#: ``pos`` [m] on a guide path of its own to ``goal`` [m] at ``time`` [s]
OwnWay = Callable[[int, np.ndarray, np.ndarray, float], np.ndarray]


class Sight(Protocol):
    """What the file asks of the guide's grid (:class:`~mjswarm.planning.guide.GuideGrid`)."""

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool: ...
    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray: ...


class LeaderTrack:
    """The leader's track and the followers' goals on it.

    Args:
        ranks: ``(N,)`` each drone's place in the file (0: the leader).
        file_spacing: the distance [m] of track between two drones of the file.

    Attributes:
        last: the followers' goals of the last :meth:`goals` call, ``(who, goals, moving,
            dest)`` (see :meth:`goals`), or None after :meth:`forget`.
    """

    def __init__(self, ranks: np.ndarray, *, file_spacing: float) -> None:
        self.ranks = np.asarray(ranks, dtype=np.float64)
        self.file_spacing = file_spacing
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def reset(self, pos: np.ndarray, time: float) -> None:
        """The track starts at the leader's position ``pos`` ``(3,)`` [m] at ``time`` [s]."""
        self._trail = [pos.copy()]
        self._times = [time]
        self._back: tuple[np.ndarray, np.ndarray] | None = None
        self.last = None

    def forget(self) -> None:
        """No follower flies the track now (the next :meth:`goals` computes afresh)."""
        self.last = None

    def record(self, pos: np.ndarray, time: float) -> None:
        """The leader at ``pos`` ``(3,)`` [m] at ``time`` [s]: a new point of the track
        where it is :data:`TRAIL_STEP` spacings from the last one."""
        if np.linalg.norm(pos - self._trail[-1]) >= TRAIL_STEP * self.file_spacing:
            self._trail.append(pos.copy())
            self._times.append(time)
            self._back = None
            keep = int(TRAIL_SPACINGS / self.file_spacing) + TRAIL_POINTS_PER_DRONE * len(
                self.ranks
            )
            if len(self._trail) > keep:
                del self._trail[: len(self._trail) - keep]
                del self._times[: len(self._times) - keep]

    def points_before(self, stamps: np.ndarray, tolerance: float) -> np.ndarray:
        """``(K,)`` how many points of the trail were recorded by each of ``stamps``
        ``(K,)`` [s] (a point recorded up to ``tolerance`` [s] after a stamp counts)."""
        out: np.ndarray = np.searchsorted(np.asarray(self._times), stamps + tolerance, side="right")
        return out

    @property
    def points(self) -> int:
        """How many points the trail holds."""
        return len(self._trail)

    def places(self, leader: np.ndarray, count: int) -> np.ndarray:
        """``(count, 3)`` [m] the file's places behind ``leader`` ``(3,)`` [m]: the points
        ``k file_spacing`` of track behind it, ``k = 1 .. count`` (the track's end where
        it is shorter)."""
        trail, _, behind = self.track_of(leader, len(self._trail))
        want = self.file_spacing * np.arange(1, count + 1)
        out: np.ndarray = np.column_stack([np.interp(want, behind, trail[:, k]) for k in range(3)])
        return out

    def behind_at(
        self, leader: np.ndarray, points: np.ndarray, more: np.ndarray | None = None
    ) -> np.ndarray:
        """``(P,)`` the track's length [m] behind ``leader`` ``(3,)`` at the track point
        nearest (in the plane) each of ``points`` ``(P, 2+)`` [m], then of ``more`` (the
        same) where given (:func:`mjswarm.kernels.filing.behind_at`)."""
        back, back_seg = self._newest_first()
        pts = np.asarray(points, dtype=np.float64)
        out: np.ndarray = kernels.behind_at(
            np.asarray(leader, dtype=np.float64), back, back_seg, pts,
            pts[:0] if more is None else np.asarray(more, dtype=np.float64),
        )  # fmt: skip
        return out

    def _newest_first(self) -> tuple[np.ndarray, np.ndarray]:
        """The trail ``(P, 3)`` [m] newest first and its segments' lengths ``(P - 1,)``
        [m], kept until it grows."""
        if self._back is None:
            back = np.array(self._trail[::-1])
            self._back = back, np.linalg.norm(np.diff(back, axis=0), axis=1)
        return self._back

    def track_of(
        self, leader: np.ndarray, points: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The track ``(P, 3)`` [m] from ``leader`` ``(3,)`` [m] back over the first
        ``points`` points of the trail, the lengths of its segments ``(P - 1,)`` [m] and
        the track length behind the leader at each point ``(P,)`` [m]."""
        back, back_seg = self._newest_first()
        points = min(points, back.shape[0])
        first = back.shape[0] - points  # the trail's first ``points``, newest first
        trail = np.empty((points + 1, 3))
        trail[0] = leader  # the leader first, then back
        trail[1:] = back[first:]
        seg = np.empty(points)
        seg[:1] = np.linalg.norm(trail[1:2] - trail[:1], axis=1)
        seg[1:] = back_seg[first:]  # row by row: the same lengths as the whole track's
        behind = np.empty(points + 1)
        behind[0] = 0.0
        np.cumsum(seg, out=behind[1:])
        return trail, seg, behind

    def goals(
        self,
        pos: np.ndarray,
        leader: np.ndarray,
        who: np.ndarray,
        time: float,
        *,
        grid: Sight,
        own_way: OwnWay,
        heard: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Goals on the leader's track for the followers ``who`` (indices), kept as
        :attr:`last`.

        Args:
            pos: ``(N, 3)`` the drones' positions [m].
            leader: ``(3,)`` the leader's reference [m], the track's front.
            who: the followers' indices ``(W,)``.
            time: now [s].
            grid: the guide's grid (what is free, what a follower sees).
            own_way: a follower's goal on a guide path of its own (see ``OwnWay``).
            heard: over the network, each drone's view of the leader: its reference
                ``(N, 3)`` [m] and how many trail points its message carried ``(N,)``
                (None: every follower's track is the leader's own).

        Returns:
            the goals ``(W, 3)`` [m]; which of them keep their distance behind the leader
            ``(W,)`` bool (they move with it; the others stay where they are on the track
            or are a carrot of the follower's own way); and where each flies to ``(W, 3)``
            [m]: its goal, or on a way of its own the track point the way leads to (what
            its deadlock is judged by: the carrot is always near).
        """
        spacing = self.file_spacing
        shared = self.track_of(leader, len(self._trail)) if heard is None else None
        out = np.empty((who.size, 3))
        moving = np.zeros(who.size, dtype=bool)
        dest = np.empty((who.size, 3))
        for k, i in enumerate(who):
            if shared is not None:
                trail, seg, behind = shared
            else:
                assert heard is not None
                trail, seg, behind = self.track_of(heard[0][i], int(heard[1][i]))
            want = self.ranks[i] * spacing
            cand = np.flatnonzero(behind >= want)
            if cand.size == 0:
                out[k] = dest[k] = trail[-1]
                continue
            # only the track within sight's reach is looked at (a few metres of it)
            gap = trail[cand, :2] - pos[i, :2]
            near = cand[np.einsum("ij,ij->i", gap, gap) <= SIGHT**2]
            if near.size == 0:
                out[k] = own_way(i, pos[i], trail[cand[0]], time)
                dest[k] = trail[cand[0]]
                continue
            cand = near
            seen = grid.segments_free(
                np.repeat(pos[i][None, :2], cand.size, axis=0), trail[cand, :2]
            )
            if not seen.any():
                # lost the track (pushed aside, or behind an obstacle): a path of its own
                out[k] = own_way(i, pos[i], trail[cand[0]], time)
                dest[k] = trail[cand[0]]
                continue
            j = int(cand[np.argmax(seen)])  # the first seen, i.e. the nearest the leader
            far_back = behind[j] > want + spacing
            if far_back and np.linalg.norm(trail[j, :2] - pos[i, :2]) < HERE * spacing:
                # the only track point it sees is where it is: it would wait there
                out[k] = own_way(i, pos[i], trail[cand[0]], time)
                dest[k] = trail[cand[0]]
                continue
            # on the file's spacing: between the track points about it
            out[k] = trail[j]
            moving[k] = behind[j] <= want  # exactly at its place in the file
            if j > 0 and behind[j] > want:
                f = (behind[j] - want) / max(seg[j - 1], _TINY)
                if f <= 1.0 and grid.segment_free(pos[i], trail[j - 1]):
                    out[k] = trail[j] + f * (trail[j - 1] - trail[j])
                    moving[k] = True
            dest[k] = out[k]
        self.last = (who, out, moving, dest)
        return out, moving, dest
