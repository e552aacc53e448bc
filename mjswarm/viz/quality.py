"""Render presets, the render-only model copy, drone colours on the airframe and level of detail.

Three presets (:data:`QUALITIES`; ``--quality`` on ``sim`` and ``replay``, mission key
``render.quality``, default ``normal``) set MuJoCo's own visual quality:

- ``numslices`` / ``numstacks``: the tessellation of MuJoCo's built-in primitives (spheres,
  cylinders, capsules, ellipsoids), made once when the OpenGL context is created;
- ``offsamples``: multisampling of the offscreen buffer (anti-aliasing; on software OpenGL it
  is the largest single cost);
- ``shadowsize``: the shadow map's side [texels]; ``shadows`` turns the sun's shadow map on
  (``mjRND_SHADOW``); no preset does: on software OpenGL it cost 1.4x (1024 map) to 2.3x (2048)
  the frame time of ``normal``, so the presets use blob shadows; a custom
  :class:`RenderQuality` may turn it on;
- ``reflection``: the reflection pass (``mjRND_REFLECTION``; the project's floor reflects
  nothing, so every preset has it off);
- ``blob_shadows``: a soft dark disc on the floor under each drone, fading with height (one
  geom per drone, far cheaper than a shadow map on software OpenGL), so that height reads;
- ``lod_px``: level of detail: a drone whose span (twice the collision radius) covers fewer
  pixels than this at the frame's camera loses its small parts (motors, propeller discs,
  canopy) and keeps hub and arms, the parts that show at that size, drawn as cheaper shapes
  (the arms as boxes, the hub as an ellipsoid: :func:`cheap_shapes`) (0: always full detail);
- ``cull_px``: obstacles (and the target) are left out of a frame where they cannot show
  (:class:`ViewCull`): wholly outside the camera's view (when the preset casts no shadow map
  and has no reflections, whose off-screen objects could show), or covering fewer pixels
  than this (their bounding sphere's diameter; 0: never for size). MuJoCo tessellates every
  primitive of a context alike (``numslices``/``numstacks``), so a far obstacle cannot be
  drawn with fewer triangles than a near one without meshes; an obstacle is one primitive
  (or one mesh per convex part) already.

Everything here acts on a *copy* of the model (:func:`render_model`): the simulated model is
never touched, so physics, recordings and scene files are the same whatever the preset.
In that copy the sun casts shadows (when the preset has them), each drone's canopy takes the
drone's overlay colour (:func:`mjswarm.viz.overlay.drone_colors`; the leader magenta), so a
drone reads as itself in the video even without markers, and the propeller discs are drawn
light (the front one red) so that they show against the dark floor.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjswarm.errors import ConfigError

__all__ = [
    "QUALITIES",
    "DroneLOD",
    "RenderQuality",
    "ViewCull",
    "outside_view",
    "add_blob_shadows",
    "apply_flags",
    "quality",
    "render_model",
]


@dataclass(frozen=True)
class RenderQuality:
    """One render preset (see the module docstring for each field)."""

    name: str
    numslices: int
    numstacks: int
    offsamples: int
    shadowsize: int
    shadows: bool
    reflection: bool
    lod_px: float
    blob_shadows: bool
    cull_px: float = 1.0


#: the presets, cheapest first; ``normal`` is the default
QUALITIES: dict[str, RenderQuality] = {
    "draft": RenderQuality("draft", 10, 5, 0, 1024, False, False, 24.0, False, 2.0),
    "normal": RenderQuality("normal", 20, 10, 0, 1024, False, False, 16.0, True, 1.0),
    "high": RenderQuality("high", 28, 16, 4, 1024, False, False, 8.0, True, 0.5),
}
DEFAULT_QUALITY = "normal"


def quality(name: str | RenderQuality | None) -> RenderQuality:
    """The preset called ``name`` (``None``: the default).

    Raises:
        ConfigError: an unknown name, listing the valid ones.
    """
    if isinstance(name, RenderQuality):
        return name
    key = DEFAULT_QUALITY if name is None else str(name)
    if key not in QUALITIES:
        raise ConfigError(f"unknown render quality {key!r}; valid: {', '.join(QUALITIES)}")
    return QUALITIES[key]


def render_model(
    model: Any,
    preset: RenderQuality,
    *,
    colors: np.ndarray | None = None,
) -> Any:
    """A copy of ``model`` with the preset's visual settings, for rendering only.

    Under directional light only (every scene the builder writes), flat faces are drawn with
    few quads (:func:`_coarsen_flat_surfaces`): the same picture, far fewer triangles.

    Args:
        model: the simulated ``MjModel`` (not modified).
        preset: the render preset.
        colors: ``(N, 4)`` drone colours; each drone's canopy takes its colour (drones are
            bodies ``1..N``; airframes without a ``canopy`` geom keep their colours).
    """
    m = copy.copy(model)  # mj_copyModel: same layout, so the simulation's MjData fits it
    q = m.vis.quality
    q.numslices, q.numstacks = preset.numslices, preset.numstacks
    q.offsamples = preset.offsamples
    q.shadowsize = preset.shadowsize
    # near clipping plane at most NEAR_CLIP metres (MuJoCo scales it by the extent, which for
    # a large arena puts it metres away and cuts a close camera's view of the drone)
    extent = max(float(m.stat.extent), 1e-9)
    m.vis.map.znear = min(float(m.vis.map.znear), NEAR_CLIP / extent)
    if _directional_only(m):
        _coarsen_flat_surfaces(m)
    if preset.shadows and m.nlight:
        m.light_castshadow[:] = 0
        m.light_castshadow[_sun(m)] = 1
    else:
        m.light_castshadow[:] = 0
    if colors is not None:
        for i, gid in _canopies(m, len(colors)):
            m.geom_rgba[gid] = colors[i]
        for gid, front in _props(m, len(colors)):
            m.geom_rgba[gid] = PROP_FRONT_RGBA if front else PROP_RGBA
    return m


#: a plane of the render copy is drawn as at most (PLANE_GRID + 2)^2 quads (MuJoCo pads the
#: grid with one row each side); its grid spacing (``size[2]``) is raised to match
PLANE_GRID = 4


def _directional_only(m: Any) -> bool:
    """Every light of ``m`` is directional (the headlight always is).

    Then OpenGL's per-vertex lighting is the same at every vertex of a flat face (direction
    and normal are fixed) but for the specular term, which MuJoCo lights for a local viewer;
    on the floor's material it is too faint to show, so a flat face looks the same drawn as
    one quad or as many (a test renders both and compares).
    """
    import mujoco

    return bool(np.all(np.asarray(m.light_type) == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL))


def _coarsen_flat_surfaces(m: Any) -> None:
    """Draw flat faces with few quads: boxes with one per face, planes on a coarse grid.

    MuJoCo subdivides a box face into ``numquads`` x ``numquads`` quads (4 x 4 by default)
    and a plane into squares of side ``2 size[2]`` (the floor's ``size[2] = 1``: 126 x 126
    quads, 32,000 triangles a frame on a 250 m floor, the largest single vertex load of the
    hexagon frame). Under directional light only, the picture is the same either way (within
    a level or two of 255, :func:`_directional_only`).
    """
    import mujoco

    m.vis.quality.numquads = 1
    for g in np.flatnonzero(np.asarray(m.geom_type) == mujoco.mjtGeom.mjGEOM_PLANE):
        half = float(max(m.geom_size[g, 0], m.geom_size[g, 1]))
        if half > 0:  # an infinite plane's grid follows zfar and the texture instead
            m.geom_size[g, 2] = max(float(m.geom_size[g, 2]), half / PLANE_GRID)


def apply_flags(scene: Any, preset: RenderQuality) -> None:
    """Set an ``mjvScene``'s shadow and reflection flags from the preset."""
    import mujoco

    flags = mujoco.mjtRndFlag
    scene.flags[flags.mjRND_SHADOW] = int(preset.shadows)
    scene.flags[flags.mjRND_REFLECTION] = int(preset.reflection)


