"""Video overlays: fading trails, drone markers, the target, repulsion ellipsoids and a caption.

One :class:`Overlay` serves both ways of making pictures of a run:

- live video: pass :meth:`Overlay.decorate` as :class:`~mjswarm.viz.video.VideoHook`'s ``decorate``
  callback; it reads the :class:`~mjswarm.sim.simulation.Simulation` (never writes it);
- replay (:mod:`mjswarm.viz.replay`): call :meth:`Overlay.update` with the recorded sample, then
  :meth:`Overlay.draw` on the renderer's (or the interactive viewer's) ``mjvScene``.

What is drawn, as decorative geoms appended after the model's own (``scene.ngeom`` grows, never
past ``scene.maxgeom``: when space runs short, trails are thinned first, then dropped, then the
ellipsoids, the target and the markers, in that order):

- **trails**: each drone's path over the last ``trail_seconds``, as at most ``trail_segments``
  line segments per drone and ``trail_total`` in all (thinned evenly, whatever the run's
  length) whose alpha fades with age, one colour per drone (:func:`drone_colors`; the leader is
  magenta and ringed, followers take evenly spaced hues from yellow to blue, away from the
  orange of moving obstacles); when the frame's height is known (``frame_height``, as in a
  video), a run of segments that lies within ``trail_tolerance_px`` pixels of one straight
  chord is drawn as that chord (see :meth:`Overlay.draw`), at most ``trail_seconds /
  trail_fade_steps`` of the trail in one chord so the fade keeps its steps;
- **markers**: a translucent sphere on each drone whose radius grows with the distance to the
  camera, so drones a few pixels wide stay visible in wide shots; the leader's is ringed in
  white (a horizontal ring of line segments), so it reads at once whatever the colours;
- **target**: a ring around the target and an arrow pointing down at it (sized like the markers);
- **ellipsoids** (off by default): each drone's repulsion ellipsoid of the improved APF for its
  nearest obstacle (see :mod:`mjswarm.planning.apf`): centred on the drone, long axis along
  ``v_rel = v_drone - v_obstacle``, semi-axes ``(a, b, b)`` with ``b`` the inflated radius,
  ``c = min(k_v |v_rel|, c_max)`` and ``a = sqrt(b^2 + c^2)``; with the classic field it is the
  sphere of radius ``b``; with the field ``off`` nothing is drawn;
- **caption** (off by default): time, largest follower slot error and smallest obstacle
  clearance, drawn into the rendered RGB frame by :meth:`Overlay.annotate` (Pillow; MuJoCo's
  offscreen renderer has no text API). It runs after rendering, so live video needs a
  post-render callback in :class:`~mjswarm.viz.video.VideoHook` to call it.

Pure NumPy apart from the geom writing (MuJoCo is imported there, lazily, so that importing this
module does not choose an OpenGL backend). Units SI, world frame z up, drone axis first.
"""

from __future__ import annotations

import colorsys
import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mjswarm.planning.apf import FIELDS, APFSettings, ellipse_foci, inflated_radius

__all__ = ["Overlay", "apf_settings_from", "drone_colors"]

#: trail segments in all, shared by the drones (a 100-drone frame: 15 each) [-]
TRAIL_TOTAL = 1500
#: a trail's pixel tolerance: segments within this of one chord are drawn as the chord [px]
TRAIL_TOLERANCE_PX = 1.0
#: a merged trail chord covers at most 1/TRAIL_FADE_STEPS of the trail's time [-]
TRAIL_FADE_STEPS = 10


LEADER_RGB = (0.95, 0.1, 0.85)  # magenta: far in hue from the orange of moving obstacles
LEADER_RING_RGBA = (1.0, 1.0, 1.0, 0.95)
TARGET_RGBA = (0.1, 0.85, 0.2, 0.9)
#: follower hues (HSV), yellow to blue: away from orange obstacles (hue 0.05) and the leader
FOLLOWER_HUES = (0.17, 0.66)


