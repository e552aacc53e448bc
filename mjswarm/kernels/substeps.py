"""The physics substeps of a control tick in one compiled call (Numba calling MuJoCo's C API).

:meth:`Simulation._physics <mjswarm.sim.simulation.Simulation._physics>` runs a tick's
substeps through :func:`substeps_in_air`: per substep the moving obstacles' mocap rows advance
by their step, ``mj_step1``, the rotors' wrench (with rotor dynamics: from the motors'
actual speeds, :func:`rotor_wrench`), the thrust along the fresh body z axes, ``mj_step2``,
and the motors' step (:func:`motor_step`). The call returns after a substep that left
contacts (``ncon > 0``), so that the crash monitor reads them before the next substep, as
it does between Python's calls. The same call adds the realistic preset's
aerodynamics (:func:`mjswarm.kernels.aero.air_wrench`) to the rotors' wrench of each
substep, after ``mj_step1``, as the simulator adds a Python force. Python's forces and the
onboard sensors need Python within a substep: there the same parts run one at a time
(:func:`advance`, :func:`rotor_wrench`, :func:`thrust_along_z`, :func:`motor_step`, the
aerodynamics as a force), MuJoCo's steps through its Python functions.

The same MuJoCo calls in the same order, and the same arithmetic as NumPy did it:
``mocap += step`` row by row, ``z * thrust``, the motors' ``w <- (w - c) a + c`` clipped
as ``np.clip`` clips (``-0.0`` kept, NaN kept). The rotor sums follow OpenBLAS's
double-precision kernels on x86-64, as NumPy's ``@`` reached them before: ``w^2 @
alloc.T`` a chain of fused multiply-adds in index order from zero for two rows or more
(``gemm``), and for one row two chains, of the odd and of the even terms, added
(``gemv``); ``w @ spin`` ``(w0 s0 + w2 s2) + (w1 s1 + w3 s3)`` for two rows or more and
``((w0 s0 + w1 s1) + w2 s2) + w3 s3`` for one (no fused products). :mod:`tests.test_substeps`
holds the results to a loop of MuJoCo's Python functions and NumPy, bit for bit.

MuJoCo is reached through its shared library, which the ``mujoco`` package ships and has
loaded (the same library, so the same process state): :func:`library` finds it and
``llvmlite`` makes its symbols visible to Numba's code. ``ncon`` is read from ``mjData``
through a view of its four bytes (:func:`ncon_view`), at an offset found once per process
by writing marks to ``d.ncon`` and finding where they land (the bindings' own accessor
is the oracle, so no header is parsed and no layout assumed).

An error MuJoCo raises (``mju_error``: a stack overflow, an unknown solver) would end the
process from compiled code (MuJoCo's default handler prints and exits; the bindings catch
it only within their own calls). Each step therefore goes through a guard (:func:`guard`):
a few lines of LLVM IR that install a thread-local log handler and ``setjmp`` before the
step, the handler ``longjmp``-ing back on an error; the kernel then returns at once and
Python raises :class:`MujocoError` with MuJoCo's message, as the bindings raise
``mujoco.FatalError``.
"""

from __future__ import annotations

import ctypes
import glob
import logging
import os
from typing import Any

import mujoco
import numpy as np

from mjswarm.errors import FlightError
from mjswarm.kernels.aero import AIR_PARAMS, DT, air_wrench
from mjswarm.kernels.field import _inline, _jit, _max, _min
from mjswarm.kernels.mpc import _fma

__all__ = [
    "COMPILED",
    "MujocoError",
    "advance",
    "error_text",
    "library",
    "motor_step",
    "ncon_view",
    "rotor_wrench",
    "still_air",
    "substeps_in_air",
    "thrust_along_z",
]


class MujocoError(FlightError):
    """MuJoCo raised an error (``mju_error``) inside a physics step."""


