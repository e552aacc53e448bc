"""The aerodynamics of a physics substep, compiled (Numba): its one implementation.

The wind (mean, gusts, the Dryden filter's step on white noise drawn by NumPy), the
other drones' downwash, and the drag, inflow, lift and ground-effect terms of every
rotor: the maths :mod:`mjswarm.vehicle.aero`, :mod:`mjswarm.vehicle.downwash` and
:mod:`mjswarm.vehicle.wind` describe (docs/physics.md), for all drones at once.
:func:`air_wrench` is what :class:`~mjswarm.vehicle.aero.Aerodynamics` calls as a force,
and what :func:`mjswarm.kernels.substeps.substeps_in_air` runs inside its substep loop
after ``mj_step1``; the vehicle modules' functions (:func:`axial_thrust_change`,
:func:`~mjswarm.vehicle.aero.ground_effect_ratio`,
:func:`~mjswarm.vehicle.downwash.downwash_velocity`, :meth:`Wind.step
<mjswarm.vehicle.wind.Wind.step>`) call these functions; nothing else computes them.

Arithmetic: elementwise as NumPy's operators do it; the sums of
products of the filter's, the rotors' and the downwash's matrices (``x @ A`` in NumPy) a
chain of fused multiply-adds in index order from zero (OpenBLAS's ``gemm`` on x86-64), a
3-vector's squared norm ``(x0^2 + x2^2) + x1^2`` and the rotor speeds'
``(w0^2 + w2^2) + (w1^2 + w3^2)`` (NumPy's ``einsum`` orders), the downwash's pairs in
``np.add.at``'s order, the body-frame rotation ``R^T v`` in index order. The rotation of
the body-frame force back to the world frame is summed in index order too, where NumPy's
stacked ``matmul`` summed in an order that varied from drone to drone, and ``exp`` and
``cos`` are the C library's (NumPy's SIMD ``exp`` may differ in the last bit): the last
bit of a force can differ from the same formulas in NumPy, hexagon_dynamic's and
square_dynamic's 60 s in ``realistic`` physics by less than 1e-13 m
(docs/performance.md). No ``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np

from mjswarm.kernels.field import _inline, _jit, _max, _min
from mjswarm.kernels.mpc import _fma

__all__ = [
    "AIR_PARAMS",
    "air_wrench",
    "axial_change",
    "axial_change_all",
    "centreline",
    "centreline_all",
    "downwash",
    "ground_gain",
    "ground_gain_all",
    "gust_sum",
    "gusts_at",
    "half_width",
    "half_width_all",
    "wind_step",
]

#: the layout of :func:`air_wrench`'s ``params``: the five terms' switches (1.0 on), the
#: wind's (some wind; turbulence), the body drag ``c`` (x, y, z), ``k_d``, ``k_z``, ``c_T``,
#: ``2 rho A``, ``kappa``, ``alpha``, ``k_h``, ``R``, the ground effect's lowest height and
#: ``(R / 4)^2``, ``rho``, the downwash's floor, its interval and the time it was last
#: evaluated (written), the physics step
(BODY, ROTOR, LIFT, GROUND, WASH, WIND, TURB, CX, CY, CZ, K_D, K_Z, C_T, TWO_RHO_A, KAPPA,
 ALPHA, K_H, PROP_R, GE_MIN, GE_CONST, RHO, U_MIN, WASH_EVERY, WASH_TIME,
 DT) = range(25)  # fmt: skip
AIR_PARAMS = 25

#: Round-jet centreline decay constant (Hussein, Capp & George 1994; Pope 2000, table 5.1).
B_DECAY = 5.8
#: Round-jet spreading rate, d r_1/2 / dx (same sources).
S_SPREAD = 0.094
LN2 = math.log(2.0)
#: pairs farther off a wake's axis than 4 half-widths are not evaluated (squared ratio)
CUT2 = 16.0
_SQRT2 = math.sqrt(2.0)
_TWO_PI = 2.0 * math.pi


# ------------------------------------------------------------------ rotor terms
@_inline
def axial_change(w: float, climb: float, c_t: float, k_z: float, two_rho_a: float, kappa: float,
                 alpha: float) -> float:  # fmt: skip
    """``T(w, V) - c_T w^2`` [N] of one rotor at ``w`` climbing at ``V`` (blade element and
    momentum theory, :func:`mjswarm.vehicle.aero.axial_thrust_change`)."""
    bw = k_z * w
    v_c = _min(_max(climb, -kappa * w), alpha * w / k_z) if k_z > 0 else climb
    b = two_rho_a * v_c + bw
    c = bw * v_c - alpha * w * w
    v = (math.sqrt(_max(b * b - 4.0 * two_rho_a * c, 0.0)) - b) / (2.0 * two_rho_a)
    return two_rho_a * v * (v + v_c) - c_t * w * w


@_inline
def ground_gain(height: float, lowest: float, q2_const: float) -> float:
    """Cheeseman-Bennett's ``T / T_inf - 1 = q^2 / (1 - q^2)``, ``q = R / 4 z``, with ``z``
    held at ``lowest`` (``R / 2``) and ``q2_const = (R / 4)^2``."""
    z = _max(height, lowest)
    z = z * z
    q2 = q2_const / z
    return q2 / (1.0 - q2)


@_jit
def axial_change_all(
    w: np.ndarray, climb: np.ndarray, c_t: float, k_z: float, two_rho_a: float,
    kappa: float, alpha: float, out: np.ndarray,
) -> None:  # fmt: skip
    """:func:`axial_change` of every ``w[k]``, ``climb[k]`` into ``out[k]``."""
    for k in range(w.shape[0]):
        out[k] = axial_change(w[k], climb[k], c_t, k_z, two_rho_a, kappa, alpha)


@_jit
def ground_gain_all(height: np.ndarray, lowest: float, q2_const: float, out: np.ndarray) -> None:
    """:func:`ground_gain` of every ``height[k]`` into ``out[k]``."""
    for k in range(height.shape[0]):
        out[k] = ground_gain(height[k], lowest, q2_const)


# ------------------------------------------------------------------ downwash
@_inline
def centreline(x: float, v_h: float, r_e: float) -> float:
    """``U_c(x) = min(U_n, U_f)`` [m/s] (:func:`mjswarm.vehicle.downwash.centreline_velocity`)."""
    near = v_h * (1.0 + x / math.sqrt(x * x + r_e * r_e))
    far = B_DECAY * 2.0 * _SQRT2 * r_e * v_h / x if x > 0 else math.inf
    return _min(near, far)


@_inline
def half_width(x: float, r_e: float) -> float:
    """``b(x) = max(R_e / sqrt(2), S x)`` [m]."""
    return _max(r_e / _SQRT2, S_SPREAD * x)


@_jit
def centreline_all(x: np.ndarray, v_h: np.ndarray, r_e: float, out: np.ndarray) -> None:
    """:func:`centreline` of every ``x[k]``, ``v_h[k]`` into ``out[k]``."""
    for k in range(x.shape[0]):
        out[k] = centreline(x[k], v_h[k], r_e)


@_jit
def half_width_all(x: np.ndarray, r_e: float, out: np.ndarray) -> None:
    """:func:`half_width` of every ``x[k]`` into ``out[k]``."""
    for k in range(x.shape[0]):
        out[k] = half_width(x[k], r_e)


@_inline
def _gemm3(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> float:
    """A dot product of three as a ``gemm`` sums it: fused, in order from zero."""
    return _fma(a2, b2, _fma(a1, b1, _fma(a0, b0, 0.0)))


@_jit
def downwash(
    pos: np.ndarray, axis: np.ndarray, thrust: np.ndarray, r_e: float, rho: float,
    u_min: float, out: np.ndarray,
) -> None:  # fmt: skip
    """The wash of every drone's wake at every other drone into ``out`` ``(N, 3)`` [m/s]
    (:func:`mjswarm.vehicle.downwash.downwash_velocity`; ``r_e`` the lumped disc's radius).
    """
    n = pos.shape[0]
    out[:] = 0.0
    if n < 2:
        return
    area = 2.0 * rho * math.pi * r_e * r_e
    for j in range(n):  # the source
        v_h = math.sqrt(_max(thrust[j], 0.0) / area)
        if not v_h > 0.0:
            continue
        a0, a1, a2 = axis[j, 0], axis[j, 1], axis[j, 2]
        own = _gemm3(a0, a1, a2, pos[j, 0], pos[j, 1], pos[j, 2])
        sq_j = (pos[j, 0] * pos[j, 0] + pos[j, 2] * pos[j, 2]) + pos[j, 1] * pos[j, 1]
        for i in range(n):  # the receiver
            if i == j:
                continue
            p0, p1, p2 = pos[i, 0], pos[i, 1], pos[i, 2]
            x = _gemm3(a0, a1, a2, p0, p1, p2) - own
            sq_i = (p0 * p0 + p2 * p2) + p1 * p1
            r2 = sq_i + sq_j - 2.0 * _gemm3(pos[j, 0], pos[j, 1], pos[j, 2], p0, p1, p2) - x * x
            b = half_width(x, r_e)
            if not r2 < CUT2 * b * b:
                continue
            u = centreline(x, v_h, r_e) * math.exp(-LN2 * _max(r2, 0.0) / (b * b))
            u -= u_min
            if u > 0.0:
                out[i, 0] += u * a0
                out[i, 1] += u * a1
                out[i, 2] += u * a2


# ------------------------------------------------------------------ wind
@_inline
def gust_sum(time: float, gusts: np.ndarray, a: int) -> float:
    """Axis ``a`` of the "1 - cosine" gusts at ``time`` [s], ``gusts`` ``(G, 5)``: start,
    duration, amplitude (x, y, z) [m/s] (:meth:`mjswarm.vehicle.wind.Wind.gusts`)."""
    total = 0.0
    for g in range(gusts.shape[0]):
        s = (time - gusts[g, 0]) / gusts[g, 1]
        if 0.0 <= s <= 1.0:
            total += 0.5 * (1.0 - math.cos(_TWO_PI * s)) * gusts[g, 2 + a]
    return total


@_inline
def _row5(state: np.ndarray, noise: np.ndarray, phi_t: np.ndarray, l_t: np.ndarray, i: int,
          c: int) -> float:  # fmt: skip
    """Entry ``c`` of ``state[i] @ phi_t + noise[i] @ l_t`` (each a ``gemm``'s fused chain)."""
    s = 0.0
    q = 0.0
    for r in range(5):
        s = _fma(state[i, r], phi_t[r, c], s)
        q = _fma(noise[i, r], l_t[r, c], q)
    return s + q


@_jit
def gusts_at(time: float, gusts: np.ndarray, out: np.ndarray) -> None:
    """:func:`gust_sum` of the three axes into ``out`` ``(3,)``."""
    for a in range(3):
        out[a] = gust_sum(time, gusts, a)


@_jit
def wind_step(
    time: float, mean: np.ndarray, gusts: np.ndarray, turbulent: bool, state: np.ndarray,
    noise: np.ndarray, phi_t: np.ndarray, l_t: np.ndarray, out_t: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """The air velocity ``out`` ``(N, 3)`` at ``time``: the mean, the gusts, and (where
    ``turbulent``) the Dryden filter's state ``(N, 5)`` advanced one step on ``noise``
    ``(N, 5)``: ``x <- x Phi^T + n L^T``, the velocity ``x C^T`` (:class:`mjswarm.vehicle.
    wind.Wind`: ``phi_t``, ``l_t`` ``(5, 5)``, ``out_t`` ``(5, 3)``)."""
    g0, g1, g2 = gust_sum(time, gusts, 0), gust_sum(time, gusts, 1), gust_sum(time, gusts, 2)
    for i in range(out.shape[0]):
        out[i, 0] = mean[0] + g0
        out[i, 1] = mean[1] + g1
        out[i, 2] = mean[2] + g2
        if not turbulent:
            continue
        x0 = _row5(state, noise, phi_t, l_t, i, 0)
        x1 = _row5(state, noise, phi_t, l_t, i, 1)
        x2 = _row5(state, noise, phi_t, l_t, i, 2)
        x3 = _row5(state, noise, phi_t, l_t, i, 3)
        x4 = _row5(state, noise, phi_t, l_t, i, 4)
        state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4] = x0, x1, x2, x3, x4
        for a in range(3):
            v = _fma(x0, out_t[0, a], 0.0)
            v = _fma(x1, out_t[1, a], v)
            v = _fma(x2, out_t[2, a], v)
            v = _fma(x3, out_t[3, a], v)
            out[i, a] += _fma(x4, out_t[4, a], v)


# ------------------------------------------------------------------ the whole force
@_jit
def air_wrench(
    time: float, pos: np.ndarray, rot: np.ndarray, vel: np.ndarray, omega: np.ndarray,
    w: np.ndarray, params: np.ndarray, rotor_pos: np.ndarray, mean: np.ndarray,
    gusts: np.ndarray, state: np.ndarray, noise: np.ndarray, phi_t: np.ndarray,
    l_t: np.ndarray, out_t: np.ndarray, wash: np.ndarray, v_air: np.ndarray,
    force: np.ndarray, torque: np.ndarray,
) -> None:  # fmt: skip
    """The aerodynamic force (world frame) and torque (body frame) on every drone at one
    substep, into ``force`` and ``torque`` ``(N, 3)``.

    Args:
        time: the substep's time [s] (the gusts; the downwash's interval).
        pos, vel, omega: ``(N, 3)`` positions [m], velocities [m/s] (world), body rates
            [rad/s]; rot: ``(N, 9)`` ``world_R_body`` row-major (MuJoCo's ``xmat``).
        w: ``(N, 4)`` the rotors' speeds acting now [rad/s].
        params: ``(AIR_PARAMS,)`` by the layout above (``WASH_TIME`` written).
        rotor_pos: ``(4, 3)`` the rotors' positions in the body frame [m].
        mean, gusts, state, noise, phi_t, l_t, out_t: the wind (:func:`wind_step`; used
            where ``params[WIND]``).
        wash: ``(N, 3)`` the downwash held since it was last evaluated (written when it is).
        v_air: ``(N, 3)`` scratch: the air velocity at each drone.
    """
    n = pos.shape[0]
    p = params
    body, rotor, lift, ground = p[BODY] > 0, p[ROTOR] > 0, p[LIFT] > 0, p[GROUND] > 0
    if p[WIND] > 0:
        wind_step(time, mean, gusts, p[TURB] > 0, state, noise, phi_t, l_t, out_t, v_air)
    else:
        v_air[:] = 0.0
    if p[WASH] > 0 and n > 1:
        if time - p[WASH_TIME] >= p[WASH_EVERY] or time < p[WASH_TIME]:
            axis = np.empty((n, 3))
            thrust = np.empty(n)
            for i in range(n):
                for a in range(3):
                    axis[i, a] = -rot[i, 3 * a + 2]
                thrust[i] = p[C_T] * ((w[i, 0] * w[i, 0] + w[i, 2] * w[i, 2])
                                      + (w[i, 1] * w[i, 1] + w[i, 3] * w[i, 3]))  # fmt: skip
            downwash(pos, axis, thrust, 2.0 * p[PROP_R], p[RHO], p[U_MIN], wash)
            p[WASH_TIME] = time
        for i in range(n):
            for a in range(3):
                v_air[i, a] += wash[i, a]
    terms = rotor or lift or ground
    k_d, k_h = p[K_D], p[K_H]
    for i in range(n):
        r = rot[i]
        d0 = vel[i, 0] - v_air[i, 0]
        d1 = vel[i, 1] - v_air[i, 1]
        d2 = vel[i, 2] - v_air[i, 2]
        # body frame: R^T v
        b0 = (d0 * r[0] + d1 * r[3]) + d2 * r[6]
        b1 = (d0 * r[1] + d1 * r[4]) + d2 * r[7]
        b2 = (d0 * r[2] + d1 * r[5]) + d2 * r[8]
        f0 = f1 = f2 = 0.0
        if body:
            speed = math.sqrt((b0 * b0 + b2 * b2) + b1 * b1)
            f0 = -(p[CX] * b0 * speed)
            f1 = -(p[CY] * b1 * speed)
            f2 = -(p[CZ] * b2 * speed)
        t0 = t1 = t2 = 0.0
        if terms:
            o0, o1, o2 = omega[i, 0], omega[i, 1], omega[i, 2]
            s0 = s1 = s2 = 0.0
            for k in range(4):
                rx, ry, rz = rotor_pos[k, 0], rotor_pos[k, 1], rotor_pos[k, 2]
                wk = w[i, k]
                # the rotor's air-relative velocity, v_b + omega x r_k
                v0 = _fma(o2, -ry, o1 * rz) + b0
                v1 = _fma(o2, rx, o0 * -rz) + b1
                v2 = _fma(o1, -rx, o0 * ry) + b2
                fx = fy = fz = 0.0
                if rotor:
                    fx = v0 * k_d * -wk
                    fy = v1 * k_d * -wk
                    fz = axial_change(wk, v2, p[C_T], p[K_Z], p[TWO_RHO_A], p[KAPPA], p[ALPHA])
                if lift and wk > 0:
                    fz += k_h * (v0 * v0 + v1 * v1)
                if ground:
                    height = pos[i, 2] + _gemm3(r[6], r[7], r[8], rx, ry, rz)
                    fz += p[C_T] * (ground_gain(height, p[GE_MIN], p[GE_CONST]) * wk * wk)
                s0 += fx
                s1 += fy
                s2 += fz
                t0 = _fma(fz, ry, _fma(fy, -rz, t0))
                t1 = _fma(fz, -rx, _fma(fx, rz, t1))
                t2 = _fma(fy, rx, _fma(fx, -ry, t2))
            f0 += s0
            f1 += s1
            f2 += s2
        force[i, 0] = (r[0] * f0 + r[1] * f1) + r[2] * f2
        force[i, 1] = (r[3] * f0 + r[4] * f1) + r[5] * f2
        force[i, 2] = (r[6] * f0 + r[7] * f1) + r[8] * f2
        torque[i, 0] = t0
        torque[i, 1] = t1
        torque[i, 2] = t2
