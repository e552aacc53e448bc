"""The recording schema, declared once: every column and every ``meta`` key of a recording.

:data:`COLUMNS` lists each array of a recording (name, shape in the symbols ``T`` samples,
``N`` drones, ``M`` obstacles, ``K`` control ticks flown, ``P`` policy drones, ``A`` the
action's length, ``W`` samples of the network's record, dtype, unit, meaning, the schema
version it appeared in and when a file holds it); :data:`META` lists the keys of its
``meta`` JSON. The recorder (:mod:`mjswarm.io.record`) allocates and writes the columns
from this declaration, the reader checks a file against it, and the tables of README.md's
"Recording schema" section are :func:`columns_table` and :func:`meta_table`
(``tests/test_schema.py`` keeps them equal). Nothing else names a column's shape or dtype.

Groups (``Column.group``): ``""`` every file has the column; ``"crash"`` all or none
(files written by mjswarm 0.2.0 or earlier have none); ``"motors"`` only with rotor
dynamics (``physics.motors``); ``"estimate"`` all or none, only with sensors
(``physics.sensors``); ``"network"`` all or none, only where the followers' consensus ran
over the network (:mod:`mjswarm.network.log`: one sample every ``network.window`` seconds);
``"episode"`` all or none, only in the recording of an environment's episode
(``commands_from: actions``): its actions at every control tick and the draws of its
reset, what ``mjswarm sim --rerun`` flies it again from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: the version this mjswarm writes; it reads every version from 1 up to it
SCHEMA_VERSION = 4

#: when a file holds a column of each group (the tables' "in" column)
GROUPS: dict[str, str] = {"": "always", "crash": "files after 0.2.0"}
GROUPS.update(motors="`physics.motors`", estimate="`physics.sensors`")
GROUPS.update(network="a networked consensus")
GROUPS.update(episode="an environment's episode")

#: numpy dtype of each dtype name of the declaration
DTYPES: dict[str, Any] = {"f8": np.float64, "i8": np.int64, "bool": np.bool_, "str": np.str_}


@dataclass(frozen=True)
class Column:
    """One array of a recording.

    Attributes:
        name: the key in the ``.npz``.
        shape: the array's shape in symbols: ``T``, ``N``, ``M``, ``K``, ``P``, ``A``,
            ``W`` or a whole number; a time series starts with ``T`` (the network's
            record, sampled on its own clock, with ``W``).
        dtype: ``f8`` (float64), ``i8`` (int64), ``bool`` or ``str`` (a 0-d unicode
            string).
        unit: the SI unit (``""`` where none).
        meaning: one line.
        since: the schema version the column appeared in.
        group: see the module docstring (``""``: every file has it).
        fill: what a new row holds before it is written (NaN where no tick started).
        command: computed by the control tick starting at the row (NaN in the final row;
            the columns version 1 stored one row later).
    """

    name: str
    shape: tuple[str, ...]
    dtype: str
    unit: str
    meaning: str
    since: int = 1
    group: str = ""
    fill: float | bool = 0.0
    command: bool = False

    @property
    def series(self) -> bool:
        """Whether it is a time series (one row per sample)."""
        return bool(self.shape) and self.shape[0] == "T"

    @property
    def kind(self) -> str:
        """numpy's dtype kind (``f``, ``b``, ``U``)."""
        return np.dtype(DTYPES[self.dtype]).kind

    def expected_shape(self, sizes: dict[str, int]) -> tuple[int | None, ...]:
        """The whole array's shape with ``sizes`` (symbol -> size) put in; None where a
        symbol is not in ``sizes``."""
        return tuple(int(d) if d.isdigit() else sizes.get(d) for d in self.shape)

    def sample_shape(self, n: int, m: int) -> tuple[int, ...]:
        """The shape of one row (a time series) or of the whole array (a constant)."""
        sizes = {"N": n, "M": m}
        dims = self.shape[1:] if self.series else self.shape
        return tuple(sizes[d] if d in sizes else int(d) for d in dims)


_NAN = math.nan
_AFTER = "after limits"

