"""The tabular agent (``agent=qlearning``): the paper's Q-learning over discretised sensors.

Model files: ``q_table.npz`` (train) and ``q_skill.npz`` (retrain on M'), each the Q-table
``q`` with the run's meta and its discretisation. Its policies are
:class:`~pipeline.agents.base.TableQ`.
"""

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.agents.base import TableQ, Trained, TrainJob
from pipeline.agents.learning import validation_score
from pipeline.agents.tabular.config import QLearningConfig
from pipeline.agents.tabular.learner import QLearningResult, TableSelector, learn, train_qlearning
from pipeline.arena.discretise import Discretiser
from pipeline.core.io import load_npz, save_npz

log = logging.getLogger(__name__)


class TabularAgent:
    """:class:`~pipeline.agents.base.Agent` of tabular Q-learning."""

    name = "qlearning"
    schema = QLearningConfig
    model_modules: tuple[str, ...] = ()

    def config(self, agent: Mapping[str, Any]) -> QLearningConfig:
        """``cfg.agent`` validated."""
        return QLearningConfig.from_dict(agent)

    def model_file(self, stage: str) -> str:
        """``q_table.npz`` (train) or ``q_skill.npz`` (retrain)."""
        return {"train": "q_table.npz", "retrain": "q_skill.npz"}[stage]

    def states(self, config: QLearningConfig, n_sensors: int) -> Discretiser:
        """The discretisation of ``config``."""
        return Discretiser(
            tuple(float(e) for e in config.dist_edges),
            int(config.angle_bins),
            float(config.near),
            n_sensors,
        )

    def meta(self, config: QLearningConfig, n_sensors: int) -> dict[str, Any]:
        """The discretisation, which every artefact records."""
        return {"discretisation": self.states(config, n_sensors).to_dict()}

    def check_resume(self, checkpoint_dir: Path, resume: bool) -> None:
        """Q-learning runs do not checkpoint."""
        if resume:
            raise ValueError("resume=true needs agent=dqn (Q-learning runs do not checkpoint)")

    def train(self, job: TrainJob) -> Trained:
        """Q-learning in this process, or fed by Ray arena workers (``parallel.workers``)."""
        disc = self.states(job.config, job.env.robot.n_sensors)
        result = _learn(job, disc, np.random.default_rng(job.seed))
        q = TableQ(result.q, disc, job.config.gamma)
        self.save(q, job.out_dir / job.model_file, job.meta)
        return Trained(q, result.history, result.steps, result.selected_step, result.wall_s)

    def load(self, path: Path, stage: str) -> tuple[TableQ, dict[str, Any]]:
        """A Q-table file (train or retrain) and its meta."""
        meta, arrays = load_npz(path)
        try:
            disc = Discretiser.from_dict(meta["discretisation"])
            q, n_actions = arrays["q"], len(meta["robot"]["actions"])
        except KeyError as e:
            raise ValueError(
                f"{path}: not a Q-table artefact (no {e}): rerun the {stage} stage"
            ) from None
        if q.shape != (disc.n_states, n_actions) or not np.all(np.isfinite(q)):
            raise ValueError(
                f"{path}: q has shape {q.shape}, expected ({disc.n_states}, {n_actions})"
            )
        return TableQ(q, disc, float(meta["agent"]["gamma"])), meta

    def save(self, q: TableQ, path: Path, meta: Mapping[str, Any]) -> None:
        """The Q-table as ``q`` in an ``.npz`` with ``meta``."""
        save_npz(path, dict(meta), q=q.table)

    def log_model(self, tracker: Any, out_dir: Path) -> None:
        """Q-tables are logged as artefacts only."""


def _learn(job: TrainJob, disc: Discretiser, rng: np.random.Generator) -> QLearningResult:
    workers = int((job.parallel or {}).get("workers", 0))
    if workers == 0:
        return train_qlearning(job.env, disc, job.config, rng)
    from pipeline.agents.tabular.ray_source import RaySource
    from pipeline.core.parallel import ray_session

    batch, specs = job.env, job.specs
    with ray_session(job.parallel):
        starts = batch.sample_starts(rng, job.config.select_episodes)
        selector = TableSelector(batch, disc, starts, validation_score(job.config))
        pool = RaySource(specs["arena"], specs["robot"], specs["rf"], disc, job.seed, job.parallel)
        try:
            log.info("%d Ray arena workers x %d copies", len(pool.actors), batch.copies)
            ticks = int(job.parallel["round_ticks"])
            return learn(pool, disc, batch.robot.n_actions, job.config, selector, ticks)
        finally:
            pool.close()


AGENT = TabularAgent()
