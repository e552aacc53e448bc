"""Leader paths as data, with exact analytic derivatives.

Every path maps time t [s] (a float or an array of any shape) to a :class:`PathSample`:
position, velocity, acceleration and jerk (shape ``t.shape + (3,)``, world frame, z up) and
the heading yaw, yaw rate and yaw acceleration (shape ``t.shape``).  The heading is the
direction of the horizontal velocity, kept continuous (unwrapped, it may leave [-pi, pi));
where the horizontal speed is zero the previous heading is held (the start heading at the
start).  Before t = 0 a path holds its start and after ``duration`` its end, at rest.

Paths: :class:`SPath` (the paper's S-shaped path, Figs. 6-8), :class:`Spiral`,
:class:`Waypoints`, :class:`Hover` and :class:`GoTo`; :class:`StepSchedule` gives raw step
references for step-response experiments.  No MuJoCo import here.

:data:`LEADER_PATHS` names every path a mission's ``leader.path`` can choose.  An entry
(:class:`PathType`) has a frozen settings dataclass, whose fields are the path's own keys
of the ``leader`` section, and a factory ``build(settings, context)`` that returns the
:class:`Path` for a leader starting as :class:`PathContext` says (``None``: the leader flies
to the mission's target).  Add a path in one place::

    LEADER_PATHS.register("figure8", PathType(Figure8Settings, build_figure8))
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.special import ellipeinc

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_array, check_boolean, check_number
from mjswarm.state import Reference

__all__ = [
    "LEADER_PATHS",
    "GoTo",
    "Hover",
    "Path",
    "PathContext",
    "PathSample",
    "PathType",
    "SPath",
    "Spiral",
    "StepSchedule",
    "Waypoints",
]

_EPS_SPEED = 1e-9  # [m/s] below this horizontal speed the heading is held


@dataclass(frozen=True, eq=False)
class PathSample:
    """The state of a path at time(s) t.

    Attributes:
        t: shape S [s].
        pos, vel, acc, jerk: shape S + (3,) [m, m/s, m/s^2, m/s^3], world frame.
        yaw, yaw_rate, yaw_acc: shape S [rad, rad/s, rad/s^2]; yaw is the unwrapped
            direction of the horizontal velocity.
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_acc: np.ndarray


