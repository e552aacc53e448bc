"""The multi-agent environment: a PettingZoo ``ParallelEnv``, one agent per policy drone.

``mjswarm.envs.parallel_env(scene, **options)`` makes one (options: those of
:class:`~mjswarm.envs.core.SwarmCore`). Agents are named by the drones' MJCF prefixes
(``drone0``, ...). Each agent's observation is its own row of
:func:`mjswarm.envs.observe.observe` (float32), its action a vector in ``[-1, 1]`` of its
action mode. A crashed or strayed drone is terminated (its rotors stop) and leaves
``agents``; at the time limit every agent is truncated. ``state()`` is the whole scene
(:meth:`SwarmCore.state`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mjswarm.envs.core import SwarmCore

__all__ = ["SwarmParallelEnv", "parallel_env"]


class SwarmParallelEnv(ParallelEnv):  # type: ignore[misc]
    """PettingZoo parallel environment over any scene (see the module docstring).

    Args:
        scene: a path to a scene ``.xml`` or mission ``.yaml``, a shipped mission's name
            (``"hexagon_dynamic"``), a Scene or a Mission.
        **options: :class:`~mjswarm.envs.core.SwarmCore`'s keyword arguments.
    """

    metadata = {"name": "mjswarm_swarm_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, scene: Any, **options: Any) -> None:
        self.core = SwarmCore(scene, **options)
        names = self.core.mission.drones.names
        self.possible_agents = [names[i] for i in self.core.policy]
        self.agents: list[str] = []
        self._row = {a: k for k, a in enumerate(self.possible_agents)}
        obs = spaces.Box(-np.inf, np.inf, (self.core.obs_size,), np.float32)
        act = spaces.Box(-1.0, 1.0, (self.core.action_size,), np.float32)
        self.observation_spaces = {a: obs for a in self.possible_agents}
        self.action_spaces = {a: act for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, (self.core.state_size,), np.float32)
        self._rng = np.random.default_rng()
        self.render_mode = None

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        del options
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        obs = self.core.reset(self._rng, seed=seed)
        self.agents = list(self.possible_agents)
        rows = obs.astype(np.float32)
        return {a: rows[k] for k, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        core = self.core
        held = core.controller.action.copy()
        for a in self.agents:
            if a in actions:
                held[self._row[a]] = actions[a]
        obs, reward, terminated, truncated = core.step(held)
        rows = obs.astype(np.float32)
        live = self.agents
        out_obs = {a: rows[self._row[a]] for a in live}
        rewards = {a: float(reward[self._row[a]]) for a in live}
        terms = {a: bool(terminated[self._row[a]]) for a in live}
        truncs = {a: bool(truncated) and not terms[a] for a in live}
        crash = core.sim.crash
        infos: dict[str, dict[str, Any]] = {}
        for a in live:
            i = core.policy[self._row[a]]
            infos[a] = {"crash_reason": str(crash.crash_reason[i]), "time": core.sim.time}
        self.agents = [a for a in live if not (terms[a] or truncs[a])]
        return out_obs, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        return self.core.state().astype(np.float32)

    def render(self) -> None:
        """Nothing is drawn here: record the episode (``record=True``) and use
        ``mjswarm replay``."""
        return None

    def close(self) -> None:
        self.core.close()


def parallel_env(scene: Any, **options: Any) -> SwarmParallelEnv:
    """A :class:`SwarmParallelEnv` over ``scene`` (a path, a Scene or a Mission)."""
    return SwarmParallelEnv(scene, **options)
