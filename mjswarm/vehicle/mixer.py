"""Mixer: desired wrench -> rotor speeds within [0, w_max] (compiled: mjswarm.kernels.mixer).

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

from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.vehicle.airframe import Airframe

#: :mod:`mjswarm.kernels.mixer`, imported at the first call (Numba's import costs a few
#: tenths of a second, which the commands that never fly skip)
_kernel: Any = None


def _load() -> Any:
    global _kernel
    from mjswarm.kernels import mixer

    _kernel = mixer
    return mixer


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
        self._alloc = np.ascontiguousarray(self._alloc, dtype=np.float64)

    def __call__(self, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotor speeds for a desired wrench.

        Args:
            wrench: ``(N, 4)`` desired ``[U1 thrust N, U2, U3, U4 torques N m]``.

        Returns:
            ``(rotor_speed (N, 4) [rad/s], applied (N, 4))``: speeds within
            ``[0, w_max]`` and the wrench they produce.
        """
        if wrench.dtype != np.float64 or wrench.ndim != 2 or wrench.shape[1] != 4:
            wrench = np.asarray(wrench, dtype=np.float64)
            if wrench.ndim != 2 or wrench.shape[1] != 4:
                raise ValueError(f"wrench must have shape (N, 4), got {wrench.shape}")
        out: np.ndarray = (_kernel or _load()).mix(
            wrench, self._inv_t, self._sign, self._p0, self._p1, self._m0, self._m1,
            self._w2_max, self._share, self._k, self._alloc,
        )  # fmt: skip
        return out[0], out[1]
