"""MuJoCo's own C functions called from compiled kernels, without a Python call each.

The geometry query recomputes the pairs MuJoCo has no closed form for with
``mj_geomDistance``, one call per pair (at 1,000 drones about 12,000 pairs a tick, the
drones' cylinders among themselves). From Python each call costs about 0.8 us, most of it
the binding's; the C function itself about 0.1 us. :func:`geom_distance_address` finds
the function in the MuJoCo library the ``mujoco`` package has loaded, and
:func:`call_geom_distance`, a Numba intrinsic, calls it through that address from inside a
kernel: the same function on the same model and data, so the same bits as the Python
call. The address is an argument, not a constant of the compiled code, so the kernels stay
in Numba's cache across processes.

Where the library or the structs' addresses cannot be found (another platform's file
name, a binding without ``_address``), :func:`geom_distance_address` returns 0 and the
query calls ``mujoco.mj_geomDistance`` from Python.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
from typing import Any

import mujoco

__all__ = ["call_geom_distance", "geom_distance_address", "struct_address"]

#: the MuJoCo library's file in the ``mujoco`` package, by platform
_LIBRARY_PATTERNS = ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll")


@functools.lru_cache(maxsize=1)
def geom_distance_address() -> int:
    """The address of the loaded MuJoCo library's ``mj_geomDistance`` (0: not found)."""
    if not hasattr(mujoco.MjModel, "_address") or not hasattr(mujoco.MjData, "_address"):
        return 0
    here = os.path.dirname(mujoco.__file__)
    for pattern in _LIBRARY_PATTERNS:
        for path in sorted(glob.glob(os.path.join(here, pattern))):
            try:
                fn = ctypes.CDLL(path).mj_geomDistance
            except (OSError, AttributeError):
                continue
            return int(ctypes.cast(fn, ctypes.c_void_p).value or 0)
    return 0


def struct_address(obj: Any) -> int:
    """The address of an ``MjModel`` or ``MjData``'s C struct."""
    return int(obj._address)


try:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic
except ImportError:  # numba missing: the kernels that use this report it (kernels._jit)

    def call_geom_distance(*_args: object) -> float:
        raise NotImplementedError

else:

    @intrinsic
    def call_geom_distance(typingctx, fn, m, d, geom1, geom2, distmax, fromto):  # type: ignore[no-untyped-def]
        """``mj_geomDistance(m, d, geom1, geom2, distmax, fromto)`` through the function's
        address ``fn``; ``m``, ``d`` and ``fromto`` (6 doubles) are addresses, the geoms
        int32. Returns the distance (``distmax`` where it is at least that)."""
        sig = types.float64(
            types.intp, types.intp, types.intp, types.int32, types.int32, types.float64,
            types.intp,
        )  # fmt: skip

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            fn_, m_, d_, g1, g2, reach, ft = args
            void = ir.IntType(8).as_pointer()
            double = ir.DoubleType()
            fnty = ir.FunctionType(
                double, [void, void, ir.IntType(32), ir.IntType(32), double, double.as_pointer()]
            )
            target = builder.inttoptr(fn_, fnty.as_pointer())
            return builder.call(
                target,
                [builder.inttoptr(m_, void), builder.inttoptr(d_, void), g1, g2, reach,
                 builder.inttoptr(ft, double.as_pointer())],
            )  # fmt: skip

        return sig, codegen
