import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

from pipeline.arena.layout import LayoutError, load_layout
from pipeline.core.config import CONF_DIR
from pipeline.design.family import main as family_cli
from pipeline.design.family_env import family_env


@pytest.mark.parametrize(
    ("family", "seed", "params"),
    [
        ("obstacles", 3, {"count": 6}),
        ("wall_hole", 1, {"hole_width": 0.8, "light_offset": -1.0}),
        ("corridor", 2, {"width": 0.9}),
        ("obstacles_wall", 0, {}),
    ],
)
def test_the_family_id_makes_the_layout_the_family_cli_samples(tmp_path, family, seed, params):
    path = tmp_path / f"{family}_{seed}.yaml"  # the CLI names the layout after its file
    given = [f"{key}={value}" for key, value in params.items()]
    family_cli(["sample", family, f"seed={seed}", *given, "--write", str(path)])
    sampled = load_layout(yaml.safe_load(path.read_text()))
    env = gym.make("urf/Family-v0", family=family, seed=seed, **params)
    assert env.unwrapped.layout == sampled
    assert env.spec.max_episode_steps == 500
    env.close()


def test_the_family_id_passes_check_env_and_its_seed_picks_the_layout():
    env = gym.make("urf/Family-v0", family="obstacles", seed=3, count=6)
    check_env(env.unwrapped, skip_render_check=True)
    other = gym.make("urf/Family-v0", family="obstacles", seed=4, count=6)
    assert len(env.unwrapped.layout.cylinders) == 6
    assert env.unwrapped.layout.cylinders != other.unwrapped.layout.cylinders
    env.close()
    other.close()


def test_the_family_id_makes_a_vector_env_of_its_layout():
    envs = gym.make_vec(
        "urf/Family-v0",
        num_envs=4,
        vectorization_mode="vector_entry_point",
        family="wall_hole",
        seed=1,
        hole_width=0.8,
    )
    single = family_env("wall_hole", seed=1, hole_width=0.8)
    assert envs.unwrapped.batch.layout == single.layout
    obs, _ = envs.reset(seed=5)
    assert np.array_equal(obs[0], single.reset(seed=5)[0])
    envs.close()
    single.close()


FAMILIES = sorted(p.stem for p in (CONF_DIR / "arena_family").glob("*.yaml"))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, f"urf/Family-v0 needs family=<name>, one of: {', '.join(FAMILIES)}$"),
        ({"family": "maze"}, f"unknown arena_family 'maze'; known: {', '.join(FAMILIES)}"),
        ({"family": "obstacles", "holes": 2}, r"family obstacles: unknown parameters \['holes'\]"),
        ({"family": "wall_hole", "hole_width": 2.0}, r"hole_width=2.0 must be within \[0.1, 1.5\]"),
    ],
)
def test_bad_family_arguments_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ValueError, match=message) as e:
        gym.make("urf/Family-v0", **kwargs)
    assert "\n" not in str(e.value)


def test_an_unsolvable_layout_is_refused():
    with pytest.raises(LayoutError, match="no collision-free path"):
        gym.make("urf/Family-v0", family="wall_hole", hole_width=0.15)
