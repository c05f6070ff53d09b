"""The skill RF R' of M': what is paid when the robot leaves ``S_skill``, under both rules.

M' has the states ``S_skill + {tau}``. Inside the skill the reward is 0 (so is the
universal one, see :mod:`pipeline.skills.predicate`). A transition ``s, a -> s'`` with
``s`` in the skill *exits* when ``s'`` is outside the skill or terminal in M; it ends the
episode of M' and pays

* ``paper`` (eq. 3): ``Q_M(s, a)``;
* ``exit_value``: ``r + gamma * V_M(s')`` for the state ``s'`` actually reached, ``r`` the
  universal reward of the transition and ``V_M(s') = max_a' Q_M(s', a')`` (0 when ``s'``
  is terminal in M). Per ``(s, a)`` its mean over the observed exits is the expected
  exit reward that :func:`pipeline.mdp.skill_mdp` computes from a model.

Both agents share this arithmetic (:func:`exit_reward`) and the observation-level face
:class:`ExitRF` that :class:`~pipeline.skills.env.SkillEnv` pays with: :class:`TabularExits`
reads the Q-table through the discretisation, :class:`~pipeline.skills.neural.NetSkillRF`
the frozen Q-network of a DQN.
"""

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pipeline.agents.discretise import Discretiser
from pipeline.mdp import RULES


def exit_reward(
    rule: str,
    q_sa: np.ndarray,
    r: np.ndarray,
    v_next: np.ndarray,
    terminated: np.ndarray,
    gamma: float,
) -> np.ndarray:
    """R' on exits: ``paper`` pays ``Q_M(s, a)``, ``exit_value`` ``r + gamma * V_M(s')``.

    ``v_next`` is ``V_M(s') = max_a' Q_M(s', a')``; it counts 0 where ``terminated`` (s' is
    terminal in M).

    Raises:
        ValueError: for an unknown rule.

    """
    if rule == "paper":
        return np.asarray(q_sa, dtype=np.float64)
    if rule == "exit_value":
        return np.asarray(r) + gamma * np.where(terminated, 0.0, v_next)
    raise ValueError(f"rule must be one of {RULES}, got {rule!r}")


class ExitRF(Protocol):
    """R' on observations: what :class:`~pipeline.skills.env.SkillEnv` needs of a skill RF."""

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M')."""

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): whether raw observations (n, 11) are in ``S_skill``."""

    def reward(
        self,
        rule: str,
        obs: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        obs_next: np.ndarray,
        terminated: np.ndarray,
    ) -> np.ndarray:
        """The exit reward of transitions ``obs, a -> obs_next`` (``r``: universal reward)."""


@dataclass(frozen=True, eq=False)
class SkillRF:
    """R' for one skill, built from a Q-table of M.

    Attributes:
        skill: Bool ``[S]``, the tabular ``S_skill``.
        q_exit: ``[S, A]`` eq. 3's exit reward ``Q_M(s, a)`` on skill rows, 0 elsewhere.
        v: ``[S]`` ``V_M(s) = max_a Q_M(s, a)``, the continuation value ``exit_value`` pays.
        gamma: The discount of M (and M').

    """

    skill: np.ndarray
    q_exit: np.ndarray
    v: np.ndarray
    gamma: float

    @classmethod
    def from_q(cls, q_m: np.ndarray, skill: np.ndarray, gamma: float) -> "SkillRF":
        """R' of the skill ``skill`` from the Q-table ``q_m`` ``[S, A]`` of M."""
        q_m = np.asarray(q_m, dtype=np.float64)
        if q_m.ndim != 2 or skill.shape != (q_m.shape[0],):
            raise ValueError(f"skill mask {skill.shape} does not match the Q-table {q_m.shape}")
        return cls(skill, np.where(skill[:, None], q_m, 0.0), q_m.max(axis=1), float(gamma))

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M')."""
        return self.q_exit.shape[1]

    def leaves(self, s_next: np.ndarray, terminated: np.ndarray) -> np.ndarray:
        """Bool: whether a transition into ``s_next`` leaves the skill (or M ended)."""
        return np.asarray(terminated, dtype=bool) | ~self.skill[s_next]

    def reward(
        self,
        rule: str,
        s: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        s_next: np.ndarray,
        terminated: np.ndarray,
    ) -> np.ndarray:
        """The exit reward of transitions ``(s, a, r, s_next)`` under ``rule``.

        Only meaningful for exits (``s`` in the skill, :meth:`leaves` true).

        Raises:
            ValueError: for an unknown rule.

        """
        return exit_reward(rule, self.q_exit[s, a], r, self.v[s_next], terminated, self.gamma)

    def exit_table(
        self,
        rule: str,
        s: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        s_next: np.ndarray,
        terminated: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per ``(s, a)`` the mean exit reward over the given exits, and their count.

        Returns:
            ``(mean, count)``, both ``[S, A]``; ``mean`` is NaN where no exit was given.

        """
        shape = self.q_exit.shape
        flat = np.ravel_multi_index((s, a), shape)
        paid = self.reward(rule, s, a, r, s_next, terminated)
        count = np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)
        total = np.bincount(flat, weights=paid, minlength=count.size).reshape(shape)
        mean = np.divide(total, count, out=np.full(shape, np.nan), where=count > 0)
        return mean, count


@dataclass(frozen=True, eq=False)
class TabularExits:
    """:class:`ExitRF` of a tabular R': observations are read through the discretisation."""

    rf: SkillRF
    disc: Discretiser

    def __post_init__(self) -> None:
        if self.rf.skill.shape != (self.disc.n_states,):
            raise ValueError(
                f"the skill RF has {self.rf.skill.shape[0]} states, "
                f"the discretisation {self.disc.n_states}"
            )

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M')."""
        return self.rf.n_actions

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): whether observations fall into skill states."""
        return self.rf.skill[self.disc(obs)]

    def reward(
        self,
        rule: str,
        obs: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        obs_next: np.ndarray,
        terminated: np.ndarray,
    ) -> np.ndarray:
        """:meth:`SkillRF.reward` of the discretised transitions."""
        return self.rf.reward(rule, self.disc(obs), a, r, self.disc(obs_next), terminated)
