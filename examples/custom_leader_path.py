"""A leader path of your own: a figure eight, registered by name and flown by a formation.

A path is a :class:`mjswarm.planning.paths.Path`: ``duration`` [s] and ``sample(t)``, the
position, velocity, acceleration and jerk ``(..., 3)`` and the heading with its rates at
time(s) ``t`` (a number or an array, seconds since the start). Registered in
:data:`mjswarm.planning.paths.LEADER_PATHS` with a settings dataclass (the keys of the
mission's ``leader`` section besides ``path``, ``speed`` and ``yaw``) and a builder, it is
named in a mission as ``leader: {path: figure8, size: 4.0, period: 20.0}``.

    python examples/custom_leader_path.py --duration 20

Prints how closely the leader followed the figure eight and how far it flew.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

import mjswarm
from mjswarm.planning.paths import LEADER_PATHS, Path, PathContext, PathSample, PathType


class FigureEight(Path):
    """``start + (A sin wt, A/2 sin 2wt, 0)``: a lemniscate of Gerono through the start.

    Args:
        start: ``(3,)`` where the leader starts [m] (the crossing point of the eight).
        size: half its width ``A`` [m].
        period: time of one lap [s].
    """

    def __init__(self, start: np.ndarray, size: float, period: float) -> None:
        self.start, self.size, self.w = np.asarray(start, float), size, 2 * math.pi / period

    @property
    def duration(self) -> float:
        return math.inf  # lap after lap

    def sample(self, t: float | np.ndarray) -> PathSample:
        t = np.asarray(t, dtype=np.float64)
        a, w = self.size, self.w
        s1, c1 = np.sin(w * t), np.cos(w * t)
        s2, c2 = np.sin(2 * w * t), np.cos(2 * w * t)
        zero = np.zeros_like(t)

        def vec(x: np.ndarray, y: np.ndarray) -> np.ndarray:  # shape t.shape + (3,)
            return np.stack([x, y, zero], axis=-1)

        pos = self.start + vec(a * s1, a / 2 * s2)
        vel = vec(a * w * c1, a * w * c2)
        acc = vec(-a * w**2 * s1, -2 * a * w**2 * s2)
        jerk = vec(-a * w**3 * c1, -4 * a * w**3 * c2)
        # heading along the velocity, and its rates (used with leader.yaw: heading)
        vx, vy, ax, ay = vel[..., 0], vel[..., 1], acc[..., 0], acc[..., 1]
        speed2 = np.maximum(vx**2 + vy**2, 1e-12)
        cross = vx * ay - vy * ax
        rate = cross / speed2
        dcross = vx * jerk[..., 1] - vy * jerk[..., 0]
        yaw_acc = (dcross * speed2 - cross * 2 * (vx * ax + vy * ay)) / speed2**2
        return PathSample(t, pos, vel, acc, jerk, np.arctan2(vy, vx), rate, yaw_acc)


@dataclass(frozen=True, kw_only=True)
class FigureEightSettings:
    """``leader.path: figure8``: its own keys (checked when the mission is loaded)."""

    size: float = 4.0  # half width [m]
    period: float = 20.0  # one lap [s]


def _build(settings: FigureEightSettings, context: PathContext) -> Path:
    # context: the leader's start (3,) [m], start heading [rad] and leader.speed [m/s]
    return FigureEight(context.start, settings.size, settings.period)


LEADER_PATHS.register("figure8", PathType(FigureEightSettings, _build))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=20.0, help="seconds of flight")
    parser.add_argument("--size", type=float, default=4.0, help="half width of the eight [m]")
    parser.add_argument("--period", type=float, default=20.0, help="one lap [s]")
    args = parser.parse_args()

    mission = mjswarm.mission_from_dict(
        {
            "name": "figure_eight",
            "timing": {"duration": args.duration, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-20, -20, 0], "upper": [20, 20, 15]},
            "drones": {"start": [[0, 0, 5], [-2, 2, 5], [-2, -2, 5]]},
            "formation": {"offsets": [[0, 0, 0], [-2, 2, 0], [-2, -2, 0]]},
            "leader": {"path": "figure8", "size": args.size, "period": args.period},
        }
    )
    scene = mjswarm.build_scene(mission)
    sim = mjswarm.Simulation(scene)
    rec = mjswarm.Recorder.for_scene(scene)
    sim.run(args.duration, hooks=[rec])

    run = rec.recording()
    leader = run.meta["leader_index"]
    t, pos = run["time"], run["pos"][:, leader]  # (T,) [s], (T, 3) [m]
    path = FigureEight(mission.drones.start[leader], args.size, args.period)
    error = np.linalg.norm(pos - path.sample(t).pos, axis=1)  # (T,) [m]
    flown = np.linalg.norm(np.diff(pos, axis=0), axis=1).sum()
    print(f"leader path error: rms {np.sqrt(np.mean(error**2)):.3f} m, max {error.max():.3f} m")
    print(f"leader flew {flown:.3f} m in {t[-1]:.2f} s")


if __name__ == "__main__":
    main()
