"""The one geometry query: exact distances from every drone to every surface near it.

For each drone, the signed distance from its collision geometry to each
obstacle's surface, to the floor and to the other drones within a range, with
the nearest points on both, all computed by MuJoCo's own collision pipeline
(its broad and narrow phase, convex pairs by its native GJK/EPA). No shape is
approximated: a 30 m trunk is a cylinder, a wall is a box, a mesh is its convex
parts.

How: MuJoCo 3.9 and later report a pair of geoms as a contact when their
distance is below ``margin + gap`` and give it a force only when it is below
``margin``; a pair's gap is the sum of its two geoms'. The query keeps a copy of
the scene's model whose drone, obstacle and floor geoms have ``margin = 0`` and
``gap = range / 2``, so that every pair of them is reported out to the range, and
its own ``MjData``. Each query copies the poses (``qpos`` and the mocap bodies)
from the simulation, runs ``mj_kinematics`` and ``mj_collision`` on the copy, and
reads the contact list: force-free by construction, and the simulation's own
contacts are left as they are. (A gap of the whole range on the drones alone
would reach obstacles as far, but drone pairs to twice the range: at 100 drones
2,840 drone-pair contacts of which 1,057 are in range, and a query 2.2 times
slower.)

The contact list gives each pair's distance exactly only where MuJoCo has a closed
form for it (a plane and anything; sphere with sphere, capsule, cylinder or box;
capsule with capsule or box). Every other pair (the drone's cylinder with another
cylinder, a box, a capsule or a mesh; meshes; ellipsoids) goes through the general
convex narrow phase, which inflates both shapes by their gap and reads the depth of
the inflated overlap by EPA: with a gap of metres the inflated shapes are nearly
round, EPA stops short of the depth, and the distance comes out wrong by up to 0.8 m,
at any separation and by an amount that depends on the range (mostly too large: two
discs overlapping by 4 mm read +0.13 m at a 5 m range; two overlapping by 0.01 m
read -0.45 m, normal reversed). The query recomputes those pairs
with ``mj_geomDistance`` (the shapes as they are, no gap: GJK for the distance, EPA
only on the true overlap), so every listed distance is exact.

Everything is returned as flat pair lists (drone axis first, SI units), so the
cost grows with the pairs in range, not with drones x obstacles.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjswarm.errors import ConfigError

__all__ = ["GeometryQuery", "PairDistances", "Proximity", "copy_poses"]


@dataclass(frozen=True)
class PairDistances:
    """Distances of pairs (one row per drone-thing pair in range, nearest contact only).

    Rows come in MuJoCo's contact order (deterministic for a given scene and state).

    Attributes:
        drone: ``(K,)`` drone index of each pair.
        other: ``(K,)`` index of the other thing (obstacle index, or drone index).
        dist: ``(K,)`` signed surface distance [m]; negative when they overlap.
        point_drone: ``(K, 3)`` nearest point on the drone's collision geometry [m].
        point_other: ``(K, 3)`` nearest point on the other surface [m].
        direction: ``(K, 3)`` unit vector from ``point_drone`` towards ``point_other``
            (the direction in which the drone would hit the surface; for overlapping
            pairs, the direction the other surface pushes the drone away from).
    """

    drone: np.ndarray
    other: np.ndarray
    dist: np.ndarray
    point_drone: np.ndarray
    point_other: np.ndarray
    direction: np.ndarray

    def __len__(self) -> int:
        return int(self.dist.shape[0])

    def nearest(self, n: int) -> np.ndarray:
        """``(n,)`` the smallest distance of each drone over its pairs (+inf when none) [m]."""
        out = np.full(n, np.inf)
        np.minimum.at(out, self.drone, self.dist)
        return out


class Proximity:
    """The answer of one query, at one instant.

    Every pair in range is listed once, the drone first. The other side is coded
    as ``0 <= other < N`` another drone, ``N <= other < N + M`` obstacle ``other - N``,
    ``other == N + M`` the floor; :attr:`obstacles`, :attr:`floor`, :attr:`drones`
    and :attr:`surfaces` split them (each computed on first use).

    Attributes:
        time: the simulation time of the poses [s].
        range: the query range [m]: pairs farther apart are not listed.
        n, m: numbers of drones and obstacles.
        pairs: all pairs, ``other`` coded as above.
    """

    def __init__(self, time: float, range: float, n: int, m: int, pairs: PairDistances) -> None:
        self.time = time
        self.range = range
        self.n = n
        self.m = m
        self.pairs = pairs
        self._cache: dict[str, PairDistances] = {}

    def _select(self, name: str, lo: int, hi: int, offset: int) -> PairDistances:
        got = self._cache.get(name)
        if got is None:
            from mjswarm.kernels.tick import select_pairs  # Numba, where it is asked

            p = self.pairs
            got = PairDistances(*select_pairs(
                p.drone, p.other, p.dist, p.point_drone, p.point_other, p.direction,
                lo, hi, offset,
            ))  # fmt: skip
            self._cache[name] = got
        return got

    @property
    def drones(self) -> PairDistances:
        """Drone-drone pairs, each unordered pair once with ``drone < other``."""
        return self._select("drones", 0, self.n, 0)

    @property
    def obstacles(self) -> PairDistances:
        """Drone-obstacle pairs, ``other`` the obstacle's index in the mission."""
        return self._select("obstacles", self.n, self.n + self.m, self.n)

    @property
    def floor(self) -> PairDistances:
        """Drone-floor pairs (``other`` is 0)."""
        return self._select("floor", self.n + self.m, self.n + self.m + 1, self.n + self.m)

    @property
    def surfaces(self) -> PairDistances:
        """Obstacles and the floor together: ``other`` is the obstacle index, ``M`` the floor."""
        return self._select("surfaces", self.n, self.n + self.m + 1, self.n)


