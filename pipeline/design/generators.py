"""The arena families' generators: parameters and a seed -> obstacles, walls and the light.

Each generator reads the family's mapping (``conf/arena_family/<family>.yaml``: the
boundary, and the settings in its ``fixed`` block), its resolved parameters and a numpy
generator, and returns ``(cylinders, walls, light)``;
:func:`pipeline.design.family.sample_layout` adds the boundary and start region and checks
the result. A generator raises
:class:`~pipeline.arena.layout.LayoutError` when the parameters cannot be built (more
cylinders than lattice sites); whether the result can be solved is checked afterwards.
"""

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from pipeline.arena.layout import Cylinder, LayoutError, Wall

Family = Mapping[str, Any]  # a conf/arena_family mapping
Params = Mapping[str, float]  # its resolved parameters
Built = tuple[tuple[Cylinder, ...], tuple[Wall, ...], tuple[float, float]]
Generator = Callable[[Family, Params, np.random.Generator], Built]


def lattice(
    field_x: tuple[float, float], field_y: tuple[float, float], spacing: float, pitch: float
) -> np.ndarray:
    """Sites (n, 2) of a staggered lattice inside the field, row by row from the bottom.

    Rows are ``pitch * spacing`` apart from ``field_y[0]``; sites in a row ``spacing`` apart,
    centred on the field's middle, every other row shifted by half a spacing.
    """
    mid = (field_x[0] + field_x[1]) / 2
    n_rows = int(np.floor((field_y[1] - field_y[0]) / (pitch * spacing) + 1e-9)) + 1
    reach = int(np.ceil((field_x[1] - field_x[0]) / spacing)) + 1
    rows = [np.zeros((0, 2))]
    for r in range(n_rows):
        xs = mid + (spacing / 2 if r % 2 else 0.0) + spacing * np.arange(-reach, reach + 1)
        xs = xs[(xs >= field_x[0] - 1e-9) & (xs <= field_x[1] + 1e-9)]
        rows.append(np.column_stack([xs, np.full(len(xs), field_y[0] + r * pitch * spacing)]))
    return np.concatenate(rows)


def cylinder_field(
    fixed: Mapping[str, Any],
    p: Mapping[str, float],
    rng: np.random.Generator,
    light: tuple[float, float],
    field_y: tuple[float, float],
) -> tuple[Cylinder, ...]:
    """``count`` cylinders of ``radius`` on lattice sites that ``rng`` picks, moved by ``jitter``.

    Sites whose cylinder would come nearer than ``light_clearance`` to the light are left out.
    """
    field_x = tuple(fixed["field_x"])
    sites = lattice(field_x, field_y, p["spacing"], float(fixed["row_pitch"]))
    near = np.hypot(*(sites - light).T) - p["radius"] < float(fixed["light_clearance"])
    sites = sites[~near]
    count = int(p["count"])
    if count > len(sites):
        raise LayoutError(
            f"count={count} cylinders do not fit: spacing={p['spacing']:.3g} leaves {len(sites)} "
            f"lattice sites in the field; lower count or spacing"
        )
    chosen = sites[np.sort(rng.choice(len(sites), count, replace=False))]
    chosen = chosen + rng.uniform(-p["jitter"], p["jitter"], chosen.shape)
    return tuple(Cylinder((float(x), float(y)), float(p["radius"])) for x, y in chosen)


def wall_with_hole(
    boundary: tuple[float, ...], wall_y: float, width: float, offset: float, thickness: float
) -> tuple[tuple[Wall, ...], float]:
    """A full-width wall at ``wall_y`` with a hole ``width`` wide: the walls and the hole's x.

    The hole's centre is the boundary's middle plus ``offset``, clipped so the hole stays
    within the boundary (a hole against a side leaves one piece of wall).
    """
    xmin, _, xmax, _ = boundary
    hole = float(np.clip((xmin + xmax) / 2 + offset, xmin + width / 2, xmax - width / 2))
    pieces = ((xmin, hole - width / 2), (hole + width / 2, xmax))
    walls = tuple(
        Wall((float(a), wall_y), (float(b), wall_y), thickness) for a, b in pieces if b - a > 1e-9
    )
    return walls, hole


def _light_beside(
    fixed: Mapping[str, Any], boundary: tuple[float, ...], x: float
) -> tuple[float, float]:
    """The light at ``x`` (kept ``light_margin`` inside the sides) and height ``light_y``."""
    margin = float(fixed["light_margin"])
    return float(np.clip(x, boundary[0] + margin, boundary[2] - margin)), float(fixed["light_y"])


def obstacles(cfg: Family, p: Params, rng: np.random.Generator) -> Built:
    """Round obstacles on a staggered lattice between the start band and the light (Fig. 1a)."""
    fixed = cfg["fixed"]
    light = (float(fixed["light"][0]), float(fixed["light"][1]))
    return cylinder_field(fixed, p, rng, light, tuple(fixed["field_y"])), (), light


