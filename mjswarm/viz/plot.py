"""Plot a recorded run to PNG files: paths, attitude, slot errors, clearances and rotor speeds.

Headless (matplotlib's Agg canvas, no pyplot state), from the ``.npz`` alone: the scene is
rebuilt from the recording's ``scene_xml`` for the obstacles' shapes and the rotor limit. The
figures, each ``--size`` pixels at ``--dpi``:

``top_view.png``
    paths seen from above; obstacles at their sizes (moving ones as the band they swept, with
    their start and end outlines); start and end formations (markers joined as a polygon);
    the mission's expected end positions where it has them; the target's path.
``paths_3d.png``
    the same paths in 3-D.
``position.png``, ``attitude.png``
    x, y, z and roll, pitch, yaw against time, one line per drone.
``slot_error.png``
    distance of each follower to its formation slot.
``clearance.png``
    each drone's smallest obstacle clearance (surface to surface), with the zero line
    (only with obstacles).
``inter_agent.png``
    each drone's distance to its nearest neighbour and the swarm minimum, with the
    2 x drone radius line (only with two drones or more).
``rotor_speed.png``
    the four rotor speeds of every drone, with the 0 and w_max limits.

The leader is drawn in red, followers in the same colours as the video overlay. The output
folder is created if missing; each file is written atomically.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError

DEFAULT_SIZE = (1200, 800)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mjswarm plot``."""
    parser.add_argument("recording", help="a run recorded with mjswarm sim --out (.npz)")
    parser.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        help="folder for the PNG files (created if missing; default: RECORDING's name + '_plots')",
    )
    parser.add_argument(
        "--dpi", type=_dpi, default=100, metavar="N", help="dots per inch (default 100)"
    )
    parser.add_argument(
        "--size",
        type=_size,
        default=DEFAULT_SIZE,
        metavar="WxH",
        help="figure size in pixels (default 1200x800)",
    )


def _dpi(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 10 <= value <= 1000:
        raise argparse.ArgumentTypeError(f"dpi must be between 10 and 1000, got {value}")
    return value


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT in pixels, e.g. 1200x800, got {text!r}"
        )
    w, h = int(match.group(1)), int(match.group(2))
    if not (100 <= w <= 10000 and 100 <= h <= 10000):
        raise argparse.ArgumentTypeError(f"each side must be 100 to 10000 px, got {w}x{h}")
    return w, h


def run(args: argparse.Namespace) -> int:
    """``mjswarm plot``: write the figures and print their paths; 0 on success."""
    out = Path(args.output) if args.output else _default_folder(args.recording)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a folder")
    data = PlotData.load(args.recording)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create the folder ({exc.strerror})") from None
    written = plot_all(data, out, size=args.size, dpi=args.dpi)
    for path in written:
        print(path)
    return 0


def _default_folder(recording: str) -> Path:
    p = Path(recording)
    return p.with_name(f"{p.stem}_plots")


# ------------------------------------------------------------------- data
class PlotData:
    """What the figures need from a recording, with the scene's obstacle shapes and w_max.

    Attributes:
        rec: the :class:`~mjswarm.io.record.Recording`.
        time: ``(T,)`` [s]; pos ``(T, N, 3)`` [m]; the other arrays as recorded.
        names: drone names; leader: the leader's index; colors ``(N, 4)``.
        shapes: per obstacle ``(shape, size)`` from the mission (``None``: spheres of the
            recorded radius).
        w_max: rotor speed limit [rad/s] (``None`` when the scene has no airframe numbers).
    """

    def __init__(
        self, rec: Any, *, shapes: list[tuple[str, np.ndarray]] | None, w_max: float | None
    ) -> None:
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
        shapes: list[tuple[str, np.ndarray]] | None = None
        if names and all(n in by_name for n in names):
            shapes = [(by_name[n].shape, np.asarray(by_name[n].size, float)) for n in names]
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
    from matplotlib.patches import Circle, Rectangle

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
        shape, size = data.shapes[j] if data.shapes else ("sphere", np.array([radius[j]]))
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
            if shape == "box":
                hx, hy = float(size[0]), float(size[1])
                ax.add_patch(Rectangle((centre[0] - hx, centre[1] - hy), 2 * hx, 2 * hy, **style))
            else:
                ax.add_patch(Circle((centre[0], centre[1]), float(size[0]), **style))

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
    ax.set_title(f"{data.rec.meta.get('mission', '')}: top view (o start, \u25a0 end)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small", ncols=2)


