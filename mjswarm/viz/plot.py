"""Plot a recorded run to PNG files: paths, attitude, slot errors, clearances and rotor speeds.

Headless (matplotlib's Agg canvas, no pyplot state), from the ``.npz`` alone: the scene is
rebuilt from the recording's ``scene_xml`` for the obstacles' shapes and the rotor limit. The
figures, each ``size`` pixels at ``dpi`` (:func:`plot_recording`; the command is ``mjswarm plot``):

``top_view.png``
    paths seen from above; obstacles at their sizes (moving ones as the band they swept, with
    their start and end outlines); start and end formations (markers joined as a polygon);
    the mission's expected end positions where it has them; the target's path.
``paths_3d.png``
    the same paths in 3-D.
``position.png``, ``attitude.png``
    x, y, z and roll, pitch, yaw against time, one solid line per drone, with the recorded
    reference dashed in the drone's colour (position: ``ref_pos``, so the step-response scene
    shows its commanded steps; yaw: ``ref_yaw``; roll and pitch: the tilt that ``ref_acc``
    asks for at that yaw).
``slot_error.png``
    distance of each follower to its formation slot, with the 0.5 m re-form tolerance.
``clearance.png``
    each drone's exact clearance to the nearest obstacle surface (from its collision
    geometry, as the metrics measure it: :func:`mjswarm.io.metrics.clearances`), with the
    zero line and the minimum marked (only with obstacles): the main panel is cut to the
    0-3 m that decide safety (lower if a drone overlapped), a small panel above shows the
    full range. Where nothing was within the recorded query range the line has a gap.
``inter_agent.png``
    each drone's distance to its nearest neighbour, the swarm minimum as a grey band
    under them, and the 2 x drone radius line (only with two drones or more).
``rotor_speed.png``
    the four rotor speeds of every drone as held over each control period (steps), with
    the 0 and w_max limits.
``network_graph.png``
    (with the network's record, ``net_*``) the drones from above at the sample where the
    delivering graph's lambda_2 was lowest (its first, if several), each link of the run
    drawn from sender to receiver coloured by its delivery ratio over the run, dashed
    where it delivered nothing in that window; drones out of the swarm hollow.
``network.png``
    (the same) lambda_2 of the delivering graph against time, and the median and largest
    message age on the links in force at each sample.

The leader is drawn in red, followers in the same colours as the video overlay. The output
folder is created if missing; each file is written atomically.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError

DEFAULT_SIZE = (1200, 800)


log = logging.getLogger(__name__)


def plot_recording(
    recording: str | Path,
    folder: str | Path,
    *,
    size: tuple[int, int] = DEFAULT_SIZE,
    dpi: int = 100,
) -> list[Path]:
    """Write every figure of ``recording`` into ``folder`` (created if missing); their paths.

    Args:
        recording: a run recorded with :class:`~mjswarm.io.record.Recorder` (``.npz``).
        folder: where the PNG files go.
        size: ``(width, height)`` of each figure [px].
        dpi: dots per inch.

    Raises:
        ConfigError: ``folder`` exists and is not a folder, or cannot be created.
        RecordingError, SceneError: the recording is missing, unreadable or inconsistent
            (checked before the folder is created).
    """
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a folder")
    data = PlotData.load(recording)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create the folder ({exc.strerror})") from None
    written = plot_all(data, out, size=size, dpi=dpi)
    log.info("wrote %d figures of %s into %s", len(written), recording, out)
    return written


# ------------------------------------------------------------------- data
class PlotData:
    """What the figures need from a recording, with the scene's obstacle shapes and w_max.

    Attributes:
        rec: the :class:`~mjswarm.io.record.Recording`.
        time: ``(T,)`` [s]; pos ``(T, N, 3)`` [m]; the other arrays as recorded.
        names: drone names; leader: the leader's index; colors ``(N, 4)``.
        shapes: per obstacle its outline from above, ``(K, 2)`` [m] about its centre, from
            the mission's shapes (``None``: circles of the recorded radius).
        w_max: rotor speed limit [rad/s] (``None`` when the scene has no airframe numbers).
    """

    def __init__(self, rec: Any, *, shapes: list[np.ndarray] | None, w_max: float | None) -> None:
        from mjswarm.viz.overlay import drone_colors

        self.rec = rec
        a = rec.arrays
        self.time = np.asarray(a["time"], dtype=np.float64)
        self.pos = np.asarray(a["pos"], dtype=np.float64)
        self.n = self.pos.shape[1]
        meta = rec.meta
        self.names = list(meta.get("drone_names") or [f"drone{i}" for i in range(self.n)])
        self.leader = int(meta.get("leader_index", 0))
        self.colors = drone_colors(self.n, self.leader)
        self.shapes = shapes
        self.w_max = w_max

    @classmethod
    def load(cls, path: str | Path) -> PlotData:
        """Read a recording and rebuild its scene (RecordingError/SceneError on bad input)."""
        from mjswarm.errors import MjswarmError
        from mjswarm.io.record import load_recording
        from mjswarm.vehicle.airframe import Airframe
        from mjswarm.viz.replay import rebuild_scene

        rec = load_recording(path)
        model, mission = rebuild_scene(rec, path)
        names = list(rec.meta.get("obstacle_names") or [])
        by_name = {o.name: o for o in mission.obstacles}
        shapes: list[np.ndarray] | None = None
        if names and all(n in by_name for n in names):
            shapes = [by_name[n].outline() for n in names]  # as turned
        drones = rec.meta.get("drone_names") or ["drone0"]
        try:
            w_max: float | None = Airframe.from_model(model, prefix=f"{drones[0]}/").max_rotor_speed
        except MjswarmError:
            w_max = None
        return cls(rec, shapes=shapes, w_max=w_max)

    @property
    def followers(self) -> list[int]:
        """Indices of the followers."""
        return [i for i in range(self.n) if i != self.leader]

    def label(self, i: int) -> str:
        """Legend text of drone ``i``."""
        return f"{self.names[i]} (leader)" if i == self.leader else self.names[i]


# ---------------------------------------------------------------- figures
def plot_all(data: PlotData, folder: Path, *, size: tuple[int, int], dpi: int) -> list[Path]:
    """Write every figure that applies to ``data`` into ``folder``; returns the paths."""
    figures: list[tuple[str, Callable[[Any, PlotData], None]]] = [
        ("top_view.png", top_view),
        ("paths_3d.png", paths_3d),
        ("position.png", position),
        ("attitude.png", attitude),
    ]
    if data.followers:
        figures.append(("slot_error.png", slot_error))
    if data.rec["obstacle_pos"].shape[1]:
        figures.append(("clearance.png", clearance))
    if data.n > 1:
        figures.append(("inter_agent.png", inter_agent))
    figures.append(("rotor_speed.png", rotor_speed))
    if "net_time" in data.rec.arrays and data.rec["net_time"].shape[0]:
        figures += [("network_graph.png", network_graph), ("network.png", network_series)]
    written = []
    for name, draw in figures:
        path = folder / name
        _save(draw, data, path, size=size, dpi=dpi)
        written.append(path)
    return written


def _save(
    draw: Callable[[Any, PlotData], None],
    data: PlotData,
    path: Path,
    *,
    size: tuple[int, int],
    dpi: int,
) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from mjswarm.io.atomic import atomic_path

    w, h = size
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    draw(fig, data)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)


def _rgb(data: PlotData, i: int) -> tuple[float, float, float]:
    c = data.colors[i]
    return float(c[0]), float(c[1]), float(c[2])


def _formation_polygon(points: np.ndarray) -> np.ndarray:
    """``points`` ``(N, 2)`` ordered by angle around their centroid and closed, ``(N + 1, 2)``."""
    c = points.mean(axis=0)
    order = np.argsort(np.arctan2(points[:, 1] - c[1], points[:, 0] - c[0]))
    ring = points[order]
    return np.vstack([ring, ring[:1]])


def top_view(fig: Any, data: PlotData) -> None:
    """Paths from above with obstacles, formations, expected end positions and target."""
    from matplotlib.patches import Polygon

    from mjswarm.world.shapes import circle

    ax = fig.add_subplot()
    a = data.rec.arrays
    pos = data.pos
    obs = np.asarray(a["obstacle_pos"])
    radius = np.asarray(a["obstacle_radius"])
    target = np.asarray(a["target_pos"])
    expected = data.rec.meta.get("expected_final_pos")

    # limits first (equal aspect), so that swept bands can be drawn at their true width
    pts = [pos.reshape(-1, 3)[:, :2]]
    if obs.shape[1]:
        lo = (obs[:, :, :2] - radius[None, :, None]).reshape(-1, 2)
        hi = (obs[:, :, :2] + radius[None, :, None]).reshape(-1, 2)
        pts += [lo, hi]
    finite = np.all(np.isfinite(target), axis=1)
    if finite.any():
        pts.append(target[finite, :2])
    if expected is not None:
        pts.append(np.asarray(expected, dtype=np.float64)[:, :2])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.05 * max(float(np.max(hi - lo)), 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_autoscale_on(False)
    fig.canvas.draw()  # fixes the layout, hence the data-to-pixel scale
    x0, _ = ax.transData.transform((0.0, 0.0))
    x1, _ = ax.transData.transform((1.0, 0.0))
    points_per_metre = abs(x1 - x0) * 72.0 / fig.dpi

    static_face, moving_face = (0.55, 0.57, 0.6), (0.85, 0.45, 0.2)
    for j in range(obs.shape[1]):
        track = obs[:, j, :2]
        moving = bool(np.ptp(track, axis=0).max() > 1e-6)
        outline = data.shapes[j] if data.shapes else circle(float(radius[j]))
        face = moving_face if moving else static_face
        if moving:
            ax.plot(
                track[:, 0],
                track[:, 1],
                color=face,
                alpha=0.25,
                linewidth=2.0 * radius[j] * points_per_metre,
                solid_capstyle="round",
                zorder=1,
            )
            ax.plot(track[:, 0], track[:, 1], color=face, linewidth=0.8, linestyle=":", zorder=2)
        ends = [(track[0], "start"), (track[-1], "end")] if moving else [(track[0], "")]
        for centre, when in ends:
            filled = not moving or when == "end"
            style: dict[str, Any] = {
                "facecolor": face if filled else "none",
                "edgecolor": face,
                "alpha": 0.8 if filled else 0.9,
                "linewidth": 1.2,
                "zorder": 2,
                "linestyle": "--" if when == "start" else "-",
            }
            ax.add_patch(Polygon(centre + outline, closed=True, **style))

    if finite.any():
        tp = target[finite]
        if np.ptp(tp[:, :2], axis=0).max() > 1e-6:
            ax.plot(
                tp[:, 0],
                tp[:, 1],
                color="green",
                linewidth=1.5,
                linestyle="--",
                label="target path",
            )
        ax.plot(
            tp[-1, 0],
            tp[-1, 1],
            marker="*",
            markersize=16,
            color="green",
            linestyle="none",
            label="target",
            zorder=5,
        )

    for i in range(data.n):
        ax.plot(
            pos[:, i, 0],
            pos[:, i, 1],
            color=_rgb(data, i),
            linewidth=2.0 if i == data.leader else 1.3,
            label=data.label(i),
            zorder=3,
        )
    if data.n > 2:
        for row, dash, name in ((0, "--", "start formation"), (-1, "-", "end formation")):
            ring = _formation_polygon(pos[row, :, :2])
            ax.plot(
                ring[:, 0],
                ring[:, 1],
                color="black",
                linestyle=dash,
                linewidth=0.9,
                label=name,
                zorder=4,
            )
    ax.scatter(
        pos[0, :, 0],
        pos[0, :, 1],
        c=data.colors[:, :3],
        marker="o",
        s=36,
        edgecolors="black",
        zorder=5,
    )
    ax.scatter(
        pos[-1, :, 0],
        pos[-1, :, 1],
        c=data.colors[:, :3],
        marker="s",
        s=40,
        edgecolors="black",
        zorder=5,
    )
    if expected is not None:
        e = np.asarray(expected, dtype=np.float64)
        ax.scatter(
            e[:, 0], e[:, 1], marker="x", s=60, color="black", label="expected end", zorder=6
        )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{data.rec.meta.get('mission', '')}: top view")
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    handles += _marker_keys()
    if obs.shape[1]:
        handles += _obstacle_keys(obs, static_face, moving_face)
    ax.legend(handles=handles, loc="best", fontsize="small", ncols=2)


def _marker_keys() -> list[Any]:
    """Legend entries of the start and end markers."""
    from matplotlib.lines import Line2D

    common: dict[str, Any] = {"linestyle": "none", "markerfacecolor": "0.8", "color": "black"}
    return [
        Line2D([], [], marker="o", markersize=6, label="start", **common),
        Line2D([], [], marker="s", markersize=6, label="end", **common),
    ]


def _obstacle_keys(obs: np.ndarray, static_face: Any, moving_face: Any) -> list[Any]:
    """Legend entries of the obstacles' static and moving styles (those present)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    moving = np.ptp(obs[:, :, :2], axis=0).max(axis=1) > 1e-6
    keys: list[Any] = []
    if (~moving).any():
        keys.append(Patch(facecolor=static_face, edgecolor=static_face, label="obstacle"))
    if moving.any():
        keys += [
            Patch(facecolor=moving_face, edgecolor=moving_face, label="moving obstacle, end"),
            Patch(facecolor="none", edgecolor=moving_face, linestyle="--", label="its start"),
            Line2D([], [], color=moving_face, alpha=0.25, linewidth=8, label="swept by it"),
        ]
    return keys


