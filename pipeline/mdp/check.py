"""Measure, on random MDPs, where the skill MDP M' keeps the greedy policy of M.

For each family (deterministic, stochastic) the check draws ``trials`` random problems
(:mod:`pipeline.mdp.random_mdps`), solves M and, for each rule, M'; it compares their
greedy actions and Q-values on the skill states. All trials of a family are solved at
once as one disjoint-union MDP: no transition links two trials, so each keeps its own
Q-values, and the skill MDP of the union is the union of the trials' skill MDPs with one
shared ``tau`` (absorbing, value 0, so sharing it links nothing either).
"""

from dataclasses import dataclass

import numpy as np

from pipeline.mdp.finite import disjoint_union, q_values
from pipeline.mdp.random_mdps import FAMILIES, random_skill_problem
from pipeline.mdp.rules import CHECKED_RULES
from pipeline.mdp.skill import greedy_agrees, skill_mdp


@dataclass(frozen=True)
class CheckRow:
    """The outcome of one family x rule.

    Attributes:
        family: ``"deterministic"`` or ``"stochastic"``.
        rule: ``"paper"`` or ``"exit_value"``.
        all_agree: Fraction of MDPs whose greedy policy agrees on every skill state.
        mean_agreement: Mean over MDPs of the fraction of agreeing skill states.
        max_q_error: Largest ``|Q_M' - Q_M|`` over all skill states and actions.

    """

    family: str
    rule: str
    all_agree: float
    mean_agreement: float
    max_q_error: float


def run_check(
    n_states: int, n_actions: int, trials: int, seed: int, gamma: float = 0.9, tol: float = 1e-12
) -> list[CheckRow]:
    """Run the check and return one row per family x rule.

    Args:
        n_states: States per random MDP.
        n_actions: Actions per random MDP.
        trials: Random MDPs per family.
        seed: Seed of the random generator.
        gamma: Discount factor of the random MDPs.
        tol: Value-iteration tolerance (Q error bound) for M and M'.

    Returns:
        Rows in the order of ``FAMILIES`` x ``CHECKED_RULES``.

    """
    rng = np.random.default_rng(seed)
    rows = []
    for family in FAMILIES:
        problems = [
            random_skill_problem(rng, n_states, n_actions, family, gamma=gamma, sparse=True)
            for _ in range(trials)
        ]
        mdp = disjoint_union([p.mdp for p in problems])
        skill = np.concatenate([p.skill for p in problems])
        sizes = np.array([p.skill.sum() for p in problems])
        trial_of = np.repeat(np.arange(trials), sizes)
        q = q_values(mdp, tol=tol)
        for rule in CHECKED_RULES:
            q_skill = q_values(skill_mdp(mdp, skill, q, rule), tol=tol)[:-1]
            agrees = greedy_agrees(q[skill], q_skill)
            per_trial = np.bincount(trial_of, weights=agrees, minlength=trials) / sizes
            rows.append(
                CheckRow(
                    family=family,
                    rule=rule.name,
                    all_agree=float(np.mean(per_trial == 1.0)),
                    mean_agreement=float(np.mean(per_trial)),
                    max_q_error=float(np.max(np.abs(q_skill - q[skill]))),
                )
            )
    return rows


def format_table(rows: list[CheckRow]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| family | rule | all agree | mean agreement | max abs(Q_M' - Q_M) |",
        "|---|---|---:|---:|---:|",
    ]
    lines += [
        f"| {r.family} | {r.rule} | {r.all_agree:.3f} | {r.mean_agreement:.4f} "
        f"| {r.max_q_error:.2e} |"
        for r in rows
    ]
    return "\n".join(lines)
