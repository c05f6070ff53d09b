"""Train one agent in one arena: ``python -m pipeline.stages.train arena=corridor seed=0``.

Writes into ``out_dir``: ``q_table.npz`` (with its discretisation and arena; ``agent=dqn``:
``q_net.pt``, see :mod:`pipeline.agents.dqn_stage`), ``metrics.json``, ``learning_curve.csv``,
``arena.png`` (Fig. 1) and ``trajectories.png`` (Fig. 2).
"""

import logging
import time
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

import pipeline.schema  # noqa: F401  (registers the config schemas)
from pipeline.agents.discretise import Discretiser
from pipeline.agents.evaluate import Evaluation, evaluate
from pipeline.agents.tabular import (
    QLearningConfig,
    Selector,
    TrainResult,
    greedy_policy,
    learn,
    train_qlearning,
)
from pipeline.arena.episodes import ArenaBatch, make_arena_batch
from pipeline.config import container
from pipeline.io import save_csv, save_figure, save_json, save_npz
from pipeline.plots import arena_figure, learning_curve_figure, trajectories_figure
from pipeline.stages import run_or_exit
from pipeline.sweep import write_job_summary
from pipeline.tracking import check_tracking, tracked_run

log = logging.getLogger(__name__)


AGENTS = ("qlearning", "dqn")


def build(cfg: DictConfig) -> tuple[ArenaBatch, Discretiser | None, Any]:
    """Validate the config and build the arena batch and learner settings (fails fast).

    ``agent=qlearning`` gives its discretisation and :class:`QLearningConfig`; ``agent=dqn``
    no discretisation and a :class:`~pipeline.agents.dqn.DQNConfig`.
    """
    if cfg.agent.name not in AGENTS:
        raise ValueError(f"agent {cfg.agent.name!r} is unknown; use agent=qlearning or agent=dqn")
    if cfg.agent.name == "dqn":
        from pipeline.agents.dqn import DQNConfig
        from pipeline.agents.dqn_checkpoint import check_resume

        agent: Any = DQNConfig.from_dict(cfg.agent)
        check_resume(Path(cfg.out_dir), bool(cfg.resume))
    else:
        if cfg.resume:
            raise ValueError("resume=true needs agent=dqn (Q-learning runs do not checkpoint)")
        agent = QLearningConfig.from_dict(cfg.agent)
    batch = make_arena_batch(
        container(cfg.arena),
        robot=container(cfg.robot),
        rf=container(cfg.rf),
        num_threads=int(cfg.parallel.ray_threads),
    )
    if cfg.agent.name == "dqn":
        return batch, None, agent
    disc = Discretiser.from_agent(cfg.agent, batch.robot.n_sensors)
    return batch, disc, agent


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


def train(
    cfg: DictConfig, batch: ArenaBatch, disc: Discretiser, agent: QLearningConfig
) -> TrainResult:
    """Q-learning in this process (``parallel.workers=0``) or fed by Ray arena workers."""
    rng = np.random.default_rng(cfg.seed)
    if cfg.parallel.workers == 0:
        return train_qlearning(batch, disc, agent, rng)
    from pipeline.parallel import RayPool, ray_session

    with ray_session(container(cfg.parallel)):
        selector = Selector(batch, disc, batch.sample_starts(rng, agent.select_episodes))
        pool = RayPool(
            container(cfg.arena),
            container(cfg.robot),
            container(cfg.rf),
            disc,
            int(cfg.seed),
            container(cfg.parallel),
        )
        try:
            log.info("%d Ray arena workers x %d copies", len(pool.actors), batch.copies)
            return learn(
                pool, disc, batch.robot.n_actions, agent, selector, int(cfg.parallel.round_ticks)
            )
        finally:
            pool.close()


def run_meta(cfg: DictConfig) -> dict[str, Any]:
    """The config a trained artefact belongs to (saved beside it)."""
    return {
        "arena": container(cfg.arena),
        "robot": container(cfg.robot),
        "rf": container(cfg.rf),
        "agent": container(cfg.agent),
        "seed": int(cfg.seed),
    }


def train_and_write(
    cfg: DictConfig, batch: ArenaBatch, disc: Discretiser | None, agent: Any
) -> dict[str, float]:
    """Train, evaluate and write every artefact of one run into ``out_dir``."""
    out = Path(cfg.out_dir)
    name = f"{cfg.arena.name}/{cfg.agent.name}/seed {cfg.seed}"
    log.info(
        "training %s: %d steps, K=%d copies, %s",
        name,
        agent.total_steps,
        batch.copies,
        f"{disc.n_states} states" if disc else "neural Q",
    )
    if disc is None:
        from pipeline.agents.dqn_stage import train_dqn_run

        policy, result, extra = train_dqn_run(cfg, batch, agent, run_meta(cfg))
    else:
        result = train(cfg, batch, disc, agent)
        policy, extra = greedy_policy(result.q, disc), {}
        meta = {**run_meta(cfg), "discretisation": disc.to_dict()}
        save_npz(out / "q_table.npz", meta, q=result.q)
    t0 = time.perf_counter()
    ev = evaluate(batch, policy, eval_starts(batch, cfg), record=int(cfg.eval.trajectories))
    metrics = {
        **ev.metrics(),
        "train/steps": float(result.steps),
        "train/selected_step": float(result.selected_step),
        "train/wall_s": result.wall_s,
        "eval/wall_s": time.perf_counter() - t0,
        "perf/steps_per_s": result.steps / result.wall_s,
        **extra,
    }
    save_csv(out / "learning_curve.csv", result.history)
    save_figure(out / "learning_curve.png", learning_curve_figure(result.history, name))
    write_figures(out, batch, ev, name)
    save_json(out / "metrics.json", metrics)
    log.info(
        "%s: eval/success_rate %.3f, mean steps %.1f, %.0f steps/s -> %s",
        name,
        metrics["eval/success_rate"],
        metrics["eval/mean_steps"],
        metrics["perf/steps_per_s"],
        out,
    )
    return metrics


def run(cfg: DictConfig) -> dict[str, float]:
    """One training job: validate everything first, then train inside an MLflow run."""
    batch, disc, agent = build(cfg)  # config, layout and RF errors stop us here
    try:
        check_tracking(cfg.tracking)  # a dead tracking server too, before any work
        with tracked_run(cfg.tracking, cfg) as tracker:
            metrics = train_and_write(cfg, batch, disc, agent)
            tracker.log_outputs(Path(cfg.out_dir))
    finally:
        batch.close()
    write_job_summary(cfg, metrics)
    return metrics


@hydra.main(config_path="../../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns ``eval/success_rate`` (for sweeps)."""
    return run_or_exit(run, cfg)["eval/success_rate"]


if __name__ == "__main__":
    main()