def library() -> str:
    """The path of the MuJoCo shared library the ``mujoco`` package ships."""
    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so.*", "libmujoco.*.dylib", "libmujoco.dylib", "mujoco.dll"):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return found[0]
    raise MujocoError(f"no MuJoCo shared library next to {mujoco.__file__}")


_NCON_OFFSET: int | None = None


def _find_ncon_offset() -> int:
    """The byte offset of ``ncon`` in ``mjData``: where two marks written to ``d.ncon`` land."""
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    data = mujoco.MjData(model)
    marks = (0x5A17C0DE, 0x2B3D4F61)
    base = data._address
    chunk = 256  # ints read at a time: well inside mjData past ncon (its pointers follow)
    try:
        data.ncon = marks[0]
        for start in range(0, 1 << 22, chunk):
            block = np.ctypeslib.as_array((ctypes.c_int32 * chunk).from_address(base + 4 * start))
            for j in np.flatnonzero(block == marks[0]):
                at = base + 4 * (start + int(j))
                data.ncon = marks[1]
                if ctypes.c_int32.from_address(at).value == marks[1]:
                    return 4 * (start + int(j))
                data.ncon = marks[0]
    finally:
        data.ncon = 0
    raise MujocoError("cannot locate mjData.ncon in this MuJoCo build")


def ncon_view(data: mujoco.MjData) -> np.ndarray:
    """``(1,)`` int32 view of ``data``'s ``ncon`` (alive as long as ``data``)."""
    global _NCON_OFFSET
    if _NCON_OFFSET is None:
        _NCON_OFFSET = _find_ncon_offset()
    view = np.ctypeslib.as_array((ctypes.c_int32 * 1).from_address(data._address + _NCON_OFFSET))
    if int(view[0]) != data.ncon:
        raise MujocoError("mjData.ncon's view disagrees with the bindings")
    return view


