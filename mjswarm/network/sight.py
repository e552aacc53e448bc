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
        self._groups = np.zeros(mujoco.mjNGROUP, dtype=np.uint8)
        self._groups[_GROUP] = 1
        mujoco.mj_kinematics(m, self.data)

    def update(self, data: mujoco.MjData) -> None:
        """Take the poses of ``data`` (the simulation's; it is only read)."""
        copy_poses(self.model, data, self.data)

    def blocked(
        self, positions: np.ndarray, sender: np.ndarray, receiver: np.ndarray
    ) -> np.ndarray:
        """(M,) bool: True where an obstacle cuts the segment sender -> receiver.

        Args:
            positions: (N, 3) [m] where each drone's antenna is.
            sender, receiver: (M,) drone indices.

        One ``mj_multiRay`` per distinct sender, its rays to all its receivers.
        """
        sender = np.asarray(sender, dtype=np.intp)
        receiver = np.asarray(receiver, dtype=np.intp)
        out = np.zeros(sender.size, dtype=bool)
        if sender.size == 0 or self.geoms.size == 0:
            return out
        pos = np.asarray(positions, dtype=np.float64)
        vec = pos[receiver] - pos[sender]
        length = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        order = np.argsort(sender, kind="stable")
        starts = np.flatnonzero(np.r_[True, sender[order][1:] != sender[order][:-1]])
        ends = np.r_[starts[1:], order.size]
        for a, b in zip(starts, ends):
            rows = order[a:b]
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
            out[rows] = (geomid >= 0) & (dist >= 0.0) & (dist < 1.0) & (length[rows] > 0)
        return out
