"""Exit rules: what the skill MDP M' pays on the transition that leaves ``S_skill``.

A rule is an object, chosen once where a name enters (:func:`exit_rule`, the config
boundary); downstream code calls its methods and never compares names.

* :data:`PAPER` (eq. 3): ``Q_M(s, a)`` of the pair the exit was taken from. Exact when
  transitions are deterministic.
* :data:`EXIT_VALUE`: ``r + gamma * V_M(s')`` of the state actually reached (``V_M`` = 0 at
  terminal states of M): the continuation value of the exit, exact for stochastic
  transitions too. On a model its expectation over the outside successors is paid.

* :data:`RETURN_TO_GO` (on a model only; the arena's is measured by rollout,
  :mod:`pipeline.skills.tables`): ``exit_value``'s expectation on the pairs the greedy
  policy of ``Q_M`` takes, and on every other pair the lowest expected exit value of any
  skill pair, a pessimistic bound. Exact (M' keeps the greedy policy of M on every skill
  state) when ``Q_M = Q*``, for stochastic transitions too: the greedy pairs are paid what
  they are worth, every other pair at most that.

A rule reads the Q-values of M through :class:`ExitValues` (a Q-table through the
discretisation, a frozen Q-network, ...), so one rule serves every agent.
"""

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pipeline.mdp._matrix import Matrix, multiply, row_sum


class ExitValues(Protocol):
    """The Q-values of M as an exit rule reads them (on observations or state indices)."""

    gamma: float

    def q_sa(self, x: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Q_M(x, a)`` per transition (float64)."""

    def value(self, x: np.ndarray) -> np.ndarray:
        """``V_M(x) = max_a Q_M(x, a)`` per transition (float64)."""


@dataclass(frozen=True)
class ExitRule:
    """A way of paying the exit of M'; see the module docstring. Compare rules by identity."""

    name: str

    def __str__(self) -> str:
        return self.name

    def pay(
        self,
        values: ExitValues,
        x: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        x_next: np.ndarray,
        terminated: np.ndarray,
    ) -> np.ndarray:
        """The exit reward of transitions ``x, a -> x_next`` (``r``: the universal reward)."""
        raise NotImplementedError

    def expected(
        self,
        q_rows: np.ndarray,
        p_out: Matrix,
        r_out: Matrix,
        v_out: np.ndarray,
        gamma: float,
        exit_prob: np.ndarray,
        greedy: np.ndarray | None = None,
    ) -> np.ndarray:
        """The expected exit reward of skill pairs on a model (rows: the pairs ``(s, a)``).

        Args:
            q_rows: ``Q_M(s, a)`` per pair.
            p_out: ``P(s' | s, a)`` for the outside states ``s'`` (rows x outside).
            r_out: ``R(s, a, s')`` for the same entries.
            v_out: ``V_M(s')`` of the outside states (0 where terminal).
            gamma: The discount of M.
            exit_prob: ``P(leave | s, a)`` per pair (``row_sum(p_out)``).
            greedy: Per pair, whether ``a`` is a greedy action of ``Q_M`` in ``s``.

        """
        raise NotImplementedError


class _Paper(ExitRule):
    def pay(self, values, x, a, r, x_next, terminated):  # noqa: D102
        return np.asarray(values.q_sa(x, a), dtype=np.float64)

    def expected(self, q_rows, p_out, r_out, v_out, gamma, exit_prob, greedy=None):  # noqa: D102
        return q_rows


class _ExitValue(ExitRule):
    def pay(self, values, x, a, r, x_next, terminated):  # noqa: D102
        return np.asarray(r) + values.gamma * np.where(terminated, 0.0, values.value(x_next))

    def expected(self, q_rows, p_out, r_out, v_out, gamma, exit_prob, greedy=None):  # noqa: D102
        paid = row_sum(multiply(p_out, r_out)) + gamma * (p_out @ v_out)
        return np.divide(paid, exit_prob, out=np.zeros_like(paid), where=exit_prob > 0)


class _ReturnToGo(ExitRule):
    def pay(self, values, x, a, r, x_next, terminated):  # noqa: D102
        raise ValueError("return_to_go is measured in the arena by rollout (skills.tables)")

    def expected(self, q_rows, p_out, r_out, v_out, gamma, exit_prob, greedy=None):  # noqa: D102
        worth = EXIT_VALUE.expected(q_rows, p_out, r_out, v_out, gamma, exit_prob)
        exits = exit_prob > 0
        if greedy is None or not exits.any():
            raise ValueError("return_to_go on a model needs the greedy pairs and an exit")
        return np.where(greedy, worth, worth[exits].min())


PAPER: ExitRule = _Paper("paper")
EXIT_VALUE: ExitRule = _ExitValue("exit_value")
RETURN_TO_GO: ExitRule = _ReturnToGo("return_to_go")
#: Every rule, in the order tables and reports list them.
RULES: tuple[ExitRule, ...] = (PAPER, EXIT_VALUE)
#: Their names (config values, metric-key parts).
RULE_NAMES: tuple[str, ...] = tuple(rule.name for rule in RULES)
#: The rules the finite-MDP check measures (:mod:`pipeline.mdp.check`).
CHECKED_RULES: tuple[ExitRule, ...] = (*RULES, RETURN_TO_GO)


def exit_rule(name: str | ExitRule) -> ExitRule:
    """The rule called ``name`` (a rule is returned as it is).

    Raises:
        ValueError: for an unknown name, listing the known ones.

    """
    if isinstance(name, ExitRule):
        return name
    for rule in RULES:
        if rule.name == name:
            return rule
    raise ValueError(f"rule must be one of {', '.join(RULE_NAMES)}, got {name!r}")