def paths_3d(fig: Any, data: PlotData) -> None:
    """3-D paths with start/end markers, obstacle tracks and the target."""
    ax = fig.add_subplot(projection="3d")
    a = data.rec.arrays
    pos = data.pos
    obs = np.asarray(a["obstacle_pos"])
    for j in range(obs.shape[1]):
        ax.plot(
            obs[:, j, 0],
            obs[:, j, 1],
            obs[:, j, 2],
            color="0.5",
            linewidth=0.8,
            alpha=0.6,
            label="obstacle centres (dot: end)" if j == 0 else None,
        )
        ax.scatter(*obs[-1, j], color="0.5", s=20, alpha=0.6)
    for i in range(data.n):
        c = _rgb(data, i)
        ax.plot(
            pos[:, i, 0],
            pos[:, i, 1],
            pos[:, i, 2],
            color=c,
            label=data.label(i),
            linewidth=2.0 if i == data.leader else 1.2,
        )
        ax.scatter(*pos[0, i], color=c, marker="o", s=20)
        ax.scatter(*pos[-1, i], color=c, marker="s", s=20)
    target = np.asarray(a["target_pos"])
    finite = np.all(np.isfinite(target), axis=1)
    if finite.any():
        tp = target[finite]
        if np.ptp(tp, axis=0).max() > 1e-6:
            ax.plot(
                tp[:, 0], tp[:, 1], tp[:, 2], color="green", linestyle="--", label="target path"
            )
        ax.scatter(*tp[-1], color="green", marker="*", s=120, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("paths")
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + _marker_keys(), loc="upper left", fontsize="small")


def _per_drone(
    fig: Any,
    data: PlotData,
    values: np.ndarray,
    labels: list[str],
    title: str,
    drones: list[int] | None = None,
    *,
    refs: np.ndarray | None = None,
    ref_label: str = "reference",
    axes: list[Any] | None = None,
    drawstyle: str = "default",
    keys: list[Any] | None = None,
) -> list[Any]:
    """One subplot per column of ``values`` ``(T, N, K)``, one solid line per drone.

    ``refs`` (same shape) are drawn dashed in each drone's colour, above the flown line (the
    gaps of the dashes keep it visible). The legend names the drones by colour, then each
    line style (``ref_label`` for the dashes, and the extra ``keys``).
    """
    from matplotlib.lines import Line2D

    k = values.shape[2]
    if axes is None:
        axes = list(fig.subplots(k, 1, sharex=True, squeeze=False)[:, 0])
    which = drones if drones is not None else list(range(data.n))
    for col, ax in enumerate(axes):
        for i in which:
            ax.plot(
                data.time,
                values[:, i, col],
                color=_rgb(data, i),
                label=data.label(i),
                linewidth=1.6 if i == data.leader else 1.1,
                drawstyle=drawstyle,
            )
            if refs is not None:
                ax.plot(
                    data.time,
                    refs[:, i, col],
                    color=_rgb(data, i),
                    linestyle=(0, (4, 3)),
                    linewidth=1.0,
                    zorder=3,
                    gid="reference",
                )
        ax.set_ylabel(labels[col])
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    handles = [
        Line2D([], [], color=_rgb(data, i), linewidth=1.6 if i == data.leader else 1.1,
               label=data.label(i))
        for i in which
    ]  # fmt: skip
    if refs is not None:
        handles.append(Line2D([], [], color="black", linewidth=1.1, label="flown"))
        handles.append(
            Line2D([], [], color="black", linestyle=(0, (4, 3)), linewidth=1.0, label=ref_label)
        )
    handles += keys or []
    axes[0].legend(handles=handles, loc="best", fontsize="small", ncols=min(len(handles), 4))
    return list(axes)


