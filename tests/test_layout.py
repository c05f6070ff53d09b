import copy
import subprocess
import sys

import numpy as np
import pytest
from geometry_oracle import cast

from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.layout import LayoutError, load_layout, parse_layout, validate_layout
from pipeline.core.config import load_group

SHIPPED = ["obstacles", "wall_hole", "corridor", "open", "designed-heldout", "gauntlet"]
SHIPPED += [  # the family samples that docs/order.md orders with the paper arenas
    "sample-obstacles-3",
    "sample-wall_hole-1",
    "sample-obstacles_wall-0",
    "sample-corridor-2",
]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_layouts_are_valid(name):
    validate_layout(load_layout(name), robot_radius=0.1, k_min=0.2)


def test_unknown_arena_lists_the_known_ones():
    known = ", ".join(sorted(SHIPPED))  # every file of conf/arena
    with pytest.raises(ValueError, match=f"^unknown arena 'maze'; known: {known}$"):
        load_layout("maze")


def spec(**changes):
    s = copy.deepcopy(load_group("arena", "obstacles"))
    s.update(changes)
    return s


def test_start_region_inside_an_obstacle_is_refused():
    bad = spec(cylinders=[{"centre": [2.0, 0.5], "radius": 0.3}])
    with pytest.raises(LayoutError, match="start region overlaps an obstacle"):
        validate_layout(load_layout(bad), 0.1, 0.2)


def test_light_outside_the_boundary_is_refused():
    with pytest.raises(LayoutError, match="light .* outside the boundary"):
        validate_layout(load_layout(spec(light=[2.0, 4.5])), 0.1, 0.2)


def test_start_region_outside_the_boundary_is_refused():
    bad = spec(start={"x": [0.4, 3.6], "y": [-0.5, 0.8], "yaw": [0, 1]})
    with pytest.raises(LayoutError, match="start region .* outside the boundary"):
        validate_layout(load_layout(bad), 0.1, 0.2)


def test_unknown_layout_key_is_refused():
    with pytest.raises(LayoutError, match="unknown keys \\['holes'\\]"):
        load_layout(spec(holes=[]))


def test_rf_with_k_min_not_below_k_max_is_refused_before_building():
    rf = {"k_min": 6.0, "k_max": 0.2, "max_steps": 500}
    with pytest.raises(ValueError, match="k_min < k_max"):
        make_arena_batch("obstacles", copies=1, rf=rf)


def test_culling_rectangles_hold_every_obstacle(rng):
    """Points on and inside each obstacle lie in a culling rectangle (none grown)."""
    for name in SHIPPED:
        layout = load_layout(name)
        rects = layout.rectangles()
        xmin, ymin, xmax, ymax = layout.boundary
        xy = rng.uniform((xmin, ymin), (xmax, ymax), (20000, 2))
        solid = xy[layout.clearance(xy) <= 0.0]
        assert rects.hold(solid).all(), name
        assert len(solid) > 0 or not (layout.cylinders or layout.walls)


def test_culling_rectangles_are_tight_and_grow_by_the_pad():
    layout = load_layout("wall_hole")
    wall = layout.walls[0]
    rects = layout.rectangles(pad=0.1)
    along = np.array([np.cos(wall.yaw), np.sin(wall.yaw)])
    across = np.array([-along[1], along[0]])
    end = np.asarray(wall.end) + 0.1 * along
    assert rects.hold(np.array([end - 0.01 * along, end + 0.01 * along])).tolist() == [
        True,
        False,
    ]
    side = np.asarray(wall.centre) + (wall.thickness / 2 + 0.1) * across
    assert rects.hold(np.array([side - 0.01 * across, side + 0.01 * across])).tolist() == [
        True,
        False,
    ]


def test_segments_meet_a_rectangle_exactly_when_they_cross_it():
    layout = parse_layout(
        {
            "name": "one wall",
            "boundary": [0, 0, 4, 4],
            "light": [2, 3.5],
            "start": {"x": [0, 1], "y": [0, 1], "yaw": [0, 0]},
            "walls": [{"start": [1.0, 2.0], "end": [3.0, 2.0], "thickness": 0.2}],
        }
    )
    rects = layout.rectangles()
    origin = np.array([[2.0, 1.0]])
    ends = np.array(
        [
            [
                [2.0, 1.85],  # stops short of the wall
                [2.0, 1.95],  # ends inside it
                [2.0, 3.0],  # crosses it
                [0.5, 1.0],  # runs parallel, below it
                [0.0, 2.0],  # passes below its left end
                [0.9, 2.2],  # clips its left end
            ]
        ]
    )
    assert rects.meet(origin, ends).tolist() == [[False, True, True, False, False, True]]
    inside = np.array([[2.0, 2.0]])
    assert rects.meet(inside, np.array([[[2.5, 2.0]]])).tolist() == [[True]]


def test_rays_that_hit_an_obstacle_meet_its_rectangle(rng):
    """Against the analytic ray cast: no ray that hits something is ever culled."""
    for name in ("obstacles", "wall_hole", "corridor"):
        layout = load_layout(name)
        rects = layout.rectangles()
        origin = rng.uniform(0.0, 4.0, (400, 2))
        origin = origin[layout.clearance(origin) > 0]
        angles = rng.uniform(-np.pi, np.pi, (len(origin), 9))
        reach = 1.1
        ends = origin[:, None] + reach * np.stack([np.cos(angles), np.sin(angles)], -1)
        met = rects.meet(origin, ends)
        hits = np.array(
            [
                [cast(layout, o, a)[0] <= reach for a in row]
                for o, row in zip(origin, angles, strict=True)
            ]
        )
        assert hits.any() and not (hits & ~met).any(), name
        assert (~met).any(), name  # and some rays are culled


def test_building_arenas_prints_nothing_on_standard_output():
    """PyBullet's C code prints ``argv[0]=`` at every connect; a suite of 80 layouts would
    print it 80 times. The arena's own output (the print after it) still gets through."""
    code = (
        "from pipeline.arena.episodes import make_arena_batch\n"
        "for name in ('obstacles', 'corridor'):\n"
        "    make_arena_batch(name, copies=2).close()\n"
        "print('built')\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    assert out == "built\n"
