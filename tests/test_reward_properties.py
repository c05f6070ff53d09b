"""Eq. 1 and the episode's end agree at the thresholds, in every arena (Hypothesis, PyBullet).

The reward pays +100 exactly when the episode terminates at the light and -1 exactly when it
ends out of range (``light_dist >= k_max`` or outside the boundary); 0 exactly when it goes
on. Eq. 1 reads ``light_dist`` as the robot observes it, in float32. The poses lie at and
around the two thresholds: distances exactly ``k_min`` and ``k_max`` in float64 and in
float32, and their ``nextafter`` neighbours in both precisions, in every direction from the
light. The pure function sees at least ``MIN_POSES`` such poses per arena and example;
real simulator steps (``reset(options={"pose": ...})``, then one step) land on the same
distances.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.arena.gym_env import ArenaEnv
from pipeline.arena.layout import LayoutError, load_layout
from pipeline.arena.robot import light_sensor
from pipeline.core.config import known_options, load_group
from pipeline.rewards.universal import REWARD_FAR, REWARD_LIGHT, UniversalRF, episode_outcome

ARENAS = known_options("arena")
RF = UniversalRF(**{k: load_group("rf", "universal")[k] for k in ("k_min", "k_max", "max_steps")})
STEP = float(load_group("robot", "default")["step"])  # of a forward move
NEIGHBOURS = 3  # nextafter steps on each side of a threshold, in each precision
DIRECTIONS = 512  # boundary poses per distance
MIN_POSES = 10_000
EXAMPLES = settings(max_examples=10, deadline=None)


def around(x: float, dtype: type, n: int = NEIGHBOURS) -> list[float]:
    """``x`` rounded to ``dtype`` and its ``n`` nextafter neighbours on each side (as floats)."""
    lo = hi = dtype(x)
    out = [lo]
    for _ in range(n):
        lo, hi = np.nextafter(lo, dtype(-np.inf)), np.nextafter(hi, dtype(np.inf))
        out += [lo, hi]
    return [float(v) for v in out]


def near_threshold(k: float) -> list[float]:
    """``k`` exactly in float64 and float32, and the neighbours of both in both precisions."""
    return around(k, np.float64) + around(float(np.float32(k)), np.float64) + around(k, np.float32)


BOUNDARY = np.unique(near_threshold(RF.k_min) + near_threshold(RF.k_max))


def check_eq1(reward, terminated, reached, light_dist, outside, rf=RF):
    """The laws of eq. 1 and the episode's end, for states reached after a tick."""
    obs = np.asarray(light_dist, dtype=np.float32)  # what the robot observes
    at_light = (obs <= np.float32(rf.k_min)) & ~outside
    out_of_range = outside | (obs >= np.float32(rf.k_max))
    np.testing.assert_array_equal(reward == REWARD_LIGHT, terminated & reached)
    np.testing.assert_array_equal(reward == REWARD_FAR, terminated & ~reached)
    np.testing.assert_array_equal(reward == 0.0, ~terminated)
    np.testing.assert_array_equal(reached, at_light)
    np.testing.assert_array_equal(reward == REWARD_FAR, out_of_range)


def test_the_boundary_distances_are_exact():
    k_min32, k_max32 = np.float32(RF.k_min), np.float32(RF.k_max)
    for k, k32 in ((RF.k_min, k_min32), (RF.k_max, k_max32)):
        assert k in BOUNDARY and float(k32) in BOUNDARY
        assert float(np.nextafter(k32, np.float32(np.inf))) in BOUNDARY
        assert float(np.nextafter(k32, np.float32(0))) in BOUNDARY
        assert float(np.nextafter(k, np.inf)) in BOUNDARY and float(np.nextafter(k, 0)) in BOUNDARY


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_eq1_at_exactly_k_min_and_k_max_pays_and_ends(dtype):
    d = np.array([RF.k_min, RF.k_max], dtype=dtype)
    reward, terminated, reached = episode_outcome(d, np.zeros(2, bool), RF)
    assert reward.tolist() == [REWARD_LIGHT, REWARD_FAR]
    assert terminated.tolist() == [True, True] and reached.tolist() == [True, False]
    above = np.nextafter(np.float32(RF.k_min), np.float32(np.inf))  # the next observation
    reward, terminated, reached = episode_outcome(np.array([above]), np.zeros(1, bool), RF)
    assert (reward[0], terminated[0], reached[0]) == (0.0, False, False)