def _reference(data: PlotData, key: str) -> np.ndarray | None:
    """The recorded reference ``key``, or None when no row has one (nothing to draw)."""
    ref = np.asarray(data.rec[key], dtype=np.float64)
    return ref if np.isfinite(ref).any() else None


def position(fig: Any, data: PlotData) -> None:
    """x, y and z of every drone against time, with the recorded position reference."""
    _per_drone(
        fig,
        data,
        data.pos,
        ["x [m]", "y [m]", "z [m]"],
        "position",
        refs=_reference(data, "ref_pos"),
        ref_label="reference (ref_pos)",
    )


def attitude(fig: Any, data: PlotData) -> None:
    """Roll, pitch and (unwrapped) yaw of every drone against time."""
    from mjswarm.rotations import quat_to_euler

    euler = quat_to_euler(np.asarray(data.rec["quat"]))
    euler[..., 2] = np.unwrap(euler[..., 2], axis=0)
    _per_drone(
        fig,
        data,
        np.rad2deg(euler),
        ["roll [deg]", "pitch [deg]", "yaw [deg]"],
        "attitude (Z-Y-X)",
        refs=attitude_reference(data, euler[..., 2]),
        ref_label="reference (yaw: ref_yaw; roll, pitch: the tilt ref_acc asks for)",
    )


