"""Extract a skill RF from a trained agent: ``python -m pipeline.stages.extract``.

``python -m pipeline.stages.extract arena=obstacles skill=near_obstacle seed=0`` reads
``train_dir/q_table.npz`` (``agent=dqn``: ``train_dir/q_net.pt``), runs epsilon-greedy
rollouts of pi_M in the arena and writes into ``out_dir``:

* ``skill_rf.npz``: the observed exits (``exit_*``: poses, observations, ``s, a, r, s'`` and
  the reward of each rule) and ``starts``, the poses where pi_M was in the skill (starts of
  M'); tabular: R' of M' for both rules (``q_exit``: eq. 3's ``Q_M(s, a)``; ``v``: the
  ``V_M`` that ``exit_value`` pays as ``r + gamma * V_M(s')``; ``exit_value`` and
  ``exit_count``: its per-``(s, a)`` mean and count over the observed exits) and the skill
  mask;
* ``q_net.pt`` (``agent=dqn`` only): R' is the frozen network of pi_M
  (:class:`~pipeline.skills.neural.NetSkillRF`), saved with this stage's meta;
* ``experience.npz``: every transition of the rollouts (the model of M is estimated from it);
* ``skill_rf.png`` (the paper's Fig. 3) and ``metrics.json``.
"""

import logging
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

import pipeline.schema  # noqa: F401  (registers the config schemas of the groups)
from pipeline.io import save_figure, save_json, save_npz
from pipeline.mdp import RULES
from pipeline.skills.artefacts import (
    arena_batch,
    load_net,
    load_pi_m,
    net_pi_m,
    parts,
    without_skill,
)
from pipeline.skills.experience import Experience, behaviour_policy, record_rollouts
from pipeline.skills.figures import skill_rf_figure
from pipeline.skills.rf import ExitRF, SkillRF
from pipeline.stages import run_or_exit, tracked_stage

log = logging.getLogger(__name__)


def exits_of(exp: Experience, rf: ExitRF) -> Experience:
    """The transitions of ``exp`` that leave the skill (final transitions of M')."""
    leaves = exp.terminated | ~rf.in_skill(exp.obs_next)
    return exp.select(rf.in_skill(exp.obs) & leaves)


def exit_rewards(exits: Experience, rf: ExitRF) -> dict[str, np.ndarray]:
    """Rule -> the reward R' pays on each exit."""
    return {
        rule: rf.reward(rule, exits.obs, exits.a, exits.r, exits.obs_next, exits.terminated)
        for rule in RULES
    }


def extract_metrics(
    exp: Experience, exits: Experience, paid: dict[str, np.ndarray], in_skill: np.ndarray
) -> dict[str, float]:
    """``extract/*`` and ``skill/*`` figures of the rollouts and the extracted RF.

    ``in_skill`` marks the transitions of ``exp`` taken in the skill; the counts of distinct
    skill states and exit pairs exist for a tabular experience only.
    """
    episodes = int(np.sum(exp.terminated | exp.truncated))
    metrics = {
        "extract/steps": float(len(exp)),
        "extract/episodes": float(episodes),
        "extract/success_rate": float(exp.reached.sum() / max(episodes, 1)),
        "skill/visit_fraction": float(in_skill.mean()) if len(exp) else 0.0,
        "skill/exits": float(len(exits)),
        "skill/terminal_exits": float(exits.terminated.sum()),
    }
    if len(exp) and np.all(exp.s >= 0):
        metrics["skill/states_visited"] = float(len(np.unique(exp.s[in_skill])))
        pairs = np.unique(np.column_stack([exits.s, exits.a]), axis=0)
        metrics["skill/exit_pairs"] = float(len(pairs))
    for rule, value in paid.items():
        metrics[f"skill/{rule}/exit_reward_mean"] = float(value.mean()) if len(value) else 0.0
    if len(exits):
        gap = np.abs(paid["paper"] - paid["exit_value"])
        metrics["skill/paper_vs_exit_value_mean_abs"] = float(gap.mean())
    return metrics


