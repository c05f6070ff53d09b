"""One candidate of the optimal-environment search: ``python -m pipeline.stages.design``.

A job takes a layout of an arena family (``family=obstacles``, its parameters as
``layout.<name>=...``, missing ones at the family's defaults, and ``layout_seed``), trains
the agent in it at a fixed budget (``agent.total_steps``) and scores the trained greedy
policy on a held-out suite (``suite=heldout``): that suite score is the job's objective,
returned by the Hydra main so that the Optuna sweeper (``-m``,
``conf/hydra/sweeper/design.yaml``) can maximise it. A parameter out of its range, or a
layout the family refuses (no collision-free path, more cylinders than sites), is refused
in one line before any training; in a search, such a layout instead scores
:data:`~pipeline.design.candidate.UNUSABLE` (0), so that the sampler learns to avoid it.

Writes into ``out_dir`` what a train run writes (the model, ``arena.png``,
``learning_curve.csv``, ...), the layout as a ``conf/arena`` file ``<layout name>.yaml``,
and ``metrics.json`` with the train metrics plus ``design/objective``,
``suite/success_rate`` and the layout's parameters (``layout/<name>``). One MLflow run per
job (stage ``design``), the jobs of a search under one parent run.
"""

import logging

from omegaconf import DictConfig

from pipeline.arena.layout import LayoutError
from pipeline.core.config import container
from pipeline.design.candidate import UNUSABLE, candidate, design_job, with_arena
from pipeline.design.family import arena_spec
from pipeline.design.suite import build_suite
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.runtime.sweep import in_multirun

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> float:
    """Refuse a bad candidate, build the suite, then train and score inside an MLflow run."""
    try:
        layout, params = candidate(cfg)  # out of range or unusable: one line, nothing run
    except LayoutError as e:
        if not in_multirun():
            raise
        log.warning("%s: scored %s, an unusable layout teaches nothing", e, UNUSABLE)
        return UNUSABLE  # a search learns to avoid it (a failed trial would teach TPE nothing)
    suite = build_suite(container(cfg.suite), container(cfg.robot), container(cfg.rf))
    job = with_arena(cfg, arena_spec(layout, int(cfg.copies)))
    return tracked_stage(lambda c: design_job(c, layout, params, suite), "design")(job)


@stage_main("design")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns the objective (the suite success rate) for the sweeper."""
    return run_or_exit(run, cfg)


if __name__ == "__main__":
    cli(main)
