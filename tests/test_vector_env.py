from functools import partial

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from pipeline.arena.gym_env import ArenaEnv
from pipeline.arena.registration import arena_ids, env_id
from pipeline.arena.vector_env import ArenaVectorEnv, copy_seeds
from pipeline.core.config import load_group


def make_vector(env_id, k, **kwargs):
    return gym.make_vec(env_id, num_envs=k, vectorization_mode="vector_entry_point", **kwargs)


def make_singles(arena, k, **kwargs):
    """K single envs (:class:`ArenaEnv`, a PyBullet client each), autoreset in the same step."""
    return SyncVectorEnv(
        [partial(ArenaEnv, arena, **kwargs)] * k, autoreset_mode=AutoresetMode.SAME_STEP
    )


def assert_same_infos(ours, theirs, where):
    assert sorted(ours) == sorted(theirs), f"{where}: info keys"
    for key, value in theirs.items():
        if isinstance(value, dict):
            assert_same_infos(ours[key], value, f"{where}/{key}")
        elif key == "final_obs":
            for k, obs in enumerate(value):
                assert (obs is None) == (ours[key][k] is None), f"{where}: final_obs[{k}]"
                if obs is not None:
                    assert np.array_equal(ours[key][k], obs), f"{where}: final_obs[{k}]"
        else:
            assert ours[key].dtype == value.dtype, f"{where}/{key}: dtype"
            assert np.array_equal(ours[key], value), f"{where}/{key}"


# 3 arenas x 16 copies x 250 ticks = 12,000 steps of each side, random actions
@pytest.mark.parametrize("arena", ["obstacles", "wall_hole", "corridor"])
def test_the_vector_env_steps_as_k_single_envs_do(arena):
    k, ticks, seed = 16, 250, 11
    rf = {**load_group("rf", "universal"), "max_steps": 60}  # truncations happen too
    ours = make_vector(env_id(arena), k, rf=rf)
    theirs = make_singles(arena, k, rf=rf)
    obs, info = ours.reset(seed=seed)
    ref_obs, ref_info = theirs.reset(seed=seed)
    assert np.array_equal(obs, ref_obs) and info == ref_info == {}
    actions = np.random.default_rng(seed).integers(0, 3, (ticks, k))
    ended = {"terminated": 0, "truncated": 0}
    for t, action in enumerate(actions):
        got, want = ours.step(action), theirs.step(action)
        names = ("obs", "reward", "terminated", "truncated")
        for name, a, b in zip(names, got[:4], want[:4], strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b), f"tick {t}: {name}"
        assert_same_infos(got[4], want[4], f"tick {t}")
        ended["terminated"] += int(got[2].sum())
        ended["truncated"] += int(got[3].sum())
    assert min(ended.values()) > 0, ended  # both kinds of autoreset were compared
    ours.close()
    theirs.close()


def test_the_vector_env_declares_same_step_autoreset_and_single_spaces():
    envs = make_vector("urf/Obstacles-v0", 4)
    single = gym.make("urf/Obstacles-v0")
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space.shape == (4, 11)
    assert envs.action_space == gym.spaces.MultiDiscrete([3, 3, 3, 4 - 1])
    assert isinstance(envs.unwrapped, ArenaVectorEnv) and envs.num_envs == 4
    assert envs.unwrapped.batch.core.client is not None  # one PyBullet client for all four
    envs.close()
    assert envs.unwrapped.batch.core.client is None and envs.closed
    single.close()


def test_reaching_the_light_resets_the_copy_in_the_same_step():
    envs = make_vector("urf/Open-v0", 2)
    lx, ly = envs.unwrapped.batch.layout.light
    envs.reset(seed=0, options={"pose": [(lx - 0.22, ly, 0.0), (2.0, 1.0, 0.0)]})
    obs, reward, terminated, truncated, info = envs.step(np.array([0, 0]))
    assert reward.tolist() == [100.0, 0.0] and terminated.tolist() == [True, False]
    assert info["_final_obs"].tolist() == [True, False] and info["final_obs"][1] is None
    assert info["final_obs"][0][0] <= 0.2  # the last observation: at the light
    assert obs[0][0] > 1.0  # the new episode's first: back in the start region
    assert info["final_info"]["reached_light"].tolist() == [True, False]
    assert info["_reached_light"].tolist() == [False, True]  # copy 0 reports its reset info
    envs.close()


def test_seeds_go_to_the_copies_as_sync_vector_env_gives_them():
    assert copy_seeds(5, 3) == [5, 6, 7] and copy_seeds(None, 2) == [None, None]
    assert copy_seeds([1, None], 2) == [1, None]
    envs = make_vector("urf/WallHole-v0", 3)
    first, _ = envs.reset(seed=[4, 9, 4])
    assert np.array_equal(first[0], first[2]) and not np.array_equal(first[0], first[1])
    again, _ = envs.reset(seed=[4, 9, 4])
    assert np.array_equal(first, again)
    single = gym.make("urf/WallHole-v0")
    assert np.array_equal(single.reset(seed=9)[0], first[1])
    with pytest.raises(ValueError, match="one seed per copy: 3, got 2"):
        envs.reset(seed=[1, 2])
    envs.close()


def test_render_draws_one_copy():
    envs = make_vector("urf/Open-v0", 2, render_mode="rgb_array")
    envs.reset(options={"pose": [(1.0, 0.5, 0.0), (3.0, 2.5, 1.5)]})
    first = envs.render()
    envs.unwrapped.render_copy = 1
    second = envs.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    single = gym.make("urf/Open-v0", render_mode="rgb_array")
    single.reset(options={"pose": (3.0, 2.5, 1.5)})
    assert np.array_equal(second, single.render()) and not np.array_equal(first, second)
    envs.close()
    single.close()
    assert make_vector("urf/Open-v0", 1).render() is None


@pytest.mark.parametrize("num_envs", [0, -3])
def test_fewer_than_one_copy_is_refused(num_envs):
    with pytest.raises(ValueError, match=f"num_envs must be >= 1, got {num_envs}"):
        make_vector("urf/Open-v0", num_envs)


def test_actions_of_the_wrong_shape_or_range_are_refused():
    envs = make_vector("urf/Open-v0", 2)
    envs.reset(seed=0)
    for bad in (np.array([0]), np.array([0, 3]), np.array([[0, 1]])):
        with pytest.raises(ValueError, match="actions must be 2 integers in 0..2"):
            envs.step(bad)
    envs.close()


def test_the_time_limit_is_the_universal_rfs_or_a_shorter_max_episode_steps():
    limit = load_group("rf", "universal")["max_steps"]
    for kwargs, steps in (({}, limit), ({"max_episode_steps": 7}, 7)):
        envs = make_vector("urf/Open-v0", 1, **kwargs)
        assert envs.unwrapped.batch.rf.max_steps == steps
        envs.reset(options={"pose": (2.0, 1.0, np.pi / 2)})
        truncated = [envs.step(np.array([1]))[3][0] for _ in range(steps)]
        assert truncated == [False] * (steps - 1) + [True]  # circling, far from the light
        envs.close()


def test_every_arena_id_makes_a_vector_env():
    for arena_env_id in arena_ids():
        envs = make_vector(arena_env_id, 2)
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, 11) and envs.observation_space.contains(obs)
        envs.close()


def test_the_vector_env_is_the_class_gym_make_vec_returns():
    assert isinstance(
        ArenaVectorEnv(3, "open"), gym.vector.VectorEnv
    )  # usable without gym.make_vec too
