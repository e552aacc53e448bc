"""3-D optimal reciprocal collision avoidance (ORCA; van den Berg, Guy, Lin, Manocha 2011).

Per control tick, for all drones at once (NumPy only):

1. each drone's **preferred velocity**: towards its goal (the leader's target or path
   point; a follower's slot about the leader's reference point) with the goal's velocity
   fed forward (:meth:`~mjswarm.planning.baseline.BaselinePlanner.slot_goals`);
2. **drone-drone half-spaces** (:func:`orca_halfspaces`): for each of the nearest
   ``max_neighbours`` drones within ``neighbour_range``, the velocity obstacle of the pair
   (the cone of relative velocities that bring the two spheres of radius ``collision
   radius + drone_margin / 2`` into contact within ``time_horizon``, truncated at it);
   ``u`` the smallest change of the relative velocity out of it, each drone takes half:
   ``n . v >= n . (v_i + u / 2)``;
3. **surface half-spaces** (:func:`surface_halfspaces`): for each of the nearest
   ``max_surfaces`` obstacle and floor surfaces, from the exact nearest points of the
   geometry query (never a bounding sphere): the gap to the surface's tangent plane may
   close by at most ``gap - obstacle_margin`` within ``obstacle_time_horizon``. A convex
   surface lies beyond its tangent plane at the nearest point, so the drone keeps its
   margin from it;
4. the **linear programme** (:func:`solve_velocity_lp`) per drone: the velocity nearest
   the preferred one inside every half-space and the speed limit; where that set is
   empty, the velocity that violates the drone-drone half-spaces least (the surfaces'
   kept), or all of them least where the surfaces alone leave nothing;
5. the result is each drone's reference velocity; the reference point moves at it
   (:meth:`~mjswarm.planning.baseline.BaselinePlanner.advance`).

The ORCA agents are the reference points (single integrators at the velocity they were
given, as ORCA assumes); the drones track them.
"""

from __future__ import annotations

import numpy as np

from mjswarm.planning.apf import limit_speed
from mjswarm.planning.baseline import BaselinePlanner, Surfaces
from mjswarm.planning.baseline_settings import OrcaSettings
from mjswarm.planning.planner import PaperSettings
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

__all__ = ["OrcaPlanner", "orca_halfspaces", "solve_velocity_lp", "surface_halfspaces"]

#: constraint slack [m/s] below which a half-space counts as met
EPS = 1e-9
#: bisection steps of the least-violation programme (the violation to 2^-50 of its range)
_BISECTIONS = 50


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...j,...j->...", a, b)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of ``(..., 3)`` arrays (``np.cross`` costs more on small ones)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


