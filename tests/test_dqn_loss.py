"""The DQN's loss (pipeline/agents/dqn/loss.py) is TorchRL's DQNLoss, bit for bit."""

import dataclasses

import pytest
import torch
from tensordict import TensorDict

from pipeline.agents.dqn.config import DQNConfig
from pipeline.agents.dqn.loop import grad_step
from pipeline.agents.dqn.loss import dqn_loss
from pipeline.agents.dqn.model import make_learner
from pipeline.core.config import load_group

CASES = [  # (double_dqn, loss_function, n_steps)
    (True, "smooth_l1", 3),  # the default
    (False, "smooth_l1", 3),
    (True, "l2", 1),
    (False, "l1", 1),
]


def config(double_dqn: bool, loss_function: str, n_steps: int) -> DQNConfig:
    cfg = DQNConfig.from_dict(load_group("agent", "dqn"))
    loss = dataclasses.replace(
        cfg.loss, double_dqn=double_dqn, loss_function=loss_function, n_steps=n_steps
    )
    return dataclasses.replace(cfg, loss=loss)


def learner(cfg: DQNConfig, n: int = 4000):
    """A learner (seeded as a run is) whose replay buffer holds ``n`` random transitions."""
    torch.manual_seed(0)
    parts = make_learner(11, 3, cfg)
    g = torch.Generator().manual_seed(1)
    data = {
        "observation": torch.randn(n, 11, generator=g),
        "action": torch.randint(0, 3, (n,), generator=g),
        ("next", "observation"): torch.randn(n, 11, generator=g),
        ("next", "reward"): torch.randn(n, 1, generator=g) * 50,
        ("next", "done"): torch.rand(n, 1, generator=g) < 0.05,
        ("next", "terminated"): torch.rand(n, 1, generator=g) < 0.05,
    }
    if cfg.loss.n_steps > 1:
        data["steps_to_next_obs"] = torch.randint(1, cfg.loss.n_steps + 1, (n, 1), generator=g)
    parts.buffer.extend(TensorDict(data, batch_size=[n]))
    return parts


def torchrl_grad_step(parts, cfg: DQNConfig) -> float:
    """grad_step with TorchRL's DQNLoss computing the loss, as it did before."""
    return grad_step(parts, cfg, loss_of=lambda sample: parts.loss(sample)["loss"])


@pytest.mark.parametrize("case", CASES)
def test_the_loss_and_its_gradients_are_dqnloss_exactly(case):
    cfg = config(*case)
    parts = learner(cfg)
    for _ in range(3):
        torchrl_grad_step(parts, cfg)  # target and online networks apart
    sample = parts.buffer.sample()
    ours = dqn_loss(parts.net, parts.loss, sample, cfg.loss.double_dqn, cfg.loss.loss_function)
    parts.optim.zero_grad()
    ours.backward()
    ours_grads = [p.grad.clone() for p in parts.net.parameters()]
    parts.optim.zero_grad()
    theirs = parts.loss(sample)["loss"]
    theirs.backward()
    assert torch.equal(ours, theirs)
    assert all(
        torch.equal(a, p.grad) for a, p in zip(ours_grads, parts.net.parameters(), strict=True)
    )


@pytest.mark.parametrize("case", CASES[:2])
def test_training_steps_end_in_the_same_networks_as_with_dqnloss(case):
    cfg = config(*case)
    ours, theirs = learner(cfg), learner(cfg)
    torch.manual_seed(2)
    ours_losses = [grad_step(ours, cfg) for _ in range(40)]
    torch.manual_seed(2)
    theirs_losses = [torchrl_grad_step(theirs, cfg) for _ in range(40)]
    assert ours_losses == theirs_losses
    for a, b in zip(ours.loss.parameters(), theirs.loss.parameters(), strict=True):
        assert torch.equal(a, b)
    target = ours.loss.target_value_network_params.values(True, True)
    assert all(
        torch.equal(a, b)
        for a, b in zip(
            target, theirs.loss.target_value_network_params.values(True, True), strict=True
        )
    )
