"""``conf/agent/dqn.yaml``: the DQN's config, declared once, its YAML blocks kept nested.

Each dataclass is both Hydra's structured-config schema (``agent/dqn_schema``: types and
keys) and the validated config the learner reads (value ranges, in ``__post_init__``,
naming the key as ``agent.<block>.<key>``). Imports nothing heavy (no torch).
"""

from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING

from pipeline.agents.learner_config import LearnerConfig
from pipeline.agents.learner_config import require as _require

LOSS_FUNCTIONS = ("l1", "l2", "smooth_l1")


def _positive(block: str, obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(value > 0, f"{block}{name}", "must be > 0", value)


@dataclass
class NetworkConfig:
    """``agent.network``: the MLP's hidden layer widths."""

    hidden: list[int] = MISSING

    def __post_init__(self) -> None:
        ok = len(self.hidden) > 0 and min(self.hidden) > 0
        _require(ok, "network.hidden", "must list positive layer widths", list(self.hidden))


@dataclass
class BufferConfig:
    """``agent.buffer``: the replay buffer."""

    size: int = MISSING
    batch_size: int = MISSING
    warmup_frames: int = MISSING

    def __post_init__(self) -> None:
        _positive("buffer.", self, "size", "batch_size")
        _require(
            self.warmup_frames >= 0, "buffer.warmup_frames", "must be >= 0", self.warmup_frames
        )


@dataclass
class LossConfig:
    """``agent.loss``: DQNLoss and the target-net update."""

    double_dqn: bool = True
    loss_function: str = "smooth_l1"
    reward_scale: float = 1.0
    target_tau: float = MISSING
    n_steps: int = 1

    def __post_init__(self) -> None:
        _positive("loss.", self, "reward_scale", "n_steps")
        tau = self.target_tau
        _require(0 < tau <= 1, "loss.target_tau", "must be in (0, 1]", tau)
        _require(
            self.loss_function in LOSS_FUNCTIONS,
            "loss.loss_function",
            f"must be one of {', '.join(LOSS_FUNCTIONS)}",
            self.loss_function,
        )


@dataclass
class OptimConfig:
    """``agent.optim``: Adam."""

    lr: float = MISSING
    max_grad_norm: float = MISSING

    def __post_init__(self) -> None:
        _positive("optim.", self, "lr", "max_grad_norm")


@dataclass
class CollectorConfig:
    """``agent.collector``: experience collection and the epsilon schedule."""

    ticks_per_batch: int = MISSING
    frames_per_grad_step: int = MISSING
    epsilon_start: float = MISSING
    epsilon_end: float = MISSING
    epsilon_frames: int = MISSING

    def __post_init__(self) -> None:
        _positive("collector.", self, "ticks_per_batch", "frames_per_grad_step", "epsilon_frames")
        for name in ("epsilon_start", "epsilon_end"):
            value = getattr(self, name)
            _require(0 <= value <= 1, f"collector.{name}", "must be in [0, 1]", value)
        _require(
            self.epsilon_end <= self.epsilon_start,
            "collector.epsilon_end",
            "must be <= agent.collector.epsilon_start",
            self.epsilon_end,
        )


@dataclass
class CheckpointConfig:
    """``agent.checkpoint``."""

    every_steps: int = MISSING
    replay: bool = True

    def __post_init__(self) -> None:
        value = self.every_steps
        _require(value >= 0, "checkpoint.every_steps", "must be >= 0", value)


@dataclass
class DQNConfig(LearnerConfig):
    """``conf/agent/dqn.yaml``."""

    name: str = "dqn"
    torch_threads: int = 1
    network: NetworkConfig = MISSING
    buffer: BufferConfig = MISSING
    loss: LossConfig = MISSING
    optim: OptimConfig = MISSING
    collector: CollectorConfig = MISSING
    checkpoint: CheckpointConfig = MISSING

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive("", self, "torch_threads")
