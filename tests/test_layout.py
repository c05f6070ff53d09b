import copy

import pytest

from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.layout import LayoutError, load_layout, validate_layout
from pipeline.config import load_group

SHIPPED = ["obstacles", "wall_hole", "corridor", "open"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_layouts_are_valid(name):
    validate_layout(load_layout(name), robot_radius=0.1, k_min=0.2)


def test_unknown_arena_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown arena 'maze'; known: corridor, obstacles"):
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
