"""Tests of mjswarm.planning.paths: analytic derivatives, geometry, speeds and validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.planning.paths import GoTo, Hover, Path, SPath, Spiral, Waypoints

H = 1e-5  # finite-difference step [s]


def _check_derivatives(path: Path, t: np.ndarray, *, atol: float = 1e-5) -> None:
    """vel, acc, jerk, yaw_rate, yaw_acc against central differences of pos, yaw, ..."""
    s = path.sample(t)
    p, m = path.sample(t + H), path.sample(t - H)
    scale = 1.0 + max(np.abs(s.vel).max(), np.abs(s.acc).max(), np.abs(s.jerk).max())
    np.testing.assert_allclose((p.pos - m.pos) / (2 * H), s.vel, atol=atol * scale)
    np.testing.assert_allclose((p.vel - m.vel) / (2 * H), s.acc, atol=atol * scale)
    np.testing.assert_allclose((p.acc - m.acc) / (2 * H), s.jerk, atol=atol * scale)
    np.testing.assert_allclose((p.yaw - m.yaw) / (2 * H), s.yaw_rate, atol=atol * scale)
    np.testing.assert_allclose((p.yaw_rate - m.yaw_rate) / (2 * H), s.yaw_acc, atol=atol * scale)
    # the heading is the direction of the horizontal velocity
    moving = np.hypot(s.vel[..., 0], s.vel[..., 1]) > 1e-6
    np.testing.assert_allclose(
        np.cos(s.yaw[moving]) * s.vel[moving, 1] - np.sin(s.yaw[moving]) * s.vel[moving, 0],
        0.0,
        atol=1e-9,
    )
    assert (
        np.cos(s.yaw[moving]) * s.vel[moving, 0] + np.sin(s.yaw[moving]) * s.vel[moving, 1] > 0
    ).all()


def _away_from(t: np.ndarray, joins: np.ndarray, gap: float = 1e-3) -> np.ndarray:
    return t[np.min(np.abs(t[:, None] - joins[None, :]), axis=1) > gap]


# --------------------------------------------------------------------------------------------
# S-path
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("speed", [2.0, 5.0])
def test_spath_derivatives_and_constant_speed(speed):
    path = SPath(
        np.array([1.0, -2.0, 15.0]),
        speed=speed,
        length=60.0,
        amplitude=8.0,
        wavelength=40.0,
        heading=0.6,
    )
    t = np.linspace(0.01, path.duration - 0.01, 301)
    _check_derivatives(path, t)
    s = path.sample(t)
    np.testing.assert_allclose(np.linalg.norm(s.vel, axis=-1), speed, rtol=1e-12)
    np.testing.assert_allclose(s.pos[:, 2], 15.0)
    # exact arc length: the duration is the sine's length over the speed
    u = np.linspace(0.0, 60.0, 200001)
    k = 2 * math.pi / 40.0
    arc = np.trapezoid(np.sqrt(1 + (8.0 * k * np.cos(k * u)) ** 2), u)
    assert path.duration == pytest.approx(arc / speed, rel=1e-8)


def test_spath_geometry():
    path = SPath(np.array([0.0, 0.0, 10.0]), speed=2.0, length=40.0, amplitude=5.0, wavelength=40.0)
    s = path.sample(np.linspace(0.0, path.duration, 2001))
    np.testing.assert_allclose(s.pos[0], [0, 0, 10])
    np.testing.assert_allclose(s.pos[-1], [40, 0, 10], atol=1e-9)
    # y = A sin(2 pi x / wavelength) at every sample
    np.testing.assert_allclose(s.pos[:, 1], 5.0 * np.sin(2 * np.pi * s.pos[:, 0] / 40.0), atol=1e-9)
    assert s.pos[:, 1].max() == pytest.approx(5.0, abs=1e-4)
    assert s.pos[:, 1].min() == pytest.approx(-5.0, abs=1e-4)
    # the heading swings both ways (an "S") and starts at atan(A k)
    assert s.yaw[0] == pytest.approx(math.atan(5.0 * 2 * math.pi / 40.0))
    assert s.yaw.min() < -0.5 and s.yaw.max() > 0.5


def test_spath_holds_start_and_end_at_rest():
    path = SPath(np.array([0.0, 0.0, 10.0]), speed=2.0, length=40.0, amplitude=5.0, wavelength=40.0)
    before = path.sample(-1.0)
    after = path.sample(path.duration + 3.0)
    np.testing.assert_allclose(before.pos, [0, 0, 10])
    np.testing.assert_allclose(after.pos, [40, 0, 10], atol=1e-9)
    for s in (before, after):
        assert s.pos.shape == (3,) and np.ndim(s.yaw) == 0
        np.testing.assert_array_equal(s.vel, 0.0)
        np.testing.assert_array_equal(s.acc, 0.0)
        assert s.yaw_rate == 0.0
    assert after.yaw == pytest.approx(path.sample(path.duration).yaw)


# --------------------------------------------------------------------------------------------
# spiral
# --------------------------------------------------------------------------------------------


def test_spiral_derivatives_speed_and_unwrapped_heading():
    path = Spiral(
        np.array([5.0, 5.0, 10.0]), radius=12.0, climb_rate=0.4, speed=3.0, start_angle=0.3
    )
    t = np.linspace(0.0, 100.0, 1001)  # about 4 turns
    _check_derivatives(path, t[1:])
    s = path.sample(t)
    np.testing.assert_allclose(np.hypot(s.vel[:, 0], s.vel[:, 1]), 3.0)
    np.testing.assert_allclose(s.yaw_rate, 3.0 / 12.0)
    np.testing.assert_allclose(np.hypot(s.pos[:, 0] - 5, s.pos[:, 1] - 5), 12.0)
    np.testing.assert_allclose(s.pos[:, 2], 10.0 + 0.4 * t)
    assert s.yaw[-1] - s.yaw[0] == pytest.approx(100.0 * 3.0 / 12.0)  # continuous, > 2 pi
    assert np.abs(np.diff(s.yaw)).max() < 0.1


def test_spiral_clockwise_heading():
    path = Spiral(np.array([0.0, 0.0, 10.0]), radius=10.0, angular_rate=-0.2)
    s = path.sample(0.0)
    np.testing.assert_allclose(s.pos, [10, 0, 10])
    np.testing.assert_allclose(s.vel, [0, -2, 0], atol=1e-12)
    assert s.yaw == pytest.approx(-math.pi / 2)
    _check_derivatives(path, np.linspace(0.1, 40, 50))


def test_spiral_validation():
    with pytest.raises(ConfigError, match="exactly one"):
        Spiral(np.array([0, 0, 0]), radius=5.0)
    with pytest.raises(ConfigError, match="exactly one"):
        Spiral(np.array([0, 0, 0]), radius=5.0, speed=2.0, angular_rate=0.1)
    with pytest.raises(ConfigError, match="radius"):
        Spiral(np.array([0, 0, 0]), radius=0.0, speed=2.0)
    with pytest.raises(ConfigError, match="speed"):
        Spiral(np.array([0, 0, 0]), radius=5.0, speed=-2.0)


# --------------------------------------------------------------------------------------------
# waypoints
# --------------------------------------------------------------------------------------------

_POINTS = np.array([[0, 0, 10], [20, 0, 10], [20, 15, 12], [0, 25, 12], [-5, 5, 10.0]])


def _joins(path: Waypoints) -> np.ndarray:
    return np.asarray(path.knots)


@pytest.mark.parametrize("speed", [2.0, 4.0])
def test_waypoints_speed_derivatives_and_bounds(speed):
    path = Waypoints(_POINTS, speed=speed, max_accel=2.5)
    t = np.linspace(0.0, path.duration, 20001)
    s = path.sample(t)
    np.testing.assert_allclose(np.linalg.norm(s.vel[:-1], axis=-1), speed, rtol=1e-12)
    # velocity continuous: no step between fine samples beyond accel * dt
    dt = t[1] - t[0]
    assert np.abs(np.diff(s.vel, axis=0)).max() <= 2.5 * dt * 1.01
    assert np.linalg.norm(s.acc, axis=-1).max() <= 2.5 * (1 + 1e-9)
    np.testing.assert_allclose(s.pos[0], _POINTS[0])
    np.testing.assert_allclose(s.pos[-1], _POINTS[-1], atol=1e-9)
    _check_derivatives(path, _away_from(np.linspace(0.01, path.duration - 0.01, 400), _joins(path)))


def test_waypoints_pass_near_each_corner():
    speed, max_accel = 3.0, 3.0
    path = Waypoints(_POINTS, speed=speed, max_accel=max_accel)
    s = path.sample(np.linspace(0.0, path.duration, 40001))
    radius = speed**2 / max_accel
    for j in range(1, len(_POINTS) - 1):
        u_in = _POINTS[j] - _POINTS[j - 1]
        u_out = _POINTS[j + 1] - _POINTS[j]
        alpha = math.acos(u_in @ u_out / np.linalg.norm(u_in) / np.linalg.norm(u_out))
        cut = radius * (1 / math.cos(alpha / 2) - 1)  # corner-to-arc distance
        nearest = np.linalg.norm(s.pos - _POINTS[j], axis=1).min()
        assert nearest == pytest.approx(cut, abs=2e-3)
        assert nearest < 2.0  # the sharpest turn here is about 102 deg


def test_waypoints_short_segments_shrink_the_arc():
    pts = [[0, 0, 5], [1, 0, 5], [1, 1, 5]]
    path = Waypoints(np.array(pts), speed=2.0, max_accel=1.0)  # wants a 4 m radius, 1 m segments
    s = path.sample(np.linspace(0, path.duration, 5001))
    np.testing.assert_allclose(np.linalg.norm(s.vel[:-1], axis=-1), 2.0)
    assert np.linalg.norm(s.acc, axis=-1).max() == pytest.approx(4.0, rel=1e-6)  # r = 1 m
    np.testing.assert_allclose(s.pos[-1], pts[-1], atol=1e-9)


def test_waypoints_loop_is_periodic_with_continuous_heading():
    square = [[0, 0, 10], [10, 0, 10], [10, 10, 10], [0, 10, 10]]
    path = Waypoints(np.array(square), speed=2.0, loop=True)
    assert path.duration == math.inf
    per = path.period
    a, b = path.sample(0.7), path.sample(0.7 + 2 * per)
    np.testing.assert_allclose(a.pos, b.pos, atol=1e-9)
    np.testing.assert_allclose(a.vel, b.vel, atol=1e-9)
    assert b.yaw - a.yaw == pytest.approx(4 * math.pi)  # two left laps
    t = np.linspace(0.0, 3 * per, 30001)
    s = path.sample(t)
    assert np.abs(np.diff(s.yaw)).max() < 0.01
    assert np.abs(np.diff(s.pos, axis=0)).max() < 2.0 * (t[1] - t[0]) * 1.01
    _check_derivatives(path, _away_from(np.linspace(0.05, per - 0.05, 200), _joins(path)))
    # the corners are passed on every lap
    for corner in square:
        assert np.linalg.norm(s.pos - corner, axis=1).min() < 1.0


def test_waypoints_vertical_segment_holds_heading():
    pts = [[0, 0, 5], [10, 10, 5], [10, 10, 15], [20, 10, 15]]
    path = Waypoints(np.array(pts), speed=2.0)
    s = path.sample(np.linspace(0, path.duration, 4001))
    vertical = np.hypot(s.vel[:, 0], s.vel[:, 1]) < 1e-9
    assert vertical.any()
    np.testing.assert_allclose(s.yaw[vertical], math.pi / 4)


@pytest.mark.parametrize(
    ("points", "kwargs", "pattern"),
    [
        ([[0, 0, 0]], {}, "at least 2 points"),
        ([[0, 0, 0], [1, 0, 0]], {"loop": True}, "at least 3 points with loop"),
        ([[0, 0, 0], [np.nan, 0, 0]], {}, "waypoint 1 is not finite"),
        ([[0, 0, 0], [1, 0, 0], [1, 0, 0]], {}, "waypoints 1 and 2 coincide"),
        ([[0, 0, 0], [1, 0, 0], [0, 0, 0]], {}, "waypoint 1 reverses"),
        ([[0, 0, 0], [1, 0, 0]], {"speed": -1.0}, "speed"),
        ([[0, 0, 0], [1, 0, 0]], {"speed": 0.0}, "speed"),
        ([[0, 0], [1, 0]], {}, r"shape \(K, 3\)"),
        ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]], {"loop": True}, "do not repeat"),
    ],
)
def test_waypoints_validation(points, kwargs, pattern):
    kwargs = {"speed": 2.0} | kwargs
    with pytest.raises(ConfigError, match=pattern):
        Waypoints(points, **kwargs)


# --------------------------------------------------------------------------------------------
# go-to and hover
# --------------------------------------------------------------------------------------------


def test_goto_trapezoid():
    start, target = np.array([0.0, 0.0, 10.0]), np.array([30.0, 40.0, 10.0])
    path = GoTo(start, target, speed=2.5, accel=1.0)
    # 2.5 s accelerating over 3.125 m, cruise over 43.75 m, 2.5 s braking
    assert path.duration == pytest.approx(2 * 2.5 + 43.75 / 2.5)
    t = np.linspace(-1.0, path.duration + 1.0, 5001)
    s = path.sample(t)
    speed = np.linalg.norm(s.vel, axis=-1)
    assert speed.max() == pytest.approx(2.5)
    assert np.linalg.norm(s.acc, axis=-1).max() == pytest.approx(1.0)
    np.testing.assert_allclose(s.pos[-1], target)
    np.testing.assert_allclose(s.pos[0], start)
    np.testing.assert_allclose(s.yaw, math.atan2(40, 30))
    assert np.abs(np.diff(speed)).max() <= 1.0 * (t[1] - t[0]) * 1.01  # continuous velocity
    mid = path.sample(path.duration / 2)
    np.testing.assert_allclose(mid.pos, (start + target) / 2, atol=1e-9)
    joins = np.array([0.0, 2.5, path.duration - 2.5, path.duration])
    _check_derivatives(path, _away_from(np.linspace(0.01, path.duration, 300), joins))


def test_goto_triangle_and_vertical():
    path = GoTo(np.array([0, 0, 0]), np.array([4, 0, 0]), speed=10.0, accel=1.0)
    assert path.duration == pytest.approx(4.0)  # peak speed sqrt(a d) = 2 m/s
    assert np.linalg.norm(path.sample(2.0).vel) == pytest.approx(2.0)
    up = GoTo(np.array([0, 0, 0]), np.array([0, 0, 5]), speed=2.0, accel=1.0, yaw=0.7)
    assert up.sample(1.0).yaw == pytest.approx(0.7)
    np.testing.assert_allclose(up.sample(100.0).pos, [0, 0, 5])
    with pytest.raises(ConfigError, match="speed"):
        GoTo(np.array([0, 0, 0]), np.array([1, 0, 0]), speed=-1.0, accel=1.0)
    with pytest.raises(ConfigError, match="accel"):
        GoTo(np.array([0, 0, 0]), np.array([1, 0, 0]), speed=1.0, accel=0.0)
    with pytest.raises(ConfigError, match="finite"):
        GoTo(np.array([0, 0, np.nan]), np.array([1, 0, 0]), speed=1.0, accel=1.0)


def test_hover():
    path = Hover(np.array([1.0, 2.0, 3.0]), yaw=0.5)
    s = path.sample(np.array([0.0, 10.0, 1e6]))
    np.testing.assert_array_equal(s.pos, [[1, 2, 3]] * 3)
    np.testing.assert_array_equal(s.vel, 0.0)
    np.testing.assert_array_equal(s.yaw, 0.5)
    assert path.duration == math.inf
    with pytest.raises(ConfigError, match="3-vector"):
        Hover(np.array([1.0, 2.0]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: SPath(np.array([0, 0, 0]), speed=-2.0, length=10, amplitude=1, wavelength=10),
        lambda: SPath(np.array([0, 0, 0]), speed=2.0, length=-10, amplitude=1, wavelength=10),
        lambda: SPath(np.array([0, 0, 0]), speed=2.0, length=10, amplitude=np.nan, wavelength=10),
        lambda: SPath(np.array([0, 0, 0]), speed=2.0, length=10, amplitude=1, wavelength=0),
        lambda: SPath(np.array([0, np.inf, 0]), speed=2.0, length=10, amplitude=1, wavelength=10),
    ],
)
def test_spath_validation(make):
    with pytest.raises(ConfigError):
        make()


def test_sample_shapes_broadcast():
    path = Spiral(np.array([0, 0, 10]), radius=5.0, speed=2.0)
    s = path.sample(np.zeros((4, 5)))
    assert s.pos.shape == (4, 5, 3) and s.jerk.shape == (4, 5, 3)
    assert s.yaw.shape == (4, 5) and s.yaw_acc.shape == (4, 5)
    one = path.sample(1.0)
    assert one.pos.shape == (3,) and isinstance(float(one.yaw_rate), float)
