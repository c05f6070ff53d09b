"""The simulator as oracle: ``Q^pi(pose, a)`` of every action, and one-step losses.

:func:`action_values` takes each action once from recorded poses and follows ``pi`` to the
end (:func:`~pipeline.arena.probe.discounted_rollouts`): ``Q^pi(pose, a)`` exactly, on a
deterministic arena. The one-step loss of a policy on a visit is
``Q^{pi_M}(pose, pi_M) - Q^{pi_M}(pose, pi)`` (:func:`one_step_loss`).
"""

import numpy as np

from pipeline.arena.episodes import ArenaBatch
from pipeline.arena.evaluate import Policy
from pipeline.arena.probe import discounted_rollouts, probe_rows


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
