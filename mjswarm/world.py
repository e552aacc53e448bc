"""The world's scripted motion: obstacles and the target (pure NumPy).

Obstacles and the target are mocap bodies; only this module decides where
they are, as closed-form functions of time, so any instant can be evaluated
directly (no integration drift, deterministic, cheap to re-evaluate in replay).
Bodies are grouped by motion kind and each group is evaluated in one batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mjswarm.mission import Motion


def _reflect(u: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fold unbounded coordinates ``u`` into ``[lower, upper]`` like a bouncing ball.

    Returns:
        ``(position, sign)``: folded coordinates and the velocity sign (+1/-1).
    """
    span = upper - lower
    s = np.mod(u - lower, 2.0 * span)
    back = s > span
    return lower + np.where(back, 2.0 * span - s, s), np.where(back, -1.0, 1.0)


@dataclass(frozen=True)
class _Group:
    index: np.ndarray  # (k,) rows of the output this group fills
    kind: str
    start: np.ndarray  # (k, 3)
    velocity: np.ndarray  # (k, 3)
    lower: np.ndarray
    upper: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray  # (k, 1) 2 pi / period
    phase: np.ndarray  # (k, 1)
    points: tuple[np.ndarray, ...]  # per body (K_i, 3) (waypoints only)
    cum: tuple[np.ndarray, ...]  # per body cumulative times at the points
    speed: np.ndarray  # (k,)
    loop: np.ndarray  # (k,) bool


class MotionSet:
    """Closed-form positions and velocities of M scripted bodies.

    Args:
        starts: ``(M, 3)`` start positions [m].
        motions: one :class:`~mjswarm.mission.Motion` per body.
    """

    def __init__(self, starts: np.ndarray, motions: Sequence[Motion]) -> None:
        self.starts = np.array(starts, dtype=np.float64).reshape(-1, 3)
        self.m = self.starts.shape[0]
        self.moving = any(mo.kind != "static" for mo in motions)
        groups = []
        for kind in ("linear", "periodic", "waypoints"):
            idx = np.array([j for j, mo in enumerate(motions) if mo.kind == kind], dtype=int)
            if idx.size == 0:
                continue
            mos = [motions[j] for j in idx]
            z3 = np.zeros((idx.size, 3))
            pts = tuple(mo.points for mo in mos) if kind == "waypoints" else ()
            cum = tuple(_cumulative_times(mo.points, mo.speed) for mo in mos) if pts else ()
            groups.append(
                _Group(
                    index=idx,
                    kind=kind,
                    start=self.starts[idx],
                    velocity=np.array([mo.velocity for mo in mos]),
                    lower=np.array([mo.lower if mo.lower is not None else z3[0] for mo in mos]),
                    upper=np.array([mo.upper if mo.upper is not None else z3[0] for mo in mos]),
                    amplitude=np.array([mo.amplitude for mo in mos]),
                    omega=np.array([[2.0 * np.pi / mo.period] for mo in mos]),
                    phase=np.array([[mo.phase] for mo in mos]),
                    points=pts,
                    cum=cum,
                    speed=np.array([mo.speed for mo in mos]),
                    loop=np.array([mo.loop for mo in mos]),
                )
            )
        self._groups = tuple(groups)
        self._pos = self.starts.copy()
        self._vel = np.zeros_like(self.starts)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at time ``t`` [s].

        Returns:
            ``(pos (M, 3) [m], vel (M, 3) [m/s])``; arrays are reused between calls.
        """
        pos, vel = self._pos, self._vel
        for g in self._groups:
            if g.kind == "linear":
                p, sign = _reflect(g.start + g.velocity * t, g.lower, g.upper)
                pos[g.index], vel[g.index] = p, g.velocity * sign
            elif g.kind == "periodic":
                arg = g.omega * t + g.phase
                pos[g.index] = g.start + g.amplitude * (np.sin(arg) - np.sin(g.phase))
                vel[g.index] = g.amplitude * g.omega * np.cos(arg)
            else:
                for row, points, cum, loop in zip(g.index, g.points, g.cum, g.loop):
                    pos[row], vel[row] = _along(points, cum, t, bool(loop))
        return pos, vel


def _cumulative_times(points: np.ndarray, speed: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg / speed)])


def _along(
    points: np.ndarray, cum: np.ndarray, t: float, loop: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Constant-speed travel along a polyline: position and velocity at ``t``.

    With ``loop`` the path runs back to its start and repeats; without, the
    body stops at the last point.
    """
    total = cum[-1]
    if loop:
        t = t % (2.0 * total) if total > 0 else 0.0
        if t > total:  # way back
            t_back = 2.0 * total - t
            p, v = _along(points, cum, t_back, False)
            return p, -v
    if t >= total:
        return points[-1].copy(), np.zeros(3)
    k = int(np.searchsorted(cum, t, side="right")) - 1
    k = min(max(k, 0), len(points) - 2)
    dt = cum[k + 1] - cum[k]
    frac = (t - cum[k]) / dt if dt > 0 else 1.0
    vel = (points[k + 1] - points[k]) / dt if dt > 0 else np.zeros(3)
    return points[k] + frac * (points[k + 1] - points[k]), vel
