"""Obstacle shapes: what a mission's ``obstacles[j].shape`` can name (pure NumPy).

:data:`SHAPES` maps each name to a frozen dataclass whose fields are the
shape's mission keys (``sphere``: ``radius``; ``box``: ``half_size``;
``cylinder``: ``radius``, ``half_height``). An instance knows everything the
rest of the package asks of a shape:

- ``geom_type`` and ``geom_size``: the MJCF geom (``type`` attribute and its
  ``size``) the scene builder writes and the scene check compares;
- ``bounding_radius``: the radius of the smallest sphere about the body's
  origin that holds the shape [m] (what the potential field treats as the
  obstacle's radius);
- ``inset``: the radius of the largest sphere that touches the surface from
  inside where it is most curved [m]: the improved field takes its ellipsoid
  about that sphere (for a sphere, the sphere itself);
- ``distance(points)``: the exact signed distance [m] from points in the
  shape's frame to its surface (negative inside), used to refuse impossible
  drone starts;
- ``outline()``: its silhouette seen from above, ``(K, 2)`` [m] in the shape's
  frame, for the top-view figure.

Add a shape in one place::

    @SHAPES.register("capsule")
    @dataclass(frozen=True, kw_only=True)
    class Capsule:
        radius: float
        half_height: float
        geom_type: ClassVar[str] = "capsule"
        ...

after which ``shape: capsule`` works in a mission, in the built scene, in the
start checks and in the plots. A shape's frame is its body's frame: origin at
the obstacle's ``pos``, axes along the world's (obstacles have no rotation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from mjswarm.errors import ConfigError
from mjswarm.registry import Registry
from mjswarm.settings import check_array, check_number

__all__ = ["SHAPES", "Box", "Cylinder", "Shape", "Sphere", "circle"]


@runtime_checkable
class Shape(Protocol):
    """What a registered obstacle shape provides (see the module docstring)."""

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

    def outline(self) -> np.ndarray:
        """``(K, 2)`` the silhouette from above [m], shape frame, counter-clockwise."""
        ...


#: Obstacle shapes by mission name: name -> frozen dataclass implementing :class:`Shape`.
SHAPES: Registry[type] = Registry("obstacle shape")


def circle(radius: float, k: int = 72) -> np.ndarray:
    """``(k, 2)`` points of a circle of ``radius`` [m] about the origin, counter-clockwise."""
    a = np.linspace(0.0, 2.0 * math.pi, k, endpoint=False)
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def _points(points: np.ndarray) -> np.ndarray:
    return np.asarray(points, dtype=np.float64).reshape(-1, 3)


@SHAPES.register("sphere")
@dataclass(frozen=True, kw_only=True)
class Sphere:
    """A ball of ``radius`` [m] about the body's origin."""

    radius: float
    geom_type: ClassVar[str] = "sphere"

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
        return np.linalg.norm(_points(points), axis=1) - self.radius

    def outline(self) -> np.ndarray:
        return circle(self.radius)


@SHAPES.register("box")
@dataclass(frozen=True, kw_only=True)
class Box:
    """A box of half-sizes ``half_size`` ``(3,)`` [m] along x, y, z, centred on the origin."""

    half_size: tuple[float, float, float]
    geom_type: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        h = check_array(self.half_size, "half_size", (3,))
        if np.any(h <= 0):
            raise ConfigError(f"half_size: sizes must be > 0, got {h.tolist()}")
        object.__setattr__(self, "half_size", (float(h[0]), float(h[1]), float(h[2])))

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
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        return outside + inside

    def outline(self) -> np.ndarray:
        hx, hy, _ = self.half_size
        return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])


@SHAPES.register("cylinder")
@dataclass(frozen=True, kw_only=True)
class Cylinder:
    """An upright cylinder of ``radius`` [m] and ``half_height`` [m] (axis along z)."""

    radius: float
    half_height: float
    geom_type: ClassVar[str] = "cylinder"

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
        d = np.stack(
            [np.hypot(p[:, 0], p[:, 1]) - self.radius, np.abs(p[:, 2]) - self.half_height], axis=1
        )
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return outside + inside

    def outline(self) -> np.ndarray:
        return circle(self.radius)
