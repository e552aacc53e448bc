"""Olfati-Saber flocking (IEEE TAC 51(3), 2006, algorithm 2): a lattice that flies to a goal.

Every drone (an alpha-agent, a double integrator: its reference point) gets the
acceleration ``u = u_alpha + u_beta + u_gamma`` (pure NumPy, all drones at once):

- ``u_alpha`` (:func:`lattice_term`): over the other drones within ``r = kappa d``, the
  gradient of the pairwise potential, ``c1_alpha phi_alpha(|q_j - q_i|_s) n_ij``, zero at
  the spacing ``d`` (repulsive nearer, attractive farther), plus velocity consensus
  ``c2_alpha a_ij (p_j - p_i)``; ``|z|_s`` the sigma-norm, ``a_ij`` the bump function of it;
- ``u_beta`` (:func:`surface_term`): a beta-agent on every obstacle and floor surface seen
  by the exact geometry query, at the nearest point (never a bounding sphere), moving
  along the surface's tangent plane with the drone's velocity (and with the surface's own
  along its normal); it repels within ``d'`` (``obstacle_distance``) of the gap and damps
  the drone's approach;
- ``u_gamma`` (:func:`navigation_term`): towards the gamma-agent,
  ``-c1_gamma sigma_1(q_i - q_r) - c2_gamma (p_i - p_r)``. The gamma-agent starts at the
  drones' centroid and moves to the leader's goal (the target, or the current point of
  the leader's path) at ``leader.speed``, with the goal's velocity.

Each velocity gain is ``c2 = 2 sqrt(c1)``. ``u`` is limited to ``apf.max_acc``; the
reference point integrates it (speed-limited, tied to its drone:
:meth:`~mjswarm.planning.baseline.BaselinePlanner.advance`). The formation's slots are
not used: the flock's shape is the lattice's. A flock has no leader in its rule; over the
network the leader is the chain's hub, and under ``leader_loss.policy: elect`` the leader
replaced leaves the flock: held where its last message put it, it only repels
(:func:`lattice_term`'s ``repel_only``).
"""

from __future__ import annotations

import numpy as np

from mjswarm.planning.apf import limit_speed
from mjswarm.planning.baseline import BaselinePlanner, Surfaces
from mjswarm.planning.baseline_settings import FlockingSettings
from mjswarm.planning.planner import PaperSettings
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = [
    "FlockingPlanner",
    "action",
    "bump",
    "lattice_term",
    "navigation_term",
    "sigma_norm",
    "surface_term",
]


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...j,...j->...", a, b)


def sigma_norm(z: np.ndarray, epsilon: float) -> np.ndarray:
    """``|z|_s = (sqrt(1 + eps |z|^2) - 1) / eps`` of the rows of ``z`` ``(..., 3)`` [m]."""
    return (np.sqrt(1.0 + epsilon * _dot(z, z)) - 1.0) / epsilon


def _sigma_gradient(z: np.ndarray, epsilon: float) -> np.ndarray:
    """``z / sqrt(1 + eps |z|^2)``, the gradient of the sigma-norm (the pair's direction)."""
    return z / np.sqrt(1.0 + epsilon * _dot(z, z))[..., None]


def bump(x: np.ndarray, h: float) -> np.ndarray:
    """``rho_h``: 1 on ``[0, h)``, ``(1 + cos(pi (x - h) / (1 - h))) / 2`` on ``[h, 1]``, else 0."""
    x = np.asarray(x, dtype=np.float64)
    fall = 0.5 * (1.0 + np.cos(np.pi * (x - h) / (1.0 - h)))
    return np.where(x < h, 1.0, np.where(x <= 1.0, fall, 0.0)) * (x >= 0.0)


def _sigma_1(z: np.ndarray) -> np.ndarray:
    return z / np.sqrt(1.0 + z * z)


def action(s: np.ndarray, settings: FlockingSettings) -> np.ndarray:
    """``phi_alpha(s) = rho_h(s / r_a) phi(s - d_a)`` at sigma-norm distances ``s``, with
    ``phi(z) = ((a + b) sigma_1(z + c) + (a - b)) / 2``: zero at ``s = d_a = |d|_s``."""
    f = settings
    d_a = float(sigma_norm(np.array([f.distance, 0.0, 0.0]), f.epsilon))
    r_a = float(sigma_norm(np.array([f.range_ratio * f.distance, 0.0, 0.0]), f.epsilon))
    c = abs(f.a - f.b) / np.sqrt(4.0 * f.a * f.b)
    z = s - d_a
    phi = 0.5 * ((f.a + f.b) * _sigma_1(z + c) + (f.a - f.b))
    return bump(s / r_a, f.h_alpha) * phi


def lattice_term(
    pos: np.ndarray,
    vel: np.ndarray,
    settings: FlockingSettings,
    heard: tuple[np.ndarray, np.ndarray] | None = None,
    *,
    repel_only: np.ndarray | None = None,
) -> np.ndarray:
    """``u_alpha`` ``(N, 3)`` [m/s^2] of drones at ``pos`` ``(N, 3)`` moving at ``vel``;
    ``heard``: the others' positions and velocities ``(N, N, 3)`` as each drone knows them
    (row i drone i's; None: as they are); ``repel_only`` ``(N,)`` bool: drones that are
    no longer of the flock (a leader replaced under ``elect``): they repel nearer than the
    spacing and neither attract nor enter the velocity consensus."""
    f = settings
    other_pos, other_vel = (pos[None], vel[None]) if heard is None else heard
    z = other_pos - pos[:, None, :]  # z[i, j] = q_j - q_i
    s = sigma_norm(z, f.epsilon)
    r_a = float(sigma_norm(np.array([f.range_ratio * f.distance, 0.0, 0.0]), f.epsilon))
    adj = bump(s / r_a, f.h_alpha)
    np.fill_diagonal(adj, 0.0)
    phi = action(s, f)
    np.fill_diagonal(phi, 0.0)
    if repel_only is not None:
        adj[:, repel_only] = 0.0
        phi[:, repel_only] = np.minimum(phi[:, repel_only], 0.0)
    gradient = np.einsum("ij,ijk->ik", phi, _sigma_gradient(z, f.epsilon))
    consensus = np.einsum("ij,ijk->ik", adj, other_vel - vel[:, None, :])
    return f.c1_alpha * gradient + 2.0 * np.sqrt(f.c1_alpha) * consensus


