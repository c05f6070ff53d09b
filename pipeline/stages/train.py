"""Train one agent in one arena: ``python -m pipeline.stages.train arena=corridor seed=0``.

Writes into ``out_dir`` (default ``runs/train/<arena>/<agent>-seed<seed>``, replaced whole
when the run has finished): the agent's model file (``q_table.npz`` of the tabular agent, with
its discretisation; ``q_net.pt`` of the DQN: see :mod:`pipeline.agents.registry`),
``metrics.json``, ``learning_curve.csv``, ``arena.png`` (Fig. 1) and ``trajectories.png``
(Fig. 2).
"""

import logging

from omegaconf import DictConfig

from pipeline.agents.training import build, train_and_write
from pipeline.core.staging import checkpoint_dir
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.runtime.sweep import write_job_summary

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict[str, float]:
    """One training job: validate everything first, then train inside an MLflow run.

    The run writes into a staging directory that replaces ``out_dir`` when it has finished
    (:func:`~pipeline.runtime.lifecycle.tracked_stage`); checkpoints go to
    :func:`~pipeline.core.staging.checkpoint_dir`, where ``resume=true`` finds them.
    """
    batch, agent, config = build(cfg)  # config, layout and RF errors stop us here
    checkpoints = checkpoint_dir(cfg.out_dir)
    try:
        metrics = tracked_stage(
            lambda c: train_and_write(c, batch, agent, config, checkpoints), "train"
        )(cfg)
    finally:
        batch.close()
    write_job_summary(cfg, metrics)
    return metrics


@stage_main("config")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns ``eval/success_rate`` (for sweeps)."""
    return run_or_exit(run, cfg)["eval/success_rate"]


if __name__ == "__main__":
    cli(main)
