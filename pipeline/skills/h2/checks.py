"""Does pi_M' match pi_M on the skill? Learned agreement, composite policy, exact model.

* **Learned agreement** (:func:`learned_agreement`): greedy actions of Q_M' (retrained on
  M') vs Q_M over skill states, uniform (each skill state of pi_M's experience once) and
  visited (weighted by how often greedy pi_M visits it on the evaluation starts); over skill
  observations for an agent without discrete states.
* **Composite policy**: pi_M' inside the skill, pi_M outside, run in M.
* **Exact model**: the tabular model of M estimated from the experience
  (:func:`pipeline.mdp.estimate_mdp`) is solved, M' is built from it for both rules and
  solved too; agreement of the two optimal policies, and how stochastic the experience is.
  The same M' built from the *learned* Q_M instead of the model's Q* tells whether a
  disagreement of the learned pi_M' comes from M' or from Q_M itself (a Q_M that is not a
  solution of M's Bellman equation is not reproduced by any exact M'). Only for an agent
  with discrete states (:func:`model_check`).
"""

from collections.abc import Callable

import numpy as np

from pipeline.agents.base import QFunction
from pipeline.arena.discretise import Discretiser
from pipeline.mdp import (
    RULES,
    FiniteMDP,
    agreement,
    estimate_mdp,
    expected_reward,
    q_values,
    skill_mdp,
)
from pipeline.skills.experience import Experience, Policy
from pipeline.skills.predicate import Skill, skill_states


def composite_policy(
    in_skill: Callable[[np.ndarray], np.ndarray], pi_skill: Policy, pi_m: Policy
) -> Policy:
    """Act with ``pi_skill`` on observations in the skill, with ``pi_m`` elsewhere."""

    def act(obs: np.ndarray) -> np.ndarray:
        return np.where(in_skill(obs), pi_skill(obs), pi_m(obs))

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


def policy_agreement_pair(
    pi_a: Policy, pi_b: Policy, uniform_obs: np.ndarray, visit_obs: np.ndarray
) -> dict[str, float]:
    """:func:`agreement_pair` for policies on observations (the neural agent's states).

    ``agreement_uniform``: share of ``uniform_obs`` (each observation once) where the two
    policies act alike; ``agreement_visited``: the same over ``visit_obs`` (one per visit).
    NaN where a set is empty.
    """

    def share(obs: np.ndarray) -> float:
        return float(np.mean(pi_a(obs) == pi_b(obs))) if len(obs) else float("nan")

    return {"agreement_uniform": share(uniform_obs), "agreement_visited": share(visit_obs)}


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


def solve_skill(model: FiniteMDP, skill: np.ndarray, q: np.ndarray, rule: str) -> np.ndarray:
    """Optimal Q-values of the M' of ``model`` built from ``q`` by ``rule``, on M's rows.

    Args:
        model: An estimated model of M (:func:`~pipeline.mdp.estimate_mdp`: its last state
            is the terminal one, never a skill state).
        skill: Bool ``[S]`` over the observed states.
        q: Q-values ``[S + 1, A]`` of ``model`` the exit rewards are built from.
        rule: ``paper`` or ``exit_value``.

    Returns:
        ``[S, A]``: Q_M' on the skill rows, 0 elsewhere.

    """
    q_prime = np.zeros((len(skill), model.n_actions))
    q_prime[skill] = q_values(skill_mdp(model, np.append(skill, False), q, rule))[:-1]
    return q_prime


