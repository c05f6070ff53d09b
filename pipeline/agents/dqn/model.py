"""Neural Q-learning (DQN) parts: TorchRL factories and the saved network.

The training loop is :mod:`pipeline.agents.dqn.loop`, the config
:mod:`pipeline.agents.dqn.config`; this module holds what others need without the loop:
:func:`make_qnet` / :func:`make_learner` (TorchRL ``MLP``, ``QValueActor``,
``EGreedyModule``, ``DQNLoss``, ``SoftUpdate``, ``ReplayBuffer(LazyTensorStorage)``), and
the public artefact ``q_net.pt`` with :func:`save_q_net` / :func:`load_dqn_policy`.
"""

import io
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict.nn import TensorDictSequential
from torchrl.data import Categorical, Composite, LazyTensorStorage, ReplayBuffer
from torchrl.modules import MLP, EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss, SoftUpdate

from pipeline.agents.dqn.config import DQNConfig
from pipeline.arena.evaluate import Policy
from pipeline.arena.torchrl_env import ObsTransform
from pipeline.core.io import atomic_path, corrupt

#: The network artefact of a DQN training run (in its ``out_dir``).
Q_NET = "q_net.pt"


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
        frames_per_batch=cfg.collector.ticks_per_batch * env.batch_size[0],
        total_frames=-1,
        postproc=NStep(cfg.gamma, cfg.loss.n_steps) if cfg.loss.n_steps > 1 else None,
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
        eps_init=float(cfg.collector.epsilon_start),
        eps_end=float(cfg.collector.epsilon_end),
        annealing_num_steps=cfg.collector.epsilon_frames,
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
    net = make_qnet(n_obs, n_actions, cfg.network.hidden)
    actor = make_actor(net, n_actions)
    loss = DQNLoss(
        actor,
        loss_function=cfg.loss.loss_function,
        delay_value=True,
        double_dqn=cfg.loss.double_dqn,
    )
    loss.make_value_estimator(gamma=cfg.gamma)
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(cfg.buffer.size), batch_size=cfg.buffer.batch_size
    )
    return Learner(
        net,
        actor,
        make_explorer(actor, cfg, n_actions),
        loss,
        SoftUpdate(loss, tau=cfg.loss.target_tau),
        torch.optim.Adam(loss.parameters(), lr=cfg.optim.lr),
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
    """Write ``q_net.pt`` atomically: the state dict plus ``meta`` (config, obs transform).

    Saved through memory: ``torch.save`` into a file names the zip's root folder after the
    file (here the random temporary name), so the same network would give other bytes and
    DVC another hash.
    """
    buf = io.BytesIO()
    torch.save({"state_dict": net.state_dict(), "meta": dict(meta)}, buf)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())


def load_q_net(train_dir: str | Path) -> tuple[MLP, dict[str, Any]]:
    """The network of a DQN training run and its meta record.

    Torch then runs on the intra-op threads the run trained with (``agent.torch_threads``,
    1 by default) in every stage that loads it: with torch's default of one thread per core,
    a tiny net's forward pass spins when the cores are shared (measured: 6 ms per linear
    layer on this 2-core machine under load, a DQN verify stage 4 min instead of 15 s).

    Raises:
        FileNotFoundError: if ``train_dir`` holds no ``q_net.pt``.

    """
    path = Path(train_dir) / Q_NET
    if not path.is_file():
        raise FileNotFoundError(
            f"artefact {path} not found: train a DQN first (python -m pipeline.stages.train "
            f"agent=dqn out_dir={Path(train_dir)})"
        )
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
        meta = saved["meta"]
        net = make_qnet(int(meta["n_obs"]), int(meta["n_actions"]), tuple(meta["hidden"]))
        net.load_state_dict(saved["state_dict"])
    except Exception as e:  # damaged bytes make torch raise almost anything (IndexError, ...)
        raise corrupt(path, e) from None
    net.eval()
    torch.set_num_threads(int(meta.get("agent", {}).get("torch_threads", 1)))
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


def seed_of(entropy: list[int]) -> int:
    """One 31-bit seed from a list of integers (``numpy.random.SeedSequence``)."""
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] % 2**31)
