"""Mixer: desired wrench -> rotor speeds within [0, w_max] (NumPy; compiled: mjswarm.kernels).

A wrench the rotors can deliver is delivered exactly. Otherwise, in order of
priority: roll and pitch (scaled down together, keeping their ratio, only as
far as the rotors' range forces), then collective thrust (as close to the
demand as any yaw torque allows), then yaw (as close to the demand as is left).
The wrench produced by the limited rotor speeds is returned so that the
controller can be told what was applied (no wind-up).

The priority solution uses the structure of a four-rotor airframe whose
rotors share the thrust equally and whose yaw column is +-k (true of the "+"
and "x" layouts): with ``s = w^2``, ``s_i = t + rp_i + sign_i v`` where ``t``
is the thrust share, ``rp`` the roll/pitch part and ``v`` the yaw part. For
each spin group the spread of ``rp`` must fit in ``[0, w_max^2]``; then
``t`` has an interval in which some ``v`` is feasible, and ``v`` an interval
given ``t``. All of it is closed form and batched over drones.
"""

from __future__ import annotations

import numpy as np

from mjswarm import kernels
from mjswarm.errors import ConfigError
from mjswarm.vehicle.airframe import Airframe


class Mixer:
    """Inverse of the rotor allocation with prioritised saturation.

    Args:
        airframe: the drones' airframe (its allocation matrix and w_max).
    """

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe
        self._alloc = airframe.allocation
        # w^2 = wrench @ inv_t, by solving, not inverting.
        self._inv_t = np.linalg.solve(self._alloc, np.eye(4)).T  # (4, 4)
        self._w2_max = airframe.max_rotor_speed**2
        thrust_col, yaw_col = self._inv_t[0], self._inv_t[3]
        k = np.abs(yaw_col)
        if not (np.allclose(thrust_col, thrust_col[0]) and np.allclose(k, k[0])):
            raise ConfigError("mixer needs four rotors sharing thrust equally, yaw column +-k")
        self._plus = yaw_col > 0
        if self._plus.sum() != 2:
            raise ConfigError("mixer needs two rotors of each spin direction")
        self._share = float(thrust_col[0])  # w^2 per newton of thrust, per rotor
        self._k = float(k[0])  # w^2 per newton metre of yaw
        self._sign = np.where(self._plus, 1.0, -1.0)
        # the two rotors of each spin group, as column numbers
        (self._p0, self._p1), (self._m0, self._m1) = (
            (int(a), int(b)) for a, b in (np.flatnonzero(self._plus), np.flatnonzero(~self._plus))
        )
        self._alloc_t = np.ascontiguousarray(self._alloc.T)

    def __call__(self, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotor speeds for a desired wrench.

        Args:
            wrench: ``(N, 4)`` desired ``[U1 thrust N, U2, U3, U4 torques N m]``.

        Returns:
            ``(rotor_speed (N, 4) [rad/s], applied (N, 4))``: speeds within
            ``[0, w_max]`` and the wrench they produce.
        """
        big = self._w2_max
        inv_t = self._inv_t
        compiled = kernels.active()
        if compiled is not None and wrench.dtype == np.float64 and wrench.shape[1:] == (4,):
            speed, w2 = compiled.mix(
                wrench, inv_t, self._sign, self._p0, self._p1, self._m0, self._m1,
                big, self._share, self._k,
            )  # fmt: skip
            return speed, w2 @ self._alloc_t
        rp = wrench[:, 1:2] * inv_t[1] + wrench[:, 2:3] * inv_t[2]  # (N, 4)
        # min and max of each spin group's two rotors (np.clip is minimum(maximum()))
        a, b = rp[:, self._p0], rp[:, self._p1]
        p_lo, p_hi = np.minimum(a, b), np.maximum(a, b)
        a, b = rp[:, self._m0], rp[:, self._m1]
        m_lo, m_hi = np.minimum(a, b), np.maximum(a, b)
        spread = np.maximum(p_hi - p_lo, m_hi - m_lo)
        if (spread > big).any():  # roll/pitch beyond the rotors' range: scale them down
            scale = np.where(spread > big, big / np.where(spread > 0, spread, 1.0), 1.0)
            rp = rp * scale[:, None]
            p_lo, p_hi, m_lo, m_hi = p_lo * scale, p_hi * scale, m_lo * scale, m_hi * scale
        # thrust share: the interval where some yaw part keeps every rotor in range
        t_lo = -(p_lo + m_lo) / 2.0
        t_hi = big - (p_hi + m_hi) / 2.0
        t = np.minimum(np.maximum(wrench[:, 0] * self._share, t_lo), np.maximum(t_lo, t_hi))
        # yaw part: what is left for the given thrust share
        v_lo = np.maximum(-t - p_lo, t + m_hi - big)
        v_hi = np.minimum(big - t - p_hi, t + m_lo)
        v = np.minimum(np.maximum(wrench[:, 3] * self._k, v_lo), np.maximum(v_lo, v_hi))
        w2 = np.minimum(np.maximum(t[:, None] + rp + self._sign * v[:, None], 0.0), big)
        return np.sqrt(w2), w2 @ self._alloc_t
