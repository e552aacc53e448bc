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
through their body drag and rotor inflow (:mod:`mjswarm.vehicle.aero`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["B_DECAY", "S_SPREAD", "centreline_velocity", "downwash_velocity", "half_width"]

#: Round-jet centreline decay constant (Hussein, Capp & George 1994; Pope 2000, table 5.1).
B_DECAY = 5.8
#: Round-jet spreading rate, d r_1/2 / dx (same sources).
S_SPREAD = 0.094
LN2 = math.log(2.0)
#: pairs farther off a wake's axis than 4 half-widths are not evaluated (squared ratio)
CUT2 = 16.0


def centreline_velocity(x: np.ndarray, v_h: np.ndarray, r_e: float) -> np.ndarray:
    """``U_c(x) = min(U_n, U_f)`` [m/s] at axial distance ``x`` [m] (downstream > 0)."""
    x = np.asarray(x, dtype=np.float64)
    near = v_h * (1.0 + x / np.sqrt(x * x + r_e * r_e))
    with np.errstate(divide="ignore"):
        far = np.where(
            x > 0, B_DECAY * 2.0 * math.sqrt(2.0) * r_e * v_h / np.where(x > 0, x, 1.0), np.inf
        )
    return np.minimum(near, far)


def half_width(x: np.ndarray, r_e: float) -> np.ndarray:
    """``b(x) = max(R_e / sqrt(2), S x)`` [m]."""
    return np.maximum(r_e / math.sqrt(2.0), S_SPREAD * np.asarray(x, dtype=np.float64))


def downwash_velocity(
    pos: np.ndarray,
    axis: np.ndarray,
    thrust: np.ndarray,
    *,
    prop_radius: float,
    air_density: float,
    u_min: float,
) -> np.ndarray:
    """The wash of every drone's wake at every other drone.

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
    r_e = 2.0 * prop_radius
    n = pos.shape[0]
    out = np.zeros((n, 3))
    if n < 2:
        return out
    v_h = np.sqrt(np.maximum(thrust, 0.0) / (2.0 * air_density * math.pi * r_e * r_e))  # (N,)
    # all pairs by products (j: source, i: receiver): x[j, i] = axis_j . (pos_i - pos_j)
    proj = axis @ pos.T  # (N, N)
    x = proj - np.diagonal(proj)[:, None]
    sq = np.einsum("ij,ij->i", pos, pos)
    r2 = sq[None, :] + sq[:, None] - 2.0 * (pos @ pos.T) - x * x
    b = half_width(x, r_e)
    # beyond 4 half-widths the profile is exp(-16 ln 2) = 1.5e-5 of the centreline speed
    # (at most 2 v_h): below any floor the wakes of real rotors reach, so those pairs
    # are zero before the floor as after it (see u_min)
    near = r2 < CUT2 * b * b
    np.fill_diagonal(near, False)
    near &= (v_h > 0.0)[:, None]
    if not near.any():
        return out
    flat = np.flatnonzero(near)
    src, dst = np.divmod(flat, n)
    xs = x[src, dst]
    bs = b[src, dst]
    u = centreline_velocity(xs, v_h[src], r_e) * np.exp(
        -LN2 * np.maximum(r2[src, dst], 0.0) / (bs * bs)
    )
    u -= u_min
    keep = u > 0.0
    if not keep.any():
        return out
    contrib = u[keep, None] * axis[src[keep]]
    np.add.at(out, dst[keep], contrib)
    return out
