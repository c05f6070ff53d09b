"""Extract a skill RF from a trained agent: ``python -m pipeline.stages.extract``.

``python -m pipeline.stages.extract arena=obstacles skill=near_obstacle seed=0`` reads the
train stage's model in ``train_dir``, runs epsilon-greedy rollouts of pi_M in the arena
and writes into ``out_dir``:

* ``skill_rf.npz``: the observed exits (``exit_*``: poses, observations, ``s, a, r, s'`` and
  the reward of each rule) and ``starts``, the poses where pi_M was in the skill (starts of
  M'), plus R' as :mod:`pipeline.skills.kept` keeps it (an agent with discrete states:
  ``skill``, ``q_exit``: eq. 3's ``Q_M(s, a)``, ``v``: the ``V_M`` that ``exit_value`` pays
  as ``r + gamma * V_M(s')``, ``exit_value`` and ``exit_count``: its per-``(s, a)`` mean and
  count over the observed exits; the DQN: the frozen network of pi_M as ``q_net.pt``);
* ``experience.npz``: every transition of the rollouts (the model of M is estimated from it);
* ``skill_rf.png`` (the paper's Fig. 3) and ``metrics.json``.
"""

import logging
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from pipeline.core.io import save_figure, save_json, save_npz
from pipeline.runtime.lifecycle import cli, run_or_exit, stage_main, tracked_stage
from pipeline.runtime.skill_inputs import arena_batch, load_pi_m, skill_setup
from pipeline.skills.exits import exit_rewards, exits_of, extract_metrics
from pipeline.skills.experience import behaviour_policy, record_rollouts
from pipeline.skills.figures import skill_rf_figure
from pipeline.skills.kept import freeze
from pipeline.skills.rf import exit_rf

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict[str, float]:
    """Extract the skill RF of ``cfg.skill`` from ``cfg.train_dir``; returns its metrics."""
    p = skill_setup(cfg)
    out = Path(cfg.out_dir)
    meta = p.meta(cfg, train_dir=str(cfg.train_dir))
    pi_m = load_pi_m(p, cfg, cfg.train_dir)
    rf = exit_rf(pi_m, p.skill, p.states, p.n_actions)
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
        policy = behaviour_policy(pi_m.act, p.n_actions, epsilon, rng)
        exp, _ = record_rollouts(batch, p.states, policy, batch.sample_starts(rng, episodes))
        layout, k_min = batch.layout, batch.rf.k_min
    finally:
        batch.close()
    exits = exits_of(exp, rf)
    if not len(exits):
        raise ValueError(f"pi_M never left the skill {p.skill.name} in {episodes} rollouts")
    paid = exit_rewards(exits, rf)
    in_skill = rf.in_skill(exp.obs)
    save_npz(
        out / "skill_rf.npz",
        meta,
        starts=exp.pose[in_skill],
        **freeze(p.agent, pi_m, rf, exits, out, meta),
        **exits.arrays("exit_"),
        **{f"exit_reward_{rule}": value for rule, value in paid.items()},
    )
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


@stage_main("extract")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "extract"), cfg)


if __name__ == "__main__":
    cli(main)
