"""The tabular agent: Q-learning over the discretised sensors (``agent=qlearning``)."""

from pipeline.agents.tabular.config import QLearningConfig
from pipeline.agents.tabular.learner import (
    Collector,
    LocalPool,
    Rollout,
    Selector,
    TrainResult,
    greedy_policy,
    learn,
    train_qlearning,
)

__all__ = [
    "Collector",
    "LocalPool",
    "QLearningConfig",
    "Rollout",
    "Selector",
    "TrainResult",
    "greedy_policy",
    "learn",
    "train_qlearning",
]
