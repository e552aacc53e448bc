"""The world's scripted motion: obstacles and the target (pure NumPy).

Obstacles and the target are mocap bodies; only this module decides where
they are, as closed-form functions of time, so any instant can be evaluated
directly (no integration drift, deterministic, cheap to re-evaluate in replay).
Bodies are grouped by motion kind and each group is evaluated in one batch.

:data:`MOTIONS` names every motion a mission's ``motion.type`` can choose. An
entry (:class:`MotionType`) has

- ``settings``: a frozen dataclass whose fields are the motion's mission keys
  (filled strictly by :func:`~mjswarm.settings.settings_from_mapping`);
- ``resolve``: optional, ``(settings, context) -> settings``: fills the
  defaults that depend on the body and the arena (:class:`MotionContext`) and
  checks the motion against the body's start;
- ``evaluator``: ``(rows, starts, motions) -> group``, where the group's
  ``fill(t, pos, vel)`` writes the positions [m] and velocities [m/s] of its
  bodies (``pos[rows]``, ``vel[rows]``) at time ``t`` [s], all at once;
  ``None`` for a body that never moves.

Add a motion in one place::

    MOTIONS.register("ring", MotionType(Ring, RingGroup))
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_array, check_boolean, check_number, settings_from_mapping

__all__ = [
    "MOTIONS",
    "LinearMotion",
    "Motion",
    "MotionContext",
    "MotionGroup",
    "MotionSet",
    "MotionType",
    "PeriodicMotion",
    "StaticMotion",
    "WaypointMotion",
    "motion_kind",
]

#: A parsed motion: an instance of a registered :class:`MotionType`'s settings class.
Motion = Any


@dataclass(frozen=True, eq=False)
class MotionContext:
    """What a motion's defaults and checks may depend on.

    Attributes:
        start: ``(3,)`` the body's start position [m].
        radius: the body's bounding radius [m] (0 for the target).
        lower, upper: ``(3,)`` the mission's arena [m].
    """

    start: np.ndarray
    radius: float
    lower: np.ndarray
    upper: np.ndarray


class MotionGroup(Protocol):
    """The bodies of one motion kind, evaluated together."""

    def fill(self, t: float, pos: np.ndarray, vel: np.ndarray) -> None:
        """Write its rows of ``pos`` ``(M, 3)`` [m] and ``vel`` ``(M, 3)`` [m/s] at ``t`` [s]."""


@dataclass(frozen=True)
class MotionType:
    """A registered motion (see the module docstring).

    Attributes:
        settings: its settings dataclass (the mission's keys besides ``type``).
        evaluator: ``(rows (k,), starts (k, 3), motions) -> MotionGroup``; None: static.
        resolve: ``(settings, context) -> settings`` (defaults from the body and arena).
    """

    settings: type
    evaluator: Callable[[np.ndarray, np.ndarray, Sequence[Any]], MotionGroup] | None
    resolve: Callable[[Any, MotionContext], Any] | None = None

    def parse(self, data: Any, context: MotionContext, where: str) -> Any:
        """The motion from a mission mapping (without ``type``), checked strictly."""
        value: Any = settings_from_mapping(self.settings, data, where)
        if self.resolve is None:
            return value
        try:
            return self.resolve(value, context)
        except ConfigError as exc:
            msg = str(exc)
            keys = {f for f in getattr(self.settings, "__dataclass_fields__", {})}
            sep = "." if msg.split(":", 1)[0] in keys else ": "
            raise ConfigError(f"{where}{sep}{msg}") from None


#: Motions by mission name (``motion.type``).
MOTIONS: Registry[MotionType] = Registry("motion")


def motion_kind(motion: Motion) -> str:
    """The registered name of a parsed motion (a ConfigError for an unregistered type)."""
    for name in MOTIONS:
        if type(motion) is MOTIONS.get(name).settings:
            return name
    raise ConfigError(
        f"{type(motion).__name__} is not a registered motion; valid: {', '.join(MOTIONS.names())}"
    )


# ------------------------------------------------------------- the motions
@dataclass(frozen=True)
class StaticMotion:
    """The body stays at its start (no keys)."""


def _vec3(value: Any, where: str) -> np.ndarray:
    out = check_array(value, where, (3,))
    out.setflags(write=False)
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearMotion:
    """Constant velocity, reflected at the box ``[lower, upper]`` like a bouncing ball.

    Attributes:
        velocity: ``(3,)`` [m/s]; with ``speed`` only its direction counts.
        speed: [m/s] >= 0, the speed along ``velocity``'s direction (optional).
        lower, upper: ``(3,)`` reflection box [m] of the body's origin (default:
            the arena shrunk by the body's bounding radius).
    """

    velocity: np.ndarray
    speed: float | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity", _vec3(self.velocity, "velocity"))
        if self.speed is not None:
            object.__setattr__(self, "speed", check_number(self.speed, "speed", minimum=0.0))
        for name in ("lower", "upper"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _vec3(getattr(self, name), name))


def _resolve_linear(mo: LinearMotion, ctx: MotionContext) -> LinearMotion:
    velocity = mo.velocity
    if mo.speed is not None:
        norm = float(np.linalg.norm(velocity))
        if norm == 0:
            raise ConfigError("velocity: a direction is needed with speed")
        velocity = velocity / norm * mo.speed
    lower = mo.lower if mo.lower is not None else ctx.lower + ctx.radius
    upper = mo.upper if mo.upper is not None else ctx.upper - ctx.radius
    if np.any(upper <= lower):
        raise ConfigError("reflection box is empty (upper <= lower)")
    if np.any(ctx.start < lower) or np.any(ctx.start > upper):
        raise ConfigError(f"start {ctx.start.tolist()} is outside its reflection box")
    return replace(mo, velocity=velocity, lower=lower, upper=upper)


@dataclass(frozen=True, kw_only=True, eq=False)
class PeriodicMotion:
    """``start + amplitude (sin(2 pi t / period + phase) - sin(phase))`` per axis.

    Attributes:
        amplitude: ``(3,)`` [m].
        period: [s] > 0.
        phase_deg: [deg].
    """

    amplitude: np.ndarray
    period: float
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _vec3(self.amplitude, "amplitude"))
        object.__setattr__(self, "period", check_number(self.period, "period", positive=True))
        object.__setattr__(self, "phase_deg", check_number(self.phase_deg, "phase_deg"))

    @property
    def phase(self) -> float:
        """The phase [rad]."""
        return float(np.deg2rad(self.phase_deg))


@dataclass(frozen=True, kw_only=True, eq=False)
class WaypointMotion:
    """Constant-speed travel along a polyline.

    Attributes:
        points: ``(K, 3)`` [m]. In a mission, the waypoints after the start;
            once parsed, the whole polyline, starting at the body's start.
        speed: [m/s] > 0.
        loop: run back along the polyline to the start and repeat; otherwise
            stop at the last point.
    """

    points: np.ndarray
    speed: float
    loop: bool = False

    def __post_init__(self) -> None:
        pts = check_array(self.points, "points", (None, 3))
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "speed", check_number(self.speed, "speed", positive=True))
        object.__setattr__(self, "loop", check_boolean(self.loop, "loop"))


def _resolve_waypoints(mo: WaypointMotion, ctx: MotionContext) -> WaypointMotion:
    if mo.points.shape[0] < 1:
        raise ConfigError("points: need at least one waypoint after the start")
    return replace(mo, points=np.concatenate([ctx.start[None], mo.points], axis=0))


def _reflect(u: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fold unbounded coordinates ``u`` into ``[lower, upper]`` like a bouncing ball.

    Returns:
        ``(position, sign)``: folded coordinates and the velocity sign (+1/-1).
    """
    span = upper - lower
    s = np.mod(u - lower, 2.0 * span)
    back = s > span
    return lower + np.where(back, 2.0 * span - s, s), np.where(back, -1.0, 1.0)


def _rows(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice where it is a contiguous run (cheaper to assign through)."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


class _Linear:
    """Constant velocity, reflected at the box ``[lower, upper]`` (see :func:`_reflect`)."""

    def __init__(self, index: np.ndarray, start: np.ndarray, mos: Sequence[Any]) -> None:
        self.rows = _rows(index)
        self.start = start
        self.velocity = np.array([mo.velocity for mo in mos], dtype=np.float64)
        self.back_velocity = -self.velocity
        zero = np.zeros(3)
        self.lower = np.array([mo.lower if mo.lower is not None else zero for mo in mos])
        upper = np.array([mo.upper if mo.upper is not None else zero for mo in mos])
        self.span = upper - self.lower
        self.period = 2.0 * self.span

    def fill(self, t: float, pos: np.ndarray, vel: np.ndarray) -> None:
        # _reflect, with its constants computed once
        s = np.mod(self.start + self.velocity * t - self.lower, self.period)
        back = s > self.span
        pos[self.rows] = self.lower + np.where(back, self.period - s, s)
        vel[self.rows] = np.where(back, self.back_velocity, self.velocity)


class _Periodic:
    """``start + amplitude (sin(omega t + phase) - sin(phase))`` per axis."""

    def __init__(self, index: np.ndarray, start: np.ndarray, mos: Sequence[Any]) -> None:
        self.rows = _rows(index)
        self.start = start
        self.amplitude = np.array([mo.amplitude for mo in mos], dtype=np.float64)
        self.omega = np.array([[2.0 * np.pi / mo.period] for mo in mos])  # (k, 1)
        self.phase = np.array([[mo.phase] for mo in mos])  # (k, 1)
        self.sin_phase = np.sin(self.phase)
        self.amplitude_omega = self.amplitude * self.omega

    def fill(self, t: float, pos: np.ndarray, vel: np.ndarray) -> None:
        arg = self.omega * t + self.phase
        pos[self.rows] = self.start + self.amplitude * (np.sin(arg) - self.sin_phase)
        vel[self.rows] = self.amplitude_omega * np.cos(arg)


class _Waypoints:
    """Constant-speed polylines, all bodies at once (the arithmetic of :func:`_along`).

    Each body's polyline is padded to the longest one: the search over the cumulative
    times sees ``+inf`` past a body's last point, and each segment's start, step,
    duration and velocity are computed once here.
    """

    def __init__(self, index: np.ndarray, start: np.ndarray, mos: Sequence[Any]) -> None:
        del start  # a waypoint body starts at its first point
        self.rows = _rows(index)
        k = len(mos)
        size = max(mo.points.shape[0] for mo in mos)
        pts = np.empty((k, size, 3))
        self.cum = np.full((k, size), np.inf)
        self.last = np.empty(k, dtype=int)
        for row, mo in enumerate(mos):  # set-up only
            n = mo.points.shape[0]
            pts[row, :n] = mo.points
            pts[row, n:] = mo.points[-1]
            self.cum[row, :n] = _cumulative_times(mo.points, mo.speed)
            self.last[row] = n - 1
        self.loop = np.array([bool(mo.loop) for mo in mos])
        self.any_loop = bool(self.loop.any())
        self.index = np.arange(k)
        self.total = self.cum[self.index, self.last]
        self.twice = 2.0 * self.total
        self.twice_safe = np.where(self.total > 0, self.twice, 1.0)
        self.end = pts[self.index, self.last]
        seg_start = np.where(np.isfinite(self.cum[:, :-1]), self.cum[:, :-1], 0.0)
        seg_dt = np.where(np.isfinite(self.cum[:, 1:]), self.cum[:, 1:], 0.0) - seg_start
        self.seg_start = seg_start  # (k, K - 1)
        self.seg_moving = seg_dt > 0
        self.seg_dt = np.where(self.seg_moving, seg_dt, 1.0)
        self.seg_p0 = pts[:, :-1]
        self.seg_step = pts[:, 1:] - pts[:, :-1]
        self.seg_vel = np.where(
            self.seg_moving[..., None], self.seg_step / self.seg_dt[..., None], 0.0
        )

    def fill(self, t: float, pos: np.ndarray, vel: np.ndarray) -> None:
        tt = np.full(self.total.shape, float(t))
        back = None
        if self.any_loop:  # looped: the path runs back to its start and repeats
            folded = np.where(self.total > 0, np.mod(tt, self.twice_safe), 0.0)
            back = self.loop & (folded > self.total)
            tt = np.where(self.loop, np.where(back, self.twice - folded, folded), tt)
        done = tt >= self.total
        k = np.minimum(np.maximum((self.cum <= tt[:, None]).sum(axis=1) - 1, 0), self.last - 1)
        seg = (self.index, k)
        frac = np.where(self.seg_moving[seg], (tt - self.seg_start[seg]) / self.seg_dt[seg], 1.0)
        p = self.seg_p0[seg] + frac[:, None] * self.seg_step[seg]
        v = self.seg_vel[seg]
        pos[self.rows] = np.where(done[:, None], self.end, p)
        v = np.where(done[:, None], 0.0, v)
        vel[self.rows] = v if back is None else np.where(back[:, None], -v, v)


MOTIONS.register("static", MotionType(StaticMotion, None))
MOTIONS.register("linear", MotionType(LinearMotion, _Linear, _resolve_linear))
MOTIONS.register("periodic", MotionType(PeriodicMotion, _Periodic))
MOTIONS.register("waypoints", MotionType(WaypointMotion, _Waypoints, _resolve_waypoints))


class MotionSet:
    """Closed-form positions and velocities of M scripted bodies.

    Args:
        starts: ``(M, 3)`` start positions [m].
        motions: one parsed motion per body (instances of :data:`MOTIONS` settings).
    """

    def __init__(self, starts: np.ndarray, motions: Sequence[Motion]) -> None:
        self.starts = np.array(starts, dtype=np.float64).reshape(-1, 3)
        self.m = self.starts.shape[0]
        kinds = [motion_kind(mo) for mo in motions]
        groups: list[MotionGroup] = []
        for kind in dict.fromkeys(kinds):  # one batch per kind, in order of appearance
            evaluator = MOTIONS.get(kind).evaluator
            if evaluator is None:
                continue
            idx = np.array([j for j, k in enumerate(kinds) if k == kind], dtype=int)
            groups.append(evaluator(idx, self.starts[idx], [motions[j] for j in idx]))
        self.moving = bool(groups)
        self._groups = tuple(groups)
        self._pos = self.starts.copy()
        self._vel = np.zeros_like(self.starts)

    def at(
        self, t: float, pos: np.ndarray | None = None, vel: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at time ``t`` [s].

        Args:
            t: the time [s].
            pos, vel: ``(M, 3)`` arrays to write them into, whose rows of the static bodies
                hold their starts and zeros already (only the moving rows are written);
                None: arrays of the set's own.

        Returns:
            ``(pos (M, 3) [m], vel (M, 3) [m/s])``; the set's own arrays are reused between
            calls.
        """
        if pos is None or vel is None:
            pos, vel = self._pos, self._vel
        for g in self._groups:  # one batch per kind of motion
            g.fill(t, pos, vel)
        return pos, vel


def _cumulative_times(points: np.ndarray, speed: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg / speed)])


def _along(
    points: np.ndarray, cum: np.ndarray, t: float, loop: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Constant-speed travel along a polyline: position and velocity at ``t``.

    With ``loop`` the path runs back to its start and repeats; without, the
    body stops at the last point.
    """
    total = cum[-1]
    if loop:
        t = t % (2.0 * total) if total > 0 else 0.0
        if t > total:  # way back
            t_back = 2.0 * total - t
            p, v = _along(points, cum, t_back, False)
            return p, -v
    if t >= total:
        return points[-1].copy(), np.zeros(3)
    k = int(np.searchsorted(cum, t, side="right")) - 1
    k = min(max(k, 0), len(points) - 2)
    dt = cum[k + 1] - cum[k]
    frac = (t - cum[k]) / dt if dt > 0 else 1.0
    vel = (points[k + 1] - points[k]) / dt if dt > 0 else np.zeros(3)
    return points[k] + frac * (points[k + 1] - points[k]), vel