@pytest.mark.parametrize("arena", ARENAS)
@EXAMPLES
@given(phase=st.floats(0.0, 2 * np.pi / DIRECTIONS), yaw=st.floats(-np.pi, np.pi))
def test_eq1_agrees_with_termination_on_boundary_poses(arena, phase, yaw):
    layout = load_layout(arena)
    angle = phase + np.linspace(0.0, 2 * np.pi, DIRECTIONS, endpoint=False)
    d, a = (x.ravel() for x in np.meshgrid(BOUNDARY, angle))
    pose = np.column_stack(
        [layout.light[0] + d * np.cos(a), layout.light[1] + d * np.sin(a), np.full_like(d, yaw)]
    )
    assert len(pose) >= MIN_POSES
    sensed = light_sensor(pose, layout.light)[0]  # float64, within a few ulps of d
    for outside in (~layout.inside(pose[:, :2]), np.zeros(len(d), bool)):
        for light_dist in (d, d.astype(np.float32), sensed, sensed.astype(np.float32)):
            check_eq1(*episode_outcome(light_dist, outside, RF), light_dist, outside)


@EXAMPLES
@given(
    k_min=st.floats(1e-3, 10.0),
    gap=st.floats(1e-3, 10.0),
    offsets=st.lists(st.integers(-4, 4), min_size=1, max_size=20),
    outside=st.booleans(),
)
def test_eq1_agrees_with_termination_for_any_thresholds(k_min, gap, offsets, outside):
    rf = UniversalRF(k_min, k_min + gap, 1)
    d = []
    for k in (rf.k_min, rf.k_max):
        for dtype in (np.float64, np.float32):
            base = around(k, dtype, n=4)  # base[0] = k, then lo, hi alternately
            d += [base[2 * abs(o) - (o < 0)] for o in offsets]
    for light_dist in (np.array(d), np.array(d, np.float32)):
        out = np.full(len(d), outside)
        check_eq1(*episode_outcome(light_dist, out, rf), light_dist, out, rf)


def boundary_starts(env: ArenaEnv) -> list[tuple[float, float, float]]:
    """Start poses one forward step from a boundary distance to the light, facing it."""
    lx, ly = env.layout.light
    starts = []
    for a in np.linspace(0.0, 2 * np.pi, 24, endpoint=False):
        for d in near_threshold(RF.k_min):
            r = d + STEP
            starts.append((lx + r * np.cos(a), ly + r * np.sin(a), float(a + np.pi)))
    return starts


def edge_starts(env: ArenaEnv) -> list[tuple[float, float, float]]:
    """Start poses one forward step from the boundary, facing out of it."""
    xmin, ymin, xmax, ymax = env.layout.boundary
    starts = []
    for t in (0.3, 0.5, 0.7):
        x, y = xmin + t * (xmax - xmin), ymin + t * (ymax - ymin)
        for e in around(STEP, np.float64, n=2):
            starts += [(xmin + e, y, np.pi), (xmax - e, y, 0.0)]
            starts += [(x, ymin + e, -np.pi / 2), (x, ymax - e, np.pi / 2)]
    return starts


@pytest.mark.parametrize("arena", ARENAS)
def test_real_steps_at_the_thresholds_pay_as_they_end(arena):
    env = ArenaEnv(arena)
    light_dist, outside, got = [], [], []
    for start in boundary_starts(env) + edge_starts(env):
        try:
            env.reset(options={"pose": start})
        except LayoutError:  # an obstacle or wall there
            continue
        obs, reward, terminated, _, info = env.step(0)
        light_dist.append(obs[0])
        outside.append(not env.layout.inside(np.array(env.pose[:2]))[()])
        got.append((reward, terminated, info["reached_light"]))
    env.close()
    reward, terminated, reached = (np.array(x) for x in zip(*got, strict=True))
    light_dist, outside = np.array(light_dist, np.float32), np.array(outside)
    check_eq1(reward, terminated, reached, light_dist, outside)
    pure = episode_outcome(light_dist, outside, RF)  # the simulator's steps are the function's
    for got_one, want in zip((reward, terminated, reached), pure, strict=True):
        np.testing.assert_array_equal(got_one, want)
    at = light_dist == np.float32(RF.k_min)  # the step that ends exactly on the threshold
    assert np.any(at) and np.all(reward[at] == REWARD_LIGHT)
    assert np.any(light_dist > np.float32(RF.k_min)) and np.any(reward == 0.0)
    assert np.any(outside) and np.any(reward == REWARD_FAR)