def wall_hole(cfg: Family, p: Params, rng: np.random.Generator) -> Built:
    """A full-width wall with one hole, the light ``light_offset`` across from it (Fig. 1b)."""
    fixed, boundary = cfg["fixed"], tuple(cfg["boundary"])
    walls, hole = wall_with_hole(
        boundary, p["wall_y"], p["hole_width"], p["hole_offset"], float(fixed["thickness"])
    )
    return (), walls, _light_beside(fixed, boundary, hole + p["light_offset"])


def funnel_corridor(
    boundary: tuple[float, ...],
    mid: float,
    p: Params,
    end: float,
    floor: float,
    thickness: float,
) -> tuple[Wall, ...]:
    """A funnel into a straight corridor on the axis ``x = mid``, closed at ``end``.

    The corridor is ``p["width"]`` wide between its walls' centre lines and ``p["length"]``
    long; each funnel wall runs from the corridor's mouth down and out at
    ``p["funnel_angle"]`` degrees from the horizontal until it meets the boundary's side or
    the height ``floor``.
    """
    xmin, _, xmax, _ = boundary
    t, half, mouth = thickness, p["width"] / 2, end - p["length"]
    slope = np.tan(np.radians(p["funnel_angle"]))
    walls = []
    for side, edge in ((-1, xmin), (1, xmax)):
        corner = (mid + side * half, mouth)
        run = min(abs(edge - corner[0]), max(mouth - floor, 0.0) / slope)
        foot = (float(corner[0] + side * run), float(mouth - run * slope))
        if run > 1e-9:
            walls.append(Wall(foot, corner, t))
    walls += [Wall((mid + side * half, mouth), (mid + side * half, end), t) for side in (-1, 1)]
    walls.append(Wall((mid - half - t / 2, end), (mid + half + t / 2, end), t))
    return tuple(walls)


def corridor(cfg: Family, p: Params, rng: np.random.Generator) -> Built:
    """A funnel into a straight corridor closed at ``end_y``, the light inside it (Fig. 1c).

    The walls are :func:`funnel_corridor`'s on the boundary's middle, stopping at
    ``funnel_floor``.
    """
    fixed, boundary = cfg["fixed"], tuple(cfg["boundary"])
    mid, end = (boundary[0] + boundary[2]) / 2, float(fixed["end_y"])
    t, floor = float(fixed["thickness"]), float(fixed["funnel_floor"])
    walls = funnel_corridor(boundary, mid, p, end, floor, t)
    return (), walls, (mid, end - float(fixed["light_depth"]))


def obstacles_wall(cfg: Family, p: Params, rng: np.random.Generator) -> Built:
    """The mixed family: a cylinder lattice in front of a wall with a hole.

    The lattice's rows lie between ``field_y0`` and ``field_gap`` below the wall.
    """
    fixed, (_, walls, light) = cfg["fixed"], wall_hole(cfg, p, rng)
    top = p["wall_y"] - float(fixed["field_gap"])
    cylinders = cylinder_field(fixed, p, rng, light, (float(fixed["field_y0"]), top))
    return cylinders, walls, light


def gauntlet(cfg: Family, p: Params, rng: np.random.Generator) -> Built:
    """All three skills in a row: a cylinder field, a wall with a hole, then a corridor.

    From the start band up: the lattice's rows between ``field_y0`` and ``field_gap`` below
    the wall at ``wall_y``; the wall's hole ``hole_width`` wide at ``hole_offset`` from the
    middle; above it, ``funnel_gap`` higher, the feet of a funnel into a corridor on the
    boundary's middle, closed at ``end_y``, with the light ``light_depth`` before its end.
    """
    fixed, boundary = cfg["fixed"], tuple(cfg["boundary"])
    t, end = float(fixed["thickness"]), float(fixed["end_y"])
    mid = (boundary[0] + boundary[2]) / 2
    light = (mid, end - float(fixed["light_depth"]))
    floor = p["wall_y"] + float(fixed["funnel_gap"])
    walls, _ = wall_with_hole(boundary, p["wall_y"], p["hole_width"], p["hole_offset"], t)
    walls += funnel_corridor(boundary, mid, p, end, floor, t)
    top = p["wall_y"] - float(fixed["field_gap"])
    cylinders = cylinder_field(fixed, p, rng, light, (float(fixed["field_y0"]), top))
    return cylinders, walls, light


GENERATORS: dict[str, Generator] = {
    "obstacles": obstacles,
    "wall_hole": wall_hole,
    "corridor": corridor,
    "obstacles_wall": obstacles_wall,
    "gauntlet": gauntlet,
}
