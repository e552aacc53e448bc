"""Shared fixtures of the test suite.

The OpenGL backend must be chosen before MuJoCo is first imported, so it is
settled here, at collection time: ``MUJOCO_GL`` when the caller set it, else
whatever :func:`mjswarm.viz.video.select_gl_backend` finds (EGL, then OSMesa).
Tests that render skip through the ``renderer_available`` fixture when no
backend works, unless ``MJSWARM_REQUIRE_RENDERER=1`` (set by ``.ci/run``): then
they fail, so that a CI machine without offscreen OpenGL cannot pass by skipping.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:  # the tests run from a checkout, installed or not
    sys.path.insert(0, str(REPO))

if not os.environ.get("MUJOCO_GL"):
    from mjswarm.viz.video import RenderError, select_gl_backend

    try:
        select_gl_backend()
    except RenderError:
        pass

CliResult = tuple[int, str, str]

#: Set to 1, rendering tests fail instead of skipping when no offscreen OpenGL works.
REQUIRE_RENDERER_VAR = "MJSWARM_REQUIRE_RENDERER"


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The checkout's root folder."""
    return REPO


@pytest.fixture(scope="session")
def tiny_yaml() -> Path:
    """The three-drone, two-second fixture mission."""
    return REPO / "tests" / "data" / "tiny.yaml"


def call_cli(*argv: object) -> int:
    """``mjswarm.cli.main`` in-process; argparse's ``SystemExit`` becomes its code."""
    from mjswarm.cli.main import main

    try:
        return main([str(a) for a in argv])
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2


@pytest.fixture(scope="session")
def cli_rc() -> Callable[..., int]:
    """Run the CLI in-process, output not captured: ``cli_rc("sim", ...) -> exit code``."""
    return call_cli


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., CliResult]:
    """Run the CLI in-process: ``cli("sim", path, ...) -> (exit code, stdout, stderr)``."""
    capsys.readouterr()

    def run(*argv: object) -> CliResult:
        rc = call_cli(*argv)
        out, err = capsys.readouterr()
        return rc, out, err

    return run


@pytest.fixture(scope="session")
def renderer_available() -> None:
    """Skip the test when no offscreen OpenGL context can be made here (fail instead when
    ``MJSWARM_REQUIRE_RENDERER=1``)."""
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><geom size="1"/></worldbody></mujoco>'
        )
        renderer = mujoco.Renderer(model, 16, 16)
        renderer.update_scene(mujoco.MjData(model))
        renderer.render()
        renderer.close()
    except Exception as exc:  # any backend failure means: cannot render here
        why = f"no offscreen rendering on this machine ({' '.join(str(exc).split())})"
        if os.environ.get(REQUIRE_RENDERER_VAR) == "1":
            pytest.fail(f"{why}, and {REQUIRE_RENDERER_VAR}=1 requires it", pytrace=False)
        pytest.skip(why)


#: the files that take longest (a worker's minute or more, or many flights), handed out
#: first, in this order: pytest-xdist hands each worker a whole file at a time, in the
#: collection's order, so a long file handed out last leaves the other worker idle
LONGEST_FIRST = (
    "test_wheel.py",
    "test_guided.py",
    "test_web.py",
    "test_guided_followers.py",
    "test_sweep.py",
    "test_cli_contract.py",
    "test_leader_loss_planners.py",
    "test_examples.py",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest as found
