"""The mission planner: leader path, formation slots, potential field, reference.

Per control tick, for all drones at once (pure NumPy, no MuJoCo):

1. the leader's goal: the target (static or moving: its velocity is fed
   forward), or the current point of a scripted path (S, spiral, waypoints);
2. followers' goals: the consensus law of the paper (eqs. 22-23,
   :class:`~mjswarm.planning.consensus.ConsensusPlanner`) driven by the leader's
   reference, converging onto the slots in the leader's yaw frame;
3. the potential field (:func:`~mjswarm.planning.avoidance.apf_velocity`): attraction to each
   goal with its velocity fed forward, repulsion from obstacles (improved
   ellipsoidal or classic) and from the other drones, speed-limited;
4. each drone's reference point integrates that desired velocity with an
   acceleration limit: reference position, velocity and acceleration go to
   the controller.

The field acts on the reference points (a kinematic plan that the MPC
tracks closely), which keeps the plan smooth and deterministic; the margin
of the field covers the tracking error.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.planning.apf import APFSettings, limit_speed
from mjswarm.planning.avoidance import apf_velocity
from mjswarm.planning.consensus import ConsensusGains, ConsensusPlanner
from mjswarm.planning.formation import Formation
from mjswarm.scene.mission import Mission
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


def apf_settings(raw: Mapping[str, Any]) -> APFSettings:
    """APFSettings from a mission's ``apf`` mapping (unknown keys are errors)."""
    valid = APFSettings.__dataclass_fields__
    for key in raw:
        if key not in valid:
            raise ConfigError(f"apf.{key}: unknown key; valid keys: {', '.join(sorted(valid))}")
    try:
        return APFSettings(**dict(raw))
    except TypeError as exc:
        raise ConfigError(f"apf: {exc}") from None


def consensus_gains(raw: Mapping[str, Any]) -> ConsensusGains:
    """ConsensusGains from a mission's ``formation.gains`` mapping."""
    for key in raw:
        if key not in ("beta", "gamma"):
            raise ConfigError(f"formation.gains.{key}: unknown key; valid keys: beta, gamma")
    kwargs = {k: np.asarray(v, dtype=np.float64) for k, v in raw.items()}
    return ConsensusGains(**kwargs)


class MissionPlanner:
    """Reference for every drone from the mission's leader path, formation and field.

    Args:
        mission: the mission (leader path, formation, apf settings).
        airframe: gives the collision radius.
        dt: control period [s].
    """

    def __init__(self, mission: Mission, *, airframe: Airframe, dt: float) -> None:
        self.mission = mission
        self.dt = dt
        self.n = mission.drones.n
        self.leader = mission.drones.leader
        self.drone_radius = airframe.collision_radius
        self.settings = apf_settings(mission.apf_settings)
        self.formation = Formation.from_offsets(
            mission.formation.offsets, leader=self.leader, drone_radius=self.drone_radius
        )
        self.consensus = ConsensusPlanner(self.formation, consensus_gains(mission.formation.gains))
        spec = mission.leader
        self.leader_speed = min(spec.speed, self.settings.max_speed)
        self.path = _make_path(spec, mission)
        yaw_mode = spec.params.get("yaw", "fixed" if self.path is None else "heading")
        if yaw_mode not in ("fixed", "heading"):
            raise ConfigError(f"leader.yaw: unknown value {yaw_mode!r}; valid: fixed, heading")
        self.yaw_mode = yaw_mode
        self._speed_cap = np.full(self.n, self.settings.max_speed)
        self._speed_cap[self.leader] = self.leader_speed
        self.ref_pos = np.zeros((self.n, 3))
        self.ref_vel = np.zeros((self.n, 3))
        self.ref_acc = np.zeros((self.n, 3))
        self.yaw0 = float(mission.drones.start_yaw[self.leader])
        self._t0 = 0.0

    def reset(self, state: DroneState, world: WorldState) -> None:
        """Reference points start at the drones, at rest; the consensus at their offsets."""
        self.ref_start = state.pos.copy()
        self.yaw_start = np.array(self.mission.drones.start_yaw, dtype=np.float64)
        self.ref_pos = state.pos.copy()
        self.ref_vel = np.zeros((self.n, 3))
        self.ref_acc = np.zeros((self.n, 3))
        self._t0 = world.time
        lp = state.pos[self.leader]
        self.consensus.reset(state.pos, leader_pos=lp, leader_vel=np.zeros(3), leader_yaw=self.yaw0)

    def _leader_goal(self, world: WorldState) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Leader's goal position, velocity, and heading/heading rate."""
        if self.path is None:
            return world.target_pos, world.target_vel, self.yaw0, 0.0
        s = self.path.sample(world.time - self._t0)
        yaw = float(s.yaw) if self.yaw_mode == "heading" else self.yaw0
        rate = float(s.yaw_rate) if self.yaw_mode == "heading" else 0.0
        return np.asarray(s.pos, float), np.asarray(s.vel, float), yaw, rate

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        """References for this tick (see the module docstring)."""
        del state  # the plan is kinematic; the controller closes the loop
        if isinstance(self.path, StepSchedule):
            return self.path.reference(world.time - self._t0, self.ref_start, self.yaw_start)
        dt = self.dt
        lead = self.leader
        goal_pos, goal_vel, yaw, yaw_rate = self._leader_goal(world)
        # followers: consensus references driven by the leader's reference point
        goals, goal_vels, _ = self.consensus.step(
            self.ref_pos[lead],
            self.ref_vel[lead],
            leader_acc=self.ref_acc[lead],
            leader_jerk=_ZERO3,
            leader_yaw=yaw,
            leader_yaw_rate=yaw_rate,
            dt=dt,
        )
        goals[lead], goal_vels[lead] = goal_pos, goal_vel  # fresh arrays, ours to write
        v_des = apf_velocity(
            self.ref_pos,
            self.ref_vel,
            goals,
            goal_vels,
            world.obstacle_pos,
            world.obstacle_vel,
            world.obstacle_radius,
            drone_radius=self.drone_radius,
            settings=self.settings,
        )
        v_des = limit_speed(v_des, self._speed_cap)  # per-drone caps broadcast
        dv = limit_speed(v_des - self.ref_vel, self.settings.max_acc * dt)
        acc = dv / dt
        self.ref_acc = acc
        self.ref_vel = self.ref_vel + dv
        self.ref_pos = self.ref_pos + self.ref_vel * dt
        return Reference(
            pos=self.ref_pos.copy(),
            vel=self.ref_vel.copy(),
            acc=acc,
            yaw=np.full(self.n, yaw),
            yaw_rate=np.full(self.n, yaw_rate),
        )


