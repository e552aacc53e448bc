"""Recording a run to ``.npz`` and reading it back.

Schema (version 2), sampled at the control rate (or every ``every``-th tick),
SI units, world frame z up; ``T`` samples, ``N`` drones, ``M`` obstacles:

========================  ==============  =============================================
key                       shape, dtype    meaning
========================  ==============  =============================================
``time``                  (T,) f8         simulation time [s]
``pos``                   (T, N, 3) f8    body-origin position [m]
``quat``                  (T, N, 4) f8    orientation, wxyz
``vel``                   (T, N, 3) f8    linear velocity, world frame [m/s]
``omega``                 (T, N, 3) f8    angular velocity, body frame [rad/s]
``rotor_speed``           (T, N, 4) f8    rotor speeds commanded, after limits [rad/s]
``wrench``                (T, N, 4) f8    commanded [U1 N, U2, U3, U4 N m], after limits
``ref_pos``               (T, N, 3) f8    position each drone was asked to track [m]
``ref_vel``               (T, N, 3) f8    velocity reference [m/s]
``ref_acc``               (T, N, 3) f8    acceleration feed-forward [m/s^2]
``ref_yaw``               (T, N) f8       yaw reference [rad]
``obstacle_pos``          (T, M, 3) f8    obstacle centres [m]
``obstacle_vel``          (T, M, 3) f8    obstacle velocities [m/s]
``obstacle_radius``       (M,) f8         sphere radius, or bounding sphere's [m]
``target_pos``            (T, 3) f8       target position [m] (NaN without target)
``contact_obstacle``      (T, N) bool     drone touched an obstacle (MuJoCo contact)
``contact_drone``         (T, N) bool     drone touched another drone
``rotor_speed_actual``    (T, N, 4) f8    actual rotor speeds at ``time[k]`` [rad/s]
                                          (only with rotor dynamics, ``physics.motors``)
``est_pos``               (T, N, 3) f8    estimated position at ``time[k]`` [m] (only with
                                          ``physics.sensors``: what the controllers saw)
``est_quat``              (T, N, 4) f8    estimated orientation, wxyz (same)
``est_vel``               (T, N, 3) f8    estimated world velocity [m/s] (same)
``est_omega``             (T, N, 3) f8    estimated body rate [rad/s] (same)
``contact_floor``         (T, N) bool     drone touched the floor
``crashed``               (T, N) bool     drone has crashed (latched: stays True)
``clearance``             (T, N) f8       exact distance to the nearest obstacle surface [m]
``floor_clearance``       (T, N) f8       exact distance to the floor [m]
``drone_radius``          () f8           airframe collision radius, rotors included [m]
``scene_xml``             () str          the scene MJCF (the run replays from it alone)
``meta``                  () str          JSON, see below
========================  ==============  =============================================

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

These four keys were added within schema version 2: a version-2 file written by
mjswarm 0.2.0 or earlier has none of them and still loads (the metrics then measure the
clearance from ``scene_xml``, see :mod:`mjswarm.io.metrics`); a file that has one
of them has all four, checked like the others (:data:`OPTIONAL`).

``meta`` holds ``schema_version``, ``mjswarm_version``, ``mujoco_version``,
``scene``, ``mission``, ``seed``, ``dt_physics``, ``dt_control``, ``record_dt``,
``drone_names``, ``leader_index``, ``formation_offsets`` (one [dx, dy, dz] per
drone in the leader's yaw frame), ``obstacle_names``, ``controller``, ``apf``,
``truncated`` (true when the run was interrupted and the file holds the samples
up to then) and, where the mission has them, ``expected_final_pos``. Since the
crash keys: ``leader_path`` (the mission's ``leader.path``), ``clearance_range``
(the query range of ``clearance`` [m]), ``crash`` (the mission's crash settings:
``max_tilt_deg``, ``max_rate``, ``on_crash``), ``crash_time`` (per drone, when it
crashed [s], null if it did not) and ``crash_reason`` (per drone: ``obstacle``,
``drone``, ``floor``, ``tilt``, ``spin``, or ``""``). Since the physics presets:
``physics`` (the mission's ``physics`` section as flown, ``preset`` always set; where the
aerodynamics is on, ``wind`` is the wind resolved from the mission's keys and the preset's
defaults: ``mean``, ``gusts``, ``turbulence`` with its ``sigma`` per axis).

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
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from mjswarm import __version__
from mjswarm.errors import ConfigError, RecordingError
from mjswarm.io.atomic import atomic_path

if TYPE_CHECKING:
    from mjswarm.scene.builder import Scene
    from mjswarm.sim.hooks import SimView

SCHEMA_VERSION = 2

#: keys that are not time series
_CONSTANT = ("obstacle_radius", "drone_radius", "scene_xml", "meta")

#: columns computed by the tick that starts at a row (NaN where no tick started)
COMMAND_KEYS = ("rotor_speed", "wrench", "ref_pos", "ref_vel", "ref_acc", "ref_yaw")

#: keys and (dtype kind, number of dimensions) every recording has.
REQUIRED: dict[str, tuple[str, int]] = {
    "time": ("f", 1),
    "pos": ("f", 3),
    "quat": ("f", 3),
    "vel": ("f", 3),
    "omega": ("f", 3),
    "rotor_speed": ("f", 3),
    "wrench": ("f", 3),
    "ref_pos": ("f", 3),
    "ref_vel": ("f", 3),
    "ref_acc": ("f", 3),
    "ref_yaw": ("f", 2),
    "obstacle_pos": ("f", 3),
    "obstacle_vel": ("f", 3),
    "obstacle_radius": ("f", 1),
    "target_pos": ("f", 2),
    "contact_obstacle": ("b", 2),
    "contact_drone": ("b", 2),
    "drone_radius": ("f", 0),
    "scene_xml": ("U", 0),
    "meta": ("U", 0),
}

#: keys added within version 2 (all or none), checked like REQUIRED when present; a file
#: written by mjswarm 0.2.0 or earlier has none of them.
OPTIONAL: dict[str, tuple[str, int]] = {
    "contact_floor": ("b", 2),
    "crashed": ("b", 2),
    "clearance": ("f", 2),
    "floor_clearance": ("f", 2),
}

#: keys of runs with rotor dynamics (``physics.motors``), checked like REQUIRED when present:
#: ``rotor_speed_actual`` (T, N, 4), the rotors' actual speeds at ``time[k]`` [rad/s] (the
#: commanded ones are ``rotor_speed``).
MOTOR_KEYS: dict[str, tuple[str, int]] = {"rotor_speed_actual": ("f", 3)}

#: keys of runs with sensors (``physics.sensors``), all or none, checked like REQUIRED when
#: present: the estimate at ``time[k]`` (what the planner and the controller of the tick
#: starting there flew on) beside the truth (``pos``, ``quat``, ``vel``, ``omega``).
ESTIMATE_KEYS: dict[str, tuple[str, int]] = {
    "est_pos": ("f", 3),
    "est_quat": ("f", 3),
    "est_vel": ("f", 3),
    "est_omega": ("f", 3),
}
_ESTIMATE_WIDTH = {"est_pos": 3, "est_quat": 4, "est_vel": 3, "est_omega": 3}

#: bytes per chunk the recorder aims at (a chunk holds at least 16 samples)
CHUNK_BYTES = 8 * 2**20
#: the spare chunk is written a slice of about this many bytes at a time (every row at
#: N = 256, every few dozen rows for a handful of drones: few calls, no long stall)
TOUCH_BYTES = 64 * 2**10
_PADDING = 4096  # bytes of allocator slack counted per chunk against max_bytes
_FALLBACK_MAX_BYTES = 8 * 2**30


def series_layout(n: int, m: int) -> dict[str, tuple[tuple[int, ...], type, Any]]:
    """Per time-series key: the shape of one sample, its dtype and the value a new row holds."""
    nan = math.nan
    f8 = np.float64
    return {
        "time": ((), f8, 0.0),
        "pos": ((n, 3), f8, 0.0),
        "quat": ((n, 4), f8, 0.0),
        "vel": ((n, 3), f8, 0.0),
        "omega": ((n, 3), f8, 0.0),
        "rotor_speed": ((n, 4), f8, nan),
        "wrench": ((n, 4), f8, nan),
        "ref_pos": ((n, 3), f8, nan),
        "ref_vel": ((n, 3), f8, nan),
        "ref_acc": ((n, 3), f8, nan),
        "ref_yaw": ((n,), f8, nan),
        "obstacle_pos": ((m, 3), f8, 0.0),
        "obstacle_vel": ((m, 3), f8, 0.0),
        "target_pos": ((3,), f8, 0.0),
        "contact_obstacle": ((n,), np.bool_, False),
        "contact_drone": ((n,), np.bool_, False),
        "contact_floor": ((n,), np.bool_, False),
        "crashed": ((n,), np.bool_, False),
        "clearance": ((n,), f8, math.inf),
        "floor_clearance": ((n,), f8, math.inf),
    }


def sample_bytes(n: int, m: int) -> int:
    """Bytes of one recorded sample of ``n`` drones and ``m`` obstacles."""
    total = 0
    for shape, dtype, _ in series_layout(n, m).values():
        total += int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
    return total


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
    """

    def __init__(
        self,
        duration: float | None = None,
        *,
        every: int = 1,
        scene_xml: str = "",
        scene: str = "",
        max_bytes: int | None = None,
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
        self._clearance_range = math.inf

    @classmethod
    def for_scene(
        cls,
        scene: Scene,
        *,
        every: int = 1,
        duration: float | None = None,
        max_bytes: int | None = None,
    ) -> Recorder:
        """A recorder for a run of ``scene``, refused here if the recording would not fit.

        Args:
            scene: the :class:`~mjswarm.scene.builder.Scene` to be flown (its MJCF is stored).
            every: keep one sample every ``every`` control ticks.
            duration: the run's length [s] (default: the mission's ``timing.duration``).
            max_bytes: memory limit [bytes] (default: half of the physical memory).

        Raises:
            ConfigError: the recording of ``duration`` seconds would exceed ``max_bytes``.
        """
        mission = scene.mission
        length = mission.timing.duration if duration is None else duration
        rec = cls(length, every=every, scene_xml=scene.xml, scene=scene.source, max_bytes=max_bytes)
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
        self._layout = series_layout(n, m)
        if getattr(sim, "rotor_speed_actual", None) is not None:
            self._layout["rotor_speed_actual"] = ((n, 4), np.float64, math.nan)
        estimate = getattr(sim, "estimate", None)
        if estimate is not None and estimate() is not None:
            for key, width in _ESTIMATE_WIDTH.items():
                self._layout[key] = ((n, width), np.float64, math.nan)
        self._row_bytes = (
            sample_bytes(n, m)
            + (32 * n if "rotor_speed_actual" in self._layout else 0)
            + (104 * n if "est_pos" in self._layout else 0)
        )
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
        self._state_row(sim)

    def after_tick(self, sim: SimView) -> None:
        """Store the tick's command in the row it started from, then the state it reached."""
        if (self._ticks % self.every) == 0:
            self._command_row(sim)
        self._ticks += 1
        touched = self._touched
        touched[0] |= sim.touch_obstacle
        touched[1] |= sim.touch_drone
        touched[2] |= sim.touch_floor
        if self._ticks % self.every == 0:
            self._state_row(sim)

    def close(self, sim: SimView, ok: bool) -> None:
        """End of the run: the rows written so far are the recording."""
        del sim, ok
        self._closed = True
        self._drop_spare()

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

    def _state_row(self, sim: SimView) -> None:
        k = self._k
        if k >= self._cap:
            self._grow()
        a = self._cur
        r = k - self._base
        if r % self._touch_batch == self._touch_batch - 1:
            self._pretouch()
        a["time"][r] = sim.time
        a["pos"][r] = sim.pos
        a["quat"][r] = sim.quat
        a["vel"][r] = sim.vel
        a["omega"][r] = sim.omega
        now = sim.world_state()
        a["obstacle_pos"][r] = now.obstacle_pos
        a["obstacle_vel"][r] = now.obstacle_vel
        a["target_pos"][r] = now.target_pos
        touched = self._touched
        a["contact_obstacle"][r] = touched[0]
        a["contact_drone"][r] = touched[1]
        a["contact_floor"][r] = touched[2]
        touched[:] = False
        a["crashed"][r] = sim.crashed
        if "rotor_speed_actual" in a:
            a["rotor_speed_actual"][r] = sim.rotor_speed_actual
        if "est_pos" in a:
            est = sim.estimate()
            assert est is not None  # the layout has the keys only with sensors on
            a["est_pos"][r] = est.pos
            a["est_quat"][r] = est.quat
            a["est_vel"][r] = est.vel
            a["est_omega"][r] = est.omega
        # nearest surface of each kind, from the pairs the planner reads (cached on the
        # instant's Proximity): obstacles are ``other < M``, the floor ``other == M``
        surf = now.proximity.surfaces
        clear, floor = a["clearance"][r], a["floor_clearance"][r]
        clear[:] = math.inf
        floor[:] = math.inf
        if surf.dist.shape[0]:
            solid = surf.other < self._m
            np.minimum.at(clear, surf.drone[solid], surf.dist[solid])
            np.minimum.at(floor, surf.drone[~solid], surf.dist[~solid])
        self._k = k + 1

    def _command_row(self, sim: SimView) -> None:
        """The tick just run started at the last written row: its command goes there."""
        tick = sim.last
        if tick is None or self._k == 0:
            return
        a = self._cur
        r = self._k - 1 - self._base
        a["rotor_speed"][r] = tick.rotor_speed
        a["wrench"][r] = tick.wrench
        ref = tick.reference
        a["ref_pos"][r] = ref.pos
        a["ref_vel"][r] = ref.vel
        a["ref_acc"][r] = ref.acc
        a["ref_yaw"][r] = ref.yaw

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
            "scene": self.scene,
            "mission": mission.name,
            "seed": int(sim.seed),
            "dt_physics": float(getattr(sim, "dt_physics", None) or sim.model.opt.timestep),
            "dt_control": float(sim.dt_control),
            "record_dt": float(sim.dt_control * self.every),
            "drone_names": list(mission.drones.names),
            "leader_index": int(mission.drones.leader),
            "formation_offsets": np.asarray(mission.formation.offsets).tolist(),
            "obstacle_names": [o.name for o in mission.obstacles],
            "controller": mission.controller,
            "apf": dataclasses.asdict(mission.apf_settings),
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
        return out

    def _constants(self, truncated: bool) -> dict[str, np.ndarray]:
        sim = self._view()
        return {
            "obstacle_radius": np.array(sim.obstacle_radius, dtype=np.float64),
            "drone_radius": np.array(sim.airframe.collision_radius, dtype=np.float64),
            "scene_xml": np.array(self.scene_xml),
            "meta": np.array(json.dumps(self.meta(sim, truncated=truncated))),
        }

    def payload(self, *, truncated: bool = False) -> dict[str, np.ndarray]:
        """Every array of the recording, as saved (time series plus constants)."""
        return {**self.arrays, **self._constants(truncated)}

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
                for key in self._layout:
                    _write_npy(zf, key, self._series(key), self._empty(key))
                for key, value in constants.items():
                    with zf.open(f"{key}.npy", mode="w", force_zip64=True) as f:
                        np.lib.format.write_array(f, value, allow_pickle=False)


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
        arrays: key -> array, ``rec["pos"]`` for short:

            * ``time`` (T,) [s];
            * ``pos`` (T, N, 3) [m], ``vel`` (T, N, 3) [m/s] world frame;
              ``quat`` (T, N, 4) wxyz; ``omega`` (T, N, 3) [rad/s] body frame;
            * ``rotor_speed`` (T, N, 4) [rad/s]; ``wrench`` (T, N, 4): thrust [N]
              and body torques [N m];
            * ``ref_pos`` (T, N, 3) [m], ``ref_vel`` (T, N, 3) [m/s],
              ``ref_acc`` (T, N, 3) [m/s^2], ``ref_yaw`` (T, N) [rad];
            * ``obstacle_pos``, ``obstacle_vel`` (T, M, 3) [m], [m/s];
              ``obstacle_radius`` (M,) [m]; ``target_pos`` (T, 3) [m] (NaN: none);
            * ``contact_obstacle``, ``contact_drone`` (T, N) bool;
            * ``drone_radius`` () [m]; ``scene_xml`` () str; ``meta`` () str (JSON);
            * in files written after mjswarm 0.2.0 (:data:`OPTIONAL`): ``contact_floor``,
              ``crashed`` (T, N) bool; ``clearance``, ``floor_clearance`` (T, N) [m]
              (``inf``: nothing within ``meta["clearance_range"]``);
            * with rotor dynamics, ``rotor_speed_actual`` (T, N, 4) [rad/s]; with sensors
              (:data:`ESTIMATE_KEYS`), the estimate ``est_pos``, ``est_quat``, ``est_vel``,
              ``est_omega`` beside the truth.
        meta: the parsed ``meta`` (see :mod:`mjswarm.io.record`): ``drone_names``,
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
    present = [k for k in OPTIONAL if k in arrays]
    if present and len(present) != len(OPTIONAL):
        lacking = next(k for k in OPTIONAL if k not in arrays)
        raise RecordingError(f"{p}: has {present[0]!r} but not {lacking!r}")
    motor_keys = [k for k in MOTOR_KEYS if k in arrays]
    estimate_keys = [k for k in ESTIMATE_KEYS if k in arrays]
    if estimate_keys and len(estimate_keys) != len(ESTIMATE_KEYS):
        lacking = next(k for k in ESTIMATE_KEYS if k not in arrays)
        raise RecordingError(f"{p}: has {estimate_keys[0]!r} but not {lacking!r}")
    expected = {**REQUIRED, **{k: OPTIONAL[k] for k in present}}
    expected.update({k: MOTOR_KEYS[k] for k in motor_keys})
    expected.update({k: ESTIMATE_KEYS[k] for k in estimate_keys})
    for key, (kind, ndim) in expected.items():
        arr = arrays[key]
        wrong_float = kind == "f" and arr.dtype != np.float64
        if arr.dtype.kind != kind or wrong_float or arr.ndim != ndim:
            raise RecordingError(
                f"{p}: key {key!r} has dtype {arr.dtype} and {arr.ndim} dims, "
                f"expected kind {kind!r} with {ndim}"
            )
    t = arrays["time"].shape[0]
    series = [k for k, (_, ndim) in REQUIRED.items() if ndim >= 1 and k not in _CONSTANT]
    series += present + motor_keys + estimate_keys
    for key in series:
        if arrays[key].shape[0] != t:
            raise RecordingError(
                f"{p}: key {key!r} has {arrays[key].shape[0]} samples, time has {t}"
            )
    meta.setdefault("truncated", False)
    if version == 1:
        arrays = _from_v1(arrays)
        meta = dict(meta, schema_version=SCHEMA_VERSION, converted_from=1)
        arrays["meta"] = np.array(json.dumps(meta))
    return Recording(arrays=arrays, meta=meta)
