"""The package as a user gets it: a wheel, installed into a fresh virtual environment.

The rest of the suite imports the checkout; this test builds a wheel of it, installs the
wheel into a new virtual environment and, from a temporary folder outside the repository,
flies every committed scene and mission with that environment's ``mjswarm``: the console
script flies one, and the venv's interpreter flies them all through the script's entry point
(``mjswarm.cli.main``) in one process, which saves an interpreter start-up per scene. From
an empty folder, ``mjswarm scenes`` lists every shipped mission and one flies by name (the
wheel's own copy). A file the package reads at run time but the wheel lacks (the airframe,
a shipped mission) fails here.

To stay fast and work offline, the environment sees the system's site-packages for the heavy
dependencies (MuJoCo, NumPy, ...) and the wheel is installed with ``--no-index``. The checkout
may be installed editable in that same system site, so the test asserts that the
environment's interpreter imports its own copy of mjswarm, not the checkout. The wheel is
built with the installed setuptools when it meets the build requirement (offline), else in
pip's isolated build environment (which fetches setuptools, as ``pip install`` does).
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DURATION = 0.3  # [s] of flight per scene: enough to build, step and record every one

#: what the wheel's build needs of the checkout (the metadata reads README.md)
SOURCES = ("pyproject.toml", "README.md", "mjswarm")

#: package data the library reads at run time (and every shipped mission: _committed_scenes)
PACKAGE_DATA = ("mjswarm/py.typed", "mjswarm/vehicle/airframes/quadrotor.xml")

#: the shipped missions, in the package (the repository's scenes/ links to this folder)
MISSIONS = "mjswarm/scene/missions"


def _version(dist: str) -> tuple[int, ...]:
    try:
        text = metadata.version(dist)
    except metadata.PackageNotFoundError:
        return ()
    parts = []
    for piece in text.split(".")[:2]:
        digits = "".join(c for c in piece if c.isdigit())
        parts.append(int(digits or 0))
    return tuple(parts)


def _can_build_without_isolation() -> bool:
    """The installed setuptools meets pyproject.toml's build requirement (>= 77)."""
    return _version("setuptools") >= (77,)


def _committed_scenes() -> list[Path]:
    """The shipped ``*.xml`` and ``*.yaml`` as git tracks them (the folder without git)."""
    try:
        out = subprocess.run(
            ["git", "ls-files", MISSIONS], cwd=ROOT, capture_output=True, text=True, timeout=60
        )
        names = out.stdout.split() if out.returncode == 0 else []
    except OSError:
        names = []
    files = [ROOT / n for n in names] or list((ROOT / MISSIONS).iterdir())
    return sorted(p for p in files if p.suffix in (".xml", ".yaml") and p.parent == ROOT / MISSIONS)


def _clean_env(venv: Path) -> dict[str, str]:
    """The environment of a user of the venv: no path into the checkout."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONSAFEPATH")
    }
    env["VIRTUAL_ENV"] = str(venv)
    env["PATH"] = os.pathsep.join([str(_bin(venv)), env.get("PATH", "")])
    return env


def _bin(venv: Path) -> Path:
    return venv / ("Scripts" if os.name == "nt" else "bin")


def _check(result: subprocess.CompletedProcess[str], what: str) -> None:
    assert result.returncode == 0, (
        f"{what} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    )


def _build_wheel(tmp: Path) -> Path:
    """A wheel of the checkout, built from a copy (no build/ or egg-info in the checkout)."""
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(path, src / name)
    dist = tmp / "dist"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)]
    if _can_build_without_isolation():
        cmd.insert(4, "--no-build-isolation")
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    _check(result, " ".join(cmd))
    (built,) = dist.glob("mjswarm-*.whl")
    return built


def _install(wheel: Path, venv: Path) -> None:
    """A fresh virtual environment with the wheel installed (dependencies from the system)."""
    result = subprocess.run(
        [sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    _check(result, "python -m venv")
    python = _bin(venv) / "python"
    if sys.prefix != sys.base_prefix:
        # the tests run in a virtual environment themselves: "system" above means the base
        # interpreter's, so hand the new one this environment's packages too, after its own
        purelib = subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            timeout=60,
        ).stdout.strip()
        parent = "\n".join(site.getsitepackages())
        (Path(purelib) / "_test_parent_site.pth").write_text(parent + "\n")
    # the system's pip, run by the venv's interpreter, installs into the venv; --no-index:
    # offline, and every dependency the wheel declares must already be there
    install = [str(python), "-m", "pip", "install", "--no-index", "-q", str(wheel)]
    result = subprocess.run(
        install, capture_output=True, text=True, timeout=600, env=_clean_env(venv)
    )
    _check(result, "pip install wheel")


def _check_contents(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "mjswarm").rglob("*.py")
        if "__pycache__" not in p.parts
    }
    assert modules - names == set()
    assert set(PACKAGE_DATA) - names == set()
    missions = {p.relative_to(ROOT).as_posix() for p in _committed_scenes()}
    assert len(missions) >= 2 and missions - names == set()
    # the package and its metadata only: no tests, scenes or scripts at the top level
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"mjswarm"}
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "mjswarm = mjswarm.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def _check_imports_its_own_copy(venv: Path, cwd: Path) -> None:
    code = (
        "import json, mjswarm\n"
        "from mjswarm.vehicle.airframe import AIRFRAME_XML\n"
        "print(json.dumps({'file': mjswarm.__file__, 'airframe': str(AIRFRAME_XML),"
        " 'airframe_exists': AIRFRAME_XML.is_file(), 'version': mjswarm.__version__}))\n"
    )
    result = subprocess.run(
        [str(_bin(venv) / "python"), "-c", code],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env=_clean_env(venv),
    )
    _check(result, "import mjswarm in the venv")
    seen = json.loads(result.stdout.strip().splitlines()[-1])
    where = Path(seen["file"]).resolve()
    assert where.is_relative_to(venv.resolve()), f"imported {where}, not the venv's copy"
    assert not where.is_relative_to(ROOT)
    assert Path(seen["airframe"]).resolve().is_relative_to(venv.resolve())
    assert seen["airframe_exists"] is True
    import mjswarm

    assert seen["version"] == mjswarm.__version__


#: Flies each scene named on its command line with the venv's ``mjswarm.cli.main`` (the
#: console script's entry point), in one interpreter; prints one JSON line per scene.
FLY_ALL = """
import contextlib, io, json, sys
from mjswarm.cli import main
for name in sys.argv[2:]:
    err, crash = io.StringIO(), ""
    with contextlib.redirect_stderr(err):
        try:
            rc = main(["sim", name, "--duration", sys.argv[1], "--metrics", name + ".json"])
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 2
        except Exception as exc:
            rc, crash = 1, f"{type(exc).__name__}: {exc}"
    row = {"scene": name, "rc": rc, "stderr": (err.getvalue() + crash).strip()}
    print(json.dumps(row), flush=True)