def drone_colors(n: int, leader: int = 0) -> np.ndarray:
    """One RGBA colour per drone, shape ``(n, 4)`` float32 in [0, 1].

    The leader is magenta (:data:`LEADER_RGB`, hue 0.85); the followers take evenly spaced
    hues from yellow to blue (:data:`FOLLOWER_HUES`), so none of them is mistaken for the
    leader or for an orange (moving) obstacle.
    """
    out = np.ones((n, 4), dtype=np.float32)
    followers = [i for i in range(n) if i != leader]
    lo, hi = FOLLOWER_HUES
    hues = np.linspace(lo, hi, max(len(followers), 1)) if len(followers) > 1 else [0.5]
    for i, h in zip(followers, hues):
        out[i, :3] = colorsys.hsv_to_rgb(float(h), 0.8, 0.95)
    if 0 <= leader < n:
        out[leader, :3] = LEADER_RGB
    return out


def apf_settings_from(
    raw: APFSettings | Mapping[str, Any] | None, field: str | None = None
) -> APFSettings:
    """APFSettings from a mission's typed ``apf`` settings or a raw mapping (known keys only).

    Args:
        raw: the mission's ``apf`` settings or section (``None``: defaults).
        field: overrides ``raw['field']`` when given (e.g. the run's ``--apf`` choice).

    Invalid values fall back to the defaults: an overlay is a drawing aid, not a validator.
    """
    known = {f.name for f in dataclasses.fields(APFSettings)}
    if isinstance(raw, APFSettings):
        raw = dataclasses.asdict(raw)
    values = {k: v for k, v in dict(raw or {}).items() if k in known}
    if field is not None:
        values["field"] = field
    try:
        return APFSettings(**values)
    except Exception:  # noqa: BLE001 - the mission was validated by the run that recorded it
        return APFSettings(field=field) if field in FIELDS else APFSettings()


class _Trail:
    """Ring buffer of ``(time, positions (N, 3))`` samples, oldest first on read."""

    def __init__(self, n: int, capacity: int) -> None:
        self.n = n
        self.capacity = max(2, capacity)
        self.t = np.zeros(self.capacity)
        self.p = np.zeros((self.capacity, n, 3))
        self.count = 0
        self.head = 0  # next slot to write

    def clear(self) -> None:
        self.count = 0
        self.head = 0

    def push(self, t: float, p: np.ndarray) -> None:
        self.t[self.head] = t
        self.p[self.head] = p
        self.head = (self.head + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)

    def last_time(self) -> float:
        return float(self.t[(self.head - 1) % self.capacity]) if self.count else -math.inf

    def ordered(self) -> tuple[np.ndarray, np.ndarray]:
        idx = (self.head - self.count + np.arange(self.count)) % self.capacity
        return self.t[idx], self.p[idx]


