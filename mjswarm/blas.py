"""NumPy's and SciPy's BLAS held at one thread where a result must not depend on the count.

OpenBLAS splits a factorisation or a large product among its threads, and another split
rounds the last digits differently: the MPC's gains solved in a process whose BLAS has two
threads (NumPy imported first, the default) are not those of a process with one (the
``mjswarm`` command sets ``OMP_NUM_THREADS=1`` before NumPy loads), and a recording flown
from Python would not fly again bit for bit from the command line. The gains are therefore
solved under :func:`one_thread`, and a serial sweep holds its runs there.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

__all__ = ["limit_threads", "one_thread"]

#: (get, set) thread-count functions of the OpenBLAS builds NumPy and SciPy ship.
OPENBLAS_SYMBOLS = (
    ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
    ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
    ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
    ("openblas_get_num_threads", "openblas_set_num_threads"),
)

#: library path -> its (get, set) functions, or None where it has none
_FOUND: dict[str, tuple[Callable[[], int], Callable[[int], Any]] | None] = {}


def _libraries() -> list[tuple[Callable[[], int], Callable[[int], Any]]]:
    """The thread-count functions of every OpenBLAS loaded in this process (Linux)."""
    try:
        maps = Path("/proc/self/maps").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return []
    paths = sorted(
        {ln.split(maxsplit=5)[-1] for ln in maps.splitlines() if "openblas" in ln.lower()}
    )
    out = []
    for path in paths:
        if path not in _FOUND:
            _FOUND[path] = _functions(path)
        found = _FOUND[path]
        if found is not None:
            out.append(found)
    return out


def _functions(path: str) -> tuple[Callable[[], int], Callable[[int], Any]] | None:
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return None
    for get_name, set_name in OPENBLAS_SYMBOLS:
        get, put = getattr(lib, get_name, None), getattr(lib, set_name, None)
        if get is not None and put is not None:
            get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
            return get, put
    return None


def limit_threads(n: int) -> list[tuple[Callable[[int], Any], int]]:
    """Set every OpenBLAS loaded in this process to ``n`` threads.

    Returns ``(set_threads, previous)`` pairs to restore them. Finds the libraries in
    ``/proc/self/maps`` (Linux); elsewhere, or for another BLAS, it changes nothing
    and the ``*_NUM_THREADS`` variables are what counts.
    """
    restore = []
    for get, put in _libraries():
        old = int(get())
        if old != n:
            put(n)
            restore.append((put, old))
    return restore


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """Every loaded OpenBLAS at one thread within, as it was after."""
    restore = limit_threads(1)
    try:
        yield
    finally:
        for put, old in restore:
            put(old)
