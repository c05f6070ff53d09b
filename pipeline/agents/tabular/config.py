"""``conf/agent/qlearning.yaml``: the tabular agent's config, declared once.

The dataclass is both Hydra's structured-config schema (``agent/qlearning_schema``: types
and keys) and the validated config the learner reads (value ranges, in ``__post_init__``).
"""

from dataclasses import dataclass

from omegaconf import MISSING

from pipeline.agents.learner_config import LearnerConfig, require


@dataclass
class QLearningConfig(LearnerConfig):
    """Tabular Q-learning: schedules run linearly over ``total_steps``; the discretisation."""

    name: str = "qlearning"
    alpha_start: float = MISSING
    alpha_end: float = MISSING
    epsilon_start: float = MISSING
    epsilon_end: float = MISSING
    q_init: float = 0.0
    dist_edges: list[float] = MISSING
    angle_bins: int = MISSING
    near: float = MISSING

    def __post_init__(self) -> None:
        super().__post_init__()
        for key in ("alpha_start", "alpha_end", "epsilon_start", "epsilon_end"):
            value = getattr(self, key)
            require(0 <= value <= 1, key, "must be in [0, 1]", value)
