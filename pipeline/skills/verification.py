"""Does pi_M' match pi_M on the skill? Learned agreement, composite policy, exact model.

* **Learned agreement**: greedy actions of Q_M' (retrained on M') vs Q_M over skill states,
  uniform (each skill state of pi_M's experience once) and visited (weighted by how often
  greedy pi_M visits it on the evaluation starts).
* **Composite policy**: pi_M' inside the skill, pi_M outside, run in M.
* **Exact model**: the tabular model of M estimated from the experience
  (:func:`pipeline.mdp.estimate_mdp`) is solved, M' is built from it for both rules and
  solved too; agreement of the two optimal policies, and how stochastic the experience is.
"""

import numpy as np

from pipeline.agents.discretise import Discretiser
from pipeline.agents.qlearning import greedy
from pipeline.mdp import RULES, agreement, estimate_mdp, q_values, skill_mdp
from pipeline.skills.experience import Experience, Policy


def composite_policy(
    q_m: np.ndarray, q_skill: np.ndarray, disc: Discretiser, skill: np.ndarray
) -> Policy:
    """Greedy on ``q_skill`` in skill states, greedy on ``q_m`` elsewhere."""

    def act(obs: np.ndarray) -> np.ndarray:
        s = disc(obs)
        return np.where(skill[s], greedy(q_skill[s]), greedy(q_m[s]))

    return act


def skill_visits(exp: Experience, skill: np.ndarray) -> np.ndarray:
    """The skill states of the transitions of ``exp``, one entry per visit."""
    return exp.s[skill[exp.s]]


def agreement_pair(
    q_a: np.ndarray, q_b: np.ndarray, uniform_states: np.ndarray, visits: np.ndarray
) -> dict[str, float]:
    """``agreement_uniform`` over distinct ``uniform_states``, ``agreement_visited`` per visit.

    NaN where a set is empty.
    """

    def share(states: np.ndarray) -> float:
        return agreement(q_a, q_b, states) if len(states) else float("nan")

    return {
        "agreement_uniform": share(np.unique(uniform_states)),
        "agreement_visited": share(visits),
    }


def stochasticity(exp: Experience, skill: np.ndarray, n_actions: int) -> dict[str, float]:
    """How far the experience is from deterministic transitions.

    Returns:
        ``stochastic_pairs``: share of observed ``(s, a)`` with more than one successor
        (the terminal state of M counting as one); ``stochastic_transitions``: share of
        transitions taken from such pairs; ``mixed_exit_pairs``: share of observed skill
        pairs that both stayed in and left the skill (where eq. 3 is not exact).

    """
    n_states = len(skill)
    pair = exp.s * n_actions + exp.a
    succ = np.where(exp.terminated, n_states, exp.s_next)
    pairs, pair_of = np.unique(pair, return_inverse=True)
    distinct = np.unique(pair_of * (n_states + 1) + succ) // (n_states + 1)
    n_succ = np.bincount(distinct, minlength=len(pairs))
    leaves = exp.terminated | ~skill[exp.s_next]
    stays = np.bincount(pair_of, weights=(~leaves).astype(float), minlength=len(pairs)) > 0
    exits = np.bincount(pair_of, weights=leaves.astype(float), minlength=len(pairs)) > 0
    in_skill = skill[pairs // n_actions]
    nan = float("nan")
    return {
        "stochastic_pairs": float(np.mean(n_succ > 1)) if len(pairs) else nan,
        "stochastic_transitions": float(np.mean(n_succ[pair_of] > 1)) if len(pair) else nan,
        "mixed_exit_pairs": float(np.mean((stays & exits)[in_skill])) if in_skill.any() else nan,
    }


def exact_check(
    exp: Experience,
    skill: np.ndarray,
    n_actions: int,
    gamma: float,
    visits: np.ndarray,
    q_learned: np.ndarray | None = None,
) -> dict[str, float]:
    """Solve the model of M estimated from ``exp`` and its M' for both rules.

    Args:
        exp: Experience of pi_M in M.
        skill: Bool ``[S]``, the tabular ``S_skill``.
        n_actions: Number of actions.
        gamma: Discount.
        visits: Skill states of pi_M's visits (for the visited-weighted agreement).
        q_learned: Optional learned Q_M: its agreement with the model's optimal policy
            is reported too (how far Q-learning is from the model's optimum).

    Returns:
        ``<rule>/agreement_uniform`` and ``<rule>/agreement_visited`` for both rules, the
        :func:`stochasticity` figures and, with ``q_learned``, ``learned_vs_model_*``.

    """
    n_states = len(skill)
    model = estimate_mdp(
        exp.s, exp.a, exp.r, exp.s_next, exp.terminated, n_states, n_actions, gamma
    )
    q_model = q_values(model)
    q_star = q_model[:n_states]
    mask = np.append(skill, False)
    inside = np.flatnonzero(skill)
    uniform = skill_visits(exp, skill)
    out: dict[str, float] = {}
    for rule in RULES:
        q_prime = np.zeros_like(q_star)
        q_prime[inside] = q_values(skill_mdp(model, mask, q_model, rule))[:-1]
        for key, value in agreement_pair(q_star, q_prime, uniform, visits).items():
            out[f"{rule}/{key}"] = value
    out.update(stochasticity(exp, skill, n_actions))
    if q_learned is not None:
        for key, value in agreement_pair(q_star, q_learned, uniform, visits).items():
            out[f"learned_vs_model_{key.removeprefix('agreement_')}"] = value
    return out
