"""Artificial potential fields (APF): attraction, obstacle and inter-agent repulsion.

No MuJoCo. The functions here check their inputs and call the compiled kernels of
:mod:`mjswarm.kernels.field`, the field's one implementation: one call over all ``N``
drones and ``M`` obstacles, no Python loop over either. Positions are in metres,
velocities in m/s, world frame z-up, drone axis first, float64.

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
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjswarm.errors import ConfigError

__all__ = [
    "FIELDS",
    "APFSettings",
    "Ellipse",
    "agent_gradient",
    "agent_potential",
    "all_pairs",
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
        floor_influence: influence distance [m] of the floor's repulsion (> ``epsilon``);
            None (default): ``influence``, the floor repels like any other surface.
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
    floor_influence: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.field, str) or self.field not in FIELDS:
            valid = ", ".join(repr(f) for f in FIELDS)
            raise ConfigError(f"field: must be one of {valid}, got {self.field!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "field" or (f.name == "floor_influence" and value is None):
                continue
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
        for name in ("influence", "agent_influence", "floor_influence"):
            if getattr(self, name) is not None and getattr(self, name) <= self.epsilon:
                raise ConfigError(
                    f"{name}: must be > epsilon ({self.epsilon:g}), got {getattr(self, name):g}"
                )

    @property
    def floor_reach(self) -> float:
        """The floor's influence distance [m]: ``floor_influence``, else ``influence``."""
        return self.influence if self.floor_influence is None else self.floor_influence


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


_F64 = np.dtype(np.float64)

#: :mod:`mjswarm.kernels.field`, imported at the first call that needs it (importing Numba
#: costs a few tenths of a second, which the commands that never evaluate a field skip)
_field: Any = None


def _kernels() -> Any:
    """:mod:`mjswarm.kernels.field` (imported now if not yet)."""
    global _field
    from mjswarm.kernels import field

    _field = field
    return field


_GAINS: dict[tuple[int, float], tuple[APFSettings, FloatArray]] = {}


def _gains(s: APFSettings, drone_radius: float) -> FloatArray:
    """The kernels' gains array of ``s`` and ``drone_radius`` (cached: settings are frozen)."""
    key = (id(s), drone_radius)
    hit = _GAINS.get(key)
    if hit is not None and hit[0] is s:
        return hit[1]
    gains: FloatArray = (_field or _kernels()).gains(
        k_rep=s.k_rep, influence=s.influence, epsilon=s.epsilon, margin=s.margin, k_v=s.k_v,
        c_max=s.c_max, k_agent=s.k_agent, agent_influence=s.agent_influence,
        tangential=s.tangential, k_att=s.k_att, max_speed=s.max_speed,
        drone_radius=float(drone_radius),
    )  # fmt: skip
    gains.setflags(write=False)
    if len(_GAINS) > 64:
        _GAINS.clear()
    _GAINS[key] = (s, gains)
    return gains


def _points(x: ArrayLike, name: str) -> FloatArray:
    """``x`` as a C-contiguous float64 array of shape (K, 3); an empty input becomes (0, 3)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.ndim == 2 and x.shape[1] == 3:
        if x.shape[0] == 0:
            return _NO_ROWS  # one empty array: one compiled signature, read-only or not
        if x.flags.c_contiguous:  # already as the kernels take it
            return x
    arr = np.asarray(x, dtype=np.float64)
    if arr.size == 0:
        return _NO_ROWS
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (K, 3), got {arr.shape}")
    return np.ascontiguousarray(arr)


def _radii(x: ArrayLike, m: int, name: str = "obs_radius") -> FloatArray:
    """``x`` as a C-contiguous float64 array of shape (m,)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.shape == (m,) and x.flags.c_contiguous:
        return x  # already as the kernels take it
    arr = np.ascontiguousarray(np.asarray(x, dtype=np.float64).reshape(-1))
    if arr.shape != (m,):
        raise ValueError(f"{name} must have shape ({m},), got {np.shape(x)}")
    return arr


