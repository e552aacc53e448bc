"""The MPC cascade's tick, compiled (Numba): its one implementation.

:class:`mjswarm.control.mpc.MPCController` keeps the gains (solved once at construction)
and the loops' memory in arrays shaped (drones, ...) and calls these kernels, which update
that memory in place; :func:`mjswarm.control.base.govern_speed`,
:func:`mjswarm.control.base.acceleration_to_attitude` and
:func:`mjswarm.control.mpc.euler_rates` are thin wrappers of the same functions. The maths
is described in :mod:`mjswarm.control.mpc`. Rows are drones (a batch stacks its worlds'
drones as rows); arrays are float64.

The order of the arithmetic is the one NumPy gave before these kernels, so that the
paper's missions keep their bits:

- a product with a gain matrix, ``x @ G.T``, is a chain of fused multiply-adds in index
  order from zero (:func:`_fma`), as OpenBLAS's double-precision ``gemm`` kernels sum it
  on x86-64 with FMA (with other BLAS libraries, or NumPy's ``gemv`` path for a single
  row, the last bit could differ);
- a 3-vector's dot product is ``(x0 y0 + x2 y2) + x1 y1`` (NumPy's ``einsum`` order);
- ``_min`` / ``_max`` propagate NaN as ``np.minimum`` / ``np.maximum`` do; the angle
  wrap is Python's float ``%`` (NumPy's ``remainder``);
- no ``fastmath``: nothing else is fused or reassociated.

``atan2`` and ``asin`` are left to NumPy: its SIMD versions (SVML on AVX-512) differ from
the C library's, which Numba calls, in the last bit. The kernels stop where an angle is
needed and write its arguments; the caller runs one ``np.arctan2`` / ``np.arcsin`` over
all of them and passes the angles on. ``sin``, ``cos``, ``hypot`` and ``sqrt`` agree
with NumPy's bit for bit and are computed here.

Compilation is cached on disk (``cache=True``; ``NUMBA_CACHE_DIR`` moves it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mjswarm.kernels._jit import njit  # numba's, or one whose kernels say it is missing

try:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    from mjswarm.kernels.field import _max, _min  # np.maximum, np.minimum (NaN wins)
except ImportError:  # a dependency: without it, every kernel says so when called (_jit)

    def intrinsic(fn: object) -> Any:  # type: ignore[no-redef]
        return fn


#: compiled once per signature and cached on disk; no bounds checks (the callers check)
_jit = njit(cache=True, nogil=True, boundscheck=False)
#: the same, inlined into its callers by Numba
_inline = njit(cache=True, nogil=True, boundscheck=False, inline="always")

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@intrinsic
def _fma(typingctx: object, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` rounded once (LLVM's ``fma``; exact in software where no FMA unit)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


@_inline
def _gain(x: np.ndarray, g: np.ndarray, k: int) -> float:
    """Entry ``k`` of ``x @ g.T`` for one row ``x`` (``g`` (K, len(x))): fused, in order."""
    s = 0.0
    for q in range(x.shape[0]):
        s = _fma(x[q], g[k, q], s)
    return s


@_inline
def _dot3(x0: float, x1: float, x2: float, y0: float, y1: float, y2: float) -> float:
    """``np.einsum("ij,ij->i", x, y)`` of one row of three."""
    return (x0 * y0 + x2 * y2) + x1 * y1


@_inline
def _wrap(a: float) -> float:
    """``mjswarm.rotations.wrap_angle`` of one angle: to ``[-pi, pi)``."""
    return (a + _PI) % _TWO_PI - _PI


@_inline
def _govern(
    a0: float, a1: float, a2: float, v0: float, v1: float, v2: float, max_speed: float, rate: float
) -> tuple[float, float, float]:
    """The speed governor on one drone (see :func:`mjswarm.control.base.govern_speed`)."""
    speed = math.sqrt(_dot3(v0, v1, v2, v0, v1, v2))
    safe = _max(speed, 1e-9)
    along = _dot3(a0, a1, a2, v0, v1, v2) / safe
    excess = along - rate * (max_speed - speed)
    cut = excess / safe if (excess > 0.0 and speed > 1e-9) else 0.0
    return a0 - cut * v0, a1 - cut * v1, a2 - cut * v2


@_jit
def govern_speed(acc: np.ndarray, vel: np.ndarray, max_speed: float, rate: float) -> np.ndarray:
    """The governed accelerations ``(N, 3)`` of commands ``acc`` at velocities ``vel``."""
    out = np.empty((acc.shape[0], 3))
    for i in range(acc.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _govern(
            acc[i, 0], acc[i, 1], acc[i, 2], vel[i, 0], vel[i, 1], vel[i, 2], max_speed, rate
        )
    return out


@_jit
def tilt_arguments(
    acc: np.ndarray,
    heading: np.ndarray,
    thrust: np.ndarray,
    num: np.ndarray,
    den: np.ndarray,
    gravity: float,
    min_thrust_ratio: float,
    tan_max_tilt: float,
    mass: float,
) -> None:
    """:func:`mjswarm.control.base.acceleration_to_attitude` up to its two ``atan2``.

    Writes ``thrust (N,)`` [N] and the arguments ``num (2, N)``, ``den (2, N)``: pitch is
    ``atan2(num[0], den[0])``, roll ``atan2(num[1], den[1])``. ``acc (N, 3)`` [m/s^2],
    ``heading (N,)`` [rad]; ``tan_max_tilt`` is ``np.tan`` of the tilt limit.
    """
    floor = min_thrust_ratio * gravity
    for i in range(acc.shape[0]):
        fz = _max(acc[i, 2] + gravity, floor)
        ax, ay = acc[i, 0], acc[i, 1]
        norm_xy = math.hypot(ax, ay)
        cap = tan_max_tilt * fz
        scale = cap / _max(norm_xy, 1e-12) if norm_xy > cap else 1.0
        fx, fy = ax * scale, ay * scale
        c, s = math.cos(heading[i]), math.sin(heading[i])
        fb_x = c * fx + s * fy
        fb_y = -s * fx + c * fy
        thrust[i] = mass * math.sqrt((fb_x * fb_x + fb_y * fb_y) + fz * fz)
        num[0, i], den[0, i] = fb_x, fz
        num[1, i], den[1, i] = -fb_y, math.hypot(fb_x, fz)


@_jit
def euler_arguments(quat: np.ndarray, num: np.ndarray, den: np.ndarray, sine: np.ndarray) -> None:
    """:func:`mjswarm.rotations.quat_to_euler` of ``quat (N, 4)`` up to its ``atan2``/``asin``.

    Writes roll = ``atan2(num[0], den[0])``, yaw = ``atan2(num[1], den[1])`` (``num``,
    ``den`` (2, N)) and pitch = ``asin(sine)`` (``sine`` (N,), clipped to [-1, 1]).
    """
    for i in range(quat.shape[0]):
        w, x, y, z = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        yy = y * y
        num[0, i] = 2.0 * (w * x + y * z)
        den[0, i] = 1.0 - 2.0 * (x * x + yy)
        num[1, i] = 2.0 * (w * z + x * y)
        den[1, i] = 1.0 - 2.0 * (yy + z * z)
        sine[i] = _min(_max(2.0 * (w * y - z * x), -1.0), 1.0)


@_inline
def _rates(roll: float, pitch: float, p: float, q: float, r: float) -> tuple[float, float, float]:
    """Z-Y-X Euler-angle rates of one body rate (see :func:`mjswarm.control.mpc.euler_rates`)."""
    sr, cr = math.sin(roll), math.cos(roll)
    cp = _max(math.cos(pitch), 1e-3)
    tp = math.sin(pitch) / cp
    s = q * sr + r * cr
    return p + s * tp, q * cr - r * sr, s / cp


@_jit
def euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``(N, 3)`` Euler-angle rates of ``euler (N, 3)`` and body rates ``omega (N, 3)``."""
    out = np.empty((euler.shape[0], 3))
    for i in range(euler.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _rates(
            euler[i, 0], euler[i, 1], omega[i, 0], omega[i, 1], omega[i, 2]
        )
    return out


@_jit
def tick_arguments(
    quat: np.ndarray,
    heading: np.ndarray,
    position: bool,
    tilt: bool,
    pos: np.ndarray,
    vel: np.ndarray,
    ref_pos: np.ndarray,
    ref_vel: np.ndarray,
    ref_acc: np.ndarray,
    advance: bool,
    num: np.ndarray,
    den: np.ndarray,
    thrust: np.ndarray,
    gravity: float,
    min_thrust_ratio: float,
    tan_max_tilt: float,
    mass: float,
    acc_prev: np.ndarray,
    x_prev: np.ndarray,
    own: np.ndarray,
    acc_model: np.ndarray,
    acc_cmd: np.ndarray,
    ref_gain: np.ndarray,
    dx_gain: np.ndarray,
    keep: np.ndarray,
    gain: np.ndarray,
    chain_a: np.ndarray,
    chain_b: np.ndarray,
    chain_acc: np.ndarray,
    lagged: bool,
    max_err: float,
    max_speed: float,
    speed_lead: float,
    speed_rate: float,
) -> None:
    """A tick's compiled part before its angles, in one call.

    With ``position``, one period of the position loop: writes ``acc_cmd (N, 3)``,
    before any constraints. The memory, updated in place: ``x_prev (N, 6 + m)`` the last
    state ``[pos, vel, own]``; ``own (N, m)`` the model's own states, ``acc_model (N,
    3)`` its realised acceleration (without the lag ``own`` is ``acc_model``). With
    ``advance`` the own states first take one period of the applied command ``acc_prev
    (N, 3)``: ``own @ chain_a + acc_prev @ chain_b`` and ``acc_model = own @ chain_acc``
    when ``lagged``, else ``keep * acc_model + gain * acc_prev`` (``keep``, ``gain``
    (3,)). Then ``du = [err, ref_vel, ref_acc] @ ref_gain.T - (x - x_prev) @
    dx_gain.T`` (``err`` the position error within ``max_err``), ``acc = acc_prev +
    du``, and, where ``max_speed`` is finite, the governor on ``vel + speed_lead *
    acc_model``.

    Then :func:`euler_arguments` of ``quat`` into rows 0 (roll) and 1 (yaw) of ``num``,
    ``den`` (5, N), (4, N) and row 4 of ``num`` (pitch's sine); with ``tilt``,
    :func:`tilt_arguments` of ``acc_cmd`` at ``heading`` into ``thrust`` and rows 2
    (pitch) and 3 (roll) of ``num``, ``den``.
    """
    if position:
        n, m = own.shape
        nx = 6 + m
        if advance:
            if lagged:
                nxt = np.empty(m)
                for i in range(n):
                    for j in range(m):
                        s1 = 0.0
                        for q in range(m):
                            s1 = _fma(own[i, q], chain_a[q, j], s1)
                        s2 = 0.0
                        for q in range(3):
                            s2 = _fma(acc_prev[i, q], chain_b[q, j], s2)
                        nxt[j] = s1 + s2
                    for j in range(m):
                        own[i, j] = nxt[j]
                    for k in range(3):
                        s = 0.0
                        for q in range(m):
                            s = _fma(own[i, q], chain_acc[q, k], s)
                        acc_model[i, k] = s
            else:
                for i in range(n):
                    for k in range(3):
                        acc_model[i, k] = keep[k] * acc_model[i, k] + gain[k] * acc_prev[i, k]
        z = np.empty(9)
        dx = np.empty(nx)
        x = np.empty(nx)
        a = np.empty(3)
        for i in range(n):
            e0 = ref_pos[i, 0] - pos[i, 0]
            e1 = ref_pos[i, 1] - pos[i, 1]
            e2 = ref_pos[i, 2] - pos[i, 2]
            length = math.sqrt(_dot3(e0, e1, e2, e0, e1, e2))
            scale = _min(1.0, max_err / _max(length, 1e-12))
            z[0], z[1], z[2] = e0 * scale, e1 * scale, e2 * scale
            for k in range(3):
                z[3 + k] = ref_vel[i, k]
                z[6 + k] = ref_acc[i, k]
                x[k] = pos[i, k]
                x[3 + k] = vel[i, k]
            for j in range(m):
                x[6 + j] = own[i, j]
            for j in range(nx):
                dx[j] = x[j] - x_prev[i, j]
                x_prev[i, j] = x[j]
            for k in range(3):
                a[k] = acc_prev[i, k] + (_gain(z, ref_gain, k) - _gain(dx, dx_gain, k))
            if max_speed < np.inf:
                v0 = vel[i, 0] + speed_lead * acc_model[i, 0]
                v1 = vel[i, 1] + speed_lead * acc_model[i, 1]
                v2 = vel[i, 2] + speed_lead * acc_model[i, 2]
                a[0], a[1], a[2] = _govern(a[0], a[1], a[2], v0, v1, v2, max_speed, speed_rate)
            for k in range(3):
                acc_cmd[i, k] = a[k]
    euler_arguments(quat, num, den, num[4])
    if tilt:
        tilt_arguments(
            acc_cmd, heading, thrust, num[2:4], den[2:4], gravity, min_thrust_ratio,
            tan_max_tilt, mass,
        )  # fmt: skip


@_jit
def attitude_loop(
    roll: np.ndarray,
    pitch: np.ndarray,
    yaw: np.ndarray,
    omega: np.ndarray,
    thrust: np.ndarray,
    roll_ref: np.ndarray,
    pitch_ref: np.ndarray,
    yaw_ref: np.ndarray,
    yaw_rate: np.ndarray,
    dir_yaw: np.ndarray,
    advance: bool,
    euler_prev: np.ndarray,
    rate_prev: np.ndarray,
    torque_prev: np.ndarray,
    alpha: np.ndarray,
    alpha_prev: np.ndarray,
    thrust_dir: np.ndarray,
    ref_gain: np.ndarray,
    dx_gain: np.ndarray,
    keep: np.ndarray,
    gain: np.ndarray,
    lagged: bool,
) -> np.ndarray:
    """One tick of the attitude loop: the wrench ``(N, 4)`` ``[thrust, torque (3)]``.

    ``roll``, ``pitch``, ``yaw`` (N,): the measured angles [rad]. ``torque = torque_prev + [err,
    rate_ref] @ ref_gain.T - dx @ dx_gain.T`` with ``err`` the reference less the angles
    (yaw wrapped), ``rate_ref = [0, 0, yaw_rate]``, ``dx`` the wrapped angle and rate
    increments (and with ``lagged`` the model's angular-acceleration increment: ``alpha
    = keep * alpha + gain * torque_prev`` when ``advance``). The memory ``euler_prev``,
    ``rate_prev``, ``alpha``, ``alpha_prev`` (N, 3) is updated in place, and
    ``thrust_dir (N, 3)`` becomes body +z at ``[roll_ref, pitch_ref, dir_yaw]``.
    """
    n = omega.shape[0]
    nd = dx_gain.shape[1]
    out = np.empty((n, 4))
    z = np.zeros(6)
    dx = np.empty(nd)
    for i in range(n):
        phi, theta, psi = roll[i], pitch[i], yaw[i]
        r0, r1, r2 = _rates(phi, theta, omega[i, 0], omega[i, 1], omega[i, 2])
        z[0] = roll_ref[i] - phi
        z[1] = pitch_ref[i] - theta
        z[2] = _wrap(yaw_ref[i] - psi)
        z[5] = yaw_rate[i]
        dx[0] = _wrap(phi - euler_prev[i, 0])
        dx[1] = _wrap(theta - euler_prev[i, 1])
        dx[2] = _wrap(psi - euler_prev[i, 2])
        dx[3] = r0 - rate_prev[i, 0]
        dx[4] = r1 - rate_prev[i, 1]
        dx[5] = r2 - rate_prev[i, 2]
        if lagged:
            for k in range(3):
                if advance:
                    alpha[i, k] = keep[k] * alpha[i, k] + gain[k] * torque_prev[i, k]
                dx[6 + k] = alpha[i, k] - alpha_prev[i, k]
                alpha_prev[i, k] = alpha[i, k]
        out[i, 0] = thrust[i]
        for k in range(3):
            out[i, 1 + k] = (torque_prev[i, k] + _gain(z, ref_gain, k)) - _gain(dx, dx_gain, k)
        euler_prev[i, 0], euler_prev[i, 1], euler_prev[i, 2] = phi, theta, psi
        rate_prev[i, 0], rate_prev[i, 1], rate_prev[i, 2] = r0, r1, r2
        sr, cr = math.sin(roll_ref[i]), math.cos(roll_ref[i])
        sp, cp = math.sin(pitch_ref[i]), math.cos(pitch_ref[i])
        sy, cy = math.sin(dir_yaw[i]), math.cos(dir_yaw[i])
        crsp = cr * sp
        thrust_dir[i, 0] = crsp * cy + sr * sy
        thrust_dir[i, 1] = crsp * sy - sr * cy
        thrust_dir[i, 2] = cr * cp
    return out


@_jit
def applied(
    wrench: np.ndarray,
    thrust_dir: np.ndarray,
    torque_prev: np.ndarray,
    acc_prev: np.ndarray,
    mass: float,
    gravity: float,
) -> None:
    """The applied wrench ``(N, 4)`` as the loops' previous inputs, in place.

    ``torque_prev`` is its torques; ``acc_prev`` the world acceleration its thrust gives
    along ``thrust_dir``, gravity excluded: ``(U1 / mass) thrust_dir - [0, 0, g]``.
    """
    for i in range(wrench.shape[0]):
        f = wrench[i, 0] / mass
        for k in range(3):
            torque_prev[i, k] = wrench[i, 1 + k]
        acc_prev[i, 0] = f * thrust_dir[i, 0] - 0.0
        acc_prev[i, 1] = f * thrust_dir[i, 1] - 0.0
        acc_prev[i, 2] = f * thrust_dir[i, 2] - gravity
