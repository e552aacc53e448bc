"""The field on exact surface distances reduces to the paper's sphere fields on spheres."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mjswarm.planning import apf
from mjswarm.planning.apf import APFSettings

R_DRONE = 0.35


def _sphere_pairs(pos, obs_pos, obs_radius, obs_vel):
    """Every drone-sphere pair as the geometry query lists it, derived by hand."""
    n, m = len(pos), len(obs_pos)
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    i, j = i.ravel(), j.ravel()
    to_obs = obs_pos[j] - pos[i]
    centre_dist = np.linalg.norm(to_obs, axis=1)
    direction = to_obs / centre_dist[:, None]
    dist = centre_dist - obs_radius[j] - R_DRONE
    point = obs_pos[j] - obs_radius[j][:, None] * direction
    return i, dist, direction, point, obs_vel[j], obs_radius[j]


@pytest.mark.parametrize("field", ["classic", "improved"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_on_spheres_the_surface_field_is_the_sphere_field(field: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    settings = APFSettings(field=field)
    n, m = 5, 7
    pos = rng.uniform(-6, 6, size=(n, 3))
    vel = rng.normal(scale=2.0, size=(n, 3))
    obs_pos = rng.uniform(-6, 6, size=(m, 3))
    obs_vel = rng.normal(scale=1.0, size=(m, 3))
    obs_radius = rng.uniform(0.3, 2.0, size=m)
    # keep every drone outside every sphere
    gap = np.linalg.norm(pos[:, None] - obs_pos[None], axis=-1) - obs_radius - R_DRONE
    obs_pos[:, 2] += np.where(gap.min(axis=0) < 0.05, 20.0, 0.0)
    i, dist, direction, point, svel, inset = _sphere_pairs(pos, obs_pos, obs_radius, obs_vel)
    got = apf.surface_gradient(
        pos,
        vel,
        i,
        dist,
        direction,
        point,
        svel,
        inset,
        drone_radius=R_DRONE,
        settings=settings,
    )
    if field == "classic":
        want = apf.classic_gradient(
            pos, obs_pos, obs_radius, drone_radius=R_DRONE, settings=settings
        )
    else:
        want = apf.improved_gradient(
            pos, vel, obs_pos, obs_vel, obs_radius, drone_radius=R_DRONE, settings=settings
        )
    assert np.abs(want).max() > 0.01  # the fields are felt: the comparison means something
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_at_zero_relative_speed_any_inset_gives_the_classic_field() -> None:
    rng = np.random.default_rng(5)
    settings = APFSettings(field="improved")
    pos = rng.uniform(-3, 3, size=(4, 3))
    i = np.array([0, 1, 2, 3, 0])
    dist = np.array([0.4, 1.0, 2.5, 0.02, 3.0])
    direction = rng.normal(size=(5, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    point = pos[i] + (dist + R_DRONE)[:, None] * direction
    vel = np.zeros((4, 3))
    svel = np.zeros((5, 3))
    classic = apf.surface_gradient(
        pos,
        vel,
        i,
        dist,
        direction,
        point,
        svel,
        np.zeros(5),
        drone_radius=R_DRONE,
        settings=settings,
    )
    for inset in (0.1, 1.0, 25.0):
        got = apf.surface_gradient(
            pos,
            vel,
            i,
            dist,
            direction,
            point,
            svel,
            np.full(5, inset),
            drone_radius=R_DRONE,
            settings=settings,
        )
        np.testing.assert_allclose(got, classic, rtol=1e-9, atol=1e-12)
    # and the classic form is Khatib's slope along the surface normal, by hand
    s = dist - settings.margin
    sc = np.maximum(s, settings.epsilon)
    slope = np.where(
        s < settings.influence,
        -settings.k_rep * (1 / sc - 1 / settings.influence) / sc**2,
        0.0,
    )
    want = np.zeros((4, 3))
    np.add.at(want, i, -slope[:, None] * direction)
    np.testing.assert_allclose(classic, want, rtol=1e-12)


def test_the_field_pushes_away_from_a_wall_and_ahead_grows_with_approach_speed() -> None:
    # a drone 1 m from a wall (the plane x = 1 + r), the wall's normal along -x
    settings = APFSettings(field="improved")
    pos = np.zeros((1, 3))
    args = dict(
        drone=[0],
        dist=[1.0],
        direction=[[1.0, 0.0, 0.0]],
        point=[[1.0 + R_DRONE, 0, 0]],
        surface_vel=[[0.0, 0.0, 0.0]],
        inset=[2.0],
        drone_radius=R_DRONE,
    )
    still = apf.surface_gradient(pos, np.zeros((1, 3)), **args, settings=settings)
    towards = apf.surface_gradient(pos, [[2.0, 0.0, 0.0]], **args, settings=settings)
    off = apf.surface_gradient(
        pos, [[2.0, 0.0, 0.0]], **args, settings=dataclasses.replace(settings, field="off")
    )
    # the gradient points towards the wall (the repulsion, minus it, away from it)
    assert still[0, 0] > 0 and abs(still[0, 1]) < 1e-12
    assert towards[0, 0] > still[0, 0]  # flying at the wall: felt more strongly
    np.testing.assert_array_equal(off, 0.0)


@pytest.mark.parametrize("field", ["classic", "improved"])
def test_the_touching_sphere_of_a_wall_by_hand(field: str) -> None:
    # the wall x = 1 + r seen from the origin (1 m of clearance), inset 2 m: the sphere
    # of radius 2 centred at (3 + r, 0, 0); the drone flies at it at 2 m/s (c = 1 m)
    settings = APFSettings(field=field)
    pos, vel = np.zeros((1, 3)), np.array([[2.0, 0.0, 0.0]])
    got = apf.surface_gradient(
        pos, vel, [0], [1.0], [[1.0, 0.0, 0.0]], [[1.0 + R_DRONE, 0.0, 0.0]], [[0.0, 0.0, 0.0]],
        [2.0], drone_radius=R_DRONE, settings=settings,
    )  # fmt: skip
    centre = 3.0 + R_DRONE
    b = 2.0 + R_DRONE + settings.margin
    if field == "classic":
        s = centre - b  # the exact clearance, 1 m - margin
    else:
        s = ((centre - 1.0) + (centre + 1.0)) / 2.0 - np.sqrt(b**2 + 1.0)
    x0 = settings.influence
    du = -settings.k_rep * (1.0 / s - 1.0 / x0) / s**2  # eps < s < X0 here
    assert settings.epsilon < s < x0
    # the gradient points along -x times dU/ds (< 0): towards the wall
    np.testing.assert_allclose(got, [[-du, 0.0, 0.0]], rtol=1e-12, atol=1e-15)
