"""Leader-follower formation geometry and the consensus reference planner.

A :class:`Formation` holds one offset per drone in the leader's *yaw frame* (x forward, y left,
z up; the paper's eqs. 11-12 with lambda_x = lambda cos(phi), lambda_y = lambda sin(phi) plus a
vertical offset). :func:`slot_states` turns it into world-frame slot positions, velocities and
accelerations for a leader that moves and turns, with the exact derivatives of the rotating
offset (on a turn the outer followers fly faster, v_L + lambda psi').

:class:`ConsensusPlanner` implements the consensus laws of eqs. 22-23: for follower i,

    M_i = -sum_j a_ij sum_{k=0..3} beta_k  ((f_i - d_i)^(k) - (f_j - d_j)^(k))   (horiz. snap)
    T_i = -sum_j a_ij sum_{k=0..1} gamma_k ((h_i - d_i)^(k) - (h_j - d_j)^(k))   (vert. accel.)

where j runs over the other followers and the leader, f and h are the horizontal and vertical
reference positions, d_i is the world-frame offset of follower i's slot from the leader
(R(psi_L) times its formation offset, rotating with the leader) and d_leader = 0; in the form
f_i - f_j + d_ij of the paper, d_ij = d_j - d_i.  The paper lets M_i be the whole snap of the
reference; we add the slot's own snap as a feedforward, so that the reference follows a
turning, accelerating leader without lag:  f_i^(4) = s_i^(4) + M_i, with s_i = f_L + d_i the
slot.  With the slot error xi_i = f_i - s_i this reads xi^(4) = -sum_k beta_k (H xi^(k)), where
H = L_followers + diag(a_i,leader): exactly the closed loop of the paper, independent of how the
leader moves.  The planner therefore integrates the slot errors exactly (matrix exponential) and
returns reference = slot + error; the stability conditions are those of :func:`check_gains`.
The leader's snap and the offset's fourth derivative are never needed.

Shapes: drone axis first, ``(N, 3)``; time series ``(T, N, 3)``; float64; SI units (m, s, rad).
No MuJoCo import here.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass

import numpy as np

from mjswarm.errors import ConfigError

__all__ = [
    "SHAPES",
    "Formation",
    "slot_error",
    "slot_states",
]

#: Names accepted by :meth:`Formation.shape`.
SHAPES = ("hexagon", "line", "square", "v")

_DUPLICATE_TOL = 1e-9  # [m] two slots closer than this are "the same slot"


def _fmt(vec: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in np.asarray(vec, dtype=float).ravel()) + "]"


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr


def _rot_z(yaw: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Rotate yaw-frame vectors ``vec`` (N, 3) by ``yaw`` (...,) about z -> (..., N, 3)."""
    c = np.cos(yaw)[..., None]
    s = np.sin(yaw)[..., None]
    x, y, z = vec[:, 0], vec[:, 1], vec[:, 2]
    out = np.empty(np.shape(yaw) + vec.shape)
    out[..., 0] = c * x - s * y
    out[..., 1] = s * x + c * y
    out[..., 2] = z
    return out


