"""Tasks as data: what a drone is asked to do, how it is rewarded and when it is done.

A :class:`Task` is a frozen dataclass: its ``kind`` says where each drone's goal is,
its numbers say how starts are randomised at each reset and how the reward is weighed.
The four presets in :data:`TASKS` (``hover``, ``goal``, ``formation``, ``clutter``)
differ only in these numbers; ``Task(kind="hover", w_vel=0.0)`` or
``dataclasses.replace(TASKS["hover"], episode_s=5.0)`` make variants.

Goals (world frame, per drone, at every step):

- ``hover``: the drone's start as written in the mission (the randomised start is
  elsewhere: the drone must come back).
- ``goal``: the mission start moved by a random offset of up to ``goal_spread`` [m]
  (drawn at each reset).
- ``formation``: the drone's slot, ``p_leader + R_z(yaw_leader) offset_i`` with the
  mission's formation offsets, moving with the leader (goal velocity: the leader's);
  the leader's own goal is the mission's target (its start when there is none).
- ``clutter``: the mission's expected end position of the drone
  (``formation.expected_final``), else the target plus the drone's offset, reached
  through the obstacles.

Reward of drone ``i`` for one environment step (``d`` its distance to its goal [m],
``dv`` its velocity error [m/s], ``omega`` its body rate [rad/s], ``s`` its exact
clearance to the nearest obstacle surface or the floor [m]):

    r = max(0, w_alive - w_pos d - w_vel |dv| - w_rate |omega| - w_clear max(0, margin - s))
        + w_progress (d_before - d) - w_crash [crashed or lost in this step]

so a flying drone never earns less than 0 and ending an episode early never pays.

Terminations and truncations: a drone that crashes (the simulator's crash monitor:
touching an obstacle, a drone or the floor, tipping past ``crash.max_tilt_deg``, spinning
past ``crash.max_rate``) or that strays more than ``max_goal_distance`` from its goal is
*terminated*; every drone is *truncated* when ``episode_s`` of simulated time have passed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mjswarm.errors import ConfigError
from mjswarm.settings import check_number, settings_from_mapping

__all__ = ["TASK_KINDS", "TASKS", "Task", "task_from"]

#: where the goals are (see the module docstring)
TASK_KINDS = ("hover", "goal", "formation", "clutter")


@dataclass(frozen=True, kw_only=True)
class Task:
    """One task: goals, randomisation of the starts, reward weights, episode end.

    Attributes:
        kind: one of :data:`TASK_KINDS`.
        episode_s: simulated time after which the episode is truncated [s] (> 0).
        start_spread: each drone's start moves by a uniform random offset in a ball of
            this radius at every reset [m] (>= 0).
        yaw_spread_deg: each start heading turns by up to this, uniformly [deg] (>= 0).
        obstacle_spread: each obstacle's start moves horizontally by up to this [m] (>= 0).
        goal_spread: ``goal`` tasks: the goal lies up to this from the start [m] (>= 0).
        max_goal_distance: a drone farther than this from its goal is terminated [m]
            (> 0; ``inf``: never).
        w_alive: reward per step for flying [1] (>= 0).
        w_pos: weight of the goal distance [1/m] (>= 0).
        w_vel: weight of the velocity error [s/m] (>= 0).
        w_rate: weight of the body rate [s/rad] (>= 0).
        w_clear: weight of the clearance shortfall below ``margin`` [1/m] (>= 0).
        margin: clearance below which the shortfall counts [m] (>= 0).
        w_progress: weight of the step's progress towards the goal [1/m] (>= 0).
        w_crash: penalty once, in the step a drone crashes or strays [1] (>= 0).
    """

    kind: str
    episode_s: float = 10.0
    start_spread: float = 0.5
    yaw_spread_deg: float = 0.0
    obstacle_spread: float = 0.0
    goal_spread: float = 0.0
    max_goal_distance: float = math.inf
    w_alive: float = 1.0
    w_pos: float = 0.5
    w_vel: float = 0.05
    w_rate: float = 0.02
    w_clear: float = 0.0
    margin: float = 0.5
    w_progress: float = 0.0
    w_crash: float = 10.0

    def __post_init__(self) -> None:
        if self.kind not in TASK_KINDS:
            raise ConfigError(
                f"task kind: unknown value {self.kind!r}; valid: {', '.join(TASK_KINDS)}"
            )
        check_number(self.episode_s, "episode_s", positive=True)
        for f in dataclasses.fields(self):
            if f.name in ("kind", "episode_s"):
                continue
            value = getattr(self, f.name)
            if f.name == "max_goal_distance":
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ConfigError(f"max_goal_distance: expected a number, got {value!r}")
                if not (value > 0):  # NaN fails too
                    raise ConfigError(f"max_goal_distance: must be > 0, got {value}")
                continue
            check_number(value, f.name, minimum=0.0)


#: the presets, by name
TASKS: Mapping[str, Task] = {
    "hover": Task(
        kind="hover",
        episode_s=5.0,
        start_spread=0.5,
        max_goal_distance=3.0,
        w_alive=1.0,
        w_pos=0.5,
        w_vel=0.05,
        w_rate=0.02,
    ),
    "goal": Task(kind="goal", episode_s=10.0, goal_spread=2.0, max_goal_distance=6.0),
    "formation": Task(kind="formation", episode_s=20.0, start_spread=0.3, w_pos=0.25, w_clear=1.0),
    "clutter": Task(
        kind="clutter",
        episode_s=60.0,
        start_spread=0.5,
        obstacle_spread=1.0,
        w_pos=0.0,
        w_vel=0.0,
        w_clear=2.0,
        w_progress=1.0,
    ),
}


def task_from(value: Any) -> Task:
    """A task from a preset's name, a :class:`Task` or a mapping with ``kind`` (checked)."""
    if isinstance(value, Task):
        return value
    if isinstance(value, str):
        got = TASKS.get(value)
        if got is None:
            raise ConfigError(f"task: unknown name {value!r}; valid: {', '.join(TASKS)}")
        return got
    if isinstance(value, Mapping):
        data = dict(value)
        kind = data.get("kind")
        if isinstance(kind, str) and kind in TASKS:
            base = dataclasses.asdict(TASKS[kind])
            base.update(data)
            data = base
        return settings_from_mapping(Task, data, "task")
    raise ConfigError(f"task: expected a name, a Task or a mapping, got {type(value).__name__}")
