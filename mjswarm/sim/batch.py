"""The run loop: worlds stepped together, their controllers and mixers in one call.

This is the simulator's only run loop: :meth:`Simulation.run
<mjswarm.sim.simulation.Simulation.run>` and :meth:`~mjswarm.sim.simulation.Simulation.step`
fly their world as a batch of one, which flies the world's own controller and mixer
(several airframes included). The substep loop is the world's own
(:meth:`~mjswarm.sim.simulation.Simulation.finish_tick`), the same in both.

A :class:`Batch` of several worlds holds K :class:`~mjswarm.sim.simulation.Simulation`
objects of one shape (the same number of drones, one airframe, the same controller
settings and control period): seeds of one scene, perturbations of it, or different
worlds flown by the same swarm. Each control tick runs, world by world, what belongs to
a world (its state, its world scripts and exact distances, its physics, crash checks and
hooks), and once for all K x N drones the stages that are the same function of every
drone's row: the controller (:mod:`mjswarm.control`) and the mixer. Where every world
flies the paper planner's one-call tick (no safety filter, one obstacle count), the K
planners are one compiled call too (:class:`~mjswarm.planning.planner.JointTick`, their
memory rows of joint arrays); otherwise each world's planner and safety filter run on
their own. The batch controller keeps the memory of all K x N drones; world ``k`` owns
rows ``k N .. (k + 1) N - 1``.

Each world's run is its single run: the controller's and the mixer's arithmetic acts on
every row alone (the MPC's gain products are row by row), so a world's rows come out
as they would alone; :mod:`tests.test_batch` compares recordings of batched and single
runs. A world that diverges, or whose ``stop`` says so, leaves the batch: its rows go on
being fed its last state and reference (finite numbers, so that no NaN ever reaches the
shared arrays) and their outputs are dropped.

Used by ``mjswarm sweep --batch K`` (:func:`mjswarm.experiments.sweep.sweep`) and from
Python::

    from mjswarm.experiments.runs import prepare
    from mjswarm.sim.batch import Batch

    sims = [Simulation(prepare("scenes/hexagon_dynamic.xml", seed=s)) for s in range(8)]
    batch = Batch(sims)
    batch.run(10.0, hooks=[[Recorder.for_scene(...)] for _ in sims])

What it saves is the per-call cost of the controller, the mixer and the paper planner,
paid once per tick instead of K times (at six drones most of a stage's cost: see
docs/performance.md, "Batched worlds"); the stages left per world, and their data leaving
the caches at many worlds, bound the gain.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from mjswarm.control.base import Controller
from mjswarm.errors import ConfigError
from mjswarm.planning.planner import JointTick
from mjswarm.sim.hooks import Hook, SimView
from mjswarm.sim.simulation import (
    DivergedError,
    Simulation,
    Stopwatch,
    _NoStopwatch,
    controller_settings,
    make_controller,
)
from mjswarm.state import AccelerationConstraints, DroneState, Reference, WorldState
from mjswarm.vehicle.airframe import Airframe
from mjswarm.vehicle.fleet import FleetMixer
from mjswarm.vehicle.mixer import Mixer

__all__ = ["Batch", "batchable"]


def _same_airframe(a: Airframe, b: Airframe) -> bool:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not np.array_equal(np.asarray(x), np.asarray(y)):
                return False
        elif x != y:
            return False
    return True


def _controller_key(sim: Simulation) -> tuple[object, ...]:
    """What a world's controller is made of: two worlds with equal keys fly equal controllers."""
    m = sim.mission
    return (
        m.controller,
        repr(controller_settings(m, sim.airframe)),
        sim.dt_control,
        sim.substeps,
    )


def batchable(sims: Sequence[Simulation]) -> str | None:
    """Why ``sims`` cannot fly as one batch (None: they can)."""
    if not sims:
        return "a batch needs at least one world"
    if len(sims) == 1:  # one world flies its own controller and mixer
        return None
    first = sims[0]
    for k, sim in enumerate(sims):
        if sim.fleet is not None:
            return f"world {k} flies several airframes (drones.airframe): not batched"
        if sim.n != first.n:
            return f"world {k} has {sim.n} drones, world 0 {first.n}"
        if not _same_airframe(sim.airframe, first.airframe):
            return f"world {k} flies another airframe than world 0"
        if _controller_key(sim) != _controller_key(first):
            return f"world {k}'s controller settings or timing differ from world 0's"
    return None


def _stack_states(states: Sequence[DroneState]) -> DroneState:
    return DroneState(
        pos=np.concatenate([s.pos for s in states]),
        quat=np.concatenate([s.quat for s in states]),
        vel=np.concatenate([s.vel for s in states]),
        omega=np.concatenate([s.omega for s in states]),
    )


