"""The DQN loss as plain tensor maths: TorchRL's ``DQNLoss``, bit for bit, a third of its cost.

``DQNLoss`` (kept in :class:`~pipeline.agents.dqn.model.Learner`: it owns the target
network's parameters, which ``SoftUpdate`` moves, and the discount) wraps each forward in
TensorDict bookkeeping: its forward took 2.7 ms of CPU time against 0.9 ms for the same maths,
about a third of a gradient step on this small network (docs/benchmarks.md).
:func:`dqn_loss` computes the same numbers from the same parameters with the same
operations (``tests/test_dqn_loss.py`` checks the losses, gradients and trained parameters equal
``DQNLoss``'s exactly, for every loss function, with and without double DQN and n-step
returns):

* prediction: ``Q(s)[a]`` of the online network;
* bootstrap: double DQN takes the online network's greedy action in ``s'`` and the target
  network's value of it, plain DQN the target network's maximum;
* target: ``r + gamma^n (1 - terminated) * bootstrap`` (``n = steps_to_next_obs`` of an
  n-step transition, else 1), without gradient;
* loss: the element-wise ``loss_function`` of the two, averaged over the batch.
"""

from typing import Any

import torch
from torch.nn import functional

#: ``DQNLoss``'s ``loss_function`` names and their element-wise losses.
DISTANCES = {
    "l2": functional.mse_loss,
    "l1": functional.l1_loss,
    "smooth_l1": functional.smooth_l1_loss,
}


def mlp_layers(params: Any) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """``(weight, bias)`` of each linear layer of an MLP's parameters (a TensorDict), in order."""
    flat = params.flatten_keys(".")
    layers = sorted(
        {key.rsplit(".", 1)[0] for key in flat.keys(True, True)},
        key=lambda k: int(k.rsplit(".", 1)[1]),
    )
    return [(flat[f"{layer}.weight"], flat[f"{layer}.bias"]) for layer in layers]


def mlp_forward(layers: list[tuple[torch.Tensor, torch.Tensor]], x: torch.Tensor) -> torch.Tensor:
    """The Q-network (linear layers with ReLU between them) on ``x``, with given parameters."""
    for i, (weight, bias) in enumerate(layers):
        x = functional.linear(x, weight, bias)
        if i < len(layers) - 1:
            x = torch.relu(x)
    return x


def td_target(
    reward: torch.Tensor,
    terminated: torch.Tensor,
    bootstrap: torch.Tensor,
    gamma: torch.Tensor,
    steps: torch.Tensor | None,
) -> torch.Tensor:
    """``r + gamma^steps * (1 - terminated) * bootstrap``, shape ``[B]`` (inputs ``[B, 1]``)."""
    discount = gamma if steps is None else gamma ** steps.view_as(reward)
    return (reward + discount * (~terminated).int() * bootstrap).squeeze(-1)


def dqn_loss(
    net: torch.nn.Module, loss: Any, sample: Any, double_dqn: bool, loss_function: str
) -> torch.Tensor:
    """The loss ``DQNLoss`` (``loss``) would compute on ``sample`` for the online ``net``."""
    observation, action = sample.get("observation"), sample.get("action")
    pred = net(observation).gather(-1, action.unsqueeze(-1)).squeeze(-1)
    with torch.no_grad():
        next_obs = sample.get(("next", "observation"))
        next_q = mlp_forward(mlp_layers(loss.target_value_network_params), next_obs)
        if double_dqn:
            greedy = net(next_obs).argmax(-1).unsqueeze(-1)
            bootstrap = next_q.gather(-1, greedy)
        else:
            bootstrap = next_q.max(-1, keepdim=True).values
        target = td_target(
            sample.get(("next", "reward")),
            sample.get(("next", "terminated")),
            bootstrap,
            loss.value_estimator.gamma,
            sample.get("steps_to_next_obs", None),
        )
    return DISTANCES[loss_function](pred, target, reduction="none").mean()
