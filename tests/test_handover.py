"""The kinds of composite failures, and the committed handover between pi_M' and pi_M."""

import numpy as np
import pytest

from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.arena.probe import FREE, Probe, discounted_rollouts, probe_rows
from pipeline.core.config import load_group
from pipeline.skills.experience import record_rollouts
from pipeline.skills.h2.checks import composite_policy
from pipeline.skills.h2.handover import (
    BOUNDARY,
    INSIDE,
    KINDS,
    OUTSIDE,
    SUCCESS,
    SWITCHING,
    HandoverBatch,
    classify_episode,
    crossings,
    handover_rollouts,
    kind_counts,
)
from pipeline.skills.predicate import Skill

GAMMA = 0.98


def flags(text: str) -> np.ndarray:
    """'0011' -> [False, False, True, True]: per tick, in the skill or not."""
    return np.array([c == "1" for c in text])


# -- classify_episode --------------------------------------------------------------------


def test_success_and_boundary_come_before_what_the_ticks_say():
    for ticks in ("1111", "0000", "0101"):
        assert classify_episode(flags(ticks), True, True, 2) == SUCCESS
        assert classify_episode(flags(ticks), False, True, 2) == BOUNDARY


def test_a_time_out_is_judged_on_its_last_window_ticks():
    assert classify_episode(flags("0000111"), False, False, 3) == INSIDE
    assert classify_episode(flags("1111000"), False, False, 3) == OUTSIDE
    assert classify_episode(flags("0000101"), False, False, 3) == SWITCHING
    assert classify_episode(flags("1010111"), False, False, 3) == INSIDE  # crossed earlier
    assert classify_episode(flags("0000111"), False, False, 4) == SWITCHING


def test_a_window_longer_than_the_episode_looks_at_all_of_it():
    assert classify_episode(flags("111"), False, False, 50) == INSIDE
    assert classify_episode(flags("000"), False, False, 50) == OUTSIDE
    assert classify_episode(flags("001"), False, False, 50) == SWITCHING
    assert classify_episode(flags("1"), False, False, 1) == INSIDE


def test_a_window_below_one_and_an_empty_time_out_are_refused():
    with pytest.raises(ValueError, match="window"):
        classify_episode(flags("01"), False, False, 0)
    with pytest.raises(ValueError, match="at least one tick"):
        classify_episode(flags(""), False, False, 3)


def test_kind_counts_lists_every_kind_and_refuses_unknown_ones():
    counts = kind_counts(np.array([SWITCHING, SUCCESS, SWITCHING]))
    assert list(counts) == list(KINDS)
    assert counts == {SUCCESS: 1, BOUNDARY: 0, INSIDE: 0, OUTSIDE: 0, SWITCHING: 2}
    with pytest.raises(ValueError, match="unknown episode kind"):
        kind_counts(np.array(["lost"]))


def test_crossings_count_the_changes_of_the_flag():
    assert crossings(flags("0011010")) == 4 and crossings(flags("1")) == 0


# -- on real arenas ----------------------------------------------------------------------


def towards_light(obs):
    bearing = np.asarray(obs)[:, 1]
    return np.where(bearing > 0.3, 1, np.where(bearing < -0.3, 2, 0))


def turn_away(obs):
    """Turn left until the light is behind (|bearing| > pi - 0.3), then drive on."""
    return np.where(np.abs(np.asarray(obs)[:, 1]) > np.pi - 0.3, 0, 1)


def dodge(obs):
    """Turn left while one of the three forward rays reads below 0.3 m, else head for the light."""
    obs = np.asarray(obs)
    return np.where(obs[:, 2:5].min(axis=1) < 0.3, 1, towards_light(obs))


def expected_pi_skill_ticks(inside: np.ndarray, hold: int) -> np.ndarray:
    """The spec of the hold, tick by tick: where pi_skill must act, given the flags."""
    acts = np.zeros(len(inside), dtype=bool)
    held_until = -1  # pi_M's up to this tick, inclusive
    for t, now in enumerate(inside):
        acts[t] = now and t > held_until
        if t and acts[t - 1] and not now:  # pi_skill just left the skill
            held_until = t + hold
    return acts


def check_the_trace(wrapper: HandoverBatch, n: int, steps: np.ndarray, hold: int) -> None:
    episode, inside, skilled = wrapper.trace()
    assert np.array_equal(np.bincount(episode, minlength=n), steps)
    for i, ticks in enumerate(wrapper.episode_flags(n)):
        assert np.array_equal(skilled[episode == i], expected_pi_skill_ticks(ticks, hold))


