"""Neural Q-learning (DQN) parts: the validated config, TorchRL factories, the saved network.

The training loop is :mod:`pipeline.agents.dqn_train`; this module holds what others need
without it: :class:`DQNConfig` (``conf/agent/dqn.yaml``, value ranges checked before any
work), :func:`make_qnet` / :func:`make_learner` (TorchRL ``MLP``, ``QValueActor``,
``EGreedyModule``, ``DQNLoss``, ``SoftUpdate``, ``ReplayBuffer(LazyTensorStorage)``), and
the public artefact ``q_net.pt`` with :func:`save_q_net` / :func:`load_dqn_policy`.
"""

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict.nn import TensorDictSequential
from torchrl.data import Categorical, Composite, LazyTensorStorage, ReplayBuffer
from torchrl.modules import MLP, EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss, SoftUpdate

from pipeline.agents.evaluate import Policy
from pipeline.arena.torchrl_env import ObsTransform
from pipeline.io import atomic_path

#: The network artefact of a DQN training run (in its ``out_dir``).
Q_NET = "q_net.pt"
LOSS_FUNCTIONS = ("l1", "l2", "smooth_l1")


@dataclass(frozen=True)
class DQNConfig:
    """``conf/agent/dqn.yaml``, flattened (``buffer.size`` -> ``buffer_size``) and checked."""

    total_steps: int
    gamma: float
    torch_threads: int
    network_hidden: tuple[int, ...]
    buffer_size: int
    buffer_batch_size: int
    buffer_warmup_frames: int
    loss_double_dqn: bool
    loss_loss_function: str
    loss_reward_scale: float
    loss_target_tau: float
    loss_n_steps: int
    optim_lr: float
    optim_max_grad_norm: float
    collector_ticks_per_batch: int
    collector_frames_per_grad_step: int
    collector_epsilon_start: float
    collector_epsilon_end: float
    collector_epsilon_frames: int
    checkpoint_every_steps: int
    checkpoint_replay: bool
    log_every_steps: int
    progress_every_s: float
    select_every_steps: int
    select_episodes: int

    def __post_init__(self) -> None:
        positive = (
            "total_steps",
            "torch_threads",
            "buffer_size",
            "buffer_batch_size",
            "optim_lr",
            "optim_max_grad_norm",
            "collector_ticks_per_batch",
            "collector_frames_per_grad_step",
            "collector_epsilon_frames",
            "loss_reward_scale",
            "loss_n_steps",
        )
        for name in positive:
            _require(getattr(self, name) > 0, name, "must be > 0", getattr(self, name))
        for name in ("buffer_warmup_frames", "checkpoint_every_steps", "log_every_steps"):
            _require(getattr(self, name) >= 0, name, "must be >= 0", getattr(self, name))
        for name in ("select_every_steps", "select_episodes"):
            _require(getattr(self, name) >= 0, name, "must be >= 0", getattr(self, name))
        _require(0 <= self.gamma < 1, "gamma", "must be in [0, 1)", self.gamma)
        _require(
            0 < self.loss_target_tau <= 1,
            "loss_target_tau",
            "must be in (0, 1]",
            self.loss_target_tau,
        )
        for name in ("collector_epsilon_start", "collector_epsilon_end"):
            _require(0 <= getattr(self, name) <= 1, name, "must be in [0, 1]", getattr(self, name))
        _require(
            self.collector_epsilon_end <= self.collector_epsilon_start,
            "collector_epsilon_end",
            "must be <= agent.collector.epsilon_start",
            self.collector_epsilon_end,
        )
        _require(
            self.loss_loss_function in LOSS_FUNCTIONS,
            "loss_loss_function",
            f"must be one of {', '.join(LOSS_FUNCTIONS)}",
            self.loss_loss_function,
        )
        _require(
            len(self.network_hidden) > 0 and min(self.network_hidden) > 0,
            "network_hidden",
            "must list positive layer widths",
            list(self.network_hidden),
        )

    @classmethod
    def from_dict(cls, agent: Mapping[str, Any]) -> "DQNConfig":
        """Read an agent mapping (its nested blocks); other keys (``name``) are ignored."""
        values: dict[str, Any] = {}
        for f in fields(cls):
            block, _, key = f.name.partition("_")
            node = agent.get(block) if isinstance(agent.get(block), Mapping) else None
            raw = node[key] if node is not None and key in node else agent[f.name]
            values[f.name] = tuple(int(x) for x in raw) if f.name == "network_hidden" else raw
        return cls(**{k: _cast(cls, k, v) for k, v in values.items()})


