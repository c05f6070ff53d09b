"""The high-level learner: SMDP Q-learning over primitives and options, batched over K copies.

The same loop as the tabular learner (:func:`~pipeline.agents.tabular.learner.learn`): the
tabular agent's settings (``conf/agent/qlearning.yaml``: ``gamma``, the ``alpha`` and
``epsilon`` schedules over the run, optimistic ``q_init``, the sensor discretisation) and
its policy selection (every ``select_every_steps`` the greedy high level runs from
``select_episodes`` validation starts, the first draw of the seed's generator, as the
tabular and DQN learners draw theirs; the best snapshot is kept). Every tick of every copy
is one environment step, whether a primitive or an option took it. ``update`` is
``smdp`` (:func:`~pipeline.hierarchy.smdp.smdp_update` when a choice stops) or ``intra``
(:func:`~pipeline.hierarchy.smdp.intra_option_update` at every tick).
"""

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pipeline.agents.learning import SnapshotSelector, linear_schedule, success_rate
from pipeline.agents.tabular.config import QLearningConfig
from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Policy
from pipeline.hierarchy.options import NONE, Controller, HighLevelPolicy, Option, option_actions
from pipeline.hierarchy.smdp import (
    choices_available,
    explore_choices,
    intra_option_update,
    smdp_update,
)
from pipeline.skills.predicate import skill_states

log = logging.getLogger(__name__)
UPDATES = ("smdp", "intra")


@dataclass
class HierarchyResult:
    """The selected high-level Q-table, its validation curve and how often each choice ran."""

    q: np.ndarray
    avail: np.ndarray
    curve: list[tuple[int, float]] = field(default_factory=list)
    selected_step: int = 0
    steps: int = 0
    wall_s: float = 0.0
    choice_ticks: np.ndarray = field(default_factory=lambda: np.zeros(0))


class HighLevelSelector(SnapshotSelector):
    """Policy selection over high-level Q-table snapshots."""

    def __init__(self, batch, starts, avail, disc, options, n_actions):
        super().__init__(batch, starts, success_rate)
        self.greedy = HighLevelPolicy(np.zeros(0), avail, disc, options, n_actions)

    def policy(self, q: np.ndarray) -> Policy:
        """The greedy high level of ``q`` in the selection batch."""
        g = self.greedy
        return HighLevelPolicy(q, g.avail, g.disc, g.options, g.n_actions, self.batch)

    def snapshot(self, q: np.ndarray) -> np.ndarray:
        """A copy of ``q``."""
        return q.copy()


def availability(options: Sequence[Option], disc: Discretiser, n_actions: int) -> np.ndarray:
    """``[S, A + O]``: where each choice may start (an option: its tabular ``S_skill``)."""
    initiation = np.array([skill_states(o.skill, disc) for o in options]).reshape(
        len(options), disc.n_states
    )
    return choices_available(initiation, n_actions)


def learn_options(
    batch: ArenaBatch,
    disc: Discretiser,
    options: Sequence[Option],
    cfg: QLearningConfig,
    update: str,
    rng: np.random.Generator,
) -> HierarchyResult:
    """Learn the high level for ``cfg.total_steps`` robot-steps (whole ticks of K copies)."""
    if update not in UPDATES:
        raise ValueError(f"hierarchy update must be one of {UPDATES}, got {update!r}")
    n_actions, k = batch.robot.n_actions, batch.copies
    avail = availability(options, disc, n_actions)
    q = np.full(avail.shape, cfg.q_init, dtype=np.float64)
    starts = batch.sample_starts(rng, cfg.select_episodes)
    selector = HighLevelSelector(batch, starts, avail, disc, options, n_actions)
    ticks = -(-cfg.total_steps // k)
    result = HierarchyResult(q, avail, choice_ticks=np.zeros(avail.shape[1], dtype=np.int64))
    t_start, last_select = time.perf_counter(), 0
    c = Controller(options, n_actions, k)

    def restart() -> np.ndarray:
        c.clear(np.ones(k, dtype=bool))
        return batch.reset(np.arange(k), batch.sample_starts(rng, k)).copy()

    obs = restart()
    for t in range(ticks):
        frac = t / ticks
        eps = linear_schedule(cfg.epsilon_start, cfg.epsilon_end, frac)
        alpha = linear_schedule(cfg.alpha_start, cfg.alpha_end, frac)
        s = disc(obs)
        idle = np.flatnonzero(c.choice == NONE)
        if len(idle):
            c.start(idle, explore_choices(q[s[idle]], avail[s[idle]], eps, rng), s[idle])
        np.add.at(result.choice_ticks, c.choice, 1)
        acts = c.actions(obs)
        out = batch.step(acts)
        s_next = disc(out.obs)
        c.advance(out.reward, cfg.gamma)
        over = out.terminated | out.truncated
        stop = c.finished(out.obs, over)
        if update == "intra":
            taken = option_actions(options, obs)
            intra_option_update(
                q, avail, taken, s, acts, out.reward, s_next, out.terminated, alpha, cfg.gamma
            )
        elif stop.any():
            i = np.flatnonzero(stop)
            smdp_update(
                q, avail, c.s0[i], c.choice[i], c.ret[i], c.k[i], s_next[i],
                out.terminated[i], alpha, cfg.gamma,
            )  # fmt: skip
        c.clear(stop)
        obs = out.obs.copy()
        done = np.flatnonzero(over)
        if len(done):
            obs[done] = batch.reset(done, batch.sample_starts(rng, len(done)))[done]
        steps = (t + 1) * k
        if cfg.select_episodes and (
            steps - last_select >= cfg.select_every_steps or t == ticks - 1
        ):
            last_select = steps
            score = selector.offer(q, steps)
            result.curve.append((steps, score))
            log.info("step %d/%d  greedy success %.3f", steps, ticks * k, score)
            obs = restart()
    result.steps, result.wall_s = ticks * k, time.perf_counter() - t_start
    if selector.best_q is not None:
        result.q, result.selected_step = selector.best_q, selector.best_step
    else:
        result.selected_step = result.steps
    return result
