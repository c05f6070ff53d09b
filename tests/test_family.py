"""Arena families: deterministic, valid and solvable samples; refusals; conf/arena files."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from support import compose_config, run_module

from pipeline.arena.layout import Cylinder, LayoutError, Wall, load_layout, validate_layout
from pipeline.core.config import container, known_options
from pipeline.design.family import (
    load_family,
    param_space,
    promote,
    resolve_params,
    sample_layout,
    write_arena,
)
from pipeline.design.reach import unreachable
from pipeline.design.suite import draw_params

REPO = Path(__file__).resolve().parents[1]
FAMILIES = ["obstacles", "wall_hole", "corridor", "obstacles_wall", "gauntlet"]
RADIUS, K_MIN = 0.1, 0.2  # conf/robot/default.yaml, conf/rf/universal.yaml


def test_every_shipped_family_is_under_test():
    assert known_options("arena_family") == sorted(FAMILIES)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_same_seed_gives_the_same_layout(family):
    cfg, rng = load_family(family), np.random.default_rng(5)
    params = draw_params(cfg, rng)
    while not usable(cfg, params):
        params = draw_params(cfg, rng)
    first = [sample_layout(cfg, {}, seed) for seed in range(5)]
    assert first == [sample_layout(cfg, {}, seed) for seed in range(5)]
    assert sample_layout(cfg, params, 1) == sample_layout(cfg, params, 1)


def usable(cfg, params):
    try:
        sample_layout(cfg, params, 1)
    except LayoutError:
        return False
    return True


def test_the_seed_moves_the_cylinders():
    cfg = load_family("obstacles")
    a, b = sample_layout(cfg, {}, 0), sample_layout(cfg, {}, 1)
    assert a.cylinders != b.cylinders and a.walls == b.walls == ()


def check_usable(layout, finer=True):
    """Valid as a conf/arena file is; solvable on a grid three times as fine as the family's.

    The finer grid holds the family grid's cell centres (3 is odd) and its margin is a third
    as wide, so a path found on the family grid must be found again: this checks the code.
    """
    validate_layout(layout, RADIUS, K_MIN)
    if finer:
        assert unreachable(layout, RADIUS, K_MIN, resolution=0.02 / 3) is None, layout.name


@pytest.mark.parametrize("family", FAMILIES)
def test_every_sample_at_the_defaults_is_valid_and_solvable(family):
    cfg = load_family(family)
    for seed in range(200):
        check_usable(sample_layout(cfg, {}, seed), finer=seed % 10 == 0)


@pytest.mark.parametrize("family", FAMILIES)
def test_a_sample_anywhere_in_the_ranges_is_usable_or_refused_with_a_reason(family):
    cfg, rng = load_family(family), np.random.default_rng(0)
    usable = 0
    for seed in range(200):
        try:
            layout = sample_layout(cfg, draw_params(cfg, rng), seed)
        except LayoutError as e:
            assert f"arena {family}_{seed}" in str(e) and "\n" not in str(e)
            continue
        check_usable(layout, finer=seed % 10 == 0)
        usable += 1
    assert usable >= 60  # most of the ranges can be built


def test_the_defaults_rebuild_the_paper_arenas():
    for family in ("wall_hole", "corridor"):
        sampled, paper = sample_layout(load_family(family), {}, 0), load_layout(family)
        assert sampled.light == pytest.approx(paper.light)
        assert sampled.start == paper.start and sampled.boundary == paper.boundary
        for a, b in zip(sampled.walls, paper.walls, strict=True):
            assert np.allclose([a.start, a.end], [b.start, b.end], atol=1e-3), family
    sampled, paper = sample_layout(load_family("obstacles"), {}, 0), load_layout("obstacles")
    got = np.array([c.centre for c in sampled.cylinders])
    assert np.abs(got - [c.centre for c in paper.cylinders]).max() < 0.05 + 0.08  # jitter + rows


def test_a_hole_narrower_than_the_robot_is_refused():
    cfg = load_family("wall_hole")
    with pytest.raises(LayoutError, match="no collision-free path for a robot of radius 0.1"):
        sample_layout(cfg, {"hole_width": 0.15}, 0)
    check_usable(sample_layout(cfg, {"hole_width": 0.25}, 0))


def test_the_path_check_on_hand_made_layouts():
    base = sample_layout(load_family("wall_hole"), {}, 0)
    closed = dataclasses.replace(base, walls=(Wall((0.0, 2.0), (4.0, 2.0), 0.1),))
    assert unreachable(base, RADIUS, K_MIN) is None
    assert "from (" in unreachable(closed, RADIUS, K_MIN)
    ring = dataclasses.replace(closed, walls=(), cylinders=(Cylinder(base.light, 0.35),))
    assert "no point within k_min=0.2 of the light" in unreachable(ring, RADIUS, K_MIN)
    with pytest.raises(ValueError, match="grid resolution must be > 0"):
        unreachable(base, RADIUS, K_MIN, resolution=0.0)


def test_a_start_cut_off_from_the_light_is_named():
    """Half the start band walled in: the first start that cannot get out is named."""
    base = sample_layout(load_family("wall_hole"), {}, 0)
    pen = (Wall((2.0, 0.0), (2.0, 1.5), 0.1), Wall((2.0, 1.5), (4.0, 1.5), 0.1))
    start = dataclasses.replace(base.start, x=(0.4, 1.9))
    assert (
        unreachable(dataclasses.replace(base, walls=base.walls + pen, start=start), RADIUS, K_MIN)
        is None
    )
    why = unreachable(dataclasses.replace(base, walls=base.walls + pen), RADIUS, K_MIN)
    assert why.startswith("no collision-free path") and float(why.split("(")[1].split(",")[0]) > 2.0


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"hole_width": 2.0}, r"^family wall_hole: hole_width=2.0 must be within \[0.1, 1.5\]$"),
        ({"wall_y": -1}, r"^family wall_hole: wall_y=-1 must be within \[1.4, 2.8\]$"),
        ({"holes": 2}, r"unknown parameters \['holes'\]; known: \['hole_offset'"),
    ],
)
def test_parameters_out_of_range_are_refused_in_one_line(params, message):
    with pytest.raises(ValueError, match=message):
        sample_layout(load_family("wall_hole"), params, 0)


def test_a_count_must_be_a_whole_number_in_range():
    cfg = load_family("obstacles")
    with pytest.raises(ValueError, match=r"count=2.5 must be an integer in \[0, 14\]"):
        resolve_params(cfg, {"count": 2.5})
    assert resolve_params(cfg, {"count": 3.0})["count"] == 3


def test_the_ranges_are_readable_for_a_sweep():
    space = param_space(load_family("corridor"))
    assert list(space) == ["width", "length", "funnel_angle"]
    assert (space["width"].low, space["width"].high, space["width"].default) == (0.35, 1.4, 0.6)
    assert param_space(load_family("obstacles"))["count"].integer


def test_a_written_layout_loads_back_identical_and_trains(tmp_path):
    from pipeline.stages.train import run

    layout = sample_layout(load_family("obstacles_wall"), {"count": 3}, 4, name="sampled")
    path = tmp_path / "conf" / "arena" / "sampled.yaml"
    write_arena(path, layout, copies=64, note="family obstacles_wall, seed 4")
    assert path.read_text().startswith("# family obstacles_wall, seed 4\nname: sampled\n")
    assert load_layout(yaml.safe_load(path.read_text())) == layout
    cfg = compose_config(
        f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
        "arena=sampled",
        "tracking=off",
        f"out_dir={tmp_path / 'run'}",
        "agent.total_steps=640",
        "arena.copies=8",
        "agent.select_episodes=0",
        "eval.episodes=8",
        "eval.trajectories=2",
    )
    assert load_layout(container(cfg.arena)) == layout
    metrics = run(cfg)
    assert metrics["train/steps"] == 640 and 0.0 <= metrics["eval/success_rate"] <= 1.0


def test_an_arena_file_must_be_named_after_its_layout(tmp_path):
    layout = sample_layout(load_family("corridor"), {}, 0)
    with pytest.raises(ValueError, match="must be named corridor_0.yaml"):
        write_arena(tmp_path / "other.yaml", layout, copies=64)


def cli(*args, cwd):
    return run_module("pipeline.design.family", *args, cwd=cwd, timeout=120)


def test_the_command_line_samples_writes_and_draws(tmp_path):
    proc = cli(
        "sample",
        "wall_hole",
        "seed=2",
        "hole_width=0.8",
        "--write",
        "x.yaml",
        "--figure",
        "x.png",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0] == "x: 0 cylinders, 2 walls, light (3.0, 3.3)"
    layout = load_layout(yaml.safe_load((tmp_path / "x.yaml").read_text()))
    assert layout == sample_layout(load_family("wall_hole"), {"hole_width": 0.8}, 2, name="x")
    assert (tmp_path / "x.png").stat().st_size > 0
    bad = cli("sample", "wall_hole", "hole_width=3", cwd=tmp_path)
    assert bad.returncode == 1
    assert bad.stderr.strip() == "family wall_hole: hole_width=3 must be within [0.1, 1.5]"
    ranges = cli("params", "corridor", cwd=tmp_path)
    assert ranges.stdout.splitlines()[0] == "width: [0.35, 1.4] default 0.6"


def test_promote_copies_a_checked_arena_file_and_refuses_to_overwrite(tmp_path):
    layout = sample_layout(load_family("obstacles"), {}, 1, name="designed-x")
    write_arena(tmp_path / "designed-x.yaml", layout, copies=64, note="a search's best")
    target = promote(tmp_path / "designed-x.yaml", tmp_path / "conf" / "arena")
    assert target == tmp_path / "conf" / "arena" / "designed-x.yaml"
    assert target.read_text() == (tmp_path / "designed-x.yaml").read_text()
    with pytest.raises(ValueError, match="exists already: remove it or pass --force"):
        promote(tmp_path / "designed-x.yaml", tmp_path / "conf" / "arena")
    assert promote(tmp_path / "designed-x.yaml", tmp_path / "conf" / "arena", force=True)
    with pytest.raises(ValueError, match="does not exist"):
        promote(tmp_path / "nothing.yaml", tmp_path / "conf" / "arena")


def test_promote_refuses_a_layout_with_no_way_to_the_light(tmp_path):
    spec = yaml.safe_load((REPO / "conf/arena/wall_hole.yaml").read_text())
    spec["name"], spec["walls"] = (
        "closed",
        [{"start": [0.0, 2.0], "end": [4.0, 2.0], "thickness": 0.1}],
    )
    (tmp_path / "closed.yaml").write_text(yaml.safe_dump(spec))
    proc = cli("promote", str(tmp_path / "closed.yaml"), f"--to={tmp_path}/arena", cwd=tmp_path)
    assert proc.returncode == 1 and proc.stderr.startswith("error: arena closed: ")
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "arena").exists()
