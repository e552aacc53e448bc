"""Settings of the shipped planners that have their own (``planner.NAME`` in a mission).

Kept apart from the planners so that reading a mission imports no planner code.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from mjswarm.errors import ConfigError
from mjswarm.settings import check_number

__all__ = ["GuidedSettings"]


@dataclass(frozen=True, kw_only=True)
class GuidedSettings:
    """The guided planner: a global guide, a formation that adapts, deadlock handling.

    Attributes:
        resolution: cell size of the guide's grid [m] (the way with room to spare).
        clearance: distance [m] the guide keeps from every surface beyond the drone's
            collision radius (the grid's inflation is their sum).
        passage_resolution: cell size [m] of the passage grid, on which the guide looks
            for the way when its own grid has none (a gap narrower than ``2 (radius +
            clearance) + resolution``, 2.2 m for the paper airframe), and the followers
            for their ways out of pockets. Its inflation is the drone's collision radius
            plus the safety filter's obstacle margin (what the filter lets a drone fly),
            so every gap at least ``2 (radius + margin) + passage_resolution`` wide is
            free on it. None: half the filter's margin (0.15 m; every gap of 1.45 m for
            the paper airframe, whose narrowest is 1.3 m), scaled with the airframe as
            the margin is; without the filter, ``resolution``.
        replan_hz: how often the guide re-plans [Hz] while obstacles move, the goal
            moves, or the leader makes no progress (a static world is planned once).
        lookahead: the leader's reference is drawn to the point this far [m] along the
            guide's path beyond the point nearest it.
        corridor: clearance [m] below which a step of the guide costs more, so that paths
            keep to the middle of narrow ways.
        corridor_weight: how much more (a step at zero clearance costs ``1 +
            corridor_weight`` times its length).
        moving_horizon: a moving obstacle blocks the cells it could reach in this time [s].
        crop: the guide's grid covers the drones' starts and the goal with this margin
            [m] plus the formation's extent, within the arena.
        min_scale: the formation shrinks down to this fraction of its size where the slots
            do not fit; below it the followers file in a line behind the leader.
        file_spacing: distance [m] between drones filing along the leader's track.
        grow_rate: how fast [1/s] a shrunken formation grows back in the open.
        stuck_time: a drone far from its goal that gets no closer by ``stuck_progress``
            in this time [s] is stuck (a deadlock), and side-steps. Shorter than the 3 s
            after which a run's verdict calls a drone stuck (slower than 0.1 m/s, over
            2 m from its goal; ``mjswarm.io.metrics.STUCK_TIME``): a stall is broken
            before the run is judged stuck.
        stuck_progress: see ``stuck_time`` [m].
        side_step: how far [m] a stuck drone's goal is moved to its right, for
            ``stuck_time`` seconds (every drone turns the same way: crossings unlock).
        obstacle_field: whether the paper's obstacle repulsion (``apf``) also acts on
            the references. Off by default: the guide keeps the way and the safety
            filter the distance; the field's repulsion balances across a narrow gap and
            holds a formation in front of it. The drones repel each other either way.
    """

    resolution: float = 0.5
    clearance: float = 0.5
    passage_resolution: float | None = None
    replan_hz: float = 2.0
    lookahead: float = 3.0
    corridor: float = 2.0
    corridor_weight: float = 2.0
    moving_horizon: float = 1.0
    crop: float = 15.0
    min_scale: float = 0.5
    file_spacing: float = 1.6
    grow_rate: float = 0.25
    stuck_time: float = 2.0
    stuck_progress: float = 0.3
    side_step: float = 1.5
    obstacle_field: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.obstacle_field, bool):
            raise ConfigError(
                "planner.guided.obstacle_field: expected true or false, "
                f"got {self.obstacle_field!r}"
            )
        positive = {"resolution", "passage_resolution", "replan_hz", "lookahead", "corridor",
                    "file_spacing", "grow_rate", "stuck_time", "min_scale"}  # fmt: skip
        for f in fields(self):
            if f.name == "obstacle_field" or (
                f.name == "passage_resolution" and self.passage_resolution is None
            ):
                continue
            value = check_number(
                getattr(self, f.name), f"planner.guided.{f.name}", minimum=0.0,
                positive=f.name in positive,
            )  # fmt: skip
            object.__setattr__(self, f.name, value)
        if self.min_scale > 1.0:
            raise ConfigError(f"planner.guided.min_scale: must be <= 1, got {self.min_scale:g}")