def tabular_rf_arrays(rf: SkillRF, exits: Experience) -> dict[str, np.ndarray]:
    """The tabular R' as ``skill_rf.npz`` keeps it, with the per-``(s, a)`` exit_value mean."""
    mean, count = rf.exit_table(
        "exit_value", exits.s, exits.a, exits.r, exits.s_next, exits.terminated
    )
    return {
        "skill": rf.skill,
        "q_exit": rf.q_exit,
        "v": rf.v,
        "exit_value": mean,
        "exit_count": count,
    }


#: What the frozen network of R' keeps of its train stage's meta (the agent it was trained
#: with, too: its reward scale).
NET_KEYS = ("obs_transform", "n_obs", "n_actions", "hidden", "agent")


def save_frozen_net(out: Path, net: Any, net_meta: dict[str, Any], meta: dict[str, Any]) -> None:
    """R' of a DQN: its network as ``out/q_net.pt``, under this stage's meta."""
    from pipeline.agents.dqn import Q_NET, save_q_net

    save_q_net(out / Q_NET, net, {**meta, **{k: net_meta[k] for k in NET_KEYS}})


def run(cfg: DictConfig) -> dict[str, float]:
    """Extract the skill RF of ``cfg.skill`` from ``cfg.train_dir``; returns its metrics."""
    p = parts(cfg)
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, train_dir=str(cfg.train_dir))
    if p.neural:
        net, net_meta = load_net(cfg.train_dir, without_skill(meta), p, "train")
        pi_m = net_pi_m(net, net_meta, p)
    else:
        pi_m = load_pi_m(p, cfg, cfg.train_dir)
    epsilon, episodes = float(cfg.rollout.epsilon), int(cfg.rollout.episodes)
    if not 0 <= epsilon <= 1 or episodes < 1:
        raise ValueError("rollout.epsilon must be in [0, 1] and rollout.episodes >= 1")
    rng = np.random.default_rng(cfg.seed)
    batch = arena_batch(cfg)
    log.info(
        "extract %s/%s/%s: %d rollouts of pi_M (epsilon %.2f)",
        batch.layout.name,
        cfg.agent.name,
        p.skill.name,
        episodes,
        epsilon,
    )
    try:
        policy = behaviour_policy(pi_m.greedy, p.n_actions, epsilon, rng)
        exp, _ = record_rollouts(batch, p.disc, policy, batch.sample_starts(rng, episodes))
        layout, k_min = batch.layout, batch.rf.k_min
    finally:
        batch.close()
    exits = exits_of(exp, pi_m.exits)
    if not len(exits):
        raise ValueError(f"pi_M never left the skill {p.skill.name} in {episodes} rollouts")
    paid = exit_rewards(exits, pi_m.exits)
    in_skill = pi_m.exits.in_skill(exp.obs)
    save_npz(
        out / "skill_rf.npz",
        meta,
        starts=exp.pose[in_skill],
        **({} if p.neural else tabular_rf_arrays(pi_m.exits.rf, exits)),
        **exits.arrays("exit_"),
        **{f"exit_reward_{rule}": value for rule, value in paid.items()},
    )
    if p.neural:
        save_frozen_net(out, net, net_meta, meta)
    save_npz(out / "experience.npz", meta, **exp.arrays())
    title = f"skill RF of {p.skill.name} in {layout.name} ({cfg.agent.name})"
    fig = skill_rf_figure(
        layout, k_min, exits.pose_next[:, :2], paid, title, int(cfg.figure.max_dots), int(cfg.seed)
    )
    save_figure(out / "skill_rf.png", fig)
    metrics = extract_metrics(exp, exits, paid, in_skill)
    save_json(out / "metrics.json", metrics)
    log.info(
        "%s: %d steps, %.0f%% in the skill, %d exits -> %s",
        title,
        len(exp),
        100 * metrics["skill/visit_fraction"],
        len(exits),
        out,
    )
    return metrics


@hydra.main(config_path="../../conf", config_name="extract", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "extract"), cfg)


if __name__ == "__main__":
    main()
