"""Tests of the potential-field planner (mjswarm.planning.apf)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from mjswarm.errors import ConfigError
from mjswarm.planning import apf, avoidance
from mjswarm.planning.apf import APFSettings

DRONE_R = 0.33
SETTINGS = APFSettings()


def _random_unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _scene(seed: int, n: int = 12, m: int = 4, moving: bool = True):
    """Obstacles and drones placed inside the influence zone of one obstacle each."""
    rng = np.random.default_rng(seed)
    obs_pos = rng.uniform(-20.0, 20.0, size=(m, 3))
    obs_radius = rng.uniform(1.5, 2.0, size=m)
    obs_vel = rng.normal(scale=1.5, size=(m, 3)) if moving else np.zeros((m, 3))
    host = rng.integers(0, m, size=n)
    b = obs_radius[host] + DRONE_R + SETTINGS.margin
    clearance = rng.uniform(0.3, SETTINGS.influence - 0.3, size=n)
    pos = obs_pos[host] + _random_unit(rng, n) * (b + clearance)[:, None]
    vel = rng.normal(scale=2.0, size=(n, 3))
    return pos, vel, obs_pos, obs_vel, obs_radius


def _fd_gradient(fun, pos: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of ``fun(pos)[i]`` w.r.t. ``pos[i]`` for every drone ``i``."""
    grad = np.zeros_like(pos)
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        grad[:, k] = (fun(pos + step) - fun(pos - step)) / (2.0 * h)
    return grad


def _assert_grad_close(analytic: np.ndarray, numeric: np.ndarray) -> None:
    scale = max(1.0, float(np.abs(numeric).max()))
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-6 * scale)


# --------------------------------------------------------------------------- gradients


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_classic_gradient_matches_finite_differences(seed: int) -> None:
    pos, _, obs_pos, _, obs_radius = _scene(seed)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    u = apf.classic_potential(pos, obs_pos, obs_radius, **kw)
    assert np.all(u > 0.0)  # every drone is inside some influence zone
    numeric = _fd_gradient(lambda p: apf.classic_potential(p, obs_pos, obs_radius, **kw), pos)
    _assert_grad_close(apf.classic_gradient(pos, obs_pos, obs_radius, **kw), numeric)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("moving", [False, True])
