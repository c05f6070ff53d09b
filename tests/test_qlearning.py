import numpy as np
import pytest

from pipeline.agents.tabular import QLearningConfig, greedy_policy, train_qlearning
from pipeline.agents.tabular.qlearning import epsilon_greedy, greedy, linear_schedule, q_update
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.evaluate import evaluate
from pipeline.core.config import load_group

DISC = Discretiser((0.5, 1.0, 2.0, 3.0), 8, 0.3, 9)


def test_default_discretisation_has_20480_states():
    assert DISC.n_states == 5 * 8 * 2**9 == 20480


def test_state_index_layout():
    far = [1.0] * 9
    ahead_close = np.array([[0.3, 0.0, *far]])
    # dist bin 0, angle bin 4 (the sector centred on straight ahead), no near rays
    assert DISC(ahead_close)[0] == (0 * 8 + 4) << 9
    near_0_and_8 = np.array([[3.5, np.pi, 0.1, *[1.0] * 7, 0.29]])
    # dist bin 4, angle bin 0 (straight behind), rays 0 and 8 near
    assert DISC(near_0_and_8)[0] == ((4 * 8 + 0) << 9) | 1 | (1 << 8)


def test_angle_sectors_are_symmetric_about_ahead():
    width = 2 * np.pi / 8
    obs = np.array([[1.5, a, *[1.0] * 9] for a in (-width / 2 + 1e-6, width / 2 - 1e-6)])
    assert DISC(obs)[0] == DISC(obs)[1]


def test_discretiser_round_trips_through_dict():
    assert Discretiser.from_dict(DISC.to_dict()) == DISC


def test_linear_schedule():
    assert linear_schedule(0.2, 0.02, 0.0) == 0.2
    assert linear_schedule(0.2, 0.02, 0.5) == pytest.approx(0.11)
    assert linear_schedule(0.2, 0.02, 2.0) == pytest.approx(0.02)


def test_q_update_is_the_q_learning_rule():
    q = np.zeros((3, 2))
    q[2] = [1.0, 5.0]
    q_update(
        q,
        np.array([0]),
        np.array([1]),
        np.array([0.0]),
        np.array([2]),
        np.array([False]),
        alpha=0.5,
        gamma=0.9,
    )
    assert q[0, 1] == pytest.approx(0.5 * 0.9 * 5.0)
    q_update(
        q,
        np.array([1]),
        np.array([0]),
        np.array([100.0]),
        np.array([2]),
        np.array([True]),
        alpha=0.5,
        gamma=0.9,
    )
    assert q[1, 0] == pytest.approx(50.0)  # terminal: no bootstrap


def test_duplicate_transitions_in_a_tick_are_averaged_not_summed():
    q = np.zeros((2, 1))
    s, a = np.zeros(1000, int), np.zeros(1000, int)
    r = np.where(np.arange(1000) % 2 == 0, 10.0, 0.0)
    q_update(q, s, a, r, np.ones(1000, int), np.ones(1000, bool), alpha=0.5, gamma=0.9)
    assert q[0, 0] == pytest.approx(0.5 * 5.0)


def test_greedy_and_epsilon_greedy():
    rows = np.array([[0.0, 2.0, 1.0], [3.0, 3.0, 0.0]])
    assert greedy(rows).tolist() == [1, 0]
    rng = np.random.default_rng(0)
    picks = np.array([epsilon_greedy(rows, 0.0, rng) for _ in range(200)])
    assert set(picks[:, 0]) == {1} and set(picks[:, 1]) == {0, 1}  # ties broken at random
    explore = np.array([epsilon_greedy(rows, 1.0, rng) for _ in range(300)])
    assert set(explore[:, 0]) == {0, 1, 2}


def test_config_refuses_bad_values():
    agent = load_group("agent", "qlearning")
    with pytest.raises(ValueError, match="agent.total_steps"):
        QLearningConfig.from_dict({**agent, "total_steps": -5})
    with pytest.raises(ValueError, match="agent.alpha_start"):
        QLearningConfig.from_dict({**agent, "alpha_start": -0.1})


def test_q_learning_learns_the_open_arena():
    agent = {
        **load_group("agent", "qlearning"),
        "total_steps": 60000,
        "select_every_steps": 20000,
        "select_episodes": 32,
    }
    batch = make_arena_batch("open", copies=32)
    result = train_qlearning(
        batch, DISC, QLearningConfig.from_dict(agent), np.random.default_rng(0)
    )
    starts = batch.sample_starts(np.random.default_rng(1), 64)
    ev = evaluate(batch, greedy_policy(result.q, DISC), starts)
    batch.close()
    assert result.steps == 60000
    assert len(result.selection) == 3
    assert ev.success.mean() >= 0.9
    assert [h["step"] for h in result.history][-1] == 60000


def test_evaluation_does_not_depend_on_the_number_of_copies():
    starts = make_arena_batch("obstacles", copies=1).sample_starts(np.random.default_rng(3), 10)

    results = []
    for k in (1, 4, 16):
        batch = make_arena_batch(
            "obstacles", copies=k, rf={"k_min": 0.2, "k_max": 6.0, "max_steps": 50}
        )
        results.append(evaluate(batch, lambda o: np.where(o[:, 1] > 0, 1, 2), starts, record=3))
        batch.close()
    for r in results[1:]:
        assert np.array_equal(r.success, results[0].success)
        assert np.array_equal(r.steps, results[0].steps)
        assert all(
            np.array_equal(a, b)
            for a, b in zip(r.trajectories, results[0].trajectories, strict=True)
        )