def bellman_gap(
    model: FiniteMDP, q_learned: np.ndarray, q_star: np.ndarray, exp: Experience, skill: np.ndarray
) -> dict[str, float]:
    """How far the learned Q_M is from being a solution of the model, on skill transitions.

    Returns:
        ``bellman_residual``: mean ``|Q_M(s, a) - (T Q_M)(s, a)|`` (``T`` the model's
        Bellman optimality operator) and ``q_gap``: mean ``Q_M(s, a) - Q*(s, a)``, both over
        the experience's transitions from skill states.

    """
    n_actions = model.n_actions
    v = np.append(np.max(q_learned, axis=1), 0.0)
    backup = expected_reward(model) + model.gamma * (model.p_rows @ v).reshape(-1, n_actions)
    from_skill = skill[exp.s]
    s, a = exp.s[from_skill], exp.a[from_skill]
    if not len(s):
        return {"bellman_residual": float("nan"), "q_gap": float("nan")}
    return {
        "bellman_residual": float(np.mean(np.abs(q_learned[s, a] - backup[s, a]))),
        "q_gap": float(np.mean(q_learned[s, a] - q_star[s, a])),
    }


def exact_check(
    exp: Experience,
    skill: np.ndarray,
    q_learned: np.ndarray,
    gamma: float,
    visits: np.ndarray,
) -> dict[str, float]:
    """Solve the model of M estimated from ``exp`` and its M' for both rules.

    Args:
        exp: Experience of pi_M in M.
        skill: Bool ``[S]``, the tabular ``S_skill``.
        q_learned: The learned Q_M ``[S, A]`` (pi_M).
        gamma: Discount.
        visits: Skill states of pi_M's visits (for the visited-weighted agreement).

    Returns:
        Per rule: ``<rule>/agreement_*`` (optimal policies of the model and of its M' built
        from the model's Q*) and ``<rule>/learned_q_agreement_*`` (pi_M vs the optimal
        policy of the model's M' built from the learned Q_M); ``learned_vs_model_*``
        (pi_M vs the model's optimal policy), :func:`bellman_gap` and
        :func:`stochasticity`.

    """
    n_states, n_actions = q_learned.shape
    model = estimate_mdp(
        exp.s, exp.a, exp.r, exp.s_next, exp.terminated, n_states, n_actions, gamma
    )
    q_model = q_values(model)
    q_star = q_model[:n_states]
    q_learned_model = np.vstack([q_learned, np.zeros((1, n_actions))])  # + the terminal state
    uniform = skill_visits(exp, skill)
    out: dict[str, float] = {}

    def note(prefix: str, q_a: np.ndarray, q_b: np.ndarray) -> None:
        for key, value in agreement_pair(q_a, q_b, uniform, visits).items():
            out[prefix + key] = value

    for rule in RULES:
        note(f"{rule}/", q_star, solve_skill(model, skill, q_model, rule))
        note(f"{rule}/learned_q_", q_learned, solve_skill(model, skill, q_learned_model, rule))
    note("learned_vs_model_", q_star, q_learned)
    out.update(bellman_gap(model, q_learned, q_star, exp, skill))
    out.update(stochasticity(exp, skill, n_actions))
    return out


def learned_agreement(
    q_a: QFunction, q_b: QFunction, uniform: Experience, visits: Experience
) -> dict[str, float]:
    """``agreement_uniform`` / ``agreement_visited`` of the greedy actions of two policies.

    ``uniform``: skill transitions of pi_M's experience (each state or observation once);
    ``visits``: those of greedy pi_M's runs (one per visit). On the Q-tables of agents with
    discrete states (ties within the tolerance of :func:`pipeline.mdp.agreement` agree),
    else on the actions of raw observations. NaN where a set is empty.
    """
    if q_a.table is not None and q_b.table is not None:
        return agreement_pair(q_a.table, q_b.table, uniform.s, visits.s)
    return policy_agreement_pair(q_a.act, q_b.act, uniform.obs, visits.obs)


def model_check(
    q: QFunction, skill: Skill, states: Discretiser | None, exp: Experience, visits: Experience
) -> dict[str, float]:
    """:func:`exact_check` of pi_M's Q-table on ``states``; {} for raw observations."""
    if states is None or q.table is None:
        return {}
    return exact_check(exp, skill_states(skill, states), q.table, q.gamma, visits.s)
