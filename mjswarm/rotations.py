"""Batched rotation helpers (pure NumPy).

Conventions: quaternions are ``wxyz`` (MuJoCo's order), Euler angles are
Z-Y-X (yaw, pitch, roll) returned as ``[roll, pitch, yaw]`` in radians,
rotation matrices map body-frame vectors to the world frame
(``v_world = world_R_body @ v_body``). Leading axes are batch axes.
"""

from __future__ import annotations

import numpy as np


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions.

    Args:
        quat: ``(..., 4)`` wxyz unit quaternions.

    Returns:
        ``(..., 3, 3)`` matrices ``world_R_body``.
    """
    q = np.asarray(quat, dtype=np.float64)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def quat_to_euler(quat: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles of unit quaternions.

    Args:
        quat: ``(..., 4)`` wxyz unit quaternions.

    Returns:
        ``(..., 3)`` ``[roll, pitch, yaw]`` [rad]; pitch in [-pi/2, pi/2].
    """
    q = np.asarray(quat, dtype=np.float64)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    yy = y * y
    out = np.empty(q.shape[:-1] + (3,))
    out[..., 0] = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + yy))
    # np.clip(v, -1, 1) is minimum(maximum(v, -1), 1), without np.clip's overhead
    out[..., 1] = np.arcsin(np.minimum(np.maximum(2.0 * (w * y - z * x), -1.0), 1.0))
    out[..., 2] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (yy + z * z))
    return out


def euler_to_quat(euler: np.ndarray) -> np.ndarray:
    """Unit quaternions of Z-Y-X Euler angles.

    Args:
        euler: ``(..., 3)`` ``[roll, pitch, yaw]`` [rad].

    Returns:
        ``(..., 4)`` wxyz unit quaternions.
    """
    e = np.asarray(euler, dtype=np.float64)
    cr, sr = np.cos(e[..., 0] / 2), np.sin(e[..., 0] / 2)
    cp, sp = np.cos(e[..., 1] / 2), np.sin(e[..., 1] / 2)
    cy, sy = np.cos(e[..., 2] / 2), np.sin(e[..., 2] / 2)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles [rad] to ``[-pi, pi)``."""
    return (np.asarray(angle, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi
