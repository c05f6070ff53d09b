"""SMDP Q-learning over primitive actions and options (Sutton, Precup & Singh 1999): pure numpy.

The high level's Q-table has one column per *choice*: the robot's ``A`` primitive actions,
then one per option. A primitive is available in every state, an option only in its
initiation set (:func:`choices_available`). Values of a state are maxima over the choices
available there (:func:`state_values`).

* :func:`smdp_update`: an option chosen in ``s`` that ran ``k`` ticks, collecting the
  discounted return ``ret = sum_i gamma**i r_i``, and stopped in ``s'``:
  ``Q(s, o) += alpha * (ret + gamma**k V(s') - Q(s, o))`` (``V`` = 0 at a terminal state).
  A primitive is an option that always stops after one tick (``k`` = 1).
* :func:`intra_option_update`: every tick ``(s, a, r, s')`` also teaches every option that
  could have been running in ``s`` and would have taken ``a`` there, and the primitive
  ``a`` itself: ``Q(s, o) += alpha * (r + gamma U(s', o) - Q(s, o))`` with
  ``U(s', o) = Q(s', o)`` where ``o`` goes on (``s'`` in its initiation set: an option runs
  while its skill holds) and ``V(s')`` where it stops. The step cap is left out of ``U``.

Entries that share a ``(s, choice)`` in one batch are averaged
(:func:`~pipeline.agents.tabular.qlearning.td_step`).
"""

import numpy as np

from pipeline.agents.tabular.qlearning import td_step


def choices_available(initiation: np.ndarray, n_actions: int) -> np.ndarray:
    """``[S, A + O]`` bool: primitives everywhere, option ``o`` where ``initiation[o]`` holds.

    Args:
        initiation: ``[O, S]`` bool, each option's initiation set over the discrete states.
        n_actions: ``A``, the robot's primitive actions.

    """
    initiation = np.asarray(initiation, dtype=bool).reshape(-1, np.shape(initiation)[-1])
    prim = np.ones((initiation.shape[1], n_actions), dtype=bool)
    return np.concatenate([prim, initiation.T], axis=1)


def state_values(q_rows: np.ndarray, avail_rows: np.ndarray) -> np.ndarray:
    """Max of each row of ``q_rows`` over its available choices (n,)."""
    return np.where(avail_rows, q_rows, -np.inf).max(axis=1)


def greedy_choices(q_rows: np.ndarray, avail_rows: np.ndarray) -> np.ndarray:
    """Greedy available choice per row (ties: the lowest index, a primitive first)."""
    return np.argmax(np.where(avail_rows, q_rows, -np.inf), axis=1)


def explore_choices(
    q_rows: np.ndarray, avail_rows: np.ndarray, epsilon: float, rng: np.random.Generator
) -> np.ndarray:
    """Epsilon-greedy among the available choices; greedy ties broken at random."""
    masked = np.where(avail_rows, q_rows, -np.inf)
    best = masked == masked.max(axis=1, keepdims=True)
    pick = np.argmax(best * rng.random(best.shape), axis=1)
    anyone = np.argmax(avail_rows * rng.random(avail_rows.shape), axis=1)
    return np.where(rng.random(len(q_rows)) < epsilon, anyone, pick)


def smdp_targets(
    ret: np.ndarray, k: np.ndarray, v_next: np.ndarray, terminal: np.ndarray, gamma: float
) -> np.ndarray:
    """``ret + gamma**k * V(s')``, with ``V(s')`` = 0 where the episode terminated."""
    return ret + gamma ** np.asarray(k, dtype=np.float64) * np.where(terminal, 0.0, v_next)


def smdp_update(
    q: np.ndarray,
    avail: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    ret: np.ndarray,
    k: np.ndarray,
    s_next: np.ndarray,
    terminal: np.ndarray,
    alpha: float,
    gamma: float,
) -> None:
    """One SMDP Q-learning step for a batch of finished choices, in place (module docstring)."""
    v_next = state_values(q[s_next], avail[s_next])
    td_step(q, s, c, smdp_targets(ret, k, v_next, terminal, gamma), alpha)


def intra_option_update(
    q: np.ndarray,
    avail: np.ndarray,
    option_actions: np.ndarray,
    s: np.ndarray,
    a: np.ndarray,
    r: np.ndarray,
    s_next: np.ndarray,
    terminal: np.ndarray,
    alpha: float,
    gamma: float,
) -> None:
    """One intra-option step for a batch of ticks, in place (module docstring).

    Args:
        q: ``[S, A + O]`` high-level Q-table.
        avail: ``[S, A + O]`` available choices (:func:`choices_available`).
        option_actions: ``(O, n)`` the action each option's policy takes at each tick's
            observation.
        s: the ticks' states (n,).
        a: the actions taken.
        r: the rewards.
        s_next: the states reached.
        terminal: whether the episode terminated there.
        alpha: the step size.
        gamma: the discount.

    """
    n_actions = q.shape[1] - len(option_actions)
    v_next = np.where(terminal, 0.0, state_values(q[s_next], avail[s_next]))
    rows, cols, targets = [s], [a], [r + gamma * v_next]
    for o, acts in enumerate(option_actions):
        col = n_actions + o
        take = avail[s, col] & (acts == a)
        goes_on = avail[s_next, col] & ~terminal
        u = np.where(goes_on, q[s_next, col], v_next)
        rows.append(s[take])
        cols.append(np.full(int(take.sum()), col))
        targets.append((r + gamma * u)[take])
    td_step(q, np.concatenate(rows), np.concatenate(cols), np.concatenate(targets), alpha)
