"""Exit rewards measured in the simulator: R' as a table on the sensor discretisation.

Two exit rewards that do not read pi_M's learned Q-values at the exit. Both pay, for an
exit transition from observation ``o`` with action ``a``, the mean over recorded exits of
the same ``(cell(o), a)`` of ``Q^{pi_M}(pose, a)``: the discounted return of taking ``a``
at the recorded pose (its tick ``t`` of the episode counted) and following pi_M to the
end, by rollout (:func:`~pipeline.arena.probe.discounted_rollouts`; exact at pose level on
the deterministic arena). ``cell`` is the tabular agent's discretisation, for every agent.

* ``oracle`` (:func:`oracle_table`): at the exits of pi_M's epsilon-greedy experience (the
  extract stage's ``experience.npz``, every action pi_M's exploration took), at most
  ``cap`` poses per pair; a pair without one is paid the learned eq. 3, ``Q_M(o, a)``.
  It isolates the error of the learned values: the exit reward pi_M' would get if Q_M
  were exact on the exits it was seen to take.
* ``return_to_go`` (:func:`return_to_go_table`): at the exits of pi_M's own greedy
  episodes from ``episodes`` starts of M: what pi_M earned after leaving the skill the
  way it does (its Monte Carlo return-to-go, replayed from the exit pose). A pair pi_M
  was never seen to exit by is paid :data:`PESSIMISTIC`, the lowest discounted return of
  the universal RF, so pi_M' has no reason to leave where pi_M does not.

Both are :class:`TableExits`, an :class:`~pipeline.skills.rf.ExitRF` that the ``paper``
rule pays (``Q(o, a)`` of the exit pair). Tables are saved as ``exit_table.npz``.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pipeline.arena.discretise import Discretiser
from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Policy
from pipeline.arena.probe import discounted_rollouts, probe_rows
from pipeline.rewards.universal import REWARD_FAR
from pipeline.skills.exits import exits_of
from pipeline.skills.experience import Experience, record_rollouts
from pipeline.skills.rf import ExitRF, cell_means

#: The exit rewards of this module (retrain ``rule=`` values besides the study's two).
TABLE_RULES = ("oracle", "return_to_go")
#: What ``return_to_go`` pays an exit pi_M was never seen to take: no return of the
#: universal RF is lower (-1 at most once, at the end of an episode).
PESSIMISTIC = REWARD_FAR


@dataclass
class TableSettings:  # not frozen: it is also the schema of its config block
    """``tables`` of ``conf/retrain.yaml``."""

    cells: str  # the agent whose discretisation indexes the tables (for every agent)
    episodes: int  # return_to_go: greedy episodes of pi_M from starts of M
    seed: int  # their starts
    cap: int  # oracle: rolled-out exit poses per (cell, action) at most

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.cap < 1:
            raise ValueError("tables.episodes and tables.cap must be >= 1")


@dataclass(frozen=True, eq=False)
class TableExits:
    """An :class:`ExitRF` paying a per-(cell, action) table, the learned R' elsewhere.

    Attributes:
        learned: The learned R' (its skill predicate, and what a pair without an entry is
            paid when ``fill`` is None).
        cells: The discretisation the table is indexed by.
        mean: ``[cells, A]`` mean exit value, NaN where no exit was recorded.
        count: ``[cells, A]`` recorded exits per pair.
        fill: Paid for a pair without an entry (None: the learned ``Q_M(o, a)``).

    """

    learned: ExitRF
    cells: Discretiser
    mean: np.ndarray
    count: np.ndarray
    fill: float | None

    @property
    def n_actions(self) -> int:
        """Number of actions of M (and M')."""
        return self.learned.n_actions

    @property
    def gamma(self) -> float:
        """The discount of M (and M')."""
        return self.learned.gamma

    def in_skill(self, obs: np.ndarray) -> np.ndarray:
        """Bool (n,): the learned R''s skill."""
        return self.learned.in_skill(obs)

    def q_sa(self, obs: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The table's value of ``(cell(obs), a)``; ``fill`` (or the learned one) without."""
        a = np.asarray(a, dtype=np.int64)
        paid = self.mean[self.cells(obs), a]
        unseen = np.isnan(paid)
        if unseen.any():
            other = np.full(len(a), self.fill) if self.fill is not None else None
            paid[unseen] = (other if other is not None else self.learned.q_sa(obs, a))[unseen]
        return paid

    def value(self, obs: np.ndarray) -> np.ndarray:
        """The learned ``V_M`` (no rule of this module reads it)."""
        return self.learned.value(obs)

    def arrays(self) -> dict[str, np.ndarray]:
        """``exit_table.npz``: the table, its counts and the fill (NaN: learned)."""
        fill = np.nan if self.fill is None else self.fill
        return {"mean": self.mean, "count": self.count, "fill": np.array(fill)}

    def coverage(self, obs: np.ndarray, a: np.ndarray) -> float:
        """Share of the exit transitions ``(obs, a)`` whose pair has an entry."""
        if not len(a):
            return float("nan")
        return float(np.mean(self.count[self.cells(obs), np.asarray(a, np.int64)] > 0))


def from_arrays(learned: ExitRF, cells: Discretiser, data: dict[str, np.ndarray]) -> TableExits:
    """Inverse of :meth:`TableExits.arrays`."""
    fill = float(data["fill"])
    return TableExits(learned, cells, data["mean"], data["count"], None if np.isnan(fill) else fill)


def capped(cells: np.ndarray, actions: np.ndarray, cap: int, n_actions: int) -> np.ndarray:
    """Indices keeping at most ``cap`` entries per ``(cell, action)``, the first ones."""
    pair = cells.astype(np.int64) * n_actions + actions
    order = np.argsort(pair, kind="stable")
    sorted_pair = pair[order]
    first = np.searchsorted(sorted_pair, sorted_pair, side="left")
    rank = np.arange(len(pair)) - first
    return np.sort(order[rank < cap])


def rolled_table(
    batch: ArenaBatch,
    pi_m: Policy,
    exits: Experience,
    learned: ExitRF,
    cells: Discretiser,
    gamma: float,
    fill: float | None,
) -> TableExits:
    """The table of ``Q^{pi_M}(pose, a)`` over the exit transitions ``exits``, by rollout."""
    if not len(exits):
        raise ValueError("pi_M was never seen to leave the skill: no exit to measure R' at")
    shape = (cells.n_states, learned.n_actions)
    worth = discounted_rollouts(batch, pi_m, probe_rows(exits.pose, exits.t, exits.a), gamma)
    mean, count = cell_means(cells(exits.obs), exits.a, worth.returns, shape)
    return TableExits(learned, cells, mean, count, fill)


def oracle_table(
    batch: ArenaBatch,
    pi_m: Policy,
    exp: Experience,
    learned: ExitRF,
    cells: Discretiser,
    gamma: float,
    cap: int,
) -> TableExits:
    """``oracle``: the exits of pi_M's experience ``exp``, ``cap`` per pair, rolled out."""
    found = exits_of(exp, learned)
    found = found.select(capped(cells(found.obs), found.a, cap, learned.n_actions))
    return rolled_table(batch, pi_m, found, learned, cells, gamma, fill=None)


def return_to_go_table(
    batch: ArenaBatch,
    pi_m: Policy,
    starts: np.ndarray,
    learned: ExitRF,
    cells: Discretiser,
    gamma: float,
) -> TableExits:
    """``return_to_go``: pi_M's greedy episodes from ``starts``; what it earned after exits."""
    greedy, _ = record_rollouts(batch, None, pi_m, starts)
    found = exits_of(greedy, learned)
    if not len(found):
        raise ValueError(
            f"greedy pi_M never left the skill in {len(starts)} episodes: raise tables.episodes"
        )
    return rolled_table(batch, pi_m, found, learned, cells, gamma, fill=PESSIMISTIC)


def table_exits(
    rule: str,
    batch: ArenaBatch,
    pi_m: Policy,
    learned: ExitRF,
    cells: Discretiser,
    gamma: float,
    settings: TableSettings,
    experience: Callable[[], Experience],
) -> TableExits:
    """The R' of the table rule ``rule`` (``experience``: pi_M's, read only by ``oracle``).

    Raises:
        ValueError: for a rule that is not one of :data:`TABLE_RULES`.

    """
    if rule == "oracle":
        return oracle_table(batch, pi_m, experience(), learned, cells, gamma, settings.cap)
    if rule == "return_to_go":
        starts = batch.sample_starts(np.random.default_rng(settings.seed), settings.episodes)
        return return_to_go_table(batch, pi_m, starts, learned, cells, gamma)
    raise ValueError(f"not a table rule: {rule!r} (one of {', '.join(TABLE_RULES)})")
