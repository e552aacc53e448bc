"""Downwash: the air velocity a drone's rotor wake induces at every other drone.

Each drone's four rotors are lumped into one actuator disc of the same total area,
radius ``R_e = 2 R`` (four discs of radius R), carrying the drone's thrust ``T`` along
its body -z axis. Its momentum-theory induced velocity is
``v_h = sqrt(T / (2 rho pi R_e^2))``. At a point ``x`` along the wake axis (downstream
positive) and ``r`` off it, the wake's velocity (along the axis) is

    U(x, r) = U_c(x) exp(-ln 2 (r / b(x))^2),

with the centreline velocity the smaller of two published forms:

- near field, the actuator disc's axial induced velocity (uniform vortex-cylinder
  wake; Leishman, *Principles of Helicopter Aerodynamics*, 2nd ed., 2006, sec. 2.14):
  ``U_n(x) = v_h (1 + x / sqrt(x^2 + R_e^2))``: ``v_h`` at the disc, ``2 v_h`` far
  downstream, falling to zero far above the disc (``x < 0``: the inflow);
- far field, the self-similar round turbulent jet (Pope, *Turbulent Flows*, 2000,
  sec. 5.1, eqs. 5.6-5.9, with Hussein, Capp & George, J. Fluid Mech. 258, 1994:
  decay constant ``B = 5.8``, spreading rate ``S = 0.094``), issuing from the fully
  contracted slipstream (velocity ``U_J = 2 v_h``, diameter ``d = sqrt(2) R_e``):
  ``U_f(x) = B U_J d / x``;

and the half-width ``b(x) = max(R_e / sqrt(2), S x)`` (the contracted slipstream's
radius, then the jet's linear spreading). ``U_c = min(U_n, U_f)`` is finite and
continuous at every separation (``U_f`` grows without bound towards the disc, where
``U_n`` takes over). A floor ``u_min`` is subtracted and the result clipped at zero,
so that the wash is exactly zero far away and stays continuous.

Assumptions: the wake is straight along the source's thrust axis (not bent by wind
or the source's motion), wakes of several drones add, and a drone does not feel its
own. The velocity reaches the drones below as part of the air velocity, so it acts
through their body drag and rotor inflow (:mod:`mjswarm.vehicle.aero`). The arithmetic is
:mod:`mjswarm.kernels.aero`'s (compiled, and run inside the physics substeps).
"""

from __future__ import annotations

import numpy as np

from mjswarm.kernels import aero as ka
from mjswarm.kernels.aero import B_DECAY, CUT2, LN2, S_SPREAD

__all__ = [
    "B_DECAY",
    "CUT2",
    "LN2",
    "S_SPREAD",
    "centreline_velocity",
    "downwash_velocity",
    "half_width",
]


def centreline_velocity(x: np.ndarray, v_h: np.ndarray, r_e: float) -> np.ndarray:
    """``U_c(x) = min(U_n, U_f)`` [m/s] at axial distance ``x`` [m] (downstream > 0)."""
    xs, vs = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(v_h, np.float64))
    out = np.empty(xs.shape)
    ka.centreline_all(np.ravel(xs), np.ravel(vs), float(r_e), out.reshape(-1))
    return out


def half_width(x: np.ndarray, r_e: float) -> np.ndarray:
    """``b(x) = max(R_e / sqrt(2), S x)`` [m]."""
    xs = np.asarray(x, dtype=np.float64)
    out = np.empty(xs.shape)
    ka.half_width_all(np.ravel(xs), float(r_e), out.reshape(-1))
    return out


def downwash_velocity(
    pos: np.ndarray,
    axis: np.ndarray,
    thrust: np.ndarray,
    *,
    prop_radius: float,
    air_density: float,
    u_min: float,
) -> np.ndarray:
    """The wash of every drone's wake at every other drone
    (:func:`mjswarm.kernels.aero.downwash`).

    Args:
        pos: ``(N, 3)`` positions [m].
        axis: ``(N, 3)`` unit wake directions (each drone's body -z) in the world frame.
        thrust: ``(N,)`` rotor thrusts [N] (>= 0).
        prop_radius: R [m]; the lumped disc has ``R_e = 2 R``.
        air_density: rho [kg/m^3].
        u_min: the floor subtracted from every wake's speed [m/s].

    Returns:
        ``(N, 3)`` air velocity [m/s] at each drone, world frame.
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    out = np.zeros((pos.shape[0], 3))
    ka.downwash(
        pos,
        np.ascontiguousarray(axis, dtype=np.float64),
        np.ascontiguousarray(thrust, dtype=np.float64),
        2.0 * float(prop_radius),
        float(air_density),
        float(u_min),
        out,
    )
    return out
