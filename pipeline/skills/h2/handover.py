"""Where the composite policy fails, and a committed handover between pi_M' and pi_M.

The composite policy of Hypothesis 2 (:func:`~pipeline.skills.h2.checks.composite_policy`)
hands control to pi_M' on every observation in ``S_skill`` and back to pi_M on every other
one. Its failed episodes come in kinds (:data:`KINDS`, :func:`classify_episode`): the
robot leaves the arena (``boundary``), or the time limit ends an episode that, over its
last ticks, stays inside the skill (``inside``: pi_M' loops there), stays outside it
(``outside``: pi_M loops on its own) or keeps crossing its border (``switching``: pi_M'
leaves the skill, pi_M steps back in, and so on).

:class:`HandoverBatch` runs the composite as a *committed* handover: a copy that pi_M'
has just taken out of the skill stays with pi_M for ``hold`` ticks, even inside the skill.
``hold=0`` is the per-step composite exactly. The wrapper records, per live copy and
tick, the in-skill flag of the observation acted on, so :func:`handover_rollouts` gives
each episode its kind. :func:`~pipeline.arena.evaluate.evaluate` drives the episodes (no
second episode loop).
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.arena.episodes import Step
from pipeline.arena.evaluate import Policy, evaluate
from pipeline.arena.probe import Probe

#: The episode succeeded (light reached).
SUCCESS = "success"
#: Terminated without success: the robot left the arena.
BOUNDARY = "boundary"
#: Timed out with the last ticks all in the skill: pi_M' loops inside.
INSIDE = "inside"
#: Timed out with the last ticks all outside the skill: pi_M loops on its own.
OUTSIDE = "outside"
#: Timed out while crossing the skill's border over the last ticks: the handover loop.
SWITCHING = "switching"
#: Every kind, in the order :func:`kind_counts` lists them.
KINDS = (SUCCESS, BOUNDARY, INSIDE, OUTSIDE, SWITCHING)


def classify_episode(in_skill: np.ndarray, success: bool, terminated: bool, window: int) -> str:
    """The kind (one of :data:`KINDS`) of one episode.

    Args:
        in_skill: Bool ``(T,)``: per tick, whether the observation the policy acted on was
            in the skill.
        success: Whether the episode reached the light.
        terminated: Whether it ended in a terminal state (light or boundary) rather than
            by the time limit.
        window: How many of the last ticks decide the kind of a time-out (all of them
            when the episode is shorter).

    Returns:
        ``success``; ``boundary`` (terminated without success); for a time-out, over the
        last ``window`` ticks: ``inside`` (all in the skill), ``outside`` (none in it) or
        ``switching`` (both).

    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    if success:
        return SUCCESS
    if terminated:
        return BOUNDARY
    last = np.asarray(in_skill, dtype=bool)[-window:]
    if not len(last):
        raise ValueError("a timed-out episode has at least one tick")
    if last.all():
        return INSIDE
    if not last.any():
        return OUTSIDE
    return SWITCHING


def kind_counts(kinds: np.ndarray) -> dict[str, int]:
    """How many episodes of each kind, every one of :data:`KINDS` listed (0 if absent)."""
    kinds = np.asarray(kinds)
    unknown = sorted(set(kinds.tolist()) - set(KINDS))
    if unknown:
        raise ValueError(f"unknown episode kind(s) {unknown}; known: {', '.join(KINDS)}")
    return {kind: int(np.sum(kinds == kind)) for kind in KINDS}


def crossings(in_skill: np.ndarray) -> int:
    """How often the in-skill flags of one episode change from one tick to the next."""
    flags = np.asarray(in_skill, dtype=bool)
    return int(np.count_nonzero(flags[1:] != flags[:-1]))


