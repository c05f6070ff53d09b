"""The simulator as oracle: ``Q^pi(pose, a)`` by rollouts, and discounted paired returns.

At pose level the arena is deterministic: from a recorded pose (and the tick ``t`` of its
episode, for the time limit), take action ``a`` once and then follow ``pi`` to the end of
the episode; the discounted return is ``Q^pi(pose, a)`` exactly. :func:`action_values`
does this for every action of many visits, K copies at a time, by driving
:func:`~pipeline.arena.evaluate.evaluate` through :class:`Probe` (no second episode
loop). The one-step loss of a policy on a visit is
``Q^{pi_M}(pose, pi_M) - Q^{pi_M}(pose, pi)`` (:func:`one_step_loss`).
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


def action_values(
    batch: ArenaBatch,
    policy: Policy,
    poses: np.ndarray,
    t0: np.ndarray,
    n_actions: int,
    gamma: float,
) -> np.ndarray:
    """``Q^policy(pose_i, a)`` for every visit ``i`` and action ``a``: shape (n, A).

    Each is the discounted return of taking ``a`` at ``pose_i`` (``t0_i`` ticks into its
    episode) and following ``policy`` to the episode's end.
    """
    n = len(poses)
    rows = probe_rows(
        np.repeat(poses, n_actions, axis=0),
        np.repeat(t0, n_actions),
        np.tile(np.arange(n_actions), n),
    )
    return discounted_rollouts(batch, policy, rows, gamma).returns.reshape(n, n_actions)


def one_step_loss(q: np.ndarray, reference: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """``q[i, reference_i] - q[i, chosen_i]``: what choosing ``chosen`` costs per visit."""
    rows = np.arange(len(q))
    return q[rows, reference] - q[rows, chosen]


def loss_shares(loss: np.ndarray, small: float, large: float) -> dict[str, float]:
    """``a1``: share of visits with loss <= ``small``; ``t5``: share > ``large``; the mean."""
    if not len(loss):
        nan = float("nan")
        return {"a1": nan, "t5": nan, "mean_loss": nan}
    return {
        "a1": float(np.mean(loss <= small)),
        "t5": float(np.mean(loss > large)),
        "mean_loss": float(np.mean(loss)),
    }