"""


def _check_flown(work: Path, name: str, rc: int, stderr: str) -> str | None:
    """Why the run of ``name`` (exit code ``rc``) did not fly DURATION seconds, or None."""
    metrics = work / f"{name}.json"
    if rc != 0 or not metrics.is_file():
        return f"{name}: exit {rc}: {stderr}"
    flown = json.loads(metrics.read_text())["duration"]
    if abs(flown - DURATION) > 1e-6:
        return f"{name}: flew {flown} s, asked {DURATION} s"
    return None


def _check_flies_every_scene(venv: Path, work: Path) -> None:
    """The console script flies one scene; the venv's interpreter, through the same entry
    point in one process, flies every scene (one start-up instead of one per scene)."""
    scenes = _committed_scenes()
    assert len(scenes) >= 2 and {p.suffix for p in scenes} == {".xml", ".yaml"}
    for scene in scenes:
        shutil.copy2(scene, work / scene.name)  # the user's own copy, not the checkout's
    script = _bin(venv) / "mjswarm"
    assert script.is_file()
    failures: list[str | None] = []
    first = scenes[-1].name  # the last in name order: a small mission
    result = subprocess.run(
        [str(script), "sim", first, "--duration", str(DURATION), "--metrics", f"{first}.json"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
        env=_clean_env(venv),
    )
    failures.append(_check_flown(work, first, result.returncode, result.stderr.strip()))
    # a fresh install: its kernels compile in this first run, and the command line says so
    from mjswarm.cli.logs import COMPILING

    assert result.stderr.count(COMPILING) == 1, result.stderr
    (work / f"{first}.json").unlink(missing_ok=True)  # flown again below
    names = [scene.name for scene in scenes]
    # the console script above compiled the kernels into the installed copy's cache; the
    # rest fly on it
    result = subprocess.run(
        [str(_bin(venv) / "python"), "-c", FLY_ALL, str(DURATION), *names],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=900,
        env=_clean_env(venv),
    )
    rows = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    assert result.returncode == 0 and [r["scene"] for r in rows] == names, (
        f"flying every scene failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    )
    failures += [_check_flown(work, r["scene"], r["rc"], r["stderr"]) for r in rows]
    problems = [f for f in failures if f is not None]
    assert not problems, "\n".join(problems)


def _check_flies_by_name(venv: Path, work: Path) -> None:
    """From a folder without scene files: ``mjswarm scenes`` lists every shipped mission, and
    ``mjswarm sim NAME`` flies the wheel's copy of one."""
    script, env = str(_bin(venv) / "mjswarm"), _clean_env(venv)
    listed = subprocess.run(
        [script, "scenes"], cwd=work, capture_output=True, text=True, timeout=120, env=env
    )
    _check(listed, "mjswarm scenes")
    shipped = sorted({p.stem for p in _committed_scenes()})
    assert [line.split()[0] for line in listed.stdout.splitlines()] == shipped
    name = "step_response"  # one drone: the smallest
    assert name in shipped
    out = work / "run.npz"
    cmd = [script, "sim", name, "--duration", str(DURATION), "--metrics", f"{name}.json"]
    result = subprocess.run(
        [*cmd, "--out", str(out)], cwd=work, capture_output=True, text=True, timeout=300, env=env
    )
    assert _check_flown(work, name, result.returncode, result.stderr.strip()) is None
    import numpy as np

    with np.load(out) as rec:  # flown from the wheel's copy of the scene
        source = Path(json.loads(str(rec["meta"]))["scene"])
    assert source.name == f"{name}.xml" and source.resolve().is_relative_to(venv.resolve())
    unknown = subprocess.run(
        [script, "sim", "no_such_mission"], cwd=work, capture_output=True, text=True, env=env
    )
    assert unknown.returncode == 2 and len(unknown.stderr.strip().splitlines()) == 1
    assert all(n in unknown.stderr for n in shipped)


def test_a_wheel_in_a_fresh_venv_imports_its_own_copy_and_flies_every_scene(
    tmp_path: Path,
) -> None:
    # one test, so that parallel workers never build the wheel twice
    wheel = _build_wheel(tmp_path)
    _check_contents(wheel)
    venv = tmp_path / "venv"
    _install(wheel, venv)
    work = tmp_path / "work"
    work.mkdir()
    assert not work.resolve().is_relative_to(ROOT), "the flights must run outside the checkout"
    _check_imports_its_own_copy(venv, work)
    _check_flies_every_scene(venv, work)
    empty = tmp_path / "elsewhere"
    empty.mkdir()
    _check_flies_by_name(venv, empty)
