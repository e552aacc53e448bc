"""The single-agent environment: a Gymnasium ``Env`` for one drone or a whole swarm.

The policy's drones (``policy_drones``, default all) are flown as one centralised agent:
the observation is their observation rows side by side (float32), the action their
actions side by side, the reward the mean of their rewards. The episode terminates when
any of them crashes or strays, and is truncated at the task's ``episode_s``. Drones not
in ``policy_drones`` are flown by the mission's controller and planner.

Registered ids (on ``import mjswarm.envs``):

- ``mjswarm/Hover-v0``: one drone, hovering at 2 m from a start up to 0.5 m away
  (:func:`hover_scene`), rotor-speed actions; options as for :class:`SwarmEnv`.
- ``mjswarm/Formation-v0``: ``gymnasium.make("mjswarm/Formation-v0", scene=PATH)``: the
  leader flies the mission (its controller and planner), the followers are the policy
  and keep their slots about it.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from mjswarm.envs.core import SwarmCore, as_scene
from mjswarm.errors import ConfigError
from mjswarm.scene.builder import Scene, build_scene
from mjswarm.scene.mission import mission_from_dict

__all__ = ["SwarmEnv", "formation_env", "hover_env", "hover_scene", "register_envs"]

#: where the hover drone is asked to stay [m]
HOVER_POINT = (0.0, 0.0, 2.0)


def hover_scene() -> Scene:
    """One drone at :data:`HOVER_POINT` in an empty 10 m x 10 m x 6 m arena, 100 Hz control."""
    mission = mission_from_dict(
        {
            "name": "hover",
            "description": "One drone holding a point (mjswarm/Hover-v0)",
            "seed": 0,
            "timing": {"duration": 5.0, "dt_physics": 0.002, "control_hz": 100},
            "arena": {"lower": [-5, -5, 0], "upper": [5, 5, 6]},
            "drones": {"start": [list(HOVER_POINT)]},
            "formation": {"offsets": [[0, 0, 0]]},
            "leader": {"path": "hover"},
            "controller": {"type": "mpc"},
            "apf": {"field": "off"},
        },
        origin="mjswarm/Hover-v0",
    )
    return build_scene(mission, source="<mjswarm/Hover-v0>")


class SwarmEnv(gymnasium.Env):  # type: ignore[misc]
    """Gymnasium environment over any scene (see the module docstring).

    Args:
        scene: a path to a scene ``.xml`` or mission ``.yaml``, a shipped mission's name
            (``"hexagon_dynamic"``), a Scene or a Mission.
        **options: :class:`~mjswarm.envs.core.SwarmCore`'s keyword arguments.
    """

    metadata = {"render_modes": []}

    def __init__(self, scene: Any, **options: Any) -> None:
        self.core = SwarmCore(scene, **options)
        p = self.core.policy.size
        self.observation_space = spaces.Box(-np.inf, np.inf, (p * self.core.obs_size,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (p * self.core.action_size,), np.float32)
        self._shape = (p, self.core.action_size)
        self.render_mode = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        del options
        obs = self.core.reset(self.np_random, seed=seed)
        return obs.astype(np.float32).ravel(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        core = self.core
        a = np.asarray(action, dtype=np.float64).reshape(self._shape)
        obs, reward, terminated, truncated = core.step(a)
        policy = core.policy
        info = {
            "crashed": core.sim.crash.crashed[policy],  # a gather: a copy
            "time": core.sim.time,
        }
        return (
            obs.astype(np.float32).ravel(),
            float(reward.sum()) / reward.size,  # the mean, as np.mean sums and divides
            bool(core.done[policy].any()),
            bool(truncated),
            info,
        )

    def state(self) -> np.ndarray:
        """The whole scene as one vector (:meth:`SwarmCore.state`)."""
        return self.core.state()

    def close(self) -> None:
        self.core.close()


def hover_env(**options: Any) -> SwarmEnv:
    """``mjswarm/Hover-v0``: one drone, the ``hover`` task, rotor-speed actions by default."""
    if "scene" in options:
        raise ConfigError("mjswarm/Hover-v0 flies its own scene; use Formation-v0 for yours")
    options.setdefault("task", "hover")
    env = SwarmEnv(hover_scene(), **options)
    env.core.env_id = "mjswarm/Hover-v0"
    return env


def formation_env(scene: Any = None, **options: Any) -> SwarmEnv:
    """``mjswarm/Formation-v0``: the followers of ``scene`` keep their slots about the leader."""
    if scene is None:
        raise ConfigError(
            "mjswarm/Formation-v0 needs scene=: a scene .xml, a mission .yaml, a shipped name, "
            "a Scene or a Mission"
        )
    scene = as_scene(scene, options.pop("overrides", None))
    options.setdefault("task", "formation")
    if "policy_drones" not in options:
        lead = scene.mission.drones.leader
        followers = [i for i in range(scene.n) if i != lead]
        options["policy_drones"] = followers or None
    env = SwarmEnv(scene, **options)
    env.core.env_id = "mjswarm/Formation-v0"
    return env


def register_envs() -> None:
    """Register ``mjswarm/Hover-v0`` and ``mjswarm/Formation-v0`` (once)."""
    registry = gymnasium.envs.registration.registry
    if "mjswarm/Hover-v0" not in registry:
        gymnasium.register(
            id="mjswarm/Hover-v0",
            entry_point="mjswarm.envs.single:hover_env",
            vector_entry_point="mjswarm.envs.vector:hover_vector_env",
        )
    if "mjswarm/Formation-v0" not in registry:
        gymnasium.register(
            id="mjswarm/Formation-v0",
            entry_point="mjswarm.envs.single:formation_env",
            vector_entry_point="mjswarm.envs.vector:formation_vector_env",
        )
