import numpy as np
import pytest

from pipeline.arena import core
from pipeline.arena.episodes import make_arena_batch


@pytest.mark.parametrize("arena", ["obstacles", "wall_hole", "corridor"])
def test_robots_never_penetrate_obstacles(arena, rng):
    """Thousands of random steps: the centre stays >= radius - 1 cm from every surface."""
    batch = make_arena_batch(arena, copies=32)
    radius = batch.robot.radius
    batch.reset(np.arange(32), batch.sample_starts(rng, 32))
    closest = np.inf
    for _ in range(300):  # 9,600 robot-steps
        # bias towards forward so that robots press against obstacles
        out = batch.step(rng.choice(3, 32, p=[0.6, 0.2, 0.2]))
        inside = batch.layout.inside(batch.pose[:, :2])
        closest = min(closest, batch.layout.clearance(batch.pose[inside, :2]).min())
        done = np.flatnonzero(out.terminated | out.truncated)
        if len(done):
            batch.reset(done, batch.sample_starts(rng, len(done)))
    batch.close()
    assert closest >= radius - 0.01
    assert closest < radius + 0.05  # the robots did reach the obstacles


def test_a_blocked_move_turns_but_stays():
    batch = make_arena_batch("wall_hole", copies=1)
    batch.reset(np.array([0]), np.array([[2.0, 2.0 - 0.05 - 0.1 - 0.01, np.pi / 2]]))
    out = batch.step(np.array([0]))  # forward into the wall
    assert out.blocked[0]
    assert batch.pose[0, :2] == pytest.approx([2.0, 1.84])
    batch.step(np.array([1]))  # forward-left: turn +0.4, still blocked or moving away
    assert batch.pose[0, 2] == pytest.approx(np.pi / 2 + 0.4)
    batch.close()


def test_moves_follow_the_action_turns():
    batch = make_arena_batch("open", copies=3)
    batch.reset(np.arange(3), np.array([[2.0, 2.0, 0.0]] * 3))
    batch.step(np.array([0, 1, 2]))
    turns = np.array([0.0, 0.4, -0.4])
    assert batch.pose[:, 2] == pytest.approx(turns)
    assert batch.pose[:, 0] == pytest.approx(2.0 + 0.05 * np.cos(turns))
    assert batch.pose[:, 1] == pytest.approx(2.0 + 0.05 * np.sin(turns))
    batch.close()


def test_episode_is_truncated_at_the_time_limit_not_terminated():
    batch = make_arena_batch("open", copies=1, rf={"k_min": 0.2, "k_max": 6.0, "max_steps": 3})
    batch.reset(np.array([0]), np.array([[2.0, 2.0, 0.0]]))
    outs = [batch.step(np.array([1])) for _ in range(3)]  # circle in place
    assert [bool(o.truncated[0]) for o in outs] == [False, False, True]
    assert not any(o.terminated[0] for o in outs)
    batch.close()


@pytest.mark.parametrize("arena", ["obstacles", "wall_hole", "corridor"])
def test_only_robots_take_part_in_contacts(arena, rng):
    """Joined walls overlap; static pairs must not fill the contact list every tick."""
    batch = make_arena_batch(arena, copies=4)
    try:
        batch.reset(np.arange(4), batch.sample_starts(rng, 4))
        for _ in range(20):
            batch.step(rng.integers(0, 3, 4))
        core = batch.core
        core.client.performCollisionDetection()
        robots = set(core.bodies.tolist())
        contacts = core.client.getContactPoints()
        assert all(c[1] in robots or c[2] in robots for c in contacts)
    finally:
        batch.close()


def run_with_culling(arena, cull, ticks=300, k=48):
    """Poses, blocked moves and observations of random-action episodes (seeded), and the
    number of blocked moves."""
    rng = np.random.default_rng(7)
    batch = make_arena_batch(arena, copies=k)
    batch.core.cull = cull
    trace = [batch.reset(np.arange(k), batch.sample_starts(rng, k)).copy()]
    blocked = 0
    for _ in range(ticks):
        out = batch.step(rng.choice(3, k, p=[0.6, 0.2, 0.2]))
        trace += [batch.pose.copy(), out.blocked, out.obs]
        blocked += int(out.blocked.sum())
        done = np.flatnonzero(out.terminated | out.truncated)
        if len(done):
            trace.append(batch.reset(done, batch.sample_starts(rng, len(done))).copy())
    batch.close()
    return trace, blocked


@pytest.mark.parametrize("arena", ["obstacles", "wall_hole", "corridor"])
def test_culling_changes_no_motion_and_no_reading(arena):
    """Skipping the rays and contact queries that cannot hit anything is invisible."""
    (culled, blocked), (full, _) = run_with_culling(arena, True), run_with_culling(arena, False)
    assert len(culled) == len(full)
    assert all(np.array_equal(a, b) for a, b in zip(culled, full, strict=True))
    assert blocked > 0  # robots did run into obstacles


@pytest.mark.parametrize("arena", ["wall_hole", "corridor"])
def test_kept_overlap_answers_are_the_answers_asked_afresh(arena, monkeypatch):
    """A robot at a world position it was checked at before gets the same answer: kept ones
    (the obstacles never move) change no motion and no reading."""
    kept, blocked = run_with_culling(arena, True)
    monkeypatch.setattr(core, "MAX_KNOWN_OVERLAPS", -1)  # forget every answer at once
    fresh, _ = run_with_culling(arena, True)
    assert all(np.array_equal(a, b) for a, b in zip(kept, fresh, strict=True))
    assert blocked > 0
