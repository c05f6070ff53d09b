"""Proximity and light sensors against analytic 2-D geometry.

Bounds (measured, see docs/design.md): against walls PyBullet's rays agree with the exact
rectangle to float precision except within 2 cm of a box corner, where Bullet's convex
ray cast rounds the corner (up to ~1 cm seen) — those hits are excluded. Against cylinders
the hit point lies within 1.5 mm of the true circle (Bullet's convex approximation); the
distance along a ray magnifies that by 1/cos(incidence), so readings are compared at
incidence below 60 degrees, within 2.5 mm.
"""

import gymnasium as gym
import numpy as np
import pytest
from geometry_oracle import cast, rectangle_corners
from support import random_free_poses

from pipeline.arena.core import OBSTACLE_GROUP
from pipeline.arena.episodes import make_arena_batch


def near_a_corner(layout, point, margin=0.02):
    return any(
        np.min(np.linalg.norm(rectangle_corners(w.start, w.end, w.thickness) - point, axis=1))
        < margin
        for w in layout.walls
    )


@pytest.mark.parametrize("env_id", ["urf/WallHole-v0", "urf/Corridor-v0"])
def test_wall_readings_equal_analytic_ray_casts(env_id, rng):
    env = gym.make(env_id).unwrapped
    compared = 0
    for pose, obs in random_free_poses(env, rng, 300):
        for i, angle in enumerate(env.sensor_angles):
            t, kind = cast(env.layout, pose[:2], pose[2] + angle)
            direction = np.array([np.cos(pose[2] + angle), np.sin(pose[2] + angle)])
            if near_a_corner(env.layout, np.array(pose[:2]) + t * direction):
                continue
            expected = min(t - env.robot_radius, env.sensor_range)
            assert obs[2 + i] == pytest.approx(expected, abs=1e-3), (pose, i)
            compared += kind == "wall"
    assert compared > 300


def test_cylinder_readings_match_the_circles(rng):
    env = gym.make("urf/Obstacles-v0").unwrapped
    cylinders = env.layout.cylinders
    compared = 0
    for pose, obs in random_free_poses(env, rng, 400):
        for i, angle in enumerate(env.sensor_angles):
            t, kind = cast(env.layout, pose[:2], pose[2] + angle)
            if t - env.robot_radius > env.sensor_range + 0.01:  # nothing within range
                assert obs[2 + i] == env.sensor_range
                continue
            if t - env.robot_radius > env.sensor_range - 0.01:  # too close to call
                continue
            direction = np.array([np.cos(pose[2] + angle), np.sin(pose[2] + angle)])
            hit = np.array(pose[:2]) + (obs[2 + i] + env.robot_radius) * direction
            off_circle = min(abs(np.hypot(*(hit - c.centre)) - c.radius) for c in cylinders)
            assert off_circle < 1.5e-3, (pose, i)
            true_hit = np.array(pose[:2]) + t * direction
            centre = min(cylinders, key=lambda c: abs(np.hypot(*(true_hit - c.centre)) - c.radius))
            normal = (true_hit - centre.centre) / centre.radius
            if abs(normal @ direction) > np.cos(np.radians(60)):
                assert obs[2 + i] == pytest.approx(t - env.robot_radius, abs=2.5e-3)
                compared += 1
    assert compared > 300


@pytest.mark.parametrize("env_id", ["urf/Open-v0", "urf/Obstacles-v0"])
def test_light_sensor_distance_and_bearing(env_id, rng):
    env = gym.make(env_id).unwrapped
    lx, ly = env.layout.light
    for pose, obs in random_free_poses(env, rng, 100):
        x, y, yaw = pose
        assert obs[0] == pytest.approx(np.hypot(lx - x, ly - y), abs=1e-5)
        bearing = np.arctan2(ly - y, lx - x) - yaw
        assert np.cos(obs[1]) == pytest.approx(np.cos(bearing), abs=1e-5)
        assert np.sin(obs[1]) == pytest.approx(np.sin(bearing), abs=1e-5)
        assert -np.pi < obs[1] <= np.pi


def test_light_to_the_left_has_positive_bearing():
    env = gym.make("urf/Open-v0").unwrapped
    lx, ly = env.layout.light
    obs, _ = env.reset(options={"pose": (lx, ly - 1.0, 0.0)})  # facing +x, light at +y
    assert obs[1] == pytest.approx(np.pi / 2, abs=1e-6)
    obs, _ = env.reset(options={"pose": (lx, ly - 1.0, np.pi)})  # facing -x
    assert obs[1] == pytest.approx(-np.pi / 2, abs=1e-6)


def test_nothing_in_range_reads_sensor_range():
    env = gym.make("urf/Open-v0").unwrapped
    obs, _ = env.reset(options={"pose": (2.0, 2.0, 0.3)})
    assert np.all(obs[2:] == np.float32(env.sensor_range))


def test_readings_are_exactly_pybullets_ray_casts(rng):
    """With culling on (K >= 32), every reading is PyBullet's own answer for its ray, bit for
    bit: the ray from the robot's centre in world coordinates, miss = full range."""
    batch = make_arena_batch("obstacles", copies=48)
    core = batch.core
    batch.reset(np.arange(48), batch.sample_starts(rng, 48))
    for _ in range(60):
        batch.step(rng.choice(3, 48, p=[0.6, 0.2, 0.2]))  # bring the robots near obstacles
    reach = core.robot.radius + core.robot.sensor_range
    angles = (core.pose[:, 2:3] + np.asarray(core.robot.sensor_angles)).ravel()
    origin = np.repeat(
        np.column_stack([core.pose[:, :2] + core.offsets, np.full(48, core.z)]), 9, 0
    )
    target = origin.copy()
    target[:, 0] += reach * np.cos(angles)
    target[:, 1] += reach * np.sin(angles)
    hits = core.client.rayTestBatch(origin, target, collisionFilterMask=OBSTACLE_GROUP)
    fraction = np.array([h[2] if h[0] >= 0 else 1.0 for h in hits])
    expected = np.clip(fraction * reach - core.robot.radius, 0.0, core.robot.sensor_range)
    assert np.array_equal(core.proximity(), expected.reshape(48, 9))
    assert (expected < core.robot.sensor_range).mean() > 0.1  # many rays did hit
    batch.close()