_EMPTY_I = np.zeros(0, dtype=np.intp)
_EMPTY_F = np.zeros(0)
_EMPTY_3 = np.zeros((0, 3))
_NO_PAIRS = PairDistances(_EMPTY_I, _EMPTY_I, _EMPTY_F, _EMPTY_3, _EMPTY_3, _EMPTY_3)
#: the least rows of pair arrays a query allocates at a time (about 0.8 MB)
_ROWS = 8192

_G = mujoco.mjtGeom
#: geom type pairs whose contact distance MuJoCo computes in closed form, exact at any gap
#: (measured against ``mj_geomDistance`` over random poses); every other pair is recomputed
_CLOSED_FORM = (
    [(_G.mjGEOM_PLANE, t) for t in range(int(_G.mjNGEOMTYPES))]
    + [(_G.mjGEOM_SPHERE, t) for t in (_G.mjGEOM_SPHERE, _G.mjGEOM_CAPSULE)]
    + [(_G.mjGEOM_SPHERE, t) for t in (_G.mjGEOM_CYLINDER, _G.mjGEOM_BOX)]
    + [(_G.mjGEOM_CAPSULE, t) for t in (_G.mjGEOM_CAPSULE, _G.mjGEOM_BOX)]
)


def _recompute_table() -> np.ndarray:
    """``(T, T)`` bool by geom type: True where the contact distance must be recomputed."""
    n = int(_G.mjNGEOMTYPES)
    table = np.ones((n, n), dtype=bool)
    for a, b in _CLOSED_FORM:
        table[int(a), int(b)] = table[int(b), int(a)] = False
    return table


def copy_poses(model: mujoco.MjModel, source: mujoco.MjData, target: mujoco.MjData) -> None:
    """Give ``target`` (a copy's data) the poses and time of ``source``, then its kinematics.

    ``model`` is ``target``'s model, a copy of ``source``'s (same bodies and joints).
    """
    target.qpos[:] = source.qpos
    target.mocap_pos[:] = source.mocap_pos
    target.mocap_quat[:] = source.mocap_quat
    target.time = source.time
    mujoco.mj_kinematics(model, target)


