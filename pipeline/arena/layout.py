"""Arena layouts as data: parsed and validated from ``conf/arena/*.yaml``.

A layout holds round obstacles (cylinders), walls (rectangles given by the two end
points of their centre line and a thickness), the light, the start region and the
boundary. Distances here are pure 2-D geometry (numpy), used to validate layouts and
poses, and the obstacles' rectangles (:class:`Rectangles`) tell the simulator which rays and
contact queries cannot hit anything; the readings and contacts themselves come from PyBullet.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from pipeline.core.config import load_group


class LayoutError(ValueError):
    """An arena layout, robot or pose that cannot be used; the message names the problem."""


@dataclass(frozen=True)
class Cylinder:
    """A round obstacle."""

    centre: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Wall:
    """A rectangular wall: centre line from ``start`` to ``end``, full ``thickness``."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float

    @property
    def length(self) -> float:
        """Length of the centre line."""
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def centre(self) -> tuple[float, float]:
        """Midpoint of the centre line."""
        return ((self.start[0] + self.end[0]) / 2, (self.start[1] + self.end[1]) / 2)

    @property
    def yaw(self) -> float:
        """Direction of the centre line (radians)."""
        return float(np.arctan2(self.end[1] - self.start[1], self.end[0] - self.start[0]))


@dataclass(frozen=True)
class StartRegion:
    """Start poses are drawn uniformly from ``x`` × ``y`` × ``yaw`` (closed intervals)."""

    x: tuple[float, float]
    y: tuple[float, float]
    yaw: tuple[float, float]

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` poses (n, 3) drawn uniformly from the region: x, y, then yaw."""
        return np.column_stack(
            [rng.uniform(*self.x, n), rng.uniform(*self.y, n), rng.uniform(*self.yaw, n)]
        )


@dataclass(frozen=True)
class Layout:
    """One arena: what is where. See ``conf/arena/obstacles.yaml`` for the format."""

    name: str
    boundary: tuple[float, float, float, float]
    light: tuple[float, float]
    start: StartRegion
    cylinders: tuple[Cylinder, ...] = field(default_factory=tuple)
    walls: tuple[Wall, ...] = field(default_factory=tuple)

    def inside(self, xy: np.ndarray) -> np.ndarray:
        """Whether points ``xy`` (..., 2) lie inside the boundary (closed)."""
        xmin, ymin, xmax, ymax = self.boundary
        x, y = xy[..., 0], xy[..., 1]
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance from points ``xy`` (..., 2) to the nearest obstacle surface.

        Negative inside an obstacle; ``inf`` in a layout without obstacles.
        """
        xy = np.asarray(xy, dtype=np.float64)
        best = np.full(xy.shape[:-1], np.inf)
        for c in self.cylinders:
            best = np.minimum(best, np.hypot(*(xy - c.centre).T).T - c.radius)
        for w in self.walls:
            best = np.minimum(best, box_distance(xy, w))
        return best

    def rectangles(self, pad: float = 0.0) -> "Rectangles":
        """Each obstacle as a rectangle that holds it (a cylinder: its square), grown by ``pad``."""
        centre = [c.centre for c in self.cylinders] + [w.centre for w in self.walls]
        yaw = [0.0] * len(self.cylinders) + [w.yaw for w in self.walls]
        half = [(c.radius, c.radius) for c in self.cylinders]
        half += [(w.length / 2, w.thickness / 2) for w in self.walls]
        return Rectangles(
            np.asarray(centre, dtype=np.float64).reshape(-1, 2),
            np.asarray(yaw, dtype=np.float64),
            np.asarray(half, dtype=np.float64).reshape(-1, 2) + pad,
        )


@dataclass(frozen=True)
class Rectangles:
    """m rotated rectangles: ``centre`` (m, 2), ``yaw`` (m,), ``half`` extents (m, 2).

    The queries work on (m, n) arrays, one row per rectangle, one column per point or
    segment (numpy is slow over a short last axis).
    """

    centre: np.ndarray
    yaw: np.ndarray
    half: np.ndarray

    @cached_property
    def _axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The cosine and sine of every yaw, each (m, 1): computed once, queried every tick."""
        return np.cos(self.yaw)[:, None], np.sin(self.yaw)[:, None]

    def _local(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points ``xy`` (n, 2) in every rectangle's frame: x and y, each (m, n)."""
        c, s = self._axes
        dx, dy = xy[:, 0] - self.centre[:, :1], xy[:, 1] - self.centre[:, 1:]
        return dx * c + dy * s, dy * c - dx * s

    def hold(self, xy: np.ndarray) -> np.ndarray:
        """Which points ``xy`` (n, 2) lie in at least one rectangle (edges included)."""
        x, y = self._local(xy)
        inside = (np.abs(x) <= self.half[:, :1]) & (np.abs(y) <= self.half[:, 1:])
        return inside.any(axis=0)

    def meet(self, origin: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Which segments from ``origin`` (n, 2) to ``ends`` (n, r, 2) touch a rectangle: (n, r).

        The slab test in each rectangle's frame: a segment meets a rectangle when the
        parameter intervals over which it lies within its two slabs overlap inside [0, 1].
        """
        n, r = ends.shape[:2]
        x, y = (np.repeat(v, r, axis=1) for v in self._local(origin))
        c, s = self._axes
        d = (ends - origin[:, None]).reshape(n * r, 2)
        enter, leave = np.zeros_like(x), np.ones_like(x)
        for pos, step, half in (
            (x, d[:, 0] * c + d[:, 1] * s, self.half[:, :1]),
            (y, d[:, 1] * c - d[:, 0] * s, self.half[:, 1:]),
        ):
            step[step == 0.0] = 1e-12  # parallel: within the slab all along or never
            a, b = (-half - pos) / step, (half - pos) / step
            np.maximum(enter, np.minimum(a, b), out=enter)
            np.minimum(leave, np.maximum(a, b), out=leave)
        return (enter <= leave).any(axis=0).reshape(n, r)


def box_distance(xy: np.ndarray, wall: Wall) -> np.ndarray:
    """Signed distance from points ``xy`` (..., 2) to the rectangle of ``wall``."""
    c, s = np.cos(wall.yaw), np.sin(wall.yaw)
    rel = xy - wall.centre
    local = np.stack([rel[..., 0] * c + rel[..., 1] * s, -rel[..., 0] * s + rel[..., 1] * c], -1)
    q = np.abs(local) - (wall.length / 2, wall.thickness / 2)
    outside = np.hypot(*np.maximum(q, 0.0).T).T
    return outside + np.minimum(np.max(q, axis=-1), 0.0)


def _pair(value: Any, what: str) -> tuple[float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise LayoutError(f"{what} must be two finite numbers, got {value!r}")
    return float(arr[0]), float(arr[1])


def _interval(value: Any, what: str) -> tuple[float, float]:
    lo, hi = _pair(value, what)
    if lo > hi:
        raise LayoutError(f"{what} must be [low, high] with low <= high, got {value!r}")
    return lo, hi


def parse_layout(spec: Mapping[str, Any]) -> Layout:
    """Build a :class:`Layout` from a mapping (one ``conf/arena`` file), unchecked."""
    known = {"name", "copies", "boundary", "light", "start", "cylinders", "walls"}
    unknown = set(spec) - known
    if unknown:
        raise LayoutError(
            f"arena layout has unknown keys {sorted(unknown)}; known: {sorted(known)}"
        )
    name = str(spec.get("name", "?"))
    boundary = np.asarray(spec["boundary"], dtype=np.float64)
    if boundary.shape != (4,) or boundary[0] >= boundary[2] or boundary[1] >= boundary[3]:
        raise LayoutError(
            f"arena {name}: boundary must be [xmin, ymin, xmax, ymax], got {spec['boundary']!r}"
        )
    start = spec["start"]
    cylinders = tuple(
        Cylinder(_pair(c["centre"], f"arena {name}: cylinder {i} centre"), float(c["radius"]))
        for i, c in enumerate(spec.get("cylinders") or [])
    )
    walls = tuple(
        Wall(
            _pair(w["start"], f"arena {name}: wall {i} start"),
            _pair(w["end"], f"arena {name}: wall {i} end"),
            float(w["thickness"]),
        )
        for i, w in enumerate(spec.get("walls") or [])
    )
    return Layout(
        name=name,
        boundary=tuple(float(b) for b in boundary),
        light=_pair(spec["light"], f"arena {name}: light"),
        start=StartRegion(
            x=_interval(start["x"], f"arena {name}: start.x"),
            y=_interval(start["y"], f"arena {name}: start.y"),
            yaw=_interval(start["yaw"], f"arena {name}: start.yaw"),
        ),
        cylinders=cylinders,
        walls=walls,
    )


def validate_layout(layout: Layout, robot_radius: float, k_min: float) -> None:
    """Refuse a layout the task cannot be run in, with a one-line reason.

    Checks: positive obstacle sizes; light inside the boundary and reachable (its
    ``k_min`` disc not covered by obstacles); the whole start region inside the boundary
    and clear of every obstacle by the robot radius.
    """
    n = layout.name
    for i, c in enumerate(layout.cylinders):
        if c.radius <= 0:
            raise LayoutError(f"arena {n}: cylinder {i} radius must be > 0, got {c.radius}")
    for i, w in enumerate(layout.walls):
        if w.thickness <= 0 or w.length <= 0:
            raise LayoutError(f"arena {n}: wall {i} needs thickness > 0 and distinct end points")
    light = np.asarray(layout.light)
    if not layout.inside(light):
        raise LayoutError(
            f"arena {n}: light {layout.light} lies outside the boundary {layout.boundary}"
        )
    if layout.clearance(light) < robot_radius - k_min:
        raise LayoutError(
            f"arena {n}: the light {layout.light} cannot be reached: obstacles "
            f"keep the robot farther than k_min={k_min} from it"
        )
    grid = start_grid(layout.start)
    if not np.all(layout.inside(grid)):
        raise LayoutError(
            f"arena {n}: start region x={layout.start.x}, y={layout.start.y} "
            "reaches outside the boundary"
        )
    clear = layout.clearance(grid)
    if np.any(clear < robot_radius):
        bad = grid[np.argmin(clear)]
        raise LayoutError(
            f"arena {n}: start region overlaps an obstacle (the robot at "
            f"({bad[0]:.2f}, {bad[1]:.2f}) would touch it)"
        )


def start_grid(start: StartRegion, n: int = 41) -> np.ndarray:
    """A dense grid of points covering the start region, shape (n*n, 2)."""
    gx, gy = np.meshgrid(np.linspace(*start.x, n), np.linspace(*start.y, n))
    return np.stack([gx.ravel(), gy.ravel()], axis=-1)


def load_layout(name_or_spec: str | Mapping[str, Any]) -> Layout:
    """Parse an arena by name (``conf/arena/<name>.yaml``) or from a mapping."""
    spec = load_group("arena", name_or_spec) if isinstance(name_or_spec, str) else name_or_spec
    try:
        return parse_layout(spec)
    except KeyError as e:
        raise LayoutError(f"arena layout is missing key {e.args[0]!r}") from None
