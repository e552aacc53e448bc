"""Action modes: what a policy's action means, turned into the drones' wrench.

Every action is a vector in ``[-1, 1]`` per drone (values outside are clipped):

- ``rotor`` (4): normalised rotor speeds, linear in each rotor's thrust on each side of
  hover: ``w^2 = w_h^2 (1 + a)`` for ``a <= 0`` and ``w_h^2 + a (w_max^2 - w_h^2)`` for
  ``a >= 0``: ``-1`` stops the rotor, ``0`` is the hover speed ``w_h``, ``+1`` is
  ``w_max``. Rotor order as in the airframe file.
- ``rates`` (4): collective thrust and body rates through the project's attitude loop
  (:meth:`mjswarm.control.mpc.MPCController.attitude_wrench`): thrust ``m g (1 + a_0)``
  (within ``[0, max thrust]``), body rates ``a_1..3 max_rate`` [rad/s]. The rates are
  integrated (as Z-Y-X Euler rates) into the attitude the loop tracks, roll and pitch
  held within the loop's tilt limit; the yaw rate is fed forward.
- ``velocity`` (3): a world-frame velocity setpoint ``a max_speed`` [m/s] tracked by the
  project's MPC (:class:`~mjswarm.control.mpc.MPCController`), heading held.
- ``position`` (3): a world-frame position setpoint, ``a max_offset`` [m] from where the
  drone was when the action came, tracked by the MPC, heading held.

:class:`PolicyController` flies the policy's drones this way and every other drone by
the mission's own controller, in one batch: it is a
:class:`~mjswarm.control.base.Controller` that the simulator runs as it runs any other.
With sensors on (``physics.sensors``) the simulator hands it the estimate, so the
``rates``, ``velocity`` and ``position`` modes and the mission's controller fly on what
the drones know, and a ``position`` setpoint is taken from where a drone estimates it is.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mjswarm.control.base import Controller
from mjswarm.control.mpc import MPCController, euler_rates
from mjswarm.control.settings import MPCSettings
from mjswarm.errors import ConfigError
from mjswarm.rotations import quat_to_euler, wrap_angle
from mjswarm.state import DroneState, Reference
from mjswarm.vehicle.airframe import Airframe

__all__ = ["ACTION_MODES", "PolicyController"]

#: action mode -> action length per drone
ACTION_MODES = {"rotor": 4, "rates": 4, "velocity": 3, "position": 3}


class PolicyController:
    """Policy drones by their actions, the others by the mission's controller.

    Args:
        mode: one of :data:`ACTION_MODES`.
        airframe: the drones' airframe.
        dt: control period [s].
        n: number of drones.
        policy: indices of the drones the policy flies.
        project: the mission's controller for the other drones (None when there are none).
        crashed: ``(N,)`` the crash monitor's latched marks (read): a crashed policy drone's
            rotors are stopped.
        max_rate: ``rates``: body rate at ``|a| = 1`` [rad/s].
        max_speed: ``velocity``: speed at ``|a| = 1`` [m/s].
        max_offset: ``position``: setpoint distance at ``|a| = 1`` [m].
        mpc: the MPC's settings for ``rates``, ``velocity`` and ``position`` (default:
            :class:`~mjswarm.control.settings.MPCSettings` as they are).
    """

    def __init__(
        self,
        mode: str,
        airframe: Airframe,
        dt: float,
        *,
        n: int,
        policy: Sequence[int] | np.ndarray,
        project: Controller | None,
        crashed: np.ndarray,
        max_rate: float = 3.0,
        max_speed: float = 2.0,
        max_offset: float = 1.0,
        mpc: MPCSettings | None = None,
    ) -> None:
        if mode not in ACTION_MODES:
            raise ConfigError(f"action: unknown mode {mode!r}; valid: {', '.join(ACTION_MODES)}")
        for name, value in (("max_rate", max_rate), ("max_speed", max_speed)):
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value}")
        if not (np.isfinite(max_offset) and max_offset > 0):
            raise ConfigError(f"max_offset must be a positive number, got {max_offset}")
        self.mode = mode
        self.size = ACTION_MODES[mode]
        self.airframe = airframe
        self.dt = float(dt)
        self.n = n
        self.policy = np.asarray(policy, dtype=np.intp)
        self._all = self.policy.size == n and bool(np.all(self.policy == np.arange(n)))
        self.project = project
        self._crashed = crashed
        self.max_rate, self.max_speed, self.max_offset = max_rate, max_speed, max_offset
        self._alloc = np.ascontiguousarray(airframe.allocation, dtype=np.float64)
        # the applied wrench of rotor actions summed as the mixer sums it, row by row: one
        # drone's row is the same alone as among a vector env's many (NumPy's ``@`` is not)
        from mjswarm.kernels.mixer import wrench_of

        self._wrench_of = wrench_of
        w_h2 = airframe.hover_rotor_speed**2
        self._w_h2, self._w_up2 = w_h2, airframe.max_rotor_speed**2 - w_h2
        self.mpc = (
            MPCController(airframe, mpc, dt=self.dt)
            if mode in ("rates", "velocity", "position")
            else None
        )
        p = self.policy.size
        self.action = np.zeros((p, self.size))
        self._euler_ref = np.zeros((p, 3))
        self._yaw_hold = np.zeros(p)
        self._setpoint = np.zeros((p, 3))
        self._zeros = np.zeros((n, 4))

    # ------------------------------------------------------------------ policy
    def set_action(self, action: np.ndarray, state: DroneState | None) -> None:
        """Hold ``action`` ``(P, size)`` from now until the next one (``state``: the drones
        now; read by ``position`` actions alone, None will do for the others)."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action.shape:
            raise ConfigError(f"action must have shape {self.action.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ConfigError("action holds NaN or inf")
        self.action = np.minimum(np.maximum(a, -1.0), 1.0)
        if self.mode == "position":
            assert state is not None, "position actions read the drones' state"
            self._setpoint = state.pos[self.policy] + self.max_offset * self.action

    def _sub(self, state: DroneState) -> DroneState:
        if self._all:
            return state
        i = self.policy
        return DroneState(
            pos=state.pos[i], quat=state.quat[i], vel=state.vel[i], omega=state.omega[i]
        )

    # -------------------------------------------------------------- protocol
    def reset(self, state: DroneState) -> None:
        """Forget the past; every policy action back to 0 (hover, level, still)."""
        if self.project is not None:
            self.project.reset(state)
        sub = self._sub(state)
        if self.mpc is not None:
            self.mpc.reset(sub)
        euler = quat_to_euler(sub.quat)
        self._euler_ref = euler.copy()
        self._euler_ref[:, :2] = 0.0
        self._yaw_hold = euler[:, 2].copy()
        self._setpoint = sub.pos.copy()
        self.action = np.zeros_like(self.action)

    def compute(self, state: DroneState, ref: Reference) -> np.ndarray:
        """The wrench ``(N, 4)``: the project's rows from its controller, the policy's here."""
        if self.project is not None:
            wrench = np.array(self.project.compute(state, ref), dtype=np.float64)
        else:
            wrench = self._zeros.copy()
        # rotor actions do not read the state
        wrench[self.policy] = self._policy_wrench(
            state if self.mode == "rotor" else self._sub(state)
        )
        stopped = self._crashed[self.policy]
        if stopped.any():
            wrench[self.policy[stopped]] = 0.0
        return wrench

    def applied(self, wrench: np.ndarray) -> None:
        """Tell both controllers what the mixer applied."""
        if self.project is not None:
            self.project.applied(wrench)
        if self.mpc is not None:
            self.mpc.applied(wrench[self.policy])

    # -------------------------------------------------------------- internals
    def _policy_wrench(self, sub: DroneState) -> np.ndarray:
        a = self.action
        af = self.airframe
        if self.mode == "rotor":
            w2 = self._w_h2 + np.where(a < 0.0, self._w_h2, self._w_up2) * a
            return self._wrench_of(w2, self._alloc)  # type: ignore[no-any-return]
        mpc = self.mpc
        assert mpc is not None
        p = a.shape[0]
        if self.mode == "rates":
            thrust = np.clip(af.weight * (1.0 + a[:, 0]), 0.0, af.max_thrust)
            omega_cmd = self.max_rate * a[:, 1:4]
            ref = self._euler_ref
            ref += self.dt * euler_rates(ref, omega_cmd)
            tilt = mpc.limit.max_tilt
            ref[:, :2] = np.clip(ref[:, :2], -tilt, tilt)
            ref[:, 2] = wrap_angle(ref[:, 2])
            rate = euler_rates(ref, omega_cmd)[:, 2]
            return mpc.attitude_wrench(sub, thrust, ref.copy(), yaw_rate=rate)
        zeros = np.zeros((p, 3))
        if self.mode == "velocity":
            target = Reference(
                pos=sub.pos.copy(),
                vel=self.max_speed * a,
                acc=zeros,
                yaw=self._yaw_hold,
                yaw_rate=np.zeros(p),
            )
        else:
            target = Reference(
                pos=self._setpoint, vel=zeros, acc=zeros, yaw=self._yaw_hold, yaw_rate=np.zeros(p)
            )
        return mpc.compute(sub, target)