#: the render copy's near clipping distance, at most [m]
NEAR_CLIP = 0.2

#: blob shadow colour (alpha at the floor) and the height [m] over which it fades to half
SHADOW_RGBA = (0.0, 0.0, 0.0, 0.45)
SHADOW_FADE = 20.0


def add_blob_shadows(scene: Any, pos: np.ndarray, radius: float, floor_z: float = 0.0) -> int:
    """Append one flat dark disc per drone on the floor below it; returns the discs added.

    Disc radius ``radius`` [m]; alpha ``0.45 / (1 + h / 20 m)`` at height ``h`` above the floor
    (a drone on the floor casts the darkest one). Drones below the floor get none. Each disc is
    an ellipsoid 4 mm thick: black, so unlit and unshaded, it looks like a flat cylinder with
    half the triangles (a closed cylinder is its side and two capped disks), drawn twice as
    every translucent geom is.
    """
    import mujoco

    p = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
    h = p[:, 2] - floor_z
    added = 0
    mat = np.eye(3).ravel()
    size = np.array([radius, radius, 0.002])
    for i in range(p.shape[0]):
        if h[i] < 0 or scene.ngeom >= scene.maxgeom:
            continue
        g = scene.geoms[scene.ngeom]
        rgba = np.array(SHADOW_RGBA, dtype=np.float32)
        rgba[3] = SHADOW_RGBA[3] / (1.0 + h[i] / SHADOW_FADE)
        centre = np.array([p[i, 0], p[i, 1], floor_z + 0.02])
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ELLIPSOID, size, centre, mat, rgba)
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        g.emission = 0.0
        g.specular = 0.0
        g.shininess = 0.0
        scene.ngeom += 1
        added += 1
    return added


