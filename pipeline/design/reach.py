"""Whether the robot can get from the start region to the light: a flood fill on a grid.

The robot's centre may be wherever it stays inside the boundary and at least its radius
from every obstacle (:meth:`~pipeline.arena.layout.Layout.clearance`): the obstacles
inflated by the robot radius. The arena is cut into square cells of side ``resolution``;
two free cells touching along an edge are connected (no diagonal steps). A cell is free
when its centre is clear by the robot radius plus half a cell: the clearance changes by at
most the distance moved, so the whole segment between two connected centres is clear by
the radius, and a path on the grid is a collision-free path of the robot. The test is
conservative: a passage counts as open when it is wider than the robot's diameter plus two
cells, and may count as closed below that. The light is reached from the cells whose centre
lies within ``k_min`` of it.
"""

import numpy as np
from scipy import ndimage

from pipeline.arena.layout import Layout


def free_cells(layout: Layout, robot_radius: float, resolution: float) -> tuple[np.ndarray, ...]:
    """``(free, x, y)``: the cells whose centre is clear by ``robot_radius + resolution / 2``.

    ``free`` is (ny, nx) bool; ``x`` (nx,) and ``y`` (ny,) are the centres' coordinates.
    """
    if resolution <= 0:
        raise ValueError(f"grid resolution must be > 0 m, got {resolution}")
    xmin, ymin, xmax, ymax = layout.boundary
    x = np.arange(xmin + resolution / 2, xmax, resolution)
    y = np.arange(ymin + resolution / 2, ymax, resolution)
    gx, gy = np.meshgrid(x, y)
    clear = layout.clearance(np.stack([gx, gy], axis=-1))
    return clear >= robot_radius + resolution / 2, x, y


def unreachable(
    layout: Layout, robot_radius: float, k_min: float, resolution: float = 0.02
) -> str | None:
    """Why the light cannot be reached from some start, or None when it can from every start.

    Every free cell of the start region (cells less than half a cell from an obstacle's
    inflated edge do not count) must be connected to a free cell within ``k_min`` of the
    light; the message names the first start point that is not.
    """
    free, x, y = free_cells(layout, robot_radius, resolution)
    gx, gy = np.meshgrid(x, y)
    near_light = np.hypot(gx - layout.light[0], gy - layout.light[1]) <= k_min
    goal = free & near_light
    if not goal.any():
        return (
            f"no point within k_min={k_min} of the light {layout.light} is clear of the "
            f"obstacles by the robot radius {robot_radius}"
        )
    s = layout.start
    in_start = (gx >= s.x[0]) & (gx <= s.x[1]) & (gy >= s.y[0]) & (gy <= s.y[1])
    if not in_start.any():  # a region thinner than a cell: the cells nearest to its centre
        d = np.hypot(gx - np.mean(s.x), gy - np.mean(s.y))
        in_start = d == d.min()
    labels, _ = ndimage.label(free)
    lit = np.unique(labels[goal])
    stuck = in_start & free & ~np.isin(labels, lit)
    if stuck.any():
        row, col = np.argwhere(stuck)[0]
        return (
            f"no collision-free path for a robot of radius {robot_radius} from "
            f"({x[col]:.2f}, {y[row]:.2f}) in the start region to the light {layout.light}"
        )
    return None
