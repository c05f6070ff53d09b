"""The tabular agent: Q-learning over the discretised sensors (``agent=qlearning``)."""

from pipeline.agents.tabular.config import QLearningConfig
from pipeline.agents.tabular.learner import (
    Collector,
    LocalSource,
    QLearningResult,
    Rollout,
    TableSelector,
    greedy_policy,
    learn,
    train_qlearning,
)

__all__ = [
    "Collector",
    "LocalSource",
    "QLearningConfig",
    "Rollout",
    "TableSelector",
    "QLearningResult",
    "greedy_policy",
    "learn",
    "train_qlearning",
]
