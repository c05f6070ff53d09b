"""The tabular learner: epsilon-greedy Q-learning over one :class:`ArenaBatch`."""

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from pipeline.agents.discretise import Discretiser
from pipeline.agents.evaluate import Policy, evaluate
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

    def __init__(self, batch: ArenaBatch | None, disc: Discretiser, starts: np.ndarray):
        self.batch, self.disc, self.starts = batch, disc, starts
        self.best_score, self.best_q, self.best_step = -1.0, None, 0
        self.scores: list[tuple[int, float]] = []

    def policy(self, q: Any) -> Policy:
        """The greedy policy of a snapshot (here a Q-table)."""
        return greedy_policy(q, self.disc)

    def snapshot(self, q: Any) -> Any:
        """A copy of ``q`` that later learning does not change."""
        return q.copy()

    def offer(self, q: Any, step: int) -> float:
        """Score the greedy policy of ``q``; keep a copy if it is the best so far."""
        score = float(evaluate(self.batch, self.policy(q), self.starts, record=0).success.mean())
        self.scores.append((step, score))
        if score >= self.best_score:
            self.best_score, self.best_q, self.best_step = score, self.snapshot(q), step
        return score


@dataclass
class Rollout:
    """Transitions of ``T`` ticks of ``K`` copies (arrays ``(T, K)``) and finished episodes."""

    s: np.ndarray
    a: np.ndarray
    r: np.ndarray
    s_next: np.ndarray
    terminal: np.ndarray
    returns: list[float]
    successes: list[bool]


class Collector:
    """Acts epsilon-greedily with a given Q in one :class:`ArenaBatch` and records transitions.

    It owns the episodes: their states, returns and restarts (from ``rng``).
    """

    def __init__(self, batch: ArenaBatch, disc: Discretiser, rng: np.random.Generator):
        self.batch, self.disc, self.rng = batch, disc, rng
        self.restart()

    def restart(self) -> None:
        """Abandon the running episodes and start new ones in every copy."""
        k = self.batch.copies
        self.s = self.disc(self.batch.reset(np.arange(k), self.batch.sample_starts(self.rng, k)))
        self.ep_return = np.zeros(k)

    def collect(self, q: np.ndarray, epsilon: float, ticks: int) -> Rollout:
        """Run ``ticks`` ticks acting on ``q`` (not updated here)."""
        batch, disc = self.batch, self.disc
        shape = (ticks, batch.copies)
        ro = Rollout(
            np.empty(shape, np.int64),
            np.empty(shape, np.int64),
            np.empty(shape),
            np.empty(shape, np.int64),
            np.empty(shape, bool),
            [],
            [],
        )
        for t in range(ticks):
            a = epsilon_greedy(q[self.s], epsilon, self.rng)
            out = batch.step(a)
            s_next = disc(out.obs)
            ro.s[t], ro.a[t], ro.r[t], ro.s_next[t], ro.terminal[t] = (
                self.s,
                a,
                out.reward,
                s_next,
                out.terminated,
            )
            self.ep_return += out.reward
            done = np.flatnonzero(out.terminated | out.truncated)
            if len(done):
                ro.returns.extend(self.ep_return[done].tolist())
                ro.successes.extend(out.reached[done].tolist())
                self.ep_return[done] = 0.0
                starts = batch.sample_starts(self.rng, len(done))
                s_next = s_next.copy()
                s_next[done] = disc(batch.reset(done, starts)[done])
            self.s = s_next
        return ro


class LocalPool:
    """One in-process collector; its batch also serves the policy selection."""

    def __init__(self, collector: Collector):
        self.collector = collector
        self.copies = collector.batch.copies

    def collect(self, q: np.ndarray, epsilon: float, ticks: int) -> list[Rollout]:
        """One round of experience."""
        return [self.collector.collect(q, epsilon, ticks)]

    def after_validation(self) -> None:
        """The validation episodes took over the copies: start fresh training episodes."""
        self.collector.restart()