class Path(abc.ABC):
    """A leader path: ``sample(t)`` and ``duration`` [s] (``math.inf`` for endless paths)."""

    @property
    @abc.abstractmethod
    def duration(self) -> float:
        """[s] time at which the path ends (and is held); ``math.inf`` if it never ends."""

    @abc.abstractmethod
    def sample(self, t: float | np.ndarray) -> PathSample:
        """The path's state at time(s) ``t`` [s]; see :class:`PathSample`."""


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _vec3(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise ConfigError(f"{name} must be a 3-vector [x, y, z]; got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ConfigError(f"{name} must be finite; got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _scalar(name: str, value: float, *, low: float | None = None, strict: bool = True) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number; got {value!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{name} must be finite; got {x}")
    if low is not None:
        if strict and not x > low:
            raise ConfigError(f"{name} must be > {low:g}; got {x:g}")
        if not strict and not x >= low:
            raise ConfigError(f"{name} must be >= {low:g}; got {x:g}")
    return x


def _wrap(angle: np.ndarray | float) -> np.ndarray:
    """Angle wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def _heading_rates(
    vel: np.ndarray, acc: np.ndarray, jerk: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Yaw rate and acceleration of the horizontal velocity's direction, shape vel.shape[:-1].

    yaw' = (vx ay - vy ax) / |v_h|^2 and its time derivative; zero where |v_h| ~ 0.
    """
    vx, vy = vel[..., 0], vel[..., 1]
    ax, ay = acc[..., 0], acc[..., 1]
    jx, jy = jerk[..., 0], jerk[..., 1]
    s2 = vx * vx + vy * vy
    ok = s2 > _EPS_SPEED**2
    safe = np.where(ok, s2, 1.0)
    cross = vx * ay - vy * ax
    dcross = vx * jy - vy * jx
    ds2 = 2.0 * (vx * ax + vy * ay)
    rate = np.where(ok, cross / safe, 0.0)
    racc = np.where(ok, (dcross * safe - cross * ds2) / safe**2, 0.0)
    return rate, racc


def _finish(
    t: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    acc: np.ndarray,
    jerk: np.ndarray,
    yaw: np.ndarray,
    yaw_rate: np.ndarray,
    yaw_acc: np.ndarray,
    *,
    at_rest: np.ndarray,
) -> PathSample:
    """Zero every derivative where ``at_rest`` and package (0-d arrays become scalars)."""
    m = at_rest[..., None]
    vel = np.where(m, 0.0, vel)
    acc = np.where(m, 0.0, acc)
    jerk = np.where(m, 0.0, jerk)
    yaw_rate = np.where(at_rest, 0.0, yaw_rate)
    yaw_acc = np.where(at_rest, 0.0, yaw_acc)
    scalar = np.ndim(t) == 0
    if scalar:
        return PathSample(
            t=t[()],
            pos=pos,
            vel=vel,
            acc=acc,
            jerk=jerk,
            yaw=np.float64(yaw),
            yaw_rate=np.float64(yaw_rate),
            yaw_acc=np.float64(yaw_acc),
        )
    return PathSample(t, pos, vel, acc, jerk, yaw, yaw_rate, yaw_acc)


def _times(t: float | np.ndarray) -> np.ndarray:
    return np.asarray(t, dtype=np.float64)


# --------------------------------------------------------------------------------------------
# paths
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Hover(Path):
    """Hold ``pos`` (3,) [m] with heading ``yaw`` [rad] forever."""

    pos: np.ndarray
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", _vec3("hover position", self.pos))
        object.__setattr__(self, "yaw", _scalar("hover yaw", self.yaw))

    @property
    def duration(self) -> float:
        return math.inf

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = _times(t)
        pos = np.broadcast_to(self.pos, tt.shape + (3,)).copy()
        zero3 = np.zeros(tt.shape + (3,))
        zero = np.zeros(tt.shape)
        return _finish(
            tt,
            pos,
            zero3,
            zero3,
            zero3,
            zero + self.yaw,
            zero,
            zero,
            at_rest=np.ones(tt.shape, dtype=bool),
        )


@dataclass(frozen=True, eq=False)
class GoTo(Path):
    """A straight move from ``start`` to ``target`` with a trapezoidal speed profile.

    Constant acceleration ``accel`` [m/s^2] up to ``speed`` [m/s], cruise, constant
    deceleration to rest at the target (a triangle when the distance is too short to reach
    ``speed``).  Velocity is continuous; acceleration is piecewise constant (it jumps at the
    three switching times) and the reported jerk is zero (the impulses at the switches are
    not represented).  The heading is the direction of horizontal travel, constant; for a
    purely vertical move it is ``yaw`` [rad].
    """

    start: np.ndarray
    target: np.ndarray
    speed: float = field(kw_only=True)
    accel: float = field(kw_only=True)
    yaw: float = field(default=0.0, kw_only=True)
    _dist: float = field(init=False, repr=False, default=0.0)
    _dir: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(3))
    _t_acc: float = field(init=False, repr=False, default=0.0)
    _t_cruise: float = field(init=False, repr=False, default=0.0)
    _v_peak: float = field(init=False, repr=False, default=0.0)
    _heading: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        start = _vec3("GoTo start", self.start)
        target = _vec3("GoTo target", self.target)
        speed = _scalar("GoTo speed [m/s]", self.speed, low=0.0)
        accel = _scalar("GoTo accel [m/s^2]", self.accel, low=0.0)
        yaw = _scalar("GoTo yaw", self.yaw)
        delta = target - start
        dist = float(np.linalg.norm(delta))
        direction = delta / dist if dist > 0.0 else np.zeros(3)
        if dist * accel >= speed**2:  # reaches cruise speed
            v_peak = speed
            t_acc = speed / accel
            t_cruise = (dist - speed**2 / accel) / speed
        else:
            v_peak = math.sqrt(dist * accel)
            t_acc = v_peak / accel
            t_cruise = 0.0
        heading = yaw if math.hypot(delta[0], delta[1]) <= 1e-9 else math.atan2(delta[1], delta[0])
        for name, value in (
            ("start", start),
            ("target", target),
            ("speed", speed),
            ("accel", accel),
            ("yaw", yaw),
            ("_dist", dist),
            ("_dir", direction),
            ("_t_acc", t_acc),
            ("_t_cruise", t_cruise),
            ("_v_peak", v_peak),
            ("_heading", heading),
        ):
            object.__setattr__(self, name, value)

    @property
    def duration(self) -> float:
        return 2.0 * self._t_acc + self._t_cruise

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = _times(t)
        a, ta, tc, vp = self.accel, self._t_acc, self._t_cruise, self._v_peak
        total = self.duration
        tc_end = ta + tc
        tau = np.clip(tt, 0.0, total)
        s_acc = 0.5 * a * tau**2
        s_cru = 0.5 * a * ta**2 + vp * (tau - ta)
        t_left = total - tau
        s_dec = self._dist - 0.5 * a * t_left**2
        phase1 = tau < ta
        phase2 = (tau >= ta) & (tau < tc_end)
        s = np.where(phase1, s_acc, np.where(phase2, s_cru, s_dec))
        ds = np.where(phase1, a * tau, np.where(phase2, vp, a * t_left))
        dds = np.where(phase1, a, np.where(phase2, 0.0, -a))
        d = self._dir
        pos = self.start + s[..., None] * d
        vel = ds[..., None] * d
        acc = dds[..., None] * d
        zero = np.zeros(tt.shape)
        at_rest = (tt < 0.0) | (tt > total)
        return _finish(
            tt,
            pos,
            vel,
            acc,
            np.zeros(tt.shape + (3,)),
            zero + self._heading,
            zero,
            zero,
            at_rest=at_rest,
        )


@dataclass(frozen=True, eq=False)
class Spiral(Path):
    """A helix (a circle when ``climb_rate`` = 0) around ``center``.

    pos = center + [radius cos(theta), radius sin(theta), climb_rate t],
    theta = start_angle + angular_rate t.  ``center`` (3,) [m] gives the axis and the start
    altitude.  Give exactly one of ``angular_rate`` [rad/s] (positive counter-clockwise seen
    from above) or ``speed`` [m/s], the horizontal speed (counter-clockwise, > 0).  ``duration``
    [s] ends the path (default: endless).  Heading = theta +- pi/2 (the tangent), yaw rate =
    angular_rate; if angular_rate = 0 the heading stays at start_angle + pi/2.
    """

    center: np.ndarray
    radius: float = field(kw_only=True)
    climb_rate: float = field(default=0.0, kw_only=True)
    angular_rate: float | None = field(default=None, kw_only=True)
    speed: float | None = field(default=None, kw_only=True)
    start_angle: float = field(default=0.0, kw_only=True)
    duration: float = field(default=math.inf, kw_only=True)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3("spiral center", self.center))
        radius = _scalar("spiral radius [m]", self.radius, low=0.0)
        if (self.angular_rate is None) == (self.speed is None):
            raise ConfigError("Spiral needs exactly one of angular_rate [rad/s] or speed [m/s]")
        if self.speed is not None:
            speed = _scalar("spiral speed [m/s]", self.speed, low=0.0)
            object.__setattr__(self, "speed", speed)
            object.__setattr__(self, "angular_rate", speed / radius)
        else:
            rate = _scalar("spiral angular_rate [rad/s]", self.angular_rate)  # type: ignore[arg-type]
            object.__setattr__(self, "angular_rate", rate)
            object.__setattr__(self, "speed", abs(rate) * radius)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "climb_rate", _scalar("spiral climb_rate", self.climb_rate))
        object.__setattr__(self, "start_angle", _scalar("spiral start_angle", self.start_angle))
        dur = float(self.duration)
        if math.isnan(dur) or not dur > 0.0:
            raise ConfigError(f"spiral duration must be > 0 s (or inf); got {dur}")
        object.__setattr__(self, "duration", dur)

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = _times(t)
        tau = np.clip(tt, 0.0, self.duration)
        w = float(self.angular_rate)  # type: ignore[arg-type]
        r = self.radius
        th = self.start_angle + w * tau
        c, s = np.cos(th), np.sin(th)
        zero = np.zeros(tt.shape)
        pos = self.center + np.stack([r * c, r * s, self.climb_rate * tau], axis=-1)
        vel = np.stack([-r * w * s, r * w * c, zero + self.climb_rate], axis=-1)
        acc = np.stack([-r * w**2 * c, -r * w**2 * s, zero], axis=-1)
        jerk = np.stack([r * w**3 * s, -r * w**3 * c, zero], axis=-1)
        side = math.copysign(0.5 * math.pi, w) if w != 0.0 else 0.5 * math.pi
        yaw = th + side
        at_rest = (tt < 0.0) | (tt > self.duration)
        return _finish(
            tt,
            pos,
            vel,
            acc,
            jerk,
            yaw,
            zero + w,
            zero,
            at_rest=at_rest,
        )