class Overlay:
    """Decorations of a swarm video (see the module docstring for what is drawn).

    Args:
        n_drones: number of drones ``N``.
        leader: the leader's index (drawn in red).
        drone_radius: collision radius of a drone [m] (clearances, smallest marker).
        trail_seconds: length of the trails [s].
        trail_hz: trail samples per second of simulated time.
        trail_width_px: trail line width [px].
        trail_segments: at most this many line segments per drone's trail, however long the
            run (older samples are thinned evenly, the newest kept) [-].
        trail_total: at most this many trail segments in all, shared evenly by the drones
            (a large swarm gets shorter-stepped trails, not a slower video) [-].
        trail_tolerance_px: segments that lie within this many pixels of one chord are drawn
            as the chord (0: never merged) [px].
        trail_fade_steps: a merged chord covers at most ``trail_seconds / trail_fade_steps``
            of the trail, so the fade keeps at least this many steps [-].
        frame_height: the frame's height [px], for the pixel tolerance (0: unknown, nothing
            merged; :meth:`draw` may pass it per call).
        trails, markers, target, ellipsoids, text: which decorations to draw.
        apf: the field whose ellipsoids are drawn (default:
            :class:`~mjswarm.planning.apf.APFSettings`).
        formation_offsets: ``(N, 3)`` slots in the leader's yaw frame [m], for the slot error
            that :meth:`decorate` computes (replay passes ``slot_error`` itself).
        marker_scale: marker radius per metre of camera distance [-].
        title: an optional first caption line (e.g. the mission's name).
    """

    def __init__(
        self,
        n_drones: int,
        *,
        leader: int = 0,
        drone_radius: float = 0.3,
        trail_seconds: float = 15.0,
        trail_hz: float = 10.0,
        trail_width_px: float = 3.0,
        trail_segments: int = 30,
        trail_total: int = TRAIL_TOTAL,
        trail_tolerance_px: float = TRAIL_TOLERANCE_PX,
        trail_fade_steps: int = TRAIL_FADE_STEPS,
        frame_height: int = 0,
        trails: bool = True,
        markers: bool = True,
        target: bool = True,
        ellipsoids: bool = False,
        text: bool = False,
        apf: APFSettings | None = None,
        formation_offsets: np.ndarray | None = None,
        marker_scale: float = 0.012,
        title: str = "",
    ) -> None:
        if n_drones < 1:
            raise ValueError(f"n_drones must be >= 1, got {n_drones}")
        if not trail_seconds > 0 or not trail_hz > 0:
            raise ValueError("trail_seconds and trail_hz must be > 0")
        if int(trail_segments) < 1:
            raise ValueError(f"trail_segments must be >= 1, got {trail_segments}")
        if int(trail_fade_steps) < 1 or not trail_tolerance_px >= 0:
            raise ValueError("trail_fade_steps must be >= 1 and trail_tolerance_px >= 0")
        self.n = int(n_drones)
        self.leader = int(leader)
        self.drone_radius = float(drone_radius)
        self.trail_seconds = float(trail_seconds)
        self.trail_hz = float(trail_hz)
        self.trail_width_px = float(trail_width_px)
        self.trail_segments = int(trail_segments)
        self.trail_total = int(trail_total)
        self.trail_tolerance_px = float(trail_tolerance_px)
        self.trail_fade_steps = int(trail_fade_steps)
        self.frame_height = int(frame_height)
        self.trails, self.markers, self.target = trails, markers, target
        self.ellipsoids, self.text = ellipsoids, text
        self.apf = apf if apf is not None else APFSettings()
        self.offsets = None if formation_offsets is None else np.asarray(formation_offsets, float)
        self.marker_scale = float(marker_scale)
        self.title = title
        self.colors = drone_colors(self.n, self.leader)
        self._trail = _Trail(self.n, int(math.ceil(self.trail_seconds * self.trail_hz)) + 2)
        self.time = 0.0
        self.pos = np.zeros((self.n, 3))
        self.vel = np.zeros((self.n, 3))
        self.target_pos = np.full(3, np.nan)
        self.obstacle_pos = np.zeros((0, 3))
        self.obstacle_vel = np.zeros((0, 3))
        self.obstacle_radius = np.zeros(0)
        self.clearance: np.ndarray | None = None
        self.slot_error: np.ndarray | None = None

    # ------------------------------------------------------------------ state
    @classmethod
    def for_simulation(cls, sim: Any, **options: Any) -> Overlay:
        """An overlay set up from a :class:`~mjswarm.sim.simulation.Simulation` (for live video)."""
        mission = sim.mission
        options.setdefault("leader", int(mission.drones.leader))
        options.setdefault("drone_radius", float(sim.airframe.collision_radius))
        options.setdefault("formation_offsets", np.asarray(mission.formation.offsets, float))
        options.setdefault("apf", apf_settings_from(mission.apf_settings))
        options.setdefault("title", str(mission.name))
        return cls(sim.n, **options)

    def reset(self) -> None:
        """Forget the trails (time jumped, e.g. the replay was scrubbed back)."""
        self._trail.clear()

    def set_history(self, times: np.ndarray, pos: np.ndarray) -> None:
        """Replace the trails by recorded samples.

        Args:
            times: ``(K,)`` increasing sample times [s].
            pos: ``(K, N, 3)`` positions [m]; only the last ``trail_seconds`` are kept,
                thinned to ``trail_hz``.
        """
        self._trail.clear()
        t = np.asarray(times, dtype=np.float64)
        if t.size == 0:
            return
        keep = _thin(t, 1.0 / self.trail_hz)[-self._trail.capacity :]
        for i in keep:
            self._trail.push(float(t[i]), pos[i])

    def update(
        self,
        time: float,
        pos: np.ndarray,
        *,
        vel: np.ndarray | None = None,
        target_pos: np.ndarray | None = None,
        obstacle_pos: np.ndarray | None = None,
        obstacle_vel: np.ndarray | None = None,
        obstacle_radius: np.ndarray | None = None,
        slot_error: np.ndarray | None = None,
        clearance: np.ndarray | None = None,
    ) -> None:
        """Take the state of one instant.

        Args:
            time: simulation time [s]; a time earlier than the last one clears the trails.
            pos: ``(N, 3)`` drone positions [m].
            vel: ``(N, 3)`` drone velocities [m/s] (ellipsoids).
            target_pos: ``(3,)`` target position [m] (NaN or ``None``: no target).
            obstacle_pos, obstacle_vel: ``(M, 3)`` obstacle centres [m] and velocities [m/s].
            obstacle_radius: ``(M,)`` bounding-sphere radii [m].
            slot_error: ``(N,)`` distance of each drone to its formation slot [m] (caption).
            clearance: ``(N,)`` exact distance of each drone to its nearest obstacle surface
                [m] (caption; +inf beyond the measured range; ``None``: not shown).
        """
        p = np.asarray(pos, dtype=np.float64).reshape(self.n, 3)
        time = float(time)
        if time < self._trail.last_time() - 1e-9:
            self._trail.clear()
        if time - self._trail.last_time() >= 1.0 / self.trail_hz - 1e-9:
            self._trail.push(time, p)
        self.time = time
        self.pos = p.copy()
        self.vel = (
            np.zeros((self.n, 3)) if vel is None else np.asarray(vel, float).reshape(self.n, 3)
        )
        self.target_pos = (
            np.full(3, np.nan) if target_pos is None else np.asarray(target_pos, float)
        )
        if obstacle_pos is not None:
            self.obstacle_pos = np.asarray(obstacle_pos, dtype=np.float64).reshape(-1, 3)
            m = self.obstacle_pos.shape[0]
            self.obstacle_vel = (
                np.zeros((m, 3))
                if obstacle_vel is None
                else np.asarray(obstacle_vel, dtype=np.float64).reshape(m, 3)
            )
            if obstacle_radius is not None:
                self.obstacle_radius = np.asarray(obstacle_radius, dtype=np.float64).reshape(m)
            elif self.obstacle_radius.shape != (m,):
                self.obstacle_radius = np.zeros(m)
        self.slot_error = None if slot_error is None else np.asarray(slot_error, float)
        self.clearance = None if clearance is None else np.asarray(clearance, float)

    def decorate(self, scene: Any, sim: Any, *, hide_markers: tuple[int, ...] = ()) -> None:
        """:class:`~mjswarm.viz.video.VideoHook` callback: read ``sim``, then :meth:`draw`
        (``hide_markers`` as there)."""
        world = sim.world_state()
        pos = np.asarray(sim.pos)
        slot_error = None
        if self.offsets is not None and sim.last is not None:
            from mjswarm.io.metrics import slot_positions

            yaw = np.asarray(sim.last.reference.yaw, dtype=np.float64)[self.leader]
            slots = slot_positions(pos[None], np.array([yaw]), self.offsets, self.leader)[0]
            slot_error = np.linalg.norm(pos - slots, axis=1)
        self.update(
            sim.time,
            pos,
            vel=np.asarray(sim.vel),
            target_pos=world.target_pos,
            obstacle_pos=world.obstacle_pos,
            obstacle_vel=world.obstacle_vel,
            obstacle_radius=world.obstacle_radius,
            slot_error=slot_error,
            clearance=None
            if world.proximity is None
            else world.proximity.obstacles.nearest(self.n),
        )
        self.draw(scene, hide_markers=hide_markers)

    # ---------------------------------------------------------------- drawing
    def draw(
        self,
        scene: Any,
        *,
        camera_pos: np.ndarray | None = None,
        frame_height: int | None = None,
        hide_markers: tuple[int, ...] = (),
    ) -> int:
        """Append the decorations to ``scene`` (an ``mjvScene``); returns the geoms added.

        Args:
            scene: ``mujoco.Renderer.scene`` after ``update_scene``, or a viewer's ``user_scn``.
            camera_pos: ``(3,)`` camera position [m] for sizing markers; by default the
                scene's own camera (set by ``update_scene``).
            frame_height: the frame's height [px] (default :attr:`frame_height`). With it and
                the scene's camera frustum, the trails are drawn to ``trail_tolerance_px``:
                each span of a trail (one ``trail_seconds / trail_fade_steps`` time bin,
                :func:`trail_spans`) whose inner points all lie within that many pixels of
                the span's chord (:func:`trail_straight`) is drawn as that one chord.
            hide_markers: drones drawn without their marker (and the leader without its ring):
                the drone a close camera follows, which its own marker would hide.
        """
        import mujoco

        start = int(scene.ngeom)
        if camera_pos is None:
            cam = np.array([scene.camera[0].pos, scene.camera[1].pos], dtype=np.float64)
            camera_pos = cam.mean(axis=0)
        eye = np.asarray(camera_pos, dtype=np.float64)
        height = self.frame_height if frame_height is None else int(frame_height)
        px_per_rad = _focal_px(scene, height) if height > 0 else 0.0
        dist = np.linalg.norm(self.pos - eye, axis=1)  # (N,)
        w = _Writer(scene, mujoco)
        free = w.free()
        n_mark = self.n + _LEADER_RING if self.markers else 0
        has_target = self.target and bool(np.all(np.isfinite(self.target_pos)))
        n_target = _RING + 1 if has_target else 0
        n_ell = self.n if self._ellipsoids_on() else 0
        # what does not fit is left out, lowest priority first: trails, ellipsoids, target
        if n_mark + n_target + n_ell > free:
            n_ell = 0
        if n_mark + n_target > free:
            n_target = 0
        n_mark = min(n_mark, free)
        trail_budget = free - n_mark - n_target - n_ell
        if self.trails and trail_budget > 0:
            self._draw_trails(w, trail_budget, eye, px_per_rad)
        if n_ell:
            self._draw_ellipsoids(w)
        if n_target:
            d_t = float(np.linalg.norm(self.target_pos - eye))
            self._draw_target(w, max(0.6, 1.6 * self.marker_scale * d_t))
        if n_mark:
            radius = np.maximum(1.3 * self.drone_radius, self.marker_scale * dist)
            radius[self.leader] *= 1.25
            hidden = set(int(i) for i in hide_markers)
            for i in range(min(n_mark, self.n)):
                if i in hidden:
                    continue
                rgba = self.colors[i].copy()
                rgba[3] = 0.45
                w.sphere(self.pos[i], radius[i], rgba)
            if 0 <= self.leader < self.n and n_mark > self.n and self.leader not in hidden:
                ring = _ring(self.pos[self.leader], 1.35 * radius[self.leader], _LEADER_RING)
                rgba = np.array(LEADER_RING_RGBA, dtype=np.float32)
                for s in range(_LEADER_RING):
                    w.line(ring[s], ring[s + 1], self.trail_width_px + 1.0, rgba)
        return int(scene.ngeom) - start

    def _ellipsoids_on(self) -> bool:
        return self.ellipsoids and self.apf.field != "off" and self.obstacle_pos.shape[0] > 0

    def _draw_trails(self, w: _Writer, budget: int, eye: np.ndarray, px_per_rad: float) -> None:
        times, hist = self._trail.ordered()
        if times.size and self.time - times[-1] > 1e-9:
            times = np.append(times, self.time)
            hist = np.concatenate([hist, self.pos[None]], axis=0)
        keep = times >= self.time - self.trail_seconds - 1e-9
        times, hist = times[keep], hist[keep]
        segs = times.size - 1
        if segs < 1:
            return
        per_drone = min(budget, self.trail_total) // self.n
        per_drone = min(per_drone, self.trail_segments)
        if per_drone < 1:
            return
        if segs > per_drone:  # thin evenly, keep the newest point
            stride = int(math.ceil(segs / per_drone))
            idx = np.arange(times.size - 1, -1, -stride)[::-1]
            if idx[0] != 0 and idx.size <= per_drone:
                idx = np.insert(idx, 0, 0)
            times, hist = times[idx], hist[idx]
        age = self.time - 0.5 * (times[1:] + times[:-1])
        alpha = np.clip(0.9 * (1.0 - age / self.trail_seconds), 0.05, 0.9)
        moved = np.any(hist[1:] != hist[:-1], axis=2)  # (S, N): zero-length segments skipped
        nseg = times.size - 1
        single = moved  # (S, N): segments drawn one by one
        chords = np.zeros((0, self.n), dtype=bool)
        bounds, chord_alpha = np.zeros(1, dtype=np.intp), np.zeros(0)
        if px_per_rad > 0 and self.trail_tolerance_px > 0 and times.size > 2:
            step = self.trail_seconds / self.trail_fade_steps
            bounds = trail_spans(times, step)
            straight = trail_straight(hist, bounds, eye, self.trail_tolerance_px / px_per_rad)
            span_of = np.searchsorted(bounds, np.arange(nseg), side="right") - 1  # (S,)
            moved_span = np.zeros_like(straight)
            np.logical_or.at(moved_span, span_of, moved)
            chords = straight & moved_span  # (spans, N): drawn as one chord each
            single = moved & ~straight[span_of]
            mid = 0.5 * (times[bounds[:-1]] + times[bounds[1:]])
            chord_alpha = np.clip(0.9 * (1.0 - (self.time - mid) / self.trail_seconds), 0.05, 0.9)
        # every line as (drone, start sample, end sample, alpha), drone by drone, oldest first
        di, si = np.nonzero(single.T)
        start, end, alphas, drones = [si], [si + 1], [alpha[si]], [di]
        if chords.size:
            dc, kc = np.nonzero(chords.T)
            start.append(bounds[kc])
            end.append(bounds[kc + 1])
            alphas.append(chord_alpha[kc])
            drones.append(dc)
        d, a, b = np.concatenate(drones), np.concatenate(start), np.concatenate(end)
        order = np.lexsort((a, d))
        d, a, b, al = d[order], a[order], b[order], np.concatenate(alphas)[order]
        rgba = self.colors[d].copy()
        rgba[:, 3] = al
        w.lines(hist[a, d], hist[b, d], self.trail_width_px, rgba)

    def _draw_target(self, w: _Writer, radius: float) -> None:
        c = self.target_pos
        ring = _ring(c, radius, _RING)
        rgba = np.array(TARGET_RGBA, dtype=np.float32)
        for s in range(_RING):
            w.line(ring[s], ring[s + 1], self.trail_width_px + 1.0, rgba)
        top = c + np.array([0.0, 0.0, 3.0 * radius])
        w.arrow(top, c + np.array([0.0, 0.0, 0.6 * radius]), 0.25 * radius, rgba)

    def _draw_ellipsoids(self, w: _Writer) -> None:
        o = self.obstacle_pos
        gap = np.linalg.norm(self.pos[:, None] - o[None], axis=-1) - self.obstacle_radius[None]
        j = np.argmin(gap, axis=1)  # nearest obstacle of each drone, (N,)
        b = inflated_radius(
            self.obstacle_radius[j], drone_radius=self.drone_radius, settings=self.apf
        )
        if self.apf.field == "classic":
            axis, a = np.zeros((self.n, 3)), b
        else:
            rel = (self.vel - self.obstacle_vel[j])[:, None, :]  # (N, 1, 3)
            ell = ellipse_foci(self.pos, rel, b[:, None], settings=self.apf)
            axis, a = ell.axis[:, 0], ell.a[:, 0]
        mats = _frames_along(axis)
        for i in range(self.n):
            rgba = self.colors[i].copy()
            rgba[3] = 0.15
            w.ellipsoid(self.pos[i], np.array([a[i], b[i], b[i]]), mats[i], rgba)

    # ----------------------------------------------------------------- caption
    def caption(self) -> list[str]:
        """The caption's lines for the current state."""
        lines = [self.title] if self.title else []
        lines.append(f"t = {self.time:7.2f} s")
        followers = [i for i in range(self.n) if i != self.leader]
        if self.slot_error is not None and followers:
            lines.append(f"slot error max {np.max(self.slot_error[followers]):6.2f} m")
        if self.obstacle_pos.shape[0] and self.clearance is not None:
            # the exact surface distance (the geometry query's), never a bounding sphere's
            clear = float(np.min(self.clearance))
            text = f"{clear:6.2f} m" if np.isfinite(clear) else "  far"
            lines.append(f"clearance min  {text}")
        return lines

    def annotate(self, frame: np.ndarray, caption: Any = None) -> np.ndarray:
        """The RGB frame ``(H, W, 3)`` uint8 with the caption drawn top left (if ``text``).

        Args:
            frame: the rendered frame (top row first).
            caption: the lines to draw, as :meth:`caption` returned them at the frame's
                instant (a video's render thread draws after the state moved on); anything
                else (e.g. a simulation) means the current :meth:`caption`.
        """
        if not self.text:
            return frame
        lines = (
            list(caption)
            if isinstance(caption, (list, tuple)) and all(isinstance(c, str) for c in caption)
            else self.caption()
        )
        from PIL import Image, ImageDraw, ImageFont

        img = Image.fromarray(np.ascontiguousarray(frame))
        h = img.height
        size = max(9, h // 30)
        try:
            font: Any = ImageFont.load_default(size=size)
        except TypeError:  # Pillow < 10.1
            font = ImageFont.load_default()
        draw = ImageDraw.Draw(img, "RGBA")
        pad = max(2, size // 3)
        boxes = [draw.textbbox((0, 0), s, font=font) for s in lines]
        width = max(bx[2] for bx in boxes) + 2 * pad
        step = int(size * 1.25)
        draw.rectangle((0, 0, width, step * len(lines) + 2 * pad), fill=(0, 0, 0, 140))
        for row, s in enumerate(lines):
            draw.text((pad, pad + row * step), s, font=font, fill=(255, 255, 255, 255))
        return np.asarray(img)


_RING = 24  # segments of the target ring
_LEADER_RING = 16  # segments of the leader's ring


def _ring(centre: np.ndarray, radius: float, segments: int) -> np.ndarray:
    """``(segments + 1, 3)`` points of a horizontal circle (the first repeated at the end)."""
    ang = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    return np.asarray(centre, float) + radius * np.stack(
        [np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1
    )


class _Writer:
    """Appends decorative geoms to an ``mjvScene`` without passing ``maxgeom``."""

    def __init__(self, scene: Any, mujoco: Any) -> None:
        self.scene = scene
        self.mj = mujoco
        self._eye = np.eye(3).ravel()
        self._zero = np.zeros(3)

    def free(self) -> int:
        return int(self.scene.maxgeom) - int(self.scene.ngeom)

    def _next(
        self, kind: int, size: np.ndarray, pos: np.ndarray, mat: np.ndarray, rgba: Any
    ) -> Any:
        if self.scene.ngeom >= self.scene.maxgeom:
            return None
        g = self.scene.geoms[self.scene.ngeom]
        self.mj.mjv_initGeom(g, kind, size, pos, mat, np.asarray(rgba, dtype=np.float32))
        g.category = self.mj.mjtCatBit.mjCAT_DECOR
        self.scene.ngeom += 1
        return g

    def sphere(self, pos: np.ndarray, radius: float, rgba: Any) -> bool:
        size = np.array([radius, radius, radius])
        return self._next(self.mj.mjtGeom.mjGEOM_SPHERE, size, pos, self._eye, rgba) is not None

    def ellipsoid(self, pos: np.ndarray, size: np.ndarray, mat: np.ndarray, rgba: Any) -> bool:
        return self._next(self.mj.mjtGeom.mjGEOM_ELLIPSOID, size, pos, mat, rgba) is not None

    def line(self, a: np.ndarray, b: np.ndarray, width_px: float, rgba: Any) -> bool:
        kind = self.mj.mjtGeom.mjGEOM_LINE
        g = self._next(kind, self._zero, self._zero, self._eye, rgba)
        if g is None:
            return False
        self.mj.mjv_connector(g, kind, width_px, a, b)
        return True

    def lines(self, a: np.ndarray, b: np.ndarray, width_px: float, rgba: np.ndarray) -> int:
        """Line segments ``a[k] -> b[k]`` (``(M, 3)``) coloured ``rgba[k]``, as many as fit."""
        mj, scene = self.mj, self.scene
        kind = mj.mjtGeom.mjGEOM_LINE
        decor = mj.mjtCatBit.mjCAT_DECOR
        start = int(scene.ngeom)
        m = min(a.shape[0], int(scene.maxgeom) - start)
        geoms = scene.geoms
        colours = np.asarray(rgba, dtype=np.float32)
        zero, eye = self._zero, self._eye
        init, connect = mj.mjv_initGeom, mj.mjv_connector
        for k in range(m):
            g = geoms[start + k]
            init(g, kind, zero, zero, eye, colours[k])
            g.category = decor
            connect(g, kind, width_px, a[k], b[k])
        scene.ngeom = start + m
        return m

    def arrow(self, a: np.ndarray, b: np.ndarray, width: float, rgba: Any) -> bool:
        kind = self.mj.mjtGeom.mjGEOM_ARROW
        g = self._next(kind, self._zero, self._zero, self._eye, rgba)
        if g is None:
            return False
        self.mj.mjv_connector(g, kind, width, a, b)
        return True


def _focal_px(scene: Any, height: int) -> float:
    """Pixels per radian at the image centre of ``scene``'s camera for a ``height`` px frame.

    0 when the scene has no perspective camera frustum (e.g. a viewer's user scene).
    """
    cam = scene.camera[0]
    span = float(cam.frustum_top) - float(cam.frustum_bottom)
    if cam.orthographic or not span > 0 or not float(cam.frustum_near) > 0:
        return 0.0
    return float(height) * float(cam.frustum_near) / span


def trail_spans(times: np.ndarray, step: float) -> np.ndarray:
    """Indices splitting trail samples ``times`` into spans of one ``step``-long time bin each.

    The bins are fixed in time (``floor(t / step)``), so a span keeps its samples while the
    trail ages; the spans share their end points: span ``k`` runs from ``bounds[k]`` to
    ``bounds[k + 1]``. The first and last samples are always bounds.
    """
    t = np.asarray(times, dtype=np.float64)
    bins = np.floor(t / step + 1e-9)
    inner = np.flatnonzero(bins[1:] != bins[:-1]) + 1
    bounds = np.concatenate([[0], inner, [t.size - 1]])
    return np.unique(bounds)


def trail_straight(
    hist: np.ndarray, bounds: np.ndarray, eye: np.ndarray, tol_rad: float
) -> np.ndarray:
    """``(spans, N)``: which spans of each drone's trail are straight to ``tol_rad``.

    A span is straight when every one of its inner samples lies within ``tol_rad`` times its
    own distance from the camera ``eye`` (that is, within ``tol_rad`` radians of view, the
    pixel tolerance over the focal length) of the span's chord (the segment from its first
    to its last sample). Spans without inner samples are straight.

    Args:
        hist: ``(K, N, 3)`` trail samples [m], oldest first.
        bounds: span bounds from :func:`trail_spans`.
        eye: ``(3,)`` camera position [m].
        tol_rad: angular tolerance [rad].
    """
    k = hist.shape[0]
    span_of = np.searchsorted(bounds, np.arange(k), side="right") - 1  # span of each sample
    inner = np.ones(k, dtype=bool)
    inner[bounds] = False
    j = np.flatnonzero(inner)
    nspan = bounds.size - 1
    if j.size == 0:
        return np.ones((nspan, hist.shape[1]), dtype=bool)
    sj = span_of[j]
    a, b = hist[bounds[sj]], hist[bounds[sj + 1]]  # (J, N, 3) chord ends
    p = hist[j]
    ab = b - a
    ll = np.einsum("jnc,jnc->jn", ab, ab)
    u = np.clip(np.einsum("jnc,jnc->jn", p - a, ab) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    off = np.linalg.norm(p - (a + u[..., None] * ab), axis=2)  # (J, N) distance to chord
    reach = tol_rad * np.linalg.norm(p - np.asarray(eye, dtype=np.float64), axis=2)
    bad = np.zeros((nspan, hist.shape[1]), dtype=bool)
    np.logical_or.at(bad, sj, off > reach)
    return ~bad


def _thin(t: np.ndarray, step: float) -> np.ndarray:
    """Indices of samples of increasing ``t`` at least ``step`` apart, the last one included."""
    if t.size == 0:
        return np.zeros(0, dtype=int)
    bins = np.floor((t - t[-1]) / step + 1e-9)  # the last sample opens its own bin
    _, first = np.unique(bins[::-1], return_index=True)
    return np.sort(t.size - 1 - first)


def _frames_along(axis: np.ndarray) -> np.ndarray:
    """Row-major rotation matrices ``(N, 9)`` whose x column is ``axis`` ``(N, 3)``.

    Rows with a zero axis get the identity.
    """
    n = axis.shape[0]
    x = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(x, axis=1)
    ok = norm > 1e-12
    x = np.where(ok[:, None], x / np.where(ok, norm, 1.0)[:, None], [1.0, 0.0, 0.0])
    helper = np.where((np.abs(x[:, 2]) < 0.9)[:, None], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    z = np.cross(x, y)
    mats = np.stack([x, y, z], axis=2)  # columns are the local axes
    mats[~ok] = np.eye(3)
    return mats.reshape(n, 9)
