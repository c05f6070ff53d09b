"""``conf/agent/qlearning.yaml``: the tabular agent's config, declared once.

The dataclass is both Hydra's structured-config schema (``agent/qlearning_schema``: types
and keys) and the validated config the learner reads (value ranges, in ``__post_init__``).
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING

from pipeline.config import structured


@dataclass
class QLearningConfig:
    """Tabular Q-learning: schedules run linearly over ``total_steps``; the discretisation."""

    name: str = "qlearning"
    total_steps: int = MISSING
    gamma: float = MISSING
    alpha_start: float = MISSING
    alpha_end: float = MISSING
    epsilon_start: float = MISSING
    epsilon_end: float = MISSING
    q_init: float = 0.0
    dist_edges: list[float] = MISSING
    angle_bins: int = MISSING
    near: float = MISSING
    log_every_steps: int = MISSING
    progress_every_s: float = MISSING
    select_every_steps: int = MISSING
    select_episodes: int = MISSING

    def __post_init__(self) -> None:
        if self.total_steps < 1:
            raise ValueError(f"agent.total_steps must be >= 1, got {self.total_steps}")
        if not 0 <= self.gamma < 1:
            raise ValueError(f"agent.gamma must be in [0, 1), got {self.gamma}")
        for key in ("alpha_start", "alpha_end", "epsilon_start", "epsilon_end"):
            if not 0 <= getattr(self, key) <= 1:
                raise ValueError(f"agent.{key} must be in [0, 1], got {getattr(self, key)}")
        for key in ("select_every_steps", "select_episodes", "log_every_steps"):
            if getattr(self, key) < 0:
                raise ValueError(f"agent.{key} must be >= 0, got {getattr(self, key)}")

    @classmethod
    def from_dict(cls, agent: Mapping[str, Any]) -> "QLearningConfig":
        """Validate an agent mapping (e.g. ``conf/agent/qlearning.yaml``) against this schema."""
        return structured(cls, agent)
