"""Obstacle shapes: what a mission's ``obstacles[j].shape`` can name.

:data:`SHAPES` maps each name to a frozen dataclass whose fields are the
shape's mission keys (``sphere``: ``radius``; ``box``: ``half_size``;
``cylinder`` and ``capsule``: ``radius``, ``half_height``; ``ellipsoid``:
``radii``; ``mesh``: ``file`` or ``parts``, ``scale``, ``hull``). An instance
knows everything the rest of the package asks of a shape:

- ``geom_type`` and ``geom_size``: the MJCF geom (``type`` attribute and its
  ``size``) the scene builder writes; a ``mesh`` is written as one mesh geom
  per convex part (:attr:`Mesh.hulls`);
- ``bounding_radius``: the radius of the smallest sphere about the body's
  origin that holds the shape [m] (motions keep this sphere inside the arena);
- ``inset``: the radius of the largest sphere that touches the surface from
  inside where it is most curved [m]: the improved field takes its ellipsoid
  about that sphere (for a sphere, the sphere itself);
- ``distance(points)``: the exact signed distance [m] from points in the
  shape's frame to its surface (negative inside), used to refuse impossible
  starts and targets;
- ``outline(rot)``: its silhouette seen from above, ``(K, 2)`` [m], of the
  shape turned by ``rot`` (``world_R_shape``; ``None``: not turned), for the
  top-view figure.

Add a shape in one place::

    @SHAPES.register("torus")
    @dataclass(frozen=True, kw_only=True)
    class Torus:
        radius: float
        tube: float
        geom_type: ClassVar[str] = "..."
        ...

after which ``shape: torus`` works in a mission, in the built scene, in the
start checks and in the plots. A shape's frame is its body's frame: origin at
the obstacle's ``pos``, turned by the obstacle's ``euler_deg`` or ``quat``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_array, check_boolean, check_number

__all__ = [
    "MESH_FILE_TYPES",
    "SHAPES",
    "Box",
    "Capsule",
    "Cylinder",
    "Ellipsoid",
    "Mesh",
    "Shape",
    "Sphere",
    "circle",
    "convex_outline",
    "half_width",
]

#: mesh files a ``mesh`` obstacle reads (through trimesh), by suffix
MESH_FILE_TYPES = (".obj", ".stl", ".ply", ".glb")


@runtime_checkable
class Shape(Protocol):
    """What a registered obstacle shape provides (see the module docstring).

    A shape class may also set ``pointwise = True``: its :meth:`distance` computes each
    point's distance from that point's coordinates alone, element by element, so that the
    bits do not depend on how many points one call is given and a caller may gather
    points into fewer calls (the guide does; absent, false).
    """

    #: the MJCF geom type (``"sphere"``, ``"box"``, ``"cylinder"``, ``"capsule"``, ...)
    geom_type: ClassVar[str]

    @property
    def geom_size(self) -> tuple[float, ...]:
        """The MJCF geom ``size`` [m] (1 to 3 numbers, as MuJoCo reads them for the type)."""
        ...

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest origin-centred sphere that holds the shape [m]."""
        ...

    @property
    def inset(self) -> float:
        """Radius of the largest sphere touching the surface from inside where most curved [m]."""
        ...

    def distance(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` signed distance [m] from ``points`` ``(P, 3)`` (shape frame) to the surface."""
        ...

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        """``(K, 2)`` the silhouette from above [m] of the shape turned by ``rot``, CCW."""
        ...


#: Obstacle shapes by mission name: name -> frozen dataclass implementing :class:`Shape`.
SHAPES: Registry[type] = Registry("obstacle shape")


def circle(radius: float, k: int = 72) -> np.ndarray:
    """``(k, 2)`` points of a circle of ``radius`` [m] about the origin, counter-clockwise."""
    a = np.linspace(0.0, 2.0 * math.pi, k, endpoint=False)
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def convex_outline(points: np.ndarray) -> np.ndarray:
    """``(K, 2)`` the convex hull of 2-D ``points`` ``(P, 2)``, counter-clockwise.

    Andrew's monotone chain; collinear and repeated points are dropped.
    """
    pts = np.unique(np.round(np.asarray(points, dtype=np.float64).reshape(-1, 2), 12), axis=0)
    if pts.shape[0] < 3:
        return pts

    def half(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2:
                a, b = out[-2], out[-1]
                if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def half_width(outline: np.ndarray) -> float:
    """Half the smallest width [m] of a convex ``(K, 2)`` outline (a disc: its radius).

    The smallest width of a convex polygon is reached across one of its edges: the
    largest distance of any vertex from that edge's line, minimised over the edges.
    """
    p = convex_outline(outline)
    if p.shape[0] < 3:
        return 0.0
    edge = np.roll(p, -1, axis=0) - p
    normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    depth = np.einsum("ekd,ed->ek", p[None, :, :] - p[:, None, :], normal)
    return 0.5 * float(np.min(np.max(np.abs(depth), axis=1)))


def _positive3(value: object, name: str, what: str) -> tuple[float, float, float]:
    """Three finite numbers > 0 (a ConfigError naming ``name`` and ``what`` otherwise)."""
    v = check_array(value, name, (3,))
    if np.any(v <= 0):
        raise ConfigError(f"{name}: {what} must be > 0, got {v.tolist()}")
    return (float(v[0]), float(v[1]), float(v[2]))


def _points(points: np.ndarray) -> np.ndarray:
    return np.asarray(points, dtype=np.float64).reshape(-1, 3)


def _length(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``(P,)`` the lengths of the vectors of components ``x``, ``y``, ``z`` ``(P,)``:
    ``np.linalg.norm(p, axis=1)``'s sum in its order, ``(x^2 + y^2) + z^2``, the same bits
    in a third of the time (a reduction along rows of three is NumPy's slow case)."""
    return np.sqrt((x * x + y * y) + z * z)


def _norm_rows(p: np.ndarray) -> np.ndarray:
    """``(P,)`` the length of each row of ``p`` ``(P, 3)`` (:func:`_length`)."""
    return _length(p[:, 0], p[:, 1], p[:, 2])


def _turned(points: np.ndarray, rot: np.ndarray | None) -> np.ndarray:
    """The silhouette from above of the surface samples ``points`` turned by ``rot``."""
    p = points if rot is None else points @ np.asarray(rot, dtype=np.float64).T
    return convex_outline(p[:, :2])


def _ring(radius: float, z: float, k: int = 72) -> np.ndarray:
    c = circle(radius, k)
    return np.column_stack([c, np.full(k, z)])


@SHAPES.register("sphere")
@dataclass(frozen=True, kw_only=True)
class Sphere:
    """A ball of ``radius`` [m] about the body's origin."""

    radius: float
    geom_type: ClassVar[str] = "sphere"
    pointwise: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))

    @property
    def geom_size(self) -> tuple[float, ...]:
        return (self.radius,)

    @property
    def bounding_radius(self) -> float:
        return self.radius

    @property
    def inset(self) -> float:
        return self.radius

    def distance(self, points: np.ndarray) -> np.ndarray:
        return _norm_rows(_points(points)) - self.radius

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        return circle(self.radius)  # the same from every side


@SHAPES.register("box")
@dataclass(frozen=True, kw_only=True)
class Box:
    """A box of half-sizes ``half_size`` ``(3,)`` [m] along x, y, z, centred on the origin."""

    half_size: tuple[float, float, float]
    geom_type: ClassVar[str] = "box"
    pointwise: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_size", _positive3(self.half_size, "half_size", "sizes"))

    @property
    def geom_size(self) -> tuple[float, ...]:
        return self.half_size

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.half_size))

    @property
    def inset(self) -> float:
        return float(min(self.half_size))

    def distance(self, points: np.ndarray) -> np.ndarray:
        q = np.abs(_points(points)) - np.asarray(self.half_size)
        outside = _norm_rows(np.maximum(q, 0.0))
        inside = np.minimum(np.maximum(np.maximum(q[:, 0], q[:, 1]), q[:, 2]), 0.0)
        return outside + inside

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        hx, hy, hz = self.half_size
        if rot is None:
            return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        corners = np.array(
            [[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        )
        return _turned(corners, rot)


@SHAPES.register("cylinder")
@dataclass(frozen=True, kw_only=True)
class Cylinder:
    """A cylinder of ``radius`` [m] and ``half_height`` [m], its axis along the shape's z."""

    radius: float
    half_height: float
    geom_type: ClassVar[str] = "cylinder"
    pointwise: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))
        hh = check_number(self.half_height, "half_height", positive=True)
        object.__setattr__(self, "half_height", hh)

    @property
    def geom_size(self) -> tuple[float, ...]:
        return (self.radius, self.half_height)

    @property
    def bounding_radius(self) -> float:
        return float(math.hypot(self.radius, self.half_height))

    @property
    def inset(self) -> float:
        return float(min(self.radius, self.half_height))

    def distance(self, points: np.ndarray) -> np.ndarray:
        p = _points(points)
        across = np.hypot(p[:, 0], p[:, 1]) - self.radius
        along = np.abs(p[:, 2]) - self.half_height
        out_across, out_along = np.maximum(across, 0.0), np.maximum(along, 0.0)
        outside = np.sqrt(out_across * out_across + out_along * out_along)
        inside = np.minimum(np.maximum(across, along), 0.0)
        return outside + inside

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        if rot is None:
            return circle(self.radius)
        rims = np.vstack(
            [_ring(self.radius, -self.half_height), _ring(self.radius, self.half_height)]
        )
        return _turned(rims, rot)


@SHAPES.register("capsule")
@dataclass(frozen=True, kw_only=True)
class Capsule:
    """A capsule: the points within ``radius`` [m] of the segment from ``-half_height`` to
    ``+half_height`` [m] along the shape's z (a cylinder with hemispherical caps)."""

    radius: float
    half_height: float
    geom_type: ClassVar[str] = "capsule"
    pointwise: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_number(self.radius, "radius", positive=True))
        hh = check_number(self.half_height, "half_height", positive=True)
        object.__setattr__(self, "half_height", hh)

    @property
    def geom_size(self) -> tuple[float, ...]:
        return (self.radius, self.half_height)

    @property
    def bounding_radius(self) -> float:
        return self.radius + self.half_height

    @property
    def inset(self) -> float:
        return self.radius  # every point of its surface is curved with radius >= this

    def distance(self, points: np.ndarray) -> np.ndarray:
        p = _points(points)
        along = p[:, 2] - np.clip(p[:, 2], -self.half_height, self.half_height)
        return _length(p[:, 0], p[:, 1], along) - self.radius

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        # the shadow of a capsule is the shadow of its segment swept by a disc of its radius
        ends = np.array([[0.0, 0.0, -self.half_height], [0.0, 0.0, self.half_height]])
        if rot is not None:
            ends = ends @ np.asarray(rot, dtype=np.float64).T
        disc = circle(self.radius)
        return convex_outline(np.vstack([ends[0, :2] + disc, ends[1, :2] + disc]))


@SHAPES.register("ellipsoid")
@dataclass(frozen=True, kw_only=True)
class Ellipsoid:
    """An ellipsoid of semi-axes ``radii`` ``(3,)`` [m] along the shape's x, y, z."""

    radii: tuple[float, float, float]
    geom_type: ClassVar[str] = "ellipsoid"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radii", _positive3(self.radii, "radii", "semi-axes"))

    @property
    def geom_size(self) -> tuple[float, ...]:
        return self.radii

    @property
    def bounding_radius(self) -> float:
        return float(max(self.radii))

    @property
    def inset(self) -> float:
        # the smallest radius of curvature, c^2 / a at the ends of the longest semi-axis a
        # (c the shortest): the sphere of that radius touching there lies inside
        return float(min(self.radii) ** 2 / max(self.radii))

    def distance(self, points: np.ndarray) -> np.ndarray:
        return ellipsoid_distance(np.asarray(self.radii), _points(points))

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        # the shadow of {R diag(e) u : |u| <= 1} is the ellipse {L v : |v| <= 1} with
        # L L^T the top-left 2x2 block of R diag(e^2) R^T
        r = np.eye(3) if rot is None else np.asarray(rot, dtype=np.float64)
        m = (r * np.asarray(self.radii) ** 2) @ r.T
        low = np.linalg.cholesky(m[:2, :2])
        return circle(1.0) @ low.T


def ellipsoid_distance(radii: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(P,)`` signed distance [m] from ``points`` ``(P, 3)`` to the ellipsoid of ``radii``.

    The nearest surface point ``x`` of ``y`` (folded into the first octant, axes sorted)
    is ``x_i = e_i^2 y_i / (t + e_i^2)`` for the root ``t > -e_min^2`` of
    ``sum (e_i y_i / (t + e_i^2))^2 = 1``, found by bisection on ``u = t + e_min^2``
    (geometric steps first, so that roots next to the pole are resolved). When the
    coordinates along the shortest axes are zero and no such root exists (a point
    inside, near the centre), ``t = -e_min^2`` and the rest of ``x`` lies along the
    shortest axis. Coordinates below ``1e-12`` of the longest semi-axis count as zero.
    """
    e_all = np.asarray(radii, dtype=np.float64)
    order = np.argsort(-e_all, kind="stable")
    e = e_all[order]
    y = np.abs(_points(points)[:, order])
    y = np.where(y < 1e-12 * e[0], 0.0, y)
    e2 = e**2
    emin2 = e2[-1]
    gap = e2 - emin2  # (3,) >= 0
    big = gap > 1e-12 * e2[0]  # axes longer than the shortest
    ey = e * y
    on_short = np.any(y[:, ~big] > 0, axis=1)
    safe_gap = np.where(big, gap, 1.0)
    f_pole = np.sum(np.where(big, ey / safe_gap, 0.0) ** 2, axis=1) - 1.0
    degenerate = ~on_short & (f_pole <= 0)

    def f(u: np.ndarray) -> np.ndarray:
        return np.sum((ey / (u[:, None] + gap)) ** 2, axis=1) - 1.0

    hi = np.maximum(np.linalg.norm(ey, axis=1), 1e-300)
    lo = 1e-16 * hi
    f_lo = f(lo)
    hi = np.where(f_lo <= 0, lo, hi)  # the root is below lo: lo is as good as it
    for _ in range(160):
        mid = np.where(hi > 4.0 * lo, np.sqrt(lo * hi), 0.5 * (lo + hi))
        above = f(mid) > 0
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    u = 0.5 * (lo + hi)
    x = e2 * y / (u[:, None] + gap)
    if degenerate.any():
        xd = np.where(big, e2 * y / safe_gap, 0.0)[degenerate]
        rest = 1.0 - np.sum(np.where(big, xd / e, 0.0) ** 2, axis=1)
        first_short = int(np.flatnonzero(~big)[0])
        xd[:, first_short] = e[first_short] * np.sqrt(np.maximum(rest, 0.0))
        x[degenerate] = xd
    dist = np.linalg.norm(x - y, axis=1)
    inside = np.sum((y / e) ** 2, axis=1) < 1.0
    return np.where(inside, -dist, dist)


# ------------------------------------------------------------------------ meshes
@dataclass(frozen=True)
class ConvexPart:
    """One convex part of a mesh obstacle: the convex hull of its points.

    Attributes:
        vertices: ``(V, 3)`` hull vertices [m], shape frame.
        faces: ``(F, 3)`` vertex indices of its triangles, counter-clockwise seen from
            outside.
        normals: ``(F, 3)`` outward unit normals; offsets ``(F,)``: ``normal . x = offset``
            on each face's plane, so ``x`` is inside when ``normals @ x <= offsets``.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray

    def depth(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` distance [m] from each point to the part's boundary, > 0 inside."""
        return np.min(self.offsets[None, :] - points @ self.normals.T, axis=1)

    def outside_distance(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` distance [m] from each point to the part's nearest triangle."""
        from trimesh.triangles import closest_point

        tri = self.vertices[self.faces]  # (F, 3, 3)
        f = tri.shape[0]
        out = np.empty(points.shape[0])
        step = max(1, 200_000 // f)
        for s in range(0, points.shape[0], step):
            p = points[s : s + step]
            q = closest_point(np.tile(tri, (p.shape[0], 1, 1)), np.repeat(p, f, axis=0))
            d = np.linalg.norm(q - np.repeat(p, f, axis=0), axis=1).reshape(p.shape[0], f)
            out[s : s + step] = d.min(axis=1)
        return out

    def chebyshev_radius(self) -> float:
        """Radius [m] of the largest ball inside the part (a linear programme)."""
        from scipy.optimize import linprog

        a = np.hstack([self.normals, np.ones((self.normals.shape[0], 1))])
        res = linprog(
            c=[0.0, 0.0, 0.0, -1.0],
            A_ub=a,
            b_ub=self.offsets,
            bounds=[(None, None)] * 3 + [(0.0, None)],
            method="highs",
        )
        return float(res.x[3]) if res.success else 0.0


def _hull(points: np.ndarray, where: str) -> ConvexPart:
    """The convex part spanned by ``points`` ``(P, 3)``, or a ConfigError naming ``where``."""
    import trimesh

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    extent = float(np.ptp(pts, axis=0).max()) if pts.shape[0] else 0.0
    if pts.shape[0] < 4 or extent <= 0:
        raise ConfigError(f"{where}: a convex part needs at least 4 points spanning a volume")
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # a flat hull has no centroid
            hull = trimesh.convex.convex_hull(pts)
    except Exception as exc:  # noqa: BLE001 - qhull reports flat sets in several ways
        msg = " ".join(str(exc).split())[:80]
        raise ConfigError(f"{where}: its points span no volume ({msg})") from None
    with np.errstate(invalid="ignore", divide="ignore"):  # a flat hull has no centroid
        volume = float(hull.volume)
    if not volume > 1e-12 * extent**3:
        raise ConfigError(f"{where}: its points span no volume (they lie in a plane)")
    vertices = np.asarray(hull.vertices, dtype=np.float64)
    faces = np.asarray(hull.faces, dtype=np.int64)
    normals = np.asarray(hull.face_normals, dtype=np.float64)
    offsets = np.einsum("fd,fd->f", normals, vertices[faces[:, 0]])
    return ConvexPart(vertices=vertices, faces=faces, normals=normals, offsets=offsets)


def _concavity(mesh: Any, part: ConvexPart) -> float:
    """How far ``mesh`` is from its hull ``part``: 0 for a convex mesh.

    The larger of the deepest vertex inside the hull (relative to the hull's size) and,
    for a closed mesh, the volume the hull adds (relative to the mesh's).
    """
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    size = float(np.ptp(part.vertices, axis=0).max())
    inner = float(np.max(part.depth(verts))) / size
    volume = 0.0
    if mesh.is_watertight and abs(float(mesh.volume)) > 0:
        hull_volume = float(np.sum(part.offsets * _face_areas(part)) / 3.0)
        volume = hull_volume / abs(float(mesh.volume)) - 1.0
    return max(inner, volume, 0.0)


def _face_areas(part: ConvexPart) -> np.ndarray:
    t = part.vertices[part.faces]
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


#: a part is taken as convex when it is within this much of its hull (see ``_concavity``)
CONVEX_TOLERANCE = 1e-3


def _read_mesh(path: str, where: str) -> Any:
    import trimesh

    p = Path(path)
    if p.suffix.lower() not in MESH_FILE_TYPES:
        raise ConfigError(
            f"{where}: {str(p)!r} is not a mesh file this reads (valid: "
            f"{', '.join(MESH_FILE_TYPES)})"
        )
    if not p.is_file():
        raise ConfigError(f"{where}: no such mesh file {str(p)!r}")
    try:
        mesh = trimesh.load(str(p), force="mesh")
    except Exception as exc:  # noqa: BLE001 - each loader fails in its own way
        msg = " ".join(str(exc).split())[:120]
        raise ConfigError(f"{where}: cannot read mesh file {str(p)!r} ({msg})") from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise ConfigError(f"{where}: mesh file {str(p)!r} holds no triangles")
    return mesh


@SHAPES.register("mesh")
@dataclass(frozen=True, kw_only=True)
class Mesh:
    """A polyhedral obstacle made of convex parts, in the shape's frame (the file's own).

    Give either ``file`` or ``parts``:

    - ``file``: an OBJ, STL, PLY or GLB file (read by trimesh); each connected piece of
      its surface is one convex part;
    - ``parts``: a list, each entry one convex part: a mesh file (the whole file), or
      the part's points ``[[x, y, z], ...]`` (at least 4, spanning a volume).

    A part is the convex hull of its points: MuJoCo collides every mesh geom as its
    convex hull. A part read from a file must be convex (within
    :data:`CONVEX_TOLERANCE`); ``hull: true`` accepts a non-convex part as its hull
    (larger than the surface: the drones keep farther away than they need).
    ``scale`` (one number or ``[sx, sy, sz]``, > 0) multiplies the coordinates.

    ``inset`` is the radius of the largest ball inside the smallest part (its
    Chebyshev ball; for a box, the smallest half-size, as for ``box``).
    ``distance`` is exact outside (the distance to the nearest triangle of any part);
    inside, it is minus the depth in the deepest part containing the point.
    """

    file: str = ""
    parts: tuple[Any, ...] = ()
    scale: Any = 1.0
    hull: bool = False
    geom_type: ClassVar[str] = "mesh"
    #: keys whose strings are file paths (the mission reads them relative to its folder)
    file_keys: ClassVar[tuple[str, ...]] = ("file", "parts")
    #: the convex parts (computed from the keys above)
    hulls: tuple[ConvexPart, ...] = field(init=False, repr=False, compare=False)
    _inset: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        hull = check_boolean(self.hull, "hull")
        object.__setattr__(self, "hull", hull)
        scale = self._scale()
        if bool(self.file) == bool(self.parts):
            raise ConfigError("file: give either file (one mesh file) or parts (a list)")
        pieces: list[ConvexPart] = []
        if self.file:
            if not isinstance(self.file, str):
                raise ConfigError(f"file: expected a path, got {self.file!r}")
            mesh = _read_mesh(self.file, "file")
            mesh.apply_scale(scale)
            for k, piece in enumerate(mesh.split(only_watertight=False) or [mesh]):
                pieces.append(self._part_of(piece, f"file: piece {k} of {self.file!r}", hull))
        else:
            if not isinstance(self.parts, (tuple, list)):
                raise ConfigError(f"parts: expected a list, got {self.parts!r}")
            for k, item in enumerate(self.parts):
                where = f"parts[{k}]"
                if isinstance(item, str):
                    mesh = _read_mesh(item, where)
                    mesh.apply_scale(scale)
                    pieces.append(self._part_of(mesh, f"{where} ({item!r})", hull))
                else:
                    pts = check_array(item, where, (None, 3)) * scale
                    pieces.append(_hull(pts, where))
        object.__setattr__(self, "hulls", tuple(pieces))
        object.__setattr__(self, "_inset", min(p.chebyshev_radius() for p in pieces))

    def _scale(self) -> np.ndarray:
        if isinstance(self.scale, (tuple, list)):
            s = check_array(self.scale, "scale", (3,))
        else:
            s = np.full(3, check_number(self.scale, "scale", positive=True))
        if np.any(s <= 0):
            raise ConfigError(f"scale: must be > 0, got {s.tolist()}")
        return s

    @staticmethod
    def _part_of(mesh: Any, where: str, hull: bool) -> ConvexPart:
        part = _hull(np.asarray(mesh.vertices), where)
        concave = _concavity(mesh, part)
        if concave > CONVEX_TOLERANCE and not hull:
            raise ConfigError(
                f"{where}: is not convex (its convex hull is {100 * concave:.1f} % off its "
                "surface), and MuJoCo collides a mesh as its hull: split it into convex parts "
                "and list them under parts, or set hull: true to fly around its hull"
            )
        return part

    def inline(self) -> dict[str, Any]:
        """The shape's keys in a form that needs no file: ``{"parts": [[[x, y, z], ...]]}``."""
        return {"parts": [p.vertices.tolist() for p in self.hulls]}

    @property
    def vertices(self) -> np.ndarray:
        """``(V, 3)`` the vertices of all parts [m]."""
        return np.vstack([p.vertices for p in self.hulls])

    @property
    def geom_size(self) -> tuple[float, ...]:
        # MuJoCo sizes a mesh geom from its mesh; this is the half-extent about the origin
        h = np.abs(self.vertices).max(axis=0)
        return (float(h[0]), float(h[1]), float(h[2]))

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.vertices, axis=1).max())

    @property
    def inset(self) -> float:
        return self._inset

    def distance(self, points: np.ndarray) -> np.ndarray:
        p = _points(points)
        depth = np.stack([part.depth(p) for part in self.hulls], axis=1).max(axis=1)
        out = -depth
        outside = np.flatnonzero(depth <= 0)
        if outside.size:
            q = p[outside]
            out[outside] = np.stack([part.outside_distance(q) for part in self.hulls], axis=1).min(
                axis=1
            )
        return out

    def outline(self, rot: np.ndarray | None = None) -> np.ndarray:
        # the convex hull of the shadow (of all parts together)
        return _turned(self.vertices, rot)