# ------------------------------------------------------------------ the guard (LLVM IR)
#: ``int32 mjswarm_step(m, d, which, text)``: ``mj_step1`` (which 1) or ``mj_step2`` (2)
#: under a log handler that ``longjmp``s back on an error; 0, or 1 after an error, its
#: message copied to ``text`` (1024 bytes). The handler finds its caller's frame (the
#: ``jmp_buf``, the text's address, the handler to forward warnings to) through a
#: pthread key, so that threads stepping other worlds each have their own.
_IR = r"""
%msg = type { i32, i32, [1024 x i8], i8*, i8*, i8*, i32, i8 }
%frame = type { [512 x i8], i8*, void (%msg*)* }
@key = internal global i32 0

declare i32 @_setjmp(i8*) returns_twice
declare void @longjmp(i8*, i32) noreturn
declare i32 @pthread_key_create(i32*, i8*)
declare i8* @pthread_getspecific(i32)
declare i32 @pthread_setspecific(i32, i8*)
declare void (%msg*)* @_mjPRIVATE_setTlsLogHandler(void (%msg*)*)
declare void (%msg*)* @_mjPRIVATE_getGlobalLogHandler()
declare void @mj_step1(i8*, i8*)
declare void @mj_step2(i8*, i8*)
declare i8* @strncpy(i8*, i8*, i64)

define i32 @mjswarm_guard_init() {
  %r = call i32 @pthread_key_create(i32* @key, i8* null)
  ret i32 %r
}

define internal void @handler(%msg* %m) {
entry:
  %k = load i32, i32* @key
  %raw = call i8* @pthread_getspecific(i32 %k)
  %f = bitcast i8* %raw to %frame*
  %lp = getelementptr %msg, %msg* %m, i32 0, i32 0
  %level = load i32, i32* %lp
  %err = icmp eq i32 %level, 3
  br i1 %err, label %error, label %forward
error:
  %tp = getelementptr %frame, %frame* %f, i32 0, i32 1
  %dst = load i8*, i8** %tp
  %src = getelementptr %msg, %msg* %m, i32 0, i32 2, i32 0
  call i8* @strncpy(i8* %dst, i8* %src, i64 1023)
  %buf = getelementptr %frame, %frame* %f, i32 0, i32 0, i32 0
  call void @longjmp(i8* %buf, i32 1)
  unreachable
forward:
  %pp = getelementptr %frame, %frame* %f, i32 0, i32 2
  %p = load void (%msg*)*, void (%msg*)** %pp
  %none = icmp eq void (%msg*)* %p, null
  br i1 %none, label %done, label %call
call:
  call void %p(%msg* %m)
  br label %done
done:
  ret void
}

define i32 @mjswarm_step(i8* %m, i8* %d, i32 %which, i8* %text) {
entry:
  %f = alloca %frame, align 16
  %k = load i32, i32* @key
  %outer = call i8* @pthread_getspecific(i32 %k)
  %tp = getelementptr %frame, %frame* %f, i32 0, i32 1
  store i8* %text, i8** %tp
  %tls = call void (%msg*)* @_mjPRIVATE_setTlsLogHandler(void (%msg*)* @handler)
  %had = icmp ne void (%msg*)* %tls, null
  br i1 %had, label %keep, label %global
global:
  %g = call void (%msg*)* @_mjPRIVATE_getGlobalLogHandler()
  br label %go
keep:
  br label %go
go:
  %fwd = phi void (%msg*)* [ %g, %global ], [ %tls, %keep ]
  %pp = getelementptr %frame, %frame* %f, i32 0, i32 2
  store void (%msg*)* %fwd, void (%msg*)** %pp
  %raw = bitcast %frame* %f to i8*
  call i32 @pthread_setspecific(i32 %k, i8* %raw)
  %b = getelementptr %frame, %frame* %f, i32 0, i32 0, i32 0
  %r = call i32 @_setjmp(i8* %b) returns_twice
  %first = icmp eq i32 %r, 0
  br i1 %first, label %run, label %out
run:
  %one = icmp eq i32 %which, 1
  br i1 %one, label %s1, label %s2
s1:
  call void @mj_step1(i8* %m, i8* %d)
  br label %out
s2:
  call void @mj_step2(i8* %m, i8* %d)
  br label %out
out:
  %code = phi i32 [ 1, %go ], [ 0, %s1 ], [ 0, %s2 ]
  call void (%msg*)* @_mjPRIVATE_setTlsLogHandler(void (%msg*)* %tls)
  call i32 @pthread_setspecific(i32 %k, i8* %outer)
  ret i32 %code
}
"""

_ENGINE: Any = None  # the guard's compiled module, kept alive for the process


#: what the guard calls: MuJoCo's symbols, and the C library's
_SYMBOLS = (
    ("mj_step1", "mj_step2", "_mjPRIVATE_setTlsLogHandler", "_mjPRIVATE_getGlobalLogHandler"),
    ("_setjmp", "longjmp", "pthread_key_create", "pthread_getspecific", "pthread_setspecific",
     "strncpy"),
)  # fmt: skip


def _missing_symbol() -> str | None:
    """The first symbol the guard needs that this process lacks (None: all there); LLVM
    would abort the process on one it cannot resolve."""
    for names, lib in zip(_SYMBOLS, (ctypes.CDLL(library()), ctypes.CDLL(None))):
        for name in names:
            if not hasattr(lib, name):
                return name
    return None


def guard() -> None:
    """Load MuJoCo's library for Numba's code and compile the guard (once per process).

    Raises:
        MujocoError: a symbol the guard calls is missing here (another MuJoCo build or C
            library): the substeps then run one at a time (:data:`COMPILED` False).
    """
    global _ENGINE
    if _ENGINE is not None:
        return
    import llvmlite.binding as llvm

    missing = _missing_symbol()
    if missing is not None:
        raise MujocoError(f"{missing} is not in this process's MuJoCo or C library")

    llvm.load_library_permanently(library())
    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    module = llvm.parse_assembly(_IR)
    module.verify()
    target = llvm.Target.from_default_triple().create_target_machine()
    engine = llvm.create_mcjit_compiler(module, target)
    engine.finalize_object()
    init = ctypes.CFUNCTYPE(ctypes.c_int)(engine.get_function_address("mjswarm_guard_init"))
    if init() != 0:
        raise MujocoError("cannot make the physics guard's thread key")
    llvm.add_symbol("mjswarm_step", engine.get_function_address("mjswarm_step"))
    _ENGINE = (engine, module, init)


