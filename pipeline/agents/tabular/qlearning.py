"""Tabular Q-learning vectorised over K arena copies that share one Q-table."""

import numpy as np

from pipeline.agents.learning import linear_schedule

__all__ = ["epsilon_greedy", "greedy", "linear_schedule", "q_update", "td_step"]


def greedy(q_rows: np.ndarray) -> np.ndarray:
    """Greedy actions of Q rows (K, A); ties go to the lowest action index."""
    return np.argmax(q_rows, axis=1)


def epsilon_greedy(q_rows: np.ndarray, epsilon: float, rng: np.random.Generator) -> np.ndarray:
    """Epsilon-greedy actions for Q rows (K, A); greedy ties are broken at random."""
    k, n_actions = q_rows.shape
    best = q_rows == q_rows.max(axis=1, keepdims=True)
    pick = np.argmax(best * rng.random((k, n_actions)), axis=1)
    explore = rng.random(k) < epsilon
    return np.where(explore, rng.integers(0, n_actions, k), pick)


def q_update(
    q: np.ndarray,
    s: np.ndarray,
    a: np.ndarray,
    r: np.ndarray,
    s_next: np.ndarray,
    terminal: np.ndarray,
    alpha: float,
    gamma: float,
) -> None:
    """One Q-learning step for a batch of transitions, in place.

    ``Q(s,a) += alpha * mean(TD errors of this batch at (s,a))``: transitions that share
    an (s, a) in one tick are averaged, not summed, so many robots stuck in the same
    state cannot blow the update up.
    """
    target = r + gamma * np.where(terminal, 0.0, q[s_next].max(axis=1))
    td_step(q, s, a, target, alpha)


def td_step(q: np.ndarray, s: np.ndarray, a: np.ndarray, target: np.ndarray, alpha: float) -> None:
    """``Q(s,a) += alpha * mean(target - Q(s,a))`` over the batch's entries at each (s,a), in place.

    Entries that share an (s, a) are averaged, not summed (see :func:`q_update`).
    """
    td = target - q[s, a]
    flat = s * q.shape[1] + a
    keys, inverse = np.unique(flat, return_inverse=True)
    mean_td = np.bincount(inverse, weights=td) / np.bincount(inverse)
    q.reshape(-1)[keys] += alpha * mean_td
