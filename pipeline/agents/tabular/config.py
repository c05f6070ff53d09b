"""``conf/agent/qlearning.yaml``: the tabular agent's config, declared once.

The dataclass is both Hydra's structured-config schema (``agent/qlearning_schema``: types
and keys) and the validated config the learner reads (value ranges, in ``__post_init__``).
"""

from dataclasses import dataclass

from omegaconf import MISSING

from pipeline.agents.learner_config import LearnerConfig, require
from pipeline.agents.limits import JobShape, Need

#: One entry of the learner's list of rounds, a tuple of two ints (96 B measured).
ROUND_BYTES = 100
#: One transition of a round of a Ray worker (state, action, reward, next state, terminal),
#: held three times: the worker's, the learner's, and the next round's, collected meanwhile.
TRANSITION_BYTES = 3 * (8 + 8 + 8 + 8 + 1)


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

    def needs(self, job: JobShape) -> list[Need]:
        """The learning curve; the Q-table; the list of rounds; a Ray round's transitions.

        The Q-table (float64) is kept twice, the learned one and the selected snapshot, and
        twice more in Ray's object store with workers (the rounds in flight). :func:`learn`
        makes a list of every round (a tick of all copies without workers, or
        ``parallel.round_ticks`` ticks of W workers) before its first one.
        """
        n_states = (len(self.dist_edges) + 1) * self.angle_bins * 2**job.n_sensors
        tables = 2 + (2 if job.workers else 0)
        copies = job.copies * max(job.workers, 1)
        ticks = -(-self.total_steps // copies)
        steps_per_round = copies * (job.round_ticks if job.workers else 1)
        rounds = -(-self.total_steps // steps_per_round)
        needs = super().needs(job)
        needs.append(
            Need(
                "agent.total_steps",
                self.total_steps,
                rounds * ROUND_BYTES,
                f"the learner's list of {rounds} rounds (~{ROUND_BYTES} B each)",
                ROUND_BYTES / steps_per_round,
            )
        )
        needs.append(
            Need(
                "robot.sensor_angles",
                f"{job.n_sensors} sensors",
                n_states * job.n_actions * 8 * tables,
                f"the Q-table ({n_states} states: (len(agent.dist_edges) + 1) x "
                f"agent.angle_bins x 2^sensors; x {job.n_actions} actions x 8 B, {tables} copies)",
            )
        )
        if job.workers:
            per_tick = copies * TRANSITION_BYTES
            needs.append(
                Need(
                    "parallel.round_ticks",
                    job.round_ticks,
                    min(job.round_ticks, ticks) * per_tick,
                    f"a round's transitions ({TRANSITION_BYTES} B per copy and tick)",
                    per_tick if job.round_ticks < ticks else 0,
                    (("parallel.workers", min(job.round_ticks, ticks) * per_tick / job.workers),),
                )
            )
        return needs