def test_hold_0_is_the_per_step_composite_bit_for_bit_near_obstacles():
    """Obstacles arena, S_skill = near_obstacle, pi_M' = dodge: the same episodes.

    Success, discounted returns and ticks equal those of ``discounted_rollouts`` of the
    composite policy, and the recorded in-skill flags those of its transitions (as
    RecordingBatch sees them). Two of the 24 episodes time out looping inside the skill.
    """
    skill = Skill.from_dict(load_group("skill", "near_obstacle"), n_sensors=9)
    batch = make_arena_batch("obstacles", copies=16)
    try:
        starts = batch.sample_starts(np.random.default_rng(3), 24)
        rows = probe_rows(starts, np.zeros(len(starts)), np.full(len(starts), FREE))
        composite = composite_policy(skill.holds, dodge, towards_light)
        composite_ev = discounted_rollouts(batch, composite, rows, GAMMA)
        exp, _ = record_rollouts(Probe(batch, GAMMA), None, composite, rows)
        out = handover_rollouts(batch, towards_light, dodge, skill.holds, rows, GAMMA, 0, 50)
        wrapper = HandoverBatch(Probe(batch, GAMMA), dodge, skill.holds, hold=0)
        again = evaluate(wrapper, towards_light, rows, record=0)
    finally:
        batch.close()
    assert np.array_equal(out.success, composite_ev.success)
    assert np.array_equal(out.returns, composite_ev.returns)
    assert np.array_equal(out.steps, composite_ev.steps)
    assert np.array_equal(again.returns, composite_ev.returns)
    assert 0 < composite_ev.success.sum() < len(starts)  # some fail: the comparison is not idle
    assert np.array_equal(wrapper.trace()[1], skill.holds(exp.obs))  # same ticks, same order
    check_the_trace(wrapper, len(starts), composite_ev.steps, hold=0)
    assert kind_counts(out.kinds) == {SUCCESS: 22, BOUNDARY: 0, INSIDE: 2, OUTSIDE: 0, SWITCHING: 0}


#: A square arena with the light in the middle; its skill, a disc of 2 m around the light,
#: lies well inside the boundary, so a robot circling the disc never leaves the arena.
SQUARE = {
    "name": "square",
    "boundary": [0.0, 0.0, 8.0, 8.0],
    "light": [4.0, 4.0],
    "start": {"x": [3.0, 5.0], "y": [0.6, 1.2], "yaw": [-3.14159, 3.14159]},
    "cylinders": [],
    "walls": [],
}


def near_light(obs):
    return np.asarray(obs)[:, 0] < 2.0


def test_a_committed_handover_ends_the_ping_pong_of_the_composite():
    """pi_M drives to the light, pi_M' turns away from it inside the 2 m disc.

    Per step (hold 0), every episode ping-pongs on the disc's border until the time limit.
    Holding pi_M for 20 ticks is too short to reach the light from the border (1.8 m, 36
    ticks and a turn): the ping-pong only slows down. With 60 ticks pi_M gets there.
    """
    batch = make_arena_batch(SQUARE, copies=8)
    try:
        starts = batch.sample_starts(np.random.default_rng(0), 8)
        rows = probe_rows(starts, np.zeros(len(starts)), np.full(len(starts), FREE))
        per_step, short, long = (
            handover_rollouts(batch, towards_light, turn_away, near_light, rows, GAMMA, hold, 50)
            for hold in (0, 20, 60)
        )
        wrapper = HandoverBatch(Probe(batch, GAMMA), turn_away, near_light, hold=20)
        held = evaluate(wrapper, towards_light, rows, record=0)
    finally:
        batch.close()
    max_steps = load_group("rf", "universal")["max_steps"]
    assert kind_counts(per_step.kinds)[SWITCHING] == len(starts)
    assert np.all(per_step.steps == max_steps) and np.all(per_step.crossings > 50)
    assert kind_counts(short.kinds)[SWITCHING] == len(starts)
    assert np.all(short.crossings < per_step.crossings)
    assert kind_counts(long.kinds)[SUCCESS] == len(starts) and np.all(long.returns > 0)
    assert np.all(long.crossings == 3)  # in, out once by pi_M', in for good
    check_the_trace(wrapper, len(starts), held.steps, hold=20)
