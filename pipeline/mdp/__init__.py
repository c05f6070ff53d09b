"""Exact finite-MDP maths: value iteration, the skill MDP M' and greedy agreement.

``from pipeline.mdp import FiniteMDP, q_values, skill_mdp, agreement, estimate_mdp``.
See ``docs/mdp.md`` and ``python -m pipeline.mdp --help``.
"""

from pipeline.mdp.estimate import estimate_mdp
from pipeline.mdp.finite import (
    FiniteMDP,
    disjoint_union,
    expected_reward,
    q_values,
    to_dense,
    to_sparse,
)
from pipeline.mdp.rules import EXIT_VALUE, PAPER, RULE_NAMES, RULES, ExitRule, exit_rule
from pipeline.mdp.skill import agreement, greedy_agrees, skill_mdp

__all__ = [
    "EXIT_VALUE",
    "PAPER",
    "RULES",
    "RULE_NAMES",
    "ExitRule",
    "FiniteMDP",
    "agreement",
    "disjoint_union",
    "estimate_mdp",
    "exit_rule",
    "expected_reward",
    "greedy_agrees",
    "q_values",
    "skill_mdp",
    "to_dense",
    "to_sparse",
]