#: every column of a recording, in the order they are written
COLUMNS: tuple[Column, ...] = (
    Column("time", ("T",), "f8", "s", "simulation time; sample 0 is the initial state"),
    Column("pos", ("T", "N", "3"), "f8", "m", "body-origin position"),
    Column("quat", ("T", "N", "4"), "f8", "", "orientation, wxyz"),
    Column("vel", ("T", "N", "3"), "f8", "m/s", "linear velocity, world frame"),
    Column("omega", ("T", "N", "3"), "f8", "rad/s", "angular velocity, body frame"),
    Column("rotor_speed", ("T", "N", "4"), "f8", "rad/s",
           f"rotor speeds commanded from this row on, {_AFTER}", fill=_NAN, command=True),
    Column("wrench", ("T", "N", "4"), "f8", "N, N m",
           f"the thrust and body torques they give, {_AFTER}", fill=_NAN, command=True),
    Column("ref_pos", ("T", "N", "3"), "f8", "m", "position each drone was asked to track",
           fill=_NAN, command=True),
    Column("ref_vel", ("T", "N", "3"), "f8", "m/s", "velocity reference", fill=_NAN,
           command=True),
    Column("ref_acc", ("T", "N", "3"), "f8", "m/s^2", "acceleration feed-forward", fill=_NAN,
           command=True),
    Column("ref_yaw", ("T", "N"), "f8", "rad", "yaw reference", fill=_NAN, command=True),
    Column("obstacle_pos", ("T", "M", "3"), "f8", "m", "obstacle centres"),
    Column("obstacle_vel", ("T", "M", "3"), "f8", "m/s", "obstacle velocities"),
    Column("obstacle_radius", ("M",), "f8", "m", "sphere radius, or the bounding sphere's"),
    Column("target_pos", ("T", "3"), "f8", "m", "target position (NaN without a target)"),
    Column("contact_obstacle", ("T", "N"), "bool", "",
           "the drone touched an obstacle (any physics substep since the previous row)",
           fill=False),
    Column("contact_drone", ("T", "N"), "bool", "", "the drone touched another drone (same)",
           fill=False),
    Column("contact_floor", ("T", "N"), "bool", "", "the drone touched the floor (same)",
           since=2, group="crash", fill=False),
    Column("crashed", ("T", "N"), "bool", "", "the drone has crashed (latched)", since=2,
           group="crash", fill=False),
    Column("clearance", ("T", "N"), "f8", "m",
           "exact distance from the drone's collision geometry to the nearest obstacle "
           "surface; negative: overlap; `inf`: nothing within `meta.clearance_range`",
           since=2, group="crash", fill=math.inf),
    Column("floor_clearance", ("T", "N"), "f8", "m", "the same to the floor", since=2,
           group="crash", fill=math.inf),
    Column("rotor_speed_actual", ("T", "N", "4"), "f8", "rad/s",
           "the rotors' actual speeds at `time[k]`", since=2, group="motors", fill=_NAN),
    Column("est_pos", ("T", "N", "3"), "f8", "m",
           "estimated position at `time[k]` (what the controllers saw)", since=2,
           group="estimate", fill=_NAN),
    Column("est_quat", ("T", "N", "4"), "f8", "", "estimated orientation, wxyz", since=2,
           group="estimate", fill=_NAN),
    Column("est_vel", ("T", "N", "3"), "f8", "m/s", "estimated world velocity", since=2,
           group="estimate", fill=_NAN),
    Column("est_omega", ("T", "N", "3"), "f8", "rad/s", "estimated body rate", since=2,
           group="estimate", fill=_NAN),
    Column("net_time", ("W",), "f8", "s",
           "the network's record: a sample every `network.window` seconds", since=4,
           group="network"),
    Column("net_active", ("W", "N"), "bool", "", "the drone is in the swarm", since=4,
           group="network"),
    Column("net_delivering", ("W", "N", "N"), "bool", "",
           "`[i, j]`: a message of drone j reached drone i within the window ending at the "
           "sample", since=4, group="network"),
    Column("net_age", ("W", "N", "N"), "f8", "s",
           "age of the newest state i holds of j, on the links in force (`inf`: none yet; "
           "NaN: no link)", since=4, group="network"),
    Column("net_lambda2", ("W",), "f8", "",
           "algebraic connectivity of the delivering graph, symmetrised, among the drones "
           "in the swarm", since=4, group="network"),
    Column("net_attempts", ("N", "N"), "i8", "", "messages j sent to i over the run",
           since=4, group="network"),
    Column("net_delivered", ("N", "N"), "i8", "", "of those, not lost", since=4,
           group="network"),
    Column("net_age_mean", ("N", "N"), "f8", "s",
           "mean age on the link over every exchange it was in force (NaN: never held)",
           since=4, group="network"),
    Column("net_age_max", ("N", "N"), "f8", "s", "the largest", since=4, group="network"),
    Column("actions", ("K", "P", "A"), "f8", "",
           "the policy's action held through each control tick flown, clipped to [-1, 1] "
           "(`K` ticks, `P` = `meta.env.policy_drones`, `A` = `meta.env.action_size`)",
           since=4, group="episode"),
    Column("start_pos", ("N", "3"), "f8", "m", "the drones' starts drawn at the episode's reset",
           since=4, group="episode"),
    Column("start_yaw", ("N",), "f8", "rad", "their headings drawn at the reset", since=4,
           group="episode"),
    Column("obstacle_start", ("M", "3"), "f8", "m",
           "the obstacles' starts at the reset (the mission's unless `meta.env.obstacles_moved`)",
           since=4, group="episode"),
    Column("goal_offset", ("N", "3"), "f8", "m",
           "each goal's offset from its start, drawn at the reset (`goal` task)", since=4,
           group="episode"),
    Column("drone_radius", (), "f8", "m", "collision radius of the airframe, rotors included"),
    Column("scene_xml", (), "str", "",
           "the scene's MJCF, its embedded mission the one flown (every override applied)"),
    Column("meta", (), "str", "", "JSON, the keys below"),
)  # fmt: skip

