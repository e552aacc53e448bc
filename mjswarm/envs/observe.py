"""Per-drone observations in the drone's body frame, batched over drones.

One row per observed drone ``i`` (``R_i`` its ``world_R_body``; every vector below is
turned into the body frame by ``R_i^T``):

==============  =====  ==========================================================
slice           size   meaning
==============  =====  ==========================================================
``up``          3      world +z in the body frame (the attitude, less the heading)
``vel``         3      velocity [m/s]
``omega``       3      body angular velocity [rad/s]
``goal``        3      goal (slot) position minus the drone's [m]
``goal_vel``    3      goal velocity minus the drone's [m/s]
``neighbours``  7 k    the ``k`` nearest other drones by centre distance, nearest
                       first: position and velocity relative to the drone (3 + 3),
                       then 1 (0 and zeros where there are fewer than ``k``)
``surfaces``    5 s    the ``s`` nearest obstacle surfaces and the floor, nearest
                       first, from the exact geometry query
                       (:class:`mjswarm.world.geometry.GeometryQuery`): the nearest
                       point of the surface relative to the drone's centre [m] (3),
                       the signed distance from the drone's collision geometry [m]
                       (1), then 1 (0 and zeros for none within the query range)
``action``      A      the action being held (the last one given)
==============  =====  ==========================================================

With sensors on (``physics.sensors``) the state is what the drones know: each drone's own
estimate, and the other drones' estimates as they would communicate them; only the
surfaces stay true, as a body-mounted range sensor measures them (``truth``).

Over a network (``heard``, :class:`Heard`) the neighbours are chosen among the drones the
observer holds a message of, and made from what it holds of them (docs/rl.md, "Over the
network").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjswarm.kernels import env as _env
from mjswarm.state import DroneState
from mjswarm.world.geometry import PairDistances

__all__ = ["Heard", "obs_layout", "observe"]


@dataclass(frozen=True)
class Heard:
    """What each observing drone holds of the others over the network (rows: the observers
    of :func:`observe`, in its ``drones`` order).

    Attributes:
        pos: ``(P, N, 3)`` each other drone's position [m] as the observer holds it
            (predicted to now by the message's age).
        vel: ``(P, N, 3)`` its velocity [m/s].
        known: ``(P, N)`` bool, the drones the observer holds anything of (never itself).
    """

    pos: np.ndarray
    vel: np.ndarray
    known: np.ndarray


#: nothing heard: the observers see every other drone's state (the kernel reads none of it)
_NOTHING_HEARD = Heard(np.zeros((0, 0, 3)), np.zeros((0, 0, 3)), np.zeros((0, 0), dtype=bool))


def obs_layout(neighbours: int, surfaces: int, action: int) -> dict[str, slice]:
    """The slices of an observation row, by name (see the module docstring)."""
    sizes = [
        ("up", 3),
        ("vel", 3),
        ("omega", 3),
        ("goal", 3),
        ("goal_vel", 3),
        ("neighbours", 7 * neighbours),
        ("surfaces", 5 * surfaces),
        ("action", action),
    ]
    out, at = {}, 0
    for name, size in sizes:
        out[name] = slice(at, at + size)
        at += size
    return out


def _quat_products_to_mat() -> np.ndarray:
    """``M (16, 9)`` with ``world_R_body.ravel() = (q q^T).ravel() @ M + I.ravel()``."""
    m = np.zeros((4, 4, 3, 3))
    w, x, y, z = range(4)
    for (a, b), sign, (i, j) in (
        ((y, y), -2, (0, 0)), ((z, z), -2, (0, 0)),
        ((x, y), 2, (0, 1)), ((w, z), -2, (0, 1)),
        ((x, z), 2, (0, 2)), ((w, y), 2, (0, 2)),
        ((x, y), 2, (1, 0)), ((w, z), 2, (1, 0)),
        ((x, x), -2, (1, 1)), ((z, z), -2, (1, 1)),
        ((y, z), 2, (1, 2)), ((w, x), -2, (1, 2)),
        ((x, z), 2, (2, 0)), ((w, y), -2, (2, 0)),
        ((y, z), 2, (2, 1)), ((w, x), 2, (2, 1)),
        ((x, x), -2, (2, 2)), ((y, y), -2, (2, 2)),
    ):  # fmt: skip
        m[a, b, i, j] += sign
    return m.reshape(16, 9)


_Q2R = _quat_products_to_mat()


def rotation(quat: np.ndarray) -> np.ndarray:
    """``(P, 3, 3)`` ``world_R_body`` of unit wxyz quaternions ``(P, 4)`` (the observation's)."""
    return _env.rotations(np.ascontiguousarray(quat, dtype=np.float64), _Q2R)  # type: ignore[no-any-return]


def observe(
    state: DroneState,
    drones: np.ndarray,
    goal_pos: np.ndarray,
    goal_vel: np.ndarray,
    surfaces: PairDistances,
    action: np.ndarray,
    *,
    neighbours: int,
    nearest_surfaces: int,
    truth: DroneState | None = None,
    heard: Heard | None = None,
) -> np.ndarray:
    """Observation rows ``(P, D)`` of the drones ``drones`` ``(P,)``, in one compiled call
    (:func:`mjswarm.kernels.env.observe_rows`).

    Args:
        state: every drone's state as the observing drones know it: the truth, or with
            sensors on the estimates (each drone's own, and the others' as communicated).
        drones: indices of the observed drones.
        goal_pos, goal_vel: ``(P, 3)`` their goals [m], [m/s].
        surfaces: the query's drone-surface pairs
            (:attr:`mjswarm.world.geometry.Proximity.surfaces`).
        action: ``(P, A)`` the actions being held.
        neighbours: ``k`` neighbours per row.
        nearest_surfaces: ``s`` surfaces per row.
        truth: the true state where ``state`` is an estimate (None: ``state`` is the
            truth). The surfaces are then what a body-mounted range sensor measures: the
            true vector from the drone to the surface in the true body frame.
        heard: what each observing drone holds of the others over the network (None:
            every other drone's ``state``, as it is now): the neighbours are chosen among
            the drones it holds and made from what it holds of them.
    """
    sensed = truth is not None
    ref = state if truth is None else truth
    if heard is None:
        heard = _NOTHING_HEARD
    return _env.observe_rows(  # type: ignore[no-any-return]
        state.pos,
        state.quat,
        state.vel,
        state.omega,
        drones,
        goal_pos,
        goal_vel,
        surfaces.drone,
        surfaces.dist,
        surfaces.point_other,
        action,
        neighbours,
        nearest_surfaces,
        ref.pos,
        ref.quat,
        sensed,
        _Q2R,
        heard.pos,
        heard.vel,
        heard.known,
        heard is not _NOTHING_HEARD,
    )