@dataclass(frozen=True, eq=False)
class SPath(Path):
    """The paper's S-shaped path (Figs. 6-8): a sine wave flown at constant ground speed.

    In the frame of ``heading`` [rad] (x along it, y to its left), starting at ``start``
    (3,) [m] at constant altitude:  along-track x = u, cross-track y = amplitude
    sin(2 pi u / wavelength), for 0 <= u <= ``length`` [m] (the along-track extent; one
    wavelength gives an "S").  u(t) is the exact arc-length parametrisation (incomplete
    elliptic integral of the second kind, inverted by Newton's method), so the ground speed
    is exactly ``speed`` [m/s]; vel, acc and jerk are the exact derivatives.
    """

    start: np.ndarray
    speed: float = field(kw_only=True)
    length: float = field(kw_only=True)
    amplitude: float = field(kw_only=True)
    wavelength: float = field(kw_only=True)
    heading: float = field(default=0.0, kw_only=True)
    _k: float = field(init=False, repr=False, default=0.0)
    _arc: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vec3("S-path start", self.start))
        object.__setattr__(self, "speed", _scalar("S-path speed [m/s]", self.speed, low=0.0))
        object.__setattr__(self, "length", _scalar("S-path length [m]", self.length, low=0.0))
        object.__setattr__(self, "amplitude", _scalar("S-path amplitude [m]", self.amplitude))
        object.__setattr__(
            self, "wavelength", _scalar("S-path wavelength [m]", self.wavelength, low=0.0)
        )
        object.__setattr__(self, "heading", _scalar("S-path heading [rad]", self.heading))
        object.__setattr__(self, "_k", 2.0 * math.pi / self.wavelength)
        object.__setattr__(self, "_arc", float(self._arclength(np.asarray(self.length))))

    def _arclength(self, u: np.ndarray) -> np.ndarray:
        """Arc length [m] from u = 0 to u, for the sine y = A sin(k u)."""
        a2 = (self.amplitude * self._k) ** 2
        if a2 == 0.0:
            return u
        m = a2 / (1.0 + a2)
        return math.sqrt(1.0 + a2) / self._k * ellipeinc(self._k * u, m)

    def _along(self, s: np.ndarray) -> np.ndarray:
        """Invert the arc length: u such that arclength(u) = s (Newton, vectorised)."""
        a2 = (self.amplitude * self._k) ** 2
        if a2 == 0.0:
            return s
        mean_g = self._arclength(np.asarray(self.wavelength)) / self.wavelength
        u = s / mean_g
        for _ in range(60):
            g = np.sqrt(1.0 + a2 * np.cos(self._k * u) ** 2)
            du = (self._arclength(u) - s) / g
            u = u - du
            if np.max(np.abs(du), initial=0.0) < 1e-13 * max(1.0, self.length):
                break
        return u

    @property
    def duration(self) -> float:
        return self._arc / self.speed

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = _times(t)
        tau = np.clip(tt, 0.0, self.duration)
        u = self._along(self.speed * tau)
        k, amp, v = self._k, self.amplitude, self.speed
        c, sn = np.cos(k * u), np.sin(k * u)
        y0 = amp * sn
        y1 = amp * k * c  # dY/du
        y2 = -amp * k**2 * sn
        y3 = -amp * k**3 * c
        a2 = (amp * k) ** 2
        g = np.sqrt(1.0 + a2 * c**2)
        q_u = -a2 * k * np.sin(2.0 * k * u)
        q_uu = -2.0 * a2 * k**2 * np.cos(2.0 * k * u)
        g_u = q_u / (2.0 * g)
        g_uu = q_uu / (2.0 * g) - q_u**2 / (4.0 * g**3)
        w = v / g  # du/dt
        w_u = -v * g_u / g**2
        w_uu = -v * (g_uu / g**2 - 2.0 * g_u**2 / g**3)
        u1 = w
        u2 = w_u * w
        u3 = (w_uu * w + w_u**2) * w
        # along-track / cross-track derivatives (Faa di Bruno)
        xs = np.stack([u, u1, u2, u3])
        ys = np.stack(
            [
                y0,
                y1 * u1,
                y2 * u1**2 + y1 * u2,
                y3 * u1**3 + 3.0 * y2 * u1 * u2 + y1 * u3,
            ]
        )
        ch, sh = math.cos(self.heading), math.sin(self.heading)
        world = np.stack([ch * xs - sh * ys, sh * xs + ch * ys, np.zeros_like(xs)], axis=-1)
        pos = self.start + world[0]
        vel, acc, jerk = world[1], world[2], world[3]
        yaw = self.heading + np.arctan(y1)
        rate, racc = _heading_rates(vel, acc, jerk)
        at_rest = (tt < 0.0) | (tt > self.duration)
        return _finish(tt, pos, vel, acc, jerk, yaw, rate, racc, at_rest=at_rest)


