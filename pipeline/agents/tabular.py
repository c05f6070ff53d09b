"""The tabular learner: epsilon-greedy Q-learning over one :class:`ArenaBatch`."""

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from pipeline.agents.discretise import Discretiser
from pipeline.agents.qlearning import epsilon_greedy, greedy, linear_schedule, q_update
from pipeline.arena.episodes import ArenaBatch

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class QLearningConfig:
    """``conf/agent/qlearning.yaml``: schedules run linearly over ``total_steps``."""

    total_steps: int
    gamma: float
    alpha_start: float
    alpha_end: float
    epsilon_start: float
    epsilon_end: float
    q_init: float
    select_every_steps: int
    select_episodes: int
    log_every_steps: int
    progress_every_s: float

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
    def from_dict(cls, d: Mapping[str, Any]) -> "QLearningConfig":
        """Pick this config's fields from an agent mapping (other keys are ignored)."""
        return cls(**{f.name: f.type(d[f.name]) for f in fields(cls)})


@dataclass
class TrainResult:
    """The selected Q-table, its learning curve and the scores that selected it.

    ``history`` has one dict of metrics per log point, ``selection`` the greedy validation
    scores as ``(step, success rate)`` pairs.
    """

    q: np.ndarray
    history: list[dict[str, float]] = field(default_factory=list)
    selection: list[tuple[int, float]] = field(default_factory=list)
    selected_step: int = 0
    steps: int = 0
    wall_s: float = 0.0


class Selector:
    """Keeps the snapshot of Q whose greedy policy scores best on fixed validation starts.

    Q-learning's greedy policy can swing between evaluations even late in a run (see
    ARENA-NOTES); this is the policy-selection rule of the learner, the same in every
    arena. Ties go to the later snapshot. The validation starts are drawn once from the
    training seed, never from the evaluation seed.
    """

    def __init__(self, batch: ArenaBatch, disc: Discretiser, starts: np.ndarray):
        self.batch, self.disc, self.starts = batch, disc, starts
        self.best_score, self.best_q, self.best_step = -1.0, None, 0
        self.scores: list[tuple[int, float]] = []

    def offer(self, q: np.ndarray, step: int) -> float:
        """Score the greedy policy of ``q``; keep a copy if it is the best so far."""
        from pipeline.agents.evaluate import evaluate

        score = float(
            evaluate(self.batch, greedy_policy(q, self.disc), self.starts, record=0).success.mean()
        )
        self.scores.append((step, score))
        if score >= self.best_score:
            self.best_score, self.best_q, self.best_step = score, q.copy(), step
        return score


def train_qlearning(
    batch: ArenaBatch, disc: Discretiser, cfg: QLearningConfig, rng: np.random.Generator
) -> TrainResult:
    """Q-learning for ``cfg.total_steps`` robot-steps (rounded up to whole ticks of K)."""
    k = batch.copies
    q = np.full((disc.n_states, batch.robot.n_actions), cfg.q_init, dtype=np.float64)
    s = disc(batch.reset(np.arange(k), batch.sample_starts(rng, k)))
    ticks = -(-cfg.total_steps // k)
    ep_return = np.zeros(k)
    finished_returns: list[float] = []
    finished_success: list[bool] = []
    result = TrainResult(q)
    selector = Selector(batch, disc, batch.sample_starts(rng, cfg.select_episodes))
    start = last_log_t = last_print = time.perf_counter()
    last_log_step = last_select = 0
    greedy_success = float("nan")
    for tick in range(ticks):
        frac = tick / ticks
        eps = linear_schedule(cfg.epsilon_start, cfg.epsilon_end, frac)
        alpha = linear_schedule(cfg.alpha_start, cfg.alpha_end, frac)
        a = epsilon_greedy(q[s], eps, rng)
        out = batch.step(a)
        s_next = disc(out.obs)
        q_update(q, s, a, out.reward, s_next, out.terminated, alpha, cfg.gamma)
        ep_return += out.reward
        done = np.flatnonzero(out.terminated | out.truncated)
        if len(done):
            finished_returns.extend(ep_return[done].tolist())
            finished_success.extend(out.reached[done].tolist())
            ep_return[done] = 0.0
            s_next[done] = disc(batch.reset(done, batch.sample_starts(rng, len(done)))[done])
        s = s_next
        steps = (tick + 1) * k
        if cfg.select_episodes and (
            steps - last_select >= cfg.select_every_steps or tick == ticks - 1
        ):
            last_select = steps
            greedy_success = selector.offer(q, steps)
            # the validation episodes took over the copies: start fresh training episodes
            s = disc(batch.reset(np.arange(k), batch.sample_starts(rng, k)))
            ep_return[:] = 0.0
        if steps - last_log_step >= cfg.log_every_steps or tick == ticks - 1:
            now = time.perf_counter()
            point = {
                "step": float(steps),
                "train/return": float(np.mean(finished_returns)) if finished_returns else 0.0,
                "train/success_rate": float(np.mean(finished_success)) if finished_success else 0.0,
                "train/episodes": float(len(finished_returns)),
                "train/greedy_success_rate": greedy_success,
                "train/epsilon": eps,
                "train/alpha": alpha,
                "perf/steps_per_s": (steps - last_log_step) / max(now - last_log_t, 1e-9),
            }
            result.history.append(point)
            finished_returns, finished_success = [], []
            last_log_step, last_log_t = steps, now
            if now - last_print >= cfg.progress_every_s or tick == ticks - 1:
                last_print = now
                log.info(
                    "step %d/%d  %.0f steps/s  success %.2f  greedy %.2f  return %.1f  eps %.3f",
                    steps,
                    ticks * k,
                    point["perf/steps_per_s"],
                    point["train/success_rate"],
                    greedy_success,
                    point["train/return"],
                    eps,
                )
    result.steps = ticks * k
    result.wall_s = time.perf_counter() - start
    if selector.best_q is not None:
        result.q, result.selected_step = selector.best_q, selector.best_step
        result.selection = selector.scores
        log.info(
            "selected the greedy policy of step %d (validation success %.3f)",
            selector.best_step,
            selector.best_score,
        )
    else:
        result.selected_step = result.steps
    return result


def greedy_policy(q: np.ndarray, disc: Discretiser):
    """The greedy policy of a Q-table as a function observations -> actions."""
    return lambda obs: greedy(q[disc(obs)])
