"""The gauntlet family: every skill on the way to the light, solvable, the same per seed."""

import numpy as np
import pytest

from pipeline.arena.layout import load_layout
from pipeline.core.config import load_group
from pipeline.design.family import check_solvable, load_family, sample_layout
from pipeline.design.suite import load_suite

FAMILY = load_family("gauntlet")
RF = load_group("rf", "universal")


def farthest_corner(layout) -> float:
    xmin, ymin, xmax, ymax = layout.boundary
    corners = np.array([[xmin, ymin], [xmin, ymax], [xmax, ymin], [xmax, ymax]])
    return float(np.hypot(*(corners - layout.light).T).max())


def test_the_default_layout_is_the_shipped_arena():
    sampled, shipped = sample_layout(FAMILY, {}, 0, name="gauntlet"), load_layout("gauntlet")
    assert sampled == shipped


def test_a_layout_chains_a_field_a_wall_with_a_hole_and_a_corridor_before_the_light():
    layout = load_layout("gauntlet")
    assert len(layout.cylinders) == 3
    wall_y = 1.75
    below = [c for c in layout.cylinders if c.centre[1] < wall_y]
    assert len(below) == len(layout.cylinders)  # the field lies between the start and the wall
    pieces = [w for w in layout.walls if w.start[1] == w.end[1] == wall_y]
    assert len(pieces) == 2  # the wall, cut by its hole
    sides = [w for w in layout.walls if w.start[0] == w.end[0]]
    assert len(sides) == 2 and all(w.end[1] > layout.light[1] for w in sides)  # the corridor
    assert layout.light[1] > wall_y and farthest_corner(layout) < float(RF["k_max"])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_same_seed_gives_the_same_layout_and_another_seed_moves_the_field(seed):
    params = {"count": 3, "jitter": 0.1}
    a, b = sample_layout(FAMILY, params, seed), sample_layout(FAMILY, params, seed)
    assert a == b
    other = sample_layout(FAMILY, params, seed + 10)
    assert [c.centre for c in other.cylinders] != [c.centre for c in a.cylinders]


def test_the_held_out_suite_has_twenty_or_more_solvable_layouts_with_their_starts():
    suite = load_suite("gauntlet")
    assert len(suite.layouts) >= 20 and len({lay.name for lay in suite.layouts}) == len(
        suite.layouts
    )
    for layout, starts in zip(suite.layouts, suite.starts, strict=True):
        check_solvable(layout, 0.1, float(RF["k_min"]), float(RF["k_max"]), 0.02)
        assert len(starts) == 5 and len(layout.cylinders) >= 2
    assert load_suite("gauntlet").layouts == suite.layouts  # seeded: the same every time