def attitude_reference(data: PlotData, yaw: np.ndarray) -> np.ndarray | None:
    """``(T, N, 3)`` reference roll, pitch and yaw [deg], yaw on the same turn as ``yaw`` [rad].

    Roll and pitch are the feed-forward tilt of the reference acceleration at the reference
    yaw (what the metrics' attitude settling compares with); None without references.
    """
    from mjswarm.io.metrics import feedforward_attitude

    acc, ref_yaw = _reference(data, "ref_acc"), _reference(data, "ref_yaw")
    if acc is None or ref_yaw is None:
        return None
    ref = feedforward_attitude(acc, ref_yaw)
    good = np.isfinite(ref_yaw)
    unwrapped = np.full_like(ref_yaw, np.nan)
    for i in range(ref_yaw.shape[1]):
        rows = np.nonzero(good[:, i])[0]
        if rows.size:
            turn = np.unwrap(ref_yaw[rows, i])
            # the same multiple of 2 pi as the flown yaw at the first row with a reference
            turn += 2 * np.pi * np.round((yaw[rows[0], i] - turn[0]) / (2 * np.pi))
            unwrapped[rows, i] = turn
    ref[..., 2] = unwrapped
    return np.rad2deg(ref)


def slot_error(fig: Any, data: PlotData) -> None:
    """Distance of each follower to its slot against time."""
    from matplotlib.lines import Line2D

    from mjswarm.io.metrics import REFORM_TOLERANCE
    from mjswarm.viz.replay import slot_errors

    err = slot_errors(data.rec)
    style: dict[str, Any] = {"color": "0.3", "linestyle": ":", "linewidth": 1.2}
    axes = _per_drone(
        fig,
        data,
        err[:, :, None],
        ["slot error [m]"],
        "formation slot error per follower",
        drones=data.followers,
        keys=[Line2D([], [], label=f"re-form tolerance ({REFORM_TOLERANCE:g} m)", **style)],
    )
    axes[0].axhline(REFORM_TOLERANCE, **style)
    axes[0].set_ylim(bottom=0.0)


def clearances(data: PlotData) -> tuple[np.ndarray, float]:
    """``(T, N)`` exact clearance to the nearest obstacle surface [m], and the range measured.

    The metrics' own (:func:`mjswarm.io.metrics.clearances`): the recorded column, or for
    an older file the sphere formula (all spheres) or the offline exact evaluation.
    ``inf`` where nothing was within the range (``inf`` when everything was measured).
    """
    from mjswarm.io.metrics import clearances as measured

    clear = measured(data.rec)
    if clear.obstacle is None:
        return np.full(data.pos.shape[:2], np.inf), clear.range
    return clear.obstacle, clear.range


#: upper end of the clearance panel [m]: the distances at which avoidance matters
CLEARANCE_VIEW = 3.0


