"""Numba's ``njit`` for the kernels, or, where numba cannot be imported, a stand-in.

Numba is a dependency; without it (a broken install) each kernel raises a one-line
:class:`~mjswarm.errors.ConfigError` when called, which the command line reports as exit
code 2, instead of failing at import.
"""

from __future__ import annotations

from typing import Any

from mjswarm.errors import ConfigError

try:
    from numba import njit
except ImportError as _exc:
    _MISSING = f"numba cannot be imported ({_exc}); it is required: pip install numba"

    def njit(**_options: object) -> Any:  # type: ignore[no-redef]
        def wrap(_fn: object) -> Any:
            def missing(*_args: object) -> None:
                raise ConfigError(_MISSING)

            return missing

        return wrap


__all__ = ["njit"]