# ------------------------------------------------------------------------ the programme
def _on_line(
    normals: np.ndarray, bounds: np.ndarray, pref: np.ndarray, vmax: np.ndarray, k: int, j: int
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest point to ``pref`` on the line where planes ``k`` and ``j`` meet, inside the
    ball and the half-spaces before ``j``; ``(P, 3)`` points and ``(P,)`` feasible."""
    nk, nj = normals[:, k], normals[:, j]
    bk, bj = bounds[:, k], bounds[:, j]
    d = _cross(nk, nj)
    d2 = _dot(d, d)
    ok = d2 > EPS  # parallel planes: plane k violates j everywhere
    d2 = np.where(ok, d2, 1.0)
    g = _dot(nk, nj)
    x0 = ((bk - g * bj) / d2)[:, None] * nk + ((bj - g * bk) / d2)[:, None] * nj
    d = d / np.sqrt(d2)[:, None]
    # the speed ball: |x0 + t d| <= vmax
    half = _dot(x0, d)
    disc = half * half - _dot(x0, x0) + vmax * vmax
    ok &= disc >= 0.0
    root = np.sqrt(np.maximum(disc, 0.0))
    lo, hi = -half - root, -half + root
    if j:
        n = normals[:, :j]
        den = _dot(n, d[:, None])
        num = bounds[:, :j] - _dot(n, x0[:, None])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        lo = np.maximum(lo, np.where(den > EPS, t, -np.inf).max(axis=1))
        hi = np.minimum(hi, np.where(den < -EPS, t, np.inf).min(axis=1))
        ok &= ~np.any((np.abs(den) <= EPS) & (num > EPS), axis=1)
    ok &= lo <= hi + EPS
    t = np.clip(_dot(pref - x0, d), lo, np.maximum(lo, hi))
    return x0 + t[:, None] * d, ok


def _on_plane(
    normals: np.ndarray, bounds: np.ndarray, pref: np.ndarray, vmax: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest point to ``pref`` on plane ``k`` inside the ball and the half-spaces before
    ``k``; ``(P, 3)`` points and ``(P,)`` feasible."""
    nk, bk = normals[:, k], bounds[:, k]
    r2 = vmax * vmax - bk * bk
    ok = (r2 >= 0.0) & (bk <= vmax)
    centre = bk[:, None] * nk
    x = pref + (bk - _dot(nk, pref))[:, None] * nk
    off = x - centre
    size = np.sqrt(_dot(off, off))
    r = np.sqrt(np.maximum(r2, 0.0))
    out = size > r
    x[out] = centre[out] + off[out] * (r[out] / size[out])[:, None]
    for j in range(k):
        bad = ok & (_dot(normals[:, j], x) < bounds[:, j] - EPS)
        if bad.any():
            sel = np.flatnonzero(bad)
            x[sel], fine = _on_line(normals[sel], bounds[sel], pref[sel], vmax[sel], k, j)
            ok[sel] &= fine
    return x, ok


def _solve(
    normals: np.ndarray, bounds: np.ndarray, pref: np.ndarray, vmax: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The incremental programme (all rows hard): points ``(P, 3)`` and feasible ``(P,)``."""
    v = pref * np.minimum(1.0, vmax / np.maximum(np.sqrt(_dot(pref, pref)), 1e-300))[:, None]
    ok = np.ones(v.shape[0], dtype=bool)
    for k in range(normals.shape[1]):
        bad = ok & (_dot(normals[:, k], v) < bounds[:, k] - EPS)
        if bad.any():
            sel = np.flatnonzero(bad)
            x, fine = _on_plane(normals[sel], bounds[sel], pref[sel], vmax[sel], k)
            v[sel[fine]] = x[fine]
            ok[sel[~fine]] = False
    return v, ok


def solve_velocity_lp(
    normals: np.ndarray,
    bounds: np.ndarray,
    preferred: np.ndarray,
    max_speed: np.ndarray | float,
    *,
    soft: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per drone, the velocity nearest ``preferred`` in the half-spaces and the speed limit.

    The half-spaces are ``normals . v >= bounds``, the limit ``|v| <= max_speed``.

    An incremental (Seidel-style) programme: a half-space the current optimum violates
    holds the new optimum on its plane, found in two dimensions there (and in one on the
    line where two planes meet); vectorised over the drones. Where the set is empty, the
    least-violation programme: the smallest ``delta`` [m/s] for which the rows in ``soft``
    relaxed by ``delta`` (``normals . v >= bounds - delta``) leave a velocity, and the one
    nearest ``preferred`` there (by bisection on ``delta``); if the other rows alone leave
    nothing, every row is relaxed.

    Args:
        normals: ``(N, K, 3)`` unit normals (zero rows with ``-inf`` bounds are padding).
        bounds: ``(N, K)`` [m/s].
        preferred: ``(N, 3)`` [m/s].
        max_speed: ``(N,)`` or one speed limit [m/s].
        soft: ``(N, K)`` which rows may be relaxed (default: all).

    Returns:
        ``(N, 3)`` velocities [m/s] and ``(N,)`` whether each met every row.
    """
    normals = np.asarray(normals, dtype=np.float64)
    bounds = np.asarray(bounds, dtype=np.float64)
    pref = np.array(preferred, dtype=np.float64)
    n = pref.shape[0]
    vmax = np.broadcast_to(np.asarray(max_speed, dtype=np.float64), (n,)).copy()
    v, ok = _solve(normals, bounds, pref, vmax)
    if ok.all():
        return v, ok
    bad = np.flatnonzero(~ok)
    nb, bb, pb, vb = normals[bad], bounds[bad], pref[bad], vmax[bad]
    relax = np.ones(bb.shape) if soft is None else np.asarray(soft, dtype=np.float64)[bad]
    finite = np.where(np.isfinite(bb), bb, -np.inf)
    top = np.maximum(finite.max(axis=1, initial=0.0), 0.0) + vb + 1.0  # any |v| <= vmax meets it
    _, enough = _solve(nb, bb - top[:, None] * relax, pb, vb)
    relax[~enough] = 1.0  # the hard rows alone leave nothing: relax them all
    lo, hi = np.zeros(bad.size), top
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        _, fine = _solve(nb, bb - mid[:, None] * relax, pb, vb)
        hi = np.where(fine, mid, hi)
        lo = np.where(fine, lo, mid)
    v[bad], _ = _solve(nb, bb - hi[:, None] * relax, pb, vb)
    return v, ok


# ------------------------------------------------------------------------ half-spaces
def _perpendicular(a: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit row of ``a`` ``(..., 3)``, turning with it
    (``-a`` gets the opposite one: two drones head-on side-step the same way)."""
    up = np.zeros_like(a)
    up[..., 2] = 1.0
    e = _cross(a, up)
    flat = _dot(e, e) < 1e-12
    side = np.zeros_like(a)
    side[..., 0] = 1.0
    e = np.where(flat[..., None], _cross(a, side), e)
    return e / np.sqrt(_dot(e, e))[..., None]


def orca_halfspaces(
    rel_pos: np.ndarray,
    rel_vel: np.ndarray,
    own_vel: np.ndarray,
    *,
    radius: float,
    horizon: float,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """ORCA half-spaces ``n . v >= b`` of drones against their neighbours.

    Args:
        rel_pos: ``(..., 3)`` neighbour's position minus the drone's [m].
        rel_vel: ``(..., 3)`` the drone's velocity minus the neighbour's [m/s].
        own_vel: ``(..., 3)`` the drone's velocity [m/s].
        radius: the sum of the two radii [m].
        horizon: the velocity obstacle's truncation [s].
        dt: the control period [s]: a pair already closer than ``radius`` separates
            within it.

    Returns:
        ``(..., 3)`` unit normals and ``(...)`` bounds [m/s].
    """
    p = np.asarray(rel_pos, dtype=np.float64)
    v = np.asarray(rel_vel, dtype=np.float64)
    dist = np.sqrt(_dot(p, p))
    inside = dist < radius
    tau = np.where(inside, dt, horizon)
    # the truncating sphere (of radius R / tau about p / tau), or, inside, the one of this tick
    w = v - p / tau[..., None]
    wl = np.sqrt(_dot(w, w))
    dot1 = _dot(w, p)
    cap = inside | ((dot1 < 0.0) & (dot1 * dot1 > radius * radius * wl * wl))
    wl_safe = np.where(wl > 0.0, wl, 1.0)
    n_cap = np.where(
        (wl > 0.0)[..., None], w / wl_safe[..., None], -p / np.maximum(dist, 1e-300)[..., None]
    )
    u_cap = (radius / tau - wl)[..., None] * n_cap
    # the cone's side, in the plane of its axis and v
    a = p / np.maximum(dist, 1e-300)[..., None]
    perp = v - _dot(v, a)[..., None] * a
    pl = np.sqrt(_dot(perp, perp))
    e = np.where(
        (pl > 1e-12)[..., None], perp / np.maximum(pl, 1e-300)[..., None], _perpendicular(a)
    )
    sin_a = np.minimum(radius / np.maximum(dist, 1e-300), 1.0)
    cos_a = np.sqrt(1.0 - sin_a * sin_a)
    leg = cos_a[..., None] * a + sin_a[..., None] * e
    n_leg = -sin_a[..., None] * a + cos_a[..., None] * e
    u_leg = _dot(v, leg)[..., None] * leg - v
    normal = np.where(cap[..., None], n_cap, n_leg)
    u = np.where(cap[..., None], u_cap, u_leg)
    return normal, _dot(normal, np.asarray(own_vel, dtype=np.float64) + 0.5 * u)


def surface_halfspaces(
    gap: np.ndarray,
    direction: np.ndarray,
    velocity: np.ndarray,
    *,
    margin: float,
    horizon: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Half-spaces ``n . v >= b`` that keep ``margin`` from surfaces for ``horizon`` [s].

    The gap [m] to the tangent plane at the nearest point (``direction``, ``(K, 3)``, from
    the drone towards the surface) closes at ``(v - velocity) . direction``, by at most
    ``gap - margin`` within ``horizon`` (a drone nearer than ``margin`` backs away).

    Returns:
        ``(K, 3)`` unit normals ``-direction`` and ``(K,)`` bounds [m/s].
    """
    d = np.asarray(direction, dtype=np.float64)
    closing = (np.asarray(gap, dtype=np.float64) - margin) / horizon
    return -d, -_dot(np.asarray(velocity, dtype=np.float64), d) - closing


# ------------------------------------------------------------------------ the planner
class OrcaPlanner(BaselinePlanner):
    """References from 3-D ORCA (see the module docstring).

    Args:
        settings: the paper planner's settings (formation slots, leader and its path,
            speed limits).
        orca: ORCA's own settings.
        airframe: gives the collision radius.
        dt: control period [s].
    """

    def __init__(
        self, settings: PaperSettings, orca: OrcaSettings, *, airframe: Airframe, dt: float
    ) -> None:
        super().__init__(settings, airframe=airframe, dt=dt, name="orca")
        self.orca = orca
        #: drones that found no velocity meeting every half-space, per tick, summed
        self.infeasible = 0

    @property
    def sensing_range(self) -> float:
        """How far from a drone surfaces are seen [m] (what the geometry query must cover)."""
        return self.orca.sensing_range

    def _neighbours(self, others: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(N, K)`` the nearest neighbours of each drone and which of them are in range,
        the others' reference points ``others`` ``(1 or N, N, 3)`` as each drone knows them."""
        n, s = self.n, self.orca
        k = min(s.max_neighbours, n - 1)
        if k <= 0:
            return np.zeros((n, 0), dtype=np.intp), np.zeros((n, 0), dtype=bool)
        diff = others - self.ref_pos[:, None, :]
        dist = np.sqrt(_dot(diff, diff))
        np.fill_diagonal(dist, np.inf)
        near = np.argsort(dist, axis=1, kind="stable")[:, :k]
        return near, np.take_along_axis(dist, near, axis=1) <= s.neighbour_range

    def _surface_rows(self, surf: Surfaces) -> tuple[np.ndarray, np.ndarray]:
        """``(N, S, 3)`` normals and ``(N, S)`` bounds of the surfaces (padded)."""
        s = self.orca
        count = np.bincount(surf.drone, minlength=self.n)
        width = int(count.max(initial=0))
        normals = np.zeros((self.n, width, 3))
        bounds = np.full((self.n, width), -np.inf)
        if width:
            nrm, bnd = surface_halfspaces(
                surf.gap, surf.direction, surf.velocity,
                margin=s.obstacle_margin, horizon=s.obstacle_time_horizon,
            )  # fmt: skip
            order = np.argsort(surf.drone, kind="stable")
            drone = surf.drone[order]
            slot = np.arange(drone.size) - np.searchsorted(drone, drone, side="left")
            normals[drone, slot] = nrm[order]
            bounds[drone, slot] = bnd[order]
        return normals, bounds

    def velocities(
        self,
        state: DroneState,
        world: WorldState,
        preferred: np.ndarray,
        heard: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """ORCA's velocity ``(N, 3)`` [m/s] for every reference point, nearest ``preferred``;
        the neighbours' as each drone heard them (``heard``, :meth:`hear`; None: as they are)."""
        s = self.orca
        if heard is None:
            near, live = self._neighbours(self.ref_pos[None])
            rel_pos = self.ref_pos[near] - self.ref_pos[:, None, :]
            other_vel = self.ref_vel[near]
        else:
            near, live = self._neighbours(heard[0])
            rel_pos = np.take_along_axis(heard[0], near[..., None], axis=1)
            rel_pos = rel_pos - self.ref_pos[:, None, :]
            other_vel = np.take_along_axis(heard[1], near[..., None], axis=1)
        own = np.broadcast_to(self.ref_vel[:, None, :], rel_pos.shape)
        rel_vel = own - other_vel
        dn, db = orca_halfspaces(
            rel_pos, rel_vel, own, radius=2.0 * self.drone_radius + s.drone_margin,
            horizon=s.time_horizon, dt=self.dt,
        )  # fmt: skip
        dn = np.where(live[..., None], dn, 0.0)
        db = np.where(live, db, -np.inf)
        sn, sb = self._surface_rows(self.surfaces(state, world, limit=s.max_surfaces))
        # the surfaces first: the programme meets the rows in order
        normals = np.concatenate([sn, dn], axis=1)
        bounds = np.concatenate([sb, db], axis=1)
        soft = np.concatenate([np.zeros(sb.shape, dtype=bool), live], axis=1)
        v, ok = solve_velocity_lp(normals, bounds, preferred, self.speed_cap, soft=soft)
        self.infeasible += int((~ok).sum())
        return v

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References for this tick (see the module docstring)."""
        heard = self.hear(state, world)
        goals, goal_vels, yaw, yaw_rate = self.slot_goals(world, heard)
        preferred = goal_vels + self.orca.slot_gain * (goals - self.ref_pos)
        v = self.velocities(state, world, preferred, heard)
        acc = limit_speed((v - self.ref_vel) / self.dt, self.limits.max_acc)  # fed forward
        return self.advance(state, v, acc, yaw, yaw_rate)
