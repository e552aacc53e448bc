"""Reinforcement learning on mjswarm: Gymnasium and PettingZoo environments.

Needs the ``rl`` extra (``pip install 'mjswarm[rl]'``: Gymnasium and PettingZoo)::

    import gymnasium, mjswarm.envs

    env = mjswarm.envs.parallel_env("scenes/hexagon_dynamic.xml", task="formation")
    hover = gymnasium.make("mjswarm/Hover-v0")
    formation = gymnasium.make("mjswarm/Formation-v0", scene="scenes/square_static.xml")
    many = mjswarm.envs.vector_env("mjswarm/Formation-v0", 8, scene="square_static")

Importing this package registers ``mjswarm/Hover-v0`` and ``mjswarm/Formation-v0``.
Observations, actions, tasks and rewards: ``docs/rl.md``.
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError(
        f"mjswarm.envs needs Gymnasium and PettingZoo ({exc.name} is missing): "
        "pip install 'mjswarm[rl]'"
    ) from None

from mjswarm.envs.actions import ACTION_MODES, PolicyController
from mjswarm.envs.core import EpisodeRerun, SwarmCore, rerun_episode
from mjswarm.envs.observe import obs_layout
from mjswarm.envs.parallel import SwarmParallelEnv, parallel_env
from mjswarm.envs.single import SwarmEnv, formation_env, hover_env, hover_scene, register_envs
from mjswarm.envs.tasks import TASK_KINDS, TASKS, Task, task_from
from mjswarm.envs.vector import SwarmVectorEnv, vector_env

__all__ = [
    "ACTION_MODES",
    "EpisodeRerun",
    "TASKS",
    "TASK_KINDS",
    "PolicyController",
    "SwarmCore",
    "SwarmEnv",
    "SwarmParallelEnv",
    "SwarmVectorEnv",
    "Task",
    "formation_env",
    "hover_env",
    "hover_scene",
    "obs_layout",
    "parallel_env",
    "register_envs",
    "rerun_episode",
    "task_from",
    "vector_env",
]

register_envs()