_LINE, _ARC = 0, 1


@dataclass(frozen=True, eq=False)
class Waypoints(Path):
    """Straight segments through ``points`` (K, 3) [m] at constant ``speed`` [m/s], with
    circular-arc corner blends.

    At each interior waypoint the two segments are joined by a circular arc tangent to both
    (in their common plane) of radius speed^2 / ``max_accel`` [m/s^2], shrunk where the
    segments are too short to fit it (the arc may use at most half of a segment shared with
    another corner, all of one that is not).  Properties: the speed is exactly ``speed``
    everywhere; the velocity is continuous; the acceleration is bounded (speed^2 / radius,
    at most ``max_accel`` unless an arc was shrunk) but jumps where an arc meets a straight
    segment; the reported jerk is the derivative inside each piece (the steps at the joins
    are not represented).  The path passes a corner at radius (1/cos(alpha/2) - 1) from the
    waypoint, alpha being the turn angle, and goes exactly through the first and last ones.

    With ``loop=True`` the last point connects back to the first, every point gets a corner
    and the path repeats forever (``duration`` = inf; it starts where the corner at
    ``points[0]`` ends, on the first segment).  A turn of (almost) 180 degrees cannot be
    blended and is refused.  Headings of purely vertical segments hold the previous heading.
    """

    points: np.ndarray
    speed: float = field(kw_only=True)
    loop: bool = field(default=False, kw_only=True)
    max_accel: float = field(default=3.0, kw_only=True)
    _t0: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _kind: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _p0: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _u: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _n: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _r: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _ref: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros(0))
    _period: float = field(init=False, repr=False, default=0.0)
    _lap_turn: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ConfigError(f"waypoints must have shape (K, 3); got {pts.shape}")
        loop = bool(self.loop)
        need = 3 if loop else 2
        if pts.shape[0] < need:
            raise ConfigError(
                f"Waypoints needs at least {need} points{' with loop=True' if loop else ''}; "
                f"got {pts.shape[0]}"
            )
        if not np.isfinite(pts).all():
            i = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
            raise ConfigError(f"waypoint {i} is not finite: {pts[i].tolist()}")
        speed = _scalar("waypoint speed [m/s]", self.speed, low=0.0)
        max_accel = _scalar("waypoint max_accel [m/s^2]", self.max_accel, low=0.0)
        k = pts.shape[0]
        nseg = k if loop else k - 1
        seg_end = np.array([(i + 1) % k for i in range(nseg)])
        delta = pts[seg_end] - pts[:nseg]
        seg_len = np.linalg.norm(delta, axis=1)
        for i in range(nseg):
            if seg_len[i] <= 1e-9:
                raise ConfigError(
                    f"waypoints {i} and {int(seg_end[i])} coincide; consecutive points must "
                    "differ" + (" (with loop=True do not repeat the first point)" if loop else "")
                )
        u = delta / seg_len[:, None]
        # corners: at point j between segment j-1 (in) and j (out)
        corners = list(range(k)) if loop else list(range(1, k - 1))
        tan_len = {}
        radius = {}
        for j in corners:
            u_in, u_out = u[(j - 1) % nseg], u[j % nseg]
            cosang = float(np.clip(u_in @ u_out, -1.0, 1.0))
            alpha = math.acos(cosang)
            if alpha < 1e-9:
                tan_len[j], radius[j] = 0.0, math.inf
                continue
            if alpha > math.pi - 1e-6:
                raise ConfigError(
                    f"waypoint {j} reverses the direction of travel (turn of "
                    f"{math.degrees(alpha):.1f} deg); a reversal cannot be blended at speed"
                )
            rad = speed**2 / max_accel
            length = rad * math.tan(alpha / 2.0)

            def share(seg: int, other_end: int) -> float:
                has_corner = other_end in corners
                return seg_len[seg] * (0.5 if has_corner else 1.0)

            s_in = (j - 1) % nseg
            s_out = j % nseg
            limit = min(share(s_in, s_in % k), share(s_out, int(seg_end[s_out])))
            if length > limit:
                length = limit
                rad = length / math.tan(alpha / 2.0)
            tan_len[j], radius[j] = length, rad

        t0: list[float] = []
        kind: list[int] = []
        p0: list[np.ndarray] = []
        uu: list[np.ndarray] = []
        nn: list[np.ndarray] = []
        rr: list[float] = []
        clock = 0.0

        def add(
            kd: int, start: np.ndarray, ud: np.ndarray, nd: np.ndarray, rd: float, length: float
        ) -> None:
            nonlocal clock
            if length <= 1e-12:
                return
            t0.append(clock)
            kind.append(kd)
            p0.append(start)
            uu.append(ud)
            nn.append(nd)
            rr.append(rd)
            clock += length / speed

        def add_corner(j: int) -> None:
            length = tan_len.get(j, 0.0)
            if length <= 0.0:
                return
            u_in, u_out = u[(j - 1) % nseg], u[j % nseg]
            perp = u_out - (u_in @ u_out) * u_in
            perp /= np.linalg.norm(perp)
            rad = radius[j]
            alpha = math.acos(float(np.clip(u_in @ u_out, -1.0, 1.0)))
            t1 = pts[j] - length * u_in
            add(_ARC, t1 + rad * perp, u_in, perp, rad, rad * alpha)

        for i in range(nseg):
            a_end = tan_len.get(i, 0.0)
            b_end = tan_len.get(int(seg_end[i]), 0.0)
            add(_LINE, pts[i] + a_end * u[i], u[i], np.zeros(3), 0.0, seg_len[i] - a_end - b_end)
            if loop or int(seg_end[i]) != k - 1:
                add_corner(int(seg_end[i]))
        # reference headings, unwrapped piece after piece
        raw_seg = np.arctan2(u[:, 1], u[:, 0])
        horiz = np.hypot(u[:, 0], u[:, 1]) > 1e-9
        first = int(np.argmax(horiz)) if horiz.any() else -1
        prev = float(raw_seg[first]) if first >= 0 else 0.0
        refs: list[float] = []
        for kd, ud in zip(kind, uu, strict=True):
            if kd == _LINE and math.hypot(ud[0], ud[1]) > 1e-9:
                prev = prev + float(_wrap(math.atan2(ud[1], ud[0]) - prev))
            refs.append(prev)  # an arc's reference is its entry heading
        lap_turn = 0.0
        if loop:
            # after one lap the path flies along segment 0 again: carry the heading through
            # the closing piece onto u[0] and count the whole turns
            h_end = refs[-1]
            if horiz[0]:
                h_end = h_end + float(_wrap(raw_seg[0] - h_end))
            lap_turn = 2.0 * math.pi * round((h_end - refs[0]) / (2.0 * math.pi))
        for name, value in (
            ("points", pts),
            ("speed", speed),
            ("loop", loop),
            ("max_accel", max_accel),
            ("_t0", np.array(t0)),
            ("_kind", np.array(kind)),
            ("_p0", np.array(p0)),
            ("_u", np.array(uu)),
            ("_n", np.array(nn)),
            ("_r", np.array(rr)),
            ("_ref", np.array(refs)),
            ("_period", clock),
            ("_lap_turn", lap_turn),
        ):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def duration(self) -> float:
        return math.inf if self.loop else self._period

    @property
    def knots(self) -> np.ndarray:
        """[s] start times of the pieces (straight segments and arcs), shape (P,).

        The acceleration may jump at these times; elsewhere every derivative is smooth.
        """
        return self._t0

    @property
    def period(self) -> float:
        """[s] time to fly the whole polyline once (one lap when ``loop``)."""
        return self._period

    def sample(self, t: float | np.ndarray) -> PathSample:
        tt = _times(t)
        if self.loop:
            laps = np.floor(np.maximum(tt, 0.0) / self._period)
            tau = np.maximum(tt, 0.0) - laps * self._period
        else:
            laps = np.zeros(tt.shape)
            tau = np.clip(tt, 0.0, self._period)
        idx = np.clip(np.searchsorted(self._t0, tau, side="right") - 1, 0, self._t0.size - 1)
        v = self.speed
        sig = (tau - self._t0[idx])[..., None] * v  # arc length inside the piece
        kind = self._kind[idx][..., None]
        p0, u, n = self._p0[idx], self._u[idx], self._n[idx]
        r = self._r[idx][..., None]
        is_arc = kind == _ARC
        r_safe = np.where(is_arc, r, 1.0)
        phi = np.where(is_arc, sig / r_safe, 0.0)
        c, s = np.cos(phi), np.sin(phi)
        pos_arc = p0 - r_safe * c * n + r_safe * s * u
        pos_line = p0 + sig * u
        pos = np.where(is_arc, pos_arc, pos_line)
        vel = np.where(is_arc, v * (s * n + c * u), v * u)
        acc = np.where(is_arc, v**2 / r_safe * (c * n - s * u), 0.0)
        jerk = np.where(is_arc, v**3 / r_safe**2 * (-s * n - c * u), 0.0)
        ref = self._ref[idx]
        vh = np.hypot(vel[..., 0], vel[..., 1])
        raw = np.arctan2(vel[..., 1], vel[..., 0])
        yaw = np.where(vh > _EPS_SPEED, ref + _wrap(raw - ref), ref) + laps * self._lap_turn
        rate, racc = _heading_rates(vel, acc, jerk)
        at_rest = tt < 0.0 if self.loop else (tt < 0.0) | (tt > self._period)
        return _finish(tt, pos, vel, acc, jerk, yaw, rate, racc, at_rest=at_rest)


