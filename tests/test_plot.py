"""Plots: every figure written at the asked size; what each draws (references, zoom, legends)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import mjswarm
from mjswarm.cli.main import main
from mjswarm.io.record import Recording, load_recording
from mjswarm.viz.plot import (
    PlotData,
    attitude,
    clearance,
    inter_agent,
    position,
    rotor_speed,
    top_view,
)

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "tests" / "data" / "tiny.yaml"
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


# ------------------------------------------------------- what the figures draw
def _figure(draw, data):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 8), dpi=50, layout="constrained")
    FigureCanvasAgg(fig)
    draw(fig, data)
    return fig


def _lines(ax, gid: str | None = None) -> list:
    return [ln for ln in ax.get_lines() if gid is None or ln.get_gid() == gid]


def _legend(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend is not None else []


def _data(rec: Recording, w_max: float | None = 711.3) -> PlotData:
    return PlotData(rec, shapes=None, w_max=w_max)


@pytest.fixture(scope="module")
def loaded(recording: Path) -> Recording:
    return load_recording(recording)


@pytest.fixture(scope="module")
def step_run() -> Recording:
    # the step-response scene's first 1.5 s: its x reference steps by 1 m at t = 1 s
    scene = mjswarm.load_scene(ROOT / "scenes" / "step_response.xml")
    rec = mjswarm.Recorder.for_scene(scene, duration=1.5)
    mjswarm.Simulation(scene).run(1.5, [rec])
    return rec.recording()


def test_position_draws_the_commanded_step_of_the_step_response_scene(step_run) -> None:
    fig = _figure(position, _data(step_run))
    x_axis = fig.axes[0]
    (ref,) = _lines(x_axis, "reference")
    t, x = ref.get_xdata(), ref.get_ydata()
    np.testing.assert_array_equal(x, step_run["ref_pos"][:, 0, 0])
    # the row at t = 1.00 s holds the step commanded there; the row before it does not
    k = int(np.argmin(np.abs(t - 1.0)))
    assert t[k] == pytest.approx(1.0) and x[k] == pytest.approx(1.0) and x[k - 1] == 0.0
    assert np.isnan(x[-1])  # the final state has no reference after it
    # the flown x lags the step (it starts moving only after it)
    (flown,) = [ln for ln in _lines(x_axis) if ln.get_gid() is None]
    assert abs(flown.get_ydata()[k]) < 1e-6
    assert {"reference (ref_pos)", "flown", "drone0 (leader)"} <= set(_legend(x_axis))


def test_position_and_attitude_draw_one_reference_per_drone_and_axis(loaded) -> None:
    data = _data(loaded)
    for draw in (position, attitude):
        fig = _figure(draw, data)
        assert len(fig.axes) == 3
        for ax in fig.axes:
            assert len(_lines(ax, "reference")) == loaded.n
            assert len(_lines(ax)) == 2 * loaded.n
    # no references recorded at all: nothing dashed to draw, and no legend entry for it
    arrays = dict(loaded.arrays, ref_pos=np.full_like(loaded["ref_pos"], np.nan))
    fig = _figure(position, _data(Recording(arrays=arrays, meta=loaded.meta)))
    assert _lines(fig.axes[0], "reference") == []
    assert "flown" not in _legend(fig.axes[0])


def test_attitude_reference_is_the_tilt_the_reference_acceleration_asks_for(loaded) -> None:
    # 1 m/s^2 forward at heading 30 deg: pitch atan(1 / 9.81) = 5.82 deg, roll 0, yaw 30 deg
    t, n = loaded["time"].shape[0], loaded.n
    yaw = np.radians(30.0)
    acc = np.zeros((t, n, 3))
    acc[..., 0], acc[..., 1] = np.cos(yaw), np.sin(yaw)
    arrays = dict(loaded.arrays, ref_acc=acc, ref_yaw=np.full((t, n), yaw))
    fig = _figure(attitude, _data(Recording(arrays=arrays, meta=loaded.meta)))
    roll, pitch, heading = (_lines(ax, "reference")[1].get_ydata() for ax in fig.axes)
    np.testing.assert_allclose(roll, 0.0, atol=1e-9)
    np.testing.assert_allclose(pitch, np.degrees(np.arctan2(1.0, 9.81)), atol=1e-9)
    np.testing.assert_allclose(heading, 30.0, atol=1e-9)


def test_rotor_speeds_start_at_the_first_command_and_are_held(loaded) -> None:
    fig = _figure(rotor_speed, _data(loaded))
    for r, ax in enumerate(fig.axes):
        drones = [ln for ln in _lines(ax) if ln.get_label().startswith("drone")]
        assert len(drones) == loaded.n
        for i, ln in enumerate(drones):
            assert ln.get_drawstyle() == "steps-post"
            y = ln.get_ydata()
            # the t = 0 sample is the first tick's command, not a zero before it
            assert y[0] == loaded["rotor_speed"][0, i, r] > 100.0
    assert {"0 rad/s", "w_max = 711.3 rad/s"} <= set(_legend(fig.axes[0]))


def _with_clearance(loaded: Recording, low: float) -> Recording:
    # one sphere of radius 1 on drone 0's path so that its clearance dips to ``low``; the
    # others are far (tens of metres) from it. Its recorded exact clearance, as the recorder
    # writes it for a sphere: |p - c| - 1 - drone radius, inf beyond the 8.3 m range
    t = loaded["time"].shape[0]
    r_drone = float(loaded["drone_radius"])
    centre = loaded["pos"][:, 0].copy()
    centre[:, 1] += np.linspace(30.0, 1.0 + r_drone + low, t)
    clear = np.linalg.norm(loaded["pos"] - centre[:, None], axis=-1) - 1.0 - r_drone
    arrays = dict(
        loaded.arrays,
        obstacle_pos=centre[:, None],
        obstacle_vel=np.zeros((t, 1, 3)),
        obstacle_radius=np.array([1.0]),
        clearance=np.where(clear < 8.3, clear, np.inf),
    )
    return Recording(arrays=arrays, meta=dict(loaded.meta, clearance_range=8.3))


def test_clearance_zooms_on_the_metres_that_matter(loaded) -> None:
    rec = _with_clearance(loaded, 0.7)
    fig = _figure(clearance, _data(rec))
    overview, main = fig.axes
    lo, hi = main.get_ylim()
    assert hi == pytest.approx(3.0) and -0.5 < lo < 0.0  # 0 to 3 m, and just below contact
    assert 7.0 < overview.get_ylim()[1] < 10.0  # the whole range measured, above
    drones = [ln for ln in _lines(main) if ln.get_label().startswith("drone")]
    assert len(drones) == loaded.n
    (marker,) = [ln for ln in _lines(main) if ln.get_marker() == "v"]
    assert marker.get_ydata()[0] == pytest.approx(0.7, abs=1e-9)
    assert {"0 (contact)", "minimum 0.70 m", "gaps: nothing within 8.3 m"} <= set(_legend(main))
    # farther than the range: a gap in the line (NaN), not a number
    y = drones[0].get_ydata()
    far = ~np.isfinite(rec["clearance"][:, 0])
    assert far.any() and np.isnan(y[far]).all() and np.isfinite(y[~far]).all()
    # an overlap is kept in view
    fig = _figure(clearance, _data(_with_clearance(loaded, -0.6)))
    assert fig.axes[1].get_ylim()[0] < -0.6


def test_clearance_of_an_older_file_is_measured_on_the_exact_shapes(loaded) -> None:
    from mjswarm.io.metrics import evaluate_clearance
    from mjswarm.io.record import OPTIONAL

    # a file of mjswarm 0.2.0 (no clearance column) of tiny.yaml, which has a box: the
    # figure draws the clearance recomputed from scene_xml, which is the recorded one
    old = Recording(
        arrays={k: v for k, v in loaded.arrays.items() if k not in OPTIONAL}, meta=loaded.meta
    )
    exact = evaluate_clearance(old).obstacle
    fig = _figure(clearance, _data(old))
    drones = [ln for ln in _lines(fig.axes[1]) if ln.get_label().startswith("drone")]
    for i, ln in enumerate(drones):
        np.testing.assert_allclose(ln.get_ydata(), exact[:, i], atol=1e-9)
        seen = np.isfinite(loaded["clearance"][:, i])
        np.testing.assert_allclose(exact[seen, i], loaded["clearance"][seen, i], atol=1e-6)


def test_inter_agent_minimum_lies_under_the_drones_curves(loaded) -> None:
    fig = _figure(inter_agent, _data(loaded))
    (ax,) = fig.axes
    (band,) = _lines(ax, "minimum")
    drones = [ln for ln in _lines(ax) if ln.get_label().startswith("drone")]
    assert len(drones) == loaded.n
    assert all(band.get_zorder() < ln.get_zorder() for ln in drones)
    curves = np.stack([ln.get_ydata() for ln in drones], axis=1)
    np.testing.assert_allclose(band.get_ydata(), curves.min(axis=1))
    assert {"swarm minimum", "2 x drone radius (0.70 m)"} <= set(_legend(ax))


def test_top_view_legend_explains_markers_and_obstacles(loaded) -> None:
    fig = _figure(top_view, _data(loaded))
    labels = set(_legend(fig.axes[0]))
    # tiny.yaml: one moving sphere, one static box, a target, three drones
    assert {
        "start",
        "end",
        "obstacle",
        "moving obstacle, end",
        "its start",
        "swept by it",
    } <= labels
    assert {"target", "drone0 (leader)", "drone1", "drone2"} <= labels
