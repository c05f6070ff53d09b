"""The DQN agent (``agent=dqn``): neural Q-learning on raw observations with TorchRL.

Model file ``q_net.pt`` (train, retrain; read by :func:`pipeline.agents.dqn.model.load_q_net`):
the selected network's state dict and ``meta``: the run's config record, the observation
transform and the network shape (``n_obs``, ``n_actions``, ``hidden``). The extract stage
keeps R' of a skill as pi_M's network in a ``q_net.pt`` of its own (:meth:`DQNAgent.save`).
"""

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pipeline.agents.base import Trained, TrainJob
from pipeline.agents.dqn.checkpoint import check_resume
from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.loop import train_dqn
from pipeline.agents.dqn.model import Q_NET, load_q_net, net_policy, save_q_net
from pipeline.arena.torchrl_env import ObsTransform

#: What a saved network keeps of the meta it was trained under, whatever the file's own meta
#: (the agent it was trained with, too: its reward scale).
NET_KEYS = ("obs_transform", "n_obs", "n_actions", "hidden", "agent")
#: The MLflow model name of a logged network.
MODEL_NAME = "q_net"


class NetQ:
    """A Q-network as a :class:`~pipeline.agents.base.QFunction` (raw observations in)."""

    def __init__(self, net: torch.nn.Module, meta: Mapping[str, Any]):
        trained = DQNConfig.from_dict(meta["agent"])
        self.net, self.meta = net, dict(meta)
        self.transform = ObsTransform.from_dict(meta["obs_transform"])
        self.gamma, self.reward_scale = trained.gamma, trained.loss.reward_scale
        self.act = net_policy(net, self.transform)

    @property
    def table(self) -> None:
        """None: a DQN acts on raw observations."""
        return None

    def values(self, obs: np.ndarray) -> np.ndarray:
        """``Q_theta`` of raw observations (n, 11) -> (n, A), in the units of eq. 1.

        The network learned on ``reward * loss.reward_scale`` (``conf/agent/dqn.yaml``), so
        its outputs are divided by that scale.
        """
        with torch.no_grad():
            out = self.net(torch.from_numpy(self.transform(obs)))
        return out.numpy().astype(np.float64) / self.reward_scale


class DQNAgent:
    """:class:`~pipeline.agents.base.Agent` of the DQN."""

    name = "dqn"
    schema = DQNConfig
    #: MLflow's PyTorch flavour (it imports torch: 1.5-3 s); the network is plain torch.
    model_modules = ("mlflow.pytorch",)

    def config(self, agent: Mapping[str, Any]) -> DQNConfig:
        """``cfg.agent`` validated."""
        return DQNConfig.from_dict(agent)

    def model_file(self, stage: str) -> str:
        """``q_net.pt``."""
        return Q_NET

    def states(self, config: DQNConfig, n_sensors: int) -> None:
        """None: the DQN acts on raw observations."""
        return None

    def meta(self, config: DQNConfig, n_sensors: int) -> dict[str, Any]:
        """Nothing beyond the run's config."""
        return {}

    def check_resume(self, checkpoint_dir: Path, resume: bool) -> None:
        """``resume=true`` needs a checkpoint in ``checkpoint_dir``."""
        check_resume(checkpoint_dir, resume)

    def train(self, job: TrainJob) -> Trained:
        """Train (in this process or with Ray collection workers) and write ``q_net.pt``."""
        cfg, env = job.config, job.env
        result = train_dqn(
            cfg,
            env,
            job.specs,
            job.seed,
            job.checkpoint_dir,
            job.resume,
            job.parallel,
            job.meta,
            job.make_env,
        )
        net_meta = {
            **job.meta,
            "obs_transform": ObsTransform.for_batch(env).to_dict(),
            "n_obs": 2 + env.robot.n_sensors,
            "n_actions": env.robot.n_actions,
            "hidden": list(cfg.network.hidden),
        }
        save_q_net(job.out_dir / job.model_file, result.net, net_meta)
        extra = {
            "train/grad_steps": float(result.grad_steps),
            "train/replay_size": float(result.replay_size),
            "perf/grad_steps_per_s": result.grad_steps / max(result.learn_s, 1e-9),
            "perf/learn_share": result.learn_s / max(result.wall_s, 1e-9),
        }
        q = NetQ(result.net, net_meta)
        return Trained(q, result.history, result.steps, result.selected_step, result.wall_s, extra)

    def load(self, path: Path, stage: str) -> tuple[NetQ, dict[str, Any]]:
        """A ``q_net.pt`` and its meta."""
        net, meta = load_q_net(path.parent)
        if int(meta["n_actions"]) != len(meta["robot"]["actions"]):
            raise ValueError(f"{path}: the network has {meta['n_actions']} actions")
        return NetQ(net, meta), meta

    def save(self, q: NetQ, path: Path, meta: Mapping[str, Any]) -> None:
        """``q``'s network as a ``q_net.pt`` under ``meta`` (with its own :data:`NET_KEYS`)."""
        save_q_net(path, q.net, {**meta, **{k: q.meta[k] for k in NET_KEYS}})

    def log_model(self, tracker: Any, out_dir: Path) -> None:
        """``q_net.pt`` as an MLflow PyTorch model (normalised observations -> Q-values).

        Its input example is the observation "light 2 m straight ahead, nothing in sensor
        range" after the run's observation transform. The network is logged as a plain
        ``torch.nn.Sequential`` of its layers (the same outputs): loading it, and the tracker
        process that logs it, need no TorchRL (whose import takes 1.2-2.8 s, measured).
        """
        if not tracker.enabled or not (out_dir / Q_NET).is_file():
            return
        net, meta = load_q_net(out_dir)
        transform = ObsTransform.from_dict(meta["obs_transform"])
        raw = np.array([[2.0, 0.0] + [transform.sensor_range] * transform.n_sensors])
        name = f"{MODEL_NAME}-{out_dir.name}"  # the run's own name in MLflow's model list
        tracker.log_pytorch_model(torch.nn.Sequential(*net), name, transform(raw))


AGENT = DQNAgent()