class StepSchedule:
    """Step references for step-response experiments (the paper's Figs. 4-5).

    Every drone is asked, from time ``times[k]`` on, to hold its start position
    plus ``offsets[k]`` and its start heading plus ``yaw[k]``: raw steps, with
    no formation, potential field or smoothing in between.

    Args:
        times: ``(K,)`` switching times [s], increasing.
        offsets: ``(K, 3)`` position offsets from the start [m].
        yaw: ``(K,)`` heading offsets [rad].
    """

    def __init__(self, times: np.ndarray, offsets: np.ndarray, yaw: np.ndarray) -> None:
        self.times, self.offsets, self.yaw = times, offsets, yaw

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> StepSchedule:
        """From ``leader.steps``: a list of ``[t, dx, dy, dz, dyaw_deg]`` rows."""
        from mjswarm.scene.schema import check_array

        extra = [k for k in params if k not in ("steps", "yaw")]
        if extra:
            raise ConfigError(f"leader.{extra[0]}: unknown key for path 'steps'; valid: steps")
        rows = check_array(params.get("steps", []), "leader.steps", (None, 5))
        if rows.shape[0] == 0 or np.any(np.diff(rows[:, 0]) <= 0) or rows[0, 0] < 0:
            raise ConfigError("leader.steps: need rows [t, dx, dy, dz, dyaw_deg] with t rising")
        return cls(rows[:, 0], rows[:, 1:4], np.deg2rad(rows[:, 4]))

    def reference(self, t: float, start: np.ndarray, yaw0: np.ndarray) -> Reference:
        """The references at time ``t`` [s] for drones starting at ``start`` ``(N, 3)``."""
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        n = start.shape[0]
        offset = self.offsets[k] if k >= 0 else np.zeros(3)
        dyaw = self.yaw[k] if k >= 0 else 0.0
        return Reference(
            pos=start + offset,
            vel=np.zeros((n, 3)),
            acc=np.zeros((n, 3)),
            yaw=yaw0 + dyaw,
            yaw_rate=np.zeros(n),
        )


def _make_path(spec: Any, mission: Mission) -> Any:
    """The leader's scripted path, or None when it flies to the target."""
    if spec.path == "target":
        return None
    if spec.path == "steps":
        return StepSchedule.from_params(spec.params)
    from mjswarm.planning import paths

    p = dict(spec.params)
    p.pop("yaw", None)
    start = mission.drones.start[mission.drones.leader]
    try:
        if spec.path == "hover":
            return paths.Hover(start, yaw=float(mission.drones.start_yaw[mission.drones.leader]))
        if spec.path == "waypoints":
            pts = np.asarray(p.pop("points"), dtype=np.float64).reshape(-1, 3)
            if not np.allclose(pts[0], start):
                pts = np.vstack([start, pts])  # the path starts where the leader is
            return paths.Waypoints(pts, speed=spec.speed, **p)
        if spec.path == "s_path":
            return paths.SPath(start, speed=spec.speed, **p)
        if spec.path == "spiral":
            # the leader starts on the circle at start_angle, not at its centre
            radius = float(p["radius"])
            angle = float(p.get("start_angle", 0.0))
            center = start - radius * np.array([np.cos(angle), np.sin(angle), 0.0])
            return paths.Spiral(center, speed=spec.speed, **p)
    except (TypeError, KeyError) as exc:
        raise ConfigError(f"leader: bad parameters for path {spec.path!r}: {exc}") from None
    raise ConfigError(f"leader.path: unknown path {spec.path!r}")