class GeometryQuery:
    """Exact surface distances around every drone, from MuJoCo's collision pipeline.

    Args:
        model: the simulation's compiled scene.
        drone_geoms: ``(N,)`` the collision geom of each drone, in drone order.
        obstacle_geoms: for each obstacle, its collision geoms (a mesh split into
            convex parts has several).
        floor_geom: the floor's geom id, or -1 when there is none.
        range: query range [m] (> 0): pairs farther apart than this are not listed.

    The model is copied once; :meth:`query` then costs one ``mj_kinematics`` and
    one ``mj_collision`` of the copy, one ``mj_geomDistance`` for each pair in range
    without a closed form (see the module's notes), and a few array operations.
    """

    # the answers' rows and one query's scratch (see _new_rows)
    _rows: int
    _used: int
    _drone: np.ndarray
    _other: np.ndarray
    _dist: np.ndarray
    _pd: np.ndarray
    _po: np.ndarray
    _dir: np.ndarray
    _kept: np.ndarray
    _flip: np.ndarray
    _redo: np.ndarray

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        drone_geoms: Sequence[int],
        obstacle_geoms: Sequence[Sequence[int]],
        floor_geom: int = -1,
        range: float,
    ) -> None:
        if not np.isfinite(range) or range <= 0:
            raise ConfigError(f"geometry query range must be a positive distance, got {range}")
        self.range = float(range)
        self.n = len(drone_geoms)
        self.m = len(obstacle_geoms)
        m = copy.deepcopy(model)
        m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        drones = np.asarray(drone_geoms, dtype=np.intp)
        surfaces = [g for geoms in obstacle_geoms for g in geoms]
        if floor_geom >= 0:
            surfaces.append(floor_geom)
        near = np.concatenate([drones, np.asarray(surfaces, dtype=np.intp)])
        m.geom_margin[near] = 0.0
        m.geom_gap[near] = 0.5 * self.range
        self.model = m
        self.data = mujoco.MjData(m)
        # geom id -> code: drone i -> i, obstacle j -> N + j, floor -> N + M, else a large
        # number (never the smaller side of a pair, so never taken for a drone)
        nothing = np.iinfo(np.intp).max // 4
        code = np.full(m.ngeom, nothing, dtype=np.intp)
        for j, geoms in enumerate(obstacle_geoms):
            code[np.asarray(geoms, dtype=np.intp)] = self.n + j
        if floor_geom >= 0:
            code[floor_geom] = self.n + self.m
        code[drones] = np.arange(self.n)
        self._code = code
        self._stride = self.n + self.m + 1
        self._types = np.asarray(m.geom_type, dtype=np.intp)
        self._recompute = _recompute_table()
        from mjswarm.kernels.mujoco_c import geom_distance_address, struct_address
        from mjswarm.kernels.tick import (  # Numba, where it is queried
            contact_pairs,
            exact_pairs,
            pair_rows,
            recomputed_pairs,
        )

        self._pairs, self._compact = contact_pairs, pair_rows
        self._exact_c, self._recomputed = exact_pairs, recomputed_pairs
        # mj_geomDistance called from the compiled kernel (0: from Python, pair by pair)
        self._geom_distance = geom_distance_address()
        self._address = struct_address
        self._new_rows(0)

    def query(self, data: mujoco.MjData) -> Proximity:
        """Distances at the poses of ``data`` (the simulation's; it is only read)."""
        q = self.data
        # the poses and time of ``data``, then the copy's kinematics (copy_poses, inlined)
        q.qpos[:] = data.qpos
        q.mocap_pos[:] = data.mocap_pos
        q.mocap_quat[:] = data.mocap_quat
        q.time = data.time
        mujoco.mj_kinematics(self.model, q)
        mujoco.mj_collision(self.model, q)
        ncon = q.ncon
        if ncon == 0:
            return Proximity(data.time, self.range, self.n, self.m, _NO_PAIRS)
        if self._used + ncon > self._rows:
            self._new_rows(ncon)
        o = self._used
        drone, other, dist = self._drone[o:], self._other[o:], self._dist[o:]
        point_drone, point_other, normal = self._pd[o:], self._po[o:], self._dir[o:]
        out = (drone, other, dist, point_drone, point_other, normal)
        con = q.contact
        # the drone-thing pairs in range, their normals leaving the drone, their nearest
        # points; consecutive rows of one pair (a multi-point manifold) give their nearest
        k, r = self._pairs(
            con.geom[:ncon],
            con.dist[:ncon],
            con.frame[:ncon],
            con.pos[:ncon],
            self._code,
            self._types,
            self._recompute,
            self.n,
            self._stride,
            self.range,
            out,
            self._kept,
            self._flip,
            self._redo,
        )
        if r:  # pairs without a closed form, recomputed, then compacted
            self._exact(
                self._redo[:r], self._kept, self._flip, dist, point_drone, point_other, normal
            )
            k = self._compact(out, k, self._stride, self.range)
        if k == 0:
            return Proximity(data.time, self.range, self.n, self.m, _NO_PAIRS)
        self._used = o + k  # these rows are this answer's, never written again
        pairs = PairDistances(
            drone=drone[:k],
            other=other[:k],
            dist=dist[:k],
            point_drone=point_drone[:k],
            point_other=point_other[:k],
            direction=normal[:k],
        )
        return Proximity(data.time, self.range, self.n, self.m, pairs)

    def _new_rows(self, ncon: int) -> None:
        """Fresh arrays for the answers of the next queries (at least ``ncon`` rows).

        Each answer's pairs are rows of these arrays that no later query writes (the next
        answers take the rows after them), so an answer a hook keeps stays as it was; the
        arrays are freed when no answer holds them any more.
        """
        rows = max(_ROWS, 64 * ncon)
        self._rows, self._used = rows, 0
        self._drone = np.empty(rows, dtype=np.intp)
        self._other = np.empty(rows, dtype=np.intp)
        self._dist = np.empty(rows)
        self._pd, self._po, self._dir = (
            np.empty((rows, 3)),
            np.empty((rows, 3)),
            np.empty((rows, 3)),
        )
        # the scratch of one query (as many rows: at least its contacts)
        self._kept = np.empty((rows, 2), dtype=np.intp)
        self._flip = np.empty(rows, dtype=bool)
        self._redo = np.empty(rows, dtype=np.intp)

    def _exact(
        self,
        rows: np.ndarray,
        geom: np.ndarray,
        flip: np.ndarray,
        dist: np.ndarray,
        point_drone: np.ndarray,
        point_other: np.ndarray,
        normal: np.ndarray,
    ) -> None:
        """Overwrite ``rows`` of the pair arrays with ``mj_geomDistance`` (in place).

        ``geom`` is ``(K, 2)`` the contacts' geoms, ``flip`` where the drone is the second.
        A distance at or beyond the range comes back as the range (the caller drops it).
        The calls are made by the compiled kernel where it has the function's address
        (:mod:`mjswarm.kernels.mujoco_c`), else one by one from Python; the same function
        either way.
        """
        fromto = np.zeros((rows.shape[0], 6))
        if self._geom_distance:  # the structs' addresses now (the model and data it holds)
            model, data = self._address(self.model), self._address(self.data)
            self._exact_c(
                self._geom_distance, model, data, rows, geom, flip, self.range, fromto, dist,
                point_drone, point_other, normal,
            )  # fmt: skip
            return
        m, d, reach, gd = self.model, self.data, self.range, mujoco.mj_geomDistance
        g = geom[rows]
        f = flip[rows]
        drone = np.where(f, g[:, 1], g[:, 0]).tolist()
        other = np.where(f, g[:, 0], g[:, 1]).tolist()
        got = np.array([gd(m, d, a, b, reach, ft) for a, b, ft in zip(drone, other, fromto)])
        self._recomputed(rows, got, fromto, reach, dist, point_drone, point_other, normal)
