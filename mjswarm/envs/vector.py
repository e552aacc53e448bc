"""The vector environment: K worlds of one environment stepped as one batch.

:class:`SwarmVectorEnv` is a :class:`gymnasium.vector.VectorEnv` over K
:class:`~mjswarm.envs.single.SwarmEnv` worlds of one scene and options. Each control tick
runs the worlds through one :class:`mjswarm.sim.batch.Batch` step: the world stages (state,
world, planner, physics, crash checks) world by world, and one
:class:`~mjswarm.envs.actions.PolicyController` (with the mission's controller behind it)
and one mixer over all K x N drones. Each world gives the observations, rewards and flags
that the same environment seeded alike gives alone, bit for bit (:mod:`tests.test_envs`).

Autoreset is Gymnasium's next-step mode: the step after a world's episode ends resets that
world (its action is ignored) and returns its first observation, reward 0 and both flags
False. ``reset(seed=s)`` seeds world ``k`` with ``s + k`` (a list gives one seed a world),
as :class:`gymnasium.vector.SyncVectorEnv` does.

A reset restarts the world's model (:meth:`~mjswarm.envs.core.SwarmCore.reset`) and its
own controller, whose memory rows are then copied into the batch controller's rows of
that world (:func:`copy_rows`): the batch flies on as if that world had been reset alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from mjswarm.envs.actions import PolicyController
from mjswarm.envs.single import SwarmEnv
from mjswarm.errors import ConfigError
from mjswarm.sim.batch import Batch
from mjswarm.sim.simulation import make_controller

__all__ = [
    "SwarmVectorEnv",
    "copy_rows",
    "formation_vector_env",
    "hover_vector_env",
    "vector_env",
]


class SwarmVectorEnv(gymnasium.vector.VectorEnv):  # type: ignore[misc]
    """K :class:`SwarmEnv` worlds stepped as one batch (see the module docstring).

    Args:
        worlds: the worlds, made alike (one scene, one set of options); each is used
            for its engine (:attr:`SwarmEnv.core`) and its spaces.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, worlds: Sequence[SwarmEnv]) -> None:
        if not worlds:
            raise ConfigError("vector_env: num_envs must be at least 1")
        self.envs = tuple(worlds)
        self.cores = tuple(w.core for w in self.envs)
        first = self.cores[0]
        self.num_envs = len(self.envs)
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        k, n, p = self.num_envs, first.n, first.policy.size
        self._p = p
        solo = first.controller
        others = np.setdiff1d(np.arange(n), first.policy)
        project = None
        if others.size:
            sim = first.sim
            project = make_controller(first.mission, sim.airframe, sim.dt_control)
        #: the crash marks of every world's drones, refreshed before each tick
        self._crashed = np.zeros(k * n, dtype=bool)
        self.controller = PolicyController(
            solo.mode,
            solo.airframe,
            solo.dt,
            n=k * n,
            policy=(np.arange(k)[:, None] * n + first.policy[None]).ravel(),
            project=project,
            crashed=self._crashed,
            max_rate=solo.max_rate,
            max_speed=solo.max_speed,
            max_offset=solo.max_offset,
            mpc=None if solo.mpc is None else solo.mpc.settings,
        )
        for c in (project, self.controller.mpc):
            every = getattr(c, "pos_every", 1)
            if every != 1:
                raise ConfigError(
                    f"vector_env: the MPC's position loop runs every {every} control ticks; "
                    "worlds that reset at different ticks need it every tick"
                )
        self.batch = Batch([c.sim for c in self.cores], self.controller)
        self._ticks = first.ticks_per_action
        self._rngs: list[np.random.Generator | None] = [None] * k
        self._autoreset = np.zeros(k, dtype=bool)
        self._obs = np.zeros((k, p * first.obs_size), dtype=np.float32)
        self._shape = (k * p, solo.size)

    # --------------------------------------------------------------- episode
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Every world restarted; ``(obs (K, P D), infos)``."""
        del options
        k = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * k
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(k)]
        else:
            seeds = list(seed)
            if len(seeds) != k:
                raise ConfigError(f"reset: {len(seeds)} seeds for {k} worlds")
        for i, s in enumerate(seeds):
            self._reset_world(i, s)
        self._autoreset[:] = False
        return self._obs.copy(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Every world one step (those whose episode ended last step: reset instead)."""
        k, p = self.num_envs, self._p
        a = np.asarray(actions, dtype=np.float64).reshape(self._shape)
        ctrl, batch, cores = self.controller, self.batch, self.cores
        ctrl.set_action(a, batch.flown_state())
        held = ctrl.action
        for i, core in enumerate(cores):
            core.controller.action = held[i * p : (i + 1) * p]  # what its observation shows
        again = self._autoreset
        batch.alive[:] = ~again  # a world reset in this step is not flown
        crashed = self._crashed
        marks = [c.sim.crash.crashed for c in cores]  # latched in place by each world
        for _ in range(self._ticks):
            np.concatenate(marks, out=crashed)
            t = [c.sim.time for c in cores]
            batch.step()
            for i, core in enumerate(cores):
                if not again[i]:
                    core.after_tick(t[i])
        batch.alive[:] = True
        rewards = np.zeros(k)
        terms = np.zeros(k, dtype=bool)
        truncs = np.zeros(k, dtype=bool)
        obs = self._obs
        for i, core in enumerate(cores):
            if again[i]:
                self._reset_world(i, None)
                continue
            o, reward, _, truncated = core.end_step()
            obs[i] = o.astype(np.float32).ravel()
            rewards[i] = reward.mean()
            terms[i] = core.done[core.policy].any()
            truncs[i] = truncated
        self._autoreset = terms | truncs
        infos = {
            "crashed": np.stack([c.sim.crash.crashed[c.policy] for c in cores]),
            "_crashed": np.ones(k, dtype=bool),
            "time": np.array([c.sim.time for c in cores]),
            "_time": np.ones(k, dtype=bool),
        }
        return obs.copy(), rewards, terms, truncs, infos

    def close_extras(self, **kwargs: Any) -> None:
        for core in self.cores:
            core.close()

    # ------------------------------------------------------------- internals
    def _reset_world(self, i: int, seed: int | None) -> None:
        """World ``i`` restarted (from ``seed``, else its generator going on)."""
        core = self.cores[i]
        rng = self._rngs[i]
        if seed is not None or rng is None:
            rng, _ = seeding.np_random(seed)
            self._rngs[i] = rng
        obs = core.reset(rng, seed=seed)
        self._obs[i] = obs.astype(np.float32).ravel()
        copy_rows(self.controller, core.controller, i, self.num_envs)