def _sun(m: Any) -> int:
    import mujoco

    lid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, "sun")
    return lid if lid >= 0 else 0


def _drone_bodies(m: Any, n: int) -> range:
    return range(1, min(n, m.nbody - 1) + 1)


#: propeller discs in a video: light, so that they show against the dark floor; the front
#: one (``prop1``, on body +x) red, so that the heading reads
PROP_RGBA = (0.85, 0.86, 0.9, 0.6)
PROP_FRONT_RGBA = (0.95, 0.25, 0.2, 0.7)


def _props(m: Any, n: int) -> list[tuple[int, bool]]:
    out = []
    for body in _drone_bodies(m, n):
        for gid in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body]):
            name = m.geom(gid).name
            tail = name.rsplit("/", 1)[-1]
            if tail.startswith("prop") and tail[4:].isdigit():
                out.append((gid, tail == "prop1"))
    return out


def _canopies(m: Any, n: int) -> list[tuple[int, int]]:
    out = []
    for i, body in enumerate(_drone_bodies(m, n)):
        for gid in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body]):
            if m.geom(gid).name.endswith("canopy"):
                out.append((i, gid))
    return out


#: airframe parts that stay when a drone is drawn coarse (name suffixes)
CORE_PARTS = ("hub", "arm_x", "arm_y")