#: name -> column
BY_NAME: dict[str, Column] = {c.name: c for c in COLUMNS}


@dataclass(frozen=True)
class MetaKey:
    """One key of a recording's ``meta`` JSON.

    Attributes:
        name: the key.
        meaning: one line (the unit in brackets where it has one).
        since: the schema version it appeared in.
        always: every file of that version or later has it (False: only where it applies).
    """

    name: str
    meaning: str
    since: int = 1
    always: bool = True


#: every key of ``meta``, in the order they are written
META: tuple[MetaKey, ...] = (
    MetaKey("schema_version", "the schema version of the file"),
    MetaKey("mjswarm_version", "the mjswarm that wrote it"),
    MetaKey("mujoco_version", "the MuJoCo that flew it"),
    MetaKey("versions", "`mjswarm`, `mujoco`, `numpy`, `python` of the run", since=3),
    MetaKey("scene", "the scene or mission file it was loaded from (or `<mission NAME>`)"),
    MetaKey("mission", "the mission's name"),
    MetaKey("seed", "the run's seed"),
    MetaKey("perturb", "starts moved by up to this much [m] (0: none; the moved starts are "
            "the embedded mission's)", since=3),
    MetaKey("overrides", "what was set over the mission file's own choices, by the name of "
            "its field of `mjswarm.experiments.overrides.Overrides` (`seed`, `perturb`, "
            "`planner`, `physics`, `world`, `delay`, ...), as given", since=3),
    MetaKey("command", "the command line (`mjswarm` and its arguments), null from Python",
            since=3),
    MetaKey("commands_from", "`mission`: its planner and controller flew it; `actions`: an "
            "environment's actions did (the `episode` columns, from schema 4); a rerun flies "
            "either again", since=3),
    MetaKey("env", "an environment's episode: `id` (null: made directly), `action`, "
            "`action_size`, `action_hz`, `ticks_per_action`, `policy_drones`, `max_rate`, "
            "`max_speed`, `max_offset`, `neighbours`, `surfaces`, `task` (every field), "
            "`reset_seed` (null: none given), `sensor_seed` (null: no sensors), "
            "`obstacles_moved`, `messages` (absent: `off`)", since=4, always=False),
    MetaKey("duration", "the length of run asked for [s]", since=3),
    MetaKey("record_every", "control ticks per recorded row", since=3),
    MetaKey("model_from", "`scene_xml`: the model flown was compiled from it (a scene "
            "file, or a model its mission does not build); `mission`: built from its "
            "embedded mission (exact numbers)", since=3),
    MetaKey("not_recorded", "what flew the run that the file does not hold (a controller, "
            "planner or force given in Python, moved starts, a model changed in Python, a "
            "recording begun mid-run): a rerun is refused while it names any; `[]`: none",
            since=4, always=False),
    MetaKey("dt_physics", "physics step [s]"),
    MetaKey("dt_control", "control period [s]"),
    MetaKey("record_dt", "time between rows [s]"),
    MetaKey("drone_names", "one per drone"),
    MetaKey("leader_index", "the leader's drone index"),
    MetaKey("formation_offsets", "one [dx, dy, dz] per drone in the leader's yaw frame [m]"),
    MetaKey("obstacle_names", "one per obstacle"),
    MetaKey("controller", "the controller flown"),
    MetaKey("planner", "the planner flown", since=3),
    MetaKey("apf", "the potential field's settings flown"),
    MetaKey("safety", "the safety filter's settings flown, `active`: whether it ran", since=3),
    MetaKey("truncated", "the run was interrupted: the samples up to then"),
    MetaKey("leader_path", "the mission's `leader.path`", since=2),
    MetaKey("clearance_range", "the query range of `clearance` [m]", since=2),
    MetaKey("crash", "the mission's crash settings", since=2),
    MetaKey("crash_time", "per drone, when it crashed [s], null if it did not", since=2),
    MetaKey("crash_reason", "per drone: `obstacle`, `drone`, `floor`, `tilt`, `spin` or "
            '`""`', since=2),
    MetaKey("physics", "the `physics` section flown, `preset` always set, `wind` resolved "
            "where the aerodynamics is on", since=2),
    MetaKey("expected_final_pos", "where the mission has it", always=False),
    MetaKey("followers_to_slots", "true where the mission's planner flies the followers "
            "to their formation slots and no policy's actions fly the drones: without "
            "`expected_final_pos`, each follower is judged at its slot at the end", since=4,
            always=False),
    MetaKey("slot_assignments", "`[time, slot_of]` at each time [s] the followers took "
            "each other's formation slots (the guided planner, as the formation forms again "
            "after a file): from then drone `i` flies to the slot of drone `slot_of[i]`, and "
            "is judged there", since=4, always=False),
    MetaKey("network_window", "the period of the `net_*` samples and the window of "
            "`net_delivering` [s]", since=3, always=False),
    MetaKey("converted_from", "1: read from a version-1 file (rows converted)",
            always=False),
)  # fmt: skip


