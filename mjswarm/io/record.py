"""Recording a run to ``.npz`` and reading it back.

The columns and ``meta`` keys are declared once, in :mod:`mjswarm.io.schema`
(:data:`~mjswarm.io.schema.COLUMNS`, :data:`~mjswarm.io.schema.META`; README.md's
"Recording schema" tables are generated from them). Sampled at the control rate (or every
``every``-th tick), SI units, world frame z up; ``T`` samples, ``N`` drones, ``M``
obstacles.

Rows: row ``k`` holds the state at ``time[k]`` (drones, obstacles, target,
contacts) and the command (``rotor_speed``, ``wrench``) and references
(``ref_*``) the control tick starting at ``time[k]`` computed from that state;
the command is held for one control period, so at the control rate it is what
acts from ``time[k]`` until ``time[k + 1]``. Row 0 is the initial state with
the first tick's command. A row from which no tick started (the final state of
the run: the last row, unless decimation dropped it) has NaN in the six
command and reference columns: nothing was commanded after it. Decimated
(``every > 1``), row ``k`` holds the command of the tick starting at ``time[k]``;
the ticks between two rows are not recorded.

Contacts and crashes come from the run's crash monitor
(:class:`~mjswarm.vehicle.crash.CrashMonitor`), which looks at MuJoCo's contacts
after every physics substep: ``contact_*`` of row ``k`` is True when the drone
touched that kind of thing at any substep since the previous row (the whole tick
that ended at ``time[k]``; decimated, every tick since the previous row), not only
at the instant ``time[k]``; row 0 (no tick yet) is False. ``crashed`` is the
monitor's latched mark at ``time[k]`` (a touch, a tilt past ``max_tilt_deg`` or a
spin above ``max_rate``: see :mod:`mjswarm.vehicle.crash`).

``clearance`` and ``floor_clearance`` are the signed distances from the drone's
collision geometry (the rotor-disc cylinder) to the nearest obstacle surface and to
the floor at ``time[k]``, measured by MuJoCo's collision pipeline on the exact
shapes (:class:`~mjswarm.world.geometry.GeometryQuery`, the same query the planner
reads): negative when they overlap. The query only reaches ``meta["clearance_range"]``
metres: a drone with nothing within that range has ``+inf`` there (``inf`` means
"farther than the range", not "no obstacle").

The ``crash`` group of columns (``contact_floor``, ``crashed``, ``clearance``,
``floor_clearance``) was added within schema version 2: a version-2 file written by
mjswarm 0.2.0 or earlier has none of them and still loads (the metrics then measure the
clearance from ``scene_xml``, see :mod:`mjswarm.io.metrics`); a file that has one of them
has all four, checked like the others (:data:`OPTIONAL`).

Provenance (version 3): ``scene_xml`` embeds the mission as flown, every override applied
(by :func:`mjswarm.experiments.runs.prepare`: seed, perturbed starts, controller, planner,
field, safety filter, physics), and ``meta`` says how it was flown (the overrides as given,
the command line, the planner, safety and physics settings, the duration asked, the
versions): ``mjswarm sim --rerun`` flies the file again from these alone
(:func:`rerun_scene`). The recorder embeds the mission and model the simulation holds
(:func:`mjswarm.scene.flown.as_flown`: a scene changed in Python records what it flew), and
``meta["not_recorded"]`` names what flew that the file cannot hold (a controller, planner
or force given in Python, moved starts, an edited model): such a file is refused a rerun.
Versions 1 and 2 still load, but cannot be flown again.

An environment's episode (version 4, ``commands_from: actions``, :class:`Episode`) holds
beside its rows what flew it: the policy's action at every control tick (``actions``, every
tick whatever ``every``), the draws of its reset (``start_pos``, ``start_yaw``,
``obstacle_start``, ``goal_offset``) and how the environment was made and seeded
(``meta["env"]``); :func:`rerun_scene` reads them back, and
:class:`mjswarm.envs.core.EpisodeRerun` flies them again. A version-3 episode holds no
actions and cannot be flown again.

Version 1 (mjswarm 0.1) stored in row ``k`` the command and references of the
tick that *ended* at ``time[k]`` (row 0: zero rotor speeds, and the references
of row 1). :func:`load_recording` converts such a file to version-2 rows by
moving those six columns up one row (the last row becomes NaN) and says so
with ``meta["converted_from"] = 1``. At the control rate the conversion is
exact; decimated version-1 files never held the command of the row's own
instant, so there row ``k`` gets the tick that ended at ``time[k + 1]``.

Memory: the :class:`Recorder` grows in chunks of about 8 MiB as samples arrive,
never the whole duration up front. The next chunk is allocated ahead and written
a slice at a time while the current one fills, so no tick pays for a whole
chunk's page faults (the per-tick cost stays flat). A run whose recording would
exceed ``max_bytes`` (default: half the machine's physical memory) is refused
with a :class:`~mjswarm.errors.ConfigError` naming the estimated size, before its
first tick; one that outgrows it unannounced stops with the same error, its rows
so far still saveable. Saving streams the chunks into the archive without
joining them; :attr:`Recorder.arrays` joins them once after the run, key by key.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from mjswarm import __version__
from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io.atomic import atomic_path
from mjswarm.io.schema import BY_NAME, COLUMNS, GROUPS, SCHEMA_VERSION, group, series_layout

if TYPE_CHECKING:
    from mjswarm.network.log import NetworkRecord
    from mjswarm.scene.builder import Scene
    from mjswarm.sim.hooks import SimView, Tick

#: keys that are not time series
_CONSTANT = tuple(c.name for c in COLUMNS if not c.series)

#: columns computed by the tick that starts at a row (NaN where no tick started)
COMMAND_KEYS = tuple(c.name for c in COLUMNS if c.command)

#: the columns every run records (the base and crash groups), in the order the compiled
#: sample takes them (:func:`mjswarm.kernels.tick.record_tick`)
FAST_KEYS = tuple(c.name for c in (*group(""), *group("crash")) if c.series)


def _checks(name: str) -> dict[str, tuple[str, int]]:
    """Key -> (dtype kind, number of dimensions) of a column group of the schema."""
    return {c.name: (c.kind, len(c.shape)) for c in group(name)}


#: keys and (dtype kind, number of dimensions) every recording has.
REQUIRED: dict[str, tuple[str, int]] = _checks("")

#: keys added within version 2 (all or none), checked like REQUIRED when present; a file
#: written by mjswarm 0.2.0 or earlier has none of them.
OPTIONAL: dict[str, tuple[str, int]] = _checks("crash")

#: keys of runs with rotor dynamics (``physics.motors``), checked like REQUIRED when present.
MOTOR_KEYS: dict[str, tuple[str, int]] = _checks("motors")

#: keys of runs with sensors (``physics.sensors``), all or none, checked like REQUIRED when
#: present: the estimate at ``time[k]`` beside the truth.
ESTIMATE_KEYS: dict[str, tuple[str, int]] = _checks("estimate")

#: keys of runs whose followers' consensus ran over the network, all or none, checked like
#: REQUIRED when present (``W`` samples of the network's record, :mod:`mjswarm.network.log`)
NETWORK_KEYS: dict[str, tuple[str, int]] = _checks("network")

#: what an environment's episode holds of its run (:meth:`mjswarm.Simulation.unrecorded`'s
#: parts): its policy's controller and goals, and the starts of its reset
_EPISODE_PARTS = ("controller", "planner", "starts")

#: keys of an environment's episode (``commands_from: actions``), all or none, checked like
#: REQUIRED when present.
EPISODE_KEYS: dict[str, tuple[str, int]] = _checks("episode")

#: groups whose columns a file holds all or none of
_ALL_OR_NONE = ("crash", "estimate", "network", "episode")

#: bytes per chunk the recorder aims at (a chunk holds at least 16 samples)
CHUNK_BYTES = 8 * 2**20
#: the spare chunk is written a slice of about this many bytes at a time (every row at
#: N = 256, every few dozen rows for a handful of drones: few calls, no long stall)
TOUCH_BYTES = 64 * 2**10
_PADDING = 4096  # bytes of allocator slack counted per chunk against max_bytes
_FALLBACK_MAX_BYTES = 8 * 2**30


def _row_bytes(layout: dict[str, tuple[tuple[int, ...], Any, Any]]) -> int:
    return sum(
        int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
        for shape, dtype, _ in layout.values()
    )


def sample_bytes(n: int, m: int) -> int:
    """Bytes of one recorded sample of ``n`` drones and ``m`` obstacles (without the
    columns of rotor dynamics and sensors)."""
    return _row_bytes(series_layout(n, m))


def estimate_bytes(n: int, m: int, samples: int, scene_xml: str = "") -> int:
    """Bytes a recording of ``samples`` samples takes in memory and on disk (about)."""
    return samples * sample_bytes(n, m) + 4 * len(scene_xml) + 8 * (m + 1) + 4096


def default_max_bytes() -> int:
    """Half of this machine's physical memory (8 GiB where the system does not say)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return _FALLBACK_MAX_BYTES
    return int(total) // 2 if total > 0 else _FALLBACK_MAX_BYTES