class DroneLOD:
    """Per-frame level of detail of the drones of a render model.

    The detail geoms of drone ``i`` (visual geoms of its body other than :data:`CORE_PARTS`)
    are hidden, by setting their alpha to 0 in the render model (MuJoCo then leaves them out
    of the scene), when the drone's span covers fewer than ``lod_px`` pixels; all its visual
    geoms are hidden when :meth:`apply` is told the drone is out of view.

    Args:
        model: the render model (from :func:`render_model`; modified per frame).
        n: number of drones (bodies ``1..n``).
        span: a drone's size [m] (twice the collision radius).
        lod_px: the threshold [px] (0: always full detail).
    """

    def __init__(self, model: Any, n: int, *, span: float, lod_px: float) -> None:
        self.model = model
        self.span = float(span)
        self.lod_px = float(lod_px)
        detail: list[list[int]] = []
        core: list[list[int]] = []
        for body in _drone_bodies(model, n):
            d: list[int] = []
            c: list[int] = []
            for gid in range(
                model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body]
            ):
                if model.geom_contype[gid] != 0 or model.geom_conaffinity[gid] != 0:
                    continue  # the collision geom: never drawn in a video (its group is off)
                (c if model.geom(gid).name.endswith(CORE_PARTS) else d).append(gid)
            detail.append(d)
            core.append(c)
        self.n = len(detail)
        #: (N,) radius about the body's origin that holds every visual geom of the drone [m]
        self.bound = np.array(
            [
                max(
                    (float(np.linalg.norm(model.geom_pos[g])) + float(model.geom_rbound[g]))
                    for g in d + c
                )
                if d + c
                else 0.0
                for d, c in zip(detail, core)
            ]
        )
        self.ids, self.has = _padded(detail)
        self.core_ids, self.has_core = _padded(core)
        self.alpha = model.geom_rgba[self.ids, 3].copy() if self.ids.size else np.zeros((0, 0))
        self.core_alpha = (
            model.geom_rgba[self.core_ids, 3].copy() if self.core_ids.size else np.zeros((0, 0))
        )
        self.coarse = np.zeros(self.ids.shape[0], dtype=bool)
        self._detail_off = np.zeros(self.ids.shape[0], dtype=bool)
        self.out = np.zeros(self.n, dtype=bool)
        # the core parts of a coarse drone as cheaper primitives (see :func:`cheap_shapes`)
        if self.core_ids.size:
            self.core_type = np.asarray(model.geom_type)[self.core_ids].copy()
            self.core_size = np.asarray(model.geom_size)[self.core_ids].copy()
        else:
            self.core_type = np.zeros((0, 0), dtype=np.int32)
            self.core_size = np.zeros((0, 0, 3))
        self.cheap_type, self.cheap_size = cheap_shapes(self.core_type, self.core_size)
        self._cheap = np.zeros(self.core_ids.shape[0], dtype=bool)

    def pixels(self, pos: np.ndarray, eye: np.ndarray, fovy_deg: float, height: int) -> np.ndarray:
        """Span of each drone on screen [px] for drones at ``pos`` ``(N, 3)``."""
        dist = np.maximum(np.linalg.norm(np.asarray(pos) - eye, axis=1), 1e-6)
        focal = 0.5 * height / math.tan(math.radians(0.5 * fovy_deg))
        return self.span * focal / dist

    def apply(
        self,
        pos: np.ndarray,
        eye: np.ndarray,
        fovy_deg: float,
        height: int,
        out: np.ndarray | None = None,
    ) -> int:
        """Hide or show detail by distance; returns the number of drones drawn coarse.

        Args:
            pos: ``(N, 3)`` drone positions [m].
            eye: ``(3,)`` camera position [m].
            fovy_deg: the camera's vertical field of view [deg].
            height: the frame's height [px].
            out: ``(N,)`` drones wholly out of view (all their geoms hidden; default none).
        """
        out = np.zeros(self.n, dtype=bool) if out is None else np.asarray(out, dtype=bool)
        rgba = self.model.geom_rgba
        if self.core_ids.size and not np.array_equal(out, self.out):
            rgba[self.core_ids, 3] = np.where(out[self.has_core][:, None], 0.0, self.core_alpha)
        self.out = out.copy()
        if self.lod_px > 0:
            small = self.pixels(np.asarray(pos)[: self.n], eye, fovy_deg, height) < self.lod_px
        else:
            small = np.zeros(self.n, dtype=bool)
        cheap = small[self.has_core]
        if self.core_ids.size and not np.array_equal(cheap, self._cheap):
            self.model.geom_type[self.core_ids] = np.where(
                cheap[:, None], self.cheap_type, self.core_type
            )
            self.model.geom_size[self.core_ids] = np.where(
                cheap[:, None, None], self.cheap_size, self.core_size
            )
            self._cheap = cheap
        if not self.ids.size:
            return 0
        coarse = small[self.has]
        off = coarse | out[self.has]
        if not np.array_equal(off, self._detail_off):
            rgba[self.ids, 3] = np.where(off[:, None], 0.0, self.alpha)
            self._detail_off = off
        self.coarse = coarse
        return int(coarse.sum())


