"""Output file names: each option writes one kind of file, and its name must say which.

A name is checked before anything is loaded or simulated, so a wrong one costs nothing and
leaves nothing behind (:class:`~mjswarm.errors.ConfigError`, exit code 2). Suffixes compare
case-insensitively.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from mjswarm.errors import ConfigError
from mjswarm.io.atomic import check_writable

#: What the video encoder writes: H.264 in the container that ffmpeg picks from the suffix.
VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".mkv", ".mov")
RECORDING_SUFFIXES: tuple[str, ...] = (".npz",)
JSON_SUFFIXES: tuple[str, ...] = (".json",)
SCENE_SUFFIXES: tuple[str, ...] = (".xml",)
CSV_SUFFIXES: tuple[str, ...] = (".csv",)
#: Suffixes of files, refused as the name of a folder of figures (``plot -o``).
FILE_SUFFIXES: tuple[str, ...] = (
    ".png",
    ".jpg",
    ".jpeg",
    ".pdf",
    ".svg",
    ".npz",
    ".json",
    ".csv",
    ".xml",
    ".yaml",
    ".yml",
    *VIDEO_SUFFIXES,
)


def _listed(suffixes: Sequence[str]) -> str:
    if len(suffixes) == 1:
        return suffixes[0]
    return ", ".join(suffixes[:-1]) + " or " + suffixes[-1]


def output_file(path: str | Path, option: str, what: str, suffixes: Sequence[str]) -> Path:
    """``path`` checked as the file ``option`` writes: a writable folder, one of ``suffixes``.

    Args:
        path: the name given on the command line.
        option: the option, for the message (``"--out"``).
        what: what the file holds, for the message (``"a recording"``).
        suffixes: the accepted suffixes, lower case with the dot.

    Raises:
        ConfigError: naming the option, the file and the suffixes it may have.
    """
    p = check_writable(path)
    if p.suffix.lower() not in suffixes:
        got = f"ends in {p.suffix!r}" if p.suffix else "has no suffix"
        raise ConfigError(f"{option} {p}: {what} must end in {_listed(suffixes)} (the name {got})")
    return p


def output_folder(path: str | Path, option: str) -> Path:
    """``path`` checked as a folder to write files into (it need not exist yet).

    Raises:
        ConfigError: it is an existing file, or its name ends in a file suffix (``figs.png``).
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{p}: exists and is not a folder")
    if not p.exists() and p.suffix.lower() in FILE_SUFFIXES:
        raise ConfigError(
            f"{option} {p}: names a folder for the figures, not a {p.suffix} file "
            f"(e.g. {option} {p.with_suffix('')})"
        )
    return p


def distinct(paths: Iterable[Path], options: str) -> None:
    """Refuse two outputs that are the same file."""
    seen: set[Path] = set()
    for p in paths:
        key = p.resolve()
        if key in seen:
            raise ConfigError(f"{options} must name different files ({p} is given twice)")
        seen.add(key)