def error_text(text: np.ndarray) -> str:
    """MuJoCo's message, as a guarded step copied it into ``text`` (uint8 bytes)."""
    raw = bytes(text).split(b"\0", 1)[0]
    return raw.decode("utf-8", "replace") or "unknown MuJoCo error"


#: whether :func:`substeps_in_air` can run here (else the simulator steps one substep at a time
#: through MuJoCo's Python functions, the same physics)
COMPILED = False
try:
    from numba import types

    _step = types.ExternalFunction(
        "mjswarm_step", types.int32(types.uintp, types.uintp, types.int32, types.uintp)
    )
    guard()
    COMPILED = True
except ImportError:  # the kernels say numba is missing when called (mjswarm.kernels._jit)
    _step = None
except MujocoError as _exc:
    logging.getLogger(__name__).warning("the physics substeps run one at a time: %s", _exc)


# ------------------------------------------------------------------ the substep's parts
@_inline
def _spin_sum(w: np.ndarray, spin: np.ndarray, one: bool) -> float:
    """``w (4,) @ spin (4,)`` as NumPy's ``gemv`` sums a row among several, or alone."""
    if one:
        return ((w[0] * spin[0] + w[1] * spin[1]) + w[2] * spin[2]) + w[3] * spin[3]
    return (w[0] * spin[0] + w[2] * spin[2]) + (w[1] * spin[1] + w[3] * spin[3])


@_inline
def _alloc_sum(w: np.ndarray, alloc_t: np.ndarray, r: int, one: bool) -> float:
    """``(w * w) @ alloc_t`` column ``r``, as OpenBLAS's ``gemm`` (rows) or ``gemv`` (one)."""
    if one:
        odd = _fma(w[3] * w[3], alloc_t[3, r], _fma(w[1] * w[1], alloc_t[1, r], 0.0))
        even = _fma(w[2] * w[2], alloc_t[2, r], _fma(w[0] * w[0], alloc_t[0, r], 0.0))
        return odd + even
    s = 0.0
    for c in range(4):
        s = _fma(w[c] * w[c], alloc_t[c, r], s)
    return s


@_jit
def rotor_wrench(
    speed: np.ndarray,
    spin: np.ndarray,
    inertia: float,
    alloc_t: np.ndarray,
    applied: np.ndarray,
    given: bool,
    qvel: np.ndarray,
    qfrc: np.ndarray,
    thrust: np.ndarray,
) -> None:
    """The rotors' body torques at ``speed`` into ``qfrc``, their thrust into ``thrust``.

    Args:
        speed: ``(N, 4)`` rotor speeds [rad/s]; spin: ``(4,)`` their yaw signs;
            inertia: ``J_tp`` [kg m^2]; alloc_t: ``(4, 4)`` the allocation, transposed.
        applied: ``(N, 4)`` the wrench the rotors make (the mixer's), used where
            ``given``; else computed from ``speed`` (``w^2 @ alloc_t``).
        qvel: ``(N, 6)`` the drones' free-joint velocities (body rates in columns 3-5,
            the gyroscopic term ``jt omega``).
        qfrc: ``(N, 6)`` their ``qfrc_applied``; columns 3-5 written: ``U2 + jt w1``,
            ``U3 - jt w0``, ``U4``.
        thrust: ``(N,)`` written: ``U1`` [N].
    """
    n = speed.shape[0]
    one = n == 1
    u = np.empty(4)
    for i in range(n):
        w = speed[i]
        jt = inertia * _spin_sum(w, spin, one)
        for r in range(4):
            u[r] = applied[i, r] if given else _alloc_sum(w, alloc_t, r, one)
        qfrc[i, 3] = u[1] + jt * qvel[i, 4]
        qfrc[i, 4] = u[2] - jt * qvel[i, 3]
        qfrc[i, 5] = u[3]
        thrust[i] = u[0]


@_jit
def motor_step(
    speed: np.ndarray, command: np.ndarray, a_up: float, a_down: float, w_max: float
) -> None:
    """One physics step of the rotors' lag (:meth:`mjswarm.vehicle.motors.Motors.step`)."""
    same = a_up == a_down
    for i in range(speed.shape[0]):
        for c in range(4):
            w, cmd = speed[i, c], command[i, c]
            a = a_up if same or cmd > w else a_down
            speed[i, c] = _min(_max(((w - cmd) * a) + cmd, 0.0), w_max)


@_jit
def advance(mocap: np.ndarray, ids: np.ndarray, step: np.ndarray) -> None:
    """The moving obstacles' mocap rows ``ids`` one ``step`` ``(M, 3)`` on (``+=``)."""
    for j in range(ids.shape[0]):
        row = ids[j]
        for a in range(3):
            mocap[row, a] = mocap[row, a] + step[j, a]


@_jit
def thrust_along_z(qfrc: np.ndarray, xmat: np.ndarray, thrust: np.ndarray) -> None:
    """The world force of each drone, ``thrust`` along its body z axis (the third column
    of its rotation, ``xmat`` ``(N, 9)`` row-major), into ``qfrc[:, 0:3]``."""
    for i in range(qfrc.shape[0]):
        t = thrust[i]
        for a in range(3):
            qfrc[i, a] = xmat[i, 2 + 3 * a] * t


#: :func:`substeps_in_air`' ``params``: J_tp, the motors' decay factors, w_max
INERTIA, A_UP, A_DOWN, W_MAX = range(4)