def _like(x: ArrayLike, n: int, name: str) -> FloatArray:
    """``x`` as a C-contiguous (n, 3) float64 array (a single (3,) vector is shared)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.shape == (n, 3) and x.flags.c_contiguous:
        return x  # already as the kernels take it
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape == (n, 3):
        return np.ascontiguousarray(arr)
    try:
        return np.ascontiguousarray(np.broadcast_to(arr, (n, 3)))
    except ValueError:
        raise ValueError(f"{name} must have shape ({n}, 3) or (3,), got {arr.shape}") from None


def _indices(x: ArrayLike) -> IntArray:
    return np.ascontiguousarray(np.asarray(x).reshape(-1), dtype=np.intp)


_NONE = np.zeros(0, dtype=np.intp)  # "all pairs": the kernels ignore the index arrays
_NO_ROWS = np.zeros((0, 3))
_NO_RADII = np.zeros(0)


def inflated_radius(
    obs_radius: ArrayLike, *, drone_radius: float, settings: APFSettings
) -> FloatArray:
    """Lateral safety semi-axis ``b = r + drone_radius + margin`` [m], shape (M,)."""
    r = np.asarray(obs_radius, dtype=np.float64).reshape(-1)
    return np.ascontiguousarray((r + drone_radius) + settings.margin)


def limit_speed(v: ArrayLike, max_speed: float | np.ndarray) -> FloatArray:
    """Scale each row of ``v`` (..., 3) [m/s] down to at most ``max_speed``; direction kept.

    ``max_speed`` is one cap [m/s] or one per row, shape (N,).
    """
    arr = np.asarray(v, dtype=np.float64)
    rows = np.ascontiguousarray(arr.reshape(-1, 3))
    cap = np.ascontiguousarray(np.asarray(max_speed, dtype=np.float64).reshape(-1))
    if cap.shape[0] not in (1, rows.shape[0]):
        raise ValueError(f"max_speed must be one value or one per row, got shape {cap.shape}")
    out: FloatArray = (_field or _kernels()).limit_rows(rows, cap).reshape(arr.shape)
    return out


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


# --------------------------------------------------------------------------- sphere obstacles


def _obstacle_terms(
    pos: ArrayLike,
    vel: ArrayLike | None,
    obs_pos: ArrayLike,
    obs_vel: ArrayLike | None,
    obs_radius: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
) -> tuple[FloatArray, FloatArray]:
    """Potential (N,) and gradient (N, 3) of the sphere obstacles, improved if ``vel``."""
    p = _points(pos, "pos")
    n = p.shape[0]
    o = _points(obs_pos, "obs_pos")
    m = o.shape[0]
    b = inflated_radius(_radii(obs_radius, m), drone_radius=drone_radius, settings=settings)
    improved = vel is not None
    v = _like(vel, n, "vel") if vel is not None else p
    ov = _like(obs_vel, m, "obs_vel") if (obs_vel is not None and m) else o
    k = _gains(settings, drone_radius)
    u, g = np.zeros(n), np.zeros((n, 3))
    (_field or _kernels()).obstacles_into(
        u, g, True, p, v, o, ov, b, _NONE, _NONE, True, improved, k
    )
    return u, g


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
    kw = {"drone_radius": drone_radius, "settings": settings}
    return _obstacle_terms(pos, None, obs_pos, None, obs_radius, **kw)[0]  # type: ignore[arg-type]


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
    kw = {"drone_radius": drone_radius, "settings": settings}
    return _obstacle_terms(pos, None, obs_pos, None, obs_radius, **kw)[1]  # type: ignore[arg-type]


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
    n, m = vr.shape[:2]
    b = np.broadcast_to(np.asarray(semi_minor, dtype=np.float64), (n, m))
    rows = np.broadcast_to(p[:, None, :], (n, m, 3))
    f1, f2, a, c, axis = (_field or _kernels()).ellipse(
        np.ascontiguousarray(rows.reshape(-1, 3)),
        np.ascontiguousarray(vr.reshape(-1, 3)),
        np.ascontiguousarray(b.reshape(-1)),
        settings.k_v,
        settings.c_max,
    )
    return Ellipse(
        f1=f1.reshape(n, m, 3),
        f2=f2.reshape(n, m, 3),
        a=a.reshape(n, m),
        c=c.reshape(n, m),
        axis=axis.reshape(n, m, 3),
    )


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
    kw = {"drone_radius": drone_radius, "settings": settings}
    return _obstacle_terms(pos, vel, obs_pos, obs_vel, obs_radius, **kw)[0]  # type: ignore[arg-type]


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
    kw = {"drone_radius": drone_radius, "settings": settings}
    return _obstacle_terms(pos, vel, obs_pos, obs_vel, obs_radius, **kw)[1]  # type: ignore[arg-type]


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
        point: ``(K, 3)`` nearest points on the surfaces [m] (read where ``inset > 0``).
        surface_vel: ``(K, 3)`` velocity of each surface [m/s] (its obstacle's; read
            where ``inset > 0``), or anything that broadcasts to it.
        inset: ``(K,)`` radius of the touching sphere [m] (0: a plane, classic field).
        drone_radius: radius of the drones' collision sphere [m].
        settings: gains and limits (``field``, ``k_rep``, ``influence``, ``margin``,
            ``epsilon``, ``k_v``, ``c_max``).
        measured_at: ``(N, 3)`` the drones' positions when the pairs were measured [m].

    Raises:
        IndexError: a drone index out of range.
    """
    p = _points(pos, "pos")
    n = p.shape[0]
    i = _indices(drone)
    count = i.size
    if count == 0 or settings.field == "off":
        return np.zeros((n, 3))
    at = p if measured_at is None else _like(measured_at, n, "measured_at")
    d = _radii(dist, count, "dist")
    e = _like(np.asarray(direction, dtype=np.float64).reshape(-1, 3), count, "direction")
    ell = _radii(inset, count, "inset")
    pt = _like(point, count, "point")
    sv = _like(surface_vel, count, "surface_vel")
    _, grad = (_field or _kernels()).surface_field(
        p, _like(vel, n, "vel"), at, i, d, e, pt, sv, ell, settings.field == "improved",
        _gains(settings, drone_radius),
    )  # fmt: skip
    out: FloatArray = grad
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
    return _indices(i[keep]), _indices(j[keep])


def _agent_terms(
    pos: ArrayLike,
    *,
    drone_radius: float,
    settings: APFSettings,
    pairs: tuple[ArrayLike, ArrayLike] | None,
) -> tuple[FloatArray, FloatArray]:
    p = _points(pos, "pos")
    i, j = (_NONE, _NONE) if pairs is None else _pairs(pairs, p.shape[0])
    k = _gains(settings, drone_radius)
    n = p.shape[0]
    u, g = np.zeros(n), np.zeros((n, 3))
    (_field or _kernels()).agents_into(u, g, True, p, i, j, pairs is None, k)
    return u, g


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
    return _agent_terms(pos, drone_radius=drone_radius, settings=settings, pairs=pairs)[0]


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
    return _agent_terms(pos, drone_radius=drone_radius, settings=settings, pairs=pairs)[1]