def paths_3d(fig: Any, data: PlotData) -> None:
    """3-D paths with start/end markers, obstacle tracks and the target."""
    ax = fig.add_subplot(projection="3d")
    a = data.rec.arrays
    pos = data.pos
    obs = np.asarray(a["obstacle_pos"])
    for j in range(obs.shape[1]):
        ax.plot(obs[:, j, 0], obs[:, j, 1], obs[:, j, 2], color="0.5", linewidth=0.8, alpha=0.6)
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
        ax.plot(tp[:, 0], tp[:, 1], tp[:, 2], color="green", linestyle="--")
        ax.scatter(*tp[-1], color="green", marker="*", s=120, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("paths (grey: obstacle centres)")
    ax.legend(loc="upper left", fontsize="small")


def _per_drone(
    fig: Any,
    data: PlotData,
    values: np.ndarray,
    labels: list[str],
    title: str,
    drones: list[int] | None = None,
) -> list[Any]:
    """One subplot per column of ``values`` ``(T, N, K)``, one line per drone."""
    k = values.shape[2]
    axes = fig.subplots(k, 1, sharex=True, squeeze=False)[:, 0]
    for col, ax in enumerate(axes):
        for i in drones if drones is not None else range(data.n):
            ax.plot(
                data.time,
                values[:, i, col],
                color=_rgb(data, i),
                label=data.label(i),
                linewidth=1.6 if i == data.leader else 1.1,
            )
        ax.set_ylabel(labels[col])
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    axes[0].legend(loc="best", fontsize="small", ncols=min(data.n, 4))
    return list(axes)


def position(fig: Any, data: PlotData) -> None:
    """x, y and z of every drone against time."""
    _per_drone(fig, data, data.pos, ["x [m]", "y [m]", "z [m]"], "position")


def attitude(fig: Any, data: PlotData) -> None:
    """Roll, pitch and (unwrapped) yaw of every drone against time."""
    from mjswarm.rotations import quat_to_euler

    euler = quat_to_euler(np.asarray(data.rec["quat"]))
    euler[..., 2] = np.unwrap(euler[..., 2], axis=0)
    _per_drone(
        fig, data, np.rad2deg(euler), ["roll [deg]", "pitch [deg]", "yaw [deg]"], "attitude (Z-Y-X)"
    )


def slot_error(fig: Any, data: PlotData) -> None:
    """Distance of each follower to its slot against time."""
    from mjswarm.viz.replay import slot_errors

    err = slot_errors(data.rec)
    _per_drone(
        fig,
        data,
        err[:, :, None],
        ["slot error [m]"],
        "formation slot error per follower",
        drones=data.followers,
    )


def clearances(data: PlotData) -> np.ndarray:
    """``(T, N)`` smallest clearance over the obstacles [m], surface to surface."""
    a = data.rec.arrays
    obs = np.asarray(a["obstacle_pos"])
    r = np.asarray(a["obstacle_radius"])
    rd = float(a["drone_radius"])
    out = np.empty(data.pos.shape[:2])
    for i in range(data.n):  # (T, M) per drone keeps memory at T x M
        out[:, i] = (np.linalg.norm(data.pos[:, i, None] - obs, axis=-1) - r[None] - rd).min(axis=1)
    return out


def clearance(fig: Any, data: PlotData) -> None:
    """Each drone's smallest obstacle clearance against time, with the zero line."""
    axes = _per_drone(
        fig,
        data,
        clearances(data)[:, :, None],
        ["clearance [m]"],
        "smallest obstacle clearance (below 0: overlap)",
    )
    axes[0].axhline(0.0, color="black", linewidth=1.2, linestyle="--", label="0 (contact)")
    axes[0].legend(loc="best", fontsize="small", ncols=min(data.n + 1, 4))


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
    nn = nearest_neighbour(data.pos)
    axes = _per_drone(fig, data, nn[:, :, None], ["distance [m]"], "inter-agent distance")
    ax = axes[0]
    ax.plot(data.time, nn.min(axis=1), color="black", linewidth=2.0, label="minimum")
    limit = 2.0 * float(data.rec["drone_radius"])
    ax.axhline(
        limit, color="red", linestyle="--", linewidth=1.2, label=f"2 x drone radius ({limit:.2f} m)"
    )
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="best", fontsize="small", ncols=min(data.n + 2, 4))


def rotor_speed(fig: Any, data: PlotData) -> None:
    """The four rotor speeds of every drone against time, with 0 and w_max."""
    w = np.asarray(data.rec["rotor_speed"])
    axes = _per_drone(
        fig, data, w, [f"rotor {r + 1} [rad/s]" for r in range(w.shape[2])], "rotor speeds"
    )
    for ax in axes:
        ax.axhline(0.0, color="black", linewidth=1.0, linestyle="--")
        if data.w_max is not None:
            ax.axhline(data.w_max, color="red", linewidth=1.0, linestyle="--")
    if data.w_max is not None:
        axes[0].set_title(f"rotor speeds (dashed: 0 and w_max = {data.w_max:.1f} rad/s)")