def group(name: str) -> tuple[Column, ...]:
    """The columns of a group (``""``: those every file has)."""
    if name not in GROUPS:
        raise KeyError(f"no column group {name!r}; valid: {', '.join(map(repr, GROUPS))}")
    return tuple(c for c in COLUMNS if c.group == name)


def series_layout(
    n: int, m: int, groups: tuple[str, ...] = ("", "crash")
) -> dict[str, tuple[tuple[int, ...], Any, Any]]:
    """Per time-series column of ``groups``: the shape of one row, its dtype, its fill."""
    return {
        c.name: (c.sample_shape(n, m), DTYPES[c.dtype], c.fill)
        for c in COLUMNS
        if c.series and c.group in groups
    }


def _shape_text(c: Column) -> str:
    text = ", ".join(c.shape)
    return f"({text},)" if len(c.shape) == 1 else f"({text})"


def columns_table() -> str:
    """The columns as a Markdown table (README.md's, which a test keeps equal)."""
    lines = ["| key | shape | dtype | unit | meaning | since | in |", "| --- " * 7 + "|"]
    for c in COLUMNS:
        unit = f"{c.unit}" if c.unit else "-"
        lines.append(
            f"| `{c.name}` | {_shape_text(c)} | {c.dtype} | {unit} | {c.meaning} | {c.since} "
            f"| {GROUPS[c.group]} |"
        )
    return "\n".join(lines) + "\n"


def meta_table() -> str:
    """The ``meta`` keys as a Markdown table (README.md's, which a test keeps equal)."""
    lines = ["| meta key | meaning | since |", "| --- | --- | --- |"]
    for k in META:
        since = f"{k.since}" + ("" if k.always else ", where it applies")
        lines.append(f"| `{k.name}` | {k.meaning} | {since} |")
    return "\n".join(lines) + "\n"