class StepSchedule:
    """Step references for step-response experiments (the paper's Figs. 4-5).

    Every drone is asked, from time ``times[k]`` on, to hold its start position
    plus ``offsets[k]`` and its start heading plus ``yaw[k]``: raw steps, with
    no formation, potential field or smoothing in between.

    Args:
        times: ``(K,)`` switching times [s], increasing.
        offsets: ``(K, 3)`` position offsets from the start [m].
        yaw: ``(K,)`` heading offsets [rad].
    """

    def __init__(self, times: np.ndarray, offsets: np.ndarray, yaw: np.ndarray) -> None:
        self.times, self.offsets, self.yaw = times, offsets, yaw

    @classmethod
    def from_rows(cls, rows: np.ndarray) -> StepSchedule:
        """From ``(K, 5)`` rows ``[t, dx, dy, dz, dyaw_deg]`` (``leader.steps``)."""
        return cls(rows[:, 0], rows[:, 1:4], np.deg2rad(rows[:, 4]))

    def reference(self, t: float, start: np.ndarray, yaw0: np.ndarray) -> Reference:
        """The references at time ``t`` [s] for drones starting at ``start`` ``(N, 3)``."""
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        n = start.shape[0]
        offset = self.offsets[k] if k >= 0 else np.zeros(3)
        dyaw = self.yaw[k] if k >= 0 else 0.0
        return Reference(
            pos=start + offset,
            vel=np.zeros((n, 3)),
            acc=np.zeros((n, 3)),
            yaw=yaw0 + dyaw,
            yaw_rate=np.zeros(n),
        )


