"""The simulator: owns the MuJoCo model and data and runs the control loop.

One control tick (every ``substeps`` physics steps):

1. state view: ``qpos``/``qvel`` of the drones as ``(N, ...)`` arrays; with
   ``physics.sensors`` on, the planner and the controller get the estimate instead
   (:class:`~mjswarm.vehicle.estimator.Onboard`, fed with the truth after every
   physics step), and everything else keeps the truth;
2. world: obstacle and target positions/velocities from their scripts, the exact
   distances around the drones and, with ``network.line_of_sight``, the obstacles'
   poses for the rays between the drones (``WorldState.sight``);
3. planner: references ``(N, ...)``;
4. controller: desired wrench ``(N, 4)``;
5. mixer: rotor speeds within ``[0, w_max]``; the applied wrench goes back to
   the controller;
6. actuation + physics: the rotor wrench is re-evaluated at every physics
   substep from the held rotor speeds and the current attitude, written to
   ``qfrc_applied`` (free-joint force in the world frame, torque in the body
   frame, so no rotation of the torque is needed), then ``mj_step``;
7. hooks: recorder, video, progress. They read, never write.

Only this module and the world scripts write ``MjData``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from mjswarm.control import CONTROLLERS
from mjswarm.control.base import Controller
from mjswarm.control.fleet import FleetController
from mjswarm.errors import ConfigError, FlightError
from mjswarm.kernels import substeps as _substeps
from mjswarm.kernels.substeps import (
    A_DOWN,
    A_UP,
    INERTIA,
    W_MAX,
    MujocoError,
    advance,
    error_text,
    ncon_view,
    rotor_wrench,
    substeps_in_air,
    thrust_along_z,
)
from mjswarm.kernels.tick import OVERLAP, end_flags
from mjswarm.network.sight import LineOfSight
from mjswarm.planning import PLANNERS
from mjswarm.planning.base import Planner
from mjswarm.planning.safety import SafetyFilter
from mjswarm.scene.builder import Scene
from mjswarm.scene.flown import Flown, as_flown
from mjswarm.scene.mission import Mission
from mjswarm.sim.hooks import Hook, SimView, Tick
from mjswarm.state import DroneState, Reference, WorldState
from mjswarm.vehicle.aero import Aerodynamics
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.crash import CrashMonitor
from mjswarm.vehicle.estimator import Onboard
from mjswarm.vehicle.fleet import Fleet, FleetMixer, FleetMotors
from mjswarm.vehicle.forces import Force, ForceContext, SubstepState
from mjswarm.vehicle.mixer import Mixer
from mjswarm.vehicle.motors import Motors
from mjswarm.world.geometry import GeometryQuery
from mjswarm.world.motions import MotionSet

if TYPE_CHECKING:
    from mjswarm.sim.batch import Batch

log = logging.getLogger(__name__)

#: The geometry query always reaches at least this far [m], so that clearances are
#: measured exactly whatever the planner needs.
MIN_QUERY_RANGE = 5.0

#: about how many bytes of the instants' obstacles and targets, or of the drones' state
#: copies, are made at a time
_WORLD_BYTES = 2**18


class DivergedError(FlightError):
    """The simulation produced NaN/inf or MuJoCo reported instability."""


class Simulation:
    """A scene's model and data, stepped under the control pipeline.

    ``Simulation(scene)`` flies a :class:`~mjswarm.scene.builder.Scene` (from
    :func:`mjswarm.load_scene` or :func:`mjswarm.build_scene`);
    ``Simulation(model, mission)`` a compiled model and its mission.

    Args:
        scene: the scene, or a compiled model (see :mod:`mjswarm.scene.builder` for
            its layout) when ``mission`` is given.
        mission: the model's mission (only with a bare model).
        controller: a :class:`~mjswarm.control.base.Controller`; by default the
            mission's (``controller.type``, from :data:`mjswarm.control.CONTROLLERS`).
        planner: a :class:`~mjswarm.planning.base.Planner`; by default the
            mission's (``planner.type``, from :data:`mjswarm.planning.PLANNERS`).
        seed: the run's seed (default: the mission's); recorded in outputs.
        forces: extra :class:`~mjswarm.vehicle.forces.Force` objects evaluated at
            every physics substep, after the mission's own.
    """

    # the instants' obstacles and targets (see _new_world_rows)
    _world_rw: np.ndarray
    _world_ro: np.ndarray
    _world_used: int
    # the copies of the drones' state (see _new_state_rows)
    _state_rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    _state_used: int

    def __init__(
        self,
        scene: Scene | mujoco.MjModel,
        mission: Mission | None = None,
        *,
        controller: Controller | None = None,
        planner: Planner | None = None,
        seed: int | None = None,
        forces: Sequence[Force] = (),
    ) -> None:
        if isinstance(scene, Scene):
            if mission is not None:
                raise ConfigError("Simulation(scene) takes its mission from the scene")
            model, mission = scene.model, scene.mission
        elif mission is None:
            raise ConfigError("Simulation(model, mission): a bare model needs its mission")
        else:
            model = scene
        self.model = model
        self.mission = mission
        self.seed = mission.seed if seed is None else int(seed)
        self.data = mujoco.MjData(model)
        self.n = mission.drones.n
        self.names = mission.drones.names
        groups = mission.drones.groups
        #: the drones grouped by airframe where they fly several (else None: one airframe)
        self.fleet: Fleet | None = None
        self.mixer: Mixer | FleetMixer
        if len(groups) == 1:
            #: the drones' airframe; with several, the one of the largest collision radius
            #: (what the planner, the forces' context and the recorded radius get)
            self.airframe = Airframe.from_model(model, prefix=f"{self.names[0]}/")
            self.mixer = Mixer(self.airframe)
        else:
            self.fleet = Fleet(
                [
                    (Airframe.from_model(model, prefix=f"{self.names[int(ix[0])]}/"), ix)
                    for _, ix in groups
                ],
                self.n,
            )
            self.airframe = self.fleet.largest
            self.mixer = FleetMixer(self.fleet)
        #: ``(N,)`` each drone's airframe
        self.airframes: tuple[Airframe, ...] = (
            (self.airframe,) * self.n if self.fleet is None else self.fleet.airframes
        )
        self._alloc_t = np.ascontiguousarray(self.airframe.allocation.T)
        self.substeps = mission.timing.substeps
        self.dt_control = mission.timing.dt_control
        n = self.n
        d = self.data
        # zero-copy views of the drones' slices (layout guaranteed by the scene builder)
        self._qpos = d.qpos[: 7 * n].reshape(n, 7)
        self._qvel = d.qvel[: 6 * n].reshape(n, 6)
        self._qfrc = d.qfrc_applied[: 6 * n].reshape(n, 6)
        self._force = self._qfrc[:, 0:3]
        # third column of each drone's world_R_body (xmat rows are row-major 3x3): a view
        self._z_axis = d.xmat[1 : n + 1, 2::3]
        if mission.timing.substeps and model.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
            raise ConfigError("the simulator's split step needs the Euler integrator")
        # world scripts
        obs = mission.obstacles
        self.obstacle_radius = np.array([o.radius for o in obs], dtype=np.float64)
        self.obstacles = MotionSet(
            np.array([o.pos for o in obs]).reshape(-1, 3), [o.motion for o in obs]
        )
        self._obstacle_mocap = np.array(
            [
                model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, o.name)]
                for o in obs
            ],
            dtype=int,
        )
        ids = self._obstacle_mocap
        #: the obstacles' mocap rows as one view of ``mocap_pos`` where their ids are
        #: consecutive (the scene builder's order): moved in place, without an index array
        self._obstacle_rows: np.ndarray | None = (
            d.mocap_pos[ids[0] : ids[0] + ids.size]
            if ids.size and np.array_equal(ids, np.arange(ids[0], ids[0] + ids.size))
            else None
        )
        tgt = mission.target
        self.target = MotionSet(tgt.pos[None], [tgt.motion]) if tgt is not None else None
        self._target_mocap = _mocap_id(model, "target")
        self._swarm_mocap = _mocap_id(model, "swarm")
        self.controller = controller or self._make_controller()
        self.planner = planner or make_planner(mission, self.airframe, self.dt_control)
        # the mission's own (what a recording can say flew): see unrecorded()
        self._own = (
            None if controller else self.controller,
            None if planner else self.planner,
            tuple(forces),
        )
        self._moved = False  # the last reset moved the starts (reset(starts=...))
        # what the drones can meet: their collision geoms, each obstacle's geoms, the floor
        geoms = scene_geoms(model, mission)
        self.obstacle_inset = np.array([o.geometry.inset for o in obs], dtype=np.float64)
        self.obstacle_inset.setflags(write=False)
        sensing = float(getattr(self.planner, "sensing_range", 0.0) or 0.0)
        #: the safety filter (``safety:``; on by default for ``guided``), or None
        self.safety = (
            SafetyFilter(
                mission.safety, n, np.array([af.collision_radius for af in self.airframes])
            )
            if mission.safety.active(mission.planner)
            else None
        )
        if self.safety is not None:
            # a pair of drones is seen within the range when their collision spheres are,
            # which may be up to both radii nearer than their shapes
            spheres = 2.0 * max(af.collision_radius for af in self.airframes)
            sensing = max(sensing, mission.safety.sensing_range + spheres)
        #: the exact distances around every drone, once per tick (see world.geometry)
        self.geometry = GeometryQuery(
            model,
            drone_geoms=geoms.drones,
            obstacle_geoms=geoms.obstacles,
            floor_geom=geoms.floor,
            range=max(sensing, MIN_QUERY_RANGE),
        )
        #: the obstacles' line of sight between the drones (``network.line_of_sight``),
        #: or None: the world stage keeps its poses this instant's (:meth:`world_state`)
        self.sight: LineOfSight | None = (
            LineOfSight(model, obstacle_geoms=geoms.obstacles)
            if mission.network.line_of_sight
            else None
        )
        self._sight_stale = True  # the sight's poses are not the world's (a reset moved it)
        #: crashes as events: touches at every substep, tip-overs and spin-outs every tick
        self.crash = CrashMonitor(
            model.ngeom,
            drone_geoms=geoms.drones,
            obstacle_geoms=geoms.obstacles,
            floor_geom=geoms.floor,
            settings=mission.crash,
        )
        self._drop = mission.crash.on_crash == "drop"
        # whether drop_crashed can stop a rotor: crashed drones dropped, or a planner that
        # tells of fallen drones (a network's fail events, planning.networked.LeaderLoss)
        self._stops_rotors = self._drop or getattr(self.planner, "loss", None) is not None
        physics = mission.physics
        #: rotor dynamics (``physics.motors``), or None: rotor speeds change at once
        self.motors: Motors | FleetMotors | None = None
        if physics.motors.enabled and self.fleet is not None:
            self.motors = FleetMotors(
                self.fleet,
                float(model.opt.timestep),
                tau_up=physics.motors.time_constant_up,
                tau_down=physics.motors.time_constant_down,
            )
        elif physics.motors.enabled:
            self.motors = Motors(
                self.airframe,
                n,
                float(model.opt.timestep),
                tau_up=physics.motors.time_constant_up,
                tau_down=physics.motors.time_constant_down,
            )
        if self.fleet is not None and physics.aero is not None:
            raise ConfigError(
                "physics.aero: the aerodynamic model reads one airframe's coefficients, and "
                "these drones fly several (drones.airframe); use physics.preset: ideal "
                "(with physics.motors if wanted) or one airframe"
            )
        aero = () if physics.aero is None else (dataclasses.replace(physics.aero),)
        self.forces: tuple[Force, ...] = (*aero, *make_forces(mission), *forces)
        #: the mission's aerodynamics (``physics.aero``), the first of :attr:`forces`; alone
        #: there, it runs inside the compiled substeps
        self._air: Aerodynamics | None = aero[0] if aero else None
        #: ``(substeps, N, 5)`` the turbulence's noise of a tick's substeps
        self._air_noise = np.zeros((mission.timing.substeps, n, 5))
        self._no_noise = np.zeros((mission.timing.substeps, 0, 5))
        #: the aerodynamics' arrays of the compiled substeps where there is none (unread)
        self._still_air = _substeps.still_air()
        # the substep state the forces read: read-only views, refreshed by MuJoCo itself
        self._held_speed = np.zeros((n, 4))
        self._substep = SubstepState(
            pos=self._qpos[:, 0:3],
            quat=self._qpos[:, 3:7],
            rot=d.xmat[1 : n + 1].reshape(n, 3, 3),
            vel=self._qvel[:, 0:3],
            omega=self._qvel[:, 3:6],
            rotor_speed=self._held_speed,
        )
        self._base_torque = np.zeros((n, 3))
        # the compiled substeps' arguments (mjswarm.kernels.substeps)
        self._addresses = (model._address, d._address)
        self._ncon = ncon_view(d)
        self._error_text = np.zeros(1024, dtype=np.uint8)
        self._thrust = np.zeros(n)
        self._no_step = np.zeros((0, 3))
        self._no_ids = np.zeros(0, dtype=self._obstacle_mocap.dtype)
        self._xmat = d.xmat[1 : n + 1]
        self._spin = np.ascontiguousarray(self.airframe.rotor_spin, dtype=np.float64)
        self._rotor_params = np.zeros(4)
        self._rotor_params[INERTIA] = self.airframe.rotor_inertia
        if isinstance(self.motors, Motors):
            self._rotor_params[A_UP] = self.motors.a_up
            self._rotor_params[A_DOWN] = self.motors.a_down
            self._rotor_params[W_MAX] = self.motors.max_speed
        #: the sensors and the estimator (``physics.sensors``), or None: the planner and
        #: the controller read the true state
        self.onboard: Onboard | None = (
            Onboard(
                physics.sensors,
                n,
                float(model.opt.timestep),
                self.seed,
                gravity=np.array(model.opt.gravity),
            )
            if physics.sensors.enabled
            else None
        )
        #: the substeps run in compiled calls: no force but the aerodynamics (which runs in
        #: them), no sensors, one airframe, and the compiled path available here
        self._compiled = (
            len(self.forces) == len(aero)
            and self.onboard is None
            and self.fleet is None
            and _substeps.COMPILED
        )
        #: ``(N, 4)`` each drone's hover rotor speed [rad/s]: the rotors' start with dynamics
        self._hover_speed = np.repeat(
            np.array([af.hover_rotor_speed for af in self.airframes])[:, None], 4, axis=1
        )
        self._vel_before = np.zeros((n, 3))
        #: what hooks see: a read-only view of this simulation
        self.view = SimView(self)
        self._obstacle_step: np.ndarray | None = None
        self._world: WorldState | None = None
        self.rotor_speed = np.zeros((n, 4))
        self._target_moving = self.target is not None and self.target.moving
        self._new_state_rows()
        self._world_of: MotionSet | None = None  # the obstacles the world's rows were made for
        self._dt_physics = float(model.opt.timestep)
        self._qpos_flat = d.qpos[: 7 * n]
        self._bad_qacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        #: ``(N, 4)`` the mixer's applied wrench, held for the tick's physics
        self._applied = np.zeros((n, 4))
        self._batch: Batch | None = None
        self.tick_count = 0
        #: changes whenever the state may have changed (each tick, each reset)
        self.version = 0
        self.last: Tick | None = None
        self._stopwatch: Stopwatch | _NoStopwatch = _NoStopwatch()
        self._timed = False
        self.reset()

    @property
    def stopwatch(self) -> Stopwatch | _NoStopwatch:
        """Per-stage wall time of the tick; ``Stopwatch()`` to measure, off by default."""
        return self._stopwatch

    @stopwatch.setter
    def stopwatch(self, value: Stopwatch | _NoStopwatch) -> None:
        self._stopwatch = value
        self._timed = not isinstance(value, _NoStopwatch)

    # ------------------------------------------------------------ state views
    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def drone_state(self) -> DroneState:
        """Copies of the drones' state (world position/velocity, body rates).

        Each copy is a row of arrays made a few hundred instants at a time, which no later
        copy writes (so a copy kept stays as it was).
        """
        o = self._state_used
        if o == self._state_rows[0].shape[0]:
            self._new_state_rows()
            o = 0
        self._state_used = o + 1
        rows = self._state_rows
        pos, quat, vel, omega = rows[0][o], rows[1][o], rows[2][o], rows[3][o]
        pos[:] = self._qpos[:, 0:3]
        quat[:] = self._qpos[:, 3:7]
        vel[:] = self._qvel[:, 0:3]
        omega[:] = self._qvel[:, 3:6]
        return DroneState(pos=pos, quat=quat, vel=vel, omega=omega)

    def _new_state_rows(self) -> None:
        """Fresh rows for the next copies of the drones' state (see :meth:`drone_state`)."""
        n = self.n
        rows = max(16, _WORLD_BYTES // (8 * 13 * n))
        self._state_rows = (
            np.empty((rows, n, 3)),
            np.empty((rows, n, 4)),
            np.empty((rows, n, 3)),
            np.empty((rows, n, 3)),
        )
        self._state_used = 0

    def estimate(self) -> DroneState | None:
        """The estimate the planner and the controller fly on (``physics.sensors``), or None."""
        return None if self.onboard is None else self.onboard.estimate()

    def world_state(self) -> WorldState:
        """Obstacles and target at the current time, and the exact distances around the drones.

        The scripts are functions of time alone, so the state of one instant is
        evaluated once: the recorder's sample at the end of a tick and the next
        tick's planner share it. Evaluating it puts the obstacles' and the target's
        mocap bodies where their scripts say (what the next tick does anyway) and
        measures the distances from every drone to every surface in range
        (:class:`~mjswarm.world.geometry.GeometryQuery`). Its arrays are read-only.
        """
        t = self.data.time
        cached = self._world
        if cached is not None and cached.time == t:
            return cached
        o = self._world_used
        if o == self._world_rw.shape[0]:
            self._new_world_rows()
            o = 0
        self._world_used = o + 1
        # the instant's obstacles and target, in a row of their own that no later instant
        # writes (the static bodies' rows filled when the rows were made), viewed read-only
        m = self.obstacle_radius.shape[0]
        if self.obstacles.moving:
            slot = self._world_rw[o]
            self.obstacles.at(t, slot[:m], slot[m : 2 * m])
        if self._target_moving:
            assert self.target is not None
            slot = self._world_rw[o]
            self.target.at(t, slot[2 * m : 2 * m + 1], slot[2 * m + 1 :])
        both = self._world_ro[o]
        pos, vel, target_pos = both[:m], both[m : 2 * m], both[2 * m]
        # the mocap bodies where the scripts say
        d = self.data
        rows = self._obstacle_rows
        if rows is not None:
            rows[:] = pos
        elif self._obstacle_mocap.size:
            d.mocap_pos[self._obstacle_mocap] = pos
        if self._obstacle_mocap.size and self.obstacles.moving:
            # within the tick: straight-line steps from the scripted velocity; the next
            # tick starts again from the script (no drift)
            self._obstacle_step = vel * self._dt_physics
        if self._target_mocap >= 0 and self.target is not None:
            d.mocap_pos[self._target_mocap] = target_pos
        if self._swarm_mocap >= 0:
            # the drones' mean position (as ``mean(axis=0)`` sums and divides)
            d.mocap_pos[self._swarm_mocap] = np.add.reduce(self._qpos[:, 0:3], axis=0) / self.n
        sight = self.sight
        if sight is not None and (self._sight_stale or self.obstacles.moving):
            sight.update(d)  # the rays' obstacles where the mocap bodies now are
            self._sight_stale = False
        self._world = WorldState(
            time=t,
            obstacle_pos=pos,
            obstacle_vel=vel,
            obstacle_radius=self.obstacle_radius,
            target_pos=target_pos,
            target_vel=both[2 * m + 1],
            proximity=self.geometry.query(self.data),
            obstacle_inset=self.obstacle_inset,
            sight=sight,
        )
        return self._world

    # ------------------------------------------------------------------ loop
    def reset(
        self,
        *,
        starts: np.ndarray | None = None,
        start_yaw: np.ndarray | None = None,
        obstacle_starts: np.ndarray | None = None,
    ) -> None:
        """Back to the scene's initial state (drones at rest at their starts).

        The starts can be moved without rebuilding the model (fast restarts, as
        :mod:`mjswarm.envs` uses): ``starts`` ``(N, 3)`` [m] and ``start_yaw`` ``(N,)``
        [rad] put the drones there, at rest and level; ``obstacle_starts`` ``(M, 3)`` [m]
        are the obstacles' start positions, their scripted motions run from there. Each
        applies to this reset only: ``reset()`` goes back to the scene's starts.
        """
        mujoco.mj_resetData(self.model, self.data)
        self._place(starts, start_yaw, obstacle_starts)
        self._moved = not (starts is None and start_yaw is None and obstacle_starts is None)
        if self._world_of is not self.obstacles:  # other obstacle starts: rows of their own
            self._new_world_rows()
        self.rotor_speed = np.zeros((self.n, 4))
        if self.motors is not None:
            # a run starts in flight: each drone's rotors at its hover speed (from rest, a
            # slow rotor would drop the drone while it spins up)
            self.motors.reset(self._hover_speed)
        self.tick_count = 0
        self.version += 1
        self._world = None
        self._sight_stale = True
        self.crash.reset()
        # the world puts the mocap bodies where their scripts say (and measures its
        # distances on its own copy); then the kinematics of the whole start
        world = self.world_state()
        mujoco.mj_forward(self.model, self.data)
        state = self.drone_state()
        if self.onboard is not None:
            self.onboard.reset(state)
            state = self.onboard.estimate()
        self.controller.reset(state)
        self.planner.reset(state, world)
        context = ForceContext(
            n=self.n,
            airframe=self.airframe,
            dt_physics=float(self.model.opt.timestep),
            seed=self.seed,
        )
        for force in self.forces:
            force.reset(context)
        self.last = None

    def _place(
        self,
        starts: np.ndarray | None,
        start_yaw: np.ndarray | None,
        obstacle_starts: np.ndarray | None,
    ) -> None:
        """Put the drones and the obstacles' scripts at other starts (see :meth:`reset`)."""
        n, obs = self.n, self.mission.obstacles
        if starts is not None:
            self._qpos[:, 0:3] = _shaped(starts, (n, 3), "starts")
        if start_yaw is not None:
            half = 0.5 * _shaped(start_yaw, (n,), "start_yaw")
            self._qpos[:, 3:7] = 0.0
            self._qpos[:, 3] = np.cos(half)
            self._qpos[:, 6] = np.sin(half)
        if obstacle_starts is not None:
            moved = _shaped(obstacle_starts, (len(obs), 3), "obstacle_starts")
            self.obstacles = MotionSet(moved, [o.motion for o in obs])
            self._moved_obstacles = True
        elif getattr(self, "_moved_obstacles", False):
            self.obstacles = MotionSet(
                np.array([o.pos for o in obs]).reshape(-1, 3), [o.motion for o in obs]
            )
            self._moved_obstacles = False

    def _new_world_rows(self) -> None:
        """Fresh rows for the next instants' obstacles and targets (see :meth:`world_state`):
        ``(K, 2 M + 2, 3)``, each row the obstacles' positions and velocities, the target's
        position and velocity; the static bodies' values written once, here."""
        m = self.obstacle_radius.shape[0]
        rows = max(16, _WORLD_BYTES // (8 * 3 * (2 * m + 2)))
        rw = np.empty((rows, 2 * m + 2, 3))
        rw[:, :m] = self.obstacles.starts
        rw[:, m : 2 * m] = 0.0
        # no target: its position NaN, its velocity zero
        rw[:, 2 * m] = self.target.starts[0] if self.target is not None else np.nan
        rw[:, 2 * m + 1] = 0.0
        self._world_of = self.obstacles
        self._world_rw = rw
        self._world_ro = rw.view()
        self._world_ro.setflags(write=False)
        self._world_used = 0

    def step(self) -> Tick:
        """One control tick followed by ``substeps`` physics steps (a batch of one world)."""
        self._one().step()
        assert self.last is not None
        return self.last

    def _one(self) -> Batch:
        """This world as a batch of one: the loop :meth:`step` and :meth:`run` fly."""
        if self._batch is None:
            from mjswarm.sim.batch import Batch  # the loop's module builds on this one

            self._batch = Batch([self], reset=False)
        return self._batch

    # A tick in three parts, so that the loop (:mod:`mjswarm.sim.batch`) runs the controller
    # and the mixer of all its worlds in one call between the other two.
    def begin_tick(self) -> tuple[DroneState, WorldState, Reference]:
        """The tick up to the controller: the state flown on, the world, the reference."""
        state, truth, world = self.observe_tick()
        return state, world, self.plan_tick(state, truth, world)

    def observe_tick(self) -> tuple[DroneState, DroneState, WorldState]:
        """The tick's start: the state flown on, the true state, the world."""
        timed, lap = self._timed, self._stopwatch.lap
        if timed:
            lap(None)
        truth = self.drone_state()
        # with sensors on, the planner and the controller fly on the estimate; the safety
        # filter pairs the exact distances with the true velocity, like everything else
        state = truth if self.onboard is None else self.onboard.estimate()
        if timed:
            lap("state view")
        world = self._world  # measured at the last tick's end (the same instant)
        if world is None or world.time != self.data.time:
            world = self.world_state()
        if timed:
            lap("world")
        return state, truth, world

    def plan_tick(self, state: DroneState, truth: DroneState, world: WorldState) -> Reference:
        """The planner's reference for this tick (and the safety filter's constraints)."""
        timed = self._timed
        if timed:
            self._stopwatch.lap(None)
        ref = self.planner.plan(state, world)
        if self.safety is not None:  # constraints the controller meets after its loop
            ref = self.safety.apply(ref, truth, world)
        if timed:
            self._stopwatch.lap("planner")
        return ref

    def drop_crashed(self, speed: np.ndarray, applied: np.ndarray) -> None:
        """With ``crash.on_crash: drop``, stop a crashed drone's rotors (in place); and those
        of a drone the planner says fell (``motors_off``: a ``network`` fail that falls)."""
        if self._drop and self.crash.crashed.any():
            # dropped out: rotors stopped for the rest of the run
            speed[self.crash.crashed] = 0.0
            applied[self.crash.crashed] = 0.0
        off = getattr(self.planner, "motors_off", None)
        if off is not None:
            speed[off] = 0.0
            applied[off] = 0.0

    def finish_tick(
        self,
        state: DroneState,
        world: WorldState,
        ref: Reference,
        speed: np.ndarray,
        applied: np.ndarray,
    ) -> Tick:
        """The tick after the mixer: the rotors' ``speed`` and ``applied`` wrench flown."""
        self.rotor_speed = speed
        self._applied = applied
        if self.crash.touched:  # the last tick's touches forgotten
            self.crash.start_tick()
        self._physics()
        if self.onboard is not None:
            self.onboard.flush()  # the tick's IMU samples and fixes, in order
        self._end_tick()
        if self._timed:
            self._stopwatch.lap("actuation + physics")
        self.tick_count += 1
        self.version += 1
        tick = Tick(state=state, world=world, reference=ref, wrench=applied, rotor_speed=speed)
        self.last = tick
        return tick

    def _physics(self) -> None:
        """``substeps`` physics steps under the held rotor speeds.

        The body-frame torques (rotors' own, plus the gyroscopic ``-omega x h``
        with ``h = -J_tp Omega e_z``) go into the free joints' rotational dofs, which
        MuJoCo expresses in the body frame, so they turn with the body by themselves.
        The thrust is along the body's z axis in the world frame: each substep is split
        into ``mj_step1`` (kinematics at the current pose) and ``mj_step2``, and the
        thrust is written in between from the fresh rotation matrices (Euler
        integrator).

        Without rotor dynamics the rotors' wrench is the mixer's applied one, the
        gyroscopic term taken at the tick's angular velocity, all held for the tick. With
        them (:class:`~mjswarm.vehicle.motors.Motors`) each substep applies the rotors'
        actual speeds at its start (thrust, torques, the gyroscopic term at the current
        angular velocity), then the motors advance one step towards the held command.

        The substeps run in compiled calls (:mod:`mjswarm.kernels.substeps`), each
        returning after a substep that left contacts, which the crash monitor records,
        the aerodynamics (``physics.aero``) inside them, its turbulence's noise for the
        tick drawn before the first call; with Python forces, sensors or several
        airframes the same parts run one substep at a time with Python between them. A
        MuJoCo error raises :class:`MujocoError`.

        Raises:
            MujocoError: MuJoCo failed inside a step (``mju_error``), with its message.
        """
        m, d = self.model, self.data
        motors = self.motors
        step = self._obstacle_step
        moving = step is not None
        ids = self._obstacle_mocap if moving else self._no_ids
        if step is None:
            step = self._no_step
        mocap = d.mocap_pos
        command = self.rotor_speed
        crash = self.crash
        air = self._air
        if self._compiled:
            # the common case: the substeps in compiled calls, back in Python only to
            # record a substep's contacts (mjswarm.kernels.substeps), the aerodynamics
            # in them (the turbulence's noise of the tick drawn here)
            on = motors is not None
            speed = motors.speed if motors is not None else command
            left, first = self.substeps, True
            if air is None:
                air_args, noise = self._still_air, self._no_noise
            else:
                air_args, noise = air.kernel_args(), self._air_noise
                air.draw(noise)
            while left:
                done = substeps_in_air(
                    *self._addresses, left, first, self._ncon, mocap, ids, step, self._qfrc,
                    self._xmat, self._qvel, command, self._applied, speed, self._spin,
                    self._alloc_t, self._rotor_params, on, self._thrust, self._error_text,
                    air is not None, d.time, self._qpos, self._base_torque, *air_args[:5],
                    noise[self.substeps - left :], *air_args[6:],
                )  # fmt: skip
                if done < 0:
                    text = error_text(self._error_text)
                    raise MujocoError(f"MuJoCo failed at t = {d.time:.4f} s: {text}")
                left -= done
                first = False
                if d.ncon:
                    crash.contacts(d.contact.geom[: d.ncon])
            return
        # Python within a substep (forces, sensors, several airframes): the same parts,
        # one substep at a time
        qfrc, xmat = self._qfrc, self._xmat
        onboard, vel_before = self.onboard, self._vel_before
        forces = bool(self.forces)
        sub = self._substep
        rot, pos, quat, vel, omega = sub.rot, sub.pos, sub.quat, sub.vel, sub.omega
        # the held rotors' thrust (with rotor dynamics: each substep's, from the motors)
        thrust = self._thrust
        if motors is None:
            thrust = self._rotor_wrench(command, self._applied)
        try:
            for _ in range(self.substeps):
                advance(mocap, ids, step)
                mujoco.mj_step1(m, d)
                if motors is not None:
                    thrust = self._rotor_wrench(motors.speed, None)
                thrust_along_z(qfrc, xmat, thrust)
                if forces:
                    self._apply_forces()
                if onboard is not None:
                    np.copyto(vel_before, vel)
                mujoco.mj_step2(m, d)
                if onboard is not None:
                    onboard.after_step(rot, vel_before, pos, quat, vel, omega)
                if motors is not None:
                    motors.step(command)
                if d.ncon:
                    crash.contacts(d.contact.geom[: d.ncon])
        except mujoco.FatalError as exc:
            raise MujocoError(f"MuJoCo failed at t = {d.time:.4f} s: {exc}") from None

    def _rotor_wrench(self, speed: np.ndarray, wrench: np.ndarray | None) -> np.ndarray:
        """Write the rotors' body torques at ``speed`` into ``qfrc_applied``; their thrust.

        Args:
            speed: ``(N, 4)`` the rotors' speeds [rad/s].
            wrench: ``(N, 4)`` collective thrust [N] and body torques [N m] they make (the
                mixer's applied wrench), or None: computed from ``speed``.

        Returns:
            ``(N,)`` the collective thrust [N], to multiply the body z axes with.
        """
        qf, omega = self._qfrc, self._qvel[:, 3:6]
        fleet = self.fleet
        if fleet is not None:  # several airframes: each group's allocation and inertia
            u, jt = fleet.rotor_wrench(speed)
            if wrench is not None:
                u = wrench
            qf[:, 3] = u[:, 1] + jt * omega[:, 1]
            qf[:, 4] = u[:, 2] - jt * omega[:, 0]
            qf[:, 5] = u[:, 3]
            thrust = u[:, 0]
        else:
            rotor_wrench(
                speed, self._spin, self._rotor_params[INERTIA], self._alloc_t,
                speed if wrench is None else wrench, wrench is not None, self._qvel, qf,
                self._thrust,
            )  # fmt: skip
            thrust = self._thrust
        if self.forces:
            self._held_speed[:] = speed
            self._base_torque[:] = qf[:, 3:6]
        return thrust

    def unrecorded(self) -> dict[str, str]:
        """What flies this run that its mission does not say, by part (``controller``,
        ``planner``, ``forces``, ``starts``, ``state``): a recording that names any cannot
        be flown again from its file (:func:`mjswarm.io.record.rerun_scene`)."""
        controller, planner, forces = self._own
        out: dict[str, str] = {}
        for part, mine, name in (
            ("controller", controller, self.mission.controller),
            ("planner", planner, self.mission.planner),
        ):
            given = getattr(self, part)
            if given is not mine:
                out[part] = (
                    f"the {part} (a {type(given).__name__} given in Python, not the "
                    f"mission's {name!r})"
                )
        if forces:
            names = ", ".join(type(f).__name__ for f in forces)
            out["forces"] = f"the forces given in Python ({names})"
        if self._moved:
            out["starts"] = "the starts (moved by reset(starts=...), not the mission's)"
        if self.tick_count:
            out["state"] = f"the state after {self.tick_count} ticks (not the mission's start)"
        return out

    def as_flown(
        self, xml: str, *, from_xml: bool, made: tuple[mujoco.MjModel, Mission] | None = None
    ) -> Flown:
        """The MJCF that flies this run's mission on its model again
        (:func:`mjswarm.scene.flown.as_flown`; ``xml``: the scene's as given).

        ``made``: the model and mission of a :attr:`~mjswarm.scene.builder.Scene.checked`
        scene whose MJCF ``xml`` is: where this simulation flies those very objects, ``xml``
        as it is."""
        if made is not None and made[0] is self.model and made[1] is self.mission:
            return Flown(xml, from_xml)
        return as_flown(self.model, self.mission, xml, from_xml=from_xml)

    def _make_controller(self) -> Controller:
        """The mission's controller; with several airframes, one per airframe group."""
        if self.fleet is None:
            return make_controller(self.mission, self.airframe, self.dt_control)
        parts = [
            (make_controller(self.mission, af, self.dt_control), ix) for af, ix in self.fleet.groups
        ]
        return FleetController(parts, self.n)

    @property
    def rotor_speed_actual(self) -> np.ndarray | None:
        """``(N, 4)`` the rotors' actual speeds now [rad/s] (None without rotor dynamics)."""
        return None if self.motors is None else self.motors.speed

    def _end_tick(self) -> None:
        """Overlaps at the tick's end, tip-overs and spin-outs: mark the crashes now.

        Contacts are seen at every substep, from the pose before its integration; the
        last substep's integration may end in an overlap that only the next tick's
        physics would see. The exact distances at the tick's end (the next tick's world,
        measured now) catch it at the instant it exists, and with contacts off they are
        the only touches there are.
        """
        prox = self.world_state().proximity
        crash = self.crash
        # the common tick in one compiled call: no overlap, no tilt, no spin near its limit
        flags = end_flags(
            prox.pairs.dist,
            self._z_axis[:, 2],
            self._qvel[:, 3:6],
            crash.cos_tilt,
            crash.near_rate2,
        )
        if flags & OVERLAP:  # something overlaps
            surf, pairs = prox.surfaces, prox.drones
            inside = surf.dist < 0.0
            close = pairs.dist < 0.0
            m = self.obstacle_radius.shape[0]
            hit, other = surf.drone[inside], surf.other[inside]
            crash.overlaps(
                obstacle=hit[other < m],
                floor=hit[other >= m],
                drone=np.concatenate([pairs.drone[close], pairs.other[close]]),
            )
        if not (flags or crash.touched):
            return  # nothing touched, tilted or spun: no new crash
        new = crash.end_tick(self.data.time, self._z_axis[:, 2], self._qvel[:, 3:6])
        if new.shape[0]:
            for i in new:
                log.info(
                    "%s crashed at t = %.3f s (%s)",
                    self.names[i],
                    self.crash.crash_time[i],
                    self.crash.crash_reason[i],
                )

    def _apply_forces(self) -> None:
        """Add every registered force to the rotors' wrench of this substep."""
        state = self._substep
        state.time = float(self.data.time)
        torque = self._qfrc[:, 3:6]
        torque[:] = self._base_torque
        for f in self.forces:
            try:
                world_force, body_torque = f(state)
                self._force += world_force
                torque += body_torque
            except (TypeError, ValueError) as exc:
                raise ConfigError(
                    f"force {type(f).__name__} must return a world force and a body torque of "
                    f"shape ({self.n}, 3) each: {' '.join(str(exc).split())}"
                ) from None

    def run(
        self,
        duration: float,
        hooks: Sequence[Hook] = (),
        *,
        stop: Callable[[SimView], bool] | None = None,
    ) -> None:
        """Run ``duration`` seconds of control ticks, calling the hooks.

        The loop is the batch's (:meth:`mjswarm.sim.batch.Batch.run`), over this one
        world; ``stop(view)`` true ends the run after that tick.

        Raises:
            DivergedError: on NaN/inf state or a MuJoCo warning of instability (the
                hooks are closed first, with ``ok`` False).
        """
        from mjswarm.sim.batch import Batch  # the loop's module builds on this one

        batch = Batch([self], reset=False)
        batch.run(
            duration,
            [hooks],
            stop=None if stop is None else (lambda _k, view: stop(view)),
        )
        error = batch.errors[0]
        if error is not None:
            raise error

    def check_diverged(self, t_tick: float) -> None:
        """Raise :class:`DivergedError` if the tick that started at ``t_tick`` diverged."""
        # On a NaN/inf acceleration MuJoCo resets the data (time too) and counts a warning
        # (the warning's record is a live view of the data, taken once).
        bad = self._bad_qacc.number
        # the drones' qpos is finite where its sum of squares is (an operator, no call; a
        # coordinate beyond 1e150 counts as diverged too)
        square = self._qpos_flat @ self._qpos_flat
        if bad or not square < np.inf:
            raise DivergedError(
                f"simulation diverged in the tick starting at t = {t_tick:.3f} s "
                "(NaN, inf or huge acceleration)"
            )


class Stopwatch:
    """Accumulates wall time per stage of the control tick (for benchmarks).

    ``lap(name)`` charges the time since the previous lap to ``name``;
    ``lap(None)`` just restarts the clock.

    Args:
        clock: the clock [s]; wall time by default, ``time.thread_time`` for the CPU
            time of the simulating thread (steadier on a shared machine).
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self.totals: dict[str, float] = {}
        self._clock = clock
        self._last = clock()

    def lap(self, name: str | None) -> None:
        now = self._clock()
        if name is not None:
            self.totals[name] = self.totals.get(name, 0.0) + (now - self._last)
        self._last = now


class _NoStopwatch:
    """The default: laps cost one method call and record nothing."""

    def lap(self, name: str | None) -> None:
        del name


def _shaped(value: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise ConfigError(f"reset: {name} must be finite, of shape {shape}, got {arr.shape}")
    return arr


def _mocap_id(model: mujoco.MjModel, name: str) -> int:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    return int(model.body_mocapid[bid]) if bid >= 0 else -1


@dataclass(frozen=True)
class SceneGeoms:
    """The geoms a drone can meet, found by the scene builder's names.

    Attributes:
        drones: ``(N,)`` each drone's collision geom.
        obstacles: each obstacle's geoms (a shape made of parts has several).
        floor: the floor's geom, or -1.
    """

    drones: tuple[int, ...]
    obstacles: tuple[tuple[int, ...], ...]
    floor: int


def scene_geoms(model: mujoco.MjModel, mission: Mission) -> SceneGeoms:
    """The collision geoms of the drones and obstacles of a built scene, and its floor."""
    geom = mujoco.mjtObj.mjOBJ_GEOM
    drones = []
    for name in mission.drones.names:
        gid = mujoco.mj_name2id(model, geom, f"{name}/collision")
        if gid < 0:
            raise ConfigError(f"scene has no collision geom {name}/collision for drone {name}")
        drones.append(int(gid))
    obstacles = []
    for ob in mission.obstacles:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ob.name)
        start, count = int(model.body_geomadr[bid]), int(model.body_geomnum[bid])
        obstacles.append(tuple(range(start, start + count)))
    floor = int(mujoco.mj_name2id(model, geom, "floor"))
    return SceneGeoms(drones=tuple(drones), obstacles=tuple(obstacles), floor=floor)


def make_controller(mission: Mission, airframe: Airframe, dt: float) -> Controller:
    """The controller a mission asks for (``controller.type``, from the registry).

    A controller whose settings have a ``max_speed`` left at ``None`` gets the
    mission's speed limit, ``apf.max_speed`` (the limit on every reference).
    """
    kind = CONTROLLERS.get(mission.controller)
    return kind.build(airframe, controller_settings(mission, airframe), dt)


def controller_settings(mission: Mission, airframe: Airframe) -> object:
    """The settings the mission's controller is built with (see :func:`make_controller`)."""
    kind = CONTROLLERS.get(mission.controller)
    raw = mission.controller_settings.get(mission.controller)
    settings = kind.settings_from(raw, f"controller.{mission.controller}")
    if getattr(settings, "max_speed", 0.0) is None:  # a settings dataclass with the field
        settings = dataclasses.replace(settings, max_speed=mission.apf_settings.max_speed)
    if hasattr(settings, "for_physics"):  # settings that follow the physics flown (MPC)
        settings = settings.for_physics(mission.physics, airframe)
    if getattr(settings, "tilt_heading", "") is None:  # the MPC: see MPCSettings.tilt_heading
        filtered = mission.safety.active(mission.planner)
        settings = dataclasses.replace(
            settings, tilt_heading="measured" if filtered else "reference"
        )
    return settings


def make_planner(mission: Mission, airframe: Airframe, dt: float) -> Planner:
    """The planner a mission asks for (``planner.type``, from the registry)."""
    return PLANNERS.get(mission.planner).build(mission, airframe, dt)


def make_forces(mission: Mission) -> tuple[Force, ...]:
    """The forces a mission lists under ``physics.forces`` (instances, not yet reset)."""
    return tuple(dataclasses.replace(f) for f in mission.forces)