def _stack_constraints(refs: Sequence[Reference], n: int) -> AccelerationConstraints | None:
    cons = [r.constraints for r in refs]
    if all(c is None for c in cons):
        return None
    width = max(c.bounds.shape[1] for c in cons if c is not None)
    normals = np.zeros((len(refs) * n, width, 3))
    bounds = np.full((len(refs) * n, width), -np.inf)
    limit = np.full(len(refs) * n, np.inf)
    for k, c in enumerate(cons):
        if c is None:
            continue
        rows = slice(k * n, (k + 1) * n)
        kk = c.bounds.shape[1]
        normals[rows, :kk] = c.normals
        bounds[rows, :kk] = c.bounds
        limit[rows] = c.limit
    return AccelerationConstraints(normals=normals, bounds=bounds, limit=limit)


def _stack_refs(refs: Sequence[Reference], n: int) -> Reference:
    return Reference(
        pos=np.concatenate([r.pos for r in refs]),
        vel=np.concatenate([r.vel for r in refs]),
        acc=np.concatenate([r.acc for r in refs]),
        yaw=np.concatenate([np.asarray(r.yaw, dtype=np.float64).reshape(n) for r in refs]),
        yaw_rate=np.concatenate(
            [np.asarray(r.yaw_rate, dtype=np.float64).reshape(n) for r in refs]
        ),
        constraints=_stack_constraints(refs, n),
    )


