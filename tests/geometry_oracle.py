"""Analytic 2-D ray casts against circles and rectangles: the test oracle for the sensors."""

import numpy as np

from pipeline.arena.layout import Layout


def ray_circle(origin: np.ndarray, direction: np.ndarray, centre, radius: float) -> float:
    """Distance along a unit ray to a circle's boundary (inf if missed; origin outside)."""
    oc = origin - np.asarray(centre)
    b = float(oc @ direction)
    c = float(oc @ oc) - radius**2
    disc = b * b - c
    if disc < 0:
        return np.inf
    t = -b - np.sqrt(disc)
    return t if t >= 0 else np.inf


def ray_segment(origin: np.ndarray, direction: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance along a unit ray to segment a-b (inf if missed)."""
    e = b - a
    denom = direction[0] * (-e[1]) - direction[1] * (-e[0])
    if abs(denom) < 1e-12:
        return np.inf
    rhs = a - origin
    t = (rhs[0] * (-e[1]) - rhs[1] * (-e[0])) / denom
    u = (direction[0] * rhs[1] - direction[1] * rhs[0]) / denom
    return t if t >= 0 and 0 <= u <= 1 else np.inf


def rectangle_corners(start, end, thickness: float) -> np.ndarray:
    start, end = np.asarray(start, float), np.asarray(end, float)
    along = (end - start) / np.linalg.norm(end - start)
    across = np.array([-along[1], along[0]]) * thickness / 2
    return np.array([start - across, end - across, end + across, start + across])


def cast(layout: Layout, origin, angle: float) -> tuple[float, str]:
    """Nearest hit along the ray from ``origin`` at ``angle``: (distance, 'wall'|'cylinder')."""
    origin = np.asarray(origin, float)
    d = np.array([np.cos(angle), np.sin(angle)])
    best, kind = np.inf, "none"
    for cyl in layout.cylinders:
        t = ray_circle(origin, d, cyl.centre, cyl.radius)
        if t < best:
            best, kind = t, "cylinder"
    for wall in layout.walls:
        corners = rectangle_corners(wall.start, wall.end, wall.thickness)
        for i in range(4):
            t = ray_segment(origin, d, corners[i], corners[(i + 1) % 4])
            if t < best:
                best, kind = t, "wall"
    return best, kind