def _cast(cls: type, name: str, value: Any) -> Any:
    kind = {f.name: f.type for f in fields(cls)}[name]
    return value if kind in (tuple[int, ...], "tuple[int, ...]") else kind(value)


def _require(ok: bool, name: str, what: str, value: Any) -> None:
    if not ok:
        block, _, key = name.partition("_")
        dotted = f"{block}.{key}" if key and block in _BLOCKS else name
        raise ValueError(f"agent.{dotted} {what}, got {value!r}")


_BLOCKS = ("network", "buffer", "loss", "optim", "collector", "checkpoint")


class NStep(torch.nn.Module):
    """TorchRL's ``MultiStep``, then ``("next", "terminated")`` taken at the window's end.

    ``MultiStep`` shifts the next observation up to n steps on (cutting the window at an
    episode end) but leaves the done keys where they were, while ``DQNLoss`` bootstraps
    unless ``("next", "terminated")`` is set: a window that ends on the light would
    bootstrap from the terminal observation. Here ``terminated`` is read at the last step
    of each window, so such a target is the discounted reward alone. ``done`` is left as
    collected (one per finished episode; the learning curve counts episodes with it).
    """

    def __init__(self, gamma: float, n_steps: int):
        super().__init__()
        from torchrl.data.postprocs import MultiStep

        self.multi_step = MultiStep(gamma, n_steps)

    def forward(self, data: Any) -> Any:
        """Post-process one collected batch ``[K, T]``."""
        data = self.multi_step(data)
        steps = data.get("steps_to_next_obs").reshape(data.shape)
        last = torch.arange(data.shape[-1]).expand(data.shape) + steps - 1
        terminated = data.get(("next", "terminated")).reshape(data.shape)
        data.set(("next", "terminated"), terminated.gather(-1, last).unsqueeze(-1))
        return data


def make_collector(env: Any, policy: Any, cfg: DQNConfig) -> Any:
    """A TorchRL ``Collector`` of ``ticks_per_batch x K`` frames per batch, forever.

    With ``loss.n_steps > 1`` an :class:`NStep` post-processor turns each transition into
    an n-step one (discounted reward sum, the observation n steps on, ``steps_to_next_obs``
    for the discount of the bootstrap), cut at episode ends and at the batch's end.
    """
    from torchrl.collectors import Collector

    return Collector(
        env,
        policy,
        frames_per_batch=cfg.collector_ticks_per_batch * env.batch_size[0],
        total_frames=-1,
        postproc=NStep(cfg.gamma, cfg.loss_n_steps) if cfg.loss_n_steps > 1 else None,
        auto_register_policy_transforms=False,
    )


def make_qnet(n_obs: int, n_actions: int, hidden: tuple[int, ...]) -> MLP:
    """The Q-network: ``n_obs -> hidden... -> n_actions`` (ReLU)."""
    return MLP(
        in_features=n_obs,
        out_features=n_actions,
        num_cells=list(hidden),
        activation_class=torch.nn.ReLU,
    )


def make_actor(net: MLP, n_actions: int) -> QValueActor:
    """Greedy ``QValueActor`` over ``observation`` -> ``action`` (categorical)."""
    spec = Composite(action=Categorical(n_actions, dtype=torch.int64))
    return QValueActor(module=net, spec=spec, in_keys=["observation"])