class Batch:
    """K simulations of one shape, stepped together (see the module docstring).

    The one run loop: :meth:`Simulation.run <mjswarm.sim.simulation.Simulation.run>` and
    :meth:`Simulation.step <mjswarm.sim.simulation.Simulation.step>` fly their world as a
    batch of one. A batch of one world flies that world's own controller, mixer and
    stopwatch (several airframes included); a batch of several, one controller and one
    mixer for all K x N drones.

    Args:
        sims: the worlds, each freshly made or reset (the batch resets its controller
            from their current states).
        controller: the controller of all K x N drones (default: the first world's
            mission's controller, as :func:`~mjswarm.sim.simulation.make_controller`
            builds it; for one world, that world's own).
        reset: reset the controller from the worlds' current states (False: a batch of
            one world goes on with its world's run where it stands).

    Raises:
        ConfigError: the worlds cannot fly as one batch (:func:`batchable` says why).
    """

    def __init__(
        self,
        sims: Sequence[Simulation],
        controller: Controller | None = None,
        *,
        reset: bool = True,
    ) -> None:
        why = batchable(sims)
        if why is not None:
            raise ConfigError(f"batch: {why}")
        self.sims: tuple[Simulation, ...] = tuple(sims)
        first = self.sims[0]
        self.n = first.n
        self.k = len(self.sims)
        self.dt_control = first.dt_control
        #: the world's own controller, mixer and stopwatch fly a batch of one
        self._solo = self.k == 1 and controller is None
        self._controller: Controller | None = None
        self._mixer: Mixer | FleetMixer | None = None
        self._stopwatch: Stopwatch | _NoStopwatch = _NoStopwatch()
        self._timed = False
        if not self._solo:
            self._controller = controller or make_controller(
                first.mission, first.airframe, first.dt_control
            )
            self._mixer = Mixer(first.airframe)
        #: per world: still flying (not stopped, not diverged)
        self.alive = np.ones(self.k, dtype=bool)
        #: per world: the error that ended it (a diverged world), else None
        self.errors: list[BaseException | None] = [None] * self.k
        self._last: list[tuple[DroneState, Reference] | None] = [None] * self.k
        #: the paper planners' tick of every world in one call (None: each world's own)
        self._joint = (
            JointTick.of([sim.planner for sim in self.sims])
            if self.k > 1
            and all(sim.safety is None for sim in self.sims)
            and len({sim.obstacle_radius.shape[0] for sim in self.sims}) == 1
            else None
        )
        if reset:
            self.reset_controller()

    @property
    def controller(self) -> Controller:
        """The controller of every world's drones (a batch of one: its world's, now)."""
        if self._controller is None:
            return self.sims[0].controller
        return self._controller

    @property
    def mixer(self) -> Mixer | FleetMixer:
        """The mixer of every world's drones (a batch of one: its world's)."""
        if self._mixer is None:
            return self.sims[0].mixer
        return self._mixer

    @property
    def stopwatch(self) -> Stopwatch | _NoStopwatch:
        """The shared stages' wall time (``Stopwatch()`` to measure; the worlds' own stages
        are on each world's ``stopwatch``; a batch of one: its world's)."""
        return self.sims[0].stopwatch if self._solo else self._stopwatch

    @stopwatch.setter
    def stopwatch(self, value: Stopwatch | _NoStopwatch) -> None:
        if self._solo:
            self.sims[0].stopwatch = value
        else:
            self._stopwatch = value
            self._timed = not isinstance(value, _NoStopwatch)

    def flown_state(self) -> DroneState:
        """What the controller flies every world's drones on now (the estimate, else the
        truth), world by world: ``(K N, ...)`` rows (a batch of one: its world's)."""
        states = []
        for sim in self.sims:
            est = sim.estimate()
            states.append(sim.drone_state() if est is None else est)
        return states[0] if self.k == 1 else _stack_states(states)

    def reset_controller(self) -> None:
        """Reset the batch controller from every world's current state (what it flies on)."""
        self.controller.reset(self.flown_state())

    Part = tuple[DroneState, WorldState, Reference]

    def _begin(self, k: int) -> Part:
        part = self.sims[k].begin_tick()
        self._last[k] = (part[0], part[2])
        return part

    Seen = tuple[DroneState, DroneState, WorldState]

    def _start(self) -> tuple[list[Part | None], tuple[DroneState, Reference] | None]:
        """Every live world's tick up to the controller (see :meth:`_plan`)."""
        if self._joint is None:
            return [self._begin(k) if self.alive[k] else None for k in range(self.k)], None
        parts: list[Batch.Part | None] = [None] * self.k
        seen = [sim.observe_tick() if self.alive[k] else None for k, sim in enumerate(self.sims)]
        return parts, self._plan(parts, seen)

    def _plan(
        self, parts: list[Part | None], seen: Sequence[Seen | None]
    ) -> tuple[DroneState, Reference] | None:
        """The planners of the worlds ``seen`` (their state flown on, truth and world) into
        ``parts``. Where every world is seen and the batch has a joint tick, one call plans
        them all, and the controller's stacked rows ``(K N, ...)`` are returned (else None)."""
        joint = self._joint
        if joint is not None and all(o is not None for o in seen):
            k, n = self.k, self.n
            states = [o[0] for o in seen if o is not None]
            worlds = [o[2] for o in seen if o is not None]
            state = _stack_states(states)
            if self._timed:
                self._stopwatch.lap(None)
            out, yaws = joint.plan(state.pos.reshape(k, n, 3), state.vel.reshape(k, n, 3), worlds)
            for w in range(k):
                ref = Reference(pos=out[0, w], vel=out[1, w], acc=out[2, w], yaw=yaws[0, w],
                                yaw_rate=yaws[1, w])  # fmt: skip
                parts[w] = (states[w], worlds[w], ref)
                self._last[w] = (states[w], ref)
            if self._timed:
                self._stopwatch.lap("planner")
            rows = k * n
            stacked = Reference(
                pos=out[0].reshape(rows, 3), vel=out[1].reshape(rows, 3),
                acc=out[2].reshape(rows, 3), yaw=yaws[0].reshape(rows),
                yaw_rate=yaws[1].reshape(rows),
            )  # fmt: skip
            return state, stacked
        for w, o in enumerate(seen):
            if o is not None:
                ref = self.sims[w].plan_tick(*o)
                parts[w] = (o[0], o[2], ref)
                self._last[w] = (o[0], ref)
        return None

    def _control(
        self, parts: Sequence[Part | None], stacked: tuple[DroneState, Reference] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The batch's controller and mixer on every world's rows (a left world: its last;
        ``stacked``: every world's rows already stacked, from :meth:`_plan`)."""
        n = self.n
        if stacked is not None:
            state, ref = stacked
        elif self.k == 1 and parts[0] is not None:  # one world: its own rows, unstacked
            state, ref = parts[0][0], parts[0][2]
        else:
            states: list[DroneState] = []
            refs: list[Reference] = []
            for k, sim in enumerate(self.sims):
                part = parts[k]
                if part is not None:
                    st, rf = part[0], part[2]
                else:
                    last = self._last[k]
                    if last is None:  # left before its first tick: hold where it is
                        held = sim.drone_state()
                        last = (held, Reference.hold(held.pos, np.zeros(n)))
                        self._last[k] = last
                    st, rf = last
                states.append(st)
                refs.append(rf)
            state, ref = _stack_states(states), _stack_refs(refs, n)
        if self._controller is None or self._mixer is None:  # one world: its own, now
            one = self.sims[0]
            controller, mixer, timed = one.controller, one.mixer, one._timed
            lap = one._stopwatch.lap
        else:
            controller, mixer = self._controller, self._mixer
            timed, lap = self._timed, self._stopwatch.lap
        if timed:
            lap(None)
        wrench = controller.compute(state, ref)
        if timed:
            lap("controller")
        speed, applied = mixer(wrench)
        if self.k == 1:
            if self.sims[0]._stops_rotors:
                self.sims[0].drop_crashed(speed, applied)
        else:
            for k, sim in enumerate(self.sims):
                if parts[k] is not None and sim._stops_rotors:
                    rows = slice(k * n, (k + 1) * n)
                    sim.drop_crashed(speed[rows], applied[rows])
        controller.applied(applied)
        if timed:
            lap("mixer")
        return speed, applied

    def _finish(self, k: int, part: Part, speed: np.ndarray, applied: np.ndarray) -> None:
        sim = self.sims[k]
        if self.k == 1:  # the mixer's own arrays, as the world's
            sim.finish_tick(*part, speed, applied)
            return
        rows = slice(k * self.n, (k + 1) * self.n)
        if sim._timed:
            sim.stopwatch.lap(None)
        sim.finish_tick(*part, speed[rows].copy(), applied[rows].copy())

    def step(self) -> list[WorldState | None]:
        """One control tick of every live world; the worlds' ticks (None where not flown)."""
        parts, stacked = self._start()
        speed, applied = self._control(parts, stacked)
        for k, part in enumerate(parts):
            if part is not None:
                self._finish(k, part, speed, applied)
        return [None if p is None else p[1] for p in parts]

    def run(
        self,
        duration: float,
        hooks: Sequence[Sequence[Hook]] | None = None,
        *,
        stop: Callable[[int, SimView], bool] | None = None,
    ) -> None:
        """Run every world ``duration`` seconds (or until ``stop(k, view)`` is true for it).

        Args:
            duration: simulated seconds.
            hooks: per world, its hooks (as :meth:`Simulation.run` takes them).
            stop: called after each tick of each live world; true ends that world.

        A world that diverges (:class:`~mjswarm.sim.simulation.DivergedError`) leaves the
        batch with the error in :attr:`errors`; its hooks are closed with ``ok`` False
        and the other worlds fly on. Each world's tick ends (physics, checks, hooks) and
        its next one begins (state, world, planner) back to back, while its data is in
        the cache (where the planners are one joint call: up to the planner); then the
        joint planner and the batch's controller run for all.
        """
        if not np.isfinite(duration) or duration <= 0:
            raise ConfigError(f"duration must be a positive number of seconds, got {duration}")
        per_world: list[Sequence[Hook]] = (
            [() for _ in self.sims] if hooks is None else [tuple(h) for h in hooks]
        )
        if len(per_world) != self.k:
            raise ConfigError(f"batch.run: {len(per_world)} hook lists for {self.k} worlds")
        ticks = int(round(duration / self.dt_control))
        for sim, hs in zip(self.sims, per_world):
            for h in hs:
                h.start(sim.view)
        closed = [False] * self.k

        def close(k: int, ok: bool) -> None:
            if not closed[k]:
                closed[k] = True
                for h in per_world[k]:
                    h.close(self.sims[k].view, ok)

        try:
            parts: list[Batch.Part | None]
            if ticks > 0:
                parts, stacked = self._start()
            else:
                parts, stacked = [None] * self.k, None
            flying = sum(p is not None for p in parts)
            solo = self.k == 1
            joint = self._joint is not None
            seen: list[Batch.Seen | None] = [None] * self.k
            for tick in range(ticks):
                if not flying:
                    break
                speed, applied = self._control(parts, stacked)
                for k, sim in enumerate(self.sims):
                    part = parts[k]
                    if part is None:
                        continue
                    parts[k] = None
                    flying -= 1
                    t_tick = part[1].time
                    if solo:  # the mixer's own arrays, as the world's (see _finish)
                        sim.finish_tick(*part, speed, applied)
                    else:
                        self._finish(k, part, speed, applied)
                    try:
                        sim.check_diverged(t_tick)
                    except DivergedError as exc:
                        self.alive[k] = False
                        self.errors[k] = exc
                        close(k, False)
                        continue
                    view, timed = sim.view, sim._timed
                    if timed:
                        sim.stopwatch.lap(None)
                    for h in per_world[k]:
                        h.after_tick(view)
                    if timed:
                        sim.stopwatch.lap("hooks")
                    if stop is not None and stop(k, view):
                        self.alive[k] = False
                        close(k, True)
                    elif tick + 1 < ticks:
                        flying += 1
                        if joint:  # planned below, with the other worlds
                            seen[k] = sim.observe_tick()
                            continue
                        part = sim.begin_tick()  # what _begin does, without its call
                        self._last[k] = (part[0], part[2])
                        parts[k] = part
                if joint and flying:
                    stacked = self._plan(parts, seen)
                    seen = [None] * self.k
            for k in range(self.k):
                close(k, self.errors[k] is None)
        finally:
            for k in range(self.k):
                close(k, False)
