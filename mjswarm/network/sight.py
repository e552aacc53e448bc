"""Line of sight between drones, blocked by the scene's obstacles (MuJoCo's ray casts).

The only MuJoCo import of :mod:`mjswarm.network`.  A segment from sender to receiver is
blocked when MuJoCo's ray from the sender along it hits an obstacle geom before the
receiver.  The rays see the obstacles' exact geometry (boxes, cylinders, meshes), nothing
else: the drones, the floor and any other geom are left out.  Rays are cast only for the
segments that enter an obstacle geom's world-aligned bounds (its own box, MuJoCo's
``geom_aabb``, at its pose; one compiled call, :mod:`mjswarm.kernels.sight`): a segment
that misses every box misses every geom, so the answers are the rays' for every link.
In flight the simulation keeps one (``Simulation.sight``, ``WorldState.sight``).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.kernels.sight import segments_meet_boxes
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
        pos = np.ascontiguousarray(positions, dtype=np.float64)
        # the segments that enter an obstacle geom's bounds (of non-zero length)
        meets = np.empty(sender.size, dtype=bool)
        segments_meet_boxes(pos, sender, receiver, self._lo, self._hi, meets)
        cand = np.flatnonzero(meets)
        if cand.size == 0:
            return out
        # their rays, each sender's in one call (the candidates in sender order)
        order = cand if cand.size == 1 else cand[np.argsort(sender[cand], kind="stable")]
        snd = sender[order]
        vec = pos[receiver[order]] - pos[snd]
        length = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        geomid = np.empty(order.size, dtype=np.int32)
        dist = np.empty(order.size)
        cuts = (np.flatnonzero(snd[1:] != snd[:-1]) + 1).tolist()
        for a, b in zip([0, *cuts], [*cuts, order.size]):
            mujoco.mj_multiRay(
                self.model,
                self.data,
                pos[snd[a]],
                vec[a:b].reshape(-1),
                self._groups,
                1,
                -1,
                geomid[a:b],
                dist[a:b],
                None,
                b - a,
                float(length[a:b].max()) + 1.0,
            )
        # the ray is p + x vec: a hit with 0 <= x < 1 lies before the receiver
        out[order] = (geomid >= 0) & (dist >= 0.0) & (dist < 1.0)
        return out