def make_explorer(actor: QValueActor, cfg: DQNConfig, n_actions: int) -> TensorDictSequential:
    """The acting policy: the actor followed by an annealed ``EGreedyModule``."""
    egreedy = EGreedyModule(
        spec=Categorical(n_actions, dtype=torch.int64),
        eps_init=float(cfg.collector_epsilon_start),
        eps_end=float(cfg.collector_epsilon_end),
        annealing_num_steps=cfg.collector_epsilon_frames,
    )
    return TensorDictSequential(actor, egreedy)


@dataclass
class Learner:
    """Everything that learns: net, actor, explorer, loss (with target net), updater, optimiser."""

    net: MLP
    actor: QValueActor
    explorer: TensorDictSequential
    loss: DQNLoss
    target: SoftUpdate
    optim: torch.optim.Adam
    buffer: ReplayBuffer

    @property
    def egreedy(self) -> EGreedyModule:
        """The exploration module (its ``eps`` buffer is the schedule position)."""
        return self.explorer[-1]


def make_learner(n_obs: int, n_actions: int, cfg: DQNConfig) -> Learner:
    """Build the TorchRL learner parts of one run (after ``torch.manual_seed``)."""
    net = make_qnet(n_obs, n_actions, cfg.network_hidden)
    actor = make_actor(net, n_actions)
    loss = DQNLoss(
        actor,
        loss_function=cfg.loss_loss_function,
        delay_value=True,
        double_dqn=cfg.loss_double_dqn,
    )
    loss.make_value_estimator(gamma=cfg.gamma)
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(cfg.buffer_size), batch_size=cfg.buffer_batch_size
    )
    return Learner(
        net,
        actor,
        make_explorer(actor, cfg, n_actions),
        loss,
        SoftUpdate(loss, tau=cfg.loss_target_tau),
        torch.optim.Adam(loss.parameters(), lr=cfg.optim_lr),
        buffer,
    )


def net_policy(net: torch.nn.Module, transform: ObsTransform) -> Policy:
    """Greedy actions of a Q-network for raw observations (n, 11) -> (n,) (ties: lowest)."""

    def policy(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            q = net(torch.from_numpy(transform(obs)))
        return q.argmax(dim=-1).numpy()

    return policy


def save_q_net(path: Path, net: MLP, meta: Mapping[str, Any]) -> None:
    """Write ``q_net.pt`` atomically: the state dict plus ``meta`` (config, obs transform)."""
    with atomic_path(path) as tmp:
        torch.save({"state_dict": net.state_dict(), "meta": dict(meta)}, tmp)


def load_q_net(train_dir: str | Path) -> tuple[MLP, dict[str, Any]]:
    """The network of a DQN training run and its meta record.

    Raises:
        FileNotFoundError: if ``train_dir`` holds no ``q_net.pt``.

    """
    path = Path(train_dir) / Q_NET
    if not path.is_file():
        raise FileNotFoundError(
            f"artefact {path} not found: train a DQN first (python -m pipeline.stages.train "
            f"agent=dqn out_dir={Path(train_dir)})"
        )
    saved = torch.load(path, map_location="cpu", weights_only=True)
    meta = saved["meta"]
    net = make_qnet(int(meta["n_obs"]), int(meta["n_actions"]), tuple(meta["hidden"]))
    net.load_state_dict(saved["state_dict"])
    net.eval()
    return net, meta


def load_dqn(train_dir: str | Path) -> tuple[Policy, dict[str, Any]]:
    """The greedy policy of the DQN trained in ``train_dir`` and the meta of its ``q_net.pt``.

    Any arena's observations can be fed (the transform is the one saved with the net).
    """
    net, meta = load_q_net(train_dir)
    return net_policy(net, ObsTransform.from_dict(meta["obs_transform"])), meta


def load_dqn_policy(train_dir: str | Path) -> Policy:
    """The greedy policy of the DQN trained in ``train_dir``: raw obs (n, 11) -> actions (n,)."""
    return load_dqn(train_dir)[0]