@_jit
def substeps_in_air(
    m: int, d: int, count: int, first: bool, ncon: np.ndarray, mocap: np.ndarray,
    ids: np.ndarray, step: np.ndarray, qfrc: np.ndarray, xmat: np.ndarray, qvel: np.ndarray,
    command: np.ndarray, applied: np.ndarray, speed: np.ndarray, spin: np.ndarray,
    alloc_t: np.ndarray, params: np.ndarray, motors: bool, thrust: np.ndarray,
    text: np.ndarray, air: bool, time: float, qpos: np.ndarray, base: np.ndarray,
    air_params: np.ndarray, rotor_pos: np.ndarray, mean: np.ndarray, gusts: np.ndarray,
    state: np.ndarray, noise: np.ndarray, phi_t: np.ndarray, l_t: np.ndarray,
    out_t: np.ndarray, wash: np.ndarray, v_air: np.ndarray, force: np.ndarray,
    torque: np.ndarray,
) -> int:  # fmt: skip
    """Up to ``count`` physics substeps of one world; the substeps done, negated after a
    MuJoCo error (its message in ``text``: :func:`error_text`). Where ``air``, the
    aerodynamics (:func:`mjswarm.kernels.aero.air_wrench`) is added to the rotors' wrench
    of every substep after ``mj_step1``, as the simulator adds a Python force (``air``
    False: the arrays after it are not read; :func:`still_air` gives them).

    Returns after the first substep that leaves contacts (``ncon[0] > 0``); the caller
    calls again for the tick's rest (``first`` False).

    Args:
        m, d: the ``MjModel`` and ``MjData`` addresses (``_address``).
        first: the tick's first call: without rotor dynamics the rotors' wrench of the
            tick (``applied``, the gyroscopic term at the tick's rates) is written then.
        ncon: :func:`ncon_view` of ``d``.
        mocap: ``(nmocap, 3)`` ``d.mocap_pos``; ids: ``(M,)`` the moving obstacles' rows
            (empty: none moves); step: ``(M, 3)`` their step per substep [m].
        qfrc, xmat, qvel: ``(N, 6)``, ``(N, 9)``, ``(N, 6)`` the drones' rows of
            ``qfrc_applied``, ``xmat`` and ``qvel``.
        command: ``(N, 4)`` the rotors' commanded speeds [rad/s]; applied: ``(N, 4)``
            the wrench they make (the mixer's); speed: ``(N, 4)`` the rotors' actual
            speeds (with rotor dynamics, stepped in place).
        spin, alloc_t, params: the airframe's (:func:`rotor_wrench`; ``params`` by
            :data:`INERTIA`, :data:`A_UP`, :data:`A_DOWN`, :data:`W_MAX`).
        motors: whether rotor dynamics run.
        thrust: ``(N,)`` the thrust [N] (written).
        text: ``(1024,)`` uint8, MuJoCo's message after an error.
        time: ``d.time`` now [s] (advanced by the physics step per substep, as
            ``mj_step2`` advances it).
        qpos: ``(N, 7)`` the drones' rows of ``qpos``.
        base: ``(N, 3)`` the rotors' body torques of the substep (kept between calls).
        air_params, rotor_pos, mean, gusts, state, phi_t, l_t, out_t, wash: the
            aerodynamics' (:func:`~mjswarm.kernels.aero.air_wrench`).
        noise: ``(count, N, 5)`` the turbulence's white noise of each substep left.
        v_air, force, torque: ``(N, 3)`` scratch.
    """
    inertia = params[INERTIA]
    n = qfrc.shape[0]
    if first and not motors:
        rotor_wrench(command, spin, inertia, alloc_t, applied, True, qvel, qfrc, thrust)
        if air:  # the rotors' torques of the tick, the forces' added to them per substep
            for i in range(n):
                for a in range(3):
                    base[i, a] = qfrc[i, 3 + a]
    out = text.ctypes.data
    dt = air_params[DT] if air else 0.0
    for k in range(count):
        advance(mocap, ids, step)
        if _step(m, d, 1, out):
            return -(k + 1)
        if motors:
            rotor_wrench(speed, spin, inertia, alloc_t, speed, False, qvel, qfrc, thrust)
            if air:
                for i in range(n):
                    for a in range(3):
                        base[i, a] = qfrc[i, 3 + a]
        thrust_along_z(qfrc, xmat, thrust)
        if air:
            air_wrench(
                time, qpos[:, 0:3], xmat, qvel[:, 0:3], qvel[:, 3:6],
                speed if motors else command, air_params, rotor_pos, mean, gusts, state,
                noise[k], phi_t, l_t, out_t, wash, v_air, force, torque,
            )  # fmt: skip
            for i in range(n):
                for a in range(3):
                    qfrc[i, a] += force[i, a]
                    qfrc[i, 3 + a] = base[i, a] + torque[i, a]
        if _step(m, d, 2, out):
            return -(k + 1)
        time += dt  # as mj_step2 advances d.time
        if motors:
            motor_step(speed, command, params[A_UP], params[A_DOWN], params[W_MAX])
        if ncon[0]:
            return k + 1
    return count


def still_air() -> tuple[np.ndarray, ...]:
    """The aerodynamics' arrays of :func:`substeps_in_air` after the base torque, for a
    world without aerodynamics (none of them is read): the parameters, the rotors'
    positions, the wind's mean, gusts and state, a noise row (each call passes the tick's
    own noise in its place), the Dryden filter's matrices and the held downwash."""
    none = np.zeros((0, 3))
    return (
        np.zeros(AIR_PARAMS), none, np.zeros(3), np.zeros((0, 5)), np.zeros((0, 5)),
        np.zeros((0, 5)), np.zeros((5, 5)), np.zeros((5, 5)), np.zeros((5, 3)), none,
        none, none, none,
    )  # fmt: skip