#: a PolicyController's arrays that are not memory (indices, the crash marks it reads)
_NOT_MEMORY = frozenset({"policy", "_crashed"})


def copy_rows(batch: Any, world: Any, k: int, worlds: int) -> None:
    """Copy controller ``world``'s memory (one world's rows) into rows of world ``k`` of
    controller ``batch`` (``worlds`` worlds' rows, world-major), in place.

    A memory array is one whose first axis is the drones' (``batch``'s ``worlds`` times
    ``world``'s, the other axes equal); the controllers inside (the attributes that are
    controllers themselves: a ``compute`` method) are copied the same way.
    """
    for name, value in vars(world).items():
        if name in _NOT_MEMORY:
            continue
        into = getattr(batch, name, None)
        if isinstance(value, np.ndarray):
            if (
                isinstance(into, np.ndarray)
                and value.ndim
                and into.shape == (worlds * value.shape[0], *value.shape[1:])
                and into.flags.writeable
            ):
                m = value.shape[0]
                into[k * m : (k + 1) * m] = value
        elif callable(getattr(value, "compute", None)) and type(into) is type(value):
            copy_rows(into, value, k, worlds)


def vector_env(env_id: str, num_envs: int, **options: Any) -> SwarmVectorEnv:
    """``num_envs`` worlds of a registered environment stepped as one batch.

    ``options`` are those of the environment (``scene=`` for ``mjswarm/Formation-v0``);
    the scene is built once and flown by every world.
    """
    from mjswarm.envs.core import as_scene
    from mjswarm.envs.single import formation_env, hover_env

    makers = {"mjswarm/Hover-v0": hover_env, "mjswarm/Formation-v0": formation_env}
    if env_id not in makers:
        raise ConfigError(f"vector_env: unknown id {env_id!r}; valid: {', '.join(makers)}")
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ConfigError(f"vector_env: num_envs must be a whole number >= 1, got {num_envs!r}")
    if options.get("scene") is not None:
        options["scene"] = as_scene(options["scene"], options.pop("overrides", None))
    make = makers[env_id]
    return SwarmVectorEnv([make(**options) for _ in range(int(num_envs))])


def hover_vector_env(num_envs: int, **options: Any) -> SwarmVectorEnv:
    """``gymnasium.make_vec("mjswarm/Hover-v0", K, vectorization_mode="vector_entry_point")``."""
    return vector_env("mjswarm/Hover-v0", num_envs, **options)


def formation_vector_env(num_envs: int, **options: Any) -> SwarmVectorEnv:
    """``gymnasium.make_vec("mjswarm/Formation-v0", K, vectorization_mode="vector_entry_point",
    scene=...)``."""
    return vector_env("mjswarm/Formation-v0", num_envs, **options)
