"""Write output files atomically: a temporary sibling, renamed on success."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from mjswarm.errors import ConfigError


def check_writable(path: str | Path) -> Path:
    """``path`` as a Path whose folder exists and is writable, else ConfigError."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{p}: is a folder, expected a file name")
    if not folder.is_dir():
        raise ConfigError(f"{p}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ConfigError(f"{p}: folder {folder} is not writable")
    return p


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    On any exception the temporary file is removed and ``path`` is untouched.
    The temporary name keeps ``path``'s suffix (encoders choose formats by it).
    """
    p = check_writable(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=f".part{p.suffix}", dir=p.parent or ".")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise
