"""Deadlock resolution of the guided planner: who is stuck, and how it gets free.

A drone far from where it flies to (its destination) that moves less than
``stuck_progress`` in ``stuck_time`` is stuck (:meth:`Deadlocks.stuck`). For the next
``stuck_time`` its goal moves ``side_step`` to its right (:meth:`Deadlocks.resolve`):
every drone turns the same way, so symmetric crossings unlock. A drone parked at its goal
within :data:`YIELD_REACH` of a side-stepping one gives way: its goal moves ``side_step``
away from it (a drone parked in a gap's mouth otherwise holds the next one in the gap).
NumPy (the check of :meth:`Deadlocks.stuck` compiled: :mod:`mjswarm.kernels.deadlock`);
positions ``(N, 3)`` [m], times [s].
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels import deadlock as kernels

__all__ = ["ARRIVED", "PARKED", "YIELD_REACH", "Deadlocks"]

#: a drone within this distance [m] of its destination is there: never stuck
ARRIVED = 1.0
#: a drone whose goal is within this distance [m] of it is parked: it may give way
PARKED = 1.0
#: a parked drone within this distance [m] of a side-stepping one gives way
YIELD_REACH = 2.0
#: guards the directions of zero-length vectors [m]
_TINY = 1e-9


class Deadlocks:
    """Stuck drones and their side-steps.

    Args:
        stuck_time: the time [s] without progress that makes a drone stuck, and how long
            it side-steps.
        stuck_progress: the least distance [m] a drone must move in ``stuck_time``.
        side_step: how far [m] a side-stepping (or yielding) drone's goal moves.

    Attributes:
        dest: ``(N, 3)`` where each drone flies to [m] (what its progress is judged by);
            the planner sets it each tick.
        count: how many times a drone was found stuck since the reset.
    """

    def __init__(self, *, stuck_time: float, stuck_progress: float, side_step: float) -> None:
        self.stuck_time = stuck_time
        self.stuck_progress = stuck_progress
        self.side_step = side_step

    def reset(self, pos: np.ndarray, time: float) -> None:
        """Every drone at ``pos`` ``(N, 3)`` [m] at ``time`` [s], there, not stuck."""
        n = len(pos)
        self._anchor = pos.copy()
        self._anchor_t = np.full(n, time)
        self.dest = pos.copy()
        self._side_until = np.full(n, -np.inf)
        self.count = 0

    def stuck(self, pos: np.ndarray, time: float) -> np.ndarray:
        """``(N,)`` bool: the drones at ``pos`` ``(N, 3)`` [m] found stuck at ``time`` [s]:
        farther than :data:`ARRIVED` from :attr:`dest`, and not ``stuck_progress`` from
        where they were ``stuck_time`` ago. Each side-steps from now for ``stuck_time``."""
        stuck: np.ndarray = kernels.stuck(
            np.ascontiguousarray(pos, dtype=np.float64), self._anchor, self._anchor_t,
            np.ascontiguousarray(self.dest, dtype=np.float64), self._side_until, float(time),
            float(self.stuck_progress), ARRIVED, float(self.stuck_time),
        )  # fmt: skip
        self.count += int(stuck.sum())
        return stuck

    def resolve(self, goals: np.ndarray, ref: np.ndarray, pos: np.ndarray, time: float) -> None:
        """Move the goals ``(N, 3)`` [m] in place at ``time`` [s]: a side-stepping drone's
        ``side_step`` to the right of the way from its reference ``ref`` ``(N, 3)`` [m] to
        its goal; a drone parked at its goal (within :data:`PARKED` of ``pos`` ``(N, 3)``
        [m]) within :data:`YIELD_REACH` of side-stepping ones ``side_step`` away from them
        (horizontally)."""
        side = time < self._side_until
        if not side.any():
            return
        away = goals[side] - ref[side]
        right = np.column_stack([away[:, 1], -away[:, 0], np.zeros(int(side.sum()))])
        norm = np.linalg.norm(right, axis=1, keepdims=True)
        goals[side] += self.side_step * right / np.maximum(norm, _TINY)
        gap = pos[:, None, :2] - pos[None, side, :2]  # (N, S, 2)
        dist = np.linalg.norm(gap, axis=2)
        parked = np.linalg.norm(goals - pos, axis=1) < PARKED
        near = (dist < YIELD_REACH) & (dist > _TINY) & (parked & ~side)[:, None]
        if near.any():
            push = np.where(near[..., None], gap / np.maximum(dist, _TINY)[..., None], 0.0)
            step = push.sum(axis=1)
            size = np.linalg.norm(step, axis=1, keepdims=True)
            goals[:, :2] += self.side_step * step / np.maximum(size, _TINY) * (size > 0)
