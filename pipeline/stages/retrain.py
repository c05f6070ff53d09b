"""Learn pi_M' on the skill MDP M': ``python -m pipeline.stages.retrain``.

``python -m pipeline.stages.retrain arena=obstacles skill=near_obstacle rule=exit_value``
reads ``extract_dir/skill_rf.npz``, wraps the arena in a
:class:`~pipeline.skills.env.SkillEnv` (episodes start where pi_M was in the skill and end
on leaving it, paid by ``rule``) and runs the same tabular Q-learning from scratch. Writes
into ``out_dir``: ``q_skill.npz`` (Q_M', with its discretisation, skill and rule),
``learning_curve.csv`` and ``metrics.json``.
"""

import logging
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

import pipeline.schema  # noqa: F401  (registers the config schemas of the groups)
from pipeline.agents.evaluate import evaluate
from pipeline.agents.tabular import greedy_policy, train_qlearning
from pipeline.io import save_csv, save_json, save_npz
from pipeline.mdp import RULES
from pipeline.skills.artefacts import arena_batch, load_checked, parts
from pipeline.skills.env import SkillEnv
from pipeline.skills.rf import SkillRF
from pipeline.stages import run_or_exit, tracked_stage

log = logging.getLogger(__name__)

#: The arrays of ``skill_rf.npz`` that M' is built from.
SKILL_RF_ARRAYS = ("skill", "q_exit", "v", "starts")


def load_skill_rf(
    path: Path, expected: dict[str, Any], skill_mask: np.ndarray, gamma: float
) -> tuple[SkillRF, np.ndarray]:
    """R' and the start poses of M' from ``skill_rf.npz``, checked against the config."""
    _, data = load_checked(path, expected, SKILL_RF_ARRAYS)
    skill = data["skill"].astype(bool)
    if not np.array_equal(skill, skill_mask):
        raise ValueError(f"{path}: its skill states differ from those of the configured skill")
    return SkillRF(skill, data["q_exit"], data["v"], gamma), data["starts"]


def run(cfg: DictConfig) -> dict[str, float]:
    """Train Q-learning on M' for ``cfg.rule``; returns its metrics."""
    p = parts(cfg)
    rule = str(cfg.rule)
    if rule not in RULES:
        raise ValueError(f"rule must be one of {', '.join(RULES)}, got {rule!r}")
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, rule=rule, extract_dir=str(cfg.extract_dir))
    rf, pool = load_skill_rf(
        Path(cfg.extract_dir) / "skill_rf.npz", meta, p.skill_mask, p.agent.gamma
    )
    name = f"{cfg.arena.name}/{p.skill.name}/{rule}/seed {cfg.seed}"
    log.info("retraining %s on M': %d steps, %d start poses", name, p.agent.total_steps, len(pool))
    batch = arena_batch(cfg)
    try:
        env = SkillEnv(batch, p.disc, rf, rule, pool)
        result = train_qlearning(env, p.disc, p.agent, np.random.default_rng(cfg.seed))
        starts = env.sample_starts(np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes))
        learned = evaluate(env, greedy_policy(result.q, p.disc), starts, record=0)
        original = evaluate(env, greedy_policy(rf.q_exit, p.disc), starts, record=0)
    finally:
        batch.close()
    metrics = {
        "retrain/steps": float(result.steps),
        "retrain/wall_s": result.wall_s,
        "retrain/start_poses": float(len(env.starts)),
        "retrain/mean_return": float(learned.returns.mean()),
        "retrain/mean_steps": float(learned.steps.mean()),
        "retrain/pi_m_mean_return": float(original.returns.mean()),
        "perf/steps_per_s": result.steps / max(result.wall_s, 1e-9),
    }
    save_npz(out / "q_skill.npz", meta, q=result.q)
    save_csv(out / "learning_curve.csv", result.history)
    save_json(out / "metrics.json", metrics)
    log.info(
        "%s: greedy return in M' %.2f (pi_M there: %.2f), %.0f steps/s -> %s",
        name,
        metrics["retrain/mean_return"],
        metrics["retrain/pi_m_mean_return"],
        metrics["perf/steps_per_s"],
        out,
    )
    return metrics


@hydra.main(config_path="../../conf", config_name="retrain", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "retrain"), cfg)


if __name__ == "__main__":
    main()
