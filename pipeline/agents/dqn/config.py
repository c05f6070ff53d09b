"""``conf/agent/dqn.yaml``: the DQN's config, declared once, its YAML blocks kept nested.

Each dataclass is both Hydra's structured-config schema (``agent/dqn_schema``: types and
keys) and the validated config the learner reads (value ranges, in ``__post_init__``,
naming the key as ``agent.<block>.<key>``). Imports nothing heavy (no torch).
"""

from dataclasses import dataclass
from typing import Any, ClassVar

from omegaconf import MISSING

from pipeline.agents.learner_config import LearnerConfig
from pipeline.agents.learner_config import require as _require
from pipeline.agents.limits import JobShape, Need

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
        _require(
            self.warmup_frames <= self.size,
            "buffer.warmup_frames",
            f"must be <= agent.buffer.size={self.size} (the buffer never holds more, so no "
            "gradient step would follow)",
            self.warmup_frames,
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
    """``conf/agent/dqn.yaml``.

    Its processes import torch (568 MB measured for a job, 503 MB for a Ray worker); an
    in-process job collects from an arena of its own beside the one that evaluates.
    """

    PROCESS_BYTES: ClassVar[int] = 600_000_000
    WORKER_BYTES: ClassVar[int] = 500_000_000
    LOCAL_ARENAS: ClassVar[int] = 2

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

    def needs(self, job: JobShape) -> list[Need]:
        """The learning curve; the replay buffer; the networks; a batch; collected batches.

        Sizes as measured: a stored transition is the observation and the next one (float32),
        the action (int64), reward (float32), done and terminated (bool), and with n-step
        returns ``steps_to_next_obs`` (int64): 110 B at 11 observations. TorchRL allocates
        the buffer whole at the first batch. A collected frame holds 149 B at 11 observations
        (both observations, the Q-values, ...), kept up to three times (collector, n-step
        post-processing, the buffer's selection) and twice more per Ray worker (the batch in
        flight and the one received). The networks: the net, the target, the gradients,
        Adam's two moments and the selected snapshot, and a copy per Ray worker (float32).
        """
        n_obs = 2 + job.n_sensors
        transition = 8 * n_obs + 14 + (8 if self.loss.n_steps > 1 else 0)
        widths = [n_obs, *self.network.hidden, job.n_actions]
        params = sum((a + 1) * b for a, b in zip(widths, widths[1:], strict=False))
        nets = 6 + job.workers
        activation = sum(widths) * 4 * 6  # a sample's forward and backward passes
        frame = 8 * n_obs + 61
        per_tick = job.copies * frame * (3 + 2 * job.workers)
        needs = super().needs(job)
        needs += [
            Need(
                "agent.buffer.size",
                self.buffer.size,
                self.buffer.size * transition,
                f"the replay buffer ({transition} B a transition)",
                transition,
            ),
            Need(
                "agent.network.hidden",
                list(self.network.hidden),
                params * 4 * nets,
                f"the networks ({params} parameters x 4 B, {nets} copies)",
                slopes=(("parallel.workers", params * 4),),
            ),
            Need(
                "agent.buffer.batch_size",
                self.buffer.batch_size,
                self.buffer.batch_size * activation,
                f"a gradient step's activations ({activation} B a sample)",
                activation,
            ),
            Need(
                "agent.collector.ticks_per_batch",
                self.collector.ticks_per_batch,
                self.collector.ticks_per_batch * per_tick,
                f"collected batches ({frame} B a frame, arena.copies frames a tick)",
                per_tick,
                (("parallel.workers", self.collector.ticks_per_batch * job.copies * frame * 2),),
            ),
        ]
        return needs
