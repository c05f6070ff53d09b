"""Policy selection: the best greedy snapshot on validation starts, by its MDP's objective."""

import numpy as np
import pytest

from pipeline.agents.learning import SnapshotSelector, discounted_return, success_rate
from pipeline.agents.tabular import QLearningConfig, greedy_policy, train_qlearning
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.core.config import load_group

DISC = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)


def towards_light(obs):
    return np.where(obs[:, 1] > 0.1, 1, np.where(obs[:, 1] < -0.1, 2, 0))


class Scripted(SnapshotSelector):
    """Snapshots are numbers; the score is read off a table of them."""

    def policy(self, q):
        return q

    def snapshot(self, q):
        return q


def test_the_best_score_is_kept_and_ties_go_to_the_later_snapshot():
    scores = {10: 0.2, 20: 0.5, 30: 0.5, 40: 0.1}
    selector = Scripted(None, np.zeros((0, 3)), score=lambda batch, policy, starts: policy)
    for step, score in scores.items():
        selector.offer(score, step)

    assert (selector.best_step, selector.best_score) == (30, 0.5)
    assert selector.scores == list(scores.items())


def test_a_negative_score_is_still_kept():  # returns in M' can be below -1
    selector = Scripted(None, np.zeros((0, 3)), score=lambda batch, policy, starts: policy)
    selector.offer(-7.5, 10)
    assert selector.best_step == 10


def test_discounted_return_is_the_return_with_gamma_one_and_discounts_the_light():
    batch = make_arena_batch("open", copies=8)
    starts = batch.sample_starts(np.random.default_rng(0), 16)
    ev = evaluate(batch, towards_light, starts, record=0)

    assert discounted_return(1.0)(batch, towards_light, starts) == pytest.approx(ev.returns.mean())
    assert success_rate(batch, towards_light, starts) == ev.success.mean()
    # the open arena pays only +100 at the light: each success is worth 100 gamma^(T-1)
    assert ev.success.all() and np.all(ev.returns == 100.0)
    expected = np.mean(100.0 * 0.9 ** (ev.steps - 1))
    assert discounted_return(0.9)(batch, towards_light, starts) == pytest.approx(expected)
    batch.close()


def test_select_by_return_keeps_the_q_table_with_the_best_validation_return():
    agent = {
        **load_group("agent", "qlearning"),
        "total_steps": 16000,
        "select_every_steps": 4000,
        "select_episodes": 16,
        "select_by": "return",
    }
    cfg = QLearningConfig.from_dict(agent)
    batch = make_arena_batch("obstacles", copies=16)
    result = train_qlearning(batch, DISC, cfg, np.random.default_rng(0))
    validation = batch.sample_starts(np.random.default_rng(0), 16)  # drawn first from the seed
    kept = discounted_return(cfg.gamma)(batch, greedy_policy(result.q, DISC), validation)
    batch.close()

    steps, scores = zip(*result.selection, strict=True)
    assert steps == (4000, 8000, 12000, 16000)
    assert kept == max(scores)
    assert result.selected_step == max(s for s, v in result.selection if v == max(scores))


def test_an_unknown_selection_score_is_refused():
    agent = load_group("agent", "qlearning")
    with pytest.raises(ValueError, match="agent.select_by must be one of"):
        QLearningConfig.from_dict({**agent, "select_by": "reward"})