def cheap_shapes(types: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The primitives a coarse drone's core parts are drawn as, and their sizes.

    A capsule (radius ``r``, half-length ``l``) becomes the box ``(r, r, l + r)`` that holds
    it, a cylinder (radius ``r``, half-height ``h``) the ellipsoid ``(r, r, h)``, with its
    silhouette from above; other types stay. At the size of a coarse drone (its span under
    ``lod_px``: an arm under a pixel wide, the hub a few pixels) they look the same, and MuJoCo
    draws a box with 12 triangles (one quad a face, :func:`render_model` under directional
    light; 192 otherwise) and an ellipsoid with ``2 numslices (numstacks - 1)`` (360 at
    ``normal``), where a capsule or a closed cylinder takes ``4 numslices numstacks - 2
    numslices`` (760 at ``normal``).

    Args:
        types: model geom types (any shape).
        sizes: the matching ``geom_size`` rows (``types.shape + (3,)``).
    """
    import mujoco

    g = mujoco.mjtGeom
    t = np.asarray(types)
    z = np.asarray(sizes, dtype=np.float64)
    cap, cyl = t == int(g.mjGEOM_CAPSULE), t == int(g.mjGEOM_CYLINDER)
    new_t = np.where(cap, int(g.mjGEOM_BOX), np.where(cyl, int(g.mjGEOM_ELLIPSOID), t))
    r, half = z[..., 0], z[..., 1]
    box = np.stack([r, r, half + r], axis=-1)
    ell = np.stack([r, r, half], axis=-1)
    new_z = np.where(cap[..., None], box, np.where(cyl[..., None], ell, z))
    return new_t.astype(t.dtype), new_z


def _padded(rows: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    """The non-empty ``rows`` as one ``(R, W)`` array (each padded with its first id, a
    harmless repeat) and which rows were non-empty."""
    width = max((len(r) for r in rows), default=0)
    ids = np.array([r + [r[0]] * (width - len(r)) for r in rows if r], dtype=np.intp)
    return ids.reshape(-1, width) if ids.size else np.zeros((0, 0), dtype=np.intp), np.array(
        [bool(r) for r in rows], dtype=bool
    )


def outside_view(
    centres: np.ndarray, radius: np.ndarray | float, cam: Any, aspect: float
) -> np.ndarray:
    """``(M,)`` which spheres lie wholly outside one of the six planes of ``cam``'s frustum.

    Args:
        centres: ``(M, 3)`` sphere centres [m].
        radius: their radii [m] (one or ``(M,)``).
        cam: an ``mjvGLCamera`` (``scene.camera[0]`` after ``mjv_updateCamera``): eye, axes
            and frustum at the near plane.
        aspect: the frame's width over its height (the frustum's half-width follows from it
            when the camera leaves it 0, as ``mjr_render`` does).

    All false for an orthographic or degenerate camera.
    """
    rel = np.asarray(centres, dtype=np.float64).reshape(-1, 3) - np.asarray(cam.pos, float)
    fwd = np.asarray(cam.forward, dtype=np.float64)
    up = np.asarray(cam.up, dtype=np.float64)
    x, y, z = rel @ np.cross(fwd, up), rel @ up, rel @ fwd
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), z.shape)
    near, far = float(cam.frustum_near), float(cam.frustum_far)
    bottom, top = float(cam.frustum_bottom), float(cam.frustum_top)
    out = np.zeros(z.shape, dtype=bool)
    if cam.orthographic or not top > bottom or not near > 0:
        return out
    half = float(cam.frustum_width) or 0.5 * aspect * (top - bottom)
    centre = float(cam.frustum_center)
    out |= (z < near - r) | (z > far + r)
    for k, side in (((centre + half) / near, 1.0), ((centre - half) / near, -1.0)):
        out |= side * (x - k * z) / math.sqrt(1.0 + k * k) > r
    for k, side in ((top / near, 1.0), (bottom / near, -1.0)):
        out |= side * (y - k * z) / math.sqrt(1.0 + k * k) > r
    return out


class ViewCull:
    """Per-frame culling of the obstacles (and the target) of a render model.

    The candidates are the visible geoms of the bodies after the drones (bodies ``n + 1``
    on; the world body's floor is never culled), each with its bounding sphere (centre
    ``geom_xpos``, radius ``geom_rbound``). A geom is hidden, by setting its alpha to 0 in
    the render model (MuJoCo then leaves it out of the scene), when

    - its bounding sphere lies wholly outside one of the six planes of the camera's view
      frustum (only when ``frustum`` is true: with a shadow map or reflections an object
      out of view can still show), or
    - the sphere's diameter covers fewer than ``min_px`` pixels at its depth.

    Args:
        model: the render model (from :func:`render_model`; modified per frame).
        n: number of drones (bodies ``1..n``).
        width, height: the frame's size [px] (the horizontal extent of the view follows
            from the aspect ratio, as in ``mjr_render``).
        min_px: the size threshold [px] (0: never culled for size).
        frustum: whether geoms out of view are culled.
    """

    def __init__(
        self,
        model: Any,
        n: int,
        *,
        width: int,
        height: int,
        min_px: float,
        frustum: bool = True,
    ) -> None:
        self.model = model
        body = np.asarray(model.geom_bodyid)
        rgba = np.asarray(model.geom_rgba)
        self.ids = np.flatnonzero(
            (body > n) & (np.asarray(model.geom_rbound) > 0) & (rgba[:, 3] > 0)
        )
        self.radius = np.asarray(model.geom_rbound, dtype=np.float64)[self.ids]
        self.alpha = rgba[self.ids, 3].copy()
        self.width, self.height = int(width), int(height)
        self.min_px = float(min_px)
        self.frustum = bool(frustum)
        self.hidden = np.zeros(self.ids.size, dtype=bool)

    def cull(self, centres: np.ndarray, cam: Any) -> np.ndarray:
        """``(M,)`` which candidates are hidden for bounding spheres at ``centres`` ``(M, 3)``.

        Args:
            centres: the candidates' centres [m] (``geom_xpos`` rows of :attr:`ids`).
            cam: the scene's ``mjvGLCamera`` (``scene.camera[0]`` after
                ``mjv_updateCamera``): eye, axes and frustum at the near plane.
        """
        rel = np.asarray(centres, dtype=np.float64).reshape(-1, 3) - np.asarray(cam.pos, float)
        z = rel @ np.asarray(cam.forward, dtype=np.float64)
        r = self.radius
        near = float(cam.frustum_near)
        bottom, top = float(cam.frustum_bottom), float(cam.frustum_top)
        hidden = np.zeros(rel.shape[0], dtype=bool)
        if cam.orthographic or not top > bottom or not near > 0:
            return hidden
        if self.frustum:
            hidden |= outside_view(centres, r, cam, self.width / self.height)
        if self.min_px > 0:
            focal = self.height * near / (top - bottom)  # px per unit of x/z at the centre
            depth = np.maximum(z, 1e-9)
            hidden |= (z > r) & (2.0 * r * focal / depth < self.min_px)
        return hidden

    def apply(self, data: Any, cam: Any) -> int:
        """Hide or show the candidates for the frame; returns the number hidden."""
        if not self.ids.size:
            return 0
        hidden = self.cull(np.asarray(data.geom_xpos)[self.ids], cam)
        if not np.array_equal(hidden, self.hidden):
            self.model.geom_rgba[self.ids, 3] = np.where(hidden, 0.0, self.alpha)
            self.hidden = hidden
        return int(hidden.sum())


def check_quality_name(name: Any, where: str) -> str:
    """``name`` if it is a preset's name, else a :class:`ConfigError` naming ``where``."""
    if not isinstance(name, str) or name not in QUALITIES:
        raise ConfigError(
            f"{where}: unknown render quality {name!r}; valid: {', '.join(QUALITIES)}"
        )
    return name
