"""Mixer: desired wrench -> rotor speeds within [0, w_max] (pure NumPy).

Priorities when the rotors cannot deliver the whole wrench: roll and pitch
first (scaled down together, keeping their ratio, only when their spread alone
exceeds the rotors' range), then collective thrust (shifted as little as
possible to make room for them), yaw last (clipped to the room left). The
wrench actually produced by the clipped rotor speeds is returned so that the
controller can be told what was applied (no integrator wind-up).
"""

from __future__ import annotations

import numpy as np

from mjswarm.airframe import Airframe


class Mixer:
    """Inverse of the rotor allocation with prioritised saturation.

    Args:
        airframe: the drones' airframe (its allocation matrix and w_max).
    """

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe
        self._alloc = airframe.allocation
        # columns of the inverse allocation: w^2 = wrench @ inv.T, by solving, not inverting.
        self._inv_t = np.linalg.solve(self._alloc, np.eye(4)).T  # (4, 4)
        self._w2_max = airframe.max_rotor_speed**2

    def __call__(self, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotor speeds for a desired wrench.

        Args:
            wrench: ``(N, 4)`` desired ``[U1 thrust N, U2, U3, U4 torques N m]``.

        Returns:
            ``(rotor_speed (N, 4) [rad/s], applied (N, 4))``: speeds within
            ``[0, w_max]`` and the wrench they produce.
        """
        w2max = self._w2_max
        inv_t = self._inv_t
        rp = wrench[:, 1:2] * inv_t[1] + wrench[:, 2:3] * inv_t[2]  # (N, 4), zero-sum
        lo, hi = rp.min(axis=1, keepdims=True), rp.max(axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            spread = np.where(hi - lo > w2max, w2max / (hi - lo), 1.0)
        rp, lo, hi = rp * spread, lo * spread, hi * spread
        share = np.clip(wrench[:, 0:1] * inv_t[0, 0], -lo, w2max - hi)  # thrust per rotor
        base = share + rp
        yaw_col = inv_t[3]
        u4 = wrench[:, 3:4]
        with np.errstate(divide="ignore", invalid="ignore"):
            hi_lim = np.where(yaw_col > 0, (w2max - base) / yaw_col, -base / yaw_col)
            lo_lim = np.where(yaw_col > 0, -base / yaw_col, (w2max - base) / yaw_col)
        u4 = np.clip(u4, lo_lim.max(axis=1, keepdims=True), hi_lim.min(axis=1, keepdims=True))
        w2 = np.clip(base + u4 * yaw_col, 0.0, w2max)
        return np.sqrt(w2), w2 @ self._alloc.T
