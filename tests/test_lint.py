"""Lint, format and type checks run with the tests, so CI runs them beside pytest.

Each tool runs through the test interpreter (``python -m ruff``, ``python -m mypy``):
both are in the ``test`` extra, so a missing tool is a failure, never a skip.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


def test_ruff_lint() -> None:
    lint = _run("ruff", "check", ".")
    assert lint.returncode == 0, lint.stdout + lint.stderr


def test_ruff_format() -> None:
    fmt = _run("ruff", "format", "--check", ".")
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr


def test_mypy() -> None:
    # the examples too: they are the code newcomers copy
    result = _run("mypy", "mjswarm", "examples")
    assert result.returncode == 0, result.stdout + result.stderr