class HandoverBatch:
    """An ArenaBatch face that hands copies in the skill to ``pi_skill``, committed.

    The policy :func:`~pipeline.arena.evaluate.evaluate` runs is pi_M; the actions it
    gives to :meth:`step` are replaced by ``pi_skill``'s on copies whose current
    observation is in the skill and whose hold counter is 0. When a copy that acted with
    ``pi_skill`` is no longer in the skill, its counter is set to ``hold``: pi_M keeps
    control for the next ``hold`` ticks, in the skill or not (the counter counts down one
    per tick and is 0 after a reset). With ``hold=0`` this is the per-step composite.

    The wrapped batch is an :class:`~pipeline.arena.episodes.ArenaBatch` or anything with
    its interface (a :class:`~pipeline.arena.probe.Probe`: its forced first actions
    replace pi_skill's too). One wrapper serves one ``evaluate`` call: episodes are
    numbered in the order of the resets, which is the order of evaluate's starts (it
    resets copies with consecutive starts). Every other attribute is that of the wrapped
    batch.
    """

    def __init__(
        self,
        batch: Any,
        pi_skill: Policy,
        in_skill: Callable[[np.ndarray], np.ndarray],
        hold: int = 0,
    ):
        if hold < 0:
            raise ValueError(f"hold must be >= 0, got {hold}")
        self.batch, self.pi_skill, self.in_skill, self.hold = batch, pi_skill, in_skill, hold
        k = batch.copies
        self.copies, self.robot = k, batch.robot
        self._obs = np.zeros((k, 2 + batch.robot.n_sensors), dtype=np.float32)
        self._episode = np.full(k, -1, dtype=np.int64)  # -1: idle
        self._counter = np.zeros(k, dtype=np.int64)
        self._skilled = np.zeros(k, dtype=bool)  # acted with pi_skill on the last tick
        self._next = 0
        self._ticks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._terminated: dict[int, bool] = {}

    def __getattr__(self, name: str) -> Any:
        return getattr(self.batch, name)

    @property
    def pose(self) -> np.ndarray:
        """(K, 3) current poses."""
        return self.batch.pose

    @property
    def t(self) -> np.ndarray:
        """(K,) ticks of each copy's episode."""
        return self.batch.t

    def reset(self, idx: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Reset copies ``idx`` of the wrapped batch (poses or probe rows); returns all K obs.

        The copies run the next episodes, in order; their hold counters are 0.
        """
        idx = np.asarray(idx, dtype=np.int64)
        obs = self.batch.reset(idx, starts)
        self._obs = np.array(obs, copy=True)
        self._episode[idx] = self._next + np.arange(len(idx))
        self._next += len(idx)
        self._counter[idx] = 0
        self._skilled[idx] = False
        return obs

    def step(self, actions: np.ndarray) -> Step:
        """One tick: pi_skill acts on free copies in the skill, the given actions elsewhere."""
        inside = np.asarray(self.in_skill(self._obs), dtype=bool)
        use = inside & (self._counter == 0)
        self._counter = np.maximum(self._counter - 1, 0)
        self._counter[self._skilled & ~inside] = self.hold
        if use.any():
            actions = np.where(use, self.pi_skill(self._obs), actions)
        out = self.batch.step(actions)
        live = np.flatnonzero(self._episode >= 0)
        self._ticks.append((self._episode[live], inside[live], use[live]))
        done = live[(out.terminated | out.truncated)[live]]
        for c in done:
            self._terminated[int(self._episode[c])] = bool(out.terminated[c])
        self._episode[done] = -1
        self._skilled = use
        self._obs = np.array(out.obs, copy=True)
        return out

    def trace(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every live tick so far, in order: its episode, in-skill flag, and pi_skill acting."""
        if not self._ticks:
            return np.zeros(0, np.int64), np.zeros(0, bool), np.zeros(0, bool)
        episode, inside, skilled = (np.concatenate(c) for c in zip(*self._ticks, strict=True))
        return episode, inside, skilled

    def episode_flags(self, n: int) -> list[np.ndarray]:
        """Per episode ``0..n-1``, the in-skill flags of its ticks in order."""
        episode, inside, _ = self.trace()
        order = np.argsort(episode, kind="stable")
        bounds = np.searchsorted(episode[order], np.arange(n + 1))
        flags = inside[order]
        return [flags[bounds[i] : bounds[i + 1]] for i in range(n)]

    def terminated(self, n: int) -> np.ndarray:
        """Bool ``(n,)``: which of episodes ``0..n-1`` ended in a terminal state."""
        return np.array([self._terminated.get(i, False) for i in range(n)], dtype=bool)


@dataclass(frozen=True)
class HandoverRollouts:
    """Per start: success, discounted return, ticks, kind and border crossings."""

    success: np.ndarray
    returns: np.ndarray
    steps: np.ndarray
    kinds: np.ndarray  # str, one of KINDS
    crossings: np.ndarray  # int


def handover_rollouts(
    batch: Any,
    pi_m: Policy,
    pi_skill: Policy,
    in_skill: Callable[[np.ndarray], np.ndarray],
    rows: np.ndarray,
    gamma: float,
    hold: int,
    window: int,
) -> HandoverRollouts:
    """One committed-handover episode per probe row, discounted, each given its kind.

    Args:
        batch: An :class:`~pipeline.arena.episodes.ArenaBatch` (or its interface).
        pi_m: The policy outside the skill (and during a hold).
        pi_skill: The policy inside the skill (pi_M').
        in_skill: Observations ``(K, 11)`` -> bool ``(K,)``.
        rows: Probe rows ``(x, y, yaw, t0, a0)``
            (:func:`~pipeline.arena.probe.probe_rows`).
        gamma: Discount of the returns (:class:`~pipeline.arena.probe.Probe`).
        hold: Ticks pi_M keeps control after pi_skill left the skill (0: the composite).
        window: Last ticks that decide the kind of a time-out (:func:`classify_episode`).

    """
    wrapper = HandoverBatch(Probe(batch, gamma), pi_skill, in_skill, hold)
    ev = evaluate(wrapper, pi_m, rows, record=0)
    n = len(ev.success)
    flags, terminated = wrapper.episode_flags(n), wrapper.terminated(n)
    kinds = np.array(
        [classify_episode(flags[i], ev.success[i], terminated[i], window) for i in range(n)],
        dtype=np.str_,
    )
    return HandoverRollouts(
        ev.success, ev.returns, ev.steps, kinds, np.array([crossings(f) for f in flags])
    )