def test_improved_gradient_matches_finite_differences(seed: int, moving: bool) -> None:
    pos, vel, obs_pos, obs_vel, obs_radius = _scene(seed, moving=moving)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    u = apf.improved_potential(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
    assert np.all(u > 0.0)
    numeric = _fd_gradient(
        lambda p: apf.improved_potential(p, vel, obs_pos, obs_vel, obs_radius, **kw), pos
    )
    analytic = apf.improved_gradient(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
    _assert_grad_close(analytic, numeric)


def test_improved_gradient_with_capped_focus_matches_finite_differences() -> None:
    settings = replace(SETTINGS, k_v=2.0, c_max=1.0)  # every focus is capped
    pos, vel, obs_pos, obs_vel, obs_radius = _scene(7)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": settings}
    ell = apf.ellipse_foci(
        pos, vel[:, None, :] - obs_vel[None], np.ones(len(obs_pos)), settings=settings
    )
    assert np.allclose(ell.c, 1.0)
    numeric = _fd_gradient(
        lambda p: apf.improved_potential(p, vel, obs_pos, obs_vel, obs_radius, **kw), pos
    )
    analytic = apf.improved_gradient(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
    _assert_grad_close(analytic, numeric)


def test_gradient_inside_epsilon_is_finite_and_keeps_pushing_out() -> None:
    obs_pos = np.zeros((1, 3))
    obs_radius = np.array([1.5])
    b = 1.5 + DRONE_R + SETTINGS.margin
    # Clearances below epsilon and even inside the safety surface.
    depth = np.array([0.5, 0.0, -0.2, -1.0]) * SETTINGS.epsilon
    pos = np.stack([b + depth, np.zeros(4), np.zeros(4)], axis=1)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    u = apf.classic_potential(pos, obs_pos, obs_radius, **kw)
    g = apf.classic_gradient(pos, obs_pos, obs_radius, **kw)
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(g))
    assert np.all(np.diff(u) > 0.0)  # still growing deeper in
    assert np.all(g[:, 0] < 0.0)  # -grad points away from the obstacle (+x)
    np.testing.assert_allclose(g[:, 0], g[0, 0])  # saturated force
    numeric = _fd_gradient(lambda p: apf.classic_potential(p, obs_pos, obs_radius, **kw), pos)
    _assert_grad_close(g, numeric)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_agent_gradient_matches_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1.5, 1.5, size=(8, 3))
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    assert np.count_nonzero(apf.agent_potential(pos, **kw)) >= 4
    grad = np.zeros_like(pos)
    h = 1e-6
    for i in range(len(pos)):  # U_i moves only with p_i; the other drones stay put
        for k in range(3):
            plus, minus = pos.copy(), pos.copy()
            plus[i, k] += h
            minus[i, k] -= h
            grad[i, k] = (
                apf.agent_potential(plus, **kw)[i] - apf.agent_potential(minus, **kw)[i]
            ) / (2 * h)
    _assert_grad_close(apf.agent_gradient(pos, **kw), grad)


# --------------------------------------------------------------------------- by hand


def _khatib_by_hand(s: float, gain: float, x0: float, eps: float) -> tuple[float, float]:
    """Khatib's U and dU/ds at clearance ``s``, with the tangent line below ``eps``."""
    if s >= x0:
        return 0.0, 0.0
    sc = max(s, eps)
    u = 0.5 * gain * (1.0 / sc - 1.0 / x0) ** 2
    du = -gain * (1.0 / sc - 1.0 / x0) / sc**2
    return (u + du * (s - eps) if s < eps else u), du


def test_classic_field_of_one_sphere_by_hand() -> None:
    # a drone 3 m from the centre of a 1.5 m sphere: clearance 3 - 1.5 - 0.33 - 0.3 = 0.87 m
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    pos, obs, r = np.array([[3.0, 0.0, 10.0]]), np.array([[0.0, 0.0, 10.0]]), np.array([1.5])
    inv = 1.0 / 0.87 - 1.0 / 3.5
    assert apf.classic_potential(pos, obs, r, **kw)[0] == pytest.approx(2.0 * inv**2, rel=1e-12)
    want = [-4.0 * inv / 0.87**2, 0.0, 0.0]
    np.testing.assert_allclose(apf.classic_gradient(pos, obs, r, **kw)[0], want, rtol=1e-12)
    # 0.02 m deep inside epsilon (0.05 m): the tangent line at epsilon
    pos = np.array([[2.13 + 0.02, 0.0, 10.0]])
    inv = 1.0 / 0.05 - 1.0 / 3.5
    u = 2.0 * inv**2 + (-4.0 * inv / 0.05**2) * (0.02 - 0.05)
    assert apf.classic_potential(pos, obs, r, **kw)[0] == pytest.approx(u, rel=1e-9)
    # beyond the influence distance: nothing
    far = np.array([[2.13 + 3.5 + 1e-9, 0.0, 10.0]])
    assert apf.classic_potential(far, obs, r, **kw)[0] == 0.0
    np.testing.assert_array_equal(apf.classic_gradient(far, obs, r, **kw), 0.0)


@pytest.mark.parametrize("where", ["ahead", "beside"])
def test_improved_field_of_one_sphere_by_hand(where: str) -> None:
    # a drone at the origin flying +x at 2 m/s, a resting 1.5 m sphere 4 m ahead or beside:
    # c = k_v |v| = 1 m, foci at (+-1, 0, 0), b = 2.13 m, a = sqrt(b^2 + c^2)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    pos, vel = np.zeros((1, 3)), np.array([[2.0, 0.0, 0.0]])
    a = math.sqrt(2.13**2 + 1.0)
    if where == "ahead":
        obs = np.array([[4.0, 0.0, 0.0]])
        s = (3.0 + 5.0) / 2.0 - a  # focal distances 3 and 5
    else:
        obs = np.array([[0.0, 4.0, 0.0]])
        s = math.sqrt(17.0) - a  # both foci sqrt(1 + 16) from the centre
    u, du = _khatib_by_hand(s, SETTINGS.k_rep, SETTINGS.influence, SETTINGS.epsilon)
    assert u > 0.0
    # d s / d p: the mean of the unit vectors from the centre to the foci
    mean_unit = [-1.0, 0.0, 0.0] if where == "ahead" else [0.0, -4.0 / math.sqrt(17.0), 0.0]
    args = (pos, vel, obs, np.zeros((1, 3)), np.array([1.5]))
    assert apf.improved_potential(*args, **kw)[0] == pytest.approx(u, rel=1e-12)
    np.testing.assert_allclose(
        apf.improved_gradient(*args, **kw)[0], du * np.array(mean_unit), rtol=1e-12, atol=1e-15
    )


def test_agent_field_of_two_drones_by_hand() -> None:
    # 1.5 m apart along x: clearance 1.5 - 2 * 0.33 - 0.3 = 0.54 m, both feel it
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    pos = np.array([[0.0, 0.0, 2.0], [1.5, 0.0, 2.0]])
    u, du = _khatib_by_hand(0.54, SETTINGS.k_agent, SETTINGS.agent_influence, SETTINGS.epsilon)
    np.testing.assert_allclose(apf.agent_potential(pos, **kw), [u, u], rtol=1e-12)
    want = [[-du, 0.0, 0.0], [du, 0.0, 0.0]]  # dU/ds times the unit vector away from the other
    np.testing.assert_allclose(apf.agent_gradient(pos, **kw), want, rtol=1e-12, atol=1e-15)


def test_desired_velocity_by_hand() -> None:
    # one drone 0.87 m clear of a sphere, its goal 10 m beyond it: the attraction saturates
    # at max_speed (3 m/s) towards the goal, the repulsion is added, and the sum saturates
    kw: dict[str, Any] = {"drone_radius": DRONE_R}
    pos, obs, r = np.array([[3.0, 0.0, 10.0]]), np.array([[0.0, 0.0, 10.0]]), np.array([1.5])
    goal = np.array([[3.0, 10.0, 10.0]])
    zero = np.zeros((1, 3))
    settings = replace(SETTINGS, field="classic")
    inv = 1.0 / 0.87 - 1.0 / 3.5
    push = 4.0 * inv / 0.87**2  # -dU/ds along +x
    raw = np.array([push, 3.0, 0.0])  # sat(k_att * 10 m along +y) + push along +x
    want = raw * min(1.0, 3.0 / np.linalg.norm(raw))
    got = avoidance.apf_velocity(pos, zero, goal, zero, obs, zero, r, settings=settings, **kw)
    np.testing.assert_allclose(got[0], want, rtol=1e-12)
    assert np.linalg.norm(got[0]) == pytest.approx(3.0, rel=1e-12)


def _semi_major_by_bisection(
    x: np.ndarray, centre: np.ndarray, axis: np.ndarray, c: float
) -> float:
    """The semi-major axis of the prolate spheroid with foci ``centre +- c axis`` through ``x``.

    Solves ``x_par^2 / A^2 + x_perp^2 / (A^2 - c^2) = 1`` for ``A > c`` by bisection (the
    left side falls as ``A`` grows): no focal distances involved.
    """
    rel = x - centre
    par = float(rel @ axis)
    perp2 = float(rel @ rel) - par * par
    lo, hi = c * (1.0 + 1e-15) + 1e-300, 1e6

    def excess(big_a: float) -> float:
        return par**2 / big_a**2 + perp2 / (big_a**2 - c**2) - 1.0

    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ellipsoidal_clearance_against_brute_force(seed: int) -> None:
    """The improved field's clearance is how far the safety spheroid's semi-major axis must
    grow (confocally) to reach the obstacle's centre: found here by bisection on the
    spheroid's equation, read back from the potential (U = k/2 (1/s - 1/X0)^2)."""
    rng = np.random.default_rng(seed)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    checked = 0
    for _ in range(40):
        pos = rng.normal(size=(1, 3))
        vel = rng.normal(scale=2.5, size=(1, 3))
        radius = rng.uniform(0.5, 2.0)
        b = radius + DRONE_R + SETTINGS.margin
        obs = pos + _random_unit(rng, 1) * rng.uniform(b + 0.3, b + 4.0)
        speed = float(np.linalg.norm(vel))
        c = min(SETTINGS.k_v * speed, SETTINGS.c_max)
        axis = vel[0] / speed
        s_brute = _semi_major_by_bisection(obs[0], pos[0], axis, c) - math.sqrt(b * b + c * c)
        if not SETTINGS.epsilon < s_brute < 0.95 * SETTINGS.influence:
            continue
        u = apf.improved_potential(pos, vel, obs, np.zeros((1, 3)), [radius], **kw)[0]
        s_field = 1.0 / (math.sqrt(2.0 * u / SETTINGS.k_rep) + 1.0 / SETTINGS.influence)
        assert s_field == pytest.approx(s_brute, rel=1e-7, abs=1e-9)
        checked += 1
    assert checked >= 15


def test_foci_of_the_safety_spheroid_against_its_surface() -> None:
    # every point of the spheroid with semi-axes (a, b, b) along u has focal distances
    # summing to 2 a: the foci ellipse_foci places are the spheroid's
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(1, 3))
    vel_rel = np.array([[[1.2, -0.4, 2.0]]])
    b = 2.4
    f1, f2, a, _, axis = apf.ellipse_foci(pos, vel_rel, np.array([b]), settings=SETTINGS)
    u = axis[0, 0]
    e1 = np.cross(u, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    theta, phi = rng.uniform(0, np.pi, 200), rng.uniform(0, 2 * np.pi, 200)
    surface = (
        pos[0]
        + a[0, 0] * np.cos(theta)[:, None] * u
        + b * np.sin(theta)[:, None] * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    )
    total = np.linalg.norm(surface - f1[0, 0], axis=1) + np.linalg.norm(surface - f2[0, 0], axis=1)
    np.testing.assert_allclose(total, 2.0 * a[0, 0], rtol=1e-12)
    assert a[0, 0] > b  # a moving spheroid: the foci apart


# --------------------------------------------------------------------------- improved vs classic


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_improved_equals_classic_at_zero_relative_speed(seed: int) -> None:
    pos, _, obs_pos, _, obs_radius = _scene(seed, moving=False)
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    u_c = apf.classic_potential(pos, obs_pos, obs_radius, **kw)
    g_c = apf.classic_gradient(pos, obs_pos, obs_radius, **kw)
    zeros_n, zeros_m = np.zeros_like(pos), np.zeros_like(obs_pos)
    common = np.random.default_rng(seed).normal(scale=3.0, size=3)
    for vel, obs_vel in [
        (zeros_n, zeros_m),  # both at rest
        (np.tile(common, (len(pos), 1)), np.tile(common, (len(obs_pos), 1))),  # same velocity
    ]:
        u_i = apf.improved_potential(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
        g_i = apf.improved_gradient(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
        np.testing.assert_allclose(u_i, u_c, rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(g_i, g_c, rtol=1e-12, atol=1e-15)


# --------------------------------------------------------------------------- ellipse geometry


def test_foci_lie_along_relative_velocity() -> None:
    rng = np.random.default_rng(11)
    n, m = 6, 5
    pos = rng.normal(size=(n, 3)) * 10.0
    vel_rel = rng.normal(size=(n, m, 3)) * 2.0
    b = rng.uniform(2.0, 3.0, size=m)
    settings = replace(SETTINGS, c_max=np.inf)
    f1, f2, a, c, axis = apf.ellipse_foci(pos, vel_rel, b, settings=settings)
    speed = np.linalg.norm(vel_rel, axis=-1)
    sep = f1 - f2
    np.testing.assert_allclose(np.cross(sep, vel_rel), 0.0, atol=1e-12)  # parallel
    assert np.all(np.einsum("nmk,nmk->nm", sep, vel_rel) > 0.0)  # f1 is the front focus
    np.testing.assert_allclose(0.5 * (f1 + f2), np.broadcast_to(pos[:, None, :], f1.shape))
    np.testing.assert_allclose(np.linalg.norm(sep, axis=-1), 2.0 * settings.k_v * speed)
    np.testing.assert_allclose(c, settings.k_v * speed)
    np.testing.assert_allclose(a, np.sqrt(b[None, :] ** 2 + c**2))
    np.testing.assert_allclose(axis, vel_rel / speed[..., None])


def test_focal_distance_is_capped_and_vanishes_at_rest() -> None:
    settings = replace(SETTINGS, k_v=1.0, c_max=0.8)
    pos = np.zeros((1, 3))
    vel_rel = np.array([[[5.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    ell = apf.ellipse_foci(pos, vel_rel, np.full(3, 2.0), settings=settings)
    np.testing.assert_allclose(ell.c[0], [0.8, 0.3, 0.0])
    np.testing.assert_array_equal(ell.f1[0, 2], pos[0])
    np.testing.assert_array_equal(ell.f2[0, 2], pos[0])
    assert ell.a[0, 2] == 2.0
    assert np.all(np.isfinite(ell.axis))


# --------------------------------------------------------------------------- shape of the field


@pytest.mark.parametrize("field", ["classic", "improved"])
def test_potential_zero_beyond_influence_and_growing_toward_surface(field: str) -> None:
    obs_pos = np.array([[1.0, -2.0, 15.0]])
    obs_radius = np.array([1.8])
    obs_vel = np.array([[0.0, 1.0, 0.0]])
    b = 1.8 + DRONE_R + SETTINGS.margin
    direction = np.array([0.6, 0.0, 0.8])
    clearance = np.linspace(SETTINGS.influence + 5.0, 0.5 * SETTINGS.epsilon, 400)
    pos = obs_pos + (b + clearance)[:, None] * direction
    vel = np.zeros_like(pos)  # relative velocity (0, -1, 0): across the approach line
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    if field == "classic":
        u = apf.classic_potential(pos, obs_pos, obs_radius, **kw)
    else:
        u = apf.improved_potential(pos, vel, obs_pos, obs_vel, obs_radius, **kw)
    far = clearance > SETTINGS.influence + 1.0  # beyond any stretch by the ellipse
    assert np.all(u[far] == 0.0)
    inside = clearance < SETTINGS.influence
    assert np.all(u[inside] > 0.0)
    assert np.all(np.diff(u[u > 0.0]) > 0.0)  # strictly growing on the way in
    assert np.all(np.isfinite(u))


def test_ellipse_sees_head_on_obstacle_earlier_than_sphere() -> None:
    settings = replace(SETTINGS, k_v=0.6)
    obs_radius = np.array([1.5, 1.5])
    b = 1.5 + DRONE_R + settings.margin
    speed = 3.0
    c = settings.k_v * speed
    gain = np.sqrt(b**2 + c**2) - b  # how much farther the ellipse reaches ahead
    dist = b + settings.influence + 0.5 * gain  # classic: just outside the influence zone
    pos = np.zeros((1, 3))
    vel = np.array([[speed, 0.0, 0.0]])
    ahead = np.array([[dist, 0.0, 0.0]])
    beside = np.array([[0.0, dist, 0.0]])
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": settings}
    still = np.zeros((1, 3))
    for obs in (ahead, beside):
        assert apf.classic_potential(pos, obs, obs_radius[:1], **kw)[0] == 0.0
    u_ahead = apf.improved_potential(pos, vel, ahead, still, obs_radius[:1], **kw)[0]
    u_beside = apf.improved_potential(pos, vel, beside, still, obs_radius[:1], **kw)[0]
    assert u_ahead > 0.0
    assert u_beside <= u_ahead
    # The same holds when the obstacle does the moving (relative velocity is what counts).
    u_coming = apf.improved_potential(pos, still, ahead, -vel, obs_radius[:1], **kw)[0]
    assert u_coming == pytest.approx(u_ahead, rel=1e-12)
    # Moving together: no anticipation.
    u_together = apf.improved_potential(pos, vel, ahead, vel, obs_radius[:1], **kw)[0]
    assert u_together == 0.0


def test_beside_gets_less_than_ahead_at_every_distance() -> None:
    settings = SETTINGS
    obs_radius = np.array([2.0])
    b = 2.0 + DRONE_R + settings.margin
    dists = np.linspace(b + 0.1, b + settings.influence + 1.0, 50)
    vel = np.array([[2.5, 0.0, 0.0]])
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": settings}
    u_ahead: list[float] = []
    u_beside: list[float] = []
    for d in dists:
        for obs, store in (([[d, 0.0, 0.0]], u_ahead), ([[0.0, 0.0, d]], u_beside)):
            store.append(
                apf.improved_potential(
                    np.zeros((1, 3)), vel, obs, np.zeros((1, 3)), obs_radius, **kw
                )[0]
            )
    assert np.all(np.array(u_beside) <= np.array(u_ahead))
    assert np.any(np.array(u_beside) < np.array(u_ahead))


# --------------------------------------------------------------------------- inter-agent


def test_agent_pairs_match_all_pairs_and_a_plain_reference() -> None:
    rng = np.random.default_rng(5)
    pos = rng.uniform(-2.0, 2.0, size=(10, 3))
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    u = apf.agent_potential(pos, **kw)
    g = apf.agent_gradient(pos, **kw)
    # Plain double loop.
    u_ref = np.zeros(10)
    g_ref = np.zeros((10, 3))
    for i in range(10):
        for j in range(10):
            if i == j:
                continue
            single = apf.classic_potential(
                pos[i : i + 1],
                pos[j : j + 1],
                np.array([DRONE_R]),
                drone_radius=DRONE_R,
                settings=replace(
                    SETTINGS, k_rep=SETTINGS.k_agent, influence=SETTINGS.agent_influence
                ),
            )
            u_ref[i] += single[0]
            g_ref[i] += apf.classic_gradient(
                pos[i : i + 1],
                pos[j : j + 1],
                np.array([DRONE_R]),
                drone_radius=DRONE_R,
                settings=replace(
                    SETTINGS, k_rep=SETTINGS.k_agent, influence=SETTINGS.agent_influence
                ),
            )[0]
    assert np.count_nonzero(u_ref) > 3
    np.testing.assert_allclose(u, u_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-12)
    # Explicit candidate pairs: only the close ones, in any order, self-pairs ignored.
    ii, jj = apf.all_pairs(10)
    close = np.linalg.norm(pos[ii] - pos[jj], axis=1) < 2 * DRONE_R + SETTINGS.margin + 1.6
    assert 0 < np.count_nonzero(close) < len(ii)
    order = rng.permutation(np.count_nonzero(close))
    pi = np.concatenate([jj[close][order], [3]])  # swapped ends, shuffled, plus a self-pair
    pj = np.concatenate([ii[close][order], [3]])
    np.testing.assert_allclose(apf.agent_potential(pos, pairs=(pi, pj), **kw), u, rtol=1e-12)
    np.testing.assert_allclose(apf.agent_gradient(pos, pairs=(pi, pj), **kw), g, atol=1e-12)


def test_agent_terms_single_drone_and_coincident_drones() -> None:
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    one = np.array([[1.0, 2.0, 3.0]])
    assert apf.agent_potential(one, **kw).shape == (1,)
    np.testing.assert_array_equal(apf.agent_gradient(one, **kw), np.zeros((1, 3)))
    two = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    u = apf.agent_potential(two, **kw)
    g = apf.agent_gradient(two, **kw)
    assert np.all(np.isfinite(u)) and np.all(u > 0.0)
    assert np.all(np.isfinite(g))


def test_bad_pairs_are_rejected() -> None:
    pos = np.zeros((3, 3))
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": SETTINGS}
    with pytest.raises(ValueError, match="range"):
        apf.agent_gradient(pos, pairs=(np.array([0]), np.array([3])), **kw)
    with pytest.raises(ValueError, match="length"):
        apf.agent_gradient(pos, pairs=(np.array([0, 1]), np.array([2])), **kw)


# --------------------------------------------------------------------------- apf_velocity


def _velocity_inputs(seed: int, n: int = 30, m: int = 6):
    rng = np.random.default_rng(seed)
    pos, vel, obs_pos, obs_vel, obs_radius = _scene(seed, n=n, m=m)
    goal = rng.uniform(-40.0, 40.0, size=(n, 3))
    goal_vel = rng.normal(scale=2.0, size=(n, 3))
    return pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius


@pytest.mark.parametrize("field", ["improved", "classic", "off"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_speed_never_exceeds_max_speed(field: str, seed: int) -> None:
    settings = replace(SETTINGS, field=field, tangential=0.5, max_speed=2.5)
    args = _velocity_inputs(seed)
    v = avoidance.apf_velocity(*args, drone_radius=DRONE_R, settings=settings)
    assert v.shape == (30, 3)
    assert np.all(np.isfinite(v))
    assert np.all(np.linalg.norm(v, axis=1) <= settings.max_speed * (1 + 1e-12))
    # Most drones are far from their goal, so the limit is actually reached.
    assert np.any(np.linalg.norm(v, axis=1) > 0.99 * settings.max_speed)


def test_field_off_is_clipped_attraction() -> None:
    settings = replace(SETTINGS, field="off", max_speed=2.0)
    pos, vel, goal, goal_vel, obs_pos, obs_vel, obs_radius = _velocity_inputs(3)
    pos[1] = pos[0]  # coincident drones: no inter-agent term when the field is off
    goal[2] = pos[2] + 0.1  # one drone close to its goal (not clipped)
    goal_vel[2] = 0.0
    v = avoidance.apf_velocity(
        pos,
        vel,
        goal,
        goal_vel,
        obs_pos,
        obs_vel,
        obs_radius,
        drone_radius=DRONE_R,
        settings=settings,
    )
    want = goal_vel + settings.k_att * (goal - pos)
    speed = np.linalg.norm(want, axis=1, keepdims=True)
    want = np.where(speed > 2.0, want * 2.0 / speed, want)
    np.testing.assert_allclose(v, want, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(v[2], settings.k_att * 0.1 * np.ones(3))


def test_repulsion_pushes_away_from_obstacle() -> None:
    obs_pos = np.array([[0.0, 0.0, 10.0]])
    obs_radius = np.array([1.5])
    pos = np.array([[3.0, 0.0, 10.0]])  # clearance 3.0 - 2.13 = 0.87 m
    for field in ("classic", "improved"):
        settings = replace(SETTINGS, field=field)
        rep = avoidance.repulsion_velocity(
            pos,
            np.zeros((1, 3)),
            obs_pos,
            np.zeros((1, 3)),
            obs_radius,
            drone_radius=DRONE_R,
            settings=settings,
        )
        assert rep[0, 0] > 0.5 and abs(rep[0, 1]) < 1e-12 and abs(rep[0, 2]) < 1e-12


def test_tangential_term_is_repulsion_rotated_about_z() -> None:
    obs_pos = np.array([[0.0, 0.0, 10.0]])
    obs_radius = np.array([1.5])
    pos = np.array([[3.0, 0.0, 10.0]])
    kw: dict[str, Any] = {"drone_radius": DRONE_R}
    base = avoidance.repulsion_velocity(
        pos, np.zeros((1, 3)), obs_pos, np.zeros((1, 3)), obs_radius, settings=SETTINGS, **kw
    )
    swirl = avoidance.repulsion_velocity(
        pos,
        np.zeros((1, 3)),
        obs_pos,
        np.zeros((1, 3)),
        obs_radius,
        settings=replace(SETTINGS, tangential=0.5),
        **kw,
    )
    np.testing.assert_allclose(swirl - base, [[0.0, 0.5 * base[0, 0], 0.0]], atol=1e-12)


def test_tangential_term_leaves_collinear_trap() -> None:
    # Drone, obstacle and goal on one line with the goal right behind the obstacle.
    obs_pos = np.array([[0.0, 0.0, 10.0]])
    obs_radius = np.array([1.5])
    pos = np.array([[-3.0, 0.0, 10.0]])
    goal = np.array([[6.0, 0.0, 10.0]])
    zero = np.zeros((1, 3))
    kw: dict[str, Any] = {"drone_radius": DRONE_R}
    v0 = avoidance.apf_velocity(
        pos,
        zero,
        goal,
        zero,
        obs_pos,
        zero,
        obs_radius,
        settings=replace(SETTINGS, field="classic"),
        **kw,
    )
    v1 = avoidance.apf_velocity(
        pos,
        zero,
        goal,
        zero,
        obs_pos,
        zero,
        obs_radius,
        settings=replace(SETTINGS, field="classic", tangential=1.0),
        **kw,
    )
    assert abs(v0[0, 1]) < 1e-12  # no way out sideways without the vortex
    assert abs(v1[0, 1]) > 0.1


@pytest.mark.parametrize("field", ["improved", "classic"])
def test_no_nan_at_singular_points(field: str) -> None:
    settings = replace(SETTINGS, field=field, tangential=0.3)
    obs_pos = np.array([[0.0, 0.0, 10.0], [5.0, 0.0, 10.0]])
    obs_radius = np.array([1.5, 2.0])
    obs_vel = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    vel = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    c = settings.k_v * 1.0  # drone 0 moves at 1 m/s relative to obstacle 0
    pos = np.array(
        [
            [-c, 0.0, 10.0],  # front focus exactly on obstacle 0's centre
            [0.0, 0.0, 10.0],  # exactly on obstacle 0's centre, at rest
            [2.0, 1.0, 3.0],  # two coincident drones
            [2.0, 1.0, 3.0],
        ]
    )
    goal = pos.copy()  # and exactly on their goals
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": settings}
    v = avoidance.apf_velocity(
        pos, vel, goal, np.zeros_like(pos), obs_pos, obs_vel, obs_radius, **kw
    )
    assert np.all(np.isfinite(v))
    assert np.all(
        np.isfinite(
            apf.improved_potential(
                pos, vel, obs_pos, obs_vel, obs_radius, drone_radius=DRONE_R, settings=settings
            )
        )
    )
    assert np.all(
        np.isfinite(
            apf.classic_potential(pos, obs_pos, obs_radius, drone_radius=DRONE_R, settings=settings)
        )
    )
    assert np.all(np.linalg.norm(v, axis=1) <= settings.max_speed * (1 + 1e-12))
    # Drone 0 (focus on the centre) is still pushed back along -x by the rear focus.
    assert v[0, 0] < 0.0


@pytest.mark.parametrize("field", ["improved", "classic", "off"])
def test_no_obstacles_and_single_drone(field: str) -> None:
    settings = replace(SETTINGS, field=field)
    pos = np.array([[0.0, 0.0, 5.0]])
    goal = np.array([[1.0, 0.0, 5.0]])
    zero = np.zeros((1, 3))
    empties: list[tuple[Any, Any, Any]] = [
        (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)),
        ([], [], []),
    ]
    for empty_pos, empty_vel, empty_r in empties:
        v = avoidance.apf_velocity(
            pos,
            zero,
            goal,
            zero,
            empty_pos,
            empty_vel,
            empty_r,
            drone_radius=DRONE_R,
            settings=settings,
        )
        np.testing.assert_allclose(v, [[settings.k_att, 0.0, 0.0]])
    kw: dict[str, Any] = {"drone_radius": DRONE_R, "settings": settings}
    assert apf.classic_potential(pos, np.zeros((0, 3)), np.zeros(0), **kw).shape == (1,)
    assert apf.improved_gradient(
        pos, zero, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), **kw
    ).shape == (1, 3)


def test_limit_acceleration() -> None:
    settings = replace(SETTINGS, max_acc=2.0)
    v_prev = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    v_des = np.array([[1.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    v = apf.limit_acceleration(v_des, v_prev, 0.5, settings=settings)
    np.testing.assert_allclose(v, [[1.0, 0.0, 0.0], [0.6, 0.8, 0.0]])
    with pytest.raises(ValueError):
        apf.limit_acceleration(v_des, v_prev, 0.0, settings=settings)


def test_large_swarm_is_batched() -> None:
    rng = np.random.default_rng(0)
    n, m = 300, 15
    pos = rng.uniform(-30.0, 30.0, size=(n, 3))
    obs_pos = rng.uniform(-30.0, 30.0, size=(m, 3))
    v = avoidance.apf_velocity(
        pos,
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        obs_pos,
        rng.normal(size=(m, 3)),
        np.full(m, 1.8),
        drone_radius=DRONE_R,
        settings=SETTINGS,
    )
    assert v.shape == (n, 3) and v.dtype == np.float64 and np.all(np.isfinite(v))


# --------------------------------------------------------------------------- settings


def test_default_settings_are_valid_and_frozen() -> None:
    s = APFSettings()
    assert s.field == "improved"
    assert s.tangential == 0.0
    with pytest.raises(AttributeError):
        s.k_att = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        APFSettings("classic")  # type: ignore[misc]  # keyword-only


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"field": "elliptic"}, "field.*'improved', 'classic', 'off'"),
        ({"k_rep": -1.0}, "k_rep"),
        ({"k_att": float("nan")}, "k_att"),
        ({"tangential": -0.1}, "tangential"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": -0.01}, "epsilon"),
        ({"max_speed": 0.0}, "max_speed"),
        ({"influence": float("inf")}, "influence"),
        ({"influence": 0.01}, "influence"),
        ({"k_v": "fast"}, "k_v"),
        ({"margin": True}, "margin"),
    ],
)
def test_invalid_settings_raise_config_error(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        APFSettings(**kwargs)
    assert "\n" not in str(info.value)


def test_infinite_focal_cap_is_allowed() -> None:
    assert APFSettings(c_max=float("inf")).c_max == float("inf")
