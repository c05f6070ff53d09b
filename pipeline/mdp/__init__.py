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
from pipeline.mdp.skill import RULES, agreement, greedy_agrees, skill_mdp

__all__ = [
    "RULES",
    "FiniteMDP",
    "agreement",
    "disjoint_union",
    "estimate_mdp",
    "expected_reward",
    "greedy_agrees",
    "q_values",
    "skill_mdp",
    "to_dense",
    "to_sparse",
]
