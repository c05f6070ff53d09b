"""Verify Hypothesis 2 on an arena: ``python -m pipeline.stages.verify``.

``python -m pipeline.stages.verify arena=obstacles skill=near_obstacle seed=0`` reads
pi_M (the train stage's model in ``train_dir``), the experience of the extract stage
(``extract_dir``) and pi_M' for each rule (``retrain_dirs``), optionally the pi_M of another
seed (``reference_train_dir``, ``reference_seed``: the noise floor), and writes into
``out_dir``: ``verify.json`` (every ``skill/*`` metric: :mod:`pipeline.skills.h2.unit`),
``verify.md`` (a table) and ``h2.npz`` (the per-start and per-visit arrays).
"""

import logging
from pathlib import Path

from omegaconf import DictConfig

from pipeline.core.config import container
from pipeline.core.io import atomic_path, save_json, save_npz
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.runtime.skill_inputs import arena_batch, load_unit, skill_setup
from pipeline.skills.h2.measures import H2Settings
from pipeline.skills.h2.unit import markdown, unit_metrics

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict[str, float]:
    """Compute, write and return the metrics of one arena x skill."""
    p = skill_setup(cfg)
    settings = H2Settings(**container(cfg.h2))
    policies = load_unit(p, cfg)
    batch = arena_batch(cfg)
    try:
        evaluation = (int(cfg.eval.seed), int(cfg.eval.episodes))
        metrics, arrays = unit_metrics(
            batch, p.skill, p.states, policies, settings, p.config.gamma, evaluation
        )
    finally:
        batch.close()
    out = Path(cfg.out_dir)
    save_npz(out / "h2.npz", {"seed": int(cfg.seed), "arena": cfg.arena.name}, **arrays)
    title = (
        f"Hypothesis 2: {cfg.skill.name} in {cfg.arena.name}, {cfg.agent.name} (seed {cfg.seed})"
    )
    save_json(out / "verify.json", metrics)
    with atomic_path(out / "verify.md") as tmp:
        tmp.write_text(markdown(metrics, title))
    log.info("%s -> %s\n%s", title, out, markdown(metrics, title))
    return metrics


@stage_main("verify")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "verify", "verify.json"), cfg)


if __name__ == "__main__":
    cli(main)
