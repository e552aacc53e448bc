"""The engine under both environment APIs: one simulation, its policy drones, its task.

:class:`SwarmCore` holds a :class:`mjswarm.Simulation` whose controller is a
:class:`~mjswarm.envs.actions.PolicyController` (the policy's drones by their actions,
the others by the mission's controller) and whose planner is a :class:`GoalPlanner`
(the mission's planner for the other drones, the task's goals as the policy drones'
references, so that a recording shows them). It knows nothing of Gymnasium or
PettingZoo: :mod:`mjswarm.envs.parallel` and :mod:`mjswarm.envs.gym` wrap it.

One environment step holds the action for ``control_hz / action_hz`` control ticks.
:meth:`SwarmCore.reset` draws new starts (drones, headings, obstacles, goals) from the
caller's random generator and restarts the same compiled model
(:meth:`mjswarm.Simulation.reset` with ``starts=``, ``obstacle_starts=``): nothing is
rebuilt, and the same draws give the same episode bit for bit.

With sensors on (``physics.sensors``) the observations are made from the estimate
(:meth:`mjswarm.Simulation.estimate`: what the drones know), like the planner's and the
controllers' inputs; the rewards, the terminations and :meth:`SwarmCore.state` keep the
truth.

Over a network that is not ideal (the mission's ``network:``, or ``--delay``, ``--loss``,
``--comm-range`` as overrides) each drone observes the others, and a formation slot's
leader, from the messages it received (``messages``, :data:`MESSAGE_MODES`): the
environment runs its own :class:`~mjswarm.planning.received.Received`, exchanged at the
reset and after every control tick (docs/rl.md, "Over the network").

A recorded episode (``record=True``) holds what flew it beside its rows: the action held
through every control tick, the draws of its reset, the seeds and the options that shape
the flight (:class:`~mjswarm.io.record.Episode`). :class:`EpisodeRerun` (``mjswarm sim
--rerun``, :func:`rerun_episode`) flies it again from the file alone, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjswarm.control.settings import MPCSettings
from mjswarm.envs.actions import ACTION_MODES, PolicyController
from mjswarm.envs.observe import Heard, obs_layout, observe
from mjswarm.envs.tasks import Task, task_from
from mjswarm.errors import ConfigError, RecordingError
from mjswarm.experiments.overrides import Overrides, apply_overrides
from mjswarm.io.record import Episode, Recorder, Recording, Rerun, rerun_scene
from mjswarm.kernels.env import formation_goals, step_reward
from mjswarm.planning.base import Planner
from mjswarm.planning.received import Received, predict
from mjswarm.scene.builder import Scene, build_scene, load_scene
from mjswarm.scene.mission import Mission
from mjswarm.sim.simulation import Simulation, make_controller, make_planner
from mjswarm.state import DroneState, Reference, WorldState

__all__ = [
    "MESSAGE_MODES",
    "EpisodeRerun",
    "GoalPlanner",
    "SwarmCore",
    "as_scene",
    "rerun_episode",
]

#: where the observations of the other drones come from (``messages``): ``auto`` (the
#: messages each drone received where the mission's network is not ideal or its graph
#: switches or follows the range, else every drone's state as it is now), ``on`` (the
#: messages, whatever the network), ``off`` (the states as they are now)
MESSAGE_MODES = ("auto", "on", "off")

#: a message of the observations' network: position, velocity, heading [m, m/s, rad]
MESSAGE_DIM = 7

#: smallest gap kept at a randomised start between a drone's collision geometry and an
#: obstacle's surface, the floor, or another drone's geometry [m]
START_GAP = 0.3


def as_scene(scene: Any, overrides: Overrides | None = None) -> Scene:
    """A :class:`~mjswarm.scene.builder.Scene` from a scene, a mission, a path to either or a
    shipped mission's name, with ``overrides``
    (:class:`~mjswarm.experiments.overrides.Overrides`) applied."""
    if isinstance(scene, Scene):
        out = scene
    elif isinstance(scene, Mission):
        out = build_scene(scene)
    elif isinstance(scene, (str, Path)):
        out = load_scene(scene)
    else:
        raise ConfigError(
            "scene: expected a path to a scene .xml or mission .yaml, a shipped name, a Scene or "
            f"a Mission, got {type(scene).__name__}"
        )
    if overrides is None:
        return out
    if not isinstance(overrides, Overrides):
        raise ConfigError(
            f"overrides: expected mjswarm.experiments.overrides.Overrides, got "
            f"{type(overrides).__name__}"
        )
    return apply_overrides(out, overrides)


class GoalPlanner:
    """References: the mission's planner for the other drones, the goals for the policy's.

    Implements :class:`mjswarm.planning.base.Planner`. ``goal_pos`` / ``goal_vel``
    ``(N, 3)`` are set by :class:`SwarmCore` at every step.
    """

    def __init__(self, inner: Planner | None, policy: np.ndarray, yaw: np.ndarray) -> None:
        self.inner = inner
        self.policy = policy
        # the policy's rows as a slice where they run on (the same rows, without a gather)
        lo = int(policy[0]) if policy.size else 0
        run = policy.size and bool(np.all(policy == np.arange(lo, lo + policy.size)))
        self._rows: slice | np.ndarray = slice(lo, lo + policy.size) if run else policy
        self.yaw = yaw
        n = yaw.shape[0]
        self.goal_pos = np.zeros((n, 3))
        self.goal_vel = np.zeros((n, 3))

    def reset(self, state: DroneState, world: WorldState) -> None:
        if self.inner is not None:
            self.inner.reset(state, world)

    def plan(self, state: DroneState, world: WorldState) -> Reference:
        n = state.n
        if self.inner is not None:
            ref = self.inner.plan(state, world)
            pos, vel, acc = ref.pos.copy(), ref.vel.copy(), ref.acc.copy()
            yaw, rate = np.array(ref.yaw, dtype=np.float64), np.array(ref.yaw_rate, float)
        else:
            pos, vel, acc = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
            yaw, rate = self.yaw.copy(), np.zeros(n)
        i = self._rows
        pos[i], vel[i], acc[i], yaw[i], rate[i] = self.goal_pos[i], self.goal_vel[i], 0.0, 0.0, 0.0
        yaw[i] = self.yaw[i]
        return Reference(pos=pos, vel=vel, acc=acc, yaw=yaw, yaw_rate=rate)


class SwarmCore:
    """A scene flown step by step: some drones by a policy, the others by the project.

    Args:
        scene: a path to a scene ``.xml`` or mission ``.yaml``, a shipped mission's name
            (``"hexagon_dynamic"``), a Scene or a Mission.
        task: a :class:`~mjswarm.envs.tasks.Task`, a preset's name or a mapping.
        action: the action mode, one of :data:`~mjswarm.envs.actions.ACTION_MODES`.
        policy_drones: indices (or MJCF names) of the drones the policy flies
            (default: all).
        action_hz: actions per simulated second [Hz]; must divide the control rate.
        neighbours: nearest other drones in each observation.
        surfaces: nearest obstacle surfaces (and floor) in each observation.
        max_rate, max_speed, max_offset: scales of the action modes
            (see :mod:`mjswarm.envs.actions`).
        record: record every episode in the project's schema (:meth:`recording`), with
            what flew it (``mjswarm sim --rerun`` flies it again).
        record_every: control ticks per recorded row (the actions are kept for every tick).
        overrides: the run overrides of ``mjswarm sim`` (planner, physics, world, ...) applied
            to ``scene`` (:class:`~mjswarm.experiments.overrides.Overrides`).
        messages: where the observations of the other drones come from, one of
            :data:`MESSAGE_MODES` (see :meth:`_observe`).
    """

    def __init__(
        self,
        scene: Any,
        *,
        overrides: Overrides | None = None,
        task: Any = "hover",
        action: str = "rotor",
        policy_drones: Sequence[int | str] | None = None,
        action_hz: float = 50.0,
        neighbours: int = 3,
        surfaces: int = 3,
        max_rate: float = 3.0,
        max_speed: float = 2.0,
        max_offset: float = 1.0,
        record: bool = False,
        record_every: int = 1,
        messages: str = "auto",
    ) -> None:
        self.scene = as_scene(scene, overrides)
        self.task: Task = task_from(task)
        mission = self.scene.mission
        self.mission = mission
        n = mission.drones.n
        self.n = n
        self.policy = _policy_indices(policy_drones, mission.drones.names)
        if action not in ACTION_MODES:
            raise ConfigError(f"action: unknown mode {action!r}; valid: {', '.join(ACTION_MODES)}")
        for name, value in (("neighbours", neighbours), ("surfaces", surfaces)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ConfigError(f"{name} must be a whole number >= 0, got {value!r}")
        self.neighbours, self.surfaces = int(neighbours), int(surfaces)
        if (
            isinstance(record_every, bool)
            or not isinstance(record_every, (int, np.integer))
            or record_every < 1
        ):
            raise ConfigError(f"record_every must be a whole number >= 1, got {record_every!r}")
        self.record_every = int(record_every)
        control_hz = 1.0 / mission.timing.dt_control
        if not (isinstance(action_hz, (int, float)) and math.isfinite(action_hz) and action_hz > 0):
            raise ConfigError(f"action_hz must be a positive rate [Hz], got {action_hz!r}")
        ratio = control_hz / float(action_hz)
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ConfigError(
                f"action_hz {action_hz:g} must divide the control rate {control_hz:g} Hz "
                f"(e.g. {control_hz:g}, {control_hz / 2:g}, {control_hz / 4:g})"
            )
        self.ticks_per_action = int(round(ratio))
        self.action_hz = float(action_hz)
        self.dt = self.ticks_per_action * mission.timing.dt_control
        self.max_steps = max(1, int(round(self.task.episode_s / self.dt)))
        others = np.setdiff1d(np.arange(n), self.policy)
        self.sim = Simulation(self.scene)
        sim = self.sim
        if getattr(sim, "fleet", None) is not None:
            # the action maps and the observation's scales read one airframe
            labels = sorted({s.label for s in mission.drones.sources})
            raise ConfigError(
                f"the environments fly one airframe; this mission mixes {', '.join(labels)} "
                "(drones.airframe)"
            )
        project = inner = None
        if others.size:
            project = make_controller(mission, sim.airframe, sim.dt_control)
            inner = make_planner(mission, sim.airframe, sim.dt_control)
        self.controller = PolicyController(
            action,
            sim.airframe,
            sim.dt_control,
            n=n,
            policy=self.policy,
            project=project,
            crashed=sim.crash.crashed,
            max_rate=max_rate,
            max_speed=max_speed,
            max_offset=max_offset,
            # the MPC behind the rate, velocity and position actions models the rotors'
            # lag where the physics has one, as the mission's own MPC does
            mpc=MPCSettings().for_physics(mission.physics, sim.airframe),
        )
        self.planner = GoalPlanner(inner, self.policy, np.array(mission.drones.start_yaw, float))
        sim.controller = self.controller
        sim.planner = self.planner
        self.action_size = self.controller.size
        self.layout = obs_layout(self.neighbours, self.surfaces, self.action_size)
        self.obs_size = self.layout["action"].stop
        self.state_size = 17 * n + 6 * len(mission.obstacles) + 1
        self._radius = float(sim.airframe.collision_radius)
        self._obstacle_start = np.array([o.pos for o in mission.obstacles]).reshape(-1, 3)
        self._bounding = np.array([o.radius for o in mission.obstacles], dtype=np.float64)
        self._goal_offset = np.zeros((n, 3))
        self._dist = np.zeros(n)
        self._start_pos = np.asarray(mission.drones.start, dtype=np.float64)
        self._offsets = np.asarray(mission.formation.offsets, dtype=np.float64)
        self._still = np.zeros(3)
        t = self.task
        self._task_meta = dataclasses.asdict(t)  # its fields are numbers and a name
        #: the reward's numbers, in :func:`~mjswarm.kernels.env.step_reward`'s order
        self._weights = np.array(
            [
                t.w_alive,
                t.w_pos,
                t.w_vel,
                t.w_rate,
                t.w_clear,
                t.margin,
                t.w_progress,
                t.w_crash,
                t.max_goal_distance,
            ],
            dtype=np.float64,
        )
        self.steps = 0
        self.done = np.zeros(n, dtype=bool)
        self.record = bool(record)
        #: the registered id it was made as (``meta.env.id`` of its recordings), else None
        self.env_id: str | None = None
        #: the current episode as recorded (its draws and actions so far), else None
        self.episode: Episode | None = None
        self._log_actions = self.record
        self._recorder: Recorder | None = None
        self._last_recorder: Recorder | None = None
        if messages not in MESSAGE_MODES:
            raise ConfigError(
                f"messages: unknown mode {messages!r}; valid: {', '.join(MESSAGE_MODES)}"
            )
        self.messages = messages
        #: what each drone received of the others (None: the observations read every
        #: drone's state as it is now)
        self.received: Received | None = None
        net = mission.network
        if messages == "on" or (messages == "auto" and not net.fixed_ideal):
            self.received = Received(
                net, n, dim=MESSAGE_DIM, leader=mission.drones.leader, seed=sim.seed
            )
        self._held = np.zeros((n, n, MESSAGE_DIM))
        self._age = np.zeros((n, n))

    # --------------------------------------------------------------- episode
    def reset(self, rng: np.random.Generator, *, seed: int | None = None) -> np.ndarray:
        """New starts drawn from ``rng``, the model restarted; the first observations."""
        starts, yaw, obstacles = self._draw_starts(rng)
        if self.task.kind == "goal" and self.task.goal_spread > 0:
            self._goal_offset = _ball(rng, self.n, self.task.goal_spread)
        # each episode its own sensor noise: the seed's streams (as a Simulation of that
        # seed draws them), else a draw from the episode's generator
        streams = None
        if self.sim.onboard is not None:
            streams = int(seed) if seed is not None else int(rng.integers(2**63))
        draws = Episode(
            env=self._env_meta(reset_seed=seed, sensor_seed=streams, moved=obstacles is not None),
            start_pos=starts,
            start_yaw=yaw,
            obstacle_start=self._obstacle_start.copy() if obstacles is None else obstacles,
            goal_offset=self._goal_offset.copy(),
        )
        sim_seed = self.sim.seed if seed is None else int(seed)
        return self._start(draws, sim_seed)

    def _env_meta(
        self, *, reset_seed: int | None, sensor_seed: int | None, moved: bool
    ) -> dict[str, Any]:
        """``meta["env"]`` of an episode (see :data:`mjswarm.io.schema.META`)."""
        ctrl = self.controller
        return {
            "id": self.env_id,
            "action": ctrl.mode,
            "action_size": int(ctrl.size),
            "action_hz": self.action_hz,
            "ticks_per_action": self.ticks_per_action,
            "policy_drones": [int(i) for i in self.policy],
            "max_rate": float(ctrl.max_rate),
            "max_speed": float(ctrl.max_speed),
            "max_offset": float(ctrl.max_offset),
            "neighbours": self.neighbours,
            "surfaces": self.surfaces,
            "task": dict(self._task_meta),
            "reset_seed": None if reset_seed is None else int(reset_seed),
            "sensor_seed": sensor_seed,
            "obstacles_moved": bool(moved),
            "messages": self.messages,
        }

    def _start(self, draws: Episode, sim_seed: int) -> np.ndarray:
        """The episode of ``draws`` (its starts, goal offsets and sensor seed) and the
        simulation's ``sim_seed`` begun; the first observations."""
        self._finish_recording()
        env = draws.env
        self.sim.seed = int(sim_seed)
        onboard = self.sim.onboard
        if onboard is not None:
            onboard.imu.seed = onboard.fixes.seed = int(env["sensor_seed"])
        self._goal_offset = np.array(draws.goal_offset, dtype=np.float64)
        moved = np.array(draws.obstacle_start) if env["obstacles_moved"] else None
        self.sim.reset(starts=draws.start_pos, start_yaw=draws.start_yaw, obstacle_starts=moved)
        self.steps = 0
        self.done = np.zeros(self.n, dtype=bool)
        state = self.sim.drone_state()
        world = self.sim.world_state()
        self._goals(state, world)
        self._dist = np.linalg.norm(self.planner.goal_pos - state.pos, axis=1)
        if self.received is not None:
            # the episode's network: seeded by the simulation's seed, nothing sent yet
            self.received.seed = self.sim.seed
            self.received.reset(None, self.sim.time, sight=world.sight)
            self._exchange()
        self.episode = draws.fresh() if self._log_actions else None
        if self.record:
            self._recorder = Recorder.for_scene(
                self.scene,
                duration=self.task.episode_s,
                every=self.record_every,
                episode=self.episode,
            )
            self._recorder.start(self.sim.view)
        return self._observe(state, world)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Hold ``action`` ``(P, A)`` for one step.

        Returns:
            ``(obs (P, D), reward (P,), terminated (P,), truncated)``: ``terminated`` marks
            the drones that crashed or strayed in this step (latched in :attr:`done`).
        """
        self.begin_step(action)
        for _ in range(self.ticks_per_action):
            self.tick()
        return self.end_step()

    # A step in parts, so that :class:`mjswarm.envs.vector.SwarmVectorEnv` flies the ticks of
    # all its worlds in one batch between them.
    def begin_step(self, action: np.ndarray) -> None:
        """Hold ``action`` ``(P, A)`` from now on."""
        # the position action's setpoint is relative to where the drone knows it is (the
        # other modes read no state here)
        ctrl = self.controller
        ctrl.set_action(action, self.known_state() if ctrl.mode == "position" else None)

    def tick(self) -> None:
        """One control tick of this world alone, then :meth:`after_tick`."""
        t = self.sim.time
        self.sim.step()
        self.after_tick(t)

    def known_state(self) -> DroneState:
        """What the drones know of themselves now (the estimate, else the truth)."""
        known = self.sim.estimate()
        return self.sim.drone_state() if known is None else known

    def after_tick(self, t: float) -> None:
        """After the tick that started at ``t`` [s]: the divergence check, the recording."""
        sim = self.sim
        sim.check_diverged(t)  # the simulator's own check, as its run loop makes it
        if self.received is not None:
            self._exchange()
        if self.episode is not None:
            self.episode.log(self.controller.action)
        if self._recorder is not None:
            self._recorder.after_tick(sim.view)

    def end_step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """After the step's ticks: what :meth:`step` returns."""
        sim = self.sim
        self.steps += 1
        state = sim.drone_state()
        world = sim.world_state()
        self._goals(state, world)
        reward, terminated = self._reward(state, world)
        truncated = self.steps >= self.max_steps
        return self._observe(state, world), reward, terminated, truncated

    # ----------------------------------------------------------------- views
    def state(self) -> np.ndarray:
        """The whole scene as one vector ``(state_size,)``: every drone's position,
        quaternion, velocity, body rate, goal and crash mark (17 each), every obstacle's
        position and velocity (6 each), the time; the truth, sensors on or off."""
        sim = self.sim
        s = sim.drone_state()
        w = sim.world_state()
        drones = np.concatenate(
            [
                s.pos,
                s.quat,
                s.vel,
                s.omega,
                self.planner.goal_pos,
                sim.crash.crashed[:, None].astype(np.float64),
            ],
            axis=1,
        )
        obstacles = np.concatenate([w.obstacle_pos, w.obstacle_vel], axis=1)
        return np.concatenate([drones.ravel(), obstacles.ravel(), [sim.time]])

    def recording(self) -> Recording:
        """The current episode's recording so far (after a reset, the last one's), in the
        project's schema: :func:`mjswarm.load_recording`, ``mjswarm replay`` and ``plot``
        read it."""
        return self._recorder_now().recording()

    def save_recording(self, path: str | Path) -> None:
        """Write :meth:`recording` to ``path`` (an ``.npz``, written atomically)."""
        self._recorder_now().save(path)

    def _recorder_now(self) -> Recorder:
        rec = self._recorder or self._last_recorder
        if rec is None:
            raise ConfigError("no episode recorded: make the environment with record=True")
        return rec

    def close(self) -> None:
        """Close the episode's recording."""
        self._finish_recording()

    # ------------------------------------------------------------- internals
    def _finish_recording(self) -> None:
        if self._recorder is not None:
            self._recorder.close(self.sim.view, True)
            self._last_recorder = self._recorder
            self._recorder = None

    def _draw_starts(
        self, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Drone starts, headings and obstacle starts, redrawn until nothing touches."""
        task, mission = self.task, self.mission
        start0 = np.asarray(mission.drones.start, dtype=np.float64)
        yaw0 = np.asarray(mission.drones.start_yaw, dtype=np.float64)
        obs = mission.obstacles
        r = self._radius
        for _ in range(100):
            starts = start0 + _ball(rng, self.n, task.start_spread)
            spread = math.radians(task.yaw_spread_deg)
            yaw = yaw0 + rng.uniform(-spread, spread, self.n) if spread > 0 else yaw0.copy()
            moved = None
            if task.obstacle_spread > 0 and obs:
                moved = self._obstacle_start + _disc(rng, len(obs), task.obstacle_spread)
                for j, ob in enumerate(obs):
                    lower = getattr(ob.motion, "lower", None)
                    upper = getattr(ob.motion, "upper", None)
                    if lower is not None and upper is not None:
                        moved[j] = np.clip(moved[j], lower, upper)
            if self._clear(starts, moved, r):
                return starts, yaw, moved
        raise ConfigError(
            f"{mission.name}: no start within {task.start_spread} m (obstacles "
            f"{task.obstacle_spread} m) keeps {START_GAP} m from everything after 100 draws"
        )

    def _clear(self, starts: np.ndarray, moved: np.ndarray | None, r: float) -> bool:
        if np.any(starts[:, 2] < r + START_GAP):
            return False
        if self.n > 1:
            gap = np.linalg.norm(starts[:, None] - starts[None], axis=-1)
            np.fill_diagonal(gap, np.inf)
            if gap.min() < 2.0 * r + START_GAP:
                return False
        obs = self.mission.obstacles
        if not obs:
            return True
        # bounding spheres first (each holds its shape): only the obstacles whose sphere
        # comes near a drone get the exact distance
        centres = self._obstacle_start if moved is None else moved
        gap = np.linalg.norm(starts[:, None] - centres[None], axis=-1) - self._bounding[None]
        for j in np.flatnonzero(gap.min(axis=0) < r + START_GAP):
            ob = obs[j]
            shift = centres[j] - ob.pos
            if np.min(ob.distance(starts - shift)) < r + START_GAP:
                return False
        return True

    def _goals(
        self,
        state: DroneState,
        world: WorldState,
        out: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Every drone's goal now (see :mod:`mjswarm.envs.tasks`), from ``state``.

        Written into ``out`` ``(goal_pos, goal_vel)``, by default the planner's (the true
        goals: the rewards' and the recording's).
        """
        kind, mission = self.task.kind, self.mission
        gp, gv = (self.planner.goal_pos, self.planner.goal_vel) if out is None else out
        start = self._start_pos
        if kind == "hover":
            gp[:] = start
            gv[:] = 0.0
        elif kind == "goal":
            gp[:] = start + self._goal_offset
            gv[:] = 0.0
        elif kind == "formation":
            lead = mission.drones.leader
            w, x, y, z = state.quat[lead].tolist()
            # quat_to_euler's yaw (its products, NumPy's arctan2) of one quaternion
            yaw = float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
            target = world.target_pos
            aimed = bool(np.isfinite(target).all())
            formation_goals(
                state.pos,
                state.vel,
                lead,
                yaw,
                self._offsets,
                target if aimed else start[lead],
                world.target_vel if aimed else self._still,
                gp,
                gv,
            )
        else:  # clutter
            final = mission.formation.expected_final
            if final is not None:
                gp[:] = final
                gv[:] = 0.0
            elif np.all(np.isfinite(world.target_pos)):
                lead = mission.drones.leader
                offsets = np.asarray(mission.formation.offsets, dtype=np.float64)
                yaw0 = float(mission.drones.start_yaw[lead])
                gp[:] = world.target_pos + offsets @ _rot_z(yaw0).T
                gv[:] = world.target_vel
            else:
                raise ConfigError(
                    f"{mission.name}: task clutter needs a target or formation.expected_final"
                )

    def _reward(self, state: DroneState, world: WorldState) -> tuple[np.ndarray, np.ndarray]:
        """The policy drones' rewards and new failures of the step (one compiled call:
        :func:`mjswarm.kernels.env.step_reward`); :attr:`done` takes the failures."""
        pairs = world.proximity.surfaces
        reward, new = step_reward(
            self.planner.goal_pos,
            self.planner.goal_vel,
            state.pos,
            state.vel,
            state.omega,
            pairs.drone,
            pairs.dist,
            self._dist,
            self.sim.crash.crashed,
            self.done,
            self._weights,
        )
        i = self.policy
        return reward[i], new[i]

    def _exchange(self) -> None:
        """Every drone sends what it knows of itself (position, velocity, heading: the
        estimate, else the truth) at the simulation's time; what each holds of the others
        is kept."""
        sim = self.sim
        known = self.known_state()
        w, x, y, z = known.quat.T
        yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        msg = np.concatenate([known.pos, known.vel, yaw[:, None]], axis=1)
        # the radios are where the drones truly are (range, line of sight, the range graph;
        # the world's sight has this instant's poses: the tick's end measured the world)
        assert self.received is not None
        self._held, self._age = self.received.exchange(sim.time, msg, sim.drone_state().pos)

    def _heard(self) -> Heard | None:
        """What the policy drones hold of the others (None: no network in the observations):
        each position predicted to now by its message's age
        (:func:`~mjswarm.planning.received.predict`), the velocity as received; a drone
        never received (or not listened to) is not known."""
        if self.received is None:
            return None
        i = self.policy
        held, age = self._held[i], self._age[i]
        known = np.isfinite(held[..., 0])
        known[np.arange(i.size), i] = False
        pos = predict(held[..., :3], held[..., 3:6], np.where(known, age, 0.0))
        vel = held[..., 3:6]
        return Heard(
            pos=np.where(known[..., None], pos, 0.0),
            vel=np.where(known[..., None], vel, 0.0),
            known=known,
        )

    def _heard_goals(
        self, goal_pos: np.ndarray, goal_vel: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The policy drones' goals ``(P, 3)`` [m, m/s] as they know them, from every
        drone's ``goal_pos``, ``goal_vel`` ``(N, 3)``.

        Over the network, a ``formation`` follower's slot is about the leader as it holds
        it: the leader's newest message, its position predicted to now by its age, turned
        by the heading it carries, moving at its velocity; before the first (or where it
        does not listen to the leader) about the leader's start in the mission, at rest.
        """
        i = self.policy
        lead = self.mission.drones.leader
        if self.received is None or self.task.kind != "formation":
            return goal_pos[i], goal_vel[i]
        out_pos, out_vel = goal_pos[i], goal_vel[i]  # copies (fancy indexing)
        rows = np.flatnonzero(i != lead)
        held = self._held[i[rows], lead].copy()
        age = self._age[i[rows], lead].copy()
        never = ~np.isfinite(held[:, 0])
        held[never, :3] = self._start_pos[lead]
        held[never, 3:6] = 0.0
        held[never, 6] = self.mission.drones.start_yaw[lead]
        age[never] = 0.0
        c, s = np.cos(held[:, 6]), np.sin(held[:, 6])
        off = self._offsets[i[rows]]
        turned = np.stack(
            [c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1], off[:, 2]], axis=1
        )
        out_pos[rows] = predict(held[:, :3], held[:, 3:6], age) + turned
        out_vel[rows] = held[:, 3:6]
        return out_pos, out_vel

    def _observe(self, state: DroneState, world: WorldState) -> np.ndarray:
        """The policy drones' observations; ``state`` is the truth.

        With sensors on, what the drones know: the estimates (the goals too, a formation
        slot from the leader's estimate); the surfaces as a range sensor measures them.
        Over the network (:attr:`received`) the other drones are what each received of
        them (:meth:`_heard`), and so is a formation slot's leader (:meth:`_heard_goals`).
        """
        i = self.policy
        known = self.sim.estimate()
        heard = self._heard()
        if known is None:
            goal_pos, goal_vel = self._heard_goals(self.planner.goal_pos, self.planner.goal_vel)
            return observe(
                state,
                i,
                goal_pos,
                goal_vel,
                world.proximity.surfaces,
                self.controller.action,
                neighbours=self.neighbours,
                nearest_surfaces=self.surfaces,
                heard=heard,
            )
        all_pos, all_vel = np.zeros((self.n, 3)), np.zeros((self.n, 3))
        self._goals(known, world, (all_pos, all_vel))
        goal_pos, goal_vel = self._heard_goals(all_pos, all_vel)
        return observe(
            known,
            i,
            goal_pos,
            goal_vel,
            world.proximity.surfaces,
            self.controller.action,
            neighbours=self.neighbours,
            nearest_surfaces=self.surfaces,
            truth=state,
            heard=heard,
        )


class EpisodeRerun:
    """An environment's recorded episode, ready to be flown again from its file alone.

    Made from :func:`~mjswarm.io.record.rerun_scene`'s answer for the recording of an
    episode (``commands_from: actions``): the environment as it was made (``meta.env``:
    the action mode and its scales, the task, the policy drones, the action rate) over the
    embedded scene, reset to the recorded draws and seeds. :meth:`run` flies the recorded
    actions through it as :meth:`mjswarm.Simulation.run` flies a mission, so that a
    :class:`~mjswarm.io.record.Recorder` made with ``episode=`` :attr:`episode` records
    the first flight's arrays bit for bit. It stands in for a simulation where a run is
    flown (``mjswarm sim --rerun``): its other attributes are :attr:`sim`'s.

    Args:
        rerun: ``rerun_scene(recording)``, its ``episode`` not None.
        origin: the file's name, for errors.

    Raises:
        RecordingError: not an episode, or its environment cannot be made as recorded.
    """

    def __init__(self, rerun: Rerun, *, origin: str = "recording") -> None:
        recorded = rerun.episode
        if recorded is None:
            raise RecordingError(
                f"{origin}: flown by its mission's planner and controller, not by an "
                "environment's actions: Simulation flies it again"
            )
        env = recorded.env
        try:
            core = SwarmCore(
                rerun.scene,
                task=env["task"],
                action=env["action"],
                policy_drones=env["policy_drones"],
                action_hz=env["action_hz"],
                neighbours=env["neighbours"],
                surfaces=env["surfaces"],
                max_rate=env["max_rate"],
                max_speed=env["max_speed"],
                max_offset=env["max_offset"],
                record_every=rerun.every,
                messages=env.get("messages", "off"),  # before the option: the states now
            )
            if (core.action_size, core.ticks_per_action) != (
                env["action_size"],
                env["ticks_per_action"],
            ):
                raise ConfigError(
                    f"action {env['action']!r} at {env['action_hz']} Hz holds "
                    f"{core.action_size} numbers for {core.ticks_per_action} ticks, not "
                    f"{env['action_size']} for {env['ticks_per_action']}"
                )
            core.env_id = env.get("id")
            core._log_actions = True
            core._start(recorded, rerun.seed)
        except KeyError as exc:
            raise RecordingError(f"{origin}: meta env lacks {exc.args[0]!r}") from None
        except (ConfigError, TypeError, ValueError) as exc:
            raise RecordingError(f"{origin}: meta env: {exc}") from None
        self.core = core
        self.sim = core.sim
        #: ``(K, P, A)`` the recorded actions, one per control tick
        self.actions = (
            np.stack(recorded.actions)
            if recorded.actions
            else np.zeros((0,) + core.controller.action.shape)
        )
        self._flown = False

    @property
    def episode(self) -> Episode:
        """The episode as flown again (its draws, and the actions flown so far)."""
        assert self.core.episode is not None  # logged from the start
        return self.core.episode

    def run(
        self,
        duration: float | None = None,
        hooks: Sequence[Any] = (),
        *,
        stop: Callable[[Any], bool] | None = None,
    ) -> None:
        """Fly the recorded actions, once: every recorded tick (at most ``duration`` [s]).

        The hooks are started on the episode's first state, called after every tick and
        closed at the end (``ok`` False where it raised); ``stop(view)`` true ends the run
        after that tick.

        Raises:
            DivergedError: the simulation diverged (the hooks closed first).
        """
        if self._flown:
            raise ConfigError("the recorded episode was flown already: make another EpisodeRerun")
        core, sim = self.core, self.sim
        ticks = self.actions.shape[0]
        if duration is not None:
            if not (math.isfinite(duration) and duration > 0):
                raise ConfigError(f"duration must be a positive number of seconds, got {duration}")
            ticks = min(ticks, int(round(duration / sim.dt_control)))
        self._flown = True
        per, view = core.ticks_per_action, sim.view
        for h in hooks:
            h.start(view)
        ok = False
        try:
            for k in range(ticks):
                if k % per == 0:
                    core.begin_step(self.actions[k])
                core.tick()
                for h in hooks:
                    h.after_tick(view)
                if stop is not None and stop(view):
                    break
                if (k + 1) % per == 0:
                    core.end_step()
            ok = True
        finally:
            for h in hooks:
                h.close(view, ok)

    def __getattr__(self, name: str) -> Any:
        if name in ("core", "sim"):  # not made yet
            raise AttributeError(name)
        return getattr(self.sim, name)


def rerun_episode(recording: Recording, *, origin: str = "recording") -> Recording:
    """Fly an environment's recorded episode again from the recording alone.

    Returns:
        The new flight's recording: its arrays are ``recording``'s, bit for bit.

    Raises:
        RecordingError: see :func:`~mjswarm.io.record.rerun_scene` and :class:`EpisodeRerun`.
    """
    again = rerun_scene(recording, origin=origin)
    flight = EpisodeRerun(again, origin=origin)
    rec = Recorder.for_scene(
        again.scene, every=again.every, duration=again.duration, episode=flight.episode
    )
    flight.run(again.duration, [rec])
    return rec.recording()


def _policy_indices(value: Sequence[int | str] | None, names: Sequence[str]) -> np.ndarray:
    n = len(names)
    if value is None:
        return np.arange(n)
    if isinstance(value, (str, int)):
        value = [value]
    out = []
    for v in value:
        if isinstance(v, str):
            if v not in names:
                raise ConfigError(f"policy_drones: no drone {v!r}; drones: {', '.join(names)}")
            out.append(list(names).index(v))
        elif isinstance(v, (int, np.integer)) and not isinstance(v, bool) and 0 <= v < n:
            out.append(int(v))
        else:
            raise ConfigError(f"policy_drones: {v!r} is not a drone index in [0, {n}) or name")
    if not out:
        raise ConfigError("policy_drones: give at least one drone")
    if len(set(out)) != len(out):
        raise ConfigError(f"policy_drones: a drone is named twice in {list(value)}")
    return np.array(sorted(out), dtype=np.intp)


def _ball(rng: np.random.Generator, k: int, radius: float) -> np.ndarray:
    """``(k, 3)`` points uniform in the ball of ``radius`` about 0 (zeros for radius 0)."""
    if radius <= 0:
        return np.zeros((k, 3))
    v = rng.normal(size=(k, 3))
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    return v * (radius * rng.uniform(0.0, 1.0, (k, 1)) ** (1.0 / 3.0))


def _disc(rng: np.random.Generator, k: int, radius: float) -> np.ndarray:
    """``(k, 3)`` horizontal points uniform in the disc of ``radius`` about 0."""
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, k))
    a = rng.uniform(0.0, 2.0 * np.pi, k)
    return np.stack([r * np.cos(a), r * np.sin(a), np.zeros(k)], axis=1)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
