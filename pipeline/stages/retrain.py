"""Learn pi_M' on the skill MDP M': ``python -m pipeline.stages.retrain``.

``python -m pipeline.stages.retrain arena=obstacles skill=near_obstacle rule=exit_value``
reads R' as the extract stage kept it (``extract_dir/skill_rf.npz``, and for the DQN the
frozen ``q_net.pt``), wraps the arena in a :class:`~pipeline.skills.env.SkillEnv` (episodes
start where pi_M was in the skill and end on leaving it, paid by ``rule``) and runs the same
learner from scratch on it (a DQN collects from a second M' of its own). Writes into
``out_dir``: the agent's retrain model (``q_skill.npz`` of the tabular agent, ``q_net.pt``
of the DQN; with the skill and rule in its meta), ``learning_curve.csv`` and
``metrics.json``.
"""

import logging
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from pipeline.agents.base import Trained, TrainJob
from pipeline.arena.evaluate import evaluate
from pipeline.core.config import container
from pipeline.core.io import save_npz
from pipeline.core.timings import save_curve, save_metrics
from pipeline.mdp.rules import ExitRule
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.runtime.skill_inputs import (
    SkillSetup,
    arena_batch,
    check_rule,
    load_skill_rf,
    rule_exits,
    skill_setup,
)
from pipeline.skills.env import SkillEnv

log = logging.getLogger(__name__)


def learn_on_skill(
    cfg: DictConfig, p: SkillSetup, env: SkillEnv, rule: ExitRule, meta: dict[str, Any]
) -> Trained:
    """Train the configured agent from scratch on M' (``env``); writes its retrain model."""

    def another_skill_env(num_threads: int) -> SkillEnv:
        return SkillEnv(arena_batch(cfg, num_threads), env.exits, rule, env.starts)

    job = TrainJob(
        config=p.config,
        env=env,
        seed=int(cfg.seed),
        out_dir=Path(cfg.out_dir),
        model_file=p.agent.model_file("retrain"),
        meta=meta,
        specs={key: container(cfg[key]) for key in ("arena", "robot", "rf")},
        make_env=another_skill_env,
    )
    return p.agent.train(job)


def run(cfg: DictConfig) -> dict[str, float]:
    """Train the configured agent on M' for ``cfg.rule``; returns its metrics."""
    p = skill_setup(cfg)
    name_of_rule = str(cfg.rule)
    check_rule(name_of_rule)
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, rule=name_of_rule, extract_dir=str(cfg.extract_dir))
    pi_m, exits, pool = load_skill_rf(p, cfg.extract_dir, meta)
    name = f"{cfg.arena.name}/{cfg.agent.name}/{p.skill.name}/{name_of_rule}/seed {cfg.seed}"
    log.info("retraining %s on M': %d steps, %d start poses", name, p.config.total_steps, len(pool))
    batch = arena_batch(cfg)
    try:
        exits, rule, table = rule_exits(cfg, p, batch, pi_m, exits)
        if table is not None:  # a table rule's R', measured now
            save_npz(
                out / "exit_table.npz", {**meta, "cells": table.cells.to_dict()}, **table.arrays()
            )
        env = SkillEnv(batch, exits, rule, pool)
        result = learn_on_skill(cfg, p, env, rule, meta)
        starts = env.sample_starts(np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes))
        learned = evaluate(env, result.q.act, starts, record=0)
        original = evaluate(env, pi_m.act, starts, record=0)
    finally:
        batch.close()
    metrics = {
        "retrain/steps": float(result.steps),
        "retrain/selected_step": float(result.selected_step),
        "retrain/wall_s": result.wall_s,
        "retrain/start_poses": float(len(env.starts)),
        "retrain/mean_return": float(learned.returns.mean()),
        "retrain/mean_steps": float(learned.steps.mean()),
        "retrain/pi_m_mean_return": float(original.returns.mean()),
        "perf/steps_per_s": result.steps / max(result.wall_s, 1e-9),
    }
    save_curve(out, result.history)
    save_metrics(out, metrics)
    log.info(
        "%s: greedy return in M' %.2f (pi_M there: %.2f), %.0f steps/s -> %s",
        name,
        metrics["retrain/mean_return"],
        metrics["retrain/pi_m_mean_return"],
        metrics["perf/steps_per_s"],
        out,
    )
    return metrics


@stage_main("retrain")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "retrain"), cfg)


if __name__ == "__main__":
    cli(main)