def clearance(fig: Any, data: PlotData) -> None:
    """Each drone's exact obstacle clearance against time, zoomed to the 0-3 m that matter.

    The clearance is the distance from the drone's collision geometry to the nearest
    obstacle surface (:func:`clearances`), not to a bounding sphere. The main panel's y
    axis runs from just below 0 (further down if a drone overlapped) to
    :data:`CLEARANCE_VIEW` (or 1 m above the minimum, if that is higher); the small panel
    above it shows the whole range, with the zoomed band shaded.
    """
    from matplotlib.lines import Line2D

    exact, reach = clearances(data)
    clear = np.where(np.isfinite(exact), exact, np.nan)  # beyond the range: a gap
    measured = bool(np.isfinite(clear).any())
    k_min, i_min = np.unravel_index(int(np.nanargmin(clear)) if measured else 0, clear.shape)
    lowest = float(clear[k_min, i_min])
    zero: dict[str, Any] = {"color": "black", "linewidth": 1.2, "linestyle": "--"}
    mark: dict[str, Any] = {"marker": "v", "color": "black", "markersize": 8, "linestyle": "none"}
    keys = [Line2D([], [], label="0 (contact)", **zero)]
    if measured:
        keys.append(Line2D([], [], label=f"minimum {lowest:.2f} m", **mark))
    if np.isfinite(reach):
        keys.append(Line2D([], [], label=f"gaps: nothing within {reach:g} m", color="none"))
    overview, main = fig.subplots(2, 1, sharex=True, height_ratios=[1, 3])
    _per_drone(
        fig,
        data,
        clear[:, :, None],
        ["clearance [m]"],
        "smallest obstacle clearance (below 0: overlap)",
        axes=[main],
        keys=keys,
    )
    main.axhline(0.0, **zero)
    bottom, top = -0.2, CLEARANCE_VIEW
    if measured:
        main.plot(data.time[k_min], lowest, zorder=5, **mark)
        bottom, top = min(bottom, lowest - 0.2), max(top, lowest + 1.0)
    main.set_ylim(bottom, top)
    main.axhspan(bottom, 0.0, color="red", alpha=0.08, zorder=0)
    main.set_title(f"smallest obstacle clearance, {bottom:.1f} to {top:.1f} m (below 0: overlap)")
    for i in range(data.n):
        overview.plot(data.time, clear[:, i], color=_rgb(data, i), linewidth=0.8)
    overview.axhline(0.0, **zero)
    overview.axhspan(bottom, top, color="0.5", alpha=0.15, zorder=0)
    overview.set_ylabel("all [m]")
    overview.set_title("whole range (shaded: the panel below)", fontsize="small")
    overview.grid(True, alpha=0.3)


def nearest_neighbour(pos: np.ndarray) -> np.ndarray:
    """``(T, N)`` distance of each drone to its nearest other drone [m] (needs N >= 2)."""
    t, n, _ = pos.shape
    out = np.full((t, n), np.inf)
    for i in range(n):
        d = np.linalg.norm(pos - pos[:, i : i + 1], axis=-1)  # (T, N)
        d[:, i] = np.inf
        out[:, i] = d.min(axis=1)
    return out


def inter_agent(fig: Any, data: PlotData) -> None:
    """Nearest-neighbour distance of each drone and the swarm minimum, with 2 x drone radius."""
    from matplotlib.lines import Line2D

    nn = nearest_neighbour(data.pos)
    limit = 2.0 * float(data.rec["drone_radius"])
    band: dict[str, Any] = {"color": "0.55", "alpha": 0.35, "linewidth": 7.0}
    red: dict[str, Any] = {"color": "red", "linestyle": "--", "linewidth": 1.2}
    axes = _per_drone(
        fig,
        data,
        nn[:, :, None],
        ["distance to nearest drone [m]"],
        "inter-agent distance",
        keys=[
            Line2D([], [], label="swarm minimum", **band),
            Line2D([], [], label=f"2 x drone radius ({limit:.2f} m)", **red),
        ],
    )
    ax = axes[0]
    # under the drones' lines, so that the closest pair's curves stay visible on it
    ax.plot(data.time, nn.min(axis=1), zorder=1, solid_capstyle="butt", gid="minimum", **band)
    ax.axhline(limit, **red)
    ax.set_ylim(bottom=0.0)


