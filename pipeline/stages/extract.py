"""Extract a skill RF from a trained Q-table: ``python -m pipeline.stages.extract``.

``python -m pipeline.stages.extract arena=obstacles skill=near_obstacle seed=0`` reads
``train_dir/q_table.npz``, runs epsilon-greedy rollouts of pi_M in the arena and writes into
``out_dir``:

* ``skill_rf.npz``: R' of M' for both rules (``q_exit``: eq. 3's ``Q_M(s, a)``; ``v``: the
  ``V_M`` that ``exit_value`` pays as ``r + gamma * V_M(s')``; ``exit_value`` and
  ``exit_count``: its per-``(s, a)`` mean and count over the observed exits), the skill
  mask, the observed exits (``exit_*``: poses, ``s, a, r, s'`` and the reward of each rule)
  and ``starts``, the poses where pi_M was in the skill (starts of M');
* ``experience.npz``: every transition of the rollouts (the model of M is estimated from it);
* ``skill_rf.png`` (the paper's Fig. 3) and ``metrics.json``.
"""

import logging
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig

import pipeline.schema  # noqa: F401  (registers the config schemas of the groups)
from pipeline.io import save_figure, save_json, save_npz
from pipeline.mdp import RULES
from pipeline.skills.artefacts import arena_batch, load_q, parts, without_skill
from pipeline.skills.experience import Experience, behaviour_policy, record_rollouts
from pipeline.skills.figures import skill_rf_figure
from pipeline.skills.rf import SkillRF
from pipeline.stages import run_or_exit, tracked_stage

log = logging.getLogger(__name__)


def exits_of(exp: Experience, rf: SkillRF) -> Experience:
    """The transitions of ``exp`` that leave the skill (final transitions of M')."""
    return exp.select(rf.skill[exp.s] & rf.leaves(exp.s_next, exp.terminated))


def exit_rewards(exits: Experience, rf: SkillRF) -> dict[str, np.ndarray]:
    """Rule -> the reward R' pays on each exit."""
    return {
        rule: rf.reward(rule, exits.s, exits.a, exits.r, exits.s_next, exits.terminated)
        for rule in RULES
    }


def extract_metrics(exp: Experience, exits: Experience, rf: SkillRF) -> dict[str, float]:
    """``extract/*`` and ``skill/*`` figures of the rollouts and the extracted RF."""
    in_skill = rf.skill[exp.s]
    paid = exit_rewards(exits, rf)
    episodes = int(np.sum(exp.terminated | exp.truncated))
    metrics = {
        "extract/steps": float(len(exp)),
        "extract/episodes": float(episodes),
        "extract/success_rate": float(exp.reached.sum() / max(episodes, 1)),
        "skill/visit_fraction": float(in_skill.mean()) if len(exp) else 0.0,
        "skill/states_visited": float(len(np.unique(exp.s[in_skill]))),
        "skill/exits": float(len(exits)),
        "skill/exit_pairs": float(len(np.unique(exits.s * rf.n_actions + exits.a))),
        "skill/terminal_exits": float(exits.terminated.sum()),
    }
    for rule, value in paid.items():
        metrics[f"skill/{rule}/exit_reward_mean"] = float(value.mean()) if len(value) else 0.0
    if len(exits):
        gap = np.abs(paid["paper"] - paid["exit_value"])
        metrics["skill/paper_vs_exit_value_mean_abs"] = float(gap.mean())
    return metrics


def run(cfg: DictConfig) -> dict[str, float]:
    """Extract the skill RF of ``cfg.skill`` from ``cfg.train_dir``; returns its metrics."""
    p = parts(cfg)
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, train_dir=str(cfg.train_dir))
    _, q = load_q(
        Path(cfg.train_dir) / "q_table.npz", without_skill(meta), p.disc.n_states, p.n_actions
    )
    epsilon, episodes = float(cfg.rollout.epsilon), int(cfg.rollout.episodes)
    if not 0 <= epsilon <= 1 or episodes < 1:
        raise ValueError("rollout.epsilon must be in [0, 1] and rollout.episodes >= 1")
    rf = SkillRF.from_q(q, p.skill_mask, p.agent.gamma)
    rng = np.random.default_rng(cfg.seed)
    batch = arena_batch(cfg)
    log.info(
        "extract %s/%s: %d rollouts of pi_M (epsilon %.2f)",
        batch.layout.name,
        p.skill.name,
        episodes,
        epsilon,
    )
    try:
        policy = behaviour_policy(q, p.disc, epsilon, rng)
        exp, _ = record_rollouts(batch, p.disc, policy, batch.sample_starts(rng, episodes))
        layout, k_min = batch.layout, batch.rf.k_min
    finally:
        batch.close()
    exits = exits_of(exp, rf)
    if not len(exits):
        raise ValueError(f"pi_M never left the skill {p.skill.name} in {episodes} rollouts")
    paid = exit_rewards(exits, rf)
    mean_exit_value, count = rf.exit_table(
        "exit_value", exits.s, exits.a, exits.r, exits.s_next, exits.terminated
    )
    save_npz(
        out / "skill_rf.npz",
        meta,
        skill=rf.skill,
        q_exit=rf.q_exit,
        v=rf.v,
        exit_value=mean_exit_value,
        exit_count=count,
        starts=exp.pose[rf.skill[exp.s]],
        **exits.arrays("exit_"),
        **{f"exit_reward_{rule}": value for rule, value in paid.items()},
    )
    save_npz(out / "experience.npz", meta, **exp.arrays())
    title = f"skill RF of {p.skill.name} in {layout.name}"
    fig = skill_rf_figure(
        layout, k_min, exits.pose_next[:, :2], paid, title, int(cfg.figure.max_dots), int(cfg.seed)
    )
    save_figure(out / "skill_rf.png", fig)
    metrics = extract_metrics(exp, exits, rf)
    save_json(out / "metrics.json", metrics)
    log.info(
        "%s: %d steps, %.0f%% in the skill, %d exits over %d (s, a) -> %s",
        title,
        len(exp),
        100 * metrics["skill/visit_fraction"],
        len(exits),
        int(metrics["skill/exit_pairs"]),
        out,
    )
    return metrics


@hydra.main(config_path="../../conf", config_name="extract", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "extract"), cfg)


if __name__ == "__main__":
    main()
