"""The exits of pi_M's rollouts from a skill, and what each exit rule pays on them.

An exit is a transition taken in ``S_skill`` that leaves it or ends the episode of M
(:func:`exits_of`); :func:`exit_rewards` is R' of each rule on those transitions, and
:func:`extract_metrics` the extract stage's ``extract/*`` and ``skill/*`` figures.
"""

import numpy as np

from pipeline.mdp.rules import RULES
from pipeline.skills.experience import Experience
from pipeline.skills.rf import ExitRF


def exits_of(exp: Experience, rf: ExitRF) -> Experience:
    """The transitions of ``exp`` that leave the skill (final transitions of M')."""
    leaves = exp.terminated | ~rf.in_skill(exp.obs_next)
    return exp.select(rf.in_skill(exp.obs) & leaves)


def exit_rewards(exits: Experience, rf: ExitRF) -> dict[str, np.ndarray]:
    """Rule -> the reward R' pays on each exit."""
    return {
        rule.name: rule.pay(rf, exits.obs, exits.a, exits.r, exits.obs_next, exits.terminated)
        for rule in RULES
    }


def extract_metrics(
    exp: Experience, exits: Experience, paid: dict[str, np.ndarray], in_skill: np.ndarray
) -> dict[str, float]:
    """``extract/*`` and ``skill/*`` figures of the rollouts and the extracted RF.

    ``in_skill`` marks the transitions of ``exp`` taken in the skill; the counts of distinct
    skill states and exit pairs exist for a tabular experience only.
    """
    episodes = int(np.sum(exp.terminated | exp.truncated))
    metrics = {
        "extract/steps": float(len(exp)),
        "extract/episodes": float(episodes),
        "extract/success_rate": float(exp.reached.sum() / max(episodes, 1)),
        "skill/visit_fraction": float(in_skill.mean()) if len(exp) else 0.0,
        "skill/exits": float(len(exits)),
        "skill/terminal_exits": float(exits.terminated.sum()),
    }
    if len(exp) and np.all(exp.s >= 0):
        metrics["skill/states_visited"] = float(len(np.unique(exp.s[in_skill])))
        pairs = np.unique(np.column_stack([exits.s, exits.a]), axis=0)
        metrics["skill/exit_pairs"] = float(len(pairs))
    for rule, value in paid.items():
        metrics[f"skill/{rule}/exit_reward_mean"] = float(value.mean()) if len(value) else 0.0
    if len(exits):
        gap = np.abs(paid["paper"] - paid["exit_value"])
        metrics["skill/paper_vs_exit_value_mean_abs"] = float(gap.mean())
    return metrics