def rotor_speed(fig: Any, data: PlotData) -> None:
    """The four rotor speeds of every drone against time, with 0 and w_max."""
    from matplotlib.lines import Line2D

    w = np.asarray(data.rec["rotor_speed"])
    zero: dict[str, Any] = {"color": "black", "linewidth": 1.0, "linestyle": "--"}
    top: dict[str, Any] = {"color": "red", "linewidth": 1.0, "linestyle": "--"}
    keys = [Line2D([], [], label="0 rad/s", **zero)]
    if data.w_max is not None:
        keys.append(Line2D([], [], label=f"w_max = {data.w_max:.1f} rad/s", **top))
    # each command is held from its row to the next: steps, starting at the first tick's
    axes = _per_drone(
        fig,
        data,
        w,
        [f"rotor {r + 1} [rad/s]" for r in range(w.shape[2])],
        "rotor speeds, as held over each control period",
        drawstyle="steps-post",
        keys=keys,
    )
    for ax in axes:
        ax.axhline(0.0, **zero)
        if data.w_max is not None:
            ax.axhline(data.w_max, **top)


def network_moment(data: PlotData) -> tuple[int, int]:
    """The network sample drawn by :func:`network_graph`, the lowest lambda_2 (the first of
    equals), and the recording's row nearest to it."""
    a = data.rec.arrays
    k = int(np.argmin(np.asarray(a["net_lambda2"])))
    row = int(np.argmin(np.abs(data.time - float(a["net_time"][k]))))
    return k, row


def network_graph(fig: Any, data: PlotData) -> None:
    """The drones from above at the worst moment of the network, links by delivery ratio."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D

    from mjswarm.network.log import delivery_ratio

    a = data.rec.arrays
    k, row = network_moment(data)
    _, ratio = delivery_ratio(a["net_attempts"], a["net_delivered"])
    delivering = np.asarray(a["net_delivering"][k])
    active = np.asarray(a["net_active"][k])
    xy = data.pos[row, :, :2]
    ax = fig.add_subplot()
    cmap, norm = colormaps["viridis"], Normalize(0.0, 1.0)
    for i, j in zip(*np.nonzero(np.isfinite(ratio)), strict=True):
        ax.annotate(
            "",
            xy=xy[i],
            xytext=xy[j],
            arrowprops={
                "arrowstyle": "->",
                "color": cmap(norm(ratio[i, j])),
                "linewidth": 1.6,
                "linestyle": "-" if delivering[i, j] else "--",
                "shrinkA": 6,
                "shrinkB": 6,
            },
        )
    for i in range(data.n):
        face = _rgb(data, i) if active[i] else "none"
        ax.scatter(*xy[i], s=80, color=face, edgecolors=[_rgb(data, i)], zorder=3,
                   label=data.label(i))  # fmt: skip
    pad = 0.1 * max(float(np.ptp(xy, axis=0).max()), 1.0)
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    lam = float(a["net_lambda2"][k])
    ax.set_title(
        f"network at t = {float(a['net_time'][k]):.2f} s (lowest lambda_2 = {lam:.3g}); "
        "links sender -> receiver by delivery ratio over the run"
    )
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="delivery ratio")
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], color="black", linestyle="--", label="nothing delivered"))
    ax.legend(handles=handles, loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)


def network_series(fig: Any, data: PlotData) -> None:
    """lambda_2 of the delivering graph and the links' message ages against time."""
    a = data.rec.arrays
    t = np.asarray(a["net_time"])
    window = data.rec.meta.get("network_window")
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.step(t, np.asarray(a["net_lambda2"]), where="pre", color="tab:blue")
    top.axhline(0.0, color="black", linewidth=0.8)
    top.set_ylabel("lambda_2 of the delivering graph")
    title = "the network"
    if isinstance(window, (int, float)):
        title += f": links that delivered within each {window:g} s window"
    top.set_title(title)
    age = np.asarray(a["net_age"], dtype=np.float64).reshape(t.size, -1)
    held = np.where(np.isfinite(age), age, np.nan)
    some = np.isfinite(held).any(axis=1)
    med = np.full(t.size, np.nan)
    big = np.full(t.size, np.nan)
    med[some] = np.nanmedian(held[some], axis=1)
    big[some] = np.nanmax(held[some], axis=1)
    bottom.plot(t, med, color="tab:green", label="median over the links")
    bottom.plot(t, big, color="tab:red", label="largest")
    bottom.set_ylabel("message age [s]")
    bottom.set_xlabel("time [s]")
    bottom.set_ylim(bottom=0.0)
    bottom.legend(loc="best", fontsize="small")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
