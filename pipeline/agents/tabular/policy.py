"""A Q-table as the stages use it: greedy actions, the skill RF R', agreement, the exact check."""

from dataclasses import dataclass

import numpy as np

from pipeline.agents.tabular.qlearning import greedy
from pipeline.arena.discretise import Discretiser
from pipeline.skills.experience import Experience
from pipeline.skills.h2.checks import agreement_pair, exact_check
from pipeline.skills.predicate import Skill, skill_states
from pipeline.skills.rf import SkillRF, TabularExits


@dataclass(frozen=True, eq=False)
class TabularQ:
    """A :class:`~pipeline.agents.base.QFunction` over the discretisation.

    Attributes:
        q: The Q-table ``[S, A]``.
        disc: The discretisation its rows are indexed by.
        gamma: The discount it was learned with.
        rf: R' as the extract stage kept it (retrain's pi_M); None: built from ``q``.

    """

    q: np.ndarray
    disc: Discretiser
    gamma: float
    rf: SkillRF | None = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions (ties: the lowest action index)."""
        return greedy(self.q[self.disc(obs)])

    def exits(self, skill: Skill) -> TabularExits:
        """R' of ``skill`` from this Q-table (or the kept one)."""
        rf = self.rf or SkillRF.from_q(self.q, skill_states(skill, self.disc), self.gamma)
        return TabularExits(rf, self.disc)

    def agreement(
        self, other: "TabularQ", uniform: Experience, visits: Experience
    ) -> dict[str, float]:
        """Greedy agreement of the Q-tables over the distinct skill states / per visit.

        Ties within the tolerance of :func:`pipeline.mdp.agreement` agree.
        """
        return agreement_pair(self.q, other.q, uniform.s, visits.s)

    def model_check(self, skill: Skill, exp: Experience, visits: Experience) -> dict[str, float]:
        """:func:`~pipeline.skills.h2.checks.exact_check` of this Q-table."""
        return exact_check(exp, skill_states(skill, self.disc), self.q, self.gamma, visits.s)
