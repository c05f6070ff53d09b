"""Learn pi_M' on the skill MDP M': ``python -m pipeline.stages.retrain``.

``python -m pipeline.stages.retrain arena=obstacles skill=near_obstacle rule=exit_value``
reads ``extract_dir/skill_rf.npz`` (``agent=dqn``: and the frozen ``q_net.pt``), wraps the
arena in a :class:`~pipeline.skills.env.SkillEnv` (episodes start where pi_M was in the
skill and end on leaving it, paid by ``rule``) and runs the same learner from scratch:
tabular Q-learning, or a fresh DQN collecting from M' through the TorchRL env. Writes into
``out_dir``: ``q_skill.npz`` (Q_M', with its discretisation, skill and rule; ``agent=dqn``:
``q_net.pt``), ``learning_curve.csv`` and ``metrics.json``.
"""

import logging
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

import pipeline.schema  # noqa: F401  (registers the config schemas of the groups)
from pipeline.agents.evaluate import Policy, evaluate
from pipeline.agents.tabular import greedy_policy, train_qlearning
from pipeline.io import save_csv, save_json, save_npz
from pipeline.mdp import RULES
from pipeline.skills.artefacts import (
    Parts,
    PolicyM,
    arena_batch,
    load_checked,
    load_net,
    net_pi_m,
    parts,
    tabular_pi_m,
)
from pipeline.skills.env import SkillEnv
from pipeline.skills.rf import SkillRF
from pipeline.stages import run_or_exit, tracked_stage

log = logging.getLogger(__name__)

#: The arrays of ``skill_rf.npz`` that a tabular M' is built from (a DQN's: ``starts``).
SKILL_RF_ARRAYS = ("skill", "q_exit", "v", "starts")


def load_skill_rf(
    p: Parts, cfg: DictConfig, expected: dict[str, Any]
) -> tuple[PolicyM, np.ndarray]:
    """R' (as pi_M with its exit rewards) and the start poses of M', checked against the config.

    Tabular: R' from ``extract_dir/skill_rf.npz``; DQN: the frozen network
    ``extract_dir/q_net.pt``. The start poses come from ``skill_rf.npz`` in both cases.
    """
    path = Path(cfg.extract_dir) / "skill_rf.npz"
    _, data = load_checked(path, expected, ("starts",) if p.neural else SKILL_RF_ARRAYS)
    if p.neural:
        return net_pi_m(*load_net(cfg.extract_dir, expected, p, "extract"), p), data["starts"]
    skill = data["skill"].astype(bool)
    if not np.array_equal(skill, p.skill_mask):
        raise ValueError(f"{path}: its skill states differ from those of the configured skill")
    rf = SkillRF(skill, data["q_exit"], data["v"], p.agent.gamma)
    return tabular_pi_m(rf.q_exit, p, rf), data["starts"]


def learn_on_skill(
    cfg: DictConfig, p: Parts, env: SkillEnv, meta: dict[str, Any]
) -> tuple[Policy, Any]:
    """Train the configured agent from scratch on M' (``env``); its greedy policy + result.

    Tabular: ``q_skill.npz``; DQN: ``q_net.pt`` (its collection env is a second M' of its own).
    """
    out, seed = Path(cfg.out_dir), int(cfg.seed)
    if not p.neural:
        result = train_qlearning(env, p.disc, p.agent, np.random.default_rng(seed))
        save_npz(out / "q_skill.npz", meta, q=result.q)
        return greedy_policy(result.q, p.disc), result
    from pipeline.agents.dqn_stage import train_dqn_run

    def skill_env(num_threads: int) -> SkillEnv:
        return SkillEnv(arena_batch(cfg, num_threads), env.exits, env.rule, env.starts)

    policy, result, _ = train_dqn_run(cfg, env, p.agent, meta, make_batch=skill_env)
    return policy, result


def run(cfg: DictConfig) -> dict[str, float]:
    """Train the configured agent on M' for ``cfg.rule``; returns its metrics."""
    p = parts(cfg)
    rule = str(cfg.rule)
    if rule not in RULES:
        raise ValueError(f"rule must be one of {', '.join(RULES)}, got {rule!r}")
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, rule=rule, extract_dir=str(cfg.extract_dir))
    pi_m, pool = load_skill_rf(p, cfg, meta)
    name = f"{cfg.arena.name}/{cfg.agent.name}/{p.skill.name}/{rule}/seed {cfg.seed}"
    log.info("retraining %s on M': %d steps, %d start poses", name, p.agent.total_steps, len(pool))
    batch = arena_batch(cfg)
    try:
        env = SkillEnv(batch, pi_m.exits, rule, pool)
        policy, result = learn_on_skill(cfg, p, env, meta)
        starts = env.sample_starts(np.random.default_rng(cfg.eval.seed), int(cfg.eval.episodes))
        learned = evaluate(env, policy, starts, record=0)
        original = evaluate(env, pi_m.greedy, starts, record=0)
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
