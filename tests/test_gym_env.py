import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from support import ARENA_IDS

from pipeline.arena.gym_env import ArenaEnv
from pipeline.arena.layout import LayoutError
from pipeline.arena.registration import arena_ids
from pipeline.core.config import known_options, load_group


@pytest.mark.parametrize("env_id", sorted(arena_ids()))
def test_check_env_passes_on_every_registered_arena(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == 500  # the universal RF's time limit
    env.close()


def test_every_arena_file_is_an_id_and_the_paper_ids_are_unchanged():
    ids = arena_ids()
    assert sorted(ids.values()) == known_options("arena")
    assert {i: ids[i] for i in ARENA_IDS} == dict(
        zip(ARENA_IDS, ["obstacles", "wall_hole", "corridor", "open"], strict=True)
    )
    assert ids["urf/SampleObstaclesWall0-v0"] == "sample-obstacles_wall-0"
    assert all(env_id in gym.registry for env_id in ids)


def test_public_contract():
    env = gym.make("urf/Corridor-v0").unwrapped
    assert env.observation_space.shape == (11,)
    assert env.observation_space.dtype == np.float32
    assert env.action_space.n == 3
    assert len(env.sensor_angles) == 9
    assert env.sensor_range == 1.0 and env.robot_radius == 0.1
    assert env.layout.name == "corridor" and len(env.layout.walls) == 5


def test_reset_places_the_robot_exactly():
    env = gym.make("urf/Obstacles-v0").unwrapped
    env.reset(options={"pose": (1.234, 0.5, -0.7)})
    assert env.pose == pytest.approx((1.234, 0.5, -0.7))


@pytest.mark.parametrize("pose", [(2.0, 1.5, 0.0), (2.0, 1.7, 1.0), (-0.5, 1.0, 0.0)])
def test_reset_refuses_poses_in_obstacles_or_outside(pose):
    env = gym.make("urf/Obstacles-v0").unwrapped
    with pytest.raises(LayoutError, match="pose .* (overlaps an obstacle|outside the boundary)"):
        env.reset(options={"pose": pose})


@pytest.mark.parametrize("pose", [(1.0, 0.5, float("nan")), (float("inf"), 0.5, 0.0)])
def test_reset_refuses_poses_that_are_not_finite(pose):
    env = gym.make("urf/Obstacles-v0").unwrapped
    with pytest.raises(LayoutError, match="arena obstacles: pose .* is not finite"):
        env.reset(options={"pose": pose})


def test_rgb_array_renders_the_arena_with_the_robot():
    env = gym.make("urf/Open-v0", render_mode="rgb_array")
    env.reset(options={"pose": (1.0, 0.5, 0.0)})
    first = env.render()
    env.reset(options={"pose": (3.0, 2.5, 1.5)})
    moved = env.render()
    env.close()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape == moved.shape and not np.array_equal(first, moved)


def test_an_unknown_render_mode_is_refused():
    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array', got 'ansi'"):
        gym.make("urf/Open-v0", render_mode="ansi")


def test_random_starts_come_from_the_start_region():
    env = gym.make("urf/WallHole-v0").unwrapped
    s = env.layout.start
    for seed in range(20):
        env.reset(seed=seed)
        x, y, _ = env.pose
        assert s.x[0] <= x <= s.x[1] and s.y[0] <= y <= s.y[1]


def rollout(env_id, seed, steps=200):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return trace


def test_same_seed_gives_identical_trajectories():
    a, b = rollout("urf/Obstacles-v0", 7), rollout("urf/Obstacles-v0", 7)
    c = rollout("urf/Obstacles-v0", 8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_reaching_the_light_pays_100_and_terminates():
    env = gym.make("urf/Open-v0").unwrapped
    lx, ly = env.layout.light
    env.reset(options={"pose": (lx - 0.22, ly, 0.0)})
    _, reward, terminated, truncated, info = env.step(0)
    assert (reward, terminated, truncated, info["reached_light"]) == (100.0, True, False, True)


def test_leaving_the_boundary_pays_minus_1_and_terminates():
    env = gym.make("urf/Open-v0").unwrapped
    env.reset(options={"pose": (2.0, 0.02, -np.pi / 2)})
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["reached_light"]) == (-1.0, True, False)


def ended_episode(end: str) -> ArenaEnv:
    """An Open arena env whose episode just ended by ``end`` (terminated or truncated)."""
    rf = {**load_group("rf", "universal"), "max_steps": 2}
    env = ArenaEnv("open", rf=rf)
    lx, ly = env.layout.light
    env.reset(options={"pose": (lx - 0.22, ly, 0.0) if end == "terminated" else (2.0, 1.0, 0.0)})
    for _ in range(2):
        *_, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    assert (terminated, truncated) == (end == "terminated", end == "truncated")
    return env


@pytest.mark.parametrize("end", ["terminated", "truncated"])
def test_step_after_the_episode_ended_needs_a_reset(end):
    env = ended_episode(end)
    pose = env.pose
    for _ in range(2):
        with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\)"):
            env.step(0)
    assert env.pose == pose  # the robot did not move
    env.reset(options={"pose": (2.0, 1.0, 0.0)})
    _, reward, terminated, truncated, _ = env.step(0)
    assert (reward, terminated, truncated) == (0.0, False, False)
    env.close()


def test_step_after_the_episode_ended_needs_a_reset_through_gym_make():
    env = gym.make("urf/Open-v0")
    lx, ly = env.unwrapped.layout.light
    env.reset(options={"pose": (lx - 0.22, ly, 0.0)})
    assert env.step(0)[2]  # terminated at the light
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\)"):
        env.step(0)
    env.reset(seed=0)
    env.step(0)
    env.close()


HOLE_CORNER = np.array([1.3, 2.05])  # wall_hole: the upper corner of the right wall at the hole


def stuck_at_the_hole_corner(env, start):
    """Drive the robot from ``start`` (x, y) into the hole's corner until three moves in a
    row are refused, then turn left, left, right, right against it (all refused)."""
    x, y = start
    env.reset(options={"pose": (x, y, float(np.arctan2(*(HOLE_CORNER - start)[::-1])))})
    refused = 0
    while refused < 3:
        *_, info = env.step(0)
        refused = refused + 1 if info["blocked"] else 0
    for action in (1, 1, 2, 2):
        *_, terminated, truncated, info = env.step(action)
        assert info["blocked"] and not (terminated or truncated)
    return np.array(env.pose[:2])


# starts from which PyBullet 3.2.7 kept a stale -2.2 m penetration of the corner after the reset
@pytest.mark.parametrize("start", [(0.7, 2.6), (0.75, 2.6), (0.8, 2.5), (1.05, 2.3), (1.15, 2.2)])
def test_a_free_pose_far_from_where_the_robot_was_stuck_is_accepted(start):
    env = gym.make("urf/WallHole-v0").unwrapped
    stuck = stuck_at_the_hole_corner(env, np.array(start))
    assert np.linalg.norm(stuck - HOLE_CORNER) < env.robot_radius + 0.05  # a step from it
    # 2 m away, through the wall on the line from the robot to the corner: a start pose
    far = stuck + 2.0 * (HOLE_CORNER - stuck) / np.linalg.norm(HOLE_CORNER - stuck)
    assert env.layout.inside(far) and env.layout.clearance(far) > 0.5
    env.reset(options={"pose": (*far, 0.0)})
    assert env.pose[:2] == pytest.approx(tuple(far))
    *_, info = env.step(0)  # and it moves from there
    assert not info["blocked"]
    env.close()
