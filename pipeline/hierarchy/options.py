"""Options from learned skills, and the controller that runs one choice per arena copy.

An :class:`Option` is one skill learned in one arena: its initiation set is the skill's
``S_skill`` (:class:`~pipeline.skills.predicate.Skill`), its policy a learned
:class:`~pipeline.agents.base.QFunction` (pi_M' of the retrain stage, or pi_M of the train
stage as a comparison), and it terminates on the first observation outside ``S_skill`` or
after ``cap`` ticks, or when the episode ends.

:class:`Controller` keeps, per copy, the running choice (a primitive action ``< A`` or an
option ``A + o``), the state it was chosen in, its discounted return so far and its ticks.
The learner (:mod:`.learner`) and the greedy high-level policy (:class:`HighLevelPolicy`)
both drive it, so they run options the same way.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.agents.base import QFunction
from pipeline.arena.discretise import Discretiser
from pipeline.hierarchy.smdp import greedy_choices
from pipeline.skills.predicate import Skill

#: No choice running.
NONE = -1


@dataclass(frozen=True, eq=False)
class Option:
    """A skill as an option: initiation set and continuation ``skill``, ``policy``, ``cap``.

    Attributes:
        name: what the figures and tables call it (the arena it was learned in).
        skill: ``S_skill``: where the option may start and while it runs.
        policy: its greedy policy on raw observations.
        cap: the most ticks it runs at once.

    """

    name: str
    skill: Skill
    policy: QFunction
    cap: int

    def __post_init__(self) -> None:
        if self.cap < 1:
            raise ValueError(f"option {self.name}: cap must be >= 1 tick, got {self.cap}")


def option_actions(options: Sequence[Option], obs: np.ndarray) -> np.ndarray:
    """``(O, n)``: the action each option's policy takes at each observation."""
    if not options:
        return np.zeros((0, len(obs)), dtype=np.int64)
    return np.stack([np.asarray(o.policy.act(obs), dtype=np.int64) for o in options])


class Controller:
    """The running choice of each of ``copies`` copies (see the module docstring)."""

    def __init__(self, options: Sequence[Option], n_actions: int, copies: int):
        self.options, self.n_actions = tuple(options), n_actions
        self.choice = np.full(copies, NONE, dtype=np.int64)
        self.s0 = np.zeros(copies, dtype=np.int64)
        self.ret = np.zeros(copies)
        self.k = np.zeros(copies, dtype=np.int64)

    def finished(self, obs: np.ndarray, episode_over: np.ndarray) -> np.ndarray:
        """Bool (K,): which running choices stop at ``obs`` (the observation just reached).

        A primitive stops after its one tick; an option when ``obs`` is outside its skill,
        at its cap, or when the episode is over.
        """
        running = self.choice != NONE
        stop = running & ((self.choice < self.n_actions) | episode_over)
        for o, option in enumerate(self.options):
            mine = self.choice == self.n_actions + o
            if mine.any():
                stop |= mine & ((self.k >= option.cap) | ~option.skill.holds(obs))
        return stop

    def clear(self, mask: np.ndarray) -> None:
        """End the choices of the copies in ``mask``."""
        self.choice[mask] = NONE

    def start(self, idx: np.ndarray, choices: np.ndarray, s: np.ndarray) -> None:
        """Start ``choices`` in copies ``idx`` (chosen in their states ``s``)."""
        self.choice[idx], self.s0[idx] = choices, s
        self.ret[idx], self.k[idx] = 0.0, 0

    def actions(self, obs: np.ndarray) -> np.ndarray:
        """The primitive action of every copy's running choice at ``obs``."""
        acts = np.where(self.choice < self.n_actions, self.choice, 0)
        opt = self.choice - self.n_actions
        if self.options:
            taken = option_actions(self.options, obs)
            inside = opt >= 0
            acts[inside] = taken[opt[inside], np.flatnonzero(inside)]
        return acts

    def advance(self, reward: np.ndarray, gamma: float) -> None:
        """Add this tick's reward, discounted by the choice's ticks so far, and count it."""
        self.ret += gamma**self.k * reward
        self.k += 1


class HighLevelPolicy:
    """The greedy high level of a Q-table over choices, as a policy of one ArenaBatch.

    It is bound to the batch it acts in (:meth:`bind`): a copy whose tick counter is 0 has
    just been reset, and its running choice is dropped. Call it once per tick, as
    :func:`~pipeline.arena.evaluate.evaluate` does.
    """

    def __init__(
        self,
        q: np.ndarray,
        avail: np.ndarray,
        disc: Discretiser,
        options: Sequence[Option],
        n_actions: int,
        batch: object = None,
    ):
        self.q, self.avail, self.disc = q, avail, disc
        self.options, self.n_actions = tuple(options), n_actions
        self.batch = batch
        self.controller: Controller | None = None
        #: Called with ``(idx, choices)`` at every decision (the figures count them).
        self.on_decision: Callable[[np.ndarray, np.ndarray], None] | None = None

    def bind(self, batch: object) -> "HighLevelPolicy":
        """The same policy, acting in ``batch``."""
        return HighLevelPolicy(self.q, self.avail, self.disc, self.options, self.n_actions, batch)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (K,) of the copies at ``obs``: running options go on, others choose anew."""
        if self.batch is None:
            raise RuntimeError("HighLevelPolicy.bind(batch) first: it keeps a choice per copy")
        k = len(obs)
        if self.controller is None or len(self.controller.choice) != k:
            self.controller = Controller(self.options, self.n_actions, k)
        c = self.controller
        fresh = np.asarray(self.batch.t)[:k] == 0
        c.clear(c.finished(obs, fresh) | fresh)
        idle = np.flatnonzero(c.choice == NONE)
        if len(idle):
            s = self.disc(obs[idle])
            choices = greedy_choices(self.q[s], self.avail[s])
            c.start(idx=idle, choices=choices, s=s)
            if self.on_decision is not None:
                self.on_decision(idle, choices)
        acts = c.actions(obs)
        c.k += 1
        return acts