def _size_text(nbytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{int(nbytes)} B"


class Recorder:
    """Hook that stores every ``every``-th control tick, in memory that grows in chunks.

    Row ``k`` holds the state at ``time[k]`` and the command and references of
    the tick that starts there (see the module's schema).

    Args:
        duration: the run's expected length [s], or None when unknown. It sizes the
            first chunks and is checked against ``max_bytes`` before the first tick;
            a longer run still records (the buffers grow, up to ``max_bytes``).
        every: keep one sample every ``every`` control ticks (decimation).
        scene_xml: the scene's MJCF, stored so the run replays on its own.
        scene: the scene's name or path, for ``meta``.
        max_bytes: the most memory the recording may take [bytes] (default:
            :func:`default_max_bytes`, half of the physical memory). A run whose
            recording would exceed it is refused with a ConfigError naming the size.
        overrides: what was set over the mission file's choices, as given
            (``meta["overrides"]``; :attr:`Scene.overrides` of a prepared scene).
        command: the command line that flew it (``meta["command"]``; None from Python).
        episode: an environment's episode (:class:`Episode`: its actions fly it,
            ``meta["commands_from"]`` is ``"actions"`` and the file holds the episode's
            columns); None: the mission's planner and controller fly it.
    """

    def __init__(
        self,
        duration: float | None = None,
        *,
        every: int = 1,
        scene_xml: str = "",
        scene: str = "",
        max_bytes: int | None = None,
        overrides: Mapping[str, Any] | None = None,
        command: Sequence[str] | None = None,
        episode: Episode | None = None,
    ) -> None:
        if duration is not None and not (math.isfinite(duration) and duration > 0):
            raise ConfigError(
                f"recording duration must be a positive number of seconds, got {duration}"
            )
        if int(every) < 1:
            raise ConfigError(f"every must be a whole number of ticks >= 1, got {every}")
        self.duration = duration
        self.every = int(every)
        self.scene_xml = scene_xml
        self.scene = scene
        self.overrides = dict(overrides or {})
        self.command = None if command is None else [str(a) for a in command]
        self.episode = episode
        self.from_xml = False
        self._missing: list[str] = []
        # the model and mission of a scene made by mjswarm, whose scene_xml flies them
        self._made: tuple[mujoco.MjModel, Any] | None = None
        self._limit_text = "max_bytes" if max_bytes is not None else "half the physical memory"
        self.max_bytes = default_max_bytes() if max_bytes is None else int(max_bytes)
        if self.max_bytes <= 0:
            raise ConfigError(f"max_bytes must be positive, got {max_bytes}")
        self._sim: SimView | None = None
        self._layout: dict[str, tuple[tuple[int, ...], type, Any]] = {}
        self._chunks: dict[str, list[np.ndarray]] = {}
        self._cur: dict[str, np.ndarray] = {}
        # the next chunk, allocated ahead and written a slice every few rows (_pretouch)
        self._spare: dict[str, np.ndarray] | None = None
        self._spare_rows = self._spare_touched = self._spare_step = 0
        self._touch_batch = 1  # rows written between two slices of the spare
        self._base = 0  # row index of the current chunk's first row
        self._cap = 0  # rows allocated, all chunks together
        self._allocated = 0  # bytes allocated
        self._row_bytes = 0
        self._expected = 0  # rows the duration asks for (0: unknown)
        self._k = 0  # rows written
        self._ticks = 0
        self._closed = False
        self._touched = np.zeros((3, 0), dtype=bool)
        self._m = 0
        self._fast: tuple[np.ndarray, ...] = ()
        self._live: tuple[np.ndarray, ...] = ()
        self._extra = False
        self._record: Any = None
        self._no_command: tuple[np.ndarray, ...] = ()
        self._clearance_range = math.inf
        self._network: NetworkRecord | None = None
        self._slots: list[tuple[float, list[int]]] | None = None

    @classmethod
    def for_scene(
        cls,
        scene: Scene,
        *,
        every: int = 1,
        duration: float | None = None,
        max_bytes: int | None = None,
        command: Sequence[str] | None = None,
        episode: Episode | None = None,
    ) -> Recorder:
        """A recorder for a run of ``scene``, refused here if the recording would not fit.

        Args:
            scene: the :class:`~mjswarm.scene.builder.Scene` to be flown (its MJCF is stored).
            every: keep one sample every ``every`` control ticks.
            duration: the run's length [s] (default: the mission's ``timing.duration``).
            max_bytes: memory limit [bytes] (default: half of the physical memory).
            command, episode: see :class:`Recorder` (the overrides are the scene's,
                :attr:`~mjswarm.scene.builder.Scene.overrides`).

        Raises:
            ConfigError: the recording of ``duration`` seconds would exceed ``max_bytes``.
        """
        mission = scene.mission
        length = mission.timing.duration if duration is None else duration
        rec = cls(
            length,
            every=every,
            scene_xml=scene.xml,
            scene=scene.source,
            max_bytes=max_bytes,
            overrides=scene.overrides,
            command=command,
            episode=episode,
        )
        rec.from_xml = bool(scene.from_xml)
        rec._made = (scene.model, scene.mission) if scene.checked else None
        rec.check_size(mission.drones.n, len(mission.obstacles), mission.timing.dt_control)
        return rec

    def expected_samples(self, dt_control: float) -> int:
        """Samples a run of ``duration`` at control period ``dt_control`` records (0: unknown)."""
        if self.duration is None:
            return 0
        ticks = int(round(self.duration / dt_control))
        return ticks // self.every + 1

    def check_size(self, n: int, m: int, dt_control: float) -> None:
        """Refuse (ConfigError) a recording of ``duration`` that would exceed ``max_bytes``."""
        samples = self.expected_samples(dt_control)
        need = estimate_bytes(n, m, samples, self.scene_xml)
        if samples and need > self.max_bytes:
            raise ConfigError(
                f"recording {self.duration:g} s ({samples} samples of {n} drones and {m} "
                f"obstacles) would take about {_size_text(need)}, more than the limit of "
                f"{_size_text(self.max_bytes)} ({self._limit_text}): record fewer samples "
                "(a lower rate) or a shorter run"
            )

    # --------------------------------------------------------------- hook API
    def start(self, sim: SimView) -> None:
        """Check the size, allocate the first chunk and store the initial state as row 0."""
        n, m = sim.n, int(sim.obstacle_radius.shape[0])
        self.check_size(n, m, sim.dt_control)
        self._sim = sim
        # the mission and model flown written down, and what the file cannot hold
        self._missing = ["the simulation (not an mjswarm Simulation)"]
        if hasattr(sim, "as_flown"):
            flown = sim.as_flown(self.scene_xml, from_xml=self.from_xml, made=self._made)
            self.scene_xml, self.from_xml = flown.xml, flown.from_xml
            self._missing = list(flown.missing)
            parts = sim.unrecorded()
            if self.episode is not None:  # its actions and draws fly it: in the file
                parts = {k: v for k, v in parts.items() if k not in _EPISODE_PARTS}
            self._missing.extend(parts.values())
        groups = ["", "crash"]
        if getattr(sim, "rotor_speed_actual", None) is not None:
            groups.append("motors")
        estimate = getattr(sim, "estimate", None)
        if estimate is not None and estimate() is not None:
            groups.append("estimate")
        self._layout = series_layout(n, m, tuple(groups))
        self._row_bytes = _row_bytes(self._layout)
        self._touch_batch = max(1, TOUCH_BYTES // (2 * self._row_bytes))
        self._expected = self.expected_samples(sim.dt_control)
        self._chunks = {key: [] for key in self._layout}
        self._cur = {}
        self._spare = None
        self._base = self._cap = self._allocated = 0
        self._k = 0
        self._ticks = 0
        self._closed = False
        # touches since the last row (decimated: the ticks between two rows add up here)
        self._touched = np.zeros((3, n), dtype=bool)
        self._m = m
        self._clearance_range = float(sim.proximity.range)
        self._network = None
        self._slots = None
        from mjswarm.kernels.tick import record_tick  # Numba, imported where a run records

        self._record = record_tick
        # the live views the kernel reads at every tick (stable objects: reset in place)
        self._live = (
            sim.pos,
            sim.quat,
            sim.vel,
            sim.omega,
            sim.touch_obstacle,
            sim.touch_drone,
            sim.touch_floor,
            sim.crashed,
        )
        self._extra = any(key not in FAST_KEYS for key in self._layout)
        self._no_command = (np.zeros((n, 4)), np.zeros((n, 3)), np.zeros(n))
        live, none = self._live, np.zeros(n, dtype=bool)
        self._live = (*live[:4], none, none, none, live[7])  # row 0: no tick, no touch yet
        self._write(sim, None, True)
        self._live = live

    def after_tick(self, sim: SimView) -> None:
        """Store the tick's command in the row it started from, then the state it reached."""
        every = self.every
        command = self._ticks % every == 0
        self._ticks += 1
        self._write(sim, sim.last if command else None, self._ticks % every == 0)

    def close(self, sim: SimView, ok: bool) -> None:
        """End of the run: the rows written so far are the recording."""
        del ok
        self._closed = True
        self._drop_spare()
        # what a view of a simulation says of the run as it ended
        self._network = _ask(sim, "network_record")
        self._slots = _ask(sim, "slot_assignments")

    # -------------------------------------------------------------- internals
    def _next_rows(self) -> int:
        """Rows of the next chunk: a chunk's worth, what the duration still needs, what fits."""
        rows = max(16, CHUNK_BYTES // max(self._row_bytes, 1))
        if self._expected > self._cap:
            rows = min(rows, self._expected - self._cap)
        room = (self.max_bytes - self._allocated - _PADDING) // max(self._row_bytes, 1)
        return max(0, min(rows, room))

    def _allocate(self, rows: int) -> dict[str, np.ndarray]:
        """Fresh, untouched buffers of ``rows`` samples (the system maps their pages lazily)."""
        self._allocated += rows * self._row_bytes
        return {
            key: np.empty((rows, *shape), dtype=dtype)
            for key, (shape, dtype, _) in self._layout.items()
        }

    def _touch(self, chunk: dict[str, np.ndarray], start: int, stop: int) -> None:
        """Write rows ``start:stop`` of every buffer of ``chunk`` with their initial values."""
        for key, (_, _, fill) in self._layout.items():
            chunk[key][start:stop].fill(fill)

    def _pretouch(self) -> None:
        """Write the next slice of the spare chunk.

        The first write of fresh memory costs a page fault each 4 KiB (tens of microseconds
        per tick at N = 256); done for a whole chunk at once it stalls one tick by
        milliseconds. Spread over the rows of the current chunk in slices of about
        :data:`TOUCH_BYTES`, at twice the rate the rows are used, it is done before the
        spare is needed and the per-tick cost stays flat.
        """
        spare = self._spare
        if spare is None or self._spare_touched >= self._spare_rows:
            return
        stop = min(self._spare_rows, self._spare_touched + self._spare_step)
        self._touch(spare, self._spare_touched, stop)
        self._spare_touched = stop

    def _drop_spare(self) -> None:
        if self._spare is not None:
            self._allocated -= self._spare_rows * self._row_bytes
            self._spare = None

    def _grow(self) -> None:
        """Make the spare chunk current (or allocate one now) and prepare the next spare."""
        if self._spare is not None:
            cur, rows = self._spare, self._spare_rows
            self._touch(cur, self._spare_touched, rows)  # normally nothing left to write
            self._spare = None
        else:
            if self._expected and self._cap >= self._expected:
                self._expected = 0  # a run longer than announced: grow from now on
            rows = self._next_rows()
            if rows <= 0:
                t = float(self._cur["time"][self._k - 1 - self._base]) if self._k else 0.0
                raise ConfigError(
                    f"the recording reached its limit of {_size_text(self.max_bytes)} "
                    f"({self._limit_text}) at t = {t:.2f} s ({self._k} samples): record "
                    "fewer samples or a shorter run"
                )
            cur = self._allocate(rows)
            self._touch(cur, 0, rows)
        for key, arr in cur.items():
            self._chunks[key].append(arr)
        self._cur = cur
        self._fast = tuple(cur[key] for key in FAST_KEYS)
        self._base = self._cap
        self._cap += rows
        more = self._expected == 0 or self._cap < self._expected
        spare_rows = self._next_rows() if more else 0
        if spare_rows > 0:
            self._spare = self._allocate(spare_rows)
            self._spare_rows, self._spare_touched = spare_rows, 0
            # spare rows per batch, so that it is written by half of the current chunk
            batches = max(1, rows // (2 * self._touch_batch))
            self._spare_step = -(-spare_rows // batches)

    def _write(self, sim: SimView, tick: Tick | None, state: bool) -> None:
        """The tick's command (``tick``, None: none) into the row it started from, its
        touches into those since the last row, and (``state``) the state it reached as the
        next row: one compiled call (:func:`mjswarm.kernels.tick.record_tick`)."""
        k = self._k
        command_row = k - 1 - self._base if tick is not None and k else -1
        state_row = -1
        if state:
            if k >= self._cap:
                if command_row >= 0:  # the command's row is in the chunk before
                    self._write(sim, tick, False)
                    tick, command_row = None, -1
                self._grow()
            state_row = k - self._base
            if state_row % self._touch_batch == self._touch_batch - 1:
                self._pretouch()
        if tick is None:
            rotor = wrench = self._no_command[0]
            ref_pos = ref_vel = ref_acc = self._no_command[1]
            ref_yaw = self._no_command[2]
        else:
            rotor, wrench, ref = tick.rotor_speed, tick.wrench, tick.reference
            ref_pos, ref_vel, ref_acc, ref_yaw = ref.pos, ref.vel, ref.acc, ref.yaw
            if ref_yaw.__class__ is not np.ndarray or ref_yaw.shape != self._touched.shape[1:]:
                n = self._touched.shape[1]  # a yaw for all: every drone's
                ref_yaw = np.broadcast_to(np.asarray(ref_yaw, dtype=np.float64), (n,))
        now = sim.world_state()
        pairs = now.proximity.pairs
        self._record(
            self._fast,
            command_row,
            state_row,
            rotor,
            wrench,
            ref_pos,
            ref_vel,
            ref_acc,
            ref_yaw,
            self._live,
            now.time,
            now.obstacle_pos,
            now.obstacle_vel,
            now.target_pos,
            self._touched,
            pairs.drone,
            pairs.other,
            pairs.dist,
        )
        if state:
            if self._extra:
                self._extra_row(sim, state_row)
            self._k = k + 1

    def _extra_row(self, sim: SimView, r: int) -> None:
        """The columns of rotor dynamics and sensors, where the run has them."""
        a = self._cur
        if "rotor_speed_actual" in a:
            a["rotor_speed_actual"][r] = sim.rotor_speed_actual
        if "est_pos" in a:
            est = sim.estimate()
            assert est is not None  # the layout has the keys only with sensors on
            a["est_pos"][r] = est.pos
            a["est_quat"][r] = est.quat
            a["est_vel"][r] = est.vel
            a["est_omega"][r] = est.omega

    def _series(self, key: str) -> list[np.ndarray]:
        """The filled parts of ``key``'s chunks, in order (views, no copy)."""
        out, left = [], self._k
        for chunk in self._chunks.get(key, []):
            if left <= 0:
                break
            take = min(left, chunk.shape[0])
            out.append(chunk[:take])
            left -= take
        return out

    # ------------------------------------------------------------------ output
    @property
    def samples(self) -> int:
        """Rows recorded so far."""
        return self._k

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """The time series recorded so far, one array per key (``{}`` before the run).

        After the run the chunks are joined once, in place (key by key, so the peak is
        the recording plus its largest key); during a run the arrays are copies.
        """
        out: dict[str, np.ndarray] = {}
        for key in self._layout:
            parts = self._series(key)
            if not self._closed:
                out[key] = np.concatenate(parts) if parts else self._empty(key)
                continue
            if len(parts) > 1:
                joined = np.concatenate(parts)
                self._chunks[key] = [joined]
                parts = [joined]
            out[key] = parts[0] if parts else self._empty(key)
        return out

    def rows(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Rows ``start:stop`` of every time series recorded so far, as copies.

        For a reader that follows a run (:class:`~mjswarm.viz.web.LiveView`): a row is
        complete once :attr:`samples` counts it, but for its command columns, which the next
        tick writes.
        """
        stop = min(stop, self._k)
        out: dict[str, np.ndarray] = {}
        for key in self._layout:
            parts, base = [], 0
            for chunk in self._chunks[key]:
                lo, hi = max(start - base, 0), min(stop - base, chunk.shape[0])
                if lo < hi:
                    parts.append(chunk[lo:hi])
                base += chunk.shape[0]
            out[key] = np.concatenate(parts) if parts else self._empty(key)
        return out

    def _empty(self, key: str) -> np.ndarray:
        shape, dtype, _ = self._layout[key]
        return np.empty((0, *shape), dtype=dtype)

    def _view(self) -> SimView:
        if self._sim is None:
            raise RecordingError("nothing recorded yet: the recorder was not started by a run")
        return self._sim

    def meta(self, sim: Any = None, *, truncated: bool = False) -> dict[str, Any]:
        """The ``meta`` mapping of this run.

        Args:
            sim: the run's :class:`~mjswarm.sim.hooks.SimView` or simulation (default: the
                view the recorder was started with).
            truncated: the value of ``meta["truncated"]``.
        """
        sim = self._view() if sim is None else sim
        mission = sim.mission
        out: dict[str, Any] = {
            "schema_version": SCHEMA_VERSION,
            "mjswarm_version": __version__,
            "mujoco_version": mujoco.__version__,
            "versions": versions(),
            "scene": self.scene,
            "mission": mission.name,
            "seed": int(sim.seed),
            "perturb": float(self.overrides.get("perturb") or 0.0),
            "overrides": _plain(self.overrides),
            "command": self.command,
            "commands_from": "mission" if self.episode is None else "actions",
            **({} if self.episode is None else {"env": _plain(self.episode.env)}),
            "duration": self.duration,
            "record_every": self.every,
            "model_from": "scene_xml" if self.from_xml else "mission",
            "not_recorded": list(self._missing),
            "dt_physics": float(getattr(sim, "dt_physics", None) or sim.model.opt.timestep),
            "dt_control": float(sim.dt_control),
            "record_dt": float(sim.dt_control * self.every),
            "drone_names": list(mission.drones.names),
            "leader_index": int(mission.drones.leader),
            "formation_offsets": np.asarray(mission.formation.offsets).tolist(),
            "obstacle_names": [o.name for o in mission.obstacles],
            "controller": mission.controller,
            "planner": mission.planner,
            "apf": dataclasses.asdict(mission.apf_settings),
            "safety": {
                **dataclasses.asdict(mission.safety),
                "active": bool(mission.safety.active(mission.planner)),
            },
            "truncated": bool(truncated),
            "leader_path": mission.leader.path,
            "clearance_range": self._clearance_range,
            "crash": dataclasses.asdict(mission.crash),
            "physics": {
                **dict(mission.source.get("physics") or {}),
                "preset": mission.physics.preset,
                **_wind_meta(mission.physics),
            },
        }
        out.update(_crash_meta(sim))
        if mission.formation.expected_final is not None:
            out["expected_final_pos"] = np.asarray(mission.formation.expected_final).tolist()
        if self.episode is None and _keeps_slots(mission.planner):
            out["followers_to_slots"] = True
            assignments = self._slot_assignments(sim)
            if assignments:
                out["slot_assignments"] = [[t, s] for t, s in assignments]
        network = self._network_record(sim)
        if network is not None:
            out["network_window"] = network.window
        return out

    def _slot_assignments(self, sim: Any) -> list[tuple[float, list[int]]] | None:
        """When the followers took each other's slots, as the run ended (or, during a run,
        so far)."""
        kept = self._slots
        out: list[tuple[float, list[int]]] | None = self._from_view(sim, "slot_assignments", kept)
        return out

    def _network_record(self, sim: Any) -> NetworkRecord | None:
        """The network's record: as the run ended, or (during a run) as it is now."""
        out: NetworkRecord | None = self._from_view(sim, "network_record", self._network)
        return out

    def _from_view(self, sim: Any, name: str, kept: Any) -> Any:
        """During the run this recorder watches (``sim`` its view): what the view's method
        ``name`` says now; else ``kept``, what it said as the run ended."""
        view = self._sim
        if self._closed or view is None or sim is not view:
            return kept
        return _ask(view, name)

    def _constants(self, truncated: bool) -> dict[str, np.ndarray]:
        sim = self._view()
        return {
            **network_columns(self._network_record(sim)),
            "obstacle_radius": np.array(sim.obstacle_radius, dtype=np.float64),
            "drone_radius": np.array(sim.airframe.collision_radius, dtype=np.float64),
            "scene_xml": np.array(self.scene_xml),
            "meta": np.array(json.dumps(self.meta(sim, truncated=truncated))),
            **({} if self.episode is None else self.episode.columns()),
        }

    def payload(self, *, truncated: bool = False) -> dict[str, np.ndarray]:
        """Every array of the recording, as saved, in the schema's order."""
        every = {**self.arrays, **self._constants(truncated)}
        return {c.name: every[c.name] for c in COLUMNS if c.name in every}

    def recording(self, *, truncated: bool = False) -> Recording:
        """The run as an in-memory :class:`Recording` (what :func:`load_recording` would read)."""
        payload = self.payload(truncated=truncated)
        meta = json.loads(str(payload["meta"]))
        return Recording(arrays=payload, meta=meta)

    def save(self, path: str | Path, *, truncated: bool = False) -> None:
        """Write the samples recorded so far, atomically (temporary file, then rename).

        Args:
            path: the ``.npz`` to write.
            truncated: the run was interrupted; ``meta["truncated"]`` says so. The file is
                a valid recording of the samples up to then either way.
        """
        constants = self._constants(truncated)
        with atomic_path(path) as tmp:
            with (
                open(tmp, "wb") as fh,
                zipfile.ZipFile(
                    fh, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True
                ) as zf,
            ):
                for column in COLUMNS:  # in the schema's order
                    key = column.name
                    if key in self._layout:
                        _write_npy(zf, key, self._series(key), self._empty(key))
                    elif key in constants:
                        with zf.open(f"{key}.npy", mode="w", force_zip64=True) as f:
                            np.lib.format.write_array(f, constants[key], allow_pickle=False)


def network_columns(record: NetworkRecord | None) -> dict[str, np.ndarray]:
    """The ``net_*`` columns of a network's record (none without one)."""
    if record is None:
        return {}
    return {
        "net_time": record.time,
        "net_active": record.active,
        "net_delivering": record.delivering,
        "net_age": record.age,
        "net_lambda2": record.lambda2,
        "net_attempts": record.attempts,
        "net_delivered": record.delivered,
        "net_age_mean": record.age_mean,
        "net_age_max": record.age_max,
    }


def versions() -> dict[str, str]:
    """The versions a run depends on: mjswarm, MuJoCo, NumPy, Python."""
    return {
        "mjswarm": __version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def _plain(value: Any) -> Any:
    """``value`` as JSON types (tuples as lists, NumPy scalars as numbers)."""
    return json.loads(
        json.dumps(value, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
    )


def _ask(sim: Any, name: str) -> Any:
    """What the method ``name`` of ``sim`` (a view of a simulation) returns, None where it
    has none."""
    method = getattr(sim, name, None)
    return None if method is None else method()


def _keeps_slots(planner: str) -> bool:
    """Whether the registered planner ``planner`` flies the followers to their slots
    (:attr:`~mjswarm.planning.PlannerType.slots`; False for a name no longer registered)."""
    from mjswarm.planning import PLANNERS

    return planner in PLANNERS and bool(PLANNERS.get(planner).slots)


def _wind_meta(physics: Any) -> dict[str, Any]:
    """``{"wind": ...}``, the wind the run flew in (the mission's keys and the preset's
    defaults resolved), where the aerodynamics is on; nothing in the ideal physics."""
    aero = getattr(physics, "aero", None)
    if aero is None:
        return {}
    return {"wind": dataclasses.asdict(aero.wind)}


def _crash_meta(sim: Any) -> dict[str, list[Any]]:
    """``crash_time`` (null where none) and ``crash_reason`` per drone, of a view or simulation."""
    monitor = sim if hasattr(sim, "crash_time") else sim.crash
    times = np.asarray(monitor.crash_time, dtype=np.float64)
    reasons = [str(r) for r in np.asarray(monitor.crash_reason)]
    return {
        "crash_time": [float(t) if math.isfinite(t) else None for t in times],
        "crash_reason": reasons,
    }


def _write_npy(zf: zipfile.ZipFile, key: str, parts: list[np.ndarray], empty: np.ndarray) -> None:
    """One ``.npy`` member from consecutive chunks, written chunk by chunk (no joined copy)."""
    rows = sum(p.shape[0] for p in parts)
    header = {
        "descr": np.lib.format.dtype_to_descr(empty.dtype),
        "fortran_order": False,
        "shape": (rows, *empty.shape[1:]),
    }
    with zf.open(f"{key}.npy", mode="w", force_zip64=True) as f:
        np.lib.format.write_array_header_1_0(f, header)
        for part in parts:
            f.write(np.ascontiguousarray(part).view(np.uint8).reshape(-1).data)


@dataclass(frozen=True)
class Recording:
    """A recorded run: its arrays and parsed ``meta`` (what :func:`load_recording` returns).

    ``T`` samples, ``N`` drones, ``M`` obstacles; SI units, world frame z up.
    Row ``k`` is the state at ``time[k]`` with the command and references of the
    control tick starting there; the command columns of the final row are NaN.

    Attributes:
        arrays: key -> array, ``rec["pos"]`` for short: the columns of
            :data:`mjswarm.io.schema.COLUMNS` the file holds (shapes, dtypes and units
            there).
        meta: the parsed ``meta`` (:data:`mjswarm.io.schema.META`): ``drone_names``,
            ``leader_index``, ``formation_offsets``, ``dt_control``, ``record_dt``,
            ``truncated``, ``schema_version``, ``converted_from`` (1 for a
            converted version-1 file), ``crash_time`` and ``crash_reason`` among others.
    """

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    @property
    def n(self) -> int:
        """Number of drones."""
        return int(self.arrays["pos"].shape[1])

    @property
    def truncated(self) -> bool:
        """Whether the run was interrupted before its end."""
        return bool(self.meta.get("truncated", False))


@dataclass(frozen=True)
class Episode:
    """An environment's episode as its recording holds it beside the rows.

    What :class:`mjswarm.envs.core.SwarmCore` drew at the reset and applied at every
    control tick; with the scene (``scene_xml``) and the seed it is all that flew the
    episode, and what :class:`mjswarm.envs.core.EpisodeRerun` flies again.

    Attributes:
        env: ``meta["env"]``: how the environment was made and seeded (JSON types; the
            keys in :data:`mjswarm.io.schema.META`).
        start_pos: ``(N, 3)`` the drones' starts drawn at the reset [m].
        start_yaw: ``(N,)`` their headings [rad].
        obstacle_start: ``(M, 3)`` the obstacles' starts [m] (the mission's unless
            ``env["obstacles_moved"]``).
        goal_offset: ``(N, 3)`` each goal's offset from its start [m].
        actions: one ``(P, A)`` action per control tick flown, the one held through it
            (:meth:`log`; read from a file: the recorded ones).
    """

    env: dict[str, Any]
    start_pos: np.ndarray
    start_yaw: np.ndarray
    obstacle_start: np.ndarray
    goal_offset: np.ndarray
    actions: list[np.ndarray] = field(default_factory=list)

    def log(self, action: np.ndarray) -> None:
        """Add (a copy of) the action ``(P, A)`` held through the control tick just flown."""
        self.actions.append(np.array(action, dtype=np.float64))

    def fresh(self) -> Episode:
        """The same episode with nothing logged yet (to fly it again)."""
        return dataclasses.replace(self, actions=[])

    def columns(self) -> dict[str, np.ndarray]:
        """The schema's ``episode`` columns; ``actions`` ``(K, P, A)``: the ticks logged."""
        p, a = len(self.env["policy_drones"]), int(self.env["action_size"])
        actions = np.stack(self.actions) if self.actions else np.zeros((0, p, a))
        return {
            "actions": actions,
            "start_pos": np.array(self.start_pos, dtype=np.float64),
            "start_yaw": np.array(self.start_yaw, dtype=np.float64),
            "obstacle_start": np.array(self.obstacle_start, dtype=np.float64).reshape(-1, 3),
            "goal_offset": np.array(self.goal_offset, dtype=np.float64),
        }


@dataclass(frozen=True)
class Rerun:
    """What a recording needs to be flown again: :func:`rerun_scene`'s answer.

    Attributes:
        scene: the scene of ``scene_xml``, its mission the one flown.
        seed: the run's seed.
        duration: the length of run asked for [s].
        every: control ticks per recorded row.
        command: the command line that flew it (None from Python).
        episode: an environment's episode (``commands_from: actions``), its recorded
            actions in :attr:`Episode.actions`: :class:`mjswarm.envs.core.EpisodeRerun`
            flies it; None: the mission's planner and controller fly it.
    """

    scene: Scene
    seed: int
    duration: float
    every: int
    command: list[str] | None
    episode: Episode | None = None


def rerun_scene(recording: Recording, *, origin: str = "recording") -> Rerun:
    """How to fly ``recording`` again, from the file alone (its ``scene_xml`` and ``meta``).

    ``Simulation(rerun.scene, seed=rerun.seed).run(rerun.duration, [recorder])`` with a
    ``Recorder.for_scene(rerun.scene, every=rerun.every)`` records the same arrays. An
    environment's episode (``rerun.episode`` not None) is flown by
    :class:`mjswarm.envs.core.EpisodeRerun` instead (``mjswarm.envs.rerun_episode``).

    Raises:
        RecordingError: the file is older than schema version 3 (it does not hold how it
            was flown), an environment's episode older than version 4 (no actions) or
            without its actions, actions that an environment cannot have applied, a run
            that ``meta["not_recorded"]`` says the file does not hold, or a ``scene_xml``
            that is not a valid scene.
    """
    from mjswarm.errors import SceneError
    from mjswarm.scene.builder import Scene, build_scene, model_from_xml

    meta = recording.meta
    version = meta.get("converted_from", meta.get("schema_version"))
    if not isinstance(version, int) or version < 3:
        raise RecordingError(
            f"{origin}: schema version {version} does not hold how the run was flown "
            "(recorded before mjswarm kept its overrides, schema 3): it cannot be flown again"
        )
    commands_from = meta.get("commands_from")
    if commands_from not in ("mission", "actions"):
        raise RecordingError(
            f"{origin}: meta commands_from is {commands_from!r}, expected 'mission' or 'actions'"
        )
    missing = meta.get("not_recorded") or []
    if missing:
        raise RecordingError(
            f"{origin}: cannot be flown again: the file does not hold {'; '.join(missing)}"
        )
    episode = None if commands_from == "mission" else _episode(recording, version, origin)
    try:
        duration = float(meta["duration"])
        every, seed = int(meta["record_every"]), int(meta["seed"])
    except (KeyError, TypeError, ValueError):
        raise RecordingError(
            f"{origin}: meta lacks the run's duration, record_every or seed"
        ) from None
    xml = str(recording.arrays["scene_xml"])
    from_xml = meta.get("model_from") == "scene_xml"
    try:
        # a model flown from scene_xml need not be the one its mission builds (a model
        # edited by hand): that one, exactly, flies again
        model, mission = model_from_xml(xml, origin=f"{origin}: scene_xml", rebuild=not from_xml)
        if not from_xml:  # built from the mission's exact numbers, as the run was
            model = build_scene(mission).model
    except (SceneError, ConfigError) as exc:
        raise RecordingError(str(exc)) from None
    scene = Scene(
        model=model,
        mission=mission,
        xml=xml,
        source=str(meta.get("scene", "")),
        overrides=dict(meta.get("overrides") or {}),
        from_xml=from_xml,
    )
    command = meta.get("command")
    if episode is not None:  # an episode may outlast its task's episode_s: all of it flies
        duration = max(duration, len(episode.actions) * float(meta["dt_control"]))
    return Rerun(
        scene=scene,
        seed=seed,
        duration=duration,
        every=every,
        command=None if command is None else [str(a) for a in command],
        episode=episode,
    )


def _whole(value: Any, minimum: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


def _episode(recording: Recording, version: int, origin: str) -> Episode:
    """The environment's episode of ``recording`` (``commands_from: actions``), checked:
    RecordingError where it cannot be flown again."""
    if version < 4:
        raise RecordingError(
            f"{origin}: an environment's episode in schema version {version}, which does not "
            "hold its actions (recorded before mjswarm kept them, schema 4): it cannot be "
            "flown again"
        )
    arrays, env = recording.arrays, recording.meta.get("env")
    if "actions" not in arrays or not isinstance(env, dict):
        lacks = "'actions'" if "actions" not in arrays else "meta 'env'"
        raise RecordingError(
            f"{origin}: an environment's episode without its {lacks}: it cannot be flown again"
        )
    policy, size, ticks = (
        env.get("policy_drones"),
        env.get("action_size"),
        env.get("ticks_per_action"),
    )
    if not (
        isinstance(policy, list)
        and policy
        and all(_whole(i, 0) for i in policy)
        and _whole(size, 1)
        and _whole(ticks, 1)
    ):
        raise RecordingError(
            f"{origin}: meta env lacks valid policy_drones, action_size or ticks_per_action"
        )
    actions = arrays["actions"]
    want = (len(policy), size)
    if actions.shape[1:] != want:
        raise RecordingError(
            f"{origin}: 'actions' has shape {actions.shape}, expected (K, {want[0]}, {want[1]}) "
            "for its environment's policy drones and action mode"
        )
    if not np.all(np.abs(actions) <= 1.0):  # NaN fails too
        raise RecordingError(f"{origin}: 'actions' holds values outside [-1, 1] or NaN")
    per = int(env["ticks_per_action"])  # a whole number >= 1 (checked above)
    step_start = (np.arange(actions.shape[0]) // per) * per
    if not np.array_equal(actions, actions[step_start]):
        raise RecordingError(
            f"{origin}: 'actions' changes within an environment step of {per} ticks"
        )
    return Episode(
        env=dict(env),
        start_pos=arrays["start_pos"],
        start_yaw=arrays["start_yaw"],
        obstacle_start=arrays["obstacle_start"],
        goal_offset=arrays["goal_offset"],
        actions=list(actions),
    )


def _from_v1(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Version-1 rows to version 2: the command columns move up one row, the last is NaN."""
    out = dict(arrays)
    for key in COMMAND_KEYS:
        old = arrays[key]
        new = np.full_like(old, np.nan)
        new[:-1] = old[1:]
        out[key] = new
    return out


#: how a zip archive (hence an ``.npz``) starts: a local file header, or an empty archive's end
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")


def _check_zip_header(p: Path) -> None:
    """RecordingError unless ``p`` starts like a zip archive (an ``.npz`` is one)."""
    try:
        with open(p, "rb") as fh:
            head = fh.read(4)
    except OSError as exc:
        raise RecordingError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    if head not in _ZIP_MAGIC:
        raise RecordingError(f"{p}: not an .npz archive (an mjswarm recording is one)")


def load_recording(path: str | Path) -> Recording:
    """Read and validate a recording; RecordingError names what is wrong.

    A version-1 file is converted to version-2 rows (``meta["converted_from"] = 1``).
    """
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such recording")
    _check_zip_header(p)
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except ValueError as exc:
        if "allow_pickle" in str(exc):  # a member holds Python objects: never unpickled
            raise RecordingError(
                f"{p}: not an mjswarm recording (it holds pickled Python objects)"
            ) from None
        raise RecordingError(f"{p}: not a readable .npz recording ({exc})") from None
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise RecordingError(f"{p}: not a readable .npz recording ({exc})") from None
    missing = [k for k in REQUIRED if k not in arrays]
    if "meta" in missing:
        raise RecordingError(f"{p}: not an mjswarm recording (no 'meta')")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise RecordingError(f"{p}: 'meta' is not valid JSON") from None
    if not isinstance(meta, dict):
        raise RecordingError(f"{p}: 'meta' is not a JSON object")
    version = meta.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise RecordingError(f"{p}: meta has no valid schema_version")
    if version > SCHEMA_VERSION:
        raise RecordingError(
            f"{p}: schema version {version} is newer than this mjswarm reads ({SCHEMA_VERSION})"
        )
    if missing:
        raise RecordingError(f"{p}: missing key {missing[0]!r}")
    expected = dict(REQUIRED)
    for name in GROUPS:
        cols = group(name) if name else ()
        have = [c.name for c in cols if c.name in arrays]
        if have and name in _ALL_OR_NONE and len(have) != len(cols):
            lacking = next(c.name for c in cols if c.name not in arrays)
            raise RecordingError(f"{p}: has {have[0]!r} but not {lacking!r}")
        expected.update({k: _checks(name)[k] for k in have})
    for key, (kind, ndim) in expected.items():
        arr = arrays[key]
        wrong_float = kind == "f" and arr.dtype != np.float64
        if arr.dtype.kind != kind or wrong_float or arr.ndim != ndim:
            raise RecordingError(
                f"{p}: key {key!r} has dtype {arr.dtype} and {arr.ndim} dims, "
                f"expected kind {kind!r} with {ndim}"
            )
    t = arrays["time"].shape[0]
    for key in expected:
        if BY_NAME[key].series and arrays[key].shape[0] != t:
            raise RecordingError(
                f"{p}: key {key!r} has {arrays[key].shape[0]} samples, time has {t}"
            )
    if "net_time" in arrays:  # the network's record has its own clock, W samples
        k = arrays["net_time"].shape[0]
        for key in NETWORK_KEYS:
            if BY_NAME[key].shape[0] == "W" and arrays[key].shape[0] != k:
                raise RecordingError(
                    f"{p}: key {key!r} has {arrays[key].shape[0]} samples, net_time has {k}"
                )
    sizes = {"T": t, "N": arrays["pos"].shape[1], "M": arrays["obstacle_radius"].shape[0]}
    for key in expected:
        column, got = BY_NAME[key], arrays[key].shape
        want = column.expected_shape(sizes)
        if any(w is not None and w != g for w, g in zip(want, got)):
            symbols = ", ".join(column.shape)
            raise RecordingError(
                f"{p}: key {key!r} has shape {got}, expected ({symbols}) with N = "
                f"{sizes['N']} drones and M = {sizes['M']} obstacles"
            )
    meta.setdefault("truncated", False)
    if version == 1:
        arrays = _from_v1(arrays)
        # the rows of version 2 (and 3); its meta keys those of version 1
        meta = dict(meta, schema_version=2, converted_from=1)
        arrays["meta"] = np.array(json.dumps(meta))
    return Recording(arrays=arrays, meta=meta)
