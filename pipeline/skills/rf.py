"""The skill RF R' of M': what is paid when the robot leaves ``S_skill``.

M' has the states ``S_skill + {tau}``. Inside the skill the reward is 0 (so is the
universal one, see :mod:`pipeline.skills.predicate`). A transition ``s, a -> s'`` with
``s`` in the skill *exits* when ``s'`` is outside the skill or terminal in M; it ends the
episode of M' and is paid by an :class:`~pipeline.mdp.rules.ExitRule` (``paper``: eq. 3's
``Q_M(s, a)``; ``exit_value``: ``r + gamma * V_M(s')``) reading the Q-values of M.

:class:`ExitRF` is the observation-level face that :class:`~pipeline.skills.env.SkillEnv`
pays with: the skill predicate plus the Q-values of M (an
:class:`~pipeline.mdp.rules.ExitValues`). :func:`exit_rf` builds it from any agent's
:class:`~pipeline.agents.base.QFunction`: :class:`TabularExits` reads the Q-table of an
agent with discrete states through its discretisation, :class:`ObsExits` the Q-values of
raw observations (a DQN's network, frozen).
"""

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pipeline.agents.base import QFunction
from pipeline.arena.discretise import Discretiser
from pipeline.mdp.rules import ExitRule, ExitValues
from pipeline.skills.predicate import Skill, skill_states


class ExitRF(ExitValues, Protocol):
    """R' on observations: the skill and the Q-values of M that an exit rule pays from."""

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M')."""

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): whether raw observations (n, 11) are in ``S_skill``."""


@dataclass(frozen=True, eq=False)
class SkillRF:
    """R' for one skill, built from a Q-table of M (an ExitValues on state indices).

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

    def q_sa(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Q_M(s, a)`` on skill rows (0 elsewhere)."""
        return self.q_exit[s, a]

    def value(self, s: np.ndarray) -> np.ndarray:
        """``V_M(s)``."""
        return self.v[s]

    def leaves(self, s_next: np.ndarray, terminated: np.ndarray) -> np.ndarray:
        """Bool: whether a transition into ``s_next`` leaves the skill (or M ended)."""
        return np.asarray(terminated, dtype=bool) | ~self.skill[s_next]

    def exit_table(
        self,
        rule: ExitRule,
        s: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        s_next: np.ndarray,
        terminated: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per ``(s, a)`` the mean exit reward of ``rule`` over the given exits, and their count.

        Returns:
            ``(mean, count)``, both ``[S, A]``; ``mean`` is NaN where no exit was given.

        """
        paid = rule.pay(self, s, a, r, s_next, terminated)
        return cell_means(s, a, paid, self.q_exit.shape)


def cell_means(
    cells: np.ndarray, actions: np.ndarray, values: np.ndarray, shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Per ``(cell, action)`` the mean of ``values`` and the count (mean NaN where none)."""
    flat = np.ravel_multi_index((cells, actions), shape)
    count = np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)
    total = np.bincount(flat, weights=values, minlength=count.size).reshape(shape)
    return np.divide(total, count, out=np.full(shape, np.nan), where=count > 0), count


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

    @property
    def gamma(self) -> float:
        """The discount of M (and M')."""
        return self.rf.gamma

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): whether observations fall into skill states."""
        return self.rf.skill[self.disc(obs)]

    def q_sa(self, obs: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Q_M`` of the discretised observations."""
        return self.rf.q_sa(self.disc(obs), a)

    def value(self, obs: np.ndarray) -> np.ndarray:
        """``V_M`` of the discretised observations."""
        return self.rf.value(self.disc(obs))


@dataclass(frozen=True, eq=False)
class ObsExits:
    """:class:`ExitRF` of Q-values on raw observations (an agent without discrete states).

    The skill is its predicate itself (:meth:`~pipeline.skills.predicate.Skill.holds` on
    the 11 sensor values, no discretisation); a rule reads ``Q(o, a)`` (``paper``) or
    ``max_a' Q(o', a')`` (``exit_value``) of the frozen ``q``.
    """

    skill: Skill
    q: QFunction
    n_actions: int

    @property
    def gamma(self) -> float:
        """The discount of M (and M')."""
        return self.q.gamma

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): the skill predicate on raw observations."""
        return self.skill.holds(obs)

    def q_sa(self, obs: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Q_M(o, a)`` per transition, in the units of eq. 1."""
        a = np.asarray(a, dtype=np.int64)
        return self.q.values(obs)[np.arange(len(a)), a]

    def value(self, obs: np.ndarray) -> np.ndarray:
        """``max_a Q_M(o, a)`` per observation, in the units of eq. 1."""
        return self.q.values(obs).max(axis=1)


def exit_rf(q: QFunction, skill: Skill, states: Discretiser | None, n_actions: int) -> ExitRF:
    """R' of ``skill`` from pi_M's Q-values: its table on ``states``, or on observations.

    Raises:
        ValueError: if the skill cannot be expressed on ``states``
            (:func:`~pipeline.skills.predicate.skill_states`).

    """
    if states is None:
        return ObsExits(skill, q, n_actions)
    return TabularExits(SkillRF.from_q(q.table, skill_states(skill, states), q.gamma), states)
