"""The tabular learner: epsilon-greedy Q-learning over one :class:`ArenaBatch`."""

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.agents.learning import Curve, Score, SnapshotSelector, success_rate, validation_score
from pipeline.agents.tabular.config import QLearningConfig
from pipeline.agents.tabular.qlearning import epsilon_greedy, greedy, linear_schedule, q_update
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Policy

log = logging.getLogger(__name__)


@dataclass
class QLearningResult:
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


class TableSelector(SnapshotSelector):
    """Policy selection over Q-table snapshots (see :class:`SnapshotSelector`)."""

    def __init__(
        self,
        batch: ArenaBatch | None,
        disc: Discretiser,
        starts: np.ndarray,
        score: Score = success_rate,
    ):
        super().__init__(batch, starts, score)
        self.disc = disc

    def policy(self, q: Any) -> Policy:
        """The greedy policy of a snapshot (here a Q-table)."""
        return greedy_policy(q, self.disc)

    def snapshot(self, q: Any) -> Any:
        """A copy of ``q`` that later learning does not change."""
        return q.copy()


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


class LocalSource:
    """One in-process collector; its batch also serves the policy selection.

    :meth:`submit` only notes the round: :meth:`gather` collects it then, on the Q-table as
    it is at that moment (with every update so far), so a local run is plain online
    Q-learning whatever the order of the calls.
    """

    def __init__(self, collector: Collector):
        self.collector = collector
        self.copies = collector.batch.copies

    def submit(self, q: np.ndarray, epsilon: float, ticks: int) -> tuple[np.ndarray, float, int]:
        """A round to collect at :meth:`gather`."""
        return q, epsilon, ticks

    def gather(self, round_: tuple[np.ndarray, float, int]) -> list[Rollout]:
        """Collect the round now."""
        return [self.collector.collect(*round_)]

    def after_validation(self) -> None:
        """The validation episodes took over the copies: start fresh training episodes."""
        self.collector.restart()


def learn(
    pool: Any,
    disc: Discretiser,
    n_actions: int,
    cfg: QLearningConfig,
    selector: TableSelector,
    round_ticks: int = 1,
) -> QLearningResult:
    """Q-learning from the rounds of experience of ``pool`` (``pool.copies`` copies in all).

    Each round, every collector acts ``round_ticks`` ticks on the Q-table it was given; the
    learner then applies the round tick by tick, the transitions of all collectors at one
    tick in one :func:`q_update`. The next round is submitted before the learner applies
    this one, so Ray workers collect while it learns (their acting Q-table is then up to two
    rounds old); a :class:`LocalSource` collects at :meth:`~LocalSource.gather`, so with
    ``round_ticks=1`` this is plain online Q-learning over K copies.
    """
    k = pool.copies
    q = np.full((disc.n_states, n_actions), cfg.q_init, dtype=np.float64)
    ticks = -(-cfg.total_steps // k)
    result = QLearningResult(q)
    curve = Curve(cfg, ticks * k)
    greedy_success = float("nan")
    last_select = 0
    rounds = [(first, min(round_ticks, ticks - first)) for first in range(0, ticks, round_ticks)]

    def epsilon(first: int) -> float:
        return linear_schedule(cfg.epsilon_start, cfg.epsilon_end, first / ticks)

    pending = pool.submit(q, epsilon(0), rounds[0][1])
    for i, (first, n) in enumerate(rounds):
        eps = epsilon(first)
        rollouts = pool.gather(pending)
        if i + 1 < len(rounds):
            pending = pool.submit(q, epsilon(rounds[i + 1][0]), rounds[i + 1][1])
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
        curve.point(steps, eps, ("train/alpha", alpha), greedy_success, last, selector.seconds)
    result.history, result.steps, result.wall_s = curve.history, ticks * k, curve.elapsed()
    if selector.best_q is not None:
        result.q, result.selected_step = selector.best_q, selector.best_step
        result.selection = selector.scores
        log.info(
            "selected the greedy policy of step %d (validation %s %.3f)",
            selector.best_step,
            cfg.select_by,
            selector.best_score,
        )
    else:
        result.selected_step = result.steps
    return result


def train_qlearning(
    batch: ArenaBatch, disc: Discretiser, cfg: QLearningConfig, rng: np.random.Generator
) -> QLearningResult:
    """Online Q-learning in one process for ``cfg.total_steps`` robot-steps (whole ticks of K).

    The validation starts for policy selection are drawn first from ``rng``, then the
    training starts.
    """
    starts = batch.sample_starts(rng, cfg.select_episodes)
    selector = TableSelector(batch, disc, starts, validation_score(cfg))
    pool = LocalSource(Collector(batch, disc, rng))
    return learn(pool, disc, batch.robot.n_actions, cfg, selector)


def greedy_policy(q: np.ndarray, disc: Discretiser) -> Policy:
    """The greedy policy of a Q-table as a function observations -> actions."""
    return lambda obs: greedy(q[disc(obs)])
