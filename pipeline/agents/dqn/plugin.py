"""The DQN side of the train stage: train, write ``q_net.pt``, hand back the greedy policy.

``q_net.pt`` (read by :func:`pipeline.agents.dqn.load_dqn_policy`) holds the selected
network's state dict and ``meta``: the arena, robot, RF and agent config of the run, its
seed, the observation transform and the network shape (``n_obs``, ``n_actions``,
``hidden``).
"""

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pipeline.agents.dqn import Q_NET, DQNConfig, net_policy, save_q_net
from pipeline.agents.dqn_train import DQNResult, train_dqn
from pipeline.agents.evaluate import Policy
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.torchrl_env import ObsTransform
from pipeline.config import container


def train_dqn_run(
    cfg: DictConfig,
    batch: ArenaBatch,
    agent: DQNConfig,
    meta: Mapping[str, Any],
    make_batch: Callable[[int], Any] | None = None,
) -> tuple[Policy, DQNResult, dict[str, float]]:
    """Train (``parallel.workers`` Ray workers or none), save ``q_net.pt``; the policy + metrics.

    ``make_batch`` (see :func:`~pipeline.agents.dqn_train.train_dqn`) collects from another
    environment than the configured arena, e.g. the skill MDP M'. A config without
    ``resume`` or ``parallel`` (the retrain stage's) trains from scratch in this process.
    """
    out = Path(cfg.out_dir)
    specs = {key: container(cfg[key]) for key in ("arena", "robot", "rf")}
    result = train_dqn(
        agent,
        batch,
        specs,
        int(cfg.seed),
        out,
        bool(cfg.get("resume", False)),
        container(cfg.parallel) if "parallel" in cfg else None,
        meta,
        make_batch,
    )
    transform = ObsTransform.for_batch(batch)
    net_meta = {
        **meta,
        "obs_transform": transform.to_dict(),
        "n_obs": 2 + batch.robot.n_sensors,
        "n_actions": batch.robot.n_actions,
        "hidden": list(agent.network_hidden),
    }
    save_q_net(out / Q_NET, result.net, net_meta)
    extra = {
        "train/grad_steps": float(result.grad_steps),
        "train/replay_size": float(result.replay_size),
        "perf/grad_steps_per_s": result.grad_steps / max(result.learn_s, 1e-9),
        "perf/learn_share": result.learn_s / max(result.wall_s, 1e-9),
    }
    return net_policy(result.net, transform), result, extra
