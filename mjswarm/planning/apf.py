"""Artificial potential fields (APF): attraction, obstacle and inter-agent repulsion.

Pure NumPy, no MuJoCo. Every function is batched over ``N`` drones and ``M`` obstacles by
broadcasting; there is no Python loop over either. Positions are in metres, velocities in m/s,
world frame z-up, drone axis first, float64.

Two repulsive fields are provided (Ghaderi et al. 2024, eqs. 24-34):

``classic``
    Khatib's field around a sphere. For drone ``i`` and obstacle ``j`` the clearance is
    ``R = |p_i - o_j| - b_j`` with the inflated radius ``b_j = r_j + drone_radius + margin``, and
    ``U = 1/2 k_rep (1/R - 1/X0)^2`` for ``R < X0`` (zero beyond).

``improved``
    The sphere is replaced by a safety ellipsoid of revolution centred on the drone. Its axis is
    the unit vector ``u`` of the velocity relative to the obstacle, ``v_rel = v_i - v_j`` (so a
    moving obstacle is seen coming), its foci are ``f1 = p + c u`` (front) and ``f2 = p - c u``
    (rear) with focal half-distance ``c = min(k_v |v_rel|, c_max)``, its lateral semi-axis is the
    inflated radius ``b_j`` and its semi-major axis is ``a = sqrt(b_j^2 + c^2)``. With
    ``d1, d2`` the distances from the foci to the obstacle centre,
    ``rho = d1 + d2 - 2 a`` is zero on the ellipsoid and positive outside it. The Khatib form is
    applied to ``s = rho / 2``::

        U = 1/2 k_rep (1/s - 1/X0)^2   for s < X0, zero beyond.

    The factor 1/2 is the chosen scaling: at zero relative speed both foci coincide with ``p``,
    ``a = b_j`` and ``s = |p - o_j| - b_j = R``, so the improved field is *exactly* the classic
    field (potential and gradient). The drone sits at the centre of the ellipsoid (the paper's
    Fig. 2), so the field reaches farther ahead of *and* behind the drone along ``v_rel``. The
    confocal level sets contain the classic spheres, so outside the safety surface the improved
    potential is never smaller than the classic one; the gain is largest along ``v_rel`` and
    smallest across it.

Near contact both fields stay finite: below the clearance ``epsilon`` the Khatib curve is
continued by its tangent line, so the potential keeps growing linearly and the repulsive force
saturates at its value at ``epsilon`` instead of diverging or flipping sign. Where a direction is
undefined (a drone exactly on an obstacle centre or on a focus, two drones at the same point) the
unit vector is taken as zero, so no NaN is produced.

The desired velocity is ``v = sat(sat(goal_vel + k_att (goal - p)) - grad U_rep - grad U_agent
[+ vortex])`` with ``sat`` limiting the speed to ``max_speed`` (direction kept). Saturating the
attraction before the repulsion is added keeps a distant goal from drowning the repulsion out.
The optional vortex term (``tangential`` > 0) is our addition, not the paper's: it adds the
repulsion rotated by +90 degrees about world z, which breaks the symmetric standstill of a drone,
an obstacle and the goal lying on one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjswarm import kernels
from mjswarm.errors import ConfigError

__all__ = [
    "FIELDS",
    "APFSettings",
    "Ellipse",
    "agent_gradient",
    "agent_potential",
    "all_pairs",
    "attraction",
    "classic_gradient",
    "classic_potential",
    "ellipse_foci",
    "improved_gradient",
    "improved_potential",
    "inflated_radius",
    "limit_acceleration",
    "limit_speed",
    "surface_gradient",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

FIELDS: tuple[str, ...] = ("improved", "classic", "off")
"""Valid values of :attr:`APFSettings.field`."""

# Settings that may be +inf ("no limit"); every other numeric setting must be finite.
_MAY_BE_INFINITE = frozenset({"c_max", "max_acc", "max_lead"})


@dataclass(frozen=True, kw_only=True)
class APFSettings:
    """Gains and limits of the potential-field planner (all keyword-only, SI units).

    The defaults suit quadrotors of about 0.33 m collision radius flying at a few m/s among
    obstacles of 1.5-2 m radius.

    Attributes:
        field: repulsive field, one of ``"improved"`` (velocity-dependent ellipsoid),
            ``"classic"`` (Khatib sphere) or ``"off"`` (attraction only, no obstacle or
            inter-agent repulsion; the counterfactual run).
        k_att: attraction gain [1/s]: desired velocity per metre of goal error.
        k_rep: obstacle repulsion gain [m^3/s]; the repulsive velocity at clearance ``s`` is
            ``k_rep (1/s - 1/X0) / s^2``.
        influence: influence distance ``X0`` [m] beyond the safety surface; no repulsion
            farther out.
        margin: extra clearance [m] added to every obstacle's and drone's radius.
        k_v: focal half-distance per unit relative speed [s] (improved field only).
        c_max: cap on the focal half-distance [m] (improved field only); ``inf`` = no cap.
        epsilon: clearance [m] below which the Khatib curve is continued linearly (> 0).
        k_agent: inter-agent repulsion gain [m^3/s] (classic Khatib between drones).
        agent_influence: inter-agent influence distance [m] beyond the clearance
            ``|p_i - p_j| - 2 drone_radius - margin``.
        tangential: dimensionless gain of the vortex term, the repulsion rotated +90 degrees
            about world z and scaled by this gain; 0 disables it (default). Our addition
            against collinear traps, not part of the paper.
        max_speed: limit on the desired speed [m/s] (> 0).
        max_acc: limit on the change of the desired velocity [m/s^2] used by
            :func:`limit_acceleration` (> 0); ``inf`` = no limit.
        max_lead: longest distance a drone's reference point may run ahead of the drone
            [m] (> 0): a drone held back (pinned against a wall, on the floor) has its
            reference wait for it at this distance, moving with it.
        min_altitude: lowest height of a reference point above the floor [m] (>= 0); the
            floor also repels through the field like any other surface.
    """

    field: str = "improved"
    k_att: float = 0.5
    k_rep: float = 4.0
    influence: float = 3.5
    margin: float = 0.3
    k_v: float = 0.5
    c_max: float = 3.0
    epsilon: float = 0.05
    k_agent: float = 1.0
    agent_influence: float = 1.5
    tangential: float = 0.0
    max_speed: float = 3.0
    max_acc: float = 4.0
    max_lead: float = 1.5
    min_altitude: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.field, str) or self.field not in FIELDS:
            valid = ", ".join(repr(f) for f in FIELDS)
            raise ConfigError(f"field: must be one of {valid}, got {self.field!r}")
        for f in fields(self):
            if f.name == "field":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.integer, np.floating)
            ):
                raise ConfigError(f"{f.name}: expected a number, got {value!r}")
            value = float(value)
            if math.isnan(value):
                raise ConfigError(f"{f.name}: must be a number >= 0, got NaN")
            if math.isinf(value) and f.name not in _MAY_BE_INFINITE:
                raise ConfigError(f"{f.name}: must be finite, got {value}")
            if value < 0.0:
                raise ConfigError(f"{f.name}: must be >= 0, got {value:g}")
            object.__setattr__(self, f.name, value)
        for name in ("epsilon", "max_speed", "max_acc", "max_lead"):
            if getattr(self, name) <= 0.0:
                raise ConfigError(f"{name}: must be > 0, got {getattr(self, name):g}")
        for name in ("influence", "agent_influence"):
            if getattr(self, name) <= self.epsilon:
                raise ConfigError(
                    f"{name}: must be > epsilon ({self.epsilon:g}), got {getattr(self, name):g}"
                )


class Ellipse(NamedTuple):
    """Safety ellipsoids of every drone-obstacle pair (see :func:`ellipse_foci`).

    Attributes:
        f1: front focus ``p + c u`` [m], shape (N, M, 3).
        f2: rear focus ``p - c u`` [m], shape (N, M, 3).
        a: semi-major axis ``sqrt(b^2 + c^2)`` [m], shape (N, M).
        c: focal half-distance [m], shape (N, M).
        axis: unit vector ``u`` of the relative velocity, shape (N, M, 3); zero where the
            relative velocity is zero.
    """

    f1: FloatArray
    f2: FloatArray
    a: FloatArray
    c: FloatArray
    axis: FloatArray


# --------------------------------------------------------------------------- helpers


def _points(x: ArrayLike, name: str) -> FloatArray:
    """``x`` as a float64 array of shape (K, 3); an empty input becomes (0, 3)."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (K, 3), got {arr.shape}")
    return arr


def _radii(x: ArrayLike, m: int) -> FloatArray:
    arr = np.asarray(x, dtype=np.float64).reshape(-1)
    if arr.shape != (m,):
        raise ValueError(f"obs_radius must have shape ({m},), got {np.shape(x)}")
    return arr


def _like(x: ArrayLike, n: int, name: str) -> FloatArray:
    """``x`` broadcast to (n, 3) as float64 (a single (3,) vector is shared by all rows)."""
    arr = np.asarray(x, dtype=np.float64)
    try:
        return np.broadcast_to(arr, (n, 3))
    except ValueError:
        raise ValueError(f"{name} must have shape ({n}, 3) or (3,), got {arr.shape}") from None


def _norm(x: FloatArray) -> FloatArray:
    """Euclidean norm over the last axis."""
    out: FloatArray = np.sqrt(np.einsum("...k,...k->...", x, x))
    return out


def _unit(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(x / |x|, |x|)`` over the last axis; the unit vector is zero where ``|x| == 0``."""
    n = _norm(x)
    safe = np.where(n > 0.0, n, 1.0)
    return x / safe[..., None], n


def _khatib(s: FloatArray, gain: float, x0: float, eps: float) -> tuple[FloatArray, FloatArray]:
    """Khatib's potential ``1/2 gain (1/s - 1/x0)^2`` and its derivative ``dU/ds``.

    Zero for ``s >= x0``; for ``s < eps`` continued by the tangent line at ``eps`` (finite
    potential, constant slope). Requires ``x0 > eps > 0``. Elementwise, any shape.
    """
    sc = np.maximum(s, eps)
    inv = 1.0 / sc - 1.0 / x0
    u = 0.5 * gain * inv * inv
    du = -gain * inv / (sc * sc)
    u = u + np.where(s < eps, du * (s - eps), 0.0)
    inside = s < x0
    return np.where(inside, u, 0.0), np.where(inside, du, 0.0)


def inflated_radius(
    obs_radius: ArrayLike, *, drone_radius: float, settings: APFSettings
) -> FloatArray:
    """Lateral safety semi-axis ``b = r + drone_radius + margin`` [m], shape (M,)."""
    r = np.asarray(obs_radius, dtype=np.float64).reshape(-1)
    return (r + drone_radius) + settings.margin


def limit_speed(v: ArrayLike, max_speed: float | np.ndarray) -> FloatArray:
    """Scale each row of ``v`` (N, 3) [m/s] down to at most ``max_speed``; direction kept.

    ``max_speed`` is one cap [m/s] or one per row, shape (N,).
    """
    arr = np.asarray(v, dtype=np.float64)
    n = _norm(arr)
    scale = np.where(n > max_speed, max_speed / np.where(n > 0.0, n, 1.0), 1.0)
    return arr * scale[..., None]


def limit_acceleration(
    v_des: ArrayLike, v_prev: ArrayLike, dt: float, *, settings: APFSettings
) -> FloatArray:
    """Rate-limit a desired velocity: ``|v - v_prev| <= max_acc * dt``.

    Args:
        v_des: desired velocity [m/s], shape (N, 3).
        v_prev: previous commanded velocity [m/s], shape (N, 3).
        dt: time step [s], > 0.
        settings: supplies ``max_acc`` [m/s^2].

    Returns:
        Velocity [m/s], shape (N, 3), moved from ``v_prev`` toward ``v_des`` by at most
        ``max_acc * dt`` (direction of the change kept).
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    prev = np.asarray(v_prev, dtype=np.float64)
    dv = np.asarray(v_des, dtype=np.float64) - prev
    return prev + limit_speed(dv, settings.max_acc * dt)


# --------------------------------------------------------------------------- attraction


def attraction(pos: ArrayLike, goal: ArrayLike, *, settings: APFSettings) -> FloatArray:
    """Attractive velocity ``k_att (goal - pos)`` [m/s], shape (N, 3).

    This is minus the gradient of ``U_att = 1/2 k_att |goal - pos|^2``.

    Args:
        pos: drone positions [m], shape (N, 3).
        goal: goal positions [m], shape (N, 3) (or (3,), shared).
        settings: supplies ``k_att`` [1/s].
    """
    p = _points(pos, "pos")
    return settings.k_att * (_like(goal, p.shape[0], "goal") - p)


# --------------------------------------------------------------------------- classic field


def _classic_terms(
    pos: ArrayLike,
    obs_pos: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> tuple[FloatArray, FloatArray]:
    """Per-pair classic potential (N, M) and its gradient w.r.t. ``pos`` (N, M, 3)."""
    p = _points(pos, "pos")
    o = _points(obs_pos, "obs_pos")
    b = inflated_radius(
        _radii(obs_radius, o.shape[0]), drone_radius=drone_radius, settings=settings
    )
    away, dist = _unit(p[:, None, :] - o[None, :, :])  # (N, M, 3), (N, M)
    clearance = dist - b[None, :]
    u, du = _khatib(clearance, settings.k_rep, settings.influence, settings.epsilon)
    return u, du[..., None] * away


def classic_potential(
    pos: ArrayLike,
    obs_pos: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> FloatArray:
    """Classic (Khatib sphere) obstacle potential of every drone, shape (N,).

    Args:
        pos: drone positions [m], shape (N, 3).
        obs_pos: obstacle centres [m], shape (M, 3); M may be 0.
        obs_radius: obstacle radii [m], shape (M,).
        drone_radius: collision radius of a drone [m].
        settings: supplies ``k_rep``, ``influence``, ``margin``, ``epsilon``.

    Returns:
        ``sum_j 1/2 k_rep (1/R_ij - 1/X0)^2`` over obstacles with clearance
        ``R_ij = |p_i - o_j| - r_j - drone_radius - margin < X0`` [m^2/s], shape (N,).
    """
    u, _ = _classic_terms(pos, obs_pos, obs_radius, drone_radius=drone_radius, settings=settings)
    total: FloatArray = u.sum(axis=1)
    return total


def classic_gradient(
    pos: ArrayLike,
    obs_pos: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> FloatArray:
    """Gradient of :func:`classic_potential` w.r.t. the drone positions [m/s], shape (N, 3).

    Minus this is the repulsive velocity. Arguments as in :func:`classic_potential`.
    """
    _, g = _classic_terms(pos, obs_pos, obs_radius, drone_radius=drone_radius, settings=settings)
    total: FloatArray = g.sum(axis=1)
    return total


# --------------------------------------------------------------------------- improved field


def ellipse_foci(
    pos: ArrayLike, vel_rel: ArrayLike, semi_minor: ArrayLike, *, settings: APFSettings
) -> Ellipse:
    """Foci and semi-major axis of the safety ellipsoid of every drone-obstacle pair.

    The drone sits at the centre; the foci lie on the line through it along the relative
    velocity, ``f1 = p + c u`` ahead and ``f2 = p - c u`` behind, with
    ``c = min(k_v |v_rel|, c_max)`` and ``u = v_rel / |v_rel|`` (``u = 0``, ``c = 0`` at zero
    relative speed, where the ellipsoid is the sphere of radius ``b``).

    Args:
        pos: drone positions [m], shape (N, 3).
        vel_rel: velocity of each drone relative to each obstacle, ``v_i - v_j`` [m/s],
            shape (N, M, 3).
        semi_minor: lateral semi-axis ``b`` [m], shape (M,) (per obstacle) or (N, M).
        settings: supplies ``k_v`` [s] and ``c_max`` [m].

    Returns:
        :class:`Ellipse` ``(f1, f2, a, c, axis)`` with ``f1, f2, axis`` of shape (N, M, 3) and
        ``a = sqrt(b^2 + c^2)``, ``c`` of shape (N, M).
    """
    p = _points(pos, "pos")
    vr = np.asarray(vel_rel, dtype=np.float64)
    if vr.ndim != 3 or vr.shape[0] != p.shape[0] or vr.shape[2] != 3:
        raise ValueError(f"vel_rel must have shape ({p.shape[0]}, M, 3), got {vr.shape}")
    axis, c, a = _focal(vr, semi_minor, settings)
    offset = c[..., None] * axis
    f1 = p[:, None, :] + offset
    f2 = p[:, None, :] - offset
    return Ellipse(f1=f1, f2=f2, a=a, c=c, axis=axis)


def _focal(
    vel_rel: FloatArray, semi_minor: ArrayLike, settings: APFSettings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Axis ``u``, focal half-distance ``c`` and semi-major axis ``a`` along ``vel_rel``.

    Any leading shape: ``vel_rel`` ``(..., 3)``, ``semi_minor`` broadcast to ``(...)``.
    """
    axis, speed = _unit(vel_rel)
    c = np.minimum(settings.k_v * speed, settings.c_max)
    b = np.broadcast_to(np.asarray(semi_minor, dtype=np.float64), c.shape)
    return axis, c, np.sqrt(b * b + c * c)


def _ellipse_clearance(
    x: FloatArray,
    vel_rel: FloatArray,
    centre: FloatArray,
    semi_minor: ArrayLike,
    settings: APFSettings,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The improved field's clearance ``s = (d1 + d2 - 2 a) / 2`` of a sphere at ``centre``.

    ``x`` is the ellipsoid's centre (the drone), ``vel_rel`` its velocity relative to the
    sphere, ``semi_minor`` the inflated radius; any shapes that broadcast to ``(..., 3)``.
    Returns ``s`` and the unit vectors from the sphere's centre towards each focus, whose
    mean is ``ds/dx`` (the foci move with ``x``).
    """
    axis, c, a = _focal(vel_rel, semi_minor, settings)
    offset = c[..., None] * axis
    e1, d1 = _unit(x + offset - centre)  # from the obstacle toward each focus
    e2, d2 = _unit(x - offset - centre)
    return 0.5 * (d1 + d2 - 2.0 * a), e1, e2


def _improved_terms(
    pos: ArrayLike,
    vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> tuple[FloatArray, FloatArray]:
    """Per-pair improved potential (N, M) and its gradient w.r.t. ``pos`` (N, M, 3)."""
    p = _points(pos, "pos")
    n = p.shape[0]
    v = _like(vel, n, "vel")
    o = _points(obs_pos, "obs_pos")
    m = o.shape[0]
    ov = _like(obs_vel, m, "obs_vel") if m else np.zeros((0, 3))
    b = inflated_radius(_radii(obs_radius, m), drone_radius=drone_radius, settings=settings)
    s, e1, e2 = _ellipse_clearance(
        p[:, None, :], v[:, None, :] - ov[None, :, :], o[None, :, :], b, settings
    )
    u, du = _khatib(s, settings.k_rep, settings.influence, settings.epsilon)
    # ds/dp = 1/2 (e1 + e2): the foci move with p, c and u are held fixed.
    return u, (0.5 * du)[..., None] * (e1 + e2)


def improved_potential(
    pos: ArrayLike,
    vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> FloatArray:
    """Improved (velocity-dependent ellipsoid) obstacle potential of every drone, shape (N,).

    Args:
        pos: drone positions [m], shape (N, 3).
        vel: drone velocities [m/s], shape (N, 3).
        obs_pos: obstacle centres [m], shape (M, 3); M may be 0.
        obs_vel: obstacle velocities [m/s], shape (M, 3) (or (3,), shared).
        obs_radius: obstacle radii [m], shape (M,).
        drone_radius: collision radius of a drone [m].
        settings: supplies ``k_rep``, ``influence``, ``margin``, ``epsilon``, ``k_v``,
            ``c_max``.

    Returns:
        ``sum_j 1/2 k_rep (1/s_ij - 1/X0)^2`` over obstacles with
        ``s_ij = (d1 + d2 - 2 a) / 2 < X0`` [m^2/s], shape (N,). Equal to
        :func:`classic_potential` where the relative velocity is zero.
    """
    u, _ = _improved_terms(
        pos, vel, obs_pos, obs_vel, obs_radius, drone_radius=drone_radius, settings=settings
    )
    total: FloatArray = u.sum(axis=1)
    return total


def improved_gradient(
    pos: ArrayLike,
    vel: ArrayLike,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> FloatArray:
    """Gradient of :func:`improved_potential` w.r.t. the drone positions [m/s], shape (N, 3).

    Velocities are held fixed (they are not functions of position), so the foci translate
    with the drone: ``d rho/dp = -(unit f1->o) - (unit f2->o)``. Minus this is the repulsive
    velocity. Arguments as in :func:`improved_potential`.
    """
    _, g = _improved_terms(
        pos, vel, obs_pos, obs_vel, obs_radius, drone_radius=drone_radius, settings=settings
    )
    total: FloatArray = g.sum(axis=1)
    return total


# --------------------------------------------------------------------------- surfaces


def surface_gradient(
    pos: ArrayLike,
    vel: ArrayLike,
    drone: ArrayLike,
    dist: ArrayLike,
    direction: ArrayLike,
    point: ArrayLike,
    surface_vel: ArrayLike,
    inset: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    measured_at: ArrayLike | None = None,
) -> FloatArray:
    """Gradient of the obstacle field on exact surface distances [m/s], shape (N, 3).

    One row per drone-surface pair (from :class:`mjswarm.world.geometry.GeometryQuery`),
    measured with the drones at ``measured_at`` (default ``pos``): the distance ``dist``
    from the drone's collision sphere to the surface and the unit ``direction`` towards
    its nearest point ``point``. The field is evaluated at ``pos`` (the reference points,
    which stay within a bounded lead of the drones).

    Each surface with ``inset > 0`` is seen, near its nearest point, as the sphere of
    radius ``inset`` that touches it there from inside (centre ``point + inset *
    direction``): the field at ``pos`` is then the paper's sphere field of that sphere,
    ``classic`` on the clearance ``|pos - centre| - inset - drone_radius - margin``,
    ``improved`` on its ellipsoid (inflated radius ``inset + drone_radius + margin``). For
    a sphere obstacle with ``inset`` its radius this *is* the obstacle, so both fields are
    exactly :func:`classic_gradient` and :func:`improved_gradient`. Where ``pos`` is the
    drone, the clearance is the exact one (``dist - margin``) whatever the inset, and at
    zero relative speed the improved field is the classic one. A surface with
    ``inset == 0`` (the floor, a plane) is moved with the point: its clearance at ``pos``
    is ``dist - direction . (pos - measured_at) - margin``, exact for a plane, with the
    classic field.

    Args:
        pos: ``(N, 3)`` where the field is evaluated [m] (reference points).
        vel: ``(N, 3)`` their velocities [m/s] (the improved field's ellipsoid axis).
        drone: ``(K,)`` drone index of each pair.
        dist: ``(K,)`` surface distance from the drone's collision sphere [m] (< 0: overlap).
        direction: ``(K, 3)`` unit vectors from the drone towards the surface.
        point: ``(K, 3)`` nearest points on the surfaces [m].
        surface_vel: ``(K, 3)`` velocity of each surface [m/s] (its obstacle's).
        inset: ``(K,)`` radius of the touching sphere [m] (0: a plane, classic field).
        drone_radius: radius of the drones' collision sphere [m].
        settings: gains and limits (``field``, ``k_rep``, ``influence``, ``margin``,
            ``epsilon``, ``k_v``, ``c_max``).
        measured_at: ``(N, 3)`` the drones' positions when the pairs were measured [m].
    """
    p = _points(pos, "pos")
    n = p.shape[0]
    out = np.zeros((n, 3))
    i = np.asarray(drone, dtype=np.intp).reshape(-1)
    if i.size == 0 or settings.field == "off":
        return out
    at = p if measured_at is None else _points(measured_at, "measured_at")
    d = np.asarray(dist, dtype=np.float64).reshape(-1)
    e = np.asarray(direction, dtype=np.float64).reshape(-1, 3)
    ell = np.asarray(inset, dtype=np.float64).reshape(-1)
    compiled = kernels.active()
    if compiled is not None:  # the same arithmetic in one compiled call (mjswarm.kernels)
        count = i.size
        pt = np.asarray(point, dtype=np.float64)
        sv = np.asarray(surface_vel, dtype=np.float64)
        v = np.asarray(vel, dtype=np.float64)
        shapes = d.shape == ell.shape == (count,) and at.shape == p.shape
        if sv.size != 3 * count and (ell <= 0.0).all():  # read for spheres only
            sv = np.zeros((count, 3))
        # (point and surface_vel are read for spheres only: other shapes, the reference)
        if shapes and e.shape == (count, 3) and pt.size == sv.size == 3 * count:
            pt, sv = pt.reshape(-1, 3), sv.reshape(-1, 3)
            st = settings
            result: FloatArray = compiled.surface_gradient(
                p, v if v.shape == (n, 3) else _like(v, n, "vel"), at, i, d, e, pt, sv, ell,
                st.field == "improved", float(drone_radius), st.k_rep, st.influence,
                1.0 / st.influence, st.epsilon, st.margin, st.k_v, st.c_max,
            )  # fmt: skip
            return result
    grad = np.empty((i.size, 3))
    plane = ell <= 0.0
    if plane.any():
        k = np.flatnonzero(plane)
        moved = np.einsum("ij,ij->i", e[k], p[i[k]] - at[i[k]])
        du = _khatib(
            d[k] - moved - settings.margin, settings.k_rep, settings.influence, settings.epsilon
        )[1]
        grad[k] = -du[:, None] * e[k]
    if not plane.all():
        k = np.flatnonzero(~plane)
        radius = ell[k]
        centre = np.asarray(point, dtype=np.float64).reshape(-1, 3)[k] + radius[:, None] * e[k]
        b = (radius + drone_radius) + settings.margin
        x = p[i[k]]
        if settings.field == "improved":
            v = _like(vel, n, "vel")[i[k]]
            v_rel = v - np.asarray(surface_vel, dtype=np.float64).reshape(-1, 3)[k]
            s, e1, e2 = _ellipse_clearance(x, v_rel, centre, b, settings)
            du = _khatib(s, settings.k_rep, settings.influence, settings.epsilon)[1]
            grad[k] = (0.5 * du)[:, None] * (e1 + e2)
        else:
            away, r = _unit(x - centre)
            du = _khatib(r - b, settings.k_rep, settings.influence, settings.epsilon)[1]
            grad[k] = du[:, None] * away
    for axis_k in range(3):
        out[:, axis_k] = np.bincount(i, weights=grad[:, axis_k], minlength=n)
    return out


# --------------------------------------------------------------------------- inter-agent


def all_pairs(n: int) -> tuple[IntArray, IntArray]:
    """Every unordered pair ``(i, j)``, ``i < j``, of ``n`` drones: two index arrays."""
    i, j = np.triu_indices(n, k=1)
    return i.astype(np.intp), j.astype(np.intp)


def _pairs(pairs: tuple[ArrayLike, ArrayLike] | None, n: int) -> tuple[IntArray, IntArray]:
    if pairs is None:
        return all_pairs(n)
    i = np.asarray(pairs[0]).reshape(-1)
    j = np.asarray(pairs[1]).reshape(-1)
    if i.shape != j.shape:
        raise ValueError(f"pairs index arrays differ in length: {i.shape} vs {j.shape}")
    if i.size == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    if not (np.issubdtype(i.dtype, np.integer) and np.issubdtype(j.dtype, np.integer)):
        raise ValueError("pairs must be integer index arrays")
    if min(i.min(), j.min()) < 0 or max(i.max(), j.max()) >= n:
        raise ValueError(f"pairs index out of range for {n} drones")
    keep = i != j  # a drone does not repel itself
    return i[keep].astype(np.intp), j[keep].astype(np.intp)


def _agent_terms(
    pos: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None,
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, int]:
    p = _points(pos, "pos")
    n = p.shape[0]
    i, j = _pairs(pairs, n)
    away, dist = _unit(p[i] - p[j])  # from j toward i, (P, 3)
    clearance = dist - 2.0 * drone_radius - settings.margin
    u, du = _khatib(clearance, settings.k_agent, settings.agent_influence, settings.epsilon)
    return i, j, u, du[:, None] * away, n


def agent_potential(
    pos: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None = None,
) -> FloatArray:
    """Inter-agent (classic Khatib) potential felt by every drone [m^2/s], shape (N,).

    Drone ``i`` feels ``sum_j 1/2 k_agent (1/R_ij - 1/X0a)^2`` over the other drones with
    clearance ``R_ij = |p_i - p_j| - 2 drone_radius - margin < X0a`` (``agent_influence``).

    Args:
        pos: drone positions [m], shape (N, 3).
        drone_radius: collision radius of a drone [m].
        settings: supplies ``k_agent``, ``agent_influence``, ``margin``, ``epsilon``.
        pairs: optional candidate pairs ``(i, j)``, two integer arrays of equal length, each
            unordered pair listed once (as ``scipy.spatial.cKDTree.query_pairs(...,
            output_type="ndarray").T`` gives them); both drones of a pair feel it. Pairs with
            ``i == j`` are ignored. ``None`` (default) means all pairs.
    """
    i, j, u, _, n = _agent_terms(pos, drone_radius=drone_radius, settings=settings, pairs=pairs)
    out = np.bincount(i, weights=u, minlength=n) + np.bincount(j, weights=u, minlength=n)
    return out.astype(np.float64, copy=False)


def agent_gradient(
    pos: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None = None,
) -> FloatArray:
    """Gradient of each drone's :func:`agent_potential` w.r.t. its own position, (N, 3).

    The other drones are held fixed. Minus this is the inter-agent repulsive velocity [m/s].
    Arguments as in :func:`agent_potential`.
    """
    i, j, _, g, n = _agent_terms(pos, drone_radius=drone_radius, settings=settings, pairs=pairs)
    out = np.empty((n, 3))
    for k in range(3):  # three coordinates, not a loop over drones
        out[:, k] = np.bincount(i, weights=g[:, k], minlength=n) - np.bincount(
            j, weights=g[:, k], minlength=n
        )
    return out