# --------------------------------------------------------------------------------------------
# the registry of leader paths
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PathContext:
    """Where the leader starts, for a path's factory.

    Attributes:
        start: ``(3,)`` the leader's start position [m].
        yaw: the leader's start heading [rad].
        speed: ``leader.speed``, the cruise speed [m/s].
    """

    start: np.ndarray
    yaw: float
    speed: float


@dataclass(frozen=True)
class PathType:
    """A registered leader path.

    Attributes:
        settings: its settings dataclass (the ``leader`` keys besides ``path``, ``speed``
            and ``yaw``).
        build: ``(settings, context) -> Path | StepSchedule | None``; None: fly to the target.
        needs_target: the mission must have a ``target`` section.
    """

    settings: type
    build: Callable[[Any, PathContext], Path | StepSchedule | None]
    needs_target: bool = False


#: Leader paths by mission name (``leader.path``).
LEADER_PATHS: Registry[PathType] = Registry("leader path")


@dataclass(frozen=True)
class TargetSettings:
    """``path: target``: the leader flies to the target (no keys of its own)."""


@dataclass(frozen=True)
class HoverSettings:
    """``path: hover``: the leader holds its start (no keys of its own)."""


@dataclass(frozen=True, kw_only=True, eq=False)
class WaypointSettings:
    """``path: waypoints`` (see :class:`Waypoints`).

    Attributes:
        points: ``(K, 3)`` [m]; the path starts at the leader's start (prepended unless
            ``points`` starts there).
        loop: fly back to the first point and repeat forever.
        max_accel: corner blends' acceleration [m/s^2] > 0.
    """

    points: np.ndarray
    loop: bool = False
    max_accel: float = 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", check_array(self.points, "points", (None, 3)))
        object.__setattr__(self, "loop", check_boolean(self.loop, "loop"))
        object.__setattr__(
            self, "max_accel", check_number(self.max_accel, "max_accel", positive=True)
        )


