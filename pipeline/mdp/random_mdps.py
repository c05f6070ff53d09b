"""Random MDPs with a skill subset, in two families: deterministic and stochastic.

Each draw mimics the paper's setting at small scale:

* a fraction of the states (a tenth by default, at least 3) are terminal; entering one pays +100
  ("light"), -1 ("boundary") or 0 (a neutral end); each kind occurs at least once;
* the skill is a random non-empty set of non-terminal states (of random size unless
  ``skill_fraction`` is given), joined by each neutral
  terminal with probability 1/2 (so terminal skill states occur);
* every transition *not* inside the skill also pays a random step cost in ``(-1, 0]`` of
  its ``(s, a)``; transitions inside the skill pay 0, as the paper requires;
* **deterministic**: one successor per ``(s, a)``; from a skill state it lies inside the
  skill with probability 1/2;
* **stochastic**: ``n_successors`` successors with Dirichlet(1) probabilities; from a
  skill state the first lies inside the skill and the second outside, so every skill
  action can both stay and leave — the case where eq. 3 is not exact.
"""

from typing import Literal, NamedTuple

import numpy as np
import scipy.sparse as sp

from pipeline.mdp.finite import FiniteMDP

Family = Literal["deterministic", "stochastic"]
FAMILIES: tuple[str, ...] = ("deterministic", "stochastic")
#: Rewards for entering a terminal state: light, boundary, neutral.
TERMINAL_REWARDS = np.array([100.0, -1.0, 0.0])
MIN_STATES = 4


class SkillProblem(NamedTuple):
    """A model M and a skill subset of its states (zero reward inside)."""

    mdp: FiniteMDP
    skill: np.ndarray


def random_skill_problem(
    rng: np.random.Generator,
    n_states: int,
    n_actions: int,
    family: Family,
    *,
    n_successors: int = 3,
    gamma: float = 0.9,
    sparse: bool = False,
    terminal_fraction: float = 0.1,
    skill_fraction: float | None = None,
) -> SkillProblem:
    """Draw a random MDP of ``family`` together with a skill subset.

    Args:
        rng: Source of randomness.
        n_states: Number of states (at least 4).
        n_actions: Number of actions (at least 1).
        family: ``"deterministic"`` or ``"stochastic"``.
        n_successors: Successors per ``(s, a)`` in the stochastic family (at least 2).
        gamma: Discount factor.
        sparse: Return the sparse ``(S*A, S)`` form instead of dense ``[S, A, S]``.
        terminal_fraction: Share of terminal states (at least 3 are drawn).
        skill_fraction: Share of the non-terminal states in the skill; ``None`` draws the
            skill size uniformly from 1 to all of them.

    Returns:
        The model and its bool skill mask ``[S]``.

    Raises:
        ValueError: If a size is too small or ``family`` is unknown.

    """
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    if n_states < MIN_STATES or n_actions < 1 or n_successors < 2:
        raise ValueError(
            f"need n_states >= {MIN_STATES}, n_actions >= 1 and n_successors >= 2, "
            f"got {n_states}, {n_actions}, {n_successors}"
        )
    order = rng.permutation(n_states)
    n_terminal = min(n_states - 1, max(3, int(terminal_fraction * n_states)))
    terminal_states, others = order[:n_terminal], order[n_terminal:]
    entry_reward = np.zeros(n_states)
    entry_reward[terminal_states] = np.concatenate(
        [TERMINAL_REWARDS, rng.choice(TERMINAL_REWARDS, n_terminal - 3)]
    )
    terminal = np.zeros(n_states, dtype=bool)
    terminal[terminal_states] = True
    skill = np.zeros(n_states, dtype=bool)
    if skill_fraction is None:
        n_skill = rng.integers(1, others.size + 1)
    else:
        n_skill = max(1, round(skill_fraction * others.size))
    skill[others[:n_skill]] = True
    skill |= terminal & (entry_reward == 0) & (rng.random(n_states) < 0.5)

    k = 1 if family == "deterministic" else n_successors
    successors, probs = _successors(rng, skill, n_actions, k)
    successors[terminal] = np.arange(n_states)[terminal, None, None]
    p_rows = sp.csr_array(
        (probs.ravel(), (np.repeat(np.arange(n_states * n_actions), k), successors.ravel())),
        shape=(n_states * n_actions, n_states),
    )
    p_rows.sum_duplicates()
    r_rows = _rewards(rng, p_rows, skill, terminal, entry_reward, n_actions)
    if not sparse:
        p_rows, r_rows = (
            x.toarray().reshape(n_states, n_actions, n_states) for x in (p_rows, r_rows)
        )
    return SkillProblem(FiniteMDP(P=p_rows, R=r_rows, gamma=gamma, terminal=terminal), skill)