def surface_term(
    surfaces: Surfaces, vel: np.ndarray, settings: FlockingSettings, *, radius: float
) -> np.ndarray:
    """``u_beta`` ``(N, 3)`` [m/s^2]: the beta-agents on the surfaces, for drones moving at
    ``vel`` ``(N, 3)``. A surface's beta-agent is at its nearest point, ``gap + radius`` [m]
    along ``direction`` from the drone's centre (``radius``: the drone's collision radius,
    so that the agent is a point, as in the paper), moving at the drone's velocity less its
    normal part, plus the surface's normal velocity. It acts within ``obstacle_distance`` of
    the gap."""
    f = settings
    out = np.zeros_like(vel, dtype=np.float64)
    if surfaces.drone.size == 0:
        return out
    a = surfaces.direction
    z = a * (np.maximum(surfaces.gap, 0.0) + radius)[:, None]
    s = sigma_norm(z, f.epsilon)
    d_b = float(sigma_norm(np.array([f.obstacle_distance + radius, 0.0, 0.0]), f.epsilon))
    rho = bump(s / d_b, f.h_beta)
    phi = rho * (_sigma_1(s - d_b) - 1.0)
    n_hat = _sigma_gradient(z, f.epsilon)
    own = vel[surfaces.drone]
    beta_vel = own - (_dot(own, a) - _dot(surfaces.velocity, a))[:, None] * a
    each = f.c1_beta * phi[:, None] * n_hat + 2.0 * np.sqrt(f.c1_beta) * rho[:, None] * (
        beta_vel - own
    )
    np.add.at(out, surfaces.drone, each)
    return out


def navigation_term(
    pos: np.ndarray,
    vel: np.ndarray,
    goal: np.ndarray,
    goal_vel: np.ndarray,
    settings: FlockingSettings,
) -> np.ndarray:
    """``u_gamma`` ``(N, 3)`` [m/s^2] towards the gamma-agent at ``goal`` ``(3,)`` moving at
    ``goal_vel``: ``-c1 sigma_1(q - q_r) - c2 (p - p_r)``, ``sigma_1(z) = z / sqrt(1 + |z|^2)``."""
    c1 = settings.c1_gamma
    z = pos - goal
    return -c1 * z / np.sqrt(1.0 + _dot(z, z))[:, None] - 2.0 * np.sqrt(c1) * (vel - goal_vel)


class FlockingPlanner(BaselinePlanner):
    """References from Olfati-Saber flocking (see the module docstring).

    Args:
        settings: the paper planner's settings (leader, its path or target and speed,
            speed and acceleration limits).
        flocking: the flock's own settings.
        airframe: gives the collision radius.
        dt: control period [s].
    """

    def __init__(
        self,
        settings: PaperSettings,
        flocking: FlockingSettings,
        *,
        airframe: Airframe,
        dt: float,
    ) -> None:
        super().__init__(settings, airframe=airframe, dt=dt, name="flocking")
        self.hold_in_place = True  # no slots: hold is where the reference was
        self.flocking = flocking
        self.speed_cap[:] = self.limits.max_speed  # no leader in a flock
        self.gamma_pos = np.zeros(3)
        self.gamma_vel = np.zeros(3)

    @property
    def sensing_range(self) -> float:
        """How far from a drone surfaces are felt [m] (what the geometry query must cover)."""
        return self.flocking.obstacle_distance

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Reference points at the drones, at rest; the gamma-agent at their centroid."""
        super().reset(state, world)
        self.gamma_pos = self.ref_pos.mean(axis=0)
        self.gamma_vel = np.zeros(3)

    def _move_gamma(self, world: WorldState) -> float:
        """Move the gamma-agent towards the leader's goal for one tick; the heading."""
        goal, goal_vel, yaw, _ = self.leader_goal(world)
        way = goal - self.gamma_pos
        dist = float(np.linalg.norm(way))
        speed = min(self.config.leader_speed, dist / self.dt)
        self.gamma_vel = goal_vel + (way / dist * speed if dist > 0.0 else 0.0)
        self.gamma_pos = self.gamma_pos + self.gamma_vel * self.dt
        return yaw

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References for this tick (see the module docstring)."""
        yaw = self._move_gamma(world)
        f = self.flocking
        heard = self.hear(state, world)
        old = self._deposed if self._deposed.any() else None  # no longer of the flock
        u = lattice_term(self.ref_pos, self.ref_vel, f, heard, repel_only=old)
        u += surface_term(self.surfaces(state, world), self.ref_vel, f, radius=self.drone_radius)
        u += navigation_term(self.ref_pos, self.ref_vel, self.gamma_pos, self.gamma_vel, f)
        if heard is not None:  # a follower that lost the leader holds where it was
            n = self.n
            self.lose(world, np.tile(self.gamma_pos, (n, 1)), np.zeros((n, 3)), self.ref_pos)
        u = limit_speed(u, self.limits.max_acc)
        return self.advance(state, self.ref_vel + u * self.dt, u, yaw, 0.0)
