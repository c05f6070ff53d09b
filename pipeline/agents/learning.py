"""SkillSetup every learner shares: schedules, the learning curve, policy selection."""

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from pipeline.arena.evaluate import Policy, evaluate
from pipeline.arena.probe import FREE, discounted_rollouts, probe_rows

#: How a greedy policy is scored on validation starts: ``score(batch, policy, starts)``.
Score = Callable[[Any, Policy, np.ndarray], float]

log = logging.getLogger(__name__)


def linear_schedule(start: float, end: float, fraction: float) -> float:
    """Linear interpolation from ``start`` (fraction 0) to ``end`` (fraction >= 1)."""
    return start + (end - start) * min(max(fraction, 0.0), 1.0)


def success_rate(batch: Any, policy: Policy, starts: np.ndarray) -> float:
    """Share of the starts from which ``policy`` reaches the light (the task of M)."""
    return float(evaluate(batch, policy, starts, record=0).success.mean())


def discounted_return(gamma: float) -> Score:
    """The mean discounted return of a policy from the starts: the objective of M'.

    M' has no success criterion of its own.
    """

    def score(batch: Any, policy: Policy, starts: np.ndarray) -> float:
        rows = probe_rows(starts, np.zeros(len(starts)), np.full(len(starts), FREE))
        return float(discounted_rollouts(batch, policy, rows, gamma).returns.mean())

    return score


def validation_score(cfg: Any) -> Score:
    """The score ``agent.select_by`` names: ``success`` (on M) or ``return`` (on M')."""
    return success_rate if cfg.select_by == "success" else discounted_return(cfg.gamma)


class SnapshotSelector:
    """Keeps the snapshot whose greedy policy scores best on fixed validation starts.

    Q-learning's greedy policy can swing between evaluations even late in a run (see
    ``docs/design.md``); this is the policy-selection rule of the learners, the same in
    every arena. Ties go to the later snapshot. The validation starts are drawn once from
    the training seed, never from the evaluation seed. ``score`` is what "best" means
    (:func:`validation_score`): each policy is scored on its own MDP by that MDP's
    objective. Subclasses say what a snapshot is (:meth:`policy`, :meth:`snapshot`).
    """

    def __init__(self, batch: Any, starts: np.ndarray, score: Score = success_rate):
        self.batch, self.starts, self.score = batch, starts, score
        self.best_score, self.best_q, self.best_step = -np.inf, None, 0
        self.scores: list[tuple[int, float]] = []
        self.seconds = 0.0  # spent scoring snapshots

    def policy(self, q: Any) -> Policy:
        """The greedy policy of the learner's live state ``q``."""
        raise NotImplementedError

    def snapshot(self, q: Any) -> Any:
        """A copy of ``q`` that later learning does not change."""
        raise NotImplementedError

    def offer(self, q: Any, step: int) -> float:
        """Score the greedy policy of ``q``; keep a snapshot if it is the best so far."""
        start = time.perf_counter()
        score = self.score(self.batch, self.policy(q), self.starts)
        self.seconds += time.perf_counter() - start
        self.scores.append((step, score))
        if score >= self.best_score:
            self.best_score, self.best_q, self.best_step = score, self.snapshot(q), step
        return score


class Curve:
    """The learning curve: one point per ``log_every_steps``, a progress line now and then."""

    def __init__(self, cfg: Any, total: int):
        self.cfg, self.total = cfg, total
        self.history: list[dict[str, float]] = []
        self.returns: list[float] = []
        self.successes: list[bool] = []
        self.start = self.last_t = self.last_print = time.perf_counter()
        self.last_step = 0
        self.last_validation_s = 0.0

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.start

    def episodes(self, returns: list[float], successes: list[bool]) -> None:
        """Note finished training episodes."""
        self.returns.extend(returns)
        self.successes.extend(successes)

    def point(
        self,
        steps: int,
        eps: float,
        rate: tuple[str, float],
        greedy: float,
        force: bool,
        validation_s: float = 0.0,
    ) -> None:
        """Add a curve point if one is due (or ``force``).

        ``rate`` is the learner's step size and its key (``train/alpha``, ``train/lr``);
        ``validation_s`` the seconds spent in policy selection so far, which
        ``perf/steps_per_s`` leaves out (it is the speed of training).
        """
        if steps - self.last_step < self.cfg.log_every_steps and not force:
            return
        now = time.perf_counter()
        training_s = now - self.last_t - (validation_s - self.last_validation_s)
        self.last_validation_s = validation_s
        point = {
            "step": float(steps),
            "train/return": float(np.mean(self.returns)) if self.returns else 0.0,
            "train/success_rate": float(np.mean(self.successes)) if self.successes else 0.0,
            "train/episodes": float(len(self.returns)),
            "train/greedy_success_rate": greedy,
            "train/epsilon": eps,
            rate[0]: rate[1],
            "perf/steps_per_s": (steps - self.last_step) / max(training_s, 1e-9),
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