def learn(
    pool: Any,
    disc: Discretiser,
    n_actions: int,
    cfg: QLearningConfig,
    selector: Selector,
    round_ticks: int = 1,
) -> TrainResult:
    """Q-learning from the rounds of experience of ``pool`` (``pool.copies`` copies in all).

    Each round, every collector acts ``round_ticks`` ticks on the current Q; the learner
    then applies the round tick by tick, the transitions of all collectors at one tick in
    one :func:`q_update`. With one in-process collector and ``round_ticks=1`` this is
    plain online Q-learning over K copies.
    """
    k = pool.copies
    q = np.full((disc.n_states, n_actions), cfg.q_init, dtype=np.float64)
    ticks = -(-cfg.total_steps // k)
    result = TrainResult(q)
    curve = Curve(cfg, ticks * k)
    greedy_success = float("nan")
    last_select = 0
    for first in range(0, ticks, round_ticks):
        n = min(round_ticks, ticks - first)
        eps = linear_schedule(cfg.epsilon_start, cfg.epsilon_end, first / ticks)
        rollouts = pool.collect(q, eps, n)
        for t in range(n):
            alpha = linear_schedule(cfg.alpha_start, cfg.alpha_end, (first + t) / ticks)
            q_update(
                q,
                *(
                    np.concatenate([getattr(ro, f)[t] for ro in rollouts])
                    for f in ("s", "a", "r", "s_next", "terminal")
                ),
                alpha,
                cfg.gamma,
            )
        for ro in rollouts:
            curve.episodes(ro.returns, ro.successes)
        steps = (first + n) * k
        last = first + n == ticks
        if cfg.select_episodes and (steps - last_select >= cfg.select_every_steps or last):
            last_select = steps
            greedy_success = selector.offer(q, steps)
            pool.after_validation()
        curve.point(steps, eps, alpha, greedy_success, force=last)
    result.history, result.steps, result.wall_s = curve.history, ticks * k, curve.elapsed()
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


class Curve:
    """The learning curve: one point per ``log_every_steps``, a progress line now and then."""

    def __init__(self, cfg: QLearningConfig, total: int):
        self.cfg, self.total = cfg, total
        self.history: list[dict[str, float]] = []
        self.returns: list[float] = []
        self.successes: list[bool] = []
        self.start = self.last_t = self.last_print = time.perf_counter()
        self.last_step = 0

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.start

    def episodes(self, returns: list[float], successes: list[bool]) -> None:
        """Note finished training episodes."""
        self.returns.extend(returns)
        self.successes.extend(successes)

    def point(self, steps: int, eps: float, alpha: float, greedy: float, force: bool) -> None:
        """Add a curve point if one is due (or ``force``)."""
        if steps - self.last_step < self.cfg.log_every_steps and not force:
            return
        now = time.perf_counter()
        point = {
            "step": float(steps),
            "train/return": float(np.mean(self.returns)) if self.returns else 0.0,
            "train/success_rate": float(np.mean(self.successes)) if self.successes else 0.0,
            "train/episodes": float(len(self.returns)),
            "train/greedy_success_rate": greedy,
            "train/epsilon": eps,
            "train/alpha": alpha,
            "perf/steps_per_s": (steps - self.last_step) / max(now - self.last_t, 1e-9),
        }
        self.history.append(point)
        self.returns, self.successes = [], []
        self.last_step, self.last_t = steps, now
        if now - self.last_print >= self.cfg.progress_every_s or force:
            self.last_print = now
            log.info(
                "step %d/%d  %.0f steps/s  success %.2f  greedy %.2f  return %.1f  eps %.3f",
                steps,
                self.total,
                point["perf/steps_per_s"],
                point["train/success_rate"],
                greedy,
                point["train/return"],
                eps,
            )


def train_qlearning(
    batch: ArenaBatch, disc: Discretiser, cfg: QLearningConfig, rng: np.random.Generator
) -> TrainResult:
    """Online Q-learning in one process for ``cfg.total_steps`` robot-steps (whole ticks of K).

    The validation starts for policy selection are drawn first from ``rng``, then the
    training starts.
    """
    selector = Selector(batch, disc, batch.sample_starts(rng, cfg.select_episodes))
    pool = LocalPool(Collector(batch, disc, rng))
    return learn(pool, disc, batch.robot.n_actions, cfg, selector)


def greedy_policy(q: np.ndarray, disc: Discretiser) -> Policy:
    """The greedy policy of a Q-table as a function observations -> actions."""
    return lambda obs: greedy(q[disc(obs)])
