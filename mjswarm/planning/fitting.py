"""The formation's fitting: how far it squeezes, and when it files instead.

:class:`FormationFit` looks for the largest scale of the formation whose slots, about the
leader's reference, are all in free space on the guide's grid and in the leader's line of
sight (:meth:`FormationFit.fitting_scale`). The formation shrinks to it at once and grows
back at ``grow_rate``; where no scale of the ladder fits, it files (the followers fly the
leader's track, :mod:`mjswarm.planning.filing`) for at least ``FILE_HOLD``. Pure NumPy.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from mjswarm.planning.slots import min_spacing, slot_positions

__all__ = ["FILE_HOLD", "SCALES", "FormationFit", "FreeSpace"]

#: the scales tried, largest first: fine steps near full size (a small squeeze keeps the
#: shape nearly as flown), coarser below; below the smallest allowed the formation files
SCALES = (1.0, 0.85, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)
#: how long [s] the formation keeps filing after a check found no scale that fits: it does
#: not switch back and forth between filing and squeezing at every check in a gap's mouth
FILE_HOLD = 1.0


class FreeSpace(Protocol):
    """What the fitting asks of the guide's grid (:class:`~mjswarm.planning.guide.GuideGrid`)."""

    def clearance_at(self, points: np.ndarray) -> np.ndarray: ...
    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray: ...


class FormationFit:
    """The formation's scale and whether it files.

    Args:
        offsets: ``(N, 3)`` the formation's offsets about the leader [m] (leader row 0).
        leader: the leader's index.
        drone_radius: the drones' collision radius [m].
        margin: the distance [m] two drones keep beyond their radii (the field's margin):
            no scale brings two slots closer than ``2 drone_radius + margin``.
        min_scale: the smallest scale tried (a fraction of the full size).
        grow_rate: how fast [1/s] a shrunken formation grows back.
        dt: the control period [s].

    Attributes:
        scales: the scales tried, largest first (those of :data:`SCALES` allowed).
        scale: the formation's scale now.
        fit: the largest scale that fitted at the last check (None: none did).
        filing: whether the formation files.
    """

    def __init__(
        self,
        offsets: np.ndarray,
        leader: int,
        *,
        drone_radius: float,
        margin: float,
        min_scale: float,
        grow_rate: float,
        dt: float,
    ) -> None:
        self.offsets = np.asarray(offsets, dtype=np.float64)
        self.leader = leader
        self.grow_rate = grow_rate
        self.dt = dt
        spacing = min_spacing(self.offsets)
        floor = (2.0 * drone_radius + margin) / spacing if spacing else 0.0
        self.scales = tuple(s for s in SCALES if s >= max(min_scale, floor))
        self.reset()

    def reset(self) -> None:
        """The full formation, not filing."""
        self.scale = 1.0
        self.fit: float | None = 1.0
        self.filing = False
        self._file_until = -np.inf

    def fitting_scale(
        self, grid: FreeSpace, centre: np.ndarray, turned: np.ndarray, *, seen: bool = True
    ) -> float | None:
        """The largest scale of :attr:`scales` whose slots about ``centre`` ``(3,)`` [m]
        (the turned offsets ``(N, 3)`` [m] at that scale) are free on ``grid`` and (with
        ``seen``) seen from ``centre``; None where none is (1 without followers)."""
        followers = np.arange(len(self.offsets)) != self.leader
        if not followers.any():
            return 1.0
        off = turned[followers]
        for scale in self.scales:
            slots = slot_positions(centre, off, scale)
            if not (grid.clearance_at(slots) >= 0.0).all():
                continue
            if (
                not seen
                or grid.segments_free(
                    np.repeat(centre[None, :2], len(slots), axis=0), slots[:, :2]
                ).all()
            ):
                return scale
        return None

    def update(
        self,
        grid: FreeSpace,
        centre: np.ndarray,
        turned: np.ndarray,
        time: float,
        *,
        check: bool,
        seen: bool = True,
    ) -> None:
        """One tick at ``time`` [s]: with ``check``, what fits about ``centre`` now (else
        what fitted at the last check; ``seen``: the slots must be in sight of it); the
        scale shrinks to it at once and grows back at ``grow_rate``; no fit: the
        formation files for :data:`FILE_HOLD`."""
        if check:
            self.fit = self.fitting_scale(grid, centre, turned, seen=seen)
        if self.fit is None:
            self._file_until = time + FILE_HOLD
        self.filing = time < self._file_until
        if self.fit is not None:
            self.scale = min(self.fit, self.scale + self.grow_rate * self.dt)