def random_sparse_mdp(
    rng: np.random.Generator, n_states: int, n_actions: int, n_successors: int, gamma: float
) -> FiniteMDP:
    """A plain random sparse MDP: no terminal states, no skill, rewards uniform in [0, 1).

    Every ``(s, a)`` has ``n_successors`` uniformly drawn successors with Dirichlet(1)
    probabilities — the slowest kind of model for value iteration, which then contracts
    at exactly ``gamma`` per sweep.

    Args:
        rng: Source of randomness.
        n_states: Number of states.
        n_actions: Number of actions.
        n_successors: Successors per ``(s, a)``.
        gamma: Discount factor.

    Returns:
        A sparse :class:`FiniteMDP`.

    """
    n_rows = n_states * n_actions
    rows = np.repeat(np.arange(n_rows), n_successors)
    cols = rng.integers(0, n_states, rows.size)
    probs = rng.dirichlet(np.ones(n_successors), n_rows).ravel()
    p_rows = sp.csr_array((probs, (rows, cols)), shape=(n_rows, n_states))
    p_rows.sum_duplicates()  # a successor drawn twice: one entry with the summed probability
    rewards = p_rows.copy()
    rewards.data = rng.random(rewards.nnz)
    return FiniteMDP(P=p_rows, R=rewards, gamma=gamma, terminal=np.zeros(n_states, dtype=bool))


def _successors(
    rng: np.random.Generator, skill: np.ndarray, n_actions: int, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Successor indices and probabilities ``[S, A, k]`` (see the module docstring)."""
    n_states = skill.size
    inside, outside = np.flatnonzero(skill), np.flatnonzero(~skill)
    successors = rng.integers(0, n_states, size=(n_states, n_actions, k))
    n_skill_rows = (inside.size, n_actions)
    stay = inside[rng.integers(0, inside.size, size=n_skill_rows)]
    leave = outside[rng.integers(0, outside.size, size=n_skill_rows)]
    if k == 1:
        successors[inside, :, 0] = np.where(rng.random(n_skill_rows) < 0.5, stay, leave)
        return successors, np.ones(successors.shape)
    successors[inside, :, 0], successors[inside, :, 1] = stay, leave
    return successors, rng.dirichlet(np.ones(k), size=(n_states, n_actions))


def _rewards(
    rng: np.random.Generator,
    p_rows: sp.csr_array,
    skill: np.ndarray,
    terminal: np.ndarray,
    entry_reward: np.ndarray,
    n_actions: int,
) -> sp.csr_array:
    """Rewards on the pattern of ``p_rows``: entry reward plus a step cost outside the skill."""
    step_cost = -rng.random(p_rows.shape[0])
    coo = p_rows.tocoo()
    source = coo.row // n_actions
    inside = skill[source] & skill[coo.col]
    reward = entry_reward[coo.col] + np.where(inside, 0.0, step_cost[coo.row])
    reward[terminal[source]] = 0.0
    return sp.csr_array((reward, (coo.row, coo.col)), shape=p_rows.shape)
