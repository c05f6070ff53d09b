"""Discounted rollouts from recorded poses: the arena as a deterministic oracle.

At pose level the arena is deterministic: from a recorded pose (and the tick ``t`` of its
episode, for the time limit), take action ``a`` once and then follow ``pi`` to the end of
the episode; the discounted return is ``Q^pi(pose, a)`` exactly.
:func:`discounted_rollouts` runs such episodes K copies at a time, by driving
:func:`~pipeline.arena.evaluate.evaluate` through :class:`Probe` (no second episode loop).
"""

from dataclasses import replace

import numpy as np

from pipeline.arena.episodes import ArenaBatch, Step
from pipeline.arena.evaluate import Evaluation, Policy, evaluate

#: No first action forced (a probe row's last column).
FREE = -1


class Probe:
    """An ArenaBatch face whose starts are rows ``(x, y, yaw, t0, a0)``, rewards discounted.

    A copy reset with such a row starts at the pose with ``t0`` ticks already spent (the
    time limit counts from the episode's real start), takes ``a0`` as its first action
    (``FREE``: the policy's), and each reward is discounted by ``gamma ** k`` (``k`` ticks
    since the reset), so :func:`~pipeline.arena.evaluate.evaluate`'s returns are
    discounted returns.
    """

    def __init__(self, batch: ArenaBatch, gamma: float):
        self.batch, self.gamma = batch, gamma
        self.copies, self.robot = batch.copies, batch.robot
        self.forced = np.full(batch.copies, FREE, dtype=np.int64)
        self.k = np.zeros(batch.copies, dtype=np.int64)

    @property
    def pose(self) -> np.ndarray:
        """(K, 3) current poses."""
        return self.batch.pose

    @property
    def t(self) -> np.ndarray:
        """(K,) ticks of each copy's episode (``t0`` included)."""
        return self.batch.t

    def reset(self, idx: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Start copies ``idx`` at the rows' poses, ``t0`` ticks in; returns all K obs."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, 5)
        obs = self.batch.reset(idx, rows[:, :3])
        self.batch.t[idx] = rows[:, 3].astype(np.int64)
        self.forced[idx] = rows[:, 4].astype(np.int64)
        self.k[idx] = 0
        return obs

    def step(self, actions: np.ndarray) -> Step:
        """One tick; forced first actions replace the policy's; rewards discounted."""
        actions = np.where(self.forced != FREE, self.forced, actions)
        self.forced[:] = FREE
        out = self.batch.step(actions)
        reward = out.reward * self.gamma**self.k
        self.k += 1
        return replace(out, reward=reward)


def probe_rows(poses: np.ndarray, t0: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Rows ``(x, y, yaw, t0, a0)`` for :class:`Probe` (``actions``: ``FREE`` for none)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    return np.column_stack([poses, np.asarray(t0, np.float64), np.asarray(actions, np.float64)])


def discounted_rollouts(
    batch: ArenaBatch, policy: Policy, rows: np.ndarray, gamma: float
) -> Evaluation:
    """One episode of ``policy`` per probe row; ``returns`` are discounted returns."""
    return evaluate(Probe(batch, gamma), policy, rows, record=0)
