"""What every agent's config has: name, budget, discount, learning curve, policy selection.

Imports nothing heavy: the config dataclasses are Hydra's schemas too (``pipeline.runtime.schema``).
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING

from pipeline.core.config import structured


def require(ok: bool, key: str, what: str, value: Any) -> None:
    """Refuse a config value: ``ValueError("agent.<key> <what>, got <value>")`` unless ``ok``."""
    if not ok:
        raise ValueError(f"agent.{key} {what}, got {value!r}")


@dataclass
class LearnerConfig:
    """The keys every agent has (``conf/agent/*.yaml``); an agent's config extends it."""

    name: str = MISSING
    total_steps: int = MISSING  # robot-steps (env frames) over all copies and workers
    gamma: float = MISSING
    log_every_steps: int = MISSING  # one learning-curve point per this many steps
    progress_every_s: float = MISSING  # a progress line at most this often
    select_every_steps: int = MISSING  # policy selection: every this many steps ...
    select_episodes: int = MISSING  # ... greedy runs from this many validation starts
    select_by: str = "success"  # ... scored by: success (on M) or discounted return (on M')

    def __post_init__(self) -> None:
        require(self.total_steps >= 1, "total_steps", "must be >= 1", self.total_steps)
        require(0 <= self.gamma < 1, "gamma", "must be in [0, 1)", self.gamma)
        for key in ("log_every_steps", "select_every_steps", "select_episodes"):
            require(getattr(self, key) >= 0, key, "must be >= 0", getattr(self, key))
        choices = ("success", "return")
        require(self.select_by in choices, "select_by", f"must be one of {choices}", self.select_by)

    @classmethod
    def from_dict(cls, agent: Mapping[str, Any]) -> Any:
        """Validate an agent mapping (e.g. ``conf/agent/<name>.yaml``) against this schema."""
        return structured(cls, agent)
