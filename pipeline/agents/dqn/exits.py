"""The neural skill RF: R' of M' is the frozen Q-network of a DQN trained in M.

A DQN sees raw observations, so its skill is the predicate itself
(:meth:`~pipeline.skills.predicate.Skill.holds` on the 11 sensor values, no discretisation)
and its R' pays, on the transition that leaves the skill,

* ``paper`` (eq. 3): ``Q_theta(o, a)`` of the observation ``o`` the exit was taken from;
* ``exit_value``: ``r + gamma * max_a' Q_theta(o', a')`` of the observation reached (0 when
  it is terminal in M).

The network learned on ``reward * loss.reward_scale`` (``conf/agent/dqn.yaml``), so its
outputs are divided by that scale: R' is in the units of eq. 1, like the universal reward
the fresh DQN on M' sees (and scales again inside its loss).
"""

from dataclasses import dataclass

import numpy as np
import torch

from pipeline.arena.torchrl_env import ObsTransform
from pipeline.skills.predicate import Skill


@dataclass(frozen=True, eq=False)
class NetSkillRF:
    """:class:`~pipeline.skills.rf.ExitRF` of a frozen Q-network (rules read ``q_sa``, ``value``).

    Attributes:
        skill: The skill predicate (on raw observations).
        net: The Q-network of M (normalised observations -> scaled Q-values), in eval mode.
        transform: The observation transform the network was trained with.
        gamma: The discount of M (and M').
        reward_scale: The ``loss.reward_scale`` the network was trained with.

    """

    skill: Skill
    net: torch.nn.Module
    transform: ObsTransform
    gamma: float
    reward_scale: float

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M'): the network's outputs."""
        return int(self.net[-1].out_features)

    def q(self, obs: np.ndarray) -> np.ndarray:
        """``Q_theta`` of raw observations (n, 11) -> (n, A), in the units of eq. 1."""
        with torch.no_grad():
            out = self.net(torch.from_numpy(self.transform(obs)))
        return out.numpy().astype(np.float64) / self.reward_scale

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): the skill predicate on raw observations."""
        return self.skill.holds(obs)

    def q_sa(self, obs: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Q_theta(o, a)`` per transition, in the units of eq. 1."""
        a = np.asarray(a, dtype=np.int64)
        return self.q(obs)[np.arange(len(a)), a]

    def value(self, obs: np.ndarray) -> np.ndarray:
        """``max_a Q_theta(o, a)`` per observation, in the units of eq. 1."""
        return self.q(obs).max(axis=1)
