"""Line of sight between drones, blocked by the scene's obstacles (MuJoCo's ray casts).

The only MuJoCo import of :mod:`mjswarm.network`.  A segment from sender to receiver is
blocked when MuJoCo's ray from the sender along it hits an obstacle geom before the
receiver.  The rays see the obstacles' exact geometry (boxes, cylinders, meshes), nothing
else: the drones, the floor and any other geom are left out.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.world.geometry import copy_poses

__all__ = ["LineOfSight"]

_GROUP = mujoco.mjNGROUP - 1  # the one geom group the rays look at, in the copy
_SLACK = 1e-6  # [m] added to the geoms' boxes: a grazing ray is still cast


class LineOfSight:
    """Which sender-receiver segments an obstacle cuts.

    Args:
        model: the simulation's compiled scene (copied: the copy puts the obstacle geoms,
            made visible to rays, alone in one geom group; the simulation's model is left as
            it is).
        obstacle_geoms: the geom ids that block: a flat list, or one list per obstacle (as
            :class:`~mjswarm.world.geometry.GeometryQuery` takes them).

    Use: :meth:`update` with the simulation's ``MjData`` when the obstacles have moved
    (their poses are copied, then ``mj_kinematics``), then :meth:`blocked`.
    """

    def __init__(
        self, model: mujoco.MjModel, *, obstacle_geoms: Sequence[int] | Sequence[Sequence[int]]
    ) -> None:
        flat = [g for item in obstacle_geoms for g in np.atleast_1d(np.asarray(item)).tolist()]
        geoms = np.asarray(flat, dtype=np.intp)
        if geoms.size and (geoms.min() < 0 or geoms.max() >= model.ngeom):
            raise ConfigError(
                f"line of sight: obstacle geom ids must be in 0..{model.ngeom - 1}; got "
                f"{geoms.tolist()}"
            )
        m = copy.deepcopy(model)
        m.geom_group[:] = 0
        m.geom_group[geoms] = _GROUP
        # mj_ray skips invisible geoms (alpha 0): collision-only geoms must still block
        m.geom_matid[geoms] = -1
        m.geom_rgba[geoms, 3] = 1.0
        self.model = m
        self.data = mujoco.MjData(m)
        self.geoms = geoms
        # each obstacle geom's box in its own frame (MuJoCo's aabb: centre, half sizes),
        # whose world-aligned bounds at the current poses (_bounds) hold the geom: a
        # segment that misses every one needs no ray; a plane is unbounded
        aabb = np.asarray(m.geom_aabb, dtype=np.float64)[geoms]
        self._box_centre, self._box_half = aabb[:, :3], aabb[:, 3:] + _SLACK
        self._unbounded = np.asarray(m.geom_type)[geoms] == mujoco.mjtGeom.mjGEOM_PLANE
        self._lo = np.empty((geoms.size, 3))
        self._hi = np.empty((geoms.size, 3))
        self._groups = np.zeros(mujoco.mjNGROUP, dtype=np.uint8)
        self._groups[_GROUP] = 1
        mujoco.mj_kinematics(m, self.data)
        self._bounds()

    def update(self, data: mujoco.MjData) -> None:
        """Take the poses of ``data`` (the simulation's; it is only read)."""
        copy_poses(self.model, data, self.data)
        self._bounds()

    def _bounds(self) -> None:
        """Each obstacle geom's world-aligned bounds ``(K, 3)`` at the current poses."""
        g = self.geoms
        rot = self.data.geom_xmat[g].reshape(-1, 3, 3)  # world_R_geom
        centre = self.data.geom_xpos[g] + np.einsum("kij,kj->ki", rot, self._box_centre)
        half = np.einsum("kij,kj->ki", np.abs(rot), self._box_half)
        np.subtract(centre, half, out=self._lo)
        np.add(centre, half, out=self._hi)
        self._lo[self._unbounded], self._hi[self._unbounded] = -np.inf, np.inf

    def blocked(
        self, positions: np.ndarray, sender: np.ndarray, receiver: np.ndarray
    ) -> np.ndarray:
        """(M,) bool: True where an obstacle cuts the segment sender -> receiver.

        Args:
            positions: (N, 3) [m] where each drone's antenna is.
            sender, receiver: (M,) drone indices.

        One ``mj_multiRay`` per distinct sender, its rays to those of its receivers whose
        segment meets an obstacle geom's world-aligned bounds (no other can be cut).
        """
        sender = np.asarray(sender, dtype=np.intp)
        receiver = np.asarray(receiver, dtype=np.intp)
        out = np.zeros(sender.size, dtype=bool)
        if sender.size == 0 or self.geoms.size == 0:
            return out
        pos = np.asarray(positions, dtype=np.float64)
        start = pos[sender]
        vec = pos[receiver] - start
        length2 = np.einsum("ij,ij->i", vec, vec)
        # the geoms whose bounds meet the drones' (every segment lies within those), then
        # the segments p + x vec, x in [0, 1], that enter one's bounds (M, K): the slab
        # test, the parameters where each coordinate is within them, intersected
        lo, hi = self._lo, self._hi
        near = np.flatnonzero(
            (hi >= pos.min(axis=0)).all(axis=1) & (lo <= pos.max(axis=0)).all(axis=1)
        )
        if near.size == 0:
            return out
        lo, hi = lo[near], hi[near]
        a, v = start[:, None, :], vec[:, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - a) / v, (hi - a) / v
        flat = v == 0.0  # parallel to a pair of faces: between them throughout, or never
        between = (a >= lo) & (a <= hi)
        enter = np.where(flat, np.where(between, -np.inf, np.inf), np.minimum(t1, t2))
        leave = np.where(flat, np.where(between, np.inf, -np.inf), np.maximum(t1, t2))
        meets = np.maximum(enter.max(axis=2), 0.0) <= np.minimum(leave.min(axis=2), 1.0)
        cand = np.flatnonzero(meets.any(axis=1) & (length2 > 0.0))
        if cand.size == 0:
            return out
        order = cand[np.argsort(sender[cand], kind="stable")]
        first = sender[order]
        cuts = np.flatnonzero(first[1:] != first[:-1]) + 1
        length = np.sqrt(length2)
        for rows in np.split(order, cuts):
            k = rows.size
            geomid = np.zeros(k, dtype=np.int32)
            dist = np.zeros(k)
            mujoco.mj_multiRay(
                self.model,
                self.data,
                pos[sender[rows[0]]].copy(),
                np.ascontiguousarray(vec[rows]).reshape(-1),
                self._groups,
                1,
                -1,
                geomid,
                dist,
                None,
                k,
                float(length[rows].max()) + 1.0,
            )
            # the ray is p + x vec: a hit with 0 <= x < 1 lies before the receiver
            out[rows] = (geomid >= 0) & (dist >= 0.0) & (dist < 1.0)
        return out
