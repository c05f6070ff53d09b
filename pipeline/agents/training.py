"""One training run of an agent in an arena: built from the config, trained, evaluated, written.

:func:`build` validates the config and builds the arena batch and the agent (fails fast);
:func:`train_and_write` trains, evaluates on the fixed evaluation starts and writes the run's
artefacts into ``cfg.out_dir``: the agent's model file, ``metrics.json``,
``learning_curve.csv`` and ``.png``, ``arena.png`` (Fig. 1) and ``trajectories.png``
(Fig. 2). The train stage and the environment search both run it.
"""

import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents import registry
from pipeline.agents.base import Agent, Trained, TrainJob
from pipeline.agents.limits import check_memory, train_needs
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.arena.evaluate import Evaluation, evaluate
from pipeline.arena.figures import arena_figure, learning_curve_figure, trajectories_figure
from pipeline.core.config import container
from pipeline.core.io import save_figure
from pipeline.core.staging import checkpoint_dir
from pipeline.core.timings import save_curve, save_metrics

log = logging.getLogger(__name__)


def build(cfg: DictConfig) -> tuple[ArenaBatch, Agent, Any]:
    """Validate the config and build the arena batch, the agent and its config (fails fast).

    A config that needs more memory than is available is refused before the arena is built,
    and a built-in agent's before its plugin is imported (the DQN's imports torch: seconds).
    """
    name = str(cfg.agent.name)
    schema = registry.schemas().get(name)
    if schema is not None:
        check_memory(train_needs(cfg, schema.from_dict(cfg.agent)))
    agent = registry.get(name)
    config = agent.config(cfg.agent)
    agent.check_resume(checkpoint_dir(cfg.out_dir), bool(cfg.resume))
    if schema is None:
        check_memory(train_needs(cfg, config))
    batch = make_arena_batch(
        container(cfg.arena),
        robot=container(cfg.robot),
        rf=container(cfg.rf),
        num_threads=int(cfg.parallel.ray_threads),
    )
    return batch, agent, config


def eval_starts(batch: ArenaBatch, cfg: DictConfig) -> np.ndarray:
    """The fixed evaluation starts (``eval.seed``, ``eval.episodes``)."""
    return batch.sample_starts(np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes))


def write_figures(out: Path, batch: ArenaBatch, ev: Evaluation, title: str) -> None:
    """Write ``arena.png`` (robot at the first evaluation start) and ``trajectories.png``."""
    pose = ev.trajectories[0][0]
    obs = batch.reset(np.array([0]), pose[None])[0]
    layout, robot = batch.layout, batch.robot
    save_figure(
        out / "arena.png",
        arena_figure(layout, batch.rf.k_min, pose, robot.radius, robot.sensor_angles, obs[2:]),
    )
    rate = ev.success.mean()
    save_figure(
        out / "trajectories.png",
        trajectories_figure(
            layout,
            batch.rf.k_min,
            ev.trajectories,
            ev.success,
            f"{title}: {len(ev.trajectories)} greedy runs "
            f"(success {rate:.0%} of {len(ev.success)})",
        ),
    )


def run_meta(cfg: DictConfig) -> dict[str, Any]:
    """The config a trained artefact belongs to (saved beside it)."""
    return {
        "arena": container(cfg.arena),
        "robot": container(cfg.robot),
        "rf": container(cfg.rf),
        "agent": container(cfg.agent),
        "seed": int(cfg.seed),
    }


def train_job(
    cfg: DictConfig, batch: ArenaBatch, agent: Agent, config: Any, checkpoints: Path | None
) -> TrainJob:
    """The agent's training run on the configured arena, resumable from ``checkpoints``."""
    specs = {key: container(cfg[key]) for key in ("arena", "robot", "rf")}
    return TrainJob(
        config=config,
        env=batch,
        seed=int(cfg.seed),
        out_dir=Path(cfg.out_dir),
        model_file=agent.model_file("train"),
        meta={**run_meta(cfg), **agent.meta(config, batch.robot.n_sensors)},
        specs=specs,
        parallel=container(cfg.parallel),
        resume=bool(cfg.resume),
        checkpoint_dir=checkpoints,
    )


def train_and_write(
    cfg: DictConfig, batch: ArenaBatch, agent: Agent, config: Any, checkpoints: Path | None = None
) -> dict[str, float]:
    """Train, evaluate and write every artefact of one run into ``out_dir``.

    ``checkpoints``: where the agent keeps its resumable state (None: nowhere).
    """
    out = Path(cfg.out_dir)
    name = f"{cfg.arena.name}/{cfg.agent.name}/seed {cfg.seed}"
    states = agent.states(config, batch.robot.n_sensors)
    log.info(
        "training %s: %d steps, K=%d copies, %s",
        name,
        config.total_steps,
        batch.copies,
        f"{states.n_states} states" if states else "raw observations",
    )
    result: Trained = agent.train(train_job(cfg, batch, agent, config, checkpoints))
    t0 = time.perf_counter()
    ev = evaluate(batch, result.q.act, eval_starts(batch, cfg), record=int(cfg.eval.trajectories))
    metrics = {
        **ev.metrics(),
        "train/steps": float(result.steps),
        "train/selected_step": float(result.selected_step),
        "train/wall_s": result.wall_s,
        "eval/wall_s": time.perf_counter() - t0,
        "perf/steps_per_s": result.steps / result.wall_s,
        **result.extra,
    }
    save_curve(out, result.history)
    save_figure(out / "learning_curve.png", learning_curve_figure(result.history, name))
    write_figures(out, batch, ev, name)
    save_metrics(out, metrics)
    log.info(
        "%s: eval/success_rate %.3f, mean steps %.1f, %.0f steps/s -> %s",
        name,
        metrics["eval/success_rate"],
        metrics["eval/mean_steps"],
        metrics["perf/steps_per_s"],
        out,
    )
    return metrics
