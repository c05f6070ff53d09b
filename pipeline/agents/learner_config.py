"""What every agent's config has: name, budget, discount, learning curve, policy selection.

Imports nothing heavy: the config dataclasses are Hydra's schemas too (``pipeline.runtime.schema``).
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from omegaconf import MISSING

from pipeline.agents.limits import CURVE_POINT_BYTES, JobShape, Need
from pipeline.core.config import structured


def require(ok: bool, key: str, what: str, value: Any) -> None:
    """Refuse a config value: ``ValueError("agent.<key> <what>, got <value>")`` unless ``ok``."""
    if not ok:
        raise ValueError(f"agent.{key} {what}, got {value!r}")


@dataclass
class LearnerConfig:
    """The keys every agent has (``conf/agent/*.yaml``); an agent's config extends it.

    The class attributes are the memory of the agent's processes (a training job's, a Ray
    worker's) and the PyBullet clients of an in-process job, for
    :func:`pipeline.agents.limits.train_needs`.
    """

    PROCESS_BYTES: ClassVar[int] = 300_000_000
    WORKER_BYTES: ClassVar[int] = 200_000_000
    LOCAL_ARENAS: ClassVar[int] = 1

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

    def needs(self, job: JobShape) -> list[Need]:
        """The memory the learner keeps besides its processes and arenas: its learning curve.

        One point per ``log_every_steps``, at most one per tick of all the copies.
        """
        per_point = max(self.log_every_steps, job.copies * max(job.workers, 1))
        points = self.total_steps // per_point + 1
        what = f"the learning curve ({points} points of ~{CURVE_POINT_BYTES} B)"
        bytes_per_step = CURVE_POINT_BYTES / per_point
        return [
            Need(
                "agent.total_steps",
                self.total_steps,
                points * CURVE_POINT_BYTES,
                what,
                bytes_per_step,
            )
        ]

    @classmethod
    def from_dict(cls, agent: Mapping[str, Any]) -> Any:
        """Validate an agent mapping (e.g. ``conf/agent/<name>.yaml``) against this schema."""
        return structured(cls, agent)