# --------------------------------------------------------------------------------------------
# Formation geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Formation:
    """Slots of N drones relative to the leader.

    Attributes:
        offsets: shape (N, 3) [m], one [dx, dy, dz] per drone in the leader's yaw frame
            (x forward, y left, z up); the leader's own row is [0, 0, 0].
        leader: index of the leader drone, 0 <= leader < N.
        drone_radius: [m] radius of one drone; any two slots must be at least
            2 * drone_radius apart.

    Raises:
        ConfigError: wrong shape, NaN/inf, leader out of range, non-zero leader offset,
            duplicate slots, slots closer than 2 * drone_radius, bad drone_radius.
    """

    offsets: np.ndarray
    leader: int = 0
    _: KW_ONLY
    drone_radius: float

    def __post_init__(self) -> None:
        off = np.asarray(self.offsets, dtype=np.float64)
        if off.ndim != 2 or off.shape[1] != 3 or off.shape[0] < 1:
            raise ConfigError(
                f"formation offsets must have shape (N, 3) with N >= 1; got {off.shape}"
            )
        bad = ~np.isfinite(off).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"formation offset of drone {i} is not finite: {_fmt(off[i])}")
        n = off.shape[0]
        if isinstance(self.leader, bool):
            raise ConfigError(f"formation leader must be an integer index; got {self.leader!r}")
        try:
            leader = operator.index(self.leader)
        except TypeError:
            raise ConfigError(
                f"formation leader must be an integer index; got {self.leader!r}"
            ) from None
        if not 0 <= leader < n:
            raise ConfigError(f"formation leader index {leader} out of range; valid: 0..{n - 1}")
        radius = float(self.drone_radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ConfigError(f"drone_radius must be a finite value > 0 m; got {radius}")
        if np.abs(off[leader]).max() > _DUPLICATE_TOL:
            raise ConfigError(
                f"the leader's (drone {leader}) offset must be [0, 0, 0]; got {_fmt(off[leader])}"
            )
        if n > 1:
            diff = off[:, None, :] - off[None, :, :]
            dist = np.linalg.norm(diff, axis=-1)
            iu, ju = np.triu_indices(n, k=1)
            pair_d = dist[iu, ju]
            k = int(np.argmin(pair_d))
            i, j, d = int(iu[k]), int(ju[k]), float(pair_d[k])
            if d <= _DUPLICATE_TOL:
                raise ConfigError(f"drones {i} and {j} have the same slot {_fmt(off[i])}")
            if d < 2.0 * radius:
                raise ConfigError(
                    f"slots of drones {i} and {j} are {d:.4g} m apart, closer than "
                    f"2 * drone_radius = {2.0 * radius:.4g} m"
                )
        object.__setattr__(self, "offsets", _readonly(off))
        object.__setattr__(self, "leader", leader)
        object.__setattr__(self, "drone_radius", radius)

    # ---- derived values ----------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of drones N, the leader included."""
        return int(self.offsets.shape[0])

    @property
    def followers(self) -> np.ndarray:
        """Indices of the followers, ascending, shape (N - 1,), int."""
        return np.flatnonzero(np.arange(self.n) != self.leader)

    @property
    def polar(self) -> np.ndarray:
        """Shape (N, 3): [lambda [m], phi [rad], dz [m]] per drone (eqs. 11-12)."""
        lam = np.hypot(self.offsets[:, 0], self.offsets[:, 1])
        phi = np.arctan2(self.offsets[:, 1], self.offsets[:, 0])
        return np.stack([lam, phi, self.offsets[:, 2]], axis=1)

    # ---- constructors ------------------------------------------------------------------

    @classmethod
    def from_offsets(
        cls,
        offsets: np.ndarray | Sequence[Sequence[float]],
        *,
        leader: int = 0,
        drone_radius: float,
    ) -> Formation:
        """Formation from yaw-frame offsets, shape (N, 3) [m] (leader row zero)."""
        return cls(np.asarray(offsets, dtype=np.float64), leader, drone_radius=drone_radius)

    @classmethod
    def from_polar(
        cls, slots: Sequence[Sequence[float]], *, leader: int = 0, drone_radius: float
    ) -> Formation:
        """Formation from the paper's polar slots (eqs. 11-12).

        Args:
            slots: one (lambda [m], phi [rad], dz [m]) per follower, in drone-index order
                (the leader's index is skipped); lambda_x = lambda cos(phi),
                lambda_y = lambda sin(phi) in the leader's yaw frame.
            leader: index the leader takes among the N = len(slots) + 1 drones.
            drone_radius: [m], see :class:`Formation`.
        """
        arr = np.asarray(slots, dtype=np.float64)
        if arr.size == 0:
            arr = arr.reshape(0, 3)
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ConfigError(
                f"polar slots must be a list of (lambda, phi, dz) triples; got shape {arr.shape}"
            )
        if not np.isfinite(arr).all():
            raise ConfigError(f"polar slots must be finite; got {arr.tolist()}")
        if (arr[:, 0] < 0).any():
            i = int(np.flatnonzero(arr[:, 0] < 0)[0])
            raise ConfigError(f"polar slot {i}: lambda must be >= 0 m; got {arr[i, 0]}")
        n = arr.shape[0] + 1
        if isinstance(leader, bool) or not isinstance(leader, int | np.integer):
            raise ConfigError(f"formation leader must be an integer index; got {leader!r}")
        if not 0 <= leader < n:
            raise ConfigError(f"formation leader index {leader} out of range; valid: 0..{n - 1}")
        fol = arr[:, 0:1] * np.stack([np.cos(arr[:, 1]), np.sin(arr[:, 1])], axis=1)
        off = np.zeros((n, 3))
        idx = np.flatnonzero(np.arange(n) != leader)
        off[idx, :2] = fol
        off[idx, 2] = arr[:, 2]
        return cls(off, int(leader), drone_radius=drone_radius)

    @classmethod
    def shape(
        cls, name: str, n: int, *, spacing: float, leader: int = 0, drone_radius: float
    ) -> Formation:
        """A named formation of n drones, neighbours ``spacing`` [m] apart, all at dz = 0.

        Shapes (yaw frame, x forward, y left):

        - ``"square"``: a grid of ceil(sqrt(n)) columns; the leader at the front-right
          corner, rows extend backwards (-x) and columns to the left (+y); n = 4 is the
          2 x 2 square of missions 1-2.
        - ``"hexagon"``: the leader at the centre and up to 6 followers on a regular hexagon
          of side ``spacing``, filled behind (phi = 180 deg), then 120, 240, 60, 300, 0 deg;
          1 <= n <= 7.
        - ``"line"``: abreast, the leader in the middle, followers alternately left and right.
        - ``"v"``: a chevron opening behind the leader, arms at +-45 deg from straight back,
          followers alternately on the left and right arm, ``spacing`` apart along each arm.

        Followers take the remaining slots in drone-index order.
        """
        if name not in SHAPES:
            raise ConfigError(
                f"unknown formation shape {name!r}; valid: {', '.join(sorted(SHAPES))}"
            )
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ConfigError(f"formation size n must be an integer >= 1; got {n!r}")
        spacing = float(spacing)
        if not (math.isfinite(spacing) and spacing > 0.0):
            raise ConfigError(f"formation spacing must be a finite value > 0 m; got {spacing}")
        n = int(n)
        k = np.arange(n, dtype=np.float64)
        if name == "square":
            cols = math.ceil(math.sqrt(n))
            row, col = np.divmod(np.arange(n), cols)
            cells = np.stack([-row * spacing, col * spacing, np.zeros(n)], axis=1)
        elif name == "hexagon":
            if n > 7:
                raise ConfigError(f"a 'hexagon' formation has 1..7 drones; got n = {n}")
            angles = np.deg2rad([180.0, 120.0, 240.0, 60.0, 300.0, 0.0])[: n - 1]
            cells = np.zeros((n, 3))
            cells[1:, 0] = spacing * np.cos(angles)
            cells[1:, 1] = spacing * np.sin(angles)
        elif name == "line":
            side = np.where(k % 2 == 1, 1.0, -1.0)
            cells = np.stack([np.zeros(n), side * np.ceil(k / 2) * spacing, np.zeros(n)], axis=1)
        else:  # "v"
            arm = np.ceil(k / 2) * spacing / math.sqrt(2.0)
            side = np.where(k % 2 == 1, 1.0, -1.0)
            cells = np.stack([-arm, side * arm, np.zeros(n)], axis=1)
        if isinstance(leader, bool) or not isinstance(leader, int | np.integer):
            raise ConfigError(f"formation leader must be an integer index; got {leader!r}")
        if not 0 <= leader < n:
            raise ConfigError(f"formation leader index {leader} out of range; valid: 0..{n - 1}")
        order = np.concatenate([[leader], np.flatnonzero(np.arange(n) != leader)])
        off = np.empty((n, 3))
        off[order] = cells
        return cls(off, int(leader), drone_radius=drone_radius)

    @classmethod
    def from_expected_final(
        cls,
        final_positions: np.ndarray | Sequence[Sequence[float]],
        *,
        leader: int,
        leader_yaw: float = 0.0,
        drone_radius: float,
    ) -> Formation:
        """Formation from expected end positions, shape (N, 3) [m], world frame.

        offsets = R(-leader_yaw) (final - final[leader]): the missions' end positions minus
        the leader's, expressed in the leader's yaw frame at the end (``leader_yaw`` [rad]).
        With leader_yaw = 0 the offsets are the world-frame differences.
        """
        fin = np.asarray(final_positions, dtype=np.float64)
        if fin.ndim != 2 or fin.shape[1] != 3 or fin.shape[0] < 1:
            raise ConfigError(f"final positions must have shape (N, 3); got {fin.shape}")
        if not np.isfinite(fin).all():
            i = int(np.flatnonzero(~np.isfinite(fin).all(axis=1))[0])
            raise ConfigError(f"final position of drone {i} is not finite: {_fmt(fin[i])}")
        n = fin.shape[0]
        if isinstance(leader, bool) or not isinstance(leader, int | np.integer):
            raise ConfigError(f"formation leader must be an integer index; got {leader!r}")
        if not 0 <= leader < n:
            raise ConfigError(f"formation leader index {leader} out of range; valid: 0..{n - 1}")
        yaw = float(leader_yaw)
        if not math.isfinite(yaw):
            raise ConfigError(f"leader_yaw must be finite; got {yaw}")
        rel = fin - fin[leader]
        off = _rot_z(np.asarray(-yaw), rel)
        off[leader] = 0.0
        return cls(off, int(leader), drone_radius=drone_radius)


def _rotating_offset(
    formation: Formation,
    yaw: np.ndarray,
    yaw_rate: float | np.ndarray,
    yaw_acc: float | np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World-frame offset r = R(psi) d and its first three time derivatives, (..., N, 3).

    With q = e_z x r (horizontal) and r_h the horizontal part of r:
    r' = psi' q,  r'' = psi'' q - psi'^2 r_h,  r''' = -psi'^3 q - 3 psi' psi'' r_h
    (the yaw jerk psi''' is taken as zero).
    """
    r = _rot_z(yaw, formation.offsets)
    q = np.zeros_like(r)
    q[..., 0] = -r[..., 1]
    q[..., 1] = r[..., 0]
    rh = r.copy()
    rh[..., 2] = 0.0
    w = np.asarray(yaw_rate, dtype=np.float64)[..., None, None]
    al = np.asarray(yaw_acc, dtype=np.float64)[..., None, None]
    dr = w * q
    ddr = al * q - w**2 * rh
    dddr = -(w**3) * q - 3.0 * w * al * rh
    return r, dr, ddr, dddr


def slot_states(
    formation: Formation,
    leader_pos: np.ndarray,
    *,
    leader_vel: np.ndarray,
    leader_acc: np.ndarray,
    leader_yaw: float | np.ndarray,
    leader_yaw_rate: float | np.ndarray,
    leader_yaw_acc: float | np.ndarray = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame slot states of every drone for a moving, turning leader.

    pos = p_L + R(psi) d,  vel = v_L + psi' (e_z x R d),
    acc = a_L + psi'' (e_z x R d) - psi'^2 (R d)_horizontal:  exact derivatives of the
    rotating offset, so a follower at lateral distance lambda flies at v_L + lambda psi' on a
    turn.  The leader's row equals the leader's own state.

    Args:
        formation: the slots.
        leader_pos, leader_vel, leader_acc: shape (..., 3) [m, m/s, m/s^2], world frame.
        leader_yaw, leader_yaw_rate, leader_yaw_acc: shape (...) [rad, rad/s, rad/s^2].
            Leading batch axes (for instance time) broadcast together.

    Returns:
        (pos, vel, acc), each shape (..., N, 3).
    """
    yaw = np.asarray(leader_yaw, dtype=np.float64)
    r, dr, ddr, _ = _rotating_offset(formation, yaw, leader_yaw_rate, leader_yaw_acc)
    p = np.asarray(leader_pos, dtype=np.float64)[..., None, :]
    v = np.asarray(leader_vel, dtype=np.float64)[..., None, :]
    a = np.asarray(leader_acc, dtype=np.float64)[..., None, :]
    return p + r, v + dr, a + ddr


def slot_error(
    pos: np.ndarray,
    leader_pos: np.ndarray,
    *,
    leader_yaw: np.ndarray,
    formation: Formation,
) -> np.ndarray:
    """Distance of each drone from its slot.

    Args:
        pos: shape (T, N, 3) [m], drone positions.
        leader_pos: shape (T, 3) [m], normally ``pos[:, formation.leader]``.
        leader_yaw: shape (T,) [rad].
        formation: the slots.

    Returns:
        Shape (T, N) [m]; the leader's column is 0.
    """
    pos = np.asarray(pos, dtype=np.float64)
    slots = np.asarray(leader_pos, dtype=np.float64)[..., None, :] + _rot_z(
        np.asarray(leader_yaw, dtype=np.float64), formation.offsets
    )
    err = np.linalg.norm(pos - slots, axis=-1)
    err[..., formation.leader] = 0.0
    return err