@dataclass(frozen=True, kw_only=True)
class SPathSettings:
    """``path: s_path`` (see :class:`SPath`): the S starts at the leader's start.

    Attributes:
        length: along-track extent [m] > 0.
        amplitude: cross-track amplitude [m].
        wavelength: [m] > 0 (one wavelength gives an S).
        heading: direction of the along-track axis [rad].
    """

    length: float
    amplitude: float
    wavelength: float
    heading: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", check_number(self.length, "length", positive=True))
        object.__setattr__(self, "amplitude", check_number(self.amplitude, "amplitude"))
        wavelength = check_number(self.wavelength, "wavelength", positive=True)
        object.__setattr__(self, "wavelength", wavelength)
        object.__setattr__(self, "heading", check_number(self.heading, "heading"))


@dataclass(frozen=True, kw_only=True)
class SpiralSettings:
    """``path: spiral`` (see :class:`Spiral`), flown counter-clockwise at ``leader.speed``.

    Attributes:
        radius: [m] > 0; the leader starts on the circle at ``start_angle``.
        climb_rate: [m/s] (0: a circle).
        start_angle: [rad] the leader's angle about the centre at the start.
        duration: [s] > 0 when the path ends (``inf``: never).
    """

    radius: float
    climb_rate: float = 0.0
    start_angle: float = 0.0
    duration: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))
        object.__setattr__(self, "climb_rate", check_number(self.climb_rate, "climb_rate"))
        object.__setattr__(self, "start_angle", check_number(self.start_angle, "start_angle"))
        if not (isinstance(self.duration, float) and self.duration == math.inf):
            dur = check_number(self.duration, "duration", positive=True)
            object.__setattr__(self, "duration", dur)


@dataclass(frozen=True, kw_only=True, eq=False)
class StepSettings:
    """``path: steps``: raw step references (see :class:`StepSchedule`).

    Attributes:
        steps: ``(K, 5)`` rows ``[t, dx, dy, dz, dyaw_deg]``: from time t [s] on, hold the
            start plus (dx, dy, dz) [m] and the start heading plus dyaw_deg [deg]; t >= 0,
            rising.
    """

    steps: np.ndarray

    def __post_init__(self) -> None:
        rows = check_array(self.steps, "steps", (None, 5))
        if rows.shape[0] == 0 or np.any(np.diff(rows[:, 0]) <= 0) or rows[0, 0] < 0:
            raise ConfigError("steps: need rows [t, dx, dy, dz, dyaw_deg] with t >= 0 rising")
        object.__setattr__(self, "steps", rows)


def _waypoints(s: WaypointSettings, ctx: PathContext) -> Path:
    pts = s.points
    if pts.shape[0] == 0 or not np.allclose(pts[0], ctx.start):
        pts = np.vstack([ctx.start, pts])  # the path starts where the leader is
    return Waypoints(pts, speed=ctx.speed, loop=s.loop, max_accel=s.max_accel)


def _spiral(s: SpiralSettings, ctx: PathContext) -> Path:
    # the leader starts on the circle at start_angle, not at its centre
    a = s.start_angle
    center = ctx.start - s.radius * np.array([math.cos(a), math.sin(a), 0.0])
    return Spiral(
        center,
        radius=s.radius,
        speed=ctx.speed,
        climb_rate=s.climb_rate,
        start_angle=a,
        duration=s.duration,
    )


LEADER_PATHS.register("target", PathType(TargetSettings, lambda s, c: None, needs_target=True))
LEADER_PATHS.register("hover", PathType(HoverSettings, lambda s, c: Hover(c.start, yaw=c.yaw)))
LEADER_PATHS.register("waypoints", PathType(WaypointSettings, _waypoints))
LEADER_PATHS.register(
    "s_path",
    PathType(
        SPathSettings,
        lambda s, c: SPath(
            c.start,
            speed=c.speed,
            length=s.length,
            amplitude=s.amplitude,
            wavelength=s.wavelength,
            heading=s.heading,
        ),
    ),
)
LEADER_PATHS.register("spiral", PathType(SpiralSettings, _spiral))
LEADER_PATHS.register("steps", PathType(StepSettings, lambda s, c: StepSchedule.from_rows(s.steps)))
