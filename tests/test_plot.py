"""Plots: every figure written, a PNG of the asked size, not blank; output folder rules."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mjswarm.cli.main import main

TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"
FIGURES = [
    "top_view.png",
    "paths_3d.png",
    "position.png",
    "attitude.png",
    "slot_error.png",
    "clearance.png",
    "inter_agent.png",
    "rotor_speed.png",
]


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "tiny.npz"
    assert main(["sim", str(TINY), "--duration", "1", "--out", str(path), "-q"]) == 0
    return path


def test_every_figure_is_a_png_of_the_asked_size(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "new" / "figs"  # created, parents too
    assert main(["plot", str(recording), "-o", str(out), "--size", "640x430", "--dpi", "80"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(out / name) for name in FIGURES]
    assert sorted(p.name for p in out.iterdir()) == sorted(FIGURES)  # no temp files left
    for name in FIGURES:
        with Image.open(out / name) as img:
            assert img.format == "PNG"
            assert img.size == (640, 430)
            pixels = np.asarray(img.convert("L"), dtype=np.float64)
        assert pixels.std() > 10.0, f"{name} looks blank"
        assert (pixels < 128).mean() > 0.005, f"{name} has almost nothing drawn"


def test_default_size_and_folder(recording: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plot", str(recording)]) == 0
    folder = recording.with_name("tiny_plots")
    assert capsys.readouterr().out.split()[0] == str(folder / "top_view.png")
    with Image.open(folder / "rotor_speed.png") as img:
        assert img.size == (1200, 800)


def test_output_that_is_a_file_is_an_error(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "figs"
    target.write_text("not a folder")
    assert main(["plot", str(recording), "-o", str(target)]) == 2
    err = capsys.readouterr().err
    assert "is not a folder" in err and str(target) in err and err.count("\n") == 1
    assert target.read_text() == "not a folder"


@pytest.mark.parametrize("size", ["640", "0x100", "640x", "axb", "20000x100"])
def test_bad_size_is_a_usage_error(recording: Path, tmp_path: Path, size: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(recording), "-o", str(tmp_path), "--size", size])
    assert exc.value.code == 2
    assert "--size" in capsys.readouterr().err
