"""Settings of the baseline planners (``planner.orca``, ``planner.flocking`` in a mission).

Kept apart from the planners so that reading a mission imports no planner code.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from mjswarm.errors import ConfigError
from mjswarm.settings import check_number

__all__ = ["FlockingSettings", "OrcaSettings"]


def _check(settings: object, *, positive: set[str], integer: set[str]) -> None:
    """Every field of ``settings`` a finite number >= 0 (> 0 in ``positive``), whole in
    ``integer``; stored as float (int in ``integer``). Messages start with the field's name
    (the mission's reader adds ``planner.NAME.``)."""
    for f in fields(settings):  # type: ignore[arg-type]
        value = check_number(
            getattr(settings, f.name), f.name, minimum=0.0,
            positive=f.name in positive,
        )  # fmt: skip
        if f.name in integer:
            if value != int(value):
                raise ConfigError(f"{f.name}: expected a whole number, got {value:g}")
            object.__setattr__(settings, f.name, int(value))
        else:
            object.__setattr__(settings, f.name, value)


@dataclass(frozen=True, kw_only=True)
class OrcaSettings:
    """3-D optimal reciprocal collision avoidance (van den Berg et al., 2011).

    Attributes:
        time_horizon: the drones avoid each other for this long [s] (the velocity
            obstacle's truncation ``tau``).
        obstacle_time_horizon: the drones keep ``obstacle_margin`` from every surface for
            this long [s].
        neighbour_range: the other drones within this distance [m] (centre to centre) are
            avoided.
        max_neighbours: at most this many of them, the nearest.
        max_surfaces: at most this many obstacle and floor surfaces, the nearest, per drone.
        sensing_range: surfaces within this distance [m] of a drone are seen.
        drone_margin: distance [m] kept between two drones beyond their collision radii.
        obstacle_margin: distance [m] kept from every surface.
        slot_gain: the preferred velocity is the goal's velocity plus this gain [1/s] times
            the way to the goal (each follower's goal: its slot about the leader).
    """

    time_horizon: float = 2.0
    obstacle_time_horizon: float = 1.0
    neighbour_range: float = 10.0
    max_neighbours: int = 10
    max_surfaces: int = 8
    sensing_range: float = 5.0
    drone_margin: float = 0.3
    obstacle_margin: float = 0.3
    slot_gain: float = 1.0

    def __post_init__(self) -> None:
        _check(
            self, integer={"max_neighbours", "max_surfaces"},
            positive={"time_horizon", "obstacle_time_horizon", "neighbour_range",
                      "sensing_range", "slot_gain"},
        )  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class FlockingSettings:
    """Olfati-Saber flocking (IEEE TAC 51(3), 2006, algorithm 2): alpha-, beta-, gamma-terms.

    Attributes:
        distance: the lattice's spacing ``d`` [m] between neighbouring drones' centres.
        range_ratio: ``kappa`` [1], > 1: neighbours are the drones within ``kappa d``.
        obstacle_distance: ``d'``: surfaces nearer than this gap [m] repel (beta-agents), the
            floor too; room to brake in from ``apf.max_speed`` at ``apf.max_acc`` with the
            drone's tracking lag.
        epsilon: the sigma-norm's parameter [1/m].
        a, b: the action function's shape, ``0 < a <= b`` [m/s^2]; ``c = |a - b| / sqrt(4ab)``.
        h_alpha: bump function's flat part for the lattice, in [0, 1).
        h_beta: bump function's flat part for the surfaces, in [0, 1).
        c1_alpha, c1_beta, c1_gamma: position gains of the lattice [1], the surfaces [1]
            and the navigation term [1/s^2]; each velocity gain is ``c2 = 2 sqrt(c1)``.
    """

    distance: float = 2.0
    range_ratio: float = 1.2
    obstacle_distance: float = 2.0
    epsilon: float = 0.1
    a: float = 5.0
    b: float = 5.0
    h_alpha: float = 0.2
    h_beta: float = 0.9
    c1_alpha: float = 1.0
    c1_beta: float = 10.0
    c1_gamma: float = 0.3

    def __post_init__(self) -> None:
        _check(
            self, integer=set(),
            positive={"distance", "range_ratio", "obstacle_distance", "epsilon", "a", "b",
                      "c1_alpha", "c1_gamma"},
        )  # fmt: skip
        if self.range_ratio <= 1.0:
            raise ConfigError(f"range_ratio: must be > 1, got {self.range_ratio:g}")
        if self.a > self.b:
            raise ConfigError(
                f"a: must be <= b ({self.b:g}), got {self.a:g} "
                "(the lattice's force is zero at the spacing only then)"
            )
        for name in ("h_alpha", "h_beta"):
            if getattr(self, name) >= 1.0:
                raise ConfigError(f"{name}: must be < 1, got {getattr(self, name):g}")
