"""A finite MDP estimated from counted transitions (e.g. arena experience).

Representation of terminals: a transition with ``done`` ended the episode at a terminal
(light or boundary), after which nothing more is earned. Such a transition goes to one
dedicated absorbing terminal state appended **last, with index** ``n_states``; its own
``s_next`` is not used. So the estimated model has ``n_states + 1`` states, the observed
states keep their indices, and a skill mask over them is extended with ``False`` for the
terminal state. Its Q-values are those a tabular Q-learner converges to on the same data
(no bootstrap after ``done``), and a discretised state that ends some episodes but not
others keeps the value of its other transitions.
"""

import numpy as np
import scipy.sparse as sp

from pipeline.mdp.finite import FiniteMDP


def estimate_mdp(
    s: np.ndarray,
    a: np.ndarray,
    r: np.ndarray,
    s_next: np.ndarray,
    done: np.ndarray,
    n_states: int,
    n_actions: int,
    gamma: float,
) -> FiniteMDP:
    """The maximum-likelihood MDP of a batch of transitions, in sparse form.

    ``P(s, a, s')`` is the observed frequency of ``s'`` after ``(s, a)`` and
    ``R(s, a, s')`` the mean observed reward of that transition. A pair ``(s, a)`` that
    was never observed is made self-absorbing (``P(s, a, s) = 1``) with reward 0. ``done``
    transitions go to the appended terminal state ``n_states`` (see the module docstring).

    Args:
        s: Integer states ``[N]`` in ``[0, n_states)``.
        a: Integer actions ``[N]`` in ``[0, n_actions)``.
        r: Rewards ``[N]``.
        s_next: Integer successor states ``[N]`` in ``[0, n_states)``.
        done: Bool ``[N]``; the transition ended the episode at a terminal.
        n_states: Number of observed-state indices.
        n_actions: Number of actions.
        gamma: Discount factor of the model.

    Returns:
        A sparse :class:`FiniteMDP` with ``n_states + 1`` states, the last one terminal.

    Raises:
        ValueError: If the arrays differ in length or hold out-of-range values.

    """
    s = _indices(s, "s", n_states)
    a = _indices(a, "a", n_actions)
    s_next = _indices(s_next, "s_next", n_states)
    r, done = np.asarray(r, dtype=float), np.asarray(done)
    if len({np.shape(x) for x in (s, a, r, s_next, done)}) != 1:
        raise ValueError("s, a, r, s_next and done must be 1-D arrays of equal length")
    if not np.all(np.isfinite(r)):
        raise ValueError("r must be finite")
    if done.dtype != bool and done.size:
        raise ValueError(f"done must be a bool array, got dtype {done.dtype}")
    done = done.astype(bool)
    terminal_state = n_states
    n_cols, n_rows = n_states + 1, (n_states + 1) * n_actions
    keys, inverse, counts = np.unique(
        (s * n_actions + a) * n_cols + np.where(done, terminal_state, s_next),
        return_inverse=True,
        return_counts=True,
    )
    reward_sum = np.bincount(inverse, weights=r, minlength=keys.size)
    rows, cols = np.divmod(keys, n_cols)
    row_count = np.bincount(rows, weights=counts, minlength=n_rows)
    unseen = np.flatnonzero(row_count == 0)  # includes every row of the terminal state
    rows = np.concatenate([rows, unseen])
    cols = np.concatenate([cols, unseen // n_actions])
    prob = np.concatenate([counts / row_count[rows[: keys.size]], np.ones(unseen.size)])
    reward = np.concatenate([reward_sum / counts, np.zeros(unseen.size)])
    terminal = np.zeros(n_cols, dtype=bool)
    terminal[terminal_state] = True
    return FiniteMDP(
        P=sp.csr_array((prob, (rows, cols)), shape=(n_rows, n_cols)),
        R=sp.csr_array((reward, (rows, cols)), shape=(n_rows, n_cols)),
        gamma=gamma,
        terminal=terminal,
    )


def _indices(x: np.ndarray, name: str, bound: int) -> np.ndarray:
    if bound < 1:
        raise ValueError(f"the number of values of {name} must be at least 1, got {bound}")
    x = np.asarray(x)
    if x.ndim != 1 or not (x.size == 0 or np.issubdtype(x.dtype, np.integer)):
        raise ValueError(f"{name} must be a 1-D integer array")
    x = x.astype(np.int64)
    if x.size and (x.min() < 0 or x.max() >= bound):
        raise ValueError(f"{name} must lie in [0, {bound}), got values in [{x.min()}, {x.max()}]")
    return x
