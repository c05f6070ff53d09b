"""Exit rewards measured in the simulator: the tables equal the rollouts they come from."""

import numpy as np
import pytest

from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.probe import discounted_rollouts, probe_rows
from pipeline.skills.exits import exits_of
from pipeline.skills.experience import behaviour_policy, record_rollouts
from pipeline.skills.predicate import Skill
from pipeline.skills.tables import PESSIMISTIC, capped, oracle_table, return_to_go_table

GAMMA = 0.98
CELLS = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)


def towards_light(obs):
    bearing = np.asarray(obs)[:, 1]
    return np.where(bearing > 0.3, 1, np.where(bearing < -0.3, 2, 0))


class Learned:
    """A learned R' stand-in: the near_obstacle predicate, every learned Q-value 7."""

    n_actions, gamma = 3, GAMMA

    def __init__(self):
        self.skill = Skill.from_dict({"name": "near", "sensors": "all", "threshold": 0.3}, 9)

    def in_skill(self, obs):
        return self.skill.holds(obs)

    def q_sa(self, obs, a):
        return np.full(len(a), 7.0)

    def value(self, obs):
        return np.full(len(obs), 7.0)


@pytest.fixture(scope="module")
def arena():
    batch = make_arena_batch("corridor", copies=32)
    yield batch
    batch.close()


def test_capped_keeps_the_first_entries_of_each_pair():
    cells, actions = np.array([4, 4, 4, 2, 4, 2]), np.array([1, 1, 0, 1, 1, 1])
    assert capped(cells, actions, 2, 3).tolist() == [0, 1, 2, 3, 5]


def test_the_oracle_pays_the_mean_rollout_value_of_its_exits_and_learned_values_elsewhere(arena):
    rng = np.random.default_rng(0)
    policy = behaviour_policy(towards_light, 3, 0.3, rng)
    exp, _ = record_rollouts(arena, None, policy, arena.sample_starts(rng, 48))
    learned = Learned()
    table = oracle_table(arena, towards_light, exp, learned, CELLS, GAMMA, cap=3)
    found = exits_of(exp, learned)
    kept = found.select(capped(CELLS(found.obs), found.a, 3, 3))
    assert 0 < table.count.sum() == len(kept) and table.count.max() <= 3
    worth = discounted_rollouts(arena, towards_light, probe_rows(kept.pose, kept.t, kept.a), GAMMA)
    cells = CELLS(kept.obs)
    for c, a in {(int(c), int(a)) for c, a in zip(cells, kept.a, strict=True)}:
        same = (cells == c) & (kept.a == a)
        assert table.mean[c, a] == pytest.approx(worth.returns[same].mean(), abs=1e-12)
    single = table.count[cells, kept.a] == 1  # one rollout: exactly its return
    assert np.array_equal(table.q_sa(kept.obs[single], kept.a[single]), worth.returns[single])
    free = np.flatnonzero(table.count[cells[0]] == 0)  # an action its cell never exited by
    if len(free):
        assert table.q_sa(kept.obs[:1], free[:1])[0] == 7.0  # paid the learned value
    assert table.q_sa(exp.obs[:0], exp.a[:0]).shape == (0,)


def test_return_to_go_pays_what_greedy_pi_m_earned_after_its_exits_and_pessimism_elsewhere(arena):
    starts = arena.sample_starts(np.random.default_rng(1), 64)
    learned = Learned()
    table = return_to_go_table(arena, towards_light, starts, learned, CELLS, GAMMA)
    greedy, ev = record_rollouts(arena, None, towards_light, starts)
    found = exits_of(greedy, learned)
    assert table.count.sum() == len(found) > 0
    cells = CELLS(found.obs)
    # greedy pi_M takes one action per observation: only its own exit actions are known
    assert np.array_equal(found.a, towards_light(found.obs))
    seen = table.count > 0
    assert np.all(np.isnan(table.mean[~seen])) and not np.isnan(table.mean[seen]).any()
    never = np.array([(c, a) for c in np.unique(cells) for a in range(3) if not seen[c, a]])
    if len(never):
        obs = found.obs[[int(np.flatnonzero(cells == c)[0]) for c in never[:, 0]]]
        assert np.all(table.q_sa(obs, never[:, 1]) == PESSIMISTIC)
    # what greedy pi_M earned after its exits: no return of the universal RF is above 100
    assert np.all((table.mean[seen] >= PESSIMISTIC) & (table.mean[seen] <= 100.0))
    assert len(ev.success) == 64
